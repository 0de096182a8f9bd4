#version 450
// One sampler state shared by every texture (separate texture2D + sampler objects): 8 image descriptors but a
// single 4-SGPR sampler descriptor. Compare with sampler_per_texture.comp.
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform texture2D layer[8];
layout(set = 0, binding = 1) uniform sampler linear_clamp;
layout(set = 0, binding = 2, rgba8) uniform writeonly image2D result;

void main()
{
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    vec2 uv = (vec2(pixel) + 0.5) / vec2(imageSize(result));
    vec4 sum = vec4(0.0);
    for (int i = 0; i < 8; ++i)
        sum += textureLod(sampler2D(layer[i], linear_clamp), uv * float(i + 1), 0.0);
    imageStore(result, pixel, sum * 0.125);
}
