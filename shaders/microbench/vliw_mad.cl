// clpeak-style SP peak for VLIW packing (our own kernel, written from clpeak's published description: chains of
// mad() on two values per work-item that feed each other). -D W=1|2|4|8|16 the vector width; the components
// start apart so the compiler cannot fold them into one chain. On VLIW5 the chain's independent components are
// what a compiler can pack into one bundle: clpeak's log of a Cypress card (542 / 1078 / 2139 GFLOP/s for float /
// float2 / float4 at 850 MHz) says AMD's compiler filled 1, 2 and 4 of 5 slots (docs/older-targets.md).
#ifndef W
#define W 1
#endif
#if W == 1
#define T float
#define SPREAD 0.0f
#elif W == 2
#define T float2
#define SPREAD ((float2)(0.0f, 1.0f))
#elif W == 4
#define T float4
#define SPREAD ((float4)(0.0f, 1.0f, 2.0f, 3.0f))
#elif W == 8
#define T float8
#define SPREAD ((float8)(0.0f, 1.0f, 2.0f, 3.0f, 4.0f, 5.0f, 6.0f, 7.0f))
#else
#define T float16
#define SPREAD ((float16)(0.0f, 1.0f, 2.0f, 3.0f, 4.0f, 5.0f, 6.0f, 7.0f, 8.0f, 9.0f, 10.0f, 11.0f, 12.0f, \
                          13.0f, 14.0f, 15.0f))
#endif
#ifndef MADS
#define MADS 64
#endif

__kernel void vliw_mad(__global T *out, float seed)
{
    T x = (T)(seed * (float)get_local_id(0)) + SPREAD;
    T y = (T)seed + SPREAD;
#pragma unroll
    for (int i = 0; i < MADS / 2; ++i) {
        x = mad(y, x, y);
        y = mad(x, y, x);
    }
    out[get_global_id(0)] = y;
}
