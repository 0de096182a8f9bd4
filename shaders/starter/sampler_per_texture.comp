#version 450
// DX9 style: every texture brings its own sampler state (combined image samplers), so each fetch needs an
// 8-SGPR image descriptor AND its own 4-SGPR sampler descriptor. Compare with sampler_shared.comp.
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D layer[8];
layout(set = 0, binding = 1, rgba8) uniform writeonly image2D result;

void main()
{
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    vec2 uv = (vec2(pixel) + 0.5) / vec2(imageSize(result));
    vec4 sum = vec4(0.0);
    for (int i = 0; i < 8; ++i)
        sum += textureLod(layer[i], uv * float(i + 1), 0.0);
    imageStore(result, pixel, sum * 0.125);
}
