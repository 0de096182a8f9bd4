#version 450
// A lit colour target in R11G11B10F, as the effects keep theirs: read through a linear sampler (unpacked small
// floats), scaled, written to another R11G11B10F storage image (rounded to 6/6/5-bit mantissas).
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D lit;
layout(set = 0, binding = 1, r11f_g11f_b10f) uniform writeonly image2D result;

void main()
{
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    vec2 uv = (vec2(pixel) + 0.5) / vec2(imageSize(result));
    imageStore(result, pixel, textureLod(lit, uv, 0.0) * vec4(1.5, 0.75, 3.0, 1.0));
}
