// Streaming copy: one float4 per work-item. The floor of register use: few VGPRs/SGPRs, 10 waves per SIMD.
__kernel __attribute__((reqd_work_group_size(64, 1, 1)))
void copy(__global const float4 *restrict src, __global float4 *restrict dst)
{
    size_t i = get_global_id(0);
    dst[i] = src[i];
}
