// Deferred normalized irradiance probes (AC4 talk, "Deferred Normalized Irradiance Probes").
// Bake (offline in the game, cached on disk here): gi_capture renders a low-resolution cubemap of one bounce of
// unit-intensity sunlight per probe and time of day over a 2.5D height field; gi_convolve projects each cubemap on
// the irradiance basis and writes it normalised into the sector textures. Runtime (per frame): gi_runtime
// blends two key-framed hours, de-normalises by the weather's light colour, fades out with height above the
// probe, adds the sky's ambient cube and applies AO.
//
// Compile-time switches (effects/gi.py):
//   BASIS        4: three up-tilted HL2 vectors + one "wrap-around" down vector (the talk); 6: cubemap basis
//   FETCH_LOAD   0: read probe textures with a bilinear sampler (Sample); 1: integer loads + manual bilinear
//   DX9_SAMPLERS 1: one sampler argument per texture fetch, as a DX9 port would bind them (SGPR cost)
//   CUBE         capture resolution (texels per cubemap face edge)
//   STEPS        height-field march steps of STEP_M metres for the capture rays
#pragma OPENCL FP_CONTRACT OFF
#include "common/console_math.h"   // the runtime: relaxed math (native_*) and 32-bit offsets, as HLSL compiles

#ifndef BASIS
#define BASIS 4
#endif
#ifndef FETCH_LOAD
#define FETCH_LOAD 0
#endif
#ifndef DX9_SAMPLERS
#define DX9_SAMPLERS 0
#endif
#ifndef CUBE
#define CUBE 8
#endif
#ifndef STEPS
#define STEPS 48
#endif

#define PROBES 16           // probes per sector edge
#define SPACING_M 2.0f      // probe spacing
#define HOURS 8             // key-framed times of day
#define CELL_M 0.5f         // height-field cell
#define STEP_M 0.5f
#define SUN_STEPS 24
#define SUN_STEP_M 1.0f
#define TOP_M 40.0f         // nothing is higher: rays above it going up see sky
#define NORM_SCALE 2.0f     // stored texel = irradiance x NORM_SCALE (unorm8)
#define PI_F 3.14159265f

// Direction through texel (tx, ty) of cubemap face f (+X, -X, +Y, -Y, +Z, -Z; z is up), not normalised.
static float3 cube_dir(int face, int tx, int ty)
{
    float u = ((float)tx + 0.5f) / (float)CUBE * 2.0f - 1.0f;
    float v = ((float)ty + 0.5f) / (float)CUBE * 2.0f - 1.0f;
    switch (face) {
    case 0: return (float3)(1.0f, -u, -v);
    case 1: return (float3)(-1.0f, u, -v);
    case 2: return (float3)(u, 1.0f, -v);
    case 3: return (float3)(-u, -1.0f, -v);
    case 4: return (float3)(u, v, 1.0f);
    default: return (float3)(u, -v, -1.0f);
    }
}

static float3 normalize_exact(float3 d)
{
    float len = sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
    return d / len;
}

static float height_at(__global const float *heights, int2 world_cells, float2 q)
{
    int cx = (int)floor(q.x / CELL_M), cy = (int)floor(q.y / CELL_M);
    if (cx < 0 || cy < 0 || cx >= world_cells.x || cy >= world_cells.y)
        return -1.0f;    // outside the loaded world: nothing there
    return heights[cy * world_cells.x + cx];
}

static float sun_visibility(__global const float *heights, int2 world_cells, float3 p, float3 sun)
{
    if (sun.z <= 0.0f)
        return 0.0f;
    for (int k = 1; k <= SUN_STEPS; ++k) {
        float3 q = p + sun * ((float)k * SUN_STEP_M);
        if (q.z > TOP_M)
            return 1.0f;
        if (q.z < height_at(heights, world_cells, q.xy))
            return 0.0f;
    }
    return 1.0f;
}

