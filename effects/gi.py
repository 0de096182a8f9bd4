"""Deferred normalized irradiance probes (AC4 talk): bake one bounce of unit sunlight per probe and time of day into
normalised sector textures (cubemap capture + convolution to the basis), then a per-frame ambient pass that blends
two key-framed hours, de-normalises by the weather preset's light, fades out with height above the probe and adds
the sky's ambient cube and AO. Kernels: shaders/gi/gi.cl. Texture layout: docs/effects-ssr-gi-rain.md.

The bake is offline in the game and cached (effects/gi_bake.py: gcnsim.paths.cache_dir()/gi, keyed by a hash of
every bake input and the kernel source): a plan holds only the per-frame `runtime` pass unless the variant `rebake`
asks for the bake passes, which then run on PoCL and are checked against their references like any pass. A bake
that is not cached yet is run (and checked) while the plan is built.
"""
from __future__ import annotations

import hashlib
import inspect

import numpy as np

from gcnsim.errors import BadInput
from gcnsim.isa.image_formats import IMAGE_FORMATS, quantise
from gcnsim.paths import cache_dir

from . import esram
from .base import Buffer, Effect, EffectPlan, Image, ImageSpec, Output, Panel, PassSpec, Sampler, Scalar, Tolerance
from .gi_bake import (CAPTURE_TOL, CELL_M, CONVOLVE_TOL, F32, KEY_HOURS, NORM_SCALE, PROBES, SECTOR_M,  # noqa: F401
                      SIZES, SOURCE, SPACING_M, _bake_inputs, _bake_specs, _cached_bake, _height_at, _load, _save,
                      basis_vectors, capture_reference, convolve_reference, sun_direction, sun_dirs, town)

TIME_OF_DAY_H = 16.5
WEATHER = dict(name="sunny", light=(1.0, 0.9, 0.75), intensity=1.5,
               cube=((0.16, 0.2, 0.28), (0.16, 0.2, 0.28), (0.15, 0.19, 0.27), (0.17, 0.21, 0.29),
                     (0.32, 0.42, 0.6), (0.08, 0.07, 0.06)))

VARIANTS = {
    "default": "4-vector basis, bilinear Sample of the probe textures, one shared sampler",
    "basis4": "three up-tilted HL2 vectors + a down wrap-around vector (the talk; same as default)",
    "basis6": "cubemap basis (+-x, +-y, +-z) in two textures (the talk's proposal)",
    "sample": "read probe textures with a bilinear sampler (same as default)",
    "load": "integer-coordinate loads + manual bilinear (the talk's Load-vs-Sample lesson; same output)",
    "shared-sampler": "one sampler state for every fetch (same as default)",
    "dx9-samplers": "one sampler state per texture fetch, as a DX9 port binds them (same output, more SGPRs)",
    "rebake": "run and check the bake passes (capture, convolve) in the plan instead of using the cache",
    "relaxed": "the runtime built as a console HLSL compiler builds: -cl-fast-relaxed-math, native divide (default)",
    "ieee": "the runtime built with OpenCL's correctly rounded math (the offline bake is always ieee)",
}
VARIANTS.update(esram.VARIANTS)
EXCLUSIVE = (("basis4", "basis6"), ("sample", "load"), ("shared-sampler", "dx9-samplers"), ("relaxed", "ieee"),
             esram.EXCLUSIVE)
# Xbox One ESRAM candidates in priority order (effects/esram.py): the probe textures, then the output targets.
ESRAM_CANDIDATES = ("irr0", "irr1", "probe_ground", "lit", "bounce")
PASS_NAMES = ("capture", "convolve", "runtime")

# sampler vs manual filter; the outputs are R11G11B10F (lit) and RGBA16F (bounce): a float32 result an ulp away
# can round to the neighbouring stored value, one 10-bit ulp (2^-5 relative) at most
RUNTIME_TOL = Tolerance(max_abs=1e-4, max_rel=2.0 ** -5)
R11G11B10F = IMAGE_FORMATS["r11g11b10f"]


# ---------------------------------------------------------------- the camera's G-buffer (numpy ray cast, cached)
def _camera(sectors: int):
    world = sectors * SECTOR_M
    if sectors == 1:
        return np.array([2.5, 2.5, 9.0]), np.array([1.0, 0.8, -0.42]), 55.0
    return np.array([world / 2 - 14.0, world / 2 - 12.5, 16.0]), np.array([1.0, 0.75, -0.35]), 60.0


