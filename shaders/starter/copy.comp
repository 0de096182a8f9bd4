#version 450
// Buffer copy: the smallest useful kernel (one load, one store per work-item). Lands on 10 waves per SIMD.
layout(local_size_x = 64) in;
layout(set = 0, binding = 0) readonly buffer Src { vec4 src[]; };
layout(set = 0, binding = 1) writeonly buffer Dst { vec4 dst[]; };

void main()
{
    uint i = gl_GlobalInvocationID.x;
    dst[i] = src[i];
}
