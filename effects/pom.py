"""Parallax occlusion mapping (AC4): brute-force linear search in a brick/rock height field on a cobbled floor seen
from eye height, as one per-pixel compute pass (shaders/pom/pom.cl). Variants change only the search's schedule
(loop, batches of 4 reads = the talk's code, full unroll) and must give the same picture."""
from __future__ import annotations

import functools
from dataclasses import dataclass, replace

import numpy as np

from . import esram
from .base import Buffer, Effect, EffectPlan, Image, ImageSpec, Output, Panel, PassSpec, Scalar, Tolerance
from .scene import SUN_DIRECTION, disk_cached, look_camera, sample_linear_2d


@dataclass(frozen=True)
class PomSize:
    screen: tuple[int, int]   # (width, height)
    height_texels: int        # the height map is texels x texels, mips down to 4 x 4


SIZES = {"full": PomSize((1280, 720), 512), "small": PomSize((256, 144), 128)}
VARIANTS = {
    "default": "the talk's code: unroll4",
    "loop": "one height read per loop iteration",
    "unroll4": "manual x4 unroll: 4 reads in flight, hits checked in reverse order (closest wins)",
    "unroll-full": "all 24 guarded steps unrolled (no loop)",
    "relaxed": "built as a console HLSL compiler builds: -cl-fast-relaxed-math, native log2/rcp/rsqrt/divide (default)",
    "ieee": "the same source built with OpenCL's correctly rounded math",
}
VARIANTS.update(esram.VARIANTS)
DEFINES = {"loop": "POM_LOOP", "unroll4": "POM_UNROLL4", "unroll-full": "POM_UNROLL_FULL"}
# Xbox One ESRAM candidates in priority order (effects/esram.py): the output targets, then the height field.
ESRAM_CANDIDATES = ("texcoords", "shaded", "height_atlas")
GUARD_STEPS = 24
R16_MAX = 65535.0             # R16 unorm: value / 65535
PIXEL_GROUP = (8, 8)  # one wave64, like a pixel shader's 8x8 tile of quads

CAMERA = look_camera((0.0, 1.7, 0.0), (0.0, 0.0, 5.0))
TILING_PER_M = 0.5            # uv = world (x, z) * tiling: one texture tile per 2 m
FAR_M = 60.0                  # no surface beyond (sky)


@dataclass(frozen=True)
class PomParams:
    height_scale_uv: float = 0.025    # parallax offset in uv per unit of height-map depth
    fade_start_m: float = 10.0
    fade_end_m: float = 25.0
    bump: float = 6.0                 # normal strength from the height gradient
    ambient: float = 0.25
    brick_rgb: tuple = (0.62, 0.32, 0.22)
    mortar_rgb: tuple = (0.55, 0.52, 0.47)

    def vectors(self, levels: int, light_ts) -> tuple:
        return (("params", (self.height_scale_uv, self.fade_start_m, self.fade_end_m, float(levels - 1))),
                ("light_ts", (*light_ts, self.ambient)), ("brick_rgb", (*self.brick_rgb, self.bump)),
                ("mortar_rgb", (*self.mortar_rgb, 0.0)))


PARAMS = PomParams()
LIGHT_TS = (SUN_DIRECTION[0], SUN_DIRECTION[2], SUN_DIRECTION[1])  # tangent frame of the floor: T=+x, B=+z, N=+y


def brick_heights(texels: int) -> np.ndarray:
    """(texels, texels) heights in [0, 1], tileable: 4 x 8 running-bond bricks, bevelled, with rock-like
    periodic value noise; mortar sits low."""
    y, x = (np.mgrid[0:texels, 0:texels] + 0.5) / texels
    rows, cols, mortar = 8, 4, 0.012
    row = np.floor(y * rows)
    bx = x * cols + 0.5 * (row % 2)
    fx, fy = bx - np.floor(bx), y * rows - row
    edge = np.minimum(np.minimum(fx, 1 - fx) / cols, np.minimum(fy, 1 - fy) / rows)
    bevel = np.clip((edge - mortar) / 0.015, 0.0, 1.0)
    bevel = bevel * bevel * (3 - 2 * bevel)
    brick_id = (np.floor(bx).astype(np.int64) % cols) + cols * row.astype(np.int64)
    tilt = np.random.default_rng(3).uniform(-0.08, 0.08, rows * cols)[brick_id]
    rock = _periodic_noise(x, y, 16, seed=5) * 0.6 + _periodic_noise(x, y, 32, seed=6) * 0.4
    return np.clip(0.12 + bevel * (0.7 + tilt + 0.18 * (rock - 0.5)), 0.0, 1.0).astype(np.float32)


