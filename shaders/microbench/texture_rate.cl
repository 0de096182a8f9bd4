// Texture-path rates (issue 10; GPUOpen "Understanding memory coalescing on GCN"): every work-item fetches REPS
// times at REPS distinct addresses (so the compiler keeps every fetch) that every wave of the dispatch shares (a
// 64-texel-wide, 8-row image, for load2d an 8-wide one of REPS 8x8 blocks; a buffer of REPS x 64 elements), so the CU's vector-memory unit (its cycles per wave
// instruction) bounds the dispatch, not memory. One kernel per fetch kind; the image's format (R32F, RGBA32F) and
// the sampler's filter come from the launch.
#ifndef REPS
#define REPS 16
#endif

__kernel void sample2d(read_only image2d_t src, sampler_t smp, __global float4 *restrict dst)
{
    int l = get_local_id(0);
    float2 uv = (float2)(((l & 7) + 0.5f) * 0.015625f, ((l >> 3) + 0.5f) * 0.125f);
    float4 acc = 0.0f;
#pragma unroll
    for (int k = 0; k < REPS; k++)
        acc += read_imagef(src, smp, uv + (float2)(k * 0.015625f, 0.0f));
    dst[get_global_id(0)] = acc;
}

__kernel void sample3d(read_only image3d_t src, sampler_t smp, __global float4 *restrict dst)
{
    int l = get_local_id(0);
    float4 uvw = (float4)(((l & 7) + 0.5f) * 0.015625f, ((l >> 3) + 0.5f) * 0.125f, 0.5f, 0.0f);
    float4 acc = 0.0f;
#pragma unroll
    for (int k = 0; k < REPS; k++)
        acc += read_imagef(src, smp, uvw + (float4)(k * 0.015625f, 0.0f, 0.0f, 0.0f));
    dst[get_global_id(0)] = acc;
}

__kernel void load2d(read_only image2d_t src, __global float4 *restrict dst)
{
    int l = get_local_id(0);
    float4 acc = 0.0f;
#pragma unroll
    for (int k = 0; k < REPS; k++)
        acc += read_imagef(src, (int2)(l & 7, (l >> 3) + 8 * k));   // 8 x 8 blocks, line-aligned
    dst[get_global_id(0)] = acc;
}

__kernel void buffer1(__global const float *restrict src, __global float *restrict dst)
{
    int l = get_local_id(0);
    float acc = 0.0f;
#pragma unroll
    for (int k = 0; k < REPS; k++)
        acc += src[l + 64 * k];
    dst[get_global_id(0)] = acc;
}

__kernel void buffer4(__global const float4 *restrict src, __global float4 *restrict dst)
{
    int l = get_local_id(0);
    float4 acc = 0.0f;
#pragma unroll
    for (int k = 0; k < REPS; k++)
        acc += src[l + 64 * k];
    dst[get_global_id(0)] = acc;
}
