"""Every effect at --size full on PoCL (the talk's sizes): wall time per effect (scene, PoCL passes, references,
PNGs), PoCL time per pass, and the reference check; plus the equal-output variants of fog and pom at full size."""
from __future__ import annotations

import tempfile
import time

import numpy as np

from effects.registry import list_effects
from effects.runner import run_effect

# (effect, variant A, variant B, resource that must agree)
EQUAL_OUTPUTS = (("fog", "default", "split", "fogged"), ("fog", "default", "big-lds", "froxels"),
                 ("fog", "default", "float3", "fogged"), ("pom", "default", "loop", "texcoords"),
                 ("pom", "default", "unroll-full", "texcoords"))


def main() -> dict:
    figures: dict = {}
    failures = []
    with tempfile.TemporaryDirectory() as out:
        results = {}
        for effect in list_effects():
            start = time.perf_counter()
            result = run_effect(effect.name, "default", "full", out_dir=f"{out}/{effect.name}")
            figures[f"{effect.name}_seconds"] = round(time.perf_counter() - start, 2)
            figures[f"{effect.name}_pocl_seconds"] = {p.name: round(p.pocl_seconds, 3) for p in result.passes}
            figures[f"{effect.name}_reference_check"] = result.reference_check
            if result.reference_check != "pass":
                failures.append(f"{effect.name} default")
            results[(effect.name, "default")] = result
        for effect, a, b, resource in EQUAL_OUTPUTS:
            first = results.get((effect, a)) or run_effect(effect, a, "full")
            second = run_effect(effect, b, "full")
            a_out, b_out = first.resources[resource], second.resources[resource]
            channels = min(a_out.shape[-1], b_out.shape[-1])  # float3 vs float4: compare rgb
            diff = float(np.abs(a_out[..., :channels].astype(np.float64) - b_out[..., :channels]).max())
            figures[f"{effect}_{a}_vs_{b}_max_abs_diff"] = diff
            if diff > 1e-3 or second.reference_check != "pass":
                failures.append(f"{effect} {a} vs {b}")
    if failures:
        raise AssertionError(f"full-size effect checks failed: {', '.join(failures)} ({figures})")
    return figures


if __name__ == "__main__":
    for key, value in main().items():
        print(f"{key}: {value}")
