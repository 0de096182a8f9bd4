// ALU-bound microbenchmark: ACC independent multiply-add chains, unrolled so the ISA is straight-line.
// With f32 denormals flushed (preserve-sign) bonaire emits full-rate v_mad_f32 (2 flops per lane, VOP3: 8 bytes).
// -D ADD_ONLY=1 makes the chains plain adds (v_add_f32_e32, 4 bytes: no 64-bit fetch-block penalty).
#ifndef ACC
#define ACC 8
#endif
#ifndef ADD_ONLY
#define ADD_ONLY 0
#endif
#ifndef ITERS
#define ITERS 32
#endif
__kernel void valu_fma(__global float *out, float a, float b)
{
    float acc[ACC];
    float x = (float)get_global_id(0);
#pragma unroll
    for (int k = 0; k < ACC; ++k)
        acc[k] = x + (float)k;
#pragma unroll
    for (int i = 0; i < ITERS; ++i) {
#pragma unroll
        for (int k = 0; k < ACC; ++k)
#if ADD_ONLY
            acc[k] = acc[k] + a;
#else
            acc[k] = acc[k] * a + b;
#endif
    }
    float sum = 0.0f;
#pragma unroll
    for (int k = 0; k < ACC; ++k)
        sum += acc[k];
    out[get_global_id(0)] = sum;
}
