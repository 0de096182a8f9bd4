// Rain (AC4 talk, "Rain drop system"): 3x3 clusters of drops around the camera, simulated in compute.
// State lives in fixed slots: drop i of cluster i / PER_CLUSTER, its splash drops in slots 6i .. 6i+5, so every
// write has one owner and results never depend on the order of work-items (no atomics, no append counter).
// pos.w > 0 means alive (drops: 1; splash drops: seconds left to live); vel.w is the mass.
//
// Compile-time switches (effects/rain.py): CULL 1 = frustum culling in the expansion (cluster, then particle);
// PER_CLUSTER drops per cluster (a multiple of 64, so one work-group never straddles two clusters).
#pragma OPENCL FP_CONTRACT OFF
#include "common/console_math.h"   // relaxed math (native_*) and 32-bit buffer offsets, as HLSL compiles

#ifndef CULL
#define CULL 0
#endif
#ifndef PER_CLUSTER
#define PER_CLUSTER 256
#endif

#define CLUSTER_M 16.0f
#define TOP_M 20.0f            // drops spawn just below the top of their cluster
#define SPAWN_BAND_M 2.0f
#define MAP_TEXEL_M 0.25f      // rain occlusion map: top-down occluder height over the 3x3 clusters
#define MAP_TEXELS 192         // 3 x CLUSTER_M / MAP_TEXEL_M
#define SPLASHES 6
#define SPLASH_LIFE_S 0.2f
#define SPLASH_SPEED 1.4f
#define SPLASH_MASS 0.3f
#define DRAG 0.6f
#define THICKNESS_M 0.5f       // screen-space collision: drop behind the depth buffer by less than this
#define DROP_WIDTH_M 0.01f
#define SPLASH_WIDTH_M 0.03f
#define DRIFT_M 6.0f           // wind drift of a drop over its fall (about 3.5 s at <= 1.7 m/s)
#define STREAK_S 0.016f        // drops are stretched along their velocity over this time (motion blur)

// Camera: eye (xyz), right, up, forward (world-space rows of the view matrix); tan = (tan_x, tan_y, near, far).
#define CAMERA_PARAMS float4 eye, float4 right, float4 up, float4 fwd, float4 tan, int2 screen
#define CAMERA_ARGS eye, right, up, fwd, tan, screen

static float3 to_view(float3 p, CAMERA_PARAMS)
{
    float3 d = p - eye.xyz;
    return (float3)(d.x * right.x + d.y * right.y + d.z * right.z, d.x * up.x + d.y * up.y + d.z * up.z,
                    d.x * fwd.x + d.y * fwd.y + d.z * fwd.z);
}

// Region covered by the 3x3 clusters: origin (x, z) of the south-west cluster.
static float2 region_origin(float2 camera_cell)
{
    return (camera_cell - 1.0f) * CLUSTER_M;
}

// Slot group `cluster` (0..8) owns the absolute cluster cells congruent to (cluster % 3, cluster / 3) modulo 3:
// exactly one of them lies in the 3x3 region around any camera cell, and a drop wrapped across the region (+-3
// cells) stays in a cell of its group, so a moving camera re-centres the clusters without moving any slot.
static float2 cluster_origin(int cluster, float2 camera_cell)
{
    int2 base = convert_int2(camera_cell) - 1;
    int2 want = (int2)(cluster % 3, cluster / 3);
    int2 cell = base + ((want - base) % 3 + 3) % 3;
    return convert_float2(cell) * CLUSTER_M;
}

static float occluder_height(read_only image2d_t rain_map, float2 origin, float x, float z)
{
    int2 t = (int2)((int)floor((x - origin.x) / MAP_TEXEL_M), (int)floor((z - origin.y) / MAP_TEXEL_M));
    // loads have no addressing mode: keep the texel inside the map even when rounding lands on its far edge
    return read_imagef(rain_map, clamp(t, (int2)(0, 0), (int2)(MAP_TEXELS - 1, MAP_TEXELS - 1))).x;
}

// Pass "spawn": a dead drop slot is re-born with probability `rate` at a random position on top of its cluster,
// unless the rain map says geometry reaches that high there. Randoms come from a pre-computed buffer.
__kernel __attribute__((reqd_work_group_size(64, 1, 1)))
void rain_spawn(__global float4 *pos, __global float4 *vel, __global const float4 *randoms, int random_count,
                read_only image2d_t rain_map, float2 camera_cell, float4 wind, float rate, int frame)
{
    int i = GLOBAL_ID(0);
    if (AT(pos, i).w > 0.0f)
        return;
    float4 r = AT(randoms, (i * 7 + frame * 131) % random_count);
    if (r.w >= rate)
        return;
    float2 origin = region_origin(camera_cell), corner = cluster_origin(i / PER_CLUSTER, camera_cell);
    float x = corner.x + r.x * CLUSTER_M;
    float z = corner.y + r.y * CLUSTER_M;
    float y = TOP_M - r.z * SPAWN_BAND_M;
    float map_x = fmin(x, origin.x + 3.0f * CLUSTER_M - MAP_TEXEL_M);
    float map_z = fmin(z, origin.y + 3.0f * CLUSTER_M - MAP_TEXEL_M);
    if (occluder_height(rain_map, origin, map_x, map_z) >= y)
        return;
    AT(pos, i) = (float4)(x, y, z, 1.0f);
    AT(vel, i) = (float4)(wind.x, -6.0f - 2.0f * r.z, wind.z, 0.8f + 0.4f * r.x);
}

