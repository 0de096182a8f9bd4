// Register-pressure kernels: N values live across a loop (each updated from its neighbour, so none can die
// early). N is chosen so that LLVM 16 lands on every occupancy level 10..1 on bonaire (docs/compile.md has the
// table; tests check the levels against the compiler's own "; Occupancy:" line).
#define PRESSURE(NAME, N)                                                                       \
__kernel __attribute__((reqd_work_group_size(64, 1, 1)))                                      \
void NAME(__global const float *restrict in, __global float *restrict out, int iters)          \
{                                                                                              \
    int gid = get_global_id(0);                                                                \
    float acc[N];                                                                              \
    _Pragma("unroll") for (int j = 0; j < N; ++j) acc[j] = in[gid + j * get_global_size(0)];   \
    for (int i = 0; i < iters; ++i) {                                                          \
        _Pragma("unroll") for (int j = 0; j < N; ++j) acc[j] = fma(acc[j], acc[(j + 1) % N], 0.5f); \
    }                                                                                          \
    float sum = 0.0f;                                                                          \
    _Pragma("unroll") for (int j = 0; j < N; ++j) sum += acc[j] * (float)(j + 1);               \
    out[gid] = sum;                                                                            \
}

PRESSURE(live_16, 16)
PRESSURE(live_24, 24)
PRESSURE(live_26, 26)
PRESSURE(live_32, 32)
PRESSURE(live_34, 34)
PRESSURE(live_40, 40)
PRESSURE(live_56, 56)
PRESSURE(live_64, 64)
PRESSURE(live_120, 120)
PRESSURE(live_200, 200)
