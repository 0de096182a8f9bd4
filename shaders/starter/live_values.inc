// (An include file, not a shader: hence .inc, so tools that compile every .glsl leave it alone.)
// Shared body of the vgpr_live_<N>.comp shaders: N = 4 * PER floats per work-item, loaded into four arrays,
// stay live across a loop whose trip count is only known at run time, so the compiler must hold all of them
// in VGPRs at once. PER (set by the including file) thus sets the VGPR count and the occupancy level.
// Four arrays of at most 64 floats each, because RADV moves a larger indexed array to scratch memory.
layout(local_size_x = 64) in;
layout(set = 0, binding = 0) buffer Data { float data[]; };
layout(push_constant) uniform Params { float scale; uint iterations; } params;

void main()
{
    uint base = gl_GlobalInvocationID.x * uint(4 * PER);
    float a[PER], b[PER], c[PER], d[PER];
    for (int k = 0; k < PER; ++k) {
        a[k] = data[base + uint(k)];
        b[k] = data[base + uint(PER + k)];
        c[k] = data[base + uint(2 * PER + k)];
        d[k] = data[base + uint(3 * PER + k)];
    }
    for (uint n = 0u; n < params.iterations; ++n) {
        for (int k = 0; k < PER; ++k) {
            float first = a[k];
            a[k] = a[k] * params.scale + b[k];
            b[k] = b[k] * params.scale + c[k];
            c[k] = c[k] * params.scale + d[k];
            d[k] = d[k] * params.scale + first;
        }
    }
    for (int k = 0; k < PER; ++k)
        data[base + uint(k)] = a[k] + b[k] + c[k] + d[k];
}