// Pass "capture": one work-item per (probe, hour, face, texel); radiance of the first height-field hit lit by a
// unit-intensity sun (sky = 0: sky light is added at runtime from the ambient cube).
__kernel __attribute__((reqd_work_group_size(64, 1, 1)))
void gi_capture(__global const float *heights, __global const float4 *albedo, __global const float4 *probes,
                __global const float4 *sun_dirs, __global float4 *capture, int2 world_cells, int probe_count)
{
    int i = get_global_id(0);
    int texel = i % (CUBE * CUBE), face = (i / (CUBE * CUBE)) % 6;
    int hour = (i / (6 * CUBE * CUBE)) % HOURS, probe = i / (HOURS * 6 * CUBE * CUBE);
    if (probe >= probe_count)
        return;
    float3 o = probes[probe].xyz;
    float3 w = normalize_exact(cube_dir(face, texel % CUBE, texel / CUBE));
    float3 sun = sun_dirs[hour].xyz;
    float3 radiance = (float3)(0.0f);
    int2 prev = convert_int2(floor(o.xy / CELL_M));
    float3 prev_q = o;
    for (int k = 1; k <= STEPS; ++k) {
        float3 q = o + w * ((float)k * STEP_M);
        int2 cell = convert_int2(floor(q.xy / CELL_M));
        if (q.z > TOP_M && w.z > 0.0f)
            break;
        float h = height_at(heights, world_cells, q.xy);
        if (h < 0.0f)
            break;
        if (q.z < h) {
            float3 n = (float3)(0.0f, 0.0f, 1.0f);
            if (prev.x != cell.x)
                n = (float3)(w.x > 0.0f ? -1.0f : 1.0f, 0.0f, 0.0f);
            else if (prev.y != cell.y)
                n = (float3)(0.0f, w.y > 0.0f ? -1.0f : 1.0f, 0.0f);
            float ndl = fmax(0.0f, n.x * sun.x + n.y * sun.y + n.z * sun.z);
            float3 p = n.z > 0.0f ? (float3)(q.x, q.y, h + 0.3f) : (float3)(prev_q.x, prev_q.y, q.z);
            float vis = ndl > 0.0f ? sun_visibility(heights, world_cells, p, sun) : 0.0f;
            radiance = albedo[cell.y * world_cells.x + cell.x].xyz * (ndl * vis);
            break;
        }
        prev = cell;
        prev_q = q;
    }
    capture[i] = (float4)(radiance, 0.0f);
}

static float3 basis_vector(int b)
{
#if BASIS == 4
    // Far Cry 3 / AC4: three vectors tilted up (Half-Life 2 basis), one wrap-around vector pointing down.
    switch (b) {
    case 0: return (float3)(0.81649658f, 0.0f, 0.57735027f);
    case 1: return (float3)(-0.40824829f, 0.70710678f, 0.57735027f);
    case 2: return (float3)(-0.40824829f, -0.70710678f, 0.57735027f);
    default: return (float3)(0.0f, 0.0f, -1.0f);
    }
#else
    switch (b) {
    case 0: return (float3)(1.0f, 0.0f, 0.0f);
    case 1: return (float3)(-1.0f, 0.0f, 0.0f);
    case 2: return (float3)(0.0f, 1.0f, 0.0f);
    case 3: return (float3)(0.0f, -1.0f, 0.0f);
    case 4: return (float3)(0.0f, 0.0f, 1.0f);
    default: return (float3)(0.0f, 0.0f, -1.0f);
    }
#endif
}

// Pass "convolve": one work-item per (probe, hour). Cosine-weighted irradiance of the captured cube for every
// basis vector, written normalised as unorm8 into the sector textures (layout: docs/effects-ssr-gi-rain.md):
// texel x = colour * 16 + probe x, y = hour * 16 + probe y, channel = basis vector (basis 4-5 in the second
// texture set for the cubemap basis). Sectors sit side by side: 5 x 48 by 5 x 128 texels for 25 sectors.
__kernel __attribute__((reqd_work_group_size(64, 1, 1)))
void gi_convolve(__global const float4 *capture, __global uchar *tex0, __global uchar *tex1, int sectors_x,
                 int probe_count)
{
    int i = get_global_id(0);
    int hour = i % HOURS, probe = i / HOURS;
    if (probe >= probe_count)
        return;
    float3 acc[BASIS];
    for (int b = 0; b < BASIS; ++b)
        acc[b] = (float3)(0.0f);
    int base = (probe * HOURS + hour) * 6 * CUBE * CUBE;
    for (int t = 0; t < 6 * CUBE * CUBE; ++t) {
        int face = t / (CUBE * CUBE), texel = t % (CUBE * CUBE);
        float3 d = cube_dir(face, texel % CUBE, texel / CUBE);
        float len2 = d.x * d.x + d.y * d.y + d.z * d.z;
        float len = sqrt(len2);
        float solid_angle = 4.0f / ((float)(CUBE * CUBE) * len2 * len);
        float3 w = d / len;
        float3 radiance = capture[base + t].xyz;
        for (int b = 0; b < BASIS; ++b) {
            float3 bv = basis_vector(b);
            float c = fmax(0.0f, bv.x * w.x + bv.y * w.y + bv.z * w.z);
            acc[b] += radiance * (c * solid_angle);
        }
    }
    int sector = probe / (PROBES * PROBES), slot = probe % (PROBES * PROBES);
    int sx = sector % sectors_x, sy = sector / sectors_x;
    int row_texels = sectors_x * 3 * PROBES;
    for (int c = 0; c < 3; ++c) {
        int x = sx * 3 * PROBES + c * PROBES + slot % PROBES;
        int y = sy * HOURS * PROBES + hour * PROBES + slot / PROBES;
        for (int b = 0; b < BASIS; ++b) {
            float e = (c == 0 ? acc[b].x : c == 1 ? acc[b].y : acc[b].z) / PI_F * NORM_SCALE;
            uchar v = convert_uchar_sat_rte(e * 255.0f);
            if (b < 4)
                tex0[(y * row_texels + x) * 4 + b] = v;
            else
                tex1[(y * row_texels + x) * 4 + b - 4] = v;
        }
    }
}

