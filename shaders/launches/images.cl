// Image sampling modes against PoCL: constant samplers (nearest/linear x repeat/clamp-to-edge/clamp/mirrored),
// a sampler argument, unnormalised coordinates, integer loads, a 3-D (trilinear) sample and an image store.
__constant sampler_t s_near_repeat = CLK_NORMALIZED_COORDS_TRUE | CLK_ADDRESS_REPEAT | CLK_FILTER_NEAREST;
__constant sampler_t s_lin_edge = CLK_NORMALIZED_COORDS_TRUE | CLK_ADDRESS_CLAMP_TO_EDGE | CLK_FILTER_LINEAR;
__constant sampler_t s_lin_border = CLK_NORMALIZED_COORDS_TRUE | CLK_ADDRESS_CLAMP | CLK_FILTER_LINEAR;
__constant sampler_t s_lin_mirror = CLK_NORMALIZED_COORDS_TRUE | CLK_ADDRESS_MIRRORED_REPEAT | CLK_FILTER_LINEAR;
__constant sampler_t s_unnorm = CLK_NORMALIZED_COORDS_FALSE | CLK_ADDRESS_CLAMP_TO_EDGE | CLK_FILTER_LINEAR;

__kernel void images(read_only image2d_t rgba, read_only image2d_t r8, read_only image3d_t vol, sampler_t smp,
                     write_only image2d_t dst, __global float4* out)
{
    int x = get_global_id(0), y = get_global_id(1);
    int i = y * get_global_size(0) + x;
    // coordinates reach outside [0, 1] so every addressing mode matters
    float2 uv = (float2)((x - 4) / 10.0f, (y - 3) / 9.0f) + (float2)(0.013f, 0.021f);
    __global float4* o = out + i * 8;
    o[0] = read_imagef(rgba, s_near_repeat, uv);
    o[1] = read_imagef(rgba, s_lin_edge, uv);
    o[2] = read_imagef(rgba, s_lin_border, uv);
    o[3] = read_imagef(r8, s_lin_mirror, uv);
    o[4] = read_imagef(rgba, s_unnorm, (float2)(x * 0.7f - 1.0f, y * 0.45f));
    o[5] = read_imagef(rgba, (int2)(x - 2, y));
    o[6] = read_imagef(vol, smp, (float4)(uv, 0.37f + 0.05f * x, 0.0f));
    o[7] = read_imagef(r8, smp, uv);
    write_imagef(dst, (int2)(x, y), o[1] * 0.5f + (float4)(0.25f));
}
