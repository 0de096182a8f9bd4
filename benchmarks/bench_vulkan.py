"""GLSL/HLSL front end at full size: every .comp/.glsl/.hlsl under shaders/ on every GCN target with both RADV
compilers (no cache), the GFX6/7 decoder's listings re-assembled by llvm-mc, and the sampler lesson per family."""
from __future__ import annotations

import os
import time

from gcnsim.compile.gcn_decode.verify import listing_round_trips
from gcnsim.compile.vulkan import compile_vulkan
from gcnsim.errors import GcnsimError
from gcnsim.paths import SHADERS_DIR
from gcnsim.targets import list_targets, load_target


def _sources():
    return sorted(p for suffix in ("*.comp", "*.glsl", "*.hlsl") for p in SHADERS_DIR.rglob(suffix))


def main() -> dict:
    os.environ["GCNSIM_NO_CACHE"] = "1"
    targets = [t for t in map(load_target, list_targets()) if getattr(t, "radv_family", None)]
    pipelines, failures, decoded_instructions, decode_mismatches = 0, [], 0, []
    lesson = {}
    start = time.perf_counter()
    for target in targets:
        for compiler in ("aco", "llvm"):
            for path in _sources():
                try:
                    kernels = compile_vulkan(path, target, compiler=compiler)
                except GcnsimError as err:
                    failures.append(f"{path.name} {target.name} {compiler}: {err}")
                    continue
                pipelines += len(kernels)
                for k in kernels:
                    if "stand-in" in k.isa_source:
                        same, count = listing_round_trips(k.isa_text, target.generation)
                        decoded_instructions += count
                        if not same:
                            decode_mismatches.append(f"{k.name} {target.name}")
                    if k.name in ("sampler_per_texture", "sampler_shared"):
                        lesson[f"{target.name}.{compiler}.{k.name}.sgprs"] = k.sgprs
    seconds = time.perf_counter() - start
    return {"pipelines": pipelines, "seconds_per_pipeline": round(seconds / max(pipelines, 1), 3),
            "failures": failures, "decoded_instructions_reassembled": decoded_instructions,
            "decoder_mismatches": decode_mismatches, **lesson}


if __name__ == "__main__":
    for key, value in main().items():
        print(f"{key}: {value}")
