// DX9-style "one sampler per texture" vs one shared sampler: four textures, each 8 SGPRs of image descriptor;
// four samplers add 4 x 4 SGPRs, a shared one only 4. The taps loop keeps every descriptor live at once.
__kernel __attribute__((reqd_work_group_size(8, 8, 1)))
void sampler_per_texture(read_only image2d_t albedo, sampler_t albedo_smp, read_only image2d_t normal,
                         sampler_t normal_smp, read_only image2d_t rough, sampler_t rough_smp,
                         read_only image2d_t ao, sampler_t ao_smp, __global float4 *restrict dst, int width,
                         int height, int taps)
{
    int x = get_global_id(0), y = get_global_id(1);
    float2 uv = ((float2)(x, y) + 0.5f) / (float2)(width, height);
    float4 c = (float4)(0.0f);
    for (int i = 0; i < taps; ++i, uv.x += 1.0f / width)
        c += read_imagef(albedo, albedo_smp, uv) * read_imagef(normal, normal_smp, uv).z
           + read_imagef(rough, rough_smp, uv) * read_imagef(ao, ao_smp, uv).x;
    if (x < width && y < height)
        dst[y * width + x] = c;
}

__kernel __attribute__((reqd_work_group_size(8, 8, 1)))
void sampler_shared(read_only image2d_t albedo, read_only image2d_t normal, read_only image2d_t rough,
                    read_only image2d_t ao, sampler_t smp, __global float4 *restrict dst, int width, int height,
                    int taps)
{
    int x = get_global_id(0), y = get_global_id(1);
    float2 uv = ((float2)(x, y) + 0.5f) / (float2)(width, height);
    float4 c = (float4)(0.0f);
    for (int i = 0; i < taps; ++i, uv.x += 1.0f / width)
        c += read_imagef(albedo, smp, uv) * read_imagef(normal, smp, uv).z
           + read_imagef(rough, smp, uv) * read_imagef(ao, smp, uv).x;
    if (x < width && y < height)
        dst[y * width + x] = c;
}

// A constant sampler declared in the kernel: its descriptor becomes s_mov literals, no kernel argument.
__constant sampler_t linear_clamp = CLK_NORMALIZED_COORDS_TRUE | CLK_ADDRESS_CLAMP_TO_EDGE | CLK_FILTER_LINEAR;

__kernel __attribute__((reqd_work_group_size(8, 8, 1)))
void sampler_constant(read_only image2d_t albedo, read_only image2d_t ao, __global float4 *restrict dst,
                      int width, int height)
{
    int x = get_global_id(0), y = get_global_id(1);
    float2 uv = ((float2)(x, y) + 0.5f) / (float2)(width, height);
    float4 c = read_imagef(albedo, linear_clamp, uv) * read_imagef(ao, linear_clamp, uv).x;
    if (x < width && y < height)
        dst[y * width + x] = c;
}
