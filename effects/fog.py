"""Volumetric fog (the talk's "volumetric fog", AC4): ESM shadow preparation, froxel density + lighting,
accumulation along depth slices (Beer-Lambert), and the deferred apply pass. Scene: a Havana-like alley at street
level, a low sun with a 4-cascade shadow map, four lanterns as point lights. Kernels in shaders/fog/.

Passes (default): esm_downsample, esm_blur_x, esm_blur_y, density_lighting, accumulate, apply.
`split` replaces density_lighting by density + lighting; `pcf16` drops the three ESM passes and filters the raw
cascades with 16 taps in the lighting pass instead.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, replace

import numpy as np

from . import esram
from .base import Buffer, Effect, EffectPlan, Image, ImageSpec, Output, Panel, PassSpec, Sampler, Scalar, Tolerance
from .scene import Camera, alley_boxes, alley_gbuffer, disk_cached, gradient_noise3, lit_colour, look_camera
from .scene import sample_linear_2d, sample_linear_3d, shadow_atlas, sun_cascades


@dataclass(frozen=True)
class FogSize:
    screen: tuple[int, int]        # (width, height) of the lighting buffer the fog is applied to
    volume: tuple[int, int]        # froxels (width, height)
    slices: dict                   # variant -> depth slices
    shadow_texels: int             # one cascade's raw shadow map is texels x texels; the ESM is a quarter


SIZES = {
    # full: 900p, the resolution AC4 shipped at on PS4 and Xbox One (the volume does not depend on it)
    "full": FogSize(screen=(1600, 900), volume=(160, 90), slices={"slices64": 64, "slices128": 128},
                    shadow_texels=1024),
    "small": FogSize(screen=(256, 144), volume=(32, 18), slices={"slices64": 16, "slices128": 32},
                     shadow_texels=256),
}

VARIANTS = {
    "default": "the talk's choices: fused, slices64, esm, float4, small-group; relaxed math, ALU noise",
    "fused": "density and lighting in one pass (the talk's choice: less bandwidth)",
    "split": "density and lighting as two passes (decoupled; a density volume goes through memory)",
    "slices64": "64 depth slices (160x90x64; small: 16)",
    "slices128": "128 depth slices (160x90x128; small: 32)",
    "xy2": "the volume doubled across the screen instead: 320x180x64 (small: 64x36x16)",
    "esm": "sun shadow from the 4x downsampled, separably box-blurred exponential shadow map",
    "pcf16": "sun shadow from 16-tap PCF on the raw cascades (no ESM passes)",
    "float4": "apply pass reads and writes RGBA16F colour (fourth channel: transmittance, stored)",
    "float3": "apply pass reads and writes RGB16F colour (vload_half3/vstore_half3)",
    "small-group": "froxel passes in groups of 64 (one wave), every cell loops over all point lights",
    "big-lds": "froxel passes in groups of 256 that cull the point lights into an 8 KiB LDS list (same output)",
    "relaxed": "built as a console HLSL compiler builds: -cl-fast-relaxed-math, native exp/rcp/rsqrt/divide",
    "ieee": "the same source built with OpenCL's correctly rounded math (libclc exp, IEEE divide)",
    "alu-noise": "density noise computed in ALU: gradient noise with a hashed lattice (no table)",
    "noise-texture": "density noise from one trilinear fetch of a tileable 64^3 noise texture (repeat addressing)",
}
VARIANTS.update(esram.VARIANTS)
EXCLUSIVE = (("fused", "split"), ("slices64", "slices128", "xy2"), ("esm", "pcf16"), ("float4", "float3"),
             ("small-group", "big-lds"), ("relaxed", "ieee"), ("alu-noise", "noise-texture"), esram.EXCLUSIVE)
# Xbox One ESRAM candidates in priority order (effects/esram.py): the froxel volume the main pass writes, the
# accumulated volume, the ESM targets, the split density volume.
ESRAM_CANDIDATES = ("froxels", "volume", "esm", "esm_x", "esm_raw", "density")
# The fog's noise lattice repeats every NOISE_TEXTURE_PERIOD cells (NOISE_PERIOD in shaders/fog/fog_common.h), so
# the noise texture (NOISE_TEXELS_PER_CELL texels per cell) holds the ALU noise's own function.
NOISE_TEXTURE_PERIOD = 16
NOISE_TEXELS_PER_CELL = 4
PASSES = ("esm_downsample", "esm_blur_x", "esm_blur_y", "density_lighting", "density", "lighting", "accumulate",
          "apply")

# Groups: one wave64 per group for the volume passes (160 = 5 x 32, 90 = 45 x 2), 16x16 for 2-D image passes.
VOLUME_GROUP = (32, 2, 1)
BIG_VOLUME_GROUP = (32, 2, 4)  # 4 waves sharing one LDS light list
COLUMN_GROUP = (32, 2)
IMAGE_GROUP = (16, 16)
SCREEN_GROUP = (16, 4)         # one wave; 900 rows = 225 x 4


CAMERA: Camera = look_camera((0.3, 1.7, 0.0), (0.0, 3.2, 20.0))
CASCADES = sun_cascades(CAMERA)
# Lanterns on the alley walls: (position m, radius m), (colour, intensity).
LIGHTS = np.array([[-3.4, 3.0, 7.0, 7.0], [1.0, 0.55, 0.2, 6.0], [3.5, 2.6, 14.0, 7.0], [1.0, 0.6, 0.25, 6.0],
                   [-3.3, 3.3, 23.0, 7.0], [0.9, 0.5, 0.2, 6.0], [3.4, 2.9, 33.0, 7.0], [1.0, 0.55, 0.2, 6.0]])
ESM_BLUR_RADIUS = 2


@dataclass(frozen=True)
class FogParams:
    """Art settings of the fog (the talk: artist defined; range under 50 m)."""
    near_m: float = 0.5
    far_m: float = 50.0
    density_per_m: float = 0.06
    height_falloff_per_m: float = 0.12
    noise_frequency_per_m: float = 0.18
    noise_amount: float = 0.8
    wind_m_per_s: tuple = (1.5, 0.0, 0.6)
    time_s: float = 3.0
    esm_c: float = 80.0           # ESM exponent: exp(80) still fits float32 (max about e^88)
    pcf_bias: float = 0.002       # normalised light depth
    sun_rgb: tuple = (1.5, 1.3, 1.0)
    phase_towards_rgb: tuple = (1.0, 0.8, 0.55)
    phase_away_rgb: tuple = (0.3, 0.36, 0.5)
    ambient_rgb: tuple = (0.05, 0.06, 0.08)

    @property
    def fog(self):
        return (self.density_per_m, self.height_falloff_per_m, self.noise_frequency_per_m, self.noise_amount)

    @property
    def wind(self):
        return (*self.wind_m_per_s, self.time_s)

    def camera_vectors(self):
        c = CAMERA
        return (("cam_pos", (*c.position, self.near_m)), ("cam_fwd", (*c.forward, self.far_m)),
                ("cam_right", (*c.right, c.tan_half_fov_y * c.aspect)), ("cam_up", (*c.up, c.tan_half_fov_y)))

    def lighting_vectors(self):
        return (("light_right", (*CASCADES.right, 0.0)), ("light_up", (*CASCADES.up, 0.0)),
                ("light_fwd", (*CASCADES.forward, 0.0)), ("shadow_params", (self.esm_c, self.pcf_bias, 0.0, 0.0)),
                ("sun_colour", (*self.sun_rgb, 0.0)), ("phase_towards", (*self.phase_towards_rgb, 0.0)),
                ("phase_away", (*self.phase_away_rgb, 0.0)), ("ambient", (*self.ambient_rgb, 0.0)))


PARAMS = FogParams()


@functools.lru_cache(maxsize=2)
def _scene(size: str) -> dict[str, np.ndarray]:
    """The procedural inputs (cached per size, on disk too): shadow atlas, depth and lit colour buffers."""
    def build():
        spec = SIZES[size]
        boxes = alley_boxes()
        atlas = shadow_atlas(CASCADES, boxes, spec.shadow_texels)
        gbuffer = alley_gbuffer(CAMERA, *spec.screen, boxes)
        colour = lit_colour(gbuffer, CASCADES, atlas, LIGHTS)
        return {"shadow_atlas": atlas, "cascades": CASCADES.packed(),
                "lights": LIGHTS.astype(np.float32), "depth": gbuffer.depth,
                # the lighting buffer in RGBA16F (RGB16F for float3), pre-quantised: PoCL and the GCN path read it
                "scene": np.concatenate([colour, np.ones(colour.shape[:2] + (1,))], axis=2).astype(np.float16),
                "scene_rgb": colour.astype(np.float16)}
    return disk_cached("fog", size, build, __file__)


@functools.lru_cache(maxsize=1)
def noise_texture() -> np.ndarray:
    """The tileable noise volume: texel (i, j, k) holds the lattice noise at ((i, j, k) + 0.5) / texels per cell,
    so a trilinear fetch at p / period (repeat) interpolates the ALU noise between texel centres."""
    n = NOISE_TEXTURE_PERIOD * NOISE_TEXELS_PER_CELL
    t = (np.arange(n) + 0.5) / NOISE_TEXELS_PER_CELL
    z, y, x = np.meshgrid(t, t, t, indexing="ij")
    volume = gradient_noise3(x, y, z, NOISE_TEXTURE_PERIOD).astype(np.float32)
    volume.setflags(write=False)
    return volume


def _build(choices: frozenset[str], size: str) -> EffectPlan:
    spec = SIZES[size]
    slices = spec.slices["slices128" if "slices128" in choices else "slices64"]
    if "xy2" in choices:                  # the talk's "double resolution" read as twice the froxels across x and y
        spec = replace(spec, volume=(2 * spec.volume[0], 2 * spec.volume[1]))
    params = PARAMS
    scene = _scene(size)
    passes: list[PassSpec] = []
    if "pcf16" not in choices:
        passes += _esm_passes(spec, params)
    shadow_args = ((Image("shadow", "shadow_atlas"),) if "pcf16" in choices else
                   (Image("shadow", "esm"), Sampler("shadow_sampler")))
    defines = {"SHADOW_PCF16": None} if "pcf16" in choices else {}
    if "big-lds" in choices:
        defines["LIGHTS_LDS"] = None
    if "noise-texture" in choices:
        defines["NOISE_TEXTURE"] = None
    group = BIG_VOLUME_GROUP if "big-lds" in choices else VOLUME_GROUP
    passes += _froxel_passes(spec, params, slices, shadow_args, defines, group, split="split" in choices,
                             pcf="pcf16" in choices, noise_texture="noise-texture" in choices)
    passes += _column_passes(spec, params, slices, float3="float3" in choices)
    resources = {k: v for k, v in scene.items() if k != ("scene" if "float3" in choices else "scene_rgb")}
    if "noise-texture" in choices:
        resources["noise"] = noise_texture()
    math = "ieee" if "ieee" in choices else "relaxed"
    plan = EffectPlan("fog", "", size, resources, tuple(replace(p, math=math) for p in passes))
    return esram.planned(plan, choices, ESRAM_CANDIDATES)


def _esm_passes(spec: FogSize, params) -> list[PassSpec]:
    n = spec.shadow_texels
    shape = (n // 4, n)  # 4 cascades of n/4 x n/4 side by side: 1024 x 256 at full size
    grid = (n, n // 4)
    rel = Tolerance(max_abs=0.0, max_rel=1e-4)  # values are exp(c * depth), up to e^80: relative error only
    return [
        PassSpec("esm_downsample", "fog/esm.cl", "esm_downsample", grid, IMAGE_GROUP,
                 (Image("atlas", "shadow_atlas"), Buffer("esm", "esm_raw"), Scalar("esm_c", params.esm_c)),
                 (Output("esm_raw", shape),), lambda r: {"esm_raw": esm_downsample(r["shadow_atlas"],
                                                                                      params.esm_c)}, rel,
                 description="4x4 raw texels -> mean(exp(c * depth)) in an R32F target"),
        PassSpec("esm_blur_x", "fog/esm.cl", "esm_blur_x", grid, IMAGE_GROUP,
                 (Image("src", "esm_raw"), Buffer("dst", "esm_x"), Scalar("tile_width", n // 4, "int32")),
                 (Output("esm_x", shape),), lambda r: {"esm_x": box_blur_x(r["esm_raw"], n // 4)}, rel,
                 defines={"ESM_BLUR_RADIUS": ESM_BLUR_RADIUS}, description="separable box filter, x"),
        PassSpec("esm_blur_y", "fog/esm.cl", "esm_blur_y", grid, IMAGE_GROUP,
                 (Image("src", "esm_x"), Buffer("dst", "esm")),
                 (Output("esm", shape),), lambda r: {"esm": box_blur_y(r["esm_x"])}, rel,
                 defines={"ESM_BLUR_RADIUS": ESM_BLUR_RADIUS}, description="separable box filter, y"),
    ]


def _froxel_passes(spec: FogSize, params, slices: int, shadow_args, defines, group, split: bool, pcf: bool,
                   noise_texture: bool):
    width, height = spec.volume
    grid = (width, height, slices)
    noise_args = (Image("noise", "noise", "r32f", dims=3), Sampler("noise_sampler", addressing="repeat")) \
        if noise_texture else ()
    fog_args = noise_args + (Scalar("fog", params.fog), Scalar("wind", params.wind))
    camera = tuple(Scalar(n, v) for n, v in params.camera_vectors())
    lighting = shadow_args + (Buffer("cascades", "cascades"), Buffer("lights", "lights"),
                              Scalar("num_lights", len(LIGHTS) // 2, "int32")) + camera + tuple(
        Scalar(n, v) for n, v in params.lighting_vectors())
    froxel_shape = (slices, height, width, 4)
    # A PCF tap compares depths: a rounding difference can flip one of 16 taps (1/16 of the sun) in a few cells.
    tol = Tolerance(max_abs=2e-4, max_rel=1e-3, max_bad_fraction=0.01 if pcf else 0.0)

    def lit(r, density):
        return froxel_lighting(r, params, grid, density, pcf)

    if not split:
        return [PassSpec("density_lighting", "fog/froxels.cl", "fog_density_lighting", grid, group,
                         (Buffer("froxels", "froxels"),) + fog_args + lighting,
                         (Output("froxels", froxel_shape, "float16"),),
                         lambda r: {"froxels": _half(lit(r, froxel_density(r, params, grid)))}, tol, defines,
                         "Perlin density, height falloff, sun (shadowed), ambient, point lights, phase gradient")]
    return [
        PassSpec("density", "fog/froxels.cl", "fog_density", grid, VOLUME_GROUP,
                 (Buffer("density", "density"),) + fog_args + camera,
                 (Output("density", (slices, height, width), "float16"),),
                 lambda r: {"density": _half(froxel_density(r, params, grid))}, Tolerance(1e-6, 1e-3), defines,
                 "Perlin density with height falloff"),
        PassSpec("lighting", "fog/froxels.cl", "fog_lighting", grid, group,
                 (Buffer("froxels", "froxels"), Buffer("density", "density")) + lighting,
                 (Output("froxels", froxel_shape, "float16"),), lambda r: {"froxels": _half(lit(r, r["density"]))},
                 tol, defines,
                 "sun (shadowed), ambient, point lights, phase gradient, times the density volume"),
    ]


def _column_passes(spec: FogSize, params, slices: int, float3: bool) -> list[PassSpec]:
    width, height = spec.volume
    camera = tuple(Scalar(n, v) for n, v in params.camera_vectors())
    volume_shape = (slices, height, width, 4)
    screen_w, screen_h = spec.screen
    scene, channels = ("scene_rgb", 3) if float3 else ("scene", 4)
    return [
        PassSpec("accumulate", "fog/accumulate.cl", "fog_accumulate", (width, height), COLUMN_GROUP,
                 (Buffer("froxels", "froxels"), Buffer("volume", "volume"), Scalar("slices", slices, "int32"))
                 + camera, (Output("volume", volume_shape, "float16"),),
                 lambda r: {"volume": _half(accumulate(r["froxels"], params))}, Tolerance(1e-4, 1e-3),
                 description="march the depth slices: in-scattering and Beer-Lambert transmittance"),
        PassSpec("apply", "fog/apply.cl", "fog_apply", (screen_w, screen_h), SCREEN_GROUP,
                 (Image("volume", "volume", "rgba16f", dims=3), Sampler("volume_sampler"), Buffer("depth", "depth"),
                  Buffer("scene", scene), Buffer("fogged", "fogged"),
                  Scalar("range", (params.near_m, params.far_m, slices, 0.0))),
                 (Output("fogged", (screen_h, screen_w, channels), "float16"),),
                 lambda r: {"fogged": _half(apply(r["volume"], r["depth"], r[scene], params))},
                 Tolerance(2e-4, 1e-3), defines={"COLOR_FLOAT3": None} if float3 else {},
                 description="one trilinear volume fetch per pixel: colour * transmittance + in-scattering"),
    ]


def _images(plan: EffectPlan, r) -> list[ImageSpec]:
    r = {k: v.astype(np.float32) if v.dtype == np.float16 else v for k, v in r.items()}
    volume = r["volume"]
    slices = volume.shape[0]
    picks = [max(slices // 8 - 1, 0), slices // 4 - 1, slices // 2 - 1, slices - 1]
    params = PARAMS
    depth_of = lambda k: params.near_m + (params.far_m - params.near_m) * ((k + 1) / slices) ** 2  # noqa: E731
    tone = lambda x: 2.0 * x / (1.0 + 2.0 * x)  # Reinhard with exposure 2  # noqa: E731
    scatter = [Panel(f"slice {k} ({depth_of(k):.1f} m)", tone(volume[k, ..., :3])) for k in picks]
    trans = [Panel(f"slice {k} ({depth_of(k):.1f} m)", volume[k, ..., 3], "gray", 0.0, 1.0) for k in picks]
    cut = volume[:, volume.shape[1] // 2]
    scatter.append(Panel("x-z cut, middle row (depth down)", tone(cut[..., :3])))
    trans.append(Panel("x-z cut, middle row (depth down)", cut[..., 3], "gray", 0.0, 1.0))
    scene = r["scene_rgb"] if "scene_rgb" in r else r["scene"][..., :3]
    fogged = r["fogged"][..., :3]
    shadow = r["esm"] if "esm" in r else r["shadow_atlas"]
    shadow_title = "ESM, log(mean exp(c z))" if "esm" in r else "raw cascades (light depth)"
    shadow_data = np.log(np.maximum(shadow, 1e-30)) if "esm" in r else shadow
    return [
        ImageSpec("fog_inscattering.png", f"fog in-scattering, accumulated ({plan.variant})", tuple(scatter)),
        ImageSpec("fog_transmittance.png", f"fog transmittance ({plan.variant})", tuple(trans)),
        ImageSpec("fog_scene.png", f"alley without and with volumetric fog ({plan.variant})",
                  (Panel("lighting buffer (no fog)", tone(scene)), Panel("fogged", tone(fogged)))),
        ImageSpec("fog_shadow.png", "sun shadow input, 4 cascades", (Panel(shadow_title, shadow_data, "magma"),)),
    ]


# ---- numpy references (float64 over the same inputs; constants rounded to float32 as the kernels get them) ----

def _half(values) -> np.ndarray:
    """A result stored to a 16-bit float surface: rounded to the nearest even half, as vstore_half does."""
    return np.asarray(values, np.float64).astype(np.float16)


def _f32(values) -> np.ndarray:
    return np.asarray(values, np.float32).astype(np.float64)


def esm_downsample(atlas: np.ndarray, esm_c: float) -> np.ndarray:
    h, w = atlas.shape
    return np.exp(_f32(esm_c) * atlas.astype(np.float64)).reshape(h // 4, 4, w // 4, 4).mean(axis=(1, 3))


def box_blur_x(image: np.ndarray, tile: int) -> np.ndarray:
    rows, width = image.shape
    r = ESM_BLUR_RADIUS
    padded = np.pad(image.astype(np.float64).reshape(rows, width // tile, tile), ((0, 0), (0, 0), (r, r)), "edge")
    return (sum(padded[..., i:i + tile] for i in range(2 * r + 1)) / (2 * r + 1)).reshape(rows, width)


def box_blur_y(image: np.ndarray) -> np.ndarray:
    r = ESM_BLUR_RADIUS
    padded = np.pad(image.astype(np.float64), ((r, r), (0, 0)), "edge")
    return sum(padded[j:j + image.shape[0]] for j in range(2 * r + 1)) / (2 * r + 1)


def _vec(params: FogParams, name: str) -> np.ndarray:
    table = dict(params.camera_vectors() + params.lighting_vectors())
    return _f32(table[name])


def froxel_geometry(params: FogParams, grid):
    """Cell rays (h, w, 3, view depth 1), view depths (slices,), world positions (slices, h, w, 3)."""
    width, height, slices = grid
    ndc_x = (np.arange(width) + 0.5) / width * 2.0 - 1.0
    ndc_y = 1.0 - (np.arange(height) + 0.5) / height * 2.0
    fwd, right, up, pos = (_vec(params, n) for n in ("cam_fwd", "cam_right", "cam_up", "cam_pos"))
    ray = fwd[:3] + (ndc_x * right[3])[None, :, None] * right[:3] + (ndc_y * up[3])[:, None, None] * up[:3]
    s = (np.arange(slices) + 0.5) / slices
    view_depth = pos[3] + (fwd[3] - pos[3]) * s * s
    return ray, view_depth, pos[:3] + ray[None] * view_depth[:, None, None, None]


def froxel_density(r, params: FogParams, grid) -> np.ndarray:
    _, _, world = froxel_geometry(params, grid)
    fog, wind = _f32(params.fog), _f32(params.wind)
    p = world * fog[2] + wind[:3] * wind[3]
    if "noise" in r:
        uvw = p / NOISE_TEXTURE_PERIOD
        noise = sample_linear_3d(r["noise"].astype(np.float64)[..., None], uvw[..., 0], uvw[..., 1], uvw[..., 2],
                                 repeat=True)[..., 0]
    else:
        noise = gradient_noise3(p[..., 0], p[..., 1], p[..., 2], NOISE_TEXTURE_PERIOD)
    return fog[0] * np.maximum(1.0 + fog[3] * noise, 0.0) * np.exp(-fog[1] * np.maximum(world[..., 1], 0.0))


def _sun_shadow(r, params: FogParams, world, view_depth, pcf: bool) -> np.ndarray:
    cas = r["cascades"].astype(np.float64)
    k = sum((view_depth > cas[4 + i, 0]).astype(np.int64) for i in range(3))[:, None, None]
    rel = world - cas[k, :3]
    inv_radius = 1.0 / cas[k, 3]
    right, up, fwd = (_vec(params, n)[:3] for n in ("light_right", "light_up", "light_fwd"))
    u = 0.5 + 0.5 * (rel @ right) * inv_radius
    v = 0.5 - 0.5 * (rel @ up) * inv_radius
    depth = (world @ fwd - cas[4 + k, 1]) * cas[4 + k, 2]
    shadow_params = _vec(params, "shadow_params")
    if pcf:
        atlas = r["shadow_atlas"]
        n = atlas.shape[1] // 4
        tx, ty = np.floor(u * n).astype(np.int64), np.floor(v * n).astype(np.int64)
        lit = np.zeros(u.shape)
        for j in range(4):
            for i in range(4):
                occ = atlas[np.clip(ty + 4 * j - 6, 0, n - 1), k * n + np.clip(tx + 4 * i - 6, 0, n - 1)]
                lit += depth - shadow_params[1] <= occ
        return lit / 16.0
    esm = r["esm"].astype(np.float64)
    texels = esm.shape[1] // 4
    uc = np.clip(u, 0.5 / texels, 1.0 - 0.5 / texels)
    vc = np.clip(v, 0.5 / texels, 1.0 - 0.5 / texels)
    occluders = sample_linear_2d(esm, (k + uc) * 0.25, vc)
    return np.clip(occluders * np.exp(-shadow_params[0] * depth), 0.0, 1.0)


def froxel_lighting(r, params: FogParams, grid, density: np.ndarray, pcf: bool) -> np.ndarray:
    ray, view_depth, world = froxel_geometry(params, grid)
    shadow = _sun_shadow(r, params, world, view_depth, pcf)
    towards, away = _vec(params, "phase_towards")[:3], _vec(params, "phase_away")[:3]
    cos_to_sun = -(ray / np.linalg.norm(ray, axis=2, keepdims=True)) @ _vec(params, "light_fwd")[:3]
    phase = away + (towards - away) * (0.5 + 0.5 * cos_to_sun)[..., None]
    light = _vec(params, "sun_colour")[:3] * (shadow[..., None] * phase[None]) + _vec(params, "ambient")[:3]
    for pr, ci in zip(r["lights"][0::2].astype(np.float64), r["lights"][1::2].astype(np.float64)):
        d = world - pr[:3]
        d2 = np.sum(d * d, axis=3)
        window = np.clip(1.0 - d2 / (pr[3] * pr[3]), 0.0, 1.0)
        light = light + ci[:3] * (ci[3] * window * window / (1.0 + d2))[..., None]
    density = np.asarray(density, np.float64)
    return np.concatenate([light * density[..., None], density[..., None]], axis=3)


def accumulate(froxels: np.ndarray, params: FogParams) -> np.ndarray:
    slices, height, width, _ = froxels.shape
    ray, _, _ = froxel_geometry(params, (width, height, slices))
    ray_length = np.linalg.norm(ray, axis=2)
    near, far = _vec(params, "cam_pos")[3], _vec(params, "cam_fwd")[3]
    f = froxels.astype(np.float64)
    out = np.zeros(froxels.shape)
    scattered, transmittance, depth_near = np.zeros((height, width, 3)), np.ones((height, width)), near
    for z in range(slices):
        depth_far = near + (far - near) * ((z + 1.0) / slices) ** 2
        step = (depth_far - depth_near) * ray_length
        scattered = scattered + (transmittance * step)[..., None] * f[z, ..., :3]
        transmittance = transmittance * np.exp(-f[z, ..., 3] * step)
        out[z, ..., :3], out[z, ..., 3] = scattered, transmittance
        depth_near = depth_far
    return out


def apply(volume: np.ndarray, depth: np.ndarray, scene: np.ndarray, params: FogParams) -> np.ndarray:
    height, width = depth.shape
    slices = volume.shape[0]
    near, far = _f32(params.near_m), _f32(params.far_m)
    s = np.sqrt(np.clip((depth.astype(np.float64) - near) / (far - near), 0.0, 1.0))
    u = np.broadcast_to((np.arange(width) + 0.5) / width, (height, width))
    v = np.broadcast_to(((np.arange(height) + 0.5) / height)[:, None], (height, width))
    fog = sample_linear_3d(volume.astype(np.float64), u, v, s - 0.5 / slices)
    rgb = scene[..., :3] * fog[..., 3:4] + fog[..., :3]
    if scene.shape[2] == 3:
        return rgb
    return np.concatenate([rgb, (scene[..., 3] * fog[..., 3])[..., None]], axis=2)


EFFECT = Effect(name="fog", description="volumetric fog: ESM, froxel density/lighting, accumulation, apply",
                passes=PASSES, variants=VARIANTS, build=_build, images=_images, exclusive=EXCLUSIVE)
