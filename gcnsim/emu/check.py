"""Compare the emulator's buffers with PoCL's: exact for integers; for floats within an ulp bound, or an absolute
bound scaled to the buffer's magnitude (fused vs unfused multiply-add and different math libraries make
results near zero differ by more ulps than their size warrants). See docs/emulator.md "Checking against PoCL"."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from gcnsim.isa.image_formats import IMAGE_FORMATS, texels_to_memory

FLOAT_ULPS = 64               # element passes if within this many ulps of PoCL's value ...
FLOAT_ABS_FRACTION = 1e-5     # ... or within this fraction of the buffer's largest PoCL magnitude


@dataclass(frozen=True)
class BufferCheck:
    name: str
    ok: bool
    elements: int
    mismatches: int
    first_index: int | None = None
    emulator_value: float | int | None = None
    pocl_value: float | int | None = None
    max_ulps: float = 0.0
    reference: str = "PoCL"        # the functional reference: PoCL (OpenCL C) or lavapipe (GLSL/HLSL)

    def describe(self) -> str:
        if self.ok and self.mismatches:
            return (f"{self.name}: {self.mismatches} of {self.elements} elements differ, within the pass's allowed "
                    f"fraction (first at index {self.first_index}: emulator {self.emulator_value!r}, "
                    f"{self.reference} {self.pocl_value!r})")
        if self.ok:
            extra = f" (max {self.max_ulps:.0f} ulp)" if self.max_ulps else ""
            return f"{self.name}: {self.elements} elements match{extra}"
        return (f"{self.name}: {self.mismatches} of {self.elements} elements differ; first at index "
                f"{self.first_index}: emulator {self.emulator_value!r}, {self.reference} {self.pocl_value!r}")


def ulp_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Ulps between two float arrays of the same dtype (0 for equal values, inf for NaN against non-NaN)."""
    itype = {2: np.int16, 4: np.int32, 8: np.int64}[a.dtype.itemsize]
    ia = a.view(itype).astype(np.int64)
    ib = b.view(itype).astype(np.int64)
    top = np.int64(1) << (a.dtype.itemsize * 8 - 1)
    ia = np.where(ia < 0, -(ia + top), ia)           # lexicographic order of the IEEE patterns
    ib = np.where(ib < 0, -(ib + top), ib)
    dist = np.abs(ia - ib).astype(np.float64)
    nan_a, nan_b = np.isnan(a), np.isnan(b)
    dist = np.where(nan_a & nan_b, 0.0, np.where(nan_a | nan_b, np.inf, dist))
    return dist


def compare_buffer(name: str, emulated: np.ndarray, reference: np.ndarray, *, ulps: int = FLOAT_ULPS,
                   abs_fraction: float = FLOAT_ABS_FRACTION, max_abs: float = 0.0, max_rel: float = 0.0,
                   max_bad_fraction: float = 0.0) -> BufferCheck:
    """max_abs/max_rel/max_bad_fraction: an effect pass's declared tolerance (effects.base.Tolerance), which also
    admits an element (floats), and the fraction of elements allowed to differ (a search step flipping)."""
    a = np.asarray(emulated).reshape(-1)
    b = np.asarray(reference).reshape(-1)
    if a.shape != b.shape or a.dtype != b.dtype:
        return BufferCheck(name, False, b.size, b.size, 0, None, None)
    if a.dtype.kind == "f":
        dist = ulp_distance(a, b)
        finite = np.isfinite(b)
        scale = float(np.abs(b[finite]).max()) if finite.any() else 0.0
        with np.errstate(invalid="ignore"):
            close = np.abs(a.astype(np.float64) - b.astype(np.float64)) <= abs_fraction * scale
        with np.errstate(invalid="ignore"):
            declared = np.abs(a.astype(np.float64) - b.astype(np.float64)) <= max_abs + max_rel * np.abs(b)
        ok = (dist <= ulps) | close | declared | (a == b)
        bad = np.flatnonzero(~ok)
        max_ulps = float(dist[np.isfinite(dist)].max()) if np.isfinite(dist).any() else 0.0
    else:
        bad = np.flatnonzero(a != b)
        max_ulps = 0.0
    if bad.size == 0:
        return BufferCheck(name, True, b.size, 0, max_ulps=max_ulps)
    i = int(bad[0])
    passed = bad.size <= max_bad_fraction * b.size
    return BufferCheck(name, passed, b.size, int(bad.size), i, a[i].item(), b[i].item(), max_ulps)


