// Global and LDS atomics: a histogram per workgroup in LDS, merged into a global histogram, and a global counter.
__kernel void histogram(__global const uint* values, __global uint* hist, __global uint* counter)
{
    __local uint local_hist[16];
    uint lid = get_local_id(0);
    if (lid < 16)
        local_hist[lid] = 0;
    barrier(CLK_LOCAL_MEM_FENCE);
    uint v = values[get_global_id(0)];
    atomic_inc(&local_hist[v & 15u]);
    if (v & 16u)
        atomic_add(counter, 1u);
    atomic_max(&counter[1], v);
    barrier(CLK_LOCAL_MEM_FENCE);
    if (lid < 16)
        atomic_add(&hist[lid], local_hist[lid]);
}
