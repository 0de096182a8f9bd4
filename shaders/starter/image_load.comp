#version 450
#extension GL_EXT_samplerless_texture_functions : require
// Unfiltered fetch: texelFetch (image_load: the 8-SGPR image descriptor only, no sampler, no UV arithmetic).
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform texture2D source;
layout(set = 0, binding = 1, rgba8) uniform writeonly image2D result;

void main()
{
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    imageStore(result, pixel, texelFetch(source, pixel, 0));
}
