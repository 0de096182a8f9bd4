// Per-chip rates: a chain of explicit fma() (v_fma_f32: full rate only where the chip has fast FMA, else quarter
// rate), a chain of double multiply-adds (v_fma_f64: the chip's FP64 rate) and s_sleep (64 x N clocks).
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#ifndef ITERS
#define ITERS 16
#endif
__kernel void fma_chain(__global float *out, float a, float b)
{
    float x = (float)get_global_id(0);
#pragma unroll
    for (int i = 0; i < ITERS; ++i)
        x = fma(x, a, b);
    out[get_global_id(0)] = x;
}

__kernel void dp_chain(__global double *out, double a, double b)
{
    double x = (double)get_global_id(0);
#pragma unroll
    for (int i = 0; i < ITERS; ++i)
        x = fma(x, a, b);
    out[get_global_id(0)] = x;
}

__kernel void sleep_wave(__global uint *out)
{
    __builtin_amdgcn_s_sleep(4);
    out[get_global_id(0)] = 1u;
}
