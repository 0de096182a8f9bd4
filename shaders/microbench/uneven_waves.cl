// Per-wave resource release (issue 10): in every work-group of two waves the first wave runs N iterations of a
// dependent FMA chain and the second one; GCN frees a finished wave's slot and registers at once, so another
// group can start in the short waves' slots while the long waves still run.
__kernel void uneven_waves(__global float *restrict dst, int n)
{
    float x = (float)get_global_id(0);
    int iters = get_local_id(0) < 64 ? n : 1;
    for (int i = 0; i < iters; i++)
        x = x * 1.0001f + 0.5f;
    dst[get_global_id(0)] = x;
}