def _march_heightfield(heights, origin, dirs, max_m: float, step_m: float):
    """First hit of each ray with the height field (coarse steps, 6 bisection refinements): t or inf."""
    t_hit = np.full(len(dirs), np.inf)
    origin = np.broadcast_to(origin, dirs.shape)
    active = np.arange(len(dirs))
    t = 0.0
    while t < max_m and len(active):
        t += step_m
        q = origin[active] + dirs[active] * t
        h, _, _ = _height_at(heights, q.astype(F32))
        gone = (h < 0) | ((q[:, 2] > 40) & (dirs[active, 2] > 0))
        hit = ~gone & (q[:, 2] < h)
        if hit.any():
            lo, hi = np.full(hit.sum(), t - step_m), np.full(hit.sum(), t)
            d = dirs[active[hit]]
            for _ in range(6):
                mid = (lo + hi) / 2
                qm = origin[active[hit]] + d * mid[:, None]
                inside = qm[:, 2] < _height_at(heights, qm.astype(F32))[0]
                hi, lo = np.where(inside, mid, hi), np.where(inside, lo, mid)
            t_hit[active[hit]] = hi
        active = active[~hit & ~gone]
    return t_hit


def _gbuffer(sectors: int, screen: tuple[int, int]) -> dict[str, np.ndarray]:
    world = town(sectors)
    heights, albedo_cells = world["heights"].astype(np.float64), world["albedo_cells"]
    width, height = screen
    eye, look, fov = _camera(sectors)
    fwd = look / np.linalg.norm(look)
    right = np.cross(fwd, [0, 0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    tan_y = np.tan(np.radians(fov) / 2)
    xs = ((np.arange(width) + 0.5) / width * 2 - 1) * tan_y * width / height
    ys = (1 - (np.arange(height) + 0.5) / height * 2) * tan_y
    vx, vy = np.meshgrid(xs, ys)
    dirs = (vx[..., None] * right + vy[..., None] * up + fwd).reshape(-1, 3)
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    t = _march_heightfield(heights, eye, dirs, 150.0, 0.5)
    sky = ~np.isfinite(t)
    p = eye + dirs * np.where(sky, 0, t)[:, None]
    normal = _surface_normal(heights, p, dirs)
    normal[sky] = 0
    cells_y, cells_x = heights.shape
    cx = np.clip(np.floor((p[:, 0] - normal[:, 0] * 0.01) / CELL_M).astype(int), 0, cells_x - 1)
    cy = np.clip(np.floor((p[:, 1] - normal[:, 1] * 0.01) / CELL_M).astype(int), 0, cells_y - 1)
    albedo = albedo_cells[cy, cx, :3].astype(np.float64)
    sky_colour = np.array([0.5, 0.66, 0.92]) + 0.3 * np.clip(dirs[:, 2:3], 0, 1)
    albedo[sky] = sky_colour[sky]
    sun = sun_direction(TIME_OF_DAY_H)
    start = p + normal * 0.05
    shadow = ~np.isfinite(_march_heightfield(heights, start[~sky], np.broadcast_to(sun, (int((~sky).sum()), 3)),
                                             60.0, 0.5))
    visibility = np.zeros(len(p))
    visibility[~sky] = shadow
    ao = _world_ao(heights, p, normal)
    shape = (height, width, 4)
    return {"pos_ao": np.concatenate([p, ao[:, None]], 1).reshape(shape).astype(np.float32),
            "normal_shadow": np.concatenate([normal, visibility[:, None]], 1).reshape(shape).astype(np.float32),
            "albedo": np.concatenate([albedo, np.ones((len(p), 1))], 1).reshape(shape).astype(np.float32)}


def _surface_normal(heights, p, dirs):
    """Roof/ground if the hit is at the cell's top, else the wall facing the ray."""
    h = _height_at(heights, (p + dirs * 1e-3).astype(F32))[0]
    normal = np.zeros_like(p)
    roof = np.abs(p[:, 2] - h) < 0.05
    normal[roof, 2] = 1
    frac = (p[:, :2] / CELL_M) - np.round(p[:, :2] / CELL_M)
    along_x = np.abs(frac[:, 0]) < np.abs(frac[:, 1])
    normal[~roof & along_x, 0] = -np.sign(dirs[~roof & along_x, 0])
    normal[~roof & ~along_x, 1] = -np.sign(dirs[~roof & ~along_x, 1])
    return normal


def _world_ao(heights, p, normal):
    """World AO from the height field: mean over 8 azimuths of the sky above the highest horizon (1, 2, 4, 8 m)."""
    start = p + normal * 0.2
    ao = np.zeros(len(p))
    for a in range(8):
        direction = np.array([np.cos(a * np.pi / 4), np.sin(a * np.pi / 4), 0.0])
        horizon = np.zeros(len(p))
        for dist in (1.0, 2.0, 4.0, 8.0):
            h = _height_at(heights, (start + direction * dist).astype(F32))[0]
            horizon = np.maximum(horizon, np.arctan2(np.maximum(h - start[:, 2], 0), dist))
        ao += 1 - horizon / (np.pi / 2)
    return ao / 8


def gbuffer(size: str) -> dict[str, np.ndarray]:
    """The G-buffer of `size`, cached on disk (the ray cast takes seconds at 1080p)."""
    cfg = SIZES[size]
    # keyed by the scene code itself, so unrelated edits of this module keep the cache
    code = "".join(inspect.getsource(f) for f in (town, sun_direction, _camera, _height_at, _march_heightfield,
                                                  _gbuffer, _surface_normal, _world_ao))
    key = hashlib.sha256(repr((cfg["sectors"], cfg["screen"], TIME_OF_DAY_H, code)).encode()).hexdigest()[:16]
    path = cache_dir() / "gi" / f"gbuffer-{size}-{key}.npz"
    cached = _load(path)
    if cached is not None:
        return cached
    result = _gbuffer(cfg["sectors"], cfg["screen"])
    _save(path, result)
    return result


def console_gbuffer(size: str) -> dict[str, np.ndarray]:
    """The G-buffer in the formats the runtime reads (docs/effects-ssr-gi-rain.md "Surface formats"): position +
    AO RGBA32F (a stand-in for the depth reconstruction), normal + shadow RGBA16F, albedo RGBA8 (unorm),
    quantised once so PoCL, the emulator and the reference read the same values."""
    g = gbuffer(size)
    return {"pos_ao": g["pos_ao"], "normal_shadow": g["normal_shadow"].astype(np.float16),
            "albedo": np.rint(np.clip(g["albedo"], 0.0, 1.0) * 255).astype(np.uint8)}


# ---------------------------------------------------------------- runtime reference
def _bilinear(tex: np.ndarray, base_x, base_y, uv) -> np.ndarray:
    f0 = np.floor(uv)
    f = uv - f0
    i0 = f0.astype(np.int64)
    i1 = np.minimum(i0 + 1, PROBES - 1)
    a, b = tex[base_y + i0[:, 1], base_x + i0[:, 0]], tex[base_y + i0[:, 1], base_x + i1[:, 0]]
    c, d = tex[base_y + i1[:, 1], base_x + i0[:, 0]], tex[base_y + i1[:, 1], base_x + i1[:, 0]]
    fx, fy = f[:, 0:1], f[:, 1:2]
    if a.ndim == 1:
        fx, fy = fx[:, 0], fy[:, 0]
    top, bottom = a + (b - a) * fx, c + (d - c) * fx
    return top + (bottom - top) * fy


def _reconstruct(k0, k1, n, basis: int):
    if basis == 4:
        bv = basis_vectors(4)
        w = [np.maximum(F32(0), bv[i, 0] * n[:, 0] + bv[i, 1] * n[:, 1] + bv[i, 2] * n[:, 2]) for i in range(4)]
        ws = w[0] + w[1] + w[2] + w[3]
        r = k0[:, 0] * w[0] + k0[:, 1] * w[1] + k0[:, 2] * w[2] + k0[:, 3] * w[3]
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(ws > 0, r / ws, F32(0))
    n2 = n * n
    x = np.where(n[:, 0] > 0, k0[:, 0], k0[:, 1])
    y = np.where(n[:, 1] > 0, k0[:, 2], k0[:, 3])
    z = np.where(n[:, 2] > 0, k1[:, 0], k1[:, 1])
    return x * n2[:, 0] + y * n2[:, 1] + z * n2[:, 2]


def runtime_reference(r, basis: int, light, sun, blend) -> dict[str, np.ndarray]:
    shape = r["pos_ao"].shape
    pa = r["pos_ao"].reshape(-1, 4)
    ns = r["normal_shadow"].reshape(-1, 4).astype(F32)                  # RGBA16F
    alb = r["albedo"].reshape(-1, 4).astype(F32) / F32(255)             # RGBA8 (unorm)
    n = ns[:, :3]
    sky = (n[:, 0] == 0) & (n[:, 1] == 0) & (n[:, 2] == 0)
    sector = np.floor(pa[:, :2] / F32(SECTOR_M)).astype(np.int64)
    uv = np.clip((pa[:, :2] - sector.astype(F32) * F32(SECTOR_M)) / F32(SPACING_M) - F32(0.5), 0, PROBES - 1)
    uv = uv.astype(F32)
    irr = [r[k].astype(F32) / F32(255) for k in ("irr0", "irr1")]
    h0, h1, t = int(blend[0]), int(blend[1]), F32(blend[2])
    e = np.zeros((len(pa), 3), F32)
    for c in range(3):
        bx = sector[:, 0] * 48 + c * 16
        k = []
        for tex in irr:
            a0 = _bilinear(tex, bx, sector[:, 1] * 128 + h0 * 16, uv)
            a1 = _bilinear(tex, bx, sector[:, 1] * 128 + h1 * 16, uv)
            k.append(a0 + (a1 - a0) * t)
        e[:, c] = _reconstruct(k[0], k[1] if basis == 6 else np.zeros_like(k[0]), n, basis)
    probe_h = _bilinear(r["probe_ground"], sector[:, 0] * 16, sector[:, 1] * 16, uv)
    fade = np.clip(F32(1) - (np.abs(pa[:, 2] - probe_h) - F32(2)) / F32(4), 0, 1)
    light = np.asarray(light, F32)
    gi = e * (light[:3] * (light[3] / F32(NORM_SCALE))) * fade[:, None]
    cube = r["cube"].reshape(6, 4)[:, :3]
    n2 = n * n
    skyl = (np.where((n[:, 0] > 0)[:, None], cube[0], cube[1]) * n2[:, 0:1]
            + np.where((n[:, 1] > 0)[:, None], cube[2], cube[3]) * n2[:, 1:2]
            + np.where((n[:, 2] > 0)[:, None], cube[4], cube[5]) * n2[:, 2:3])
    sun = np.asarray(sun, F32)
    ndl = np.maximum(F32(0), n[:, 0] * sun[0] + n[:, 1] * sun[1] + n[:, 2] * sun[2])
    direct = light[:3] * (light[3] * ndl * ns[:, 3])[:, None]
    lit = np.concatenate([alb[:, :3] * (direct + (gi + skyl) * pa[:, 3:4]), np.ones((len(pa), 1), F32)], 1)
    bounce = np.concatenate([gi, fade[:, None]], 1)
    lit[sky] = np.concatenate([alb[sky, :3], np.ones((int(sky.sum()), 1), F32)], 1)
    bounce[sky] = 0
    return {"lit": quantise(R11G11B10F, lit.reshape(shape)[..., :3].astype(F32)),
            "bounce": bounce.reshape(shape).astype(F32).astype(np.float16)}


# ---------------------------------------------------------------- plan: bake (cached) + runtime
def _frame_inputs():
    keys = np.array(KEY_HOURS, float)
    h0 = int(np.searchsorted(keys, TIME_OF_DAY_H, side="right") - 1)
    h1 = min(h0 + 1, len(keys) - 1)
    frac = 0.0 if h1 == h0 else (TIME_OF_DAY_H - keys[h0]) / (keys[h1] - keys[h0])
    light = list(WEATHER["light"]) + [WEATHER["intensity"]]
    sun = list(sun_direction(TIME_OF_DAY_H)) + [0.0]
    return light, sun, [h0, h1, frac, 0.0]


def build(choices: frozenset[str], size: str) -> EffectPlan:
    if "dx9-samplers" in choices and "load" in choices:
        raise BadInput("effect gi: dx9-samplers needs the sampler path; it cannot be combined with load")
    cfg = SIZES[size]
    basis = 6 if "basis6" in choices else 4
    load, dx9 = "load" in choices, "dx9-samplers" in choices
    width, height = cfg["screen"]
    world = town(cfg["sectors"])
    resources = {**_bake_inputs(size), "probe_ground": world["probe_ground"], **console_gbuffer(size),
                 "cube": np.array([list(c) + [0.0] for c in WEATHER["cube"]], np.float32)}
    passes: list[PassSpec] = []
    if "rebake" in choices:
        passes.extend(_bake_specs(size, basis))
    else:
        resources.update(_cached_bake(size, basis))
    light, sun, blend = _frame_inputs()
    samplers = tuple(Sampler(f"s{i}", normalized_coords=False, filtering="linear") for i in range(9)) if dx9 \
        else (Sampler("smp", normalized_coords=False, filtering="nearest" if load else "linear"),)
    passes.append(PassSpec(
        name="runtime", source=SOURCE, kernel="gi_runtime",
        global_size=(-(-width // 8) * 8, -(-height // 8) * 8), local_size=(8, 8),
        args=(Image("pos_ao", "pos_ao", "rgba32f"), Image("normal_shadow", "normal_shadow", "rgba16f"),
              Image("albedo", "albedo", "rgba8"), Image("irr0", "irr0", "rgba8"), Image("irr1", "irr1", "rgba8"),
              Image("heights", "probe_ground")) + samplers
        + (Buffer("cube", "cube"), Image("lit", "lit", "r11g11b10f", access="write_only"),
           Buffer("bounce", "bounce", read_only=False),
           Scalar("light", light), Scalar("sun", sun), Scalar("blend", blend),
           Scalar("screen", [width, height], "int32"), Scalar("sector_m", SECTOR_M)),
        outputs=(Output("lit", (height, width, 3)), Output("bounce", (height, width, 4), "float16")),
        defines={"BASIS": basis, "FETCH_LOAD": int(load), "DX9_SAMPLERS": int(dx9), "CUBE": cfg["cube"],
                 "STEPS": cfg["steps"]},
        tolerance=RUNTIME_TOL,
        reference=lambda r: runtime_reference(r, basis, light, sun, blend),
        description="blend 2 hours, de-normalise by the weather light, height fade, + sky ambient cube, x AO",
        math="ieee" if "ieee" in choices else "relaxed"))
    return esram.planned(EffectPlan("gi", "", size, resources, tuple(passes)), choices, ESRAM_CANDIDATES)


def images(plan: EffectPlan, r) -> list[ImageSpec]:
    sectors = SIZES[plan.size]["sectors"]
    basis = 6 if "basis6" in plan.variant else 4
    _, _, blend = _frame_inputs()
    hour = int(blend[0])
    panels = []
    for b in range(basis):
        tex = r["irr0" if b < 4 else "irr1"][..., b % 4].astype(np.float32) / 255.0
        grid = np.zeros((sectors * PROBES, sectors * PROBES, 3), np.float32)
        for s in range(sectors * sectors):
            sx, sy = s % sectors, s // sectors
            rows = slice(sy * 128 + hour * 16, sy * 128 + hour * 16 + 16)
            for c in range(3):
                grid[sy * 16:(sy + 1) * 16, sx * 16:(sx + 1) * 16, c] = tex[rows, sx * 48 + c * 16:sx * 48 + c * 16 + 16]
        panels.append(Panel(f"basis {b}: stored texels at {KEY_HOURS[hour]}:00 (16x16 probes/sector, x2)",
                            np.clip(grid * 2.0, 0, 1)))
    tone = lambda c: np.clip(c[..., :3] / (1.0 + c[..., :3]) * 1.5, 0, 1)
    panels.append(Panel("bounced light (de-normalised, faded)", tone(r["bounce"] * 2.0)))
    panels.append(Panel(f"lit scene at {TIME_OF_DAY_H:g} h", tone(r["lit"])))
    return [ImageSpec(f"gi-{plan.variant}-{plan.size}.png", f"GI probes ({plan.variant}, {plan.size})",
                      tuple(panels))]


EFFECT = Effect(name="gi", description="deferred normalized irradiance probes: bake (cached) + per-frame ambient",
                passes=PASS_NAMES, variants=VARIANTS, build=build, images=images, exclusive=EXCLUSIVE)
