"""Occupancy over the whole shader suite: every kernel in shaders/ on every GCN target (through the compile cache),
how often the hardware rule agrees with the compiler's own figure, and which documented compiler model explains
each difference. Also the cost of the rule itself (rows per second)."""
from __future__ import annotations

import sys
import time
from collections import Counter, OrderedDict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from gcnsim.errors import BadInput  # noqa: E402
from gcnsim.occupancy import kernel_occupancy, occupancy  # noqa: E402
from gcnsim.paths import SHADERS_DIR  # noqa: E402
from gcnsim.targets import list_targets, load_target  # noqa: E402


def _isa_groups():
    groups: OrderedDict = OrderedDict()
    for name in list_targets():
        target = load_target(name)
        if target.is_gcn:
            groups.setdefault((target.mcpu, target.radv_family), []).append(target)
    return list(groups.values())


def main() -> dict:
    from gcnsim.compile import compile_source
    sources = sorted(p for suffix in ("cl", "comp", "glsl", "hlsl") for p in SHADERS_DIR.rglob(f"*.{suffix}"))
    rows = agree = refused = unexplained = 0
    models: Counter = Counter()
    limiters: Counter = Counter()
    levels: Counter = Counter()
    start = time.perf_counter()
    for source in sources:
        for targets in _isa_groups():
            try:
                kernels = compile_source(source, targets[0], include_dirs=[str(SHADERS_DIR)])
            except BadInput:
                refused += 1
                continue
            for target in targets:
                for kernel in kernels:
                    result = kernel_occupancy(kernel, target)
                    rows += 1
                    agree += result.occupancy.waves_per_simd == kernel.compiler_waves_per_simd
                    unexplained += result.occupancy_note.startswith("UNEXPLAINED")
                    models.update(result.model.models)
                    limiters[result.occupancy.limiter] += 1
                    levels[result.occupancy.waves_per_simd] += 1
    suite_seconds = time.perf_counter() - start
    ps4 = load_target("ps4")
    start = time.perf_counter()
    count = 0
    for vgprs in range(1, 257, 3):
        for sgprs in range(1, 105, 7):
            occupancy(ps4, vgprs=vgprs, sgprs=sgprs, lds_bytes=4096, group_size=256)
            count += 1
    rule_seconds = time.perf_counter() - start
    return {"sources": len(sources), "rows": rows, "agree_with_compiler": agree, "unexplained": unexplained,
            "refused_by_front_end": refused, "compiler_models": dict(sorted(models.items())),
            "limiters": dict(sorted(limiters.items())), "waves_per_simd_levels": dict(sorted(levels.items())),
            "suite_seconds": round(suite_seconds, 2), "rule_rows_per_second": round(count / rule_seconds)}


if __name__ == "__main__":
    for key, value in main().items():
        print(f"{key}: {value}")
