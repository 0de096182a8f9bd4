#version 450
// Workgroup sum reduction through LDS, 256 work-items per group (one float4 per work-item in LDS).
// Group size and LDS grow together: the talk's "big LDS in big groups breaks parallelism".
#define GROUP_SIZE 256
layout(local_size_x = GROUP_SIZE) in;
layout(set = 0, binding = 0) readonly buffer Src { vec4 src[]; };
layout(set = 0, binding = 1) writeonly buffer Dst { vec4 dst[]; };
shared vec4 partial[GROUP_SIZE];

void main()
{
    uint lid = gl_LocalInvocationID.x;
    partial[lid] = src[gl_GlobalInvocationID.x];
    barrier();
    for (uint stride = GROUP_SIZE / 2u; stride > 0u; stride >>= 1u) {
        if (lid < stride)
            partial[lid] += partial[lid + stride];
        barrier();
    }
    if (lid == 0u)
        dst[gl_WorkGroupID.x] = partial[0];
}
