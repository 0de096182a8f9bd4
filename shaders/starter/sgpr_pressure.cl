// SGPR-limited kernels: NK uniform values from a __constant buffer, live across a loop, stay in SGPRs (each
// multiply-add reads one, GCN's one-SGPR-per-VALU-instruction rule keeps them out of VGPRs). VGPRs stay at 4,
// so SGPRs set occupancy: on GFX6/7 (512 per SIMD, granule 8) 48 -> 9 ... 80 -> 5 waves; GFX8 (800, granule 16)
// is only touched at the top.
#define SGPR_KERNEL(NAME, NK)                                                                   \
__kernel __attribute__((reqd_work_group_size(64, 1, 1)))                                      \
void NAME(__constant float *restrict k, __global float *restrict data, int iters)              \
{                                                                                              \
    int gid = get_global_id(0);                                                                \
    float x = data[gid];                                                                       \
    float y = x * 0.5f;                                                                        \
    for (int i = 0; i < iters; ++i) {                                                          \
        _Pragma("unroll") for (int j = 0; j < NK; j += 2) {                                    \
            x = fma(x, k[j], y);                                                               \
            y = fma(y, k[j + 1], x);                                                           \
        }                                                                                      \
    }                                                                                          \
    data[gid] = x + y;                                                                         \
}

SGPR_KERNEL(uniforms_48, 48)
SGPR_KERNEL(uniforms_56, 56)
SGPR_KERNEL(uniforms_64, 64)
SGPR_KERNEL(uniforms_72, 72)
SGPR_KERNEL(uniforms_80, 80)
SGPR_KERNEL(uniforms_88, 88)
