// The kernel ABI of amdgcn-- (docs/kernel-abi.md), checked against PoCL: work-item functions of a 3-D grid from the
// implicit kernel arguments and the work-group/work-item id registers, and by-value arguments of every alignment.
__kernel void abi(__global uint* ids, __global float* values, char c, short s, float3 f3, int2 i2, long l,
                  uchar4 u4, float8 f8, double d)
{
    uint gx = get_global_id(0), gy = get_global_id(1), gz = get_global_id(2);
    uint linear = (gz * get_global_size(1) + gy) * get_global_size(0) + gx;
    __global uint* o = ids + linear * 12;
    o[0] = get_work_dim();
    o[1] = get_global_offset(0) + get_global_offset(1) + get_global_offset(2);
    o[2] = get_num_groups(0) | get_num_groups(1) << 8 | get_num_groups(2) << 16;
    o[3] = get_global_size(0) | get_global_size(1) << 8 | get_global_size(2) << 16;
    o[4] = get_local_size(0) | get_local_size(1) << 8 | get_local_size(2) << 16;
    o[5] = get_group_id(0) | get_group_id(1) << 8 | get_group_id(2) << 16;
    o[6] = get_local_id(0) | get_local_id(1) << 8 | get_local_id(2) << 16;
    o[7] = (uint)(int)c ^ ((uint)(int)s << 8);
    o[8] = (uint)i2.x + (uint)i2.y * 3u;
    o[9] = (uint)l ^ (uint)(l >> 32);
    o[10] = u4.x | u4.y << 8 | u4.z << 16 | (uint)u4.w << 24;
    o[11] = linear;
    __global float* v = values + linear * 4;
    v[0] = f3.x + f3.y * 2.0f + f3.z * 4.0f;
    v[1] = f8.s0 + f8.s3 + f8.s7;
    v[2] = (float)(d * 3.0);
    v[3] = (float)(get_local_id(0) + get_local_id(1) * 10 + get_local_id(2) * 100);
}
