"""Xbox One memory plan: which of an effect's surfaces live in the 32 MiB ESRAM, and the budget they must fit.

An Xbox One title keeps its render targets and volumes in ESRAM and streams the rest from 68 GB/s DDR3. At the
point of the frame where these effects run, the HDR lighting target and the depth buffer already sit in ESRAM,
so an effect may use what is left (`budget_bytes`): the ESRAM size from the xb1 target file minus `RESERVED`.
Each effect module names its ESRAM-resident resources (render targets and volumes first); `EffectPlan.esram`
carries them, the runner places those arguments in the "esram" pool (gcnsim.launch placement) and the timing
model moves their bytes through the ESRAM instead of DDR3. Targets without ESRAM (PS4, PC) fall back to main
memory, so the placement changes nothing there. The variant `dram-only` places nothing, to show what ESRAM buys.

The plan must fit: at every pass, the surfaces resident in ESRAM that are alive (from the first pass that binds
them to the last) add up to at most the budget (`peak_usage`; tests/test_esram_plan.py checks every effect).
ESRAM is reused between passes, as an engine aliases transient targets; whole surfaces only (no split surfaces,
no move-engine copies: docs/effects.md "Xbox One memory plan").
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gcnsim.isa.image_formats import IMAGE_FORMATS

from .base import Buffer, EffectPlan, Image

# What ESRAM already holds when the effects run: a 900p frame (AC4 shipped at 1600x900 on Xbox One).
SCREEN_PIXELS = 1600 * 900


@dataclass(frozen=True)
class Reservation:
    what: str
    bytes: int


RESERVED = (Reservation("HDR lighting target, 1600x900 RGBA16F (8 B per pixel)", SCREEN_PIXELS * 8),
            Reservation("depth-stencil buffer, 1600x900 D24S8 (4 B per pixel)", SCREEN_PIXELS * 4))
VARIANTS = {
    "esram": "Xbox One: the effect's render targets and volumes in ESRAM (default; PS4/PC ignore it)",
    "dram-only": "Xbox One: every surface in DDR3 main memory (what the ESRAM placement buys)",
}
EXCLUSIVE = ("esram", "dram-only")


def esram_size_bytes(target: str = "xb1") -> int:
    from gcnsim.targets import load_target
    esram = load_target(target).esram
    return int(esram.size_bytes) if esram is not None else 0


def budget_bytes(target: str = "xb1") -> int:
    """ESRAM free for an effect: the target's ESRAM minus the reserved lighting target and depth buffer."""
    return esram_size_bytes(target) - sum(r.bytes for r in RESERVED)


def planned(plan: EffectPlan, choices: frozenset[str], candidates: tuple[str, ...]) -> EffectPlan:
    """`plan` with its ESRAM residency: `fit` of the candidates, or nothing with `dram-only`."""
    from dataclasses import replace
    return replace(plan, esram=() if "dram-only" in choices else fit(plan, candidates))


def surface_bytes(plan: EffectPlan) -> dict[str, int]:
    """Bytes of every resource of the plan (scene arrays and pass outputs) as the GPU stores it: a resource bound as
    an image takes its format's texel size (an R11G11B10F target is 4 bytes per texel, though its launch data are
    three float32 channels)."""
    sizes = {name: int(array.nbytes) for name, array in plan.resources.items()}
    for spec in plan.passes:
        for out in spec.outputs:
            sizes.setdefault(out.resource, int(np.prod(out.shape)) * np.dtype(out.dtype).itemsize)
    for spec in plan.passes:
        for b in spec.args:
            if isinstance(b, Image) and b.resource in sizes and IMAGE_FORMATS[b.format].packed:
                fmt = IMAGE_FORMATS[b.format]
                channel_bytes = np.dtype(fmt.channel_dtype).itemsize * fmt.channels
                sizes[b.resource] = sizes[b.resource] // channel_bytes * fmt.texel_bytes
    return sizes


def lifetimes(plan: EffectPlan) -> dict[str, tuple[int, int]]:
    """resource -> (first pass index that binds it, last pass index that binds it)."""
    spans: dict[str, tuple[int, int]] = {}
    for i, spec in enumerate(plan.passes):
        names = {b.resource for b in spec.args if isinstance(b, (Buffer, Image))} | set(spec.output_names)
        for name in names:
            first, _ = spans.get(name, (i, i))
            spans[name] = (first, i)
    return spans


def usage_per_pass(plan: EffectPlan) -> list[tuple[str, int, tuple[str, ...]]]:
    """(pass, ESRAM bytes alive during it, the resident surfaces alive) for every pass."""
    sizes, spans = surface_bytes(plan), lifetimes(plan)
    rows = []
    for i, spec in enumerate(plan.passes):
        alive = tuple(n for n in plan.esram if n in spans and spans[n][0] <= i <= spans[n][1])
        rows.append((spec.name, sum(sizes[n] for n in alive), alive))
    return rows


def peak_usage(plan: EffectPlan) -> int:
    return max((used for _, used, _ in usage_per_pass(plan)), default=0)


def describe(plan: EffectPlan, target: str = "xb1") -> dict:
    """The plan as JSON fields: budget, reserved surfaces, resident surfaces with bytes, the peak per pass."""
    sizes = surface_bytes(plan)
    return {"esram_budget_bytes": budget_bytes(target),
            "esram_reserved": [{"what": r.what, "bytes": r.bytes} for r in RESERVED],
            "esram_resident": [{"resource": n, "bytes": sizes.get(n, 0)} for n in plan.esram],
            "esram_peak_bytes": peak_usage(plan)}


def fit(plan: EffectPlan, candidates: tuple[str, ...], target: str = "xb1") -> tuple[str, ...]:
    """The ESRAM-resident surfaces: `candidates` in priority order (render targets and volumes first), each kept
    only when the plan still fits the budget at every pass (greedy, as an engine's ESRAM allocator). Candidates
    the plan does not use are skipped. The effects' own copies of the lighting target and depth buffer are not
    candidates: the reservation already holds them (the effects read them from DDR3 copies: conservative)."""
    sizes, spans = surface_bytes(plan), lifetimes(plan)
    chosen: list[str] = []
    budget = budget_bytes(target)
    for name in candidates:
        if name not in spans or name in chosen:
            continue
        trial = chosen + [name]
        peak = max(sum(sizes[n] for n in trial if spans[n][0] <= i <= spans[n][1]) for i in range(len(plan.passes)))
        if peak <= budget:
            chosen = trial
    return tuple(chosen)