// Keep a drop within half the region (24 m) of the centre of the cell its slot group owns, toroidally: when the
// camera moves a cluster, the group's cell jumps 3 cells and its drops jump with it; a drop that drifts out of its
// cell with the wind stays next to that cell (the expansion's cluster test allows for the drift).
static float3 wrap_to_cluster(float3 p, float2 corner)
{
    float span = 3.0f * CLUSTER_M;
    float cx = corner.x + 0.5f * CLUSTER_M, cz = corner.y + 0.5f * CLUSTER_M;
    if (p.x < cx - 0.5f * span) p.x += span;
    if (p.x >= cx + 0.5f * span) p.x -= span;
    if (p.z < cz - 0.5f * span) p.z += span;
    if (p.z >= cz + 0.5f * span) p.z -= span;
    return p;
}

// Pass "update": integrate drops (gravity, wind drag over mass), wrap them to their cluster around the camera,
// and test them against the depth buffer: a drop just behind the visible surface hit it and becomes 6 wider
// splash drops that live SPLASH_LIFE_S; a drop that did not, but is under the rain map's occluder height, dies
// without a splash (off-screen or hidden surfaces). Splash drops fall and fade.
__kernel __attribute__((reqd_work_group_size(64, 1, 1)))
void rain_update(__global float4 *pos, __global float4 *vel, __global float4 *spos, __global float4 *svel,
                 __global const float4 *randoms, int random_count, read_only image2d_t rain_map,
                 read_only image2d_t depth, float2 camera_cell, float4 wind, float dt, int frame, CAMERA_PARAMS)
{
    int i = GLOBAL_ID(0);
    for (int k = 0; k < SPLASHES; ++k) {
        int j = i * SPLASHES + k;
        float4 sp = AT(spos, j);
        if (sp.w <= 0.0f)
            continue;
        float4 sv = AT(svel, j);
        sv.y = sv.y - 9.81f * dt;
        sp.xyz = sp.xyz + sv.xyz * dt;
        sp.w = sp.w - dt;
        AT(spos, j) = sp.w > 0.0f ? sp : (float4)(0.0f);
        AT(svel, j) = sv;
    }
    float4 p = AT(pos, i), v = AT(vel, i);
    if (p.w <= 0.0f)
        return;
    float drag = CM_DIV(DRAG, v.w);
    v.x = v.x + (wind.x - v.x) * drag * dt;
    v.y = v.y + ((wind.y - v.y) * drag - 9.81f) * dt;
    v.z = v.z + (wind.z - v.z) * drag * dt;
    float2 origin = region_origin(camera_cell);
    p.xyz = wrap_to_cluster(p.xyz + v.xyz * dt, cluster_origin(i / PER_CLUSTER, camera_cell));
    AT(vel, i) = v;
    float3 c = to_view(p.xyz, CAMERA_ARGS);
    int hit = 0;
    float scene_z = 0.0f;
    if (c.z > tan.z) {
        float sx = (CM_DIV(c.x, c.z * tan.x) * 0.5f + 0.5f) * (float)screen.x;
        float sy = (0.5f - CM_DIV(c.y, c.z * tan.y) * 0.5f) * (float)screen.y;
        if (sx >= 0.0f && sy >= 0.0f && sx < (float)screen.x && sy < (float)screen.y) {
            scene_z = read_imagef(depth, (int2)((int)sx, (int)sy)).x;
            hit = c.z > scene_z && c.z - scene_z < THICKNESS_M;
        }
    }
    if (!hit) {
        // not visible or not touching the visible surface: occluders of the rain map stop it without a splash
        AT(pos, i) = p.y < occluder_height(rain_map, origin, p.x, p.z) ? (float4)(0.0f) : p;
        return;
    }
    // Splash at the visible surface point behind the drop: pull the drop along its view ray to the depth.
    float3 at = eye.xyz + (p.xyz - eye.xyz) * CM_DIV(scene_z, c.z);
    float4 r = AT(randoms, (i * 13 + frame * 71 + 5) % random_count);
    float cs = r.x * 2.0f - 1.0f, sn = CM_SQRT(1.0f - cs * cs);
    // six directions 60 degrees apart, rotated by a random angle (cos cs, sin sn)
    const float cos60[SPLASHES] = {1.0f, 0.5f, -0.5f, -1.0f, -0.5f, 0.5f};
    const float sin60[SPLASHES] = {0.0f, 0.8660254f, 0.8660254f, 0.0f, -0.8660254f, -0.8660254f};
    for (int k = 0; k < SPLASHES; ++k) {
        float ca = cos60[k], sa = sin60[k];
        float dx = ca * cs - sa * sn, dz = sa * cs + ca * sn;
        float speed = SPLASH_SPEED * (0.6f + 0.4f * r.y);
        AT(spos, i * SPLASHES + k) = (float4)(at + (float3)(0.0f, 0.02f, 0.0f), SPLASH_LIFE_S * (0.5f + 0.5f * r.z));
        AT(svel, i * SPLASHES + k) = (float4)(dx * speed, 1.2f * speed, dz * speed, SPLASH_MASS);
    }
    AT(pos, i) = (float4)(0.0f);
}

