// Workgroup-limited: a cheap kernel in 2-wave groups. A CU holds at most 16 multi-wave workgroups, so
// 16 x 2 = 32 waves per CU (8 per SIMD) although registers would allow 10.
__kernel __attribute__((reqd_work_group_size(128, 1, 1)))
void copy_group128(__global const float *restrict src, __global float *restrict dst, float scale)
{
    size_t i = get_global_id(0);
    dst[i] = src[i] * scale;
}
