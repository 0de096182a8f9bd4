// Screen-space reflections (AC4 talk, "Screenspace reflections"): every pass of the effect as OpenCL C.
// Inputs are half-resolution images (depth R32F = view-space z in metres, normal+gloss RGBA16F in view space,
// colour RGBA16F with reflectivity in alpha); outputs are RGBA16F buffers (vstore_half4). Positions are precise pixel centres, so
// textures are read with integer-coordinate loads (read_imagef(img, int2)), the talk's Load-over-Sample advice.
//
// Compile-time switches (set by effects/ssr.py):
//   EARLY_OUT   1: a work-group whose 8x8 mask tile is empty writes zeros and leaves (the talk's group early-out)
//   HIZ         1: the raymarch skips segments with a min/max depth pyramid (the talk's first implementation)
//   MAX_STEPS   steps of the final march; the mask rays take MAX_STEPS/4 steps 4x as long
//   HIZ_LEVELS  levels 1..HIZ_LEVELS of the pyramid exist (level l cell = 2^l half-res pixels)
// Floating point is written so that numpy float32 can repeat it operation by operation: no contraction. Divides,
// square roots and exp go through common/console_math.h (native_* in the relaxed build); buffers are addressed
// through 32-bit offsets (AT) and work-items by 32-bit ids (GLOBAL_ID).
#pragma OPENCL FP_CONTRACT OFF
#include "../common/console_math.h"

#ifndef EARLY_OUT
#define EARLY_OUT 1
#endif
#ifndef HIZ
#define HIZ 0
#endif
#ifndef MAX_STEPS
#define MAX_STEPS 48
#endif
#ifndef HIZ_LEVELS
#define HIZ_LEVELS 5
#endif

#define TILE 8             // mask tile (half-res pixels) = one raymarch work-group
#define BLOCK 64           // mask block: 64 coarse rays per 64x64 half-res pixels
#define STEP_PX 2.0f       // final march step: two half-res pixels (~4 full-res pixels)
#define COARSE 4           // mask rays: 4x step, 4x tolerance
#define REFL_MIN 0.05f     // below this reflectivity no ray is traced
#define SKY_Z 1000.0f      // depth at or beyond this is sky

typedef struct {
    float tan_x, tan_y;    // tan(half field of view) horizontally / vertically
    float max_dist_m;      // ray length in view space
    float thickness_m;     // depth tolerance of a hit (scaled by COARSE for mask rays)
    float near_m;
    int width, height;     // half-resolution size
    int pad;
} SsrCamera;

// Kernels take the camera as plain scalars (launch records carry numbers and vectors, not structs).
#define CAM_PARAMS float4 camf, float near_m, int2 half_size
#define CAM_UNPACK SsrCamera cam = {camf.x, camf.y, camf.z, camf.w, near_m, half_size.x, half_size.y, 0}

typedef struct {
    float2 s0, d;          // screen start (pixels) and start-to-end vector
    float iz0, diz;        // 1/z at the start and its change to the end (perspective-correct depth)
    float dt;              // parameter step per march step
    int kmax;              // number of steps inside the ray's length and MAX_STEPS
} Ray;

static float3 view_pos(float px, float py, float z, SsrCamera cam)
{
    float nx = CM_DIV(px, (float)cam.width) * 2.0f - 1.0f;
    float ny = 1.0f - CM_DIV(py, (float)cam.height) * 2.0f;
    return (float3)(nx * cam.tan_x * z, ny * cam.tan_y * z, z);
}

static float2 project(float3 p, SsrCamera cam)
{
    float sx = (CM_DIV(p.x, p.z * cam.tan_x) * 0.5f + 0.5f) * (float)cam.width;
    float sy = (0.5f - CM_DIV(p.y, p.z * cam.tan_y) * 0.5f) * (float)cam.height;
    return (float2)(sx, sy);
}

