#version 450
#extension GL_KHR_shader_subgroup_arithmetic : require
// subgroupAdd over a 64-lane wave: GFX8 code reduces with DPP (row_shr, row_bcast ...), GFX6/7 with
// ds_swizzle / v_readlane. lavapipe's subgroups are 8 lanes wide, so the test compares with numpy, not lavapipe.
layout(local_size_x = 64) in;
layout(set = 0, binding = 0) buffer Data { float data[]; };
layout(set = 0, binding = 1) buffer Sums { uint sums[]; };

void main()
{
    uint i = gl_GlobalInvocationID.x;
    data[i] = subgroupAdd(data[i]);
    sums[i] = subgroupInclusiveAdd(i);
}
