#version 450
// Filtered fetch: textureLod through a sampler (image_sample_lz: 8-SGPR image + 4-SGPR sampler descriptor).
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D source;
layout(set = 0, binding = 1, rgba8) uniform writeonly image2D result;

void main()
{
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    vec2 uv = (vec2(pixel) + 0.5) / vec2(imageSize(result));
    imageStore(result, pixel, textureLod(source, uv, 0.0));
}