// Build the screen-space ray of pixel (x, y); returns 0 when no ray is traced (sky, not reflective).
static int make_ray(read_only image2d_t depth, read_only image2d_t normal, read_only image2d_t colour,
                    int x, int y, SsrCamera cam, float step_px, int max_steps, Ray *ray)
{
    float z = read_imagef(depth, (int2)(x, y)).x;
    float refl = read_imagef(colour, (int2)(x, y)).w;
    if (z >= SKY_Z || refl < REFL_MIN)
        return 0;
    float3 n = read_imagef(normal, (int2)(x, y)).xyz;
    float3 p = view_pos((float)x + 0.5f, (float)y + 0.5f, z, cam);
    float3 v = CM_DIV(p, CM_SQRT(p.x * p.x + p.y * p.y + p.z * p.z));
    float vn = v.x * n.x + v.y * n.y + v.z * n.z;
    float3 r = v - n * (2.0f * vn);
    float len_m = cam.max_dist_m;
    float zend = p.z + r.z * len_m;
    if (zend < cam.near_m)
        len_m = CM_DIV(cam.near_m - p.z, r.z) * 0.99f;
    float3 q = p + r * len_m;
    float2 s0 = project(p, cam);
    float2 s1 = project(q, cam);
    float2 d = s1 - s0;
    float major = fmax(fabs(d.x), fabs(d.y));
    if (major < step_px)
        return 0;
    ray->s0 = s0;
    ray->d = d;
    ray->iz0 = CM_RCP(p.z);
    ray->diz = CM_RCP(q.z) - ray->iz0;
    ray->dt = CM_DIV(step_px, major);
    ray->kmax = min(max_steps, (int)CM_DIV(major, step_px));
    return 1;
}

static float2 ray_screen(const Ray *ray, float k)
{
    float t = k * ray->dt;
    return ray->s0 + ray->d * t;
}

static float ray_depth(const Ray *ray, float k)
{
    float t = k * ray->dt;
    return CM_RCP(ray->iz0 + ray->diz * t);
}

static int on_screen(float2 s, SsrCamera cam)
{
    return s.x >= 0.0f && s.y >= 0.0f && s.x < (float)cam.width && s.y < (float)cam.height;
}

// Hit test at (fractional) step k: the ray is behind the depth sample, by less than the tolerance.
static int hit_at(read_only image2d_t depth, const Ray *ray, float k, float tol_m)
{
    float2 s = ray_screen(ray, k);
    float scene_z = read_imagef(depth, convert_int2(floor(s))).x;
    float diff = ray_depth(ray, k) - scene_z;
    return diff > 0.0f && diff < tol_m;
}

// The talk's final loop: fixed-length steps, then one half step back to refine. Returns the hit step or 0.
static float march_linear(read_only image2d_t depth, const Ray *ray, SsrCamera cam, float tol_m)
{
    for (int k = 1; k <= ray->kmax; ++k) {
        if (!on_screen(ray_screen(ray, (float)k), cam))
            return 0.0f;
        if (hit_at(depth, ray, (float)k, tol_m))
            return hit_at(depth, ray, (float)k - 0.5f, tol_m) ? (float)k - 0.5f : (float)k;
    }
    return 0.0f;
}

// Row of pyramid level `level` in the Hi-Z atlas (levels stacked from level 1).
static int hiz_y(int level, SsrCamera cam)
{
    int y = 0;
    for (int l = 1; l < level; ++l)
        y += (cam.height + (1 << l) - 1) >> l;
    return y;
}

#if HIZ
// The pyramid is one R32F atlas: level l (1..HIZ_LEVELS) at rows hiz_y(l), x from 0; the min plane on top, the
// max plane below it at row offset hiz_y(HIZ_LEVELS + 1). Returns min in .x, max in .y of the (at most 2x2)
// cells at `level` that overlap the pixel box [b0, b1].
static float2 hiz_region(read_only image2d_t hiz, int2 b0, int2 b1, int level, SsrCamera cam)
{
    int2 c0 = b0 >> level, c1 = b1 >> level;
    int y0 = hiz_y(level, cam), ymax = hiz_y(HIZ_LEVELS + 1, cam);
    float zmin = INFINITY, zmax = -INFINITY;
    for (int t = 0; t < 4; ++t) {
        int2 c = (int2)((t & 1) ? c1.x : c0.x, (t >> 1) ? c1.y : c0.y);
        zmin = fmin(zmin, read_imagef(hiz, (int2)(c.x, y0 + c.y)).x);
        zmax = fmax(zmax, read_imagef(hiz, (int2)(c.x, ymax + y0 + c.y)).x);
    }
    return (float2)(zmin, zmax);
}

