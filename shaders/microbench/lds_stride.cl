// LDS bank-conflict microbenchmark: each lane reads the LDS word at lane * STRIDE; with 32 banks of 4 bytes a
// stride of 2 makes 2-way conflicts, 4 four-way, ..., 32 (or any multiple) puts a half-wave on one bank.
#ifndef STRIDE
#define STRIDE 1
#endif
#ifndef READS
#define READS 16
#endif
__kernel __attribute__((reqd_work_group_size(64, 1, 1)))
void lds_stride(__global float *out)
{
    __local float tile[64 * STRIDE + READS];
    uint lid = (uint)get_local_id(0);
    tile[lid * STRIDE] = (float)lid;
    barrier(CLK_LOCAL_MEM_FENCE);
    float sum = 0.0f;
#pragma unroll
    for (int r = 0; r < READS; ++r)
        sum += tile[lid * STRIDE + r];
    out[get_global_id(0)] = sum;
}
