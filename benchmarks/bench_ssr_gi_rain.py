"""ssr, gi and rain at --size full: the equal-output variant pairs (schedule changes that must not change the
image) and the wall time of each run. bench_effects.py covers every effect's default variant."""
from __future__ import annotations

import time

import numpy as np

from effects.runner import run_effect

# (effect, variant A, variant B, resource that must agree, max abs difference)
PAIRS = (("ssr", "default", "fused-lds", "final", 1e-5), ("ssr", "default", "hiz", "raw", 1e-5),
         ("gi", "default", "load", "lit", 1e-3), ("gi", "default", "dx9-samplers", "lit", 0.0))


def _timed(effect: str, variant: str):
    start = time.perf_counter()
    result = run_effect(effect, variant, "full")
    return result, round(time.perf_counter() - start, 2)


def _rain_visible_diff(cull, nocull) -> float:
    worst = 0.0
    for name, culled in cull.resources.items():
        if not name.startswith("verts@"):
            continue
        quads, full = culled.reshape(-1, 4, 4), nocull.resources[name].reshape(-1, 4, 4)
        written = quads[:, 0, 3] > 0
        worst = max(worst, float(np.abs(quads[written] - full[written]).max(initial=0.0)))
    return worst


def main() -> dict:
    figures: dict = {}
    failures = []
    cache: dict = {}
    for effect, a, b, resource, limit in PAIRS:
        for variant in (a, b):
            if (effect, variant) not in cache:
                cache[(effect, variant)] = _timed(effect, variant)
                result, seconds = cache[(effect, variant)]
                figures[f"{effect}_{variant}_seconds"] = seconds
                if result.reference_check != "pass":
                    failures.append(f"{effect} {variant}: reference check failed")
        diff = float(np.abs(cache[(effect, a)][0].resources[resource].astype(np.float64)
                            - cache[(effect, b)][0].resources[resource]).max())
        figures[f"{effect}_{a}_vs_{b}_{resource}_max_abs_diff"] = diff
        if diff > limit:
            failures.append(f"{effect} {a} vs {b}: {resource} differs by {diff:.3g} (allowed {limit})")
    (cull, t_cull), (nocull, t_nocull) = _timed("rain", "cull"), _timed("rain", "nocull")
    figures.update(rain_cull_seconds=t_cull, rain_nocull_seconds=t_nocull,
                   rain_cull_vs_nocull_visible_max_abs_diff=_rain_visible_diff(cull, nocull),
                   rain_expand_pocl_seconds={"cull": cull.passes[2].pocl_seconds,
                                             "nocull": nocull.passes[2].pocl_seconds})
    if figures["rain_cull_vs_nocull_visible_max_abs_diff"] > 0:
        failures.append("rain cull vs nocull: visible quads differ")
    if failures:
        raise AssertionError("; ".join(failures))
    return figures


if __name__ == "__main__":
    print(main())
