/* Parallax occlusion mapping (AC4): brute-force linear search through a height field, as a per-pixel compute pass.
 * - safety guard: at most POM_GUARD (24) search steps whatever the step count says (a bad tangent frame in the
 *   editor must not hang the GPU);
 * - the mip level is computed once per pixel from the texture-coordinate gradient and kept for every read;
 * - POM_UNROLL4 (the talk's code, default): reads batched by 4, then the 4 hits are checked in reverse order so
 *   the closest one wins; POM_LOOP: one read per iteration; POM_UNROLL_FULL: every step unrolled;
 * - distance fade: the parallax scale falls to 0 between params.y and params.z metres (no search beyond).
 * The height map and its mips sit in one atlas with a 1-texel wrapped border per level, so a clamped bilinear
 * sampler reads any level with wrap-around: mips[level] = (x offset, y offset, size, 0) in texels.
 * Inputs per pixel: uv_grad = (u, v, |d(uv)/dx|, |d(uv)/dy|), view_ts = (eye direction in tangent space, distance;
 * distance < 0: no surface). Outputs: texcoords = displaced uv (RG32F: uv reach 30, where a half has 1/64 steps);
 * shaded = (lit albedo, parallax depth at the hit) as RGBA16F. The height atlas is an R16 (unorm) image. */
#include "common/console_math.h"   /* relaxed math (native_*) and 32-bit buffer offsets, as HLSL compiles */

#ifndef POM_GUARD
#define POM_GUARD 24
#endif
#if !defined(POM_LOOP) && !defined(POM_UNROLL_FULL)
#define POM_UNROLL4 1
#endif

__constant sampler_t height_sampler = CLK_NORMALIZED_COORDS_TRUE | CLK_ADDRESS_CLAMP_TO_EDGE | CLK_FILTER_LINEAR;

static inline float height_at(__read_only image2d_t heights, float4 mip, float2 uv) {
    float2 atlas = (float2)(get_image_width(heights), get_image_height(heights));
    float2 texel = mip.xy + (uv - floor(uv)) * mip.z + 1.0f;
    return read_imagef(heights, height_sampler, CM_DIV(texel, atlas)).x;
}

/* Gap between the surface and the ray at step i: positive while the ray is still above the surface. */
#define GAP(i) (1.0f - height_at(heights, mip, uv0 + (float)(i) * duv) - (float)(i) * dt)

__kernel void pom(__read_only image2d_t heights, __constant float4 *mips, __global const float4 *uv_grad,
                  __global const float4 *view_ts, __global float2 *texcoords, __global half *shaded,
                  float4 params, float4 light_ts, float4 brick_rgb, float4 mortar_rgb) {
    int pixel = GLOBAL_ID(1) * (int)get_global_size(0) + GLOBAL_ID(0);
    float4 g = AT(uv_grad, pixel), v = AT(view_ts, pixel);
    if (v.w < 0.0f) {
        AT(texcoords, pixel) = (float2)(0.0f);
        STORE_HALF4(shaded, pixel, (float4)(0.0f));
        return;
    }
    /* mip level once: params = (height scale in uv, fade start m, fade end m, last mip level) */
    float lod = CM_LOG2(fmax(g.z, g.w) * AT_CONST(mips, 0).z);
    int level = (int)clamp(floor(lod + 0.5f), 0.0f, params.w);
    float4 mip = AT_CONST(mips, level);
    float fade = clamp(CM_DIV(params.z - v.w, params.z - params.y), 0.0f, 1.0f);
    int n = 4 * (int)(mix(6.0f, 2.0f, fabs(v.z)) + 0.5f);  /* 8 steps looking down .. 24 at grazing angles */
    float dt = CM_RCP((float)n);
    float2 uv0 = g.xy;
    float2 duv = -(v.xy * CM_RCP(v.z)) * (params.x * fade) * dt;
    int hit = -1;
    float gap_prev = 0.0f, gap_hit = 0.0f;
    if (fade > 0.0f) {
#if defined(POM_LOOP)
        for (int i = 0; i < n && i < POM_GUARD; ++i) {
            float gap = GAP(i);
            if (gap <= 0.0f) { hit = i; gap_hit = gap; break; }
            gap_prev = gap;
        }
#elif defined(POM_UNROLL_FULL)
#pragma unroll
        for (int i = 0; i < POM_GUARD; ++i) {  /* no break: a straight line of 24 guarded steps */
            if (hit < 0 && i < n) {
                float gap = GAP(i);
                if (gap <= 0.0f) { hit = i; gap_hit = gap; } else { gap_prev = gap; }
            }
        }
#else
        for (int i = 0; i < n && i < POM_GUARD; i += 4) {
            float g0 = GAP(i), g1 = GAP(i + 1), g2 = GAP(i + 2), g3 = GAP(i + 3);  /* 4 reads in flight */
            int k = -1;
            if (g3 <= 0.0f) k = 3;  /* reverse order: the closest hit is assigned last */
            if (g2 <= 0.0f) k = 2;
            if (g1 <= 0.0f) k = 1;
            if (g0 <= 0.0f) k = 0;
            if (k >= 0) {
                hit = i + k;
                gap_hit = k == 0 ? g0 : k == 1 ? g1 : k == 2 ? g2 : g3;
                gap_prev = k == 0 ? gap_prev : k == 1 ? g0 : k == 2 ? g1 : g2;
                break;
            }
            gap_prev = g3;
        }
#endif
    }
    /* refine between the last step above and the first below the surface (linear intersection) */
    float steps = hit < 0 ? (fade > 0.0f ? (float)(min(n, POM_GUARD) - 1) : 0.0f)
                : hit == 0 ? 0.0f : (float)(hit - 1) + CM_DIV(gap_prev, gap_prev - gap_hit);
    float2 uv = uv0 + steps * duv;
    AT(texcoords, pixel) = uv;

    float e = CM_RCP(mip.z);
    float hx = height_at(heights, mip, uv + (float2)(e, 0.0f)) - height_at(heights, mip, uv - (float2)(e, 0.0f));
    float hy = height_at(heights, mip, uv + (float2)(0.0f, e)) - height_at(heights, mip, uv - (float2)(0.0f, e));
    float3 normal = CM_NORMALIZE((float3)(-hx * brick_rgb.w, -hy * brick_rgb.w, 1.0f));
    float h = height_at(heights, mip, uv);
    float3 albedo = mix(mortar_rgb.xyz, brick_rgb.xyz, smoothstep(0.25f, 0.55f, h));
    float lit = light_ts.w + fmax(dot(normal, light_ts.xyz), 0.0f);
    STORE_HALF4(shaded, pixel, (float4)(albedo * lit, steps * dt));
}
