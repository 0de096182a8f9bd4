#version 450
// gl_NumWorkGroups (RADV passes a 64-bit pointer to the group counts in user SGPRs; ACO in Mesa 22.3 declares it as
// two 1-SGPR arguments), shared memory with a barrier, and a buffer atomic.
layout(local_size_x = 64) in;
layout(set = 0, binding = 0) buffer Data { float data[]; };
layout(set = 0, binding = 1) buffer Counter { uint hits[]; };
shared float tile[64];

void main()
{
    uint i = gl_GlobalInvocationID.x;
    tile[gl_LocalInvocationIndex] = data[i];
    barrier();
    atomicAdd(hits[gl_LocalInvocationIndex % 4u], gl_WorkGroupID.x + 1u);   // per-lane addresses: no DPP reduction
    data[i] = tile[63 - gl_LocalInvocationIndex] * float(gl_NumWorkGroups.x);
}
