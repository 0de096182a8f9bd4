// LDS and barriers: a workgroup tree reduction through a __local pointer argument, plus static __local memory
// read back in reverse order (cross-wave exchange through LDS).
__kernel void reduce(__global const float* in, __global float* sums, __global float* reversed,
                     __local float* scratch)
{
    __local float tile[256];
    uint lid = get_local_id(0), n = get_local_size(0);
    float v = in[get_global_id(0)];
    scratch[lid] = v;
    tile[lid] = v * 2.0f;
    barrier(CLK_LOCAL_MEM_FENCE);
    reversed[get_global_id(0)] = tile[n - 1 - lid];
    for (uint s = n / 2; s > 0; s >>= 1) {
        if (lid < s)
            scratch[lid] += scratch[lid + s];
        barrier(CLK_LOCAL_MEM_FENCE);
    }
    if (lid == 0)
        sums[get_group_id(0)] = scratch[0];
}