# unorm8 texels filtered: llvmpipe (lavapipe) lerps them in 8.8 fixed point (8-bit weights), the emulator with float
# weights; measured on sampler_shared.comp, up to 0.39 LSB apart before the store, so a written unorm8 texel may
# round 1 LSB the other way (docs/emulator.md). Float texels filter to within 1 ulp and compare exactly.
UNORM_LSB = 1


def compare_outputs(emulated: dict, reference: dict, reference_name: str = "PoCL", unorm_images=(),
                    small_float_images=(), **tolerances) -> list[BufferCheck]:
    """Every buffer the reference (PoCL, or lavapipe for GLSL/HLSL) returned, in its order. `unorm_images`: the
    names of written unorm8 images, compared within UNORM_LSB; `small_float_images`: written r11g11b10f images,
    compared within one step of each channel's small float (SMALL_FLOAT_STEPS)."""
    results = []
    for name, ref in reference.items():
        if name not in emulated:
            check = BufferCheck(name, False, int(np.asarray(ref).size), int(np.asarray(ref).size))
        elif name in small_float_images:
            check = _compare_small_floats(name, np.asarray(emulated[name]), np.asarray(ref))
        elif name in unorm_images:
            check = dataclasses.replace(compare_buffer(
                name, np.asarray(emulated[name]).astype(np.float32), np.asarray(ref).astype(np.float32), ulps=0,
                abs_fraction=0.0, max_abs=UNORM_LSB), max_ulps=0.0)
        else:
            check = compare_buffer(name, emulated[name], ref, **tolerances)
        results.append(dataclasses.replace(check, reference=reference_name))
    return results


# r11g11b10f stores: lavapipe (llvmpipe) rounds float32 toward zero to the 6/6/5-bit mantissas, the emulator to
# nearest even (an assumption, gcnsim/isa/image_formats.py); measured on tests/shaders/radv/r11g11b10f.comp: 1499
# of 3072 channels one step below the emulator's, none above (docs/emulator.md)
SMALL_FLOAT_STEPS = 1


def _compare_small_floats(name: str, emulated: np.ndarray, reference: np.ndarray) -> BufferCheck:
    fmt = IMAGE_FORMATS["r11g11b10f"]
    if emulated.shape != reference.shape:
        return BufferCheck(name, False, reference.size, reference.size, 0, None, None)
    words = [texels_to_memory(fmt, x).view("<u4").astype(np.int64) for x in (emulated, reference)]
    steps, shift = [], 0
    for bits in fmt.packed_bits:                       # per channel: the difference of the small-float patterns
        fields = [(w >> shift) & ((1 << bits) - 1) for w in words]
        steps.append(np.abs(fields[0] - fields[1]))
        shift += bits
    bad = np.flatnonzero(np.stack(steps, axis=-1).reshape(-1) > SMALL_FLOAT_STEPS)
    a, b = emulated.reshape(-1), reference.reshape(-1)
    if bad.size == 0:
        return BufferCheck(name, True, b.size, 0)
    i = int(bad[0])
    return BufferCheck(name, False, b.size, int(bad.size), i, a[i].item(), b[i].item())


def small_float_image_names(launch) -> tuple[str, ...]:
    """The written r11g11b10f images of a launch (compared within SMALL_FLOAT_STEPS)."""
    return tuple(a.name for a in launch.args if getattr(a, "kind", "") == "image" and a.access != "read_only"
                 and a.format == "r11g11b10f")


def unorm_image_names(launch) -> tuple[str, ...]:
    """The written unorm images of a launch that filters unorm texels (a read-only unorm image and a linear
    sampler): those compare within UNORM_LSB; every other output compares exactly or by the float bound."""
    args = list(launch.args)
    unorm = [a for a in args if getattr(a, "kind", "") == "image" and IMAGE_FORMATS[a.format].unorm]
    filters_unorm = any(a.access == "read_only" for a in unorm) and any(
        getattr(a, "kind", "") == "sampler" and a.filtering == "linear" for a in args)
    if not filters_unorm:
        return ()
    return tuple(a.name for a in unorm if a.access != "read_only")
