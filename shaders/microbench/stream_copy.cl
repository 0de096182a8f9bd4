// Streaming microbenchmark: each work-item copies one float4 (16 bytes read, 16 written): DRAM-bound.
__kernel void stream_copy(__global const float4 *src, __global float4 *dst)
{
    size_t i = get_global_id(0);
    dst[i] = src[i];
}
