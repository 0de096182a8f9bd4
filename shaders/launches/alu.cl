// Integer and float ALU work: division, sqrt, transcendental builtins, conversions, a data-dependent loop,
// 2-D indexing and a vector (float4) scalar argument.
__kernel void alu(__global const float* a, __global const uint* b, __global float* out_f,
                  __global uint* out_u, __global int* out_i, float4 k, uint width)
{
    uint x = get_global_id(0), y = get_global_id(1);
    uint i = y * width + x;
    float v = a[i];
    uint u = b[i];
    float s = v * k.x + k.y;
    s = s / (1.0f + fabs(v)) + sqrt(fabs(v) + k.z);
    s += native_exp2(v * 0.25f) + log2(1.0f + fabs(v)) + floor(v * 3.5f) - fmin(v, k.w) * fmax(v, 0.5f);
    uint acc = u ^ 0x9e3779b9u;
    for (uint t = 0; t < (u & 7u); ++t)     // data-dependent trip count: divergent loop exits
        acc = acc * 1664525u + 1013904223u + (acc >> 13);
    out_f[i] = s + (float)(acc & 0xffffu) * 0.001f;
    out_u[i] = acc + u / 7u + (u % 13u) + mul_hi(u, 0x12345678u) + popcount(u) + clz(u | 1u);
    out_i[i] = (int)(v * 1000.0f) / -3 + ((int)u >> 3) + min((int)u, 12345) - abs((int)(u << 7));
}