// ------------------------------------------------------------------ runtime
#if DX9_SAMPLERS
// DX9 ports bind one sampler state per texture fetch: R/G/B x hour 0/1, the second cubemap texture, heights.
#define SAMPLER_PARAMS sampler_t s0, sampler_t s1, sampler_t s2, sampler_t s3, sampler_t s4, sampler_t s5, \
    sampler_t s6, sampler_t s7, sampler_t s8
#define SAMPLER(i) s##i
#else
#define SAMPLER_PARAMS sampler_t smp
#define SAMPLER(i) smp
#endif

#if FETCH_LOAD
// Manual bilinear filter of 2x2 integer loads; `base` is the texel of probe (0, 0) of this colour/hour block.
static float4 fetch_load(read_only image2d_t img, int2 base, float2 uv)
{
    float2 f0 = floor(uv);
    float2 f = uv - f0;
    int2 i0 = convert_int2(f0), i1 = min(i0 + 1, PROBES - 1);
    float4 a = read_imagef(img, base + (int2)(i0.x, i0.y));
    float4 b = read_imagef(img, base + (int2)(i1.x, i0.y));
    float4 c = read_imagef(img, base + (int2)(i0.x, i1.y));
    float4 d = read_imagef(img, base + (int2)(i1.x, i1.y));
    float4 top = a + (b - a) * f.x, bottom = c + (d - c) * f.x;
    return top + (bottom - top) * f.y;
}
#define FETCH(img, smp, base, uv) fetch_load(img, base, uv)
#else
// Hardware bilinear filter: unnormalised coordinates, texel centres at +0.5.
#define FETCH(img, smp, base, uv) read_imagef(img, smp, convert_float2(base) + (uv) + 0.5f)
#endif

static float dot3(float3 a, float3 b)
{
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

// Irradiance of one colour channel for normal n from its basis values (e0 = basis 0-3, e1 = basis 4-5).
static float reconstruct(float4 e0, float4 e1, float3 n)
{
#if BASIS == 4
    float w0 = fmax(0.0f, dot3(basis_vector(0), n)), w1 = fmax(0.0f, dot3(basis_vector(1), n));
    float w2 = fmax(0.0f, dot3(basis_vector(2), n)), w3 = fmax(0.0f, dot3(basis_vector(3), n));
    float ws = w0 + w1 + w2 + w3;
    float r = e0.x * w0 + e0.y * w1 + e0.z * w2 + e0.w * w3;
    return ws > 0.0f ? CM_DIV(r, ws) : 0.0f;
#else
    float3 n2 = n * n;
    float x = n.x > 0.0f ? e0.x : e0.y, y = n.y > 0.0f ? e0.z : e0.w, z = n.z > 0.0f ? e1.x : e1.y;
    return x * n2.x + y * n2.y + z * n2.z;
#endif
}

// One colour channel: fetch hour 0 and hour 1 (sampler states sa, sb; sc, sd for the second cubemap texture),
// blend the key frames, reconstruct for the normal.
#if BASIS == 6
#define SECOND(sc, sd) float4 c0 = FETCH(irr1, sc, b0, uv), c1 = FETCH(irr1, sd, b1, uv); \
                       float4 k1 = c0 + (c1 - c0) * blend.z;
#else
#define SECOND(sc, sd) float4 k1 = (float4)(0.0f);
#endif
#define COLOUR(out, c, sa, sb, sc, sd) { \
        int2 b0 = tex + (int2)((c) * PROBES, h0 * PROBES), b1 = tex + (int2)((c) * PROBES, h1 * PROBES); \
        float4 a0 = FETCH(irr0, sa, b0, uv), a1 = FETCH(irr0, sb, b1, uv); \
        float4 k0 = a0 + (a1 - a0) * blend.z; \
        SECOND(sc, sd) \
        out = reconstruct(k0, k1, n); }

