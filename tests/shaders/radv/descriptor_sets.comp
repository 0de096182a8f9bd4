#version 450
// One storage buffer in each of 15 descriptor sets (an engine's per-frequency sets, or HLSL register spaces
// mapped to sets): more set pointers than the 16 user SGPRs hold, so RADV passes one pointer to a table of the
// sets' addresses and each set's address costs a scalar load from it before its buffer descriptor's load.
layout(local_size_x = 64) in;
layout(set = 0, binding = 0) buffer Set0 { float v0[]; };
layout(set = 1, binding = 0) buffer Set1 { float v1[]; };
layout(set = 2, binding = 0) buffer Set2 { float v2[]; };
layout(set = 3, binding = 0) buffer Set3 { float v3[]; };
layout(set = 4, binding = 0) buffer Set4 { float v4[]; };
layout(set = 5, binding = 0) buffer Set5 { float v5[]; };
layout(set = 6, binding = 0) buffer Set6 { float v6[]; };
layout(set = 7, binding = 0) buffer Set7 { float v7[]; };
layout(set = 8, binding = 0) buffer Set8 { float v8[]; };
layout(set = 9, binding = 0) buffer Set9 { float v9[]; };
layout(set = 10, binding = 0) buffer Set10 { float v10[]; };
layout(set = 11, binding = 0) buffer Set11 { float v11[]; };
layout(set = 12, binding = 0) buffer Set12 { float v12[]; };
layout(set = 13, binding = 0) buffer Set13 { float v13[]; };
layout(set = 14, binding = 0) buffer Set14 { float v14[]; };

void main()
{
    uint i = gl_GlobalInvocationID.x;
    v0[i] = v1[i] + v2[i] + v3[i] + v4[i] + v5[i] + v6[i] + v7[i] + v8[i] + v9[i] + v10[i] + v11[i] + v12[i] + v13[i] + v14[i];
}
