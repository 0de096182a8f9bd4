/* Volumetric fog: froxel mapping, density and lighting shared by the froxel passes (effects/fog.py mirrors it).
 * Froxels map the camera frustum: x, y in NDC, depth slice s in [0, 1] at view depth near + (far - near) * s^2
 * (concentrated near the camera, as in the talk). Camera vectors carry a parameter in w:
 * cam_pos.w = near, cam_fwd.w = far, cam_right.w = tan(fov_x / 2), cam_up.w = tan(fov_y / 2). */
#ifndef GCNSIM_FOG_COMMON_H
#define GCNSIM_FOG_COMMON_H

#include "common/noise.h"

/* The view ray through a cell centre, scaled so that its view-space depth is 1. */
static inline float3 froxel_ray(int x, int y, int width, int height, float4 cam_fwd, float4 cam_right,
                                float4 cam_up) {
    float ndc_x = (x + 0.5f) / width * 2.0f - 1.0f;
    float ndc_y = 1.0f - (y + 0.5f) / height * 2.0f;
    return cam_fwd.xyz + cam_right.xyz * (ndc_x * cam_right.w) + cam_up.xyz * (ndc_y * cam_up.w);
}

static inline float slice_depth(float s, float near, float far) { return near + (far - near) * s * s; }

/* Fog density: one octave of Perlin noise moved by the wind, with exponential falloff above the ground.
 * fog = (density, height falloff per m, noise frequency per m, noise amount); wind = (velocity m/s, time s). */
static inline float density_at(float3 world, float4 fog, float4 wind, __global const int *perm) {
    float n = perlin3(world * fog.z + wind.xyz * wind.w, perm);
    return fog.x * fmax(1.0f + fog.w * n, 0.0f) * exp(-fog.y * fmax(world.y, 0.0f));
}

/* Cascade k of a view depth; cascades[4 + k].x is cascade k's far split. */
static inline int cascade_of(float view_depth, __constant float4 *cascades) {
    int k = 0;
    for (int i = 0; i < 3; ++i)
        k += view_depth > cascades[4 + i].x ? 1 : 0;
    return k;
}

/* Light-space (u, v) in cascade k's tile and the normalised depth of `world`. cascades[k] = (centre, radius),
 * cascades[4 + k] = (far split, depth min, 1 / depth range, 0). */
static inline float3 light_space(float3 world, int k, __constant float4 *cascades, float4 light_right,
                                 float4 light_up, float4 light_fwd) {
    float3 rel = world - cascades[k].xyz;
    float inv_radius = 1.0f / cascades[k].w;
    float u = 0.5f + 0.5f * dot(rel, light_right.xyz) * inv_radius;
    float v = 0.5f - 0.5f * dot(rel, light_up.xyz) * inv_radius;
    float depth = (dot(world, light_fwd.xyz) - cascades[4 + k].y) * cascades[4 + k].z;
    return (float3)(u, v, depth);
}

#ifdef SHADOW_PCF16
/* 16-tap PCF on the raw cascade atlas: 4 x 4 depth comparisons 4 texels apart (a footprint like the ESM's). */
/* shadow_params = (ESM exponent c, PCF depth bias, 0, 0). */
static inline float sun_shadow(__read_only image2d_t atlas, int k, float3 ls, float4 shadow_params) {
    int n = get_image_width(atlas) / 4;
    int tx = (int)floor(ls.x * n), ty = (int)floor(ls.y * n);
    float lit = 0.0f;
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 4; ++i) {
            int2 texel = (int2)(k * n + clamp(tx + 4 * i - 6, 0, n - 1), clamp(ty + 4 * j - 6, 0, n - 1));
            lit += (ls.z - shadow_params.y <= read_imagef(atlas, texel).x) ? 1.0f : 0.0f;
        }
    return lit * (1.0f / 16.0f);
}
#else
/* ESM: one bilinear fetch of the blurred mean(exp(c * occluder depth)), times exp(-c * receiver depth). */
static inline float sun_shadow(__read_only image2d_t esm, sampler_t smp, int k, float3 ls, float4 shadow_params) {
    float texels = get_image_width(esm) / 4;
    float u = clamp(ls.x, 0.5f / texels, 1.0f - 0.5f / texels);
    float v = clamp(ls.y, 0.5f / texels, 1.0f - 0.5f / texels);
    float occluders = read_imagef(esm, smp, (float2)((k + u) * 0.25f, v)).x;
    return clamp(occluders * exp(-shadow_params.x * ls.z), 0.0f, 1.0f);
}
#endif

/* Point lights: lights[2i] = (position, radius), lights[2i + 1] = (colour, intensity); smooth windowed falloff,
 * exactly 0 beyond the radius (so culling lights by distance changes nothing). One body for both address spaces. */
#define POINT_LIGHTS_BODY \
    float3 sum = (float3)(0.0f); \
    for (int i = 0; i < num_lights; ++i) { \
        float4 pr = lights[2 * i], ci = lights[2 * i + 1]; \
        float3 d = world - pr.xyz; \
        float d2 = dot(d, d); \
        float window = clamp(1.0f - d2 / (pr.w * pr.w), 0.0f, 1.0f); \
        sum += ci.xyz * (ci.w * window * window / (1.0f + d2)); \
    } \
    return sum;

static inline float3 point_lights(float3 world, __constant float4 *lights, int num_lights) { POINT_LIGHTS_BODY }
static inline float3 point_lights_local(float3 world, __local float4 *lights, int num_lights) { POINT_LIGHTS_BODY }

/* Copy the lights whose sphere touches the box [lo, hi] to `out`, in order; returns how many (at most max_out). */
static inline int cull_lights(__local float4 *out, int max_out, __constant float4 *lights, int num_lights,
                              float3 lo, float3 hi) {
    int count = 0;
    for (int i = 0; i < num_lights && count < max_out; ++i) {
        float4 pr = lights[2 * i];
        float3 d = fmax(fmax(lo - pr.xyz, pr.xyz - hi), 0.0f);
        if (dot(d, d) < pr.w * pr.w) {
            out[2 * count] = pr;
            out[2 * count + 1] = lights[2 * i + 1];
            ++count;
        }
    }
    return count;
}

/* The talk's art-driven phase: a colour towards the sun and one away from it, isotropic otherwise. */
static inline float3 phase_gradient(float3 ray, float4 light_fwd, float4 phase_towards, float4 phase_away) {
    float cos_to_sun = -dot(normalize(ray), light_fwd.xyz);
    return mix(phase_away.xyz, phase_towards.xyz, 0.5f + 0.5f * cos_to_sun);
}

#endif
