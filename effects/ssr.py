"""Screen-space reflections (AC4 talk, "Screenspace reflections"): mask of 64 coarse rays per 64x64 block, raymarch
in two-half-res-pixel steps with one refinement step, separable bilateral blur with push-pull hole fill, upsample
rejecting on reflectivity mismatch and blending over the scene (the talk's "5 main steps"; it names no separate
composite pass). Kernels: shaders/ssr/ssr.cl. Scene: a procedural wet Havana alley ray-cast with numpy
(effects/ssr_scene.py); the numpy references of the passes: effects/ssr_reference.py.

Every pass has a numpy float32 reference written operation by operation like the kernel (the kernels disable FP
contraction), so discrete decisions (hit or miss, mask tile set or not) agree; the tolerances below allow the rare
flip from a different rounding of a library function.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, replace

import numpy as np

from gcnsim.isa.image_formats import IMAGE_FORMATS, quantise

from . import esram
from .ssr_reference import (BLOCK, COARSE, F32, REFL_MIN, STEP_PX, TILE, SsrCamera, blur, camera_for,  # noqa: F401
                            composite, hiz_atlas_shape, hiz_cell_count, hiz_pyramid, mask_pass, raymarch_pass,
                            upsample)
from .ssr_scene import (ALLEY_HALF_WIDTH_M, BACK_WALL_HEIGHT_M, BACK_WALL_Z_M, BOXES, CAMERA_PITCH_DEG,  # noqa: F401
                        CAMERA_POS_M, SKY_Z, _wall_height, render_alley)
from .base import Buffer, Effect, EffectPlan, Image, ImageSpec, Output, Panel, PassSpec, Scalar, Tolerance

SOURCE = "ssr/ssr.cl"
# Full: 900p, the resolution AC4 shipped at on both consoles (a later PS4 patch went to 1080p), with half-resolution
# inputs (800x450); small: for tests.
SIZES = {"small": (512, 288), "full": (1600, 900)}
MAX_STEPS = {"small": 48, "full": 128}
HIZ_LEVELS = 5
CAMERA = dict(fov_y_deg=60.0, max_dist_m=30.0, thickness_m=0.6, near_m=0.1)

VARIANTS = {
    "default": "linear march, separate mask and raymarch passes, group early-out on the mask",
    "linear": "simple fixed-step march (the talk's final choice; same as default)",
    "hiz": "Hi-Z min/max pyramid pass + level selection in the march (the talk's first implementation)",
    "separate": "mask and raymarch as two passes (the talk's final choice; same as default)",
    "fused-lds": "mask and raymarch fused in one kernel: mask in LDS, barriers (the talk measured a slowdown)",
    "earlyout": "whole work-groups leave when their mask tile is empty (same as default)",
    "no-earlyout": "every reflective pixel is marched, the mask is ignored by the march",
    "relaxed": "built as a console HLSL compiler builds: -cl-fast-relaxed-math, native rcp/sqrt/exp/divide",
    "ieee": "the same source built with OpenCL's correctly rounded math",
}
VARIANTS.update(esram.VARIANTS)
EXCLUSIVE = (("linear", "hiz"), ("separate", "fused-lds"), ("earlyout", "no-earlyout"), ("relaxed", "ieee"),
             esram.EXCLUSIVE)
# Xbox One ESRAM candidates in priority order (effects/esram.py): the half-resolution reflection targets, the
# mask and Hi-Z, then the half-resolution inputs.
ESRAM_CANDIDATES = ("raw", "blur_h", "blurred", "mask", "hiz", "depth_half", "colour_half", "normal_half")
PASS_NAMES = ("hiz", "mask", "raymarch", "mask_raymarch", "blur_h", "blur_v", "upsample")

# Tolerances (|pocl - ref| <= max_abs + max_rel |ref| per element; max_bad_fraction of elements may flip).
MASK_TOL = Tolerance(max_abs=0.0, max_bad_fraction=0.002)          # tile flags: exact but for rare rounding flips
MARCH_TOL = Tolerance(max_abs=1e-4, max_rel=1e-3, max_bad_fraction=0.002)   # + 1 half ulp of the RGBA16F store
BLUR_TOL = Tolerance(max_abs=2e-5, max_rel=1e-3, max_bad_fraction=0.0)   # exp() a few ulps; 1 half ulp
EXACT_TOL = Tolerance(max_abs=1e-6, max_rel=1e-6)
# R11G11B10F (the lit colour target: colour only, alpha is 1): 6 and 5 mantissa bits, so f32 results an ulp apart
# can round to neighbouring values one 10-bit ulp (2^-5 relative) apart
R11G11B10F_TOL = Tolerance(max_abs=1e-6, max_rel=2.0 ** -5)
R11G11B10F = IMAGE_FORMATS["r11g11b10f"]


def camera(size: str) -> SsrCamera:
    return camera_for(*SIZES[size], CAMERA)


@functools.lru_cache(maxsize=2)
def scene(size: str) -> dict[str, np.ndarray]:
    """Half- and full-resolution inputs of the alley (see ssr_render_alley)."""
    width, height = SIZES[size]
    full = render_alley(width, height, CAMERA["fov_y_deg"])
    half = render_alley(width // 2, height // 2, CAMERA["fov_y_deg"])
    rng = np.random.default_rng(2013)
    # Pre-computed non-uniform jittered distribution: one random offset inside each of the 8x8 strata, squashed
    # towards the stratum centre by a random power so the pattern is neither a grid nor white noise.
    jitter = rng.random((64, 2)) ** rng.uniform(0.7, 1.4, (64, 1))
    # Surface formats (docs/effects-ssr-gi-rain.md "Surface formats"): depth R32F, normal + gloss and colour +
    # reflectivity RGBA16F, pre-quantised here so PoCL, the emulator and the references read the same values.
    f16 = np.float16
    return {
        "depth_half": half["depth"], "normal_half": half["normal_gloss"].astype(f16),
        "colour_half": half["colour_refl"].astype(f16), "colour_full": full["colour_refl"].astype(f16),
        "depth_full": full["depth"], "jitter": jitter.astype(np.float32),
    }


def _f32(r) -> dict[str, np.ndarray]:
    """The resources as the kernels compute with them: 16-bit float surfaces converted to f32."""
    return {k: v.astype(F32) if v.dtype == np.float16 else v for k, v in r.items()}


def _f16(values: np.ndarray) -> np.ndarray:
    """An f32 result stored to an RGBA16F surface: round to nearest even, as vstore_half4."""
    return np.asarray(values, F32).astype(np.float16)


def camera_args(size: str) -> tuple[Scalar, Scalar, Scalar]:
    cam = camera(size)
    return (Scalar("camf", [cam.tan_x, cam.tan_y, cam.max_dist_m, cam.thickness_m]),
            Scalar("near_m", cam.near_m), Scalar("half_size", [cam.width, cam.height], "int32"))


def _layout(size: str) -> dict[str, int]:
    width, height = SIZES[size]
    hw, hh = width // 2, height // 2
    return dict(fw=width, fh=height, hw=hw, hh=hh, tiles_x=-(-hw // 8), tiles_y=-(-hh // 8),
                blocks_x=-(-hw // 64), blocks_y=-(-hh // 64))


def _images():
    return (Image("depth", "depth_half"), Image("normal", "normal_half", "rgba16f"),
            Image("colour", "colour_half", "rgba16f"))


@dataclass(frozen=True)
class _Ctx:
    """What every pass of one plan shares: sizes, camera arguments, defines."""
    lay: dict
    cam: SsrCamera
    cam_args: tuple
    defines: dict
    steps: int
    early_out: bool
    hiz: bool

    @property
    def raw_shape(self):
        return (self.lay["hh"], self.lay["hw"], 4)

    @property
    def mask_shape(self):
        return (self.lay["tiles_y"], self.lay["tiles_x"])


def build(choices: frozenset[str], size: str) -> EffectPlan:
    hiz, early_out = "hiz" in choices, "no-earlyout" not in choices
    ctx = _Ctx(lay=_layout(size), cam=camera(size), cam_args=camera_args(size), steps=MAX_STEPS[size],
               defines={"EARLY_OUT": int(early_out), "HIZ": int(hiz), "MAX_STEPS": MAX_STEPS[size],
                        "HIZ_LEVELS": HIZ_LEVELS}, early_out=early_out, hiz=hiz)
    passes = [_hiz_pass(ctx)] if hiz else []
    passes += _fused_pass(ctx) if "fused-lds" in choices else _mask_and_march_passes(ctx)
    passes += _blur_passes(ctx) + [_upsample_pass(ctx)]
    math = "ieee" if "ieee" in choices else "relaxed"
    plan = EffectPlan("ssr", "", size, scene(size), tuple(replace(p, math=math) for p in passes))
    return esram.planned(plan, choices, ESRAM_CANDIDATES)


def _hiz_pass(ctx: _Ctx) -> PassSpec:
    lay = ctx.lay
    atlas_w, atlas_h = hiz_atlas_shape(lay["hw"], lay["hh"], HIZ_LEVELS)
    cells = hiz_cell_count(lay["hw"], lay["hh"], HIZ_LEVELS)
    return PassSpec(
        name="hiz", source=SOURCE, kernel="ssr_hiz", global_size=(-(-cells // 64) * 64,), local_size=(64,),
        args=(Image("depth", "depth_half"), Buffer("atlas", "hiz", read_only=False)) + ctx.cam_args,
        outputs=(Output("hiz", (atlas_h, atlas_w)),), defines=ctx.defines, tolerance=EXACT_TOL,
        reference=lambda r: {"hiz": hiz_pyramid(r["depth_half"], HIZ_LEVELS)},
        description="min/max depth pyramid, levels 1-5, one R32F atlas")


def _refs(ctx: _Ctx):
    return (functools.partial(mask_pass, cam=ctx.cam, max_steps=ctx.steps),
            functools.partial(raymarch_pass, cam=ctx.cam, max_steps=ctx.steps, early_out=ctx.early_out))


def _fused_pass(ctx: _Ctx) -> list[PassSpec]:
    lay, (mask_ref, march_ref) = ctx.lay, _refs(ctx)
    hiz_binding = Image("hiz", "hiz" if ctx.hiz else "depth_half")
    return [PassSpec(
        name="mask_raymarch", source=SOURCE, kernel="ssr_mask_raymarch",
        global_size=(lay["blocks_x"] * lay["blocks_y"] * 64,), local_size=(64,),
        args=_images() + (hiz_binding, Buffer("jitter", "jitter"), Buffer("mask", "mask", read_only=False),
                          Buffer("raw", "raw", read_only=False)) + ctx.cam_args
        + (Scalar("blocks_x", lay["blocks_x"], "int32"),),
        outputs=(Output("mask", ctx.mask_shape, "uint8"), Output("raw", ctx.raw_shape, "float16")),
        defines=ctx.defines, tolerance=MARCH_TOL, reference=lambda r: _fused_ref(_f32(r), mask_ref, march_ref),
        description="mask rays into LDS, barrier, march the marked tiles of the 64x64 block")]


def _mask_and_march_passes(ctx: _Ctx) -> list[PassSpec]:
    lay, (mask_ref, march_ref) = ctx.lay, _refs(ctx)
    hiz_binding = Image("hiz", "hiz" if ctx.hiz else "depth_half")    # linear: bound, never read
    mask = PassSpec(
        name="mask", source=SOURCE, kernel="ssr_mask",
        global_size=(lay["blocks_x"] * lay["blocks_y"] * 64,), local_size=(64,),
        args=_images() + (Buffer("jitter", "jitter"), Buffer("mask", "mask", read_only=False)) + ctx.cam_args
        + (Scalar("blocks_x", lay["blocks_x"], "int32"),),
        outputs=(Output("mask", ctx.mask_shape, "uint8"),), defines=ctx.defines, tolerance=MASK_TOL,
        reference=lambda r: {"mask": mask_ref(_f32(r))},
        description="64 coarse jittered rays per 64x64 block (4x step, 4x tolerance), scatter-write 8x8 tiles")
    march = PassSpec(
        name="raymarch", source=SOURCE, kernel="ssr_raymarch",
        global_size=(lay["tiles_x"] * 8, lay["tiles_y"] * 8), local_size=(8, 8),
        args=_images() + (hiz_binding, Buffer("mask", "mask"), Buffer("raw", "raw", read_only=False)) + ctx.cam_args,
        outputs=(Output("raw", ctx.raw_shape, "float16"),), defines=ctx.defines, tolerance=MARCH_TOL,
        reference=lambda r: {"raw": _f16(march_ref(_f32(r)))},
        description="steps of 2 half-res pixels, one half step to refine; 8x8 groups leave early on the mask")
    return [mask, march]


def _blur_passes(ctx: _Ctx) -> list[PassSpec]:
    lay, passes = ctx.lay, []
    for name, direction, src, dst in (("blur_h", (1, 0), "raw", "blur_h"), ("blur_v", (0, 1), "blur_h", "blurred")):
        passes.append(PassSpec(
            name=name, source=SOURCE, kernel="ssr_blur",
            global_size=(lay["tiles_x"] * 8, lay["tiles_y"] * 8), local_size=(8, 8),
            args=(Buffer("src", src), Buffer("dst", dst, read_only=False), Image("normal", "normal_half", "rgba16f"),
                  Image("colour", "colour_half", "rgba16f"), Buffer("mask", "mask")) + ctx.cam_args
            + (Scalar("dir", list(direction), "int32"),),
            outputs=(Output(dst, ctx.raw_shape, "float16"),), defines=ctx.defines, tolerance=BLUR_TOL,
            reference=functools.partial(_blur_ref, src=src, dst=dst, direction=direction),
            description="bilateral (gloss, availability) blur; holes inside the mask get a larger radius"))
    return passes


def _upsample_pass(ctx: _Ctx) -> PassSpec:
    lay = ctx.lay
    full_groups = (-(-lay["fw"] // 8) * 8, -(-lay["fh"] // 8) * 8)
    return PassSpec(
        name="upsample", source=SOURCE, kernel="ssr_upsample", global_size=full_groups, local_size=(8, 8),
        args=(Buffer("half_refl", "blurred"), Image("half_colour", "colour_half", "rgba16f"),
              Image("full_colour", "colour_full", "rgba16f"),
              Image("out", "final", "r11g11b10f", access="write_only"))
        + ctx.cam_args,
        outputs=(Output("final", (lay["fh"], lay["fw"], 3)),), defines=ctx.defines, tolerance=R11G11B10F_TOL,
        reference=lambda r: {"final": quantise(R11G11B10F, _upsample_ref(_f32(r))[..., :3])},
        description="bilinear from half res, taps with mismatched reflectivity rejected, blended over the scene")


def _fused_ref(r, mask_ref, march_ref) -> dict[str, np.ndarray]:
    mask = mask_ref(r)
    return {"mask": mask, "raw": _f16(march_ref({**r, "mask": mask}))}


def _blur_ref(r, src: str, dst: str, direction) -> dict[str, np.ndarray]:
    r = _f32(r)
    return {dst: _f16(blur(r[src], r["normal_half"], r["colour_half"], r["mask"], direction))}


def _upsample_ref(r) -> np.ndarray:
    return composite(r["colour_full"], upsample(r["blurred"], r["colour_half"], r["colour_full"]))


def images(plan: EffectPlan, r) -> list[ImageSpec]:
    lay = _layout(plan.size)
    r = _f32(r)
    mask_px = np.kron(r["mask"].astype(np.float32), np.ones((8, 8), np.float32))[:lay["hh"], :lay["hw"]]
    refl = r["colour_half"][..., 3]
    tone = lambda c: np.clip(c[..., :3] / (1.0 + c[..., :3]) * 1.6, 0, 1)
    panels = (
        Panel("reflection mask (8x8 tiles) x reflectivity", mask_px * np.maximum(refl, 0.15), "magma", 0, 1),
        Panel("raw reflections (half res)", tone(r["raw"])),
        Panel("blurred + hole-filled (half res)", tone(r["blurred"])),
        Panel("availability after blur", r["blurred"][..., 3], "gray", 0, 1),
        Panel("scene without SSR", tone(r["colour_full"])),
        Panel("upsampled over the scene", tone(r["final"])),
    )
    return [ImageSpec(f"ssr-{plan.variant}-{plan.size}.png", f"SSR ({plan.variant}, {plan.size})", panels)]


def statistics(size: str) -> dict:
    """The scene's reflective fraction: the share of full-resolution pixels whose reflectivity reaches REFL_MIN,
    i.e. that trace a ray (the talk: reflections take 5-60% of the screen; about 1 ms on an average scene with a
    couple of puddles, about 2 ms fully reflective)."""
    refl = scene(size)["colour_full"][..., 3]
    return {"reflective_fraction": round(float(np.mean(refl >= REFL_MIN)), 4),
            "reflectivity_threshold": round(float(REFL_MIN), 4)}


EFFECT = Effect(name="ssr", description="screen-space reflections: mask, raymarch, bilateral blur, upsample",
                passes=PASS_NAMES, variants=VARIANTS, build=build, images=images, exclusive=EXCLUSIVE,
                statistics=statistics)
