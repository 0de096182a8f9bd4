// Texture Sample vs Load (the talk's DNIP lesson): the same 2D fetch through the sampler (image_sample with a
// 4-dword sampler descriptor, bilinear filtering) and as an unfiltered image_load (no sampler at all).
__kernel __attribute__((reqd_work_group_size(8, 8, 1)))
void image_sample(read_only image2d_t src, sampler_t smp, __global float4 *restrict dst)
{
    int x = get_global_id(0), y = get_global_id(1);
    int w = get_image_width(src), h = get_image_height(src);
    float2 uv = ((float2)(x, y) + 0.5f) / (float2)(w, h);
    if (x < w && y < h)
        dst[y * w + x] = read_imagef(src, smp, uv);
}

__kernel __attribute__((reqd_work_group_size(8, 8, 1)))
void image_load(read_only image2d_t src, __global float4 *restrict dst)
{
    int x = get_global_id(0), y = get_global_id(1);
    int w = get_image_width(src), h = get_image_height(src);
    if (x < w && y < h)
        dst[y * w + x] = read_imagef(src, (int2)(x, y));
}