// Can the segment of steps k+1 .. k+n hit anything? Only if the ray's depth range overlaps the pyramid's
// [min, max + tol] over a box that holds every sample pixel. Equal output to march_linear by construction.
static int segment_may_hit(read_only image2d_t hiz, const Ray *ray, int k, int n, SsrCamera cam, float tol_m)
{
    float2 sa = ray_screen(ray, (float)(k + 1)), sb = ray_screen(ray, (float)(k + n));
    if (!on_screen(sa, cam) || !on_screen(sb, cam))
        return 1;
    int2 pa = convert_int2(floor(sa)), pb = convert_int2(floor(sb));
    int2 b0 = min(pa, pb), b1 = max(pa, pb);
    int extent = max(b1.x - b0.x, b1.y - b0.y) + 1;
    int level = 1;
    while ((1 << level) < extent)
        ++level;
    if (level > HIZ_LEVELS)
        return 1;
    float2 mm = hiz_region(hiz, b0, b1, level, cam);
    float za = ray_depth(ray, (float)(k + 1)), zb = ray_depth(ray, (float)(k + n));
    float zmin = fmin(za, zb), zmax = fmax(za, zb);
    // the 1.001 margin keeps the skip exact under float rounding of (ray - scene) near the tolerance
    return !(zmax <= mm.x || zmin >= mm.y + tol_m * 1.001f);
}

static float march_hiz(read_only image2d_t depth, read_only image2d_t hiz, const Ray *ray, SsrCamera cam,
                       float tol_m)
{
    int k = 0, lvl = 2;
    for (int guard = 0; guard < 4 * MAX_STEPS && k < ray->kmax; ++guard) {
        int n = 1 << lvl;
        if (lvl > 0 && k + n > ray->kmax) {
            --lvl;
            continue;
        }
        if (lvl > 0) {
            if (segment_may_hit(hiz, ray, k, n, cam, tol_m)) {
                --lvl;
            } else {
                k += n;
                lvl = min(lvl + 1, HIZ_LEVELS);
            }
            continue;
        }
        ++k;
        if (!on_screen(ray_screen(ray, (float)k), cam))
            return 0.0f;
        if (hit_at(depth, ray, (float)k, tol_m))
            return hit_at(depth, ray, (float)k - 0.5f, tol_m) ? (float)k - 0.5f : (float)k;
        lvl = 1;
    }
    return 0.0f;
}
#endif

// Reflection colour and availability of a hit: fade towards the screen edges and the ray's end.
static float4 shade_hit(read_only image2d_t colour, const Ray *ray, float k, SsrCamera cam)
{
    float2 s = ray_screen(ray, k);
    float3 c = read_imagef(colour, convert_int2(floor(s))).xyz;
    float ex = CM_DIV(fmin(s.x, (float)cam.width - s.x), 0.1f * (float)cam.width);
    float ey = CM_DIV(fmin(s.y, (float)cam.height - s.y), 0.1f * (float)cam.height);
    float edge = clamp(fmin(ex, ey), 0.0f, 1.0f);
    float along = 1.0f - CM_DIV(k, (float)(ray->kmax + 1));
    return (float4)(c, edge * along);
}

