/* Math and buffer addressing as a console HLSL compiler builds them, for every effect kernel (each effect's own
 * header includes this one). One source, two builds, chosen by the build flag alone:
 *   relaxed (built with -cl-fast-relaxed-math, which defines __FAST_RELAXED_MATH__; f32 denormals flushed): the
 *     macros below map to native_* builtins, which clang lowers to GCN's own instructions (v_exp_f32, v_log_f32,
 *     v_rcp_f32, v_rsq_f32, v_sin_f32, v_cos_f32; a divide is a multiply by v_rcp_f32) instead of libclc's
 *     correctly rounded routines (a software exp is some 20 VALU instructions with a v_div_scale/v_div_fmas pair
 *     per IEEE divide).
 *   ieee (no flag): the same macros map to the correctly rounded OpenCL builtins.
 * An effect pass declares its build (effects/base.py PassSpec.math); docs/effects.md lists the per-op precision.
 *
 * AT(base, index): element `index` of a __global buffer through a 32-bit byte offset from the buffer's base, the
 * way an HLSL (Structured)Buffer load compiles (base in the buffer descriptor, one 32-bit offset VGPR), instead of
 * OpenCL's 64-bit pointer arithmetic (v_ashrrev/v_lshl_b64/v_addc address pairs). Offsets wrap at 4 GiB.
 * AT_CONST: the same for a __constant buffer indexed per lane.
 * GLOBAL_ID(d): the work-item's index in 32 bits, as HLSL's SV_DispatchThreadID (group id x group size + local
 * id; launches have no global offset), instead of get_global_id's 64-bit v_mad_u64_u32. */
#ifndef GCNSIM_COMMON_CONSOLE_MATH_H
#define GCNSIM_COMMON_CONSOLE_MATH_H

#ifndef __FAST_RELAXED_MATH__
#define CM_EXP(x) exp(x)
#define CM_EXP2(x) exp2(x)
#define CM_LOG(x) log(x)
#define CM_LOG2(x) log2(x)
#define CM_POW(x, y) pow(x, y)
#define CM_SIN(x) sin(x)
#define CM_COS(x) cos(x)
#define CM_RCP(x) (1.0f / (x))
#define CM_RSQRT(x) rsqrt(x)
#define CM_SQRT(x) sqrt(x)
#define CM_DIV(a, b) ((a) / (b))
#define CM_NORMALIZE(v) normalize(v)
#define CM_LENGTH(v) length(v)
#else
#define CM_EXP(x) native_exp(x)
#define CM_EXP2(x) native_exp2(x)
#define CM_LOG(x) native_log(x)
#define CM_LOG2(x) native_log2(x)
#define CM_POW(x, y) native_powr(x, y)
#define CM_SIN(x) native_sin(x)
#define CM_COS(x) native_cos(x)
#define CM_RCP(x) native_recip(x)
#define CM_RSQRT(x) native_rsqrt(x)
#define CM_SQRT(x) native_sqrt(x)
#define CM_DIV(a, b) native_divide(a, b)
#define CM_NORMALIZE(v) ((v) * native_rsqrt(dot(v, v)))
#define CM_LENGTH(v) native_sqrt(dot(v, v))
#endif

#define AT(base, index) \
    (*(__typeof__(base))((__global const char *)(base) + (uint)(index) * (uint)sizeof(*(base))))
/* 16-bit float buffers (storage only: GFX7 has no 16-bit ALU): element `index` of a half4 buffer through a 32-bit
 * offset; loads convert to f32, stores round to the nearest even f16 (vload_half4 / vstore_half4).
 * A half4 is one 8-byte access: libclc's vload_half4 (and vloada_half4, which promises 8-byte alignment) reads the
 * four halves as four `load half, align 2`, which LLVM cannot merge on GFX7 (no sub-dword access wider than its
 * alignment): four buffer_load_ushort, where an HLSL typed buffer load is one buffer_load_format_xyzw. So the
 * texel's 8 bytes move as one uint2 (buffer_load_dwordx2 / buffer_store_dwordx2) and vload_half4 / vstore_half4
 * convert a private copy, which LLVM folds into v_cvt_f32_f16 / v_cvt_f16_f32 with a shift per high half (the
 * same values: the conversion is still OpenCL's). Buffers of half4 are 8-byte aligned (every allocation is). */
inline float4 cm_load_half4(__global const half *buf, uint index) {
    uint2 bits = AT((__global const uint2 *)buf, index);
    uint texel[2] = {bits.x, bits.y};
    return vload_half4(0, (__private const half *)texel);
}
inline void cm_store_half4(__global half *buf, uint index, float4 v) {
    uint texel[2];
    vstore_half4(v, 0, (__private half *)texel);
    AT((__global uint2 *)buf, index) = (uint2)(texel[0], texel[1]);
}
#define LOAD_HALF(buf, index) vload_half(0, &AT(buf, index))
#define STORE_HALF(buf, index, v) vstore_half(v, 0, &AT(buf, index))
#define LOAD_HALF4(buf, index) cm_load_half4(buf, (uint)(index))
#define STORE_HALF4(buf, index, v) cm_store_half4(buf, (uint)(index), v)
#define GLOBAL_ID(d) ((int)((uint)get_group_id(d) * (uint)get_local_size(d) + (uint)get_local_id(d)))
#define AT_CONST(base, index) \
    (*(__typeof__(base))((__constant char *)(base) + (uint)(index) * (uint)sizeof(*(base))))

#endif
