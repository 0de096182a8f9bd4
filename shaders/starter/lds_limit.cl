// LDS-limited: 24 KiB of LDS for a 64-work-item (one-wave) group. Only two such groups fit in a CU's
// 64 KiB, so LDS, not registers, sets occupancy (2 waves per CU). Each work-item stages 96 floats.
__kernel __attribute__((reqd_work_group_size(64, 1, 1)))
void lds_limit(__global const float4 *restrict src, __global float4 *restrict dst)
{
    __local float4 tile[64 * 24];
    uint lid = get_local_id(0);
    size_t base = get_group_id(0) * 64 * 24;
#pragma unroll 1
    for (uint k = 0; k < 24; ++k)
        tile[k * 64 + lid] = src[base + k * 64 + lid];
    barrier(CLK_LOCAL_MEM_FENCE);
    float4 sum = (float4)(0.0f);
#pragma unroll 1
    for (uint k = 0; k < 24; ++k)
        sum += tile[k * 64 + (63 - lid)];
    dst[get_global_id(0)] = sum;
}
