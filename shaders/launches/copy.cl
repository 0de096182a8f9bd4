// Copy and scale: the smallest end-to-end emulator check (buffer loads/stores, a scalar argument, a bounds test).
__kernel void copy(__global const float* src, __global float* dst, float scale, int n)
{
    int i = get_global_id(0);
    if (i < n)
        dst[i] = src[i] * scale + 1.0f;
}
