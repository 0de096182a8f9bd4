// ALU chain: four independent multiply-add chains per work-item (VALU-bound, almost no memory traffic).
// `x * a + b` contracts to one multiply-add; with flushed f32 denormals (gcnsim's default) GFX7/8 emit the
// full-rate v_mad_f32/v_mac_f32, with --denormals ieee they split it into v_mul_f32 + v_add_f32 (TOOLCHAIN.md).
__kernel __attribute__((reqd_work_group_size(256, 1, 1)))
void alu_chain(__global float *data, int iters)
{
    size_t i = get_global_id(0);
    float a = data[i];
    float b = a * 0.25f + 1.0f;
    float x0 = a, x1 = a + 1.0f, x2 = a + 2.0f, x3 = a + 3.0f;
    for (int k = 0; k < iters; ++k) {
#pragma unroll
        for (int u = 0; u < 8; ++u) {
            x0 = x0 * a + b;
            x1 = x1 * a + b;
            x2 = x2 * b + a;
            x3 = x3 * b + a;
        }
    }
    data[i] = (x0 + x1) * (x2 + x3);
}
