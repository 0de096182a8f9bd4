// LDS tree reductions at group sizes 64, 256 and 1024: one float of LDS per work-item, barriers between levels.
// 1024-item groups are 16 waves: at most two fit in a CU's 40 wave slots.
#define LDS_REDUCE(NAME, GROUP)                                                          \
__kernel __attribute__((reqd_work_group_size(GROUP, 1, 1)))                              \
void NAME(__global const float *restrict src, __global float *restrict sums)             \
{                                                                                        \
    __local float partial[GROUP];                                                        \
    uint lid = get_local_id(0);                                                          \
    partial[lid] = src[get_global_id(0)];                                                \
    barrier(CLK_LOCAL_MEM_FENCE);                                                        \
    for (uint stride = GROUP / 2; stride > 0; stride >>= 1) {                            \
        if (lid < stride)                                                                \
            partial[lid] += partial[lid + stride];                                       \
        barrier(CLK_LOCAL_MEM_FENCE);                                                    \
    }                                                                                    \
    if (lid == 0)                                                                        \
        sums[get_group_id(0)] = partial[0];                                              \
}

LDS_REDUCE(lds_reduce_64, 64)
LDS_REDUCE(lds_reduce_256, 256)
LDS_REDUCE(lds_reduce_1024, 1024)
