// Quarter-rate microbenchmark: a chain of transcendental ops (v_rsq_f32, v_sqrt_f32 are quarter rate on GCN).
#ifndef ITERS
#define ITERS 32
#endif
__kernel void valu_trans(__global float *out)
{
    float x = (float)get_global_id(0) + 1.0f;
#pragma unroll
    for (int i = 0; i < ITERS; ++i)
        x = native_rsqrt(x);
    out[get_global_id(0)] = x;
}