// Is the sphere (centre in view space, radius) inside the view frustum?
static int sphere_visible(float3 c, float radius, float4 tan)
{
    if (c.z + radius < tan.z || c.z - radius > tan.w)
        return 0;
    float kx = CM_SQRT(1.0f + tan.x * tan.x), ky = CM_SQRT(1.0f + tan.y * tan.y);
    return fabs(c.x) - c.z * tan.x <= radius * kx && fabs(c.y) - c.z * tan.y <= radius * ky;
}

// Pass "expand": points to sprite quads (4 vertices, world space, w = particle kind) in a vertex buffer, the
// compute version of the talk's geometry shader. With CULL, whole groups of a cluster outside the frustum and
// single particles outside it write nothing (the vertex buffer starts zeroed: degenerate quads).
__kernel __attribute__((reqd_work_group_size(64, 1, 1)))
void rain_expand(__global const float4 *pos, __global const float4 *vel, __global const float4 *spos,
                 __global const float4 *svel, __global float4 *verts, int drop_count, float2 camera_cell,
                 CAMERA_PARAMS)
{
    int g = GLOBAL_ID(0);
    int splash = g >= drop_count;
    int slot = splash ? g - drop_count : g;
    int cluster = (splash ? slot / SPLASHES : slot) / PER_CLUSTER;
#if CULL
    // Cluster test first: uniform over the work-group (a group never straddles two clusters).
    float2 corner = cluster_origin(cluster, camera_cell);
    float3 centre = (float3)(corner.x + 0.5f * CLUSTER_M, 0.5f * TOP_M, corner.y + 0.5f * CLUSTER_M);
    // drops drift with the wind out of their cell during their life: the sphere covers that drift
    float cluster_radius = 0.5f * CM_SQRT(2.0f * CLUSTER_M * CLUSTER_M + TOP_M * TOP_M) + DRIFT_M;
    if (!sphere_visible(to_view(centre, CAMERA_ARGS), cluster_radius, tan))
        return;
#endif
    // LLVM folds this per-lane choice of buffer into one load through a selected 64-bit pointer (v_cndmask of the
    // two bases, v_addc for the offset): the one 64-bit address left in the relaxed build (tests/test_effects_relaxed)
    float4 p = splash ? AT(spos, slot) : AT(pos, slot);
    if (p.w <= 0.0f)
        return;
    float3 v = (splash ? AT(svel, slot) : AT(vel, slot)).xyz;
    float3 streak = v * STREAK_S;
    float width = splash ? SPLASH_WIDTH_M : DROP_WIDTH_M;
#if CULL
    float3 c = to_view(p.xyz, CAMERA_ARGS);
    float reach = CM_SQRT(streak.x * streak.x + streak.y * streak.y + streak.z * streak.z) + width;
    if (!sphere_visible(c, reach, tan))
        return;
#endif
    float3 to_eye = eye.xyz - p.xyz;
    float3 side = (float3)(streak.y * to_eye.z - streak.z * to_eye.y, streak.z * to_eye.x - streak.x * to_eye.z,
                           streak.x * to_eye.y - streak.y * to_eye.x);
    float len = CM_SQRT(side.x * side.x + side.y * side.y + side.z * side.z);
    side = len > 0.0f ? side * CM_DIV(width, len) : (float3)(width, 0.0f, 0.0f);
    float kind = splash ? 2.0f : 1.0f;
    AT(verts, g * 4 + 0) = (float4)(p.xyz - side, kind);
    AT(verts, g * 4 + 1) = (float4)(p.xyz + side, kind);
    AT(verts, g * 4 + 2) = (float4)(p.xyz + streak + side, kind);
    AT(verts, g * 4 + 3) = (float4)(p.xyz + streak - side, kind);
}