// One coarse ray of the mask: a jittered pixel of the block; scatter-writes the 3x3 tiles around it (clamped to
// the block, so the fused kernel, which sees only its own block, produces the same mask).
static void mask_ray(read_only image2d_t depth, read_only image2d_t normal, read_only image2d_t colour,
                     __global const float2 *jitter, int bx, int by, int r, SsrCamera cam,
                     __global uchar *mask, __local uchar *lmask)
{
    float2 j = AT(jitter, r);
    int x = bx * BLOCK + (int)(((float)(r % 8) + j.x) * 8.0f);
    int y = by * BLOCK + (int)(((float)(r / 8) + j.y) * 8.0f);
    if (x >= cam.width || y >= cam.height)
        return;
    Ray ray;
    if (!make_ray(depth, normal, colour, x, y, cam, STEP_PX * COARSE, MAX_STEPS / COARSE, &ray))
        return;
    if (march_linear(depth, &ray, cam, cam.thickness_m * COARSE) == 0.0f)
        return;
    int tx = (x % BLOCK) / TILE, ty = (y % BLOCK) / TILE;
    int tiles_x = (cam.width + TILE - 1) / TILE, tiles_y = (cam.height + TILE - 1) / TILE;
    for (int oy = max(ty - 1, 0); oy <= min(ty + 1, BLOCK / TILE - 1); ++oy)
        for (int ox = max(tx - 1, 0); ox <= min(tx + 1, BLOCK / TILE - 1); ++ox) {
            // blocks at the right/bottom edge are partial: their tiles past the image do not exist
            if (by * (BLOCK / TILE) + oy >= tiles_y || bx * (BLOCK / TILE) + ox >= tiles_x)
                continue;
            if (mask)
                AT(mask, (by * (BLOCK / TILE) + oy) * tiles_x + bx * (BLOCK / TILE) + ox) = 1;
            if (lmask)
                lmask[oy * (BLOCK / TILE) + ox] = 1;
        }
}

// Pass "mask": one work-group of 64 work-items (one coarse ray each) per 64x64 block.
__kernel __attribute__((reqd_work_group_size(64, 1, 1)))
void ssr_mask(read_only image2d_t depth, read_only image2d_t normal, read_only image2d_t colour,
              __global const float2 *jitter, __global uchar *mask, CAM_PARAMS, int blocks_x)
{
    CAM_UNPACK;
    int g = get_group_id(0);
    mask_ray(depth, normal, colour, jitter, g % blocks_x, g / blocks_x, get_local_id(0), cam, mask, 0);
}

static float4 trace_pixel(read_only image2d_t depth, read_only image2d_t normal, read_only image2d_t colour,
                          read_only image2d_t hiz, int x, int y, SsrCamera cam)
{
    Ray ray;
    if (!make_ray(depth, normal, colour, x, y, cam, STEP_PX, MAX_STEPS, &ray))
        return (float4)(0.0f);
#if HIZ
    float k = march_hiz(depth, hiz, &ray, cam, cam.thickness_m);
#else
    float k = march_linear(depth, &ray, cam, cam.thickness_m);
#endif
    return k > 0.0f ? shade_hit(colour, &ray, k, cam) : (float4)(0.0f);
}

// Pass "raymarch": one 8x8 work-group per mask tile; whole groups leave early on an empty tile.
__kernel __attribute__((reqd_work_group_size(8, 8, 1)))
void ssr_raymarch(read_only image2d_t depth, read_only image2d_t normal, read_only image2d_t colour,
                  read_only image2d_t hiz, __global const uchar *mask, __global half *raw, CAM_PARAMS)
{
    CAM_UNPACK;
    int x = GLOBAL_ID(0), y = GLOBAL_ID(1);
    int tiles_x = (cam.width + TILE - 1) / TILE;
    int inside = x < cam.width && y < cam.height;
#if EARLY_OUT
    if (AT(mask, get_group_id(1) * tiles_x + get_group_id(0)) == 0) {
        if (inside)
            STORE_HALF4(raw, y * cam.width + x, (float4)(0.0f));
        return;
    }
#endif
    if (inside)
        STORE_HALF4(raw, y * cam.width + x, trace_pixel(depth, normal, colour, hiz, x, y, cam));
}

