#version 450
// Many uniform (wave-invariant) values live across a loop: they sit in SGPRs, not VGPRs, so on GFX6/7
// (512 SGPRs per SIMD) the SGPR budget, not the VGPRs, limits occupancy.
layout(local_size_x = 64) in;
layout(set = 0, binding = 0) uniform Coefficients { vec4 c[24]; } coeff;
layout(set = 0, binding = 1) buffer Data { float data[]; };
layout(push_constant) uniform Params { uint iterations; } params;

void main()
{
    uint i = gl_GlobalInvocationID.x;
    float x = data[i];
    for (uint n = 0u; n < params.iterations; ++n) {
        for (int k = 0; k < 24; ++k)
            x = x * coeff.c[k].x + coeff.c[k].y * x * x + coeff.c[k].z - coeff.c[k].w * x;
    }
    data[i] = x;
}