// Pass "runtime": the ambient shader of one pixel of the G-buffer. irr0/irr1 are the sector texture atlases
// (irr1 holds basis 4-5 of the cubemap basis; bound but unused for BASIS 4), heights the probe placement heights
// (16 x 16 per sector). light = weather preset's sun colour x intensity at this time; blend = (hour0, hour1,
// fraction, 0); cube = sky ambient cube (+x, -x, +y, -y, +z, -z).
__kernel __attribute__((reqd_work_group_size(8, 8, 1)))
void gi_runtime(read_only image2d_t pos_ao, read_only image2d_t normal_shadow, read_only image2d_t albedo,
                read_only image2d_t irr0, read_only image2d_t irr1, read_only image2d_t heights, SAMPLER_PARAMS,
                __constant float4 *cube, write_only image2d_t lit, __global half *bounce,
                float4 light, float4 sun, float4 blend, int2 screen, float sector_m)
{
    int x = GLOBAL_ID(0), y = GLOBAL_ID(1);
    if (x >= screen.x || y >= screen.y)
        return;
    float4 pa = read_imagef(pos_ao, (int2)(x, y));
    float4 ns = read_imagef(normal_shadow, (int2)(x, y));
    float3 n = ns.xyz;
    float3 alb = read_imagef(albedo, (int2)(x, y)).xyz;
    int idx = y * screen.x + x;
    if (n.x == 0.0f && n.y == 0.0f && n.z == 0.0f) {    // sky
        write_imagef(lit, (int2)(x, y), (float4)(alb, 1.0f));
        STORE_HALF4(bounce, idx, (float4)(0.0f));
        return;
    }
    int2 sector = convert_int2(floor(pa.xy * CM_RCP(sector_m)));   // 32 m: the reciprocal is exact
    float2 uv = clamp((pa.xy - convert_float2(sector) * sector_m) * (1.0f / SPACING_M) - 0.5f, 0.0f,
                      (float)(PROBES - 1));
    int h0 = (int)blend.x, h1 = (int)blend.y;
    int2 tex = (int2)(sector.x * 3 * PROBES, sector.y * HOURS * PROBES);
    float er, eg, eb;
    COLOUR(er, 0, SAMPLER(0), SAMPLER(1), SAMPLER(6), SAMPLER(7))
    COLOUR(eg, 1, SAMPLER(2), SAMPLER(3), SAMPLER(6), SAMPLER(7))
    COLOUR(eb, 2, SAMPLER(4), SAMPLER(5), SAMPLER(6), SAMPLER(7))
    float3 e = (float3)(er, eg, eb);
    float probe_h = FETCH(heights, SAMPLER(8), sector * PROBES, uv).x;
    float fade = clamp(1.0f - (fabs(pa.z - probe_h) - 2.0f) / 4.0f, 0.0f, 1.0f);
    float3 gi = e * (light.xyz * (light.w / NORM_SCALE)) * fade;
    float3 n2 = n * n;
    // LLVM folds the per-lane choice of cube face into one load through a selected offset, which it widens to a
    // 64-bit shift (v_lshl_b64): the one 64-bit address left in the relaxed build (tests/test_effects_relaxed)
    float3 sky = (n.x > 0.0f ? AT_CONST(cube, 0) : AT_CONST(cube, 1)).xyz * n2.x
               + (n.y > 0.0f ? AT_CONST(cube, 2) : AT_CONST(cube, 3)).xyz * n2.y
               + (n.z > 0.0f ? AT_CONST(cube, 4) : AT_CONST(cube, 5)).xyz * n2.z;
    float ndl = fmax(0.0f, n.x * sun.x + n.y * sun.y + n.z * sun.z);
    float3 direct = light.xyz * (light.w * ndl * ns.w);
    write_imagef(lit, (int2)(x, y), (float4)(alb * (direct + (gi + sky) * pa.w), 1.0f));   // R11G11B10F
    STORE_HALF4(bounce, idx, (float4)(gi, fade));                                            // RGBA16F
}
