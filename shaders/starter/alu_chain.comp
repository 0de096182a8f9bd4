#version 450
// A long dependent multiply-add chain on a few live values: VALU bound, few VGPRs, 10 waves per SIMD.
layout(local_size_x = 64) in;
layout(set = 0, binding = 0) buffer Data { vec4 data[]; };
layout(push_constant) uniform Params { vec4 k; uint iterations; } params;

void main()
{
    uint i = gl_GlobalInvocationID.x;
    vec4 x = data[i];
    for (uint n = 0u; n < params.iterations; ++n) {
        x = x * params.k + params.k.wzyx;
        x = x * x.yzwx + params.k;
    }
    data[i] = x;
}
