// Latency-bound microbenchmark: a chain of dependent loads (pointer chasing), each waits for the previous one.
#ifndef HOPS
#define HOPS 16
#endif
__kernel void load_chain(__global const uint *next, __global uint *out)
{
    uint i = (uint)get_global_id(0);
#pragma unroll
    for (int h = 0; h < HOPS; ++h)
        i = next[i];
    out[get_global_id(0)] = i;
}