// Pass "mask_raymarch" (variant fused-lds): mask and march of one 64x64 block in one 64-wide group; the mask
// lives in LDS between a barrier and the march. Same outputs as mask + raymarch.
__kernel __attribute__((reqd_work_group_size(64, 1, 1)))
void ssr_mask_raymarch(read_only image2d_t depth, read_only image2d_t normal, read_only image2d_t colour,
                       read_only image2d_t hiz, __global const float2 *jitter, __global uchar *mask,
                       __global half *raw, CAM_PARAMS, int blocks_x)
{
    CAM_UNPACK;
    __local uchar lmask[(BLOCK / TILE) * (BLOCK / TILE)];
    int g = get_group_id(0), lid = get_local_id(0);
    int bx = g % blocks_x, by = g / blocks_x;
    lmask[lid] = 0;
    barrier(CLK_LOCAL_MEM_FENCE);
    mask_ray(depth, normal, colour, jitter, bx, by, lid, cam, mask, lmask);
    barrier(CLK_LOCAL_MEM_FENCE);
    for (int t = 0; t < (BLOCK / TILE) * (BLOCK / TILE); ++t) {
        int x = bx * BLOCK + (t % 8) * TILE + lid % TILE;
        int y = by * BLOCK + (t / 8) * TILE + lid / TILE;
        if (x >= cam.width || y >= cam.height)
            continue;
        float4 v = (float4)(0.0f);
        if (!EARLY_OUT || lmask[t])
            v = trace_pixel(depth, normal, colour, hiz, x, y, cam);
        STORE_HALF4(raw, y * cam.width + x, v);
    }
}

// Pass "hiz" (variant hiz): min/max depth pyramid levels 1..HIZ_LEVELS, one work-item per cell, each reducing
// its 2^l x 2^l footprint of the depth image (one launch instead of a chain of levels). Written into a buffer
// laid out as the R32F atlas the raymarch reads (see hiz_y): width ceil(width / 2), min plane then max plane.
__kernel void ssr_hiz(read_only image2d_t depth, __global float *atlas, CAM_PARAMS)
{
    CAM_UNPACK;
    int i = GLOBAL_ID(0), level = 1, y0 = 0;
    int atlas_w = (cam.width + 1) >> 1, ymax = hiz_y(HIZ_LEVELS + 1, cam);
    int cw = (cam.width + 1) >> 1, ch = (cam.height + 1) >> 1;
    while (level <= HIZ_LEVELS && i >= cw * ch) {
        i -= cw * ch;
        y0 += ch;
        ++level;
        cw = (cam.width + (1 << level) - 1) >> level;
        ch = (cam.height + (1 << level) - 1) >> level;
    }
    if (level > HIZ_LEVELS)
        return;
    int cx = i % cw, cy = i / cw, size = 1 << level;
    float zmin = INFINITY, zmax = -INFINITY;
    for (int y = cy * size; y < min((cy + 1) * size, cam.height); ++y)
        for (int x = cx * size; x < min((cx + 1) * size, cam.width); ++x) {
            float z = read_imagef(depth, (int2)(x, y)).x;
            zmin = fmin(zmin, z);
            zmax = fmax(zmax, z);
        }
    AT(atlas, (y0 + cy) * atlas_w + cx) = zmin;
    AT(atlas, (ymax + y0 + cy) * atlas_w + cx) = zmax;
}

// Pass "blur_h" / "blur_v": separable bilateral blur of the raw reflections. Radius grows as gloss falls and for
// holes the mask says should hold a reflection; weights favour available samples (push-pull hole fill) and
// similar gloss. dir = (1, 0) or (0, 1).
#define BLUR_TAPS 6
#define HOLE_WEIGHT 0.02f

