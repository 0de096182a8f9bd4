/* Every image format through the same source on PoCL and on the GCN emulator (tests/test_image_formats.py): a
 * bilinear read_imagef, an integer read_imagef and a write_imagef; the formats PoCL cannot create bind their
 * nearest exact format there (gcnsim/isa/image_formats.py), the kernel never unpacks by hand. */
__kernel void formats(__read_only image2d_t src, sampler_t smp, __write_only image2d_t dst,
                      __global float4 *sampled, __global float4 *loaded, float scale) {
    int x = get_global_id(0), y = get_global_id(1), w = get_global_size(0);
    int2 size = get_image_dim(src);
    float4 s = read_imagef(src, smp, (float2)((x + 0.3f) / size.x, (y + 0.7f) / size.y));
    float4 l = read_imagef(src, (int2)(x, y));
    sampled[y * w + x] = s;
    loaded[y * w + x] = l;
    write_imagef(dst, (int2)(x, y), s * scale + (float4)(0.01f, 0.02f, 0.03f, 0.04f));
}
