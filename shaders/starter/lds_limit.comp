#version 450
// 24 KiB of LDS for a 64-work-item group: only two groups fit in a CU's 64 KiB, so LDS, not registers,
// limits occupancy (2 waves per CU, under one wave per SIMD). Each work-item stages 96 floats.
layout(local_size_x = 64) in;
layout(set = 0, binding = 0) readonly buffer Src { vec4 src[]; };
layout(set = 0, binding = 1) writeonly buffer Dst { vec4 dst[]; };
shared vec4 tile[64 * 24];

void main()
{
    uint lid = gl_LocalInvocationID.x;
    uint base = gl_WorkGroupID.x * 64u * 24u;
    for (uint k = 0u; k < 24u; ++k)
        tile[k * 64u + lid] = src[base + k * 64u + lid];
    barrier();
    vec4 sum = vec4(0.0);
    for (uint k = 0u; k < 24u; ++k)
        sum += tile[k * 64u + (63u - lid)];
    dst[gl_GlobalInvocationID.x] = sum;
}
