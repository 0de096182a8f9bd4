#version 450
// One atomic per group at a wave-uniform address: RADV's atomic optimiser sums the lanes first (GFX8: a DPP
// reduction, quad_perm / row_half_mirror / row_mirror / row_bcast) and one lane adds the sum.
layout(local_size_x = 64) in;
layout(set = 0, binding = 0) buffer Data { float data[]; };
layout(set = 0, binding = 1) buffer Counter { uint hits[]; };

void main()
{
    uint i = gl_GlobalInvocationID.x;
    atomicAdd(hits[gl_WorkGroupID.x], gl_LocalInvocationIndex * (gl_WorkGroupID.x + 1u));
    data[i] = data[i] * 2.0;
}
