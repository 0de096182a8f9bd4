// Private arrays indexed by data: clang spills them to scratch (MUBUF with the ADD_TID V#, a wave offset SGPR).
__kernel void scratch(__global const int* idx, __global float* out, __global int* bytes)
{
    float a[32];
    char c[24];
    uint g = get_global_id(0);
    for (int i = 0; i < 32; ++i)
        a[i] = i * 0.5f + (float)g;
    for (int i = 0; i < 24; ++i)
        c[i] = (char)(i * 11 - (int)g);
    uint k = (uint)idx[g];
    a[(k >> 8) & 31] += 100.0f;
    out[g] = a[k & 31] + a[(k >> 5) & 31];
    bytes[g] = c[k % 24] + c[(k >> 3) % 24];
}