__kernel __attribute__((reqd_work_group_size(8, 8, 1)))
void ssr_blur(__global const half *src, __global half *dst, read_only image2d_t normal,
              read_only image2d_t colour, __global const uchar *mask, CAM_PARAMS, int2 dir)
{
    CAM_UNPACK;
    int x = GLOBAL_ID(0), y = GLOBAL_ID(1);
    if (x >= cam.width || y >= cam.height)
        return;
    int tiles_x = (cam.width + TILE - 1) / TILE;
    float refl = read_imagef(colour, (int2)(x, y)).w;
    float4 centre = LOAD_HALF4(src, y * cam.width + x);
    if (refl < REFL_MIN) {
        STORE_HALF4(dst, y * cam.width + x, (float4)(0.0f));
        return;
    }
    float gloss = read_imagef(normal, (int2)(x, y)).w;
    float radius = 1.0f + (1.0f - gloss) * 4.0f;
    if (centre.w == 0.0f && AT(mask, (y / TILE) * tiles_x + x / TILE))
        radius = radius * 2.0f;
    float inv2s2 = CM_RCP(2.0f * radius * radius);
    float4 sum = (float4)(0.0f);
    float wsum = 0.0f;
    for (int o = -BLUR_TAPS; o <= BLUR_TAPS; ++o) {
        int2 q = clamp((int2)(x, y) + dir * o, (int2)(0, 0), (int2)(cam.width - 1, cam.height - 1));
        float4 c = LOAD_HALF4(src, q.y * cam.width + q.x);
        float g = read_imagef(normal, q).w;
        float w = CM_EXP(-(float)(o * o) * inv2s2);
        w = w * (c.w > 0.0f ? 1.0f : HOLE_WEIGHT);
        w = w * fmax(0.0f, 1.0f - fabs(g - gloss) * 4.0f);
        sum += c * w;
        wsum += w;
    }
    STORE_HALF4(dst, y * cam.width + x, wsum > 0.0f ? CM_DIV(sum, wsum) : (float4)(0.0f));
}

// Pass "upsample" (the talk's fifth step): full-resolution reflections from the 4 nearest half-res texels, bilinear
// weights times a reflectivity-match test (the talk rejected on reflectivity, not depth), blended straight over the
// full-resolution scene colour by reflectivity x availability (the talk names no separate composite pass).
#define REFL_MATCH 0.15f

__kernel __attribute__((reqd_work_group_size(8, 8, 1)))
void ssr_upsample(__global const half *half_refl, read_only image2d_t half_colour,
                  read_only image2d_t full_colour, write_only image2d_t out, CAM_PARAMS)
{
    CAM_UNPACK;
    int x = GLOBAL_ID(0), y = GLOBAL_ID(1);
    int fw = cam.width * 2, fh = cam.height * 2;
    if (x >= fw || y >= fh)
        return;
    float4 c = read_imagef(full_colour, (int2)(x, y));
    float u = ((float)x + 0.5f) * 0.5f - 0.5f, v = ((float)y + 0.5f) * 0.5f - 0.5f;
    float fu = floor(u), fv = floor(v);
    float au = u - fu, av = v - fv;
    float4 sum = (float4)(0.0f);
    float wsum = 0.0f;
    for (int t = 0; t < 4; ++t) {
        int ox = t & 1, oy = t >> 1;
        int2 q = clamp((int2)((int)fu + ox, (int)fv + oy), (int2)(0, 0), (int2)(cam.width - 1, cam.height - 1));
        float w = (ox ? au : 1.0f - au) * (oy ? av : 1.0f - av);
        float rh = read_imagef(half_colour, q).w;
        w = fabs(rh - c.w) < REFL_MATCH ? w : 0.0f;
        sum += LOAD_HALF4(half_refl, q.y * cam.width + q.x) * w;
        wsum += w;
    }
    float4 r = (c.w >= REFL_MIN && wsum > 0.0f) ? CM_DIV(sum, wsum) : (float4)(0.0f);
    float k = c.w * clamp(r.w, 0.0f, 1.0f);
    write_imagef(out, (int2)(x, y), (float4)(c.xyz * (1.0f - k) + r.xyz * k, 1.0f));  // R11G11B10F: colour only
}