def _periodic_noise(x, y, cells: int, seed: int) -> np.ndarray:
    grid = np.random.default_rng(seed).random((cells, cells))
    gx, gy = x * cells, y * cells
    x0, y0 = np.floor(gx).astype(np.int64), np.floor(gy).astype(np.int64)
    tx, ty = gx - x0, gy - y0
    tx, ty = tx * tx * (3 - 2 * tx), ty * ty * (3 - 2 * ty)
    at = lambda i, j: grid[j % cells, i % cells]  # noqa: E731
    top = at(x0, y0) * (1 - tx) + at(x0 + 1, y0) * tx
    bottom = at(x0, y0 + 1) * (1 - tx) + at(x0 + 1, y0 + 1) * tx
    return top * (1 - ty) + bottom * ty


def mip_atlas(heights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mips (2x2 box) down to 4 x 4, each with a 1-texel wrapped border, packed: level 0 on the left, the others
    stacked on its right. Returns (atlas (h, w) float32, mips (levels, 4) float32 = (x, y, size, 0))."""
    levels = [heights.astype(np.float64)]
    while levels[-1].shape[0] > 4:
        m = levels[-1]
        levels.append(m.reshape(m.shape[0] // 2, 2, m.shape[1] // 2, 2).mean(axis=(1, 3)))
    size = heights.shape[0]
    column_height = sum(m.shape[0] + 2 for m in levels[1:])
    atlas = np.zeros((max(size + 2, column_height), size + 2 + levels[1].shape[0] + 2))
    mips, y = [], 0
    for index, level in enumerate(levels):
        x0, y0 = (0, 0) if index == 0 else (size + 2, y)
        s = level.shape[0]
        atlas[y0:y0 + s + 2, x0:x0 + s + 2] = np.pad(level, 1, mode="wrap")
        mips.append((x0, y0, s, 0))
        if index:
            y += s + 2
    return atlas.astype(np.float32), np.asarray(mips, np.float32)


def floor_interpolants(width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """What a rasteriser would interpolate for the floor: uv_grad (h, w, 4) = (u, v, |duv/dx|, |duv/dy|) and
    view_ts (h, w, 4) = (eye direction in tangent space, distance m; -1 where no floor within FAR_M)."""
    def hit(dx=0.0, dy=0.0):
        dirs = CAMERA.ray_dirs(width, height)
        if dx or dy:  # the ray of the neighbouring pixel: one pixel step in NDC
            dirs = dirs + (2.0 * dx / width) * CAMERA.tan_half_fov_y * CAMERA.aspect * np.asarray(CAMERA.right) \
                - (2.0 * dy / height) * CAMERA.tan_half_fov_y * np.asarray(CAMERA.up)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -CAMERA.position[1] / dirs[..., 1]
        return np.asarray(CAMERA.position) + dirs * t[..., None], t
    p, t = hit()
    px, _ = hit(dx=1.0)
    py, _ = hit(dy=1.0)
    uv = p[..., [0, 2]] * TILING_PER_M
    grad_x = np.linalg.norm(px[..., [0, 2]] * TILING_PER_M - uv, axis=2)
    grad_y = np.linalg.norm(py[..., [0, 2]] * TILING_PER_M - uv, axis=2)
    eye = np.asarray(CAMERA.position) - p
    distance = np.linalg.norm(eye, axis=2)
    eye = eye / distance[..., None]
    valid = (t > 0) & (distance < FAR_M)
    uv_grad = np.where(valid[..., None], np.stack([uv[..., 0], uv[..., 1], grad_x, grad_y], axis=2), 0.0)
    view_ts = np.where(valid[..., None], np.stack([eye[..., 0], eye[..., 2], eye[..., 1], distance], axis=2),
                       (0.0, 0.0, 1.0, -1.0))
    return uv_grad.astype(np.float32), view_ts.astype(np.float32)


@functools.lru_cache(maxsize=2)
def _scene(size: str) -> dict[str, np.ndarray]:
    def build():
        spec = SIZES[size]
        atlas, mips = mip_atlas(brick_heights(spec.height_texels))
        uv_grad, view_ts = floor_interpolants(*spec.screen)
        # surface formats (docs/effects.md "Parallax occlusion mapping"): the height atlas is an R16 (unorm) image
        return {"height_atlas": np.rint(np.clip(atlas, 0, 1) * R16_MAX).astype(np.uint16), "mips": mips,
                "uv_grad": uv_grad, "view_ts": view_ts}
    return disk_cached("pom", size, build, __file__)


def heights_of(r) -> np.ndarray:
    """The R16 height atlas as read_imagef returns it (value / 65535), float64."""
    return r["height_atlas"].astype(np.float64) / R16_MAX


def _build(choices: frozenset[str], size: str) -> EffectPlan:
    spec = SIZES[size]
    scene = _scene(size)
    schedule = next((c for c in ("loop", "unroll-full") if c in choices), "unroll4")
    width, height = spec.screen
    levels = scene["mips"].shape[0]
    vectors = tuple(Scalar(n, v) for n, v in PARAMS.vectors(levels, LIGHT_TS))
    # The search compares the ray with the height field: a rounding difference can move a hit by one step in a
    # few pixels (an edge of a brick); everywhere else PoCL and numpy agree to float precision.
    pom = PassSpec(
        "pom", "pom/pom.cl", "pom", (width, height), PIXEL_GROUP,
        (Image("heights", "height_atlas", "r16"), Buffer("mips", "mips"), Buffer("uv_grad", "uv_grad"),
         Buffer("view_ts", "view_ts"), Buffer("texcoords", "texcoords"), Buffer("shaded", "shaded")) + vectors,
        (Output("texcoords", (height, width, 2)), Output("shaded", (height, width, 4), "float16")),
        lambda r: reference(r, levels), Tolerance(max_abs=1e-3, max_rel=1e-3, max_bad_fraction=0.01),
        defines={DEFINES[schedule]: None},
        description="linear search (24-step guard, mip once, distance fade), refinement, shading")
    pom = replace(pom, math="ieee" if "ieee" in choices else "relaxed")
    return esram.planned(EffectPlan("pom", "", size, dict(scene), (pom,)), choices, ESRAM_CANDIDATES)


# ---- numpy reference (float64 over the same inputs) ----

def _height(atlas: np.ndarray, mip: np.ndarray, uv: np.ndarray) -> np.ndarray:
    texel = mip[..., :2] + (uv - np.floor(uv)) * mip[..., 2:3] + 1.0
    return sample_linear_2d(atlas, texel[..., 0] / atlas.shape[1], texel[..., 1] / atlas.shape[0])


def reference(r, levels: int) -> dict[str, np.ndarray]:
    atlas = heights_of(r)
    g, v = r["uv_grad"].astype(np.float64), r["view_ts"].astype(np.float64)
    f32 = lambda x: float(np.float32(x))  # noqa: E731
    scale, fade_start, fade_end = f32(PARAMS.height_scale_uv), f32(PARAMS.fade_start_m), f32(PARAMS.fade_end_m)
    mips = r["mips"].astype(np.float64)
    lod = np.log2(np.maximum(np.maximum(g[..., 2], g[..., 3]) * mips[0, 2], 1e-30))
    mip = mips[np.clip(np.floor(lod + 0.5), 0, levels - 1).astype(np.int64)]
    fade = np.clip((fade_end - v[..., 3]) / (fade_end - fade_start), 0.0, 1.0)
    n = 4 * np.floor(6.0 + (2.0 - 6.0) * np.abs(v[..., 2]) + 0.5)
    dt = 1.0 / n
    uv0 = g[..., :2]
    duv = -(v[..., :2] / v[..., 2:3]) * (scale * fade * dt)[..., None]
    hit, gap_prev, gap_hit = _search(atlas, mip, uv0, duv, dt, n, fade)
    with np.errstate(divide="ignore", invalid="ignore"):
        refined = hit - 1 + gap_prev / (gap_prev - gap_hit)
    steps = np.where(hit < 0, np.where(fade > 0, np.minimum(n, GUARD_STEPS) - 1, 0.0),
                     np.where(hit == 0, 0.0, refined))
    uv = uv0 + steps[..., None] * duv
    shaded = _shade(atlas, mip, uv, steps * dt)
    valid = (v[..., 3] >= 0)[..., None]
    # shaded is an RGBA16F target: the float result rounded to half, as STORE_HALF4 rounds it
    return {"texcoords": np.where(valid, uv, 0.0), "shaded": np.where(valid, shaded, 0.0).astype(np.float16)}


def _search(atlas, mip, uv0, duv, dt, n, fade):
    """The linear search over the pixels still searching (flattened): first step with gap <= 0, the gaps."""
    shape = n.shape
    mip, uv0, duv = mip.reshape(-1, 4), uv0.reshape(-1, 2), duv.reshape(-1, 2)
    dt, n = dt.reshape(-1), n.reshape(-1)
    hit = np.full(n.size, -1)
    gap_prev, gap_hit = np.zeros(n.size), np.zeros(n.size)
    active = np.flatnonzero(fade.reshape(-1) > 0)
    for i in range(GUARD_STEPS):
        active = active[i < n[active]]
        if active.size == 0:
            break
        gap = 1.0 - _height(atlas, mip[active], uv0[active] + i * duv[active]) - i * dt[active]
        new = gap <= 0
        hit[active[new]] = i
        gap_hit[active[new]] = gap[new]
        gap_prev[active[~new]] = gap[~new]
        active = active[~new]
    return hit.reshape(shape), gap_prev.reshape(shape), gap_hit.reshape(shape)


def _shade(atlas, mip, uv, depth) -> np.ndarray:
    e = (1.0 / mip[..., 2])[..., None]
    zero = np.zeros_like(e)
    hx = _height(atlas, mip, uv + np.concatenate([e, zero], -1)) - _height(atlas, mip, uv - np.concatenate([e, zero], -1))
    hy = _height(atlas, mip, uv + np.concatenate([zero, e], -1)) - _height(atlas, mip, uv - np.concatenate([zero, e], -1))
    bump = float(np.float32(PARAMS.bump))
    normal = np.stack([-hx * bump, -hy * bump, np.ones_like(hx)], axis=-1)
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    h = _height(atlas, mip, uv)
    t = np.clip((h - 0.25) / 0.3, 0.0, 1.0)
    t = t * t * (3 - 2 * t)
    brick, mortar = np.float32(PARAMS.brick_rgb).astype(np.float64), np.float32(PARAMS.mortar_rgb).astype(np.float64)
    albedo = mortar + (brick - mortar) * t[..., None]
    light = np.float32(LIGHT_TS).astype(np.float64)
    lit = float(np.float32(PARAMS.ambient)) + np.maximum(normal @ light, 0.0)
    return np.concatenate([albedo * lit[..., None], depth[..., None]], axis=-1)


def _images(plan: EffectPlan, r) -> list[ImageSpec]:
    uv, uv0 = r["texcoords"], r["uv_grad"][..., :2]
    valid = r["view_ts"][..., 3] >= 0
    frac = np.where(valid[..., None], uv - np.floor(uv), 0.0)
    coords = np.concatenate([frac, np.zeros(frac.shape[:2] + (1,))], axis=2)
    shift = np.where(valid, np.linalg.norm(uv - uv0, axis=2), np.nan)
    shaded = np.where(valid[..., None], r["shaded"][..., :3], (0.55, 0.65, 0.85))
    levels = r["mips"].shape[0]
    flat = _shade(heights_of(r), r["mips"].astype(np.float64)[np.zeros(valid.shape, int)],
                  uv0.astype(np.float64), np.zeros(valid.shape))[..., :3]
    return [
        ImageSpec("pom_texcoords.png", f"POM displaced texture coordinates ({plan.variant})",
                  (Panel("frac(u), frac(v) after POM", coords), Panel("|uv shift| (uv units)", shift, "magma"))),
        ImageSpec("pom_shading.png", f"POM shading ({plan.variant}, {levels} mips)",
                  (Panel("flat (no parallax, mip 0)", np.where(valid[..., None], flat, (0.55, 0.65, 0.85))),
                   Panel("parallax occlusion mapped", shaded),
                   Panel("parallax depth at hit", np.where(valid, r["shaded"][..., 3], np.nan), "viridis"))),
    ]


EFFECT = Effect(name="pom", description="parallax occlusion mapping: brute-force linear search in a height field",
                passes=("pom",), variants=VARIANTS, build=_build, images=_images,
                exclusive=(("loop", "unroll4", "unroll-full"), ("relaxed", "ieee"), esram.EXCLUSIVE))
