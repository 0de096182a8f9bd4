"""ISA parser and liveness over every OpenCL kernel in shaders/ on four GPUs: throughput, the gap between peak live
VGPRs and the compiler's NumVgprs, and how far LLVM's codeLenInByte estimate sits above the encoded size."""
from __future__ import annotations

import statistics
import time

from gcnsim.compile import compile_source
from gcnsim.errors import BadInput
from gcnsim.isa import liveness, program_from_kernel
from gcnsim.paths import SHADERS_DIR

TARGETS = ("hd7970", "ps4", "r9-nano", "vega64")


def _kernels():
    for target in TARGETS:
        for source in sorted(SHADERS_DIR.rglob("*.cl")):
            try:
                yield from compile_source(source, target, include_dirs=[str(SHADERS_DIR)])
            except BadInput:
                continue


def main() -> dict:
    kernels = list(_kernels())
    start = time.perf_counter()
    rows = []
    for kernel in kernels:
        program = program_from_kernel(kernel)
        live = liveness(program)
        rows.append((kernel, program, live))
    seconds = time.perf_counter() - start
    instructions = sum(len(p.instructions) for _, p, _ in rows)
    gaps = [k.vgprs - live.peak_vgprs for k, _, live in rows]
    over = [k.code_bytes / sum(i.size_bytes for i in p.instructions) - 1 for k, p, _ in rows if p.instructions]
    worst = max(rows, key=lambda r: r[0].vgprs - r[2].peak_vgprs)
    return {
        "kernels": len(rows),
        "instructions": instructions,
        "parse_and_liveness_seconds": round(seconds, 2),
        "instructions_per_second": round(instructions / seconds) if seconds else None,
        "vgpr_gap_median": statistics.median(gaps) if gaps else None,
        "vgpr_gap_max": max(gaps, default=None),
        "vgpr_gap_max_kernel": f"{worst[0].name} on {worst[0].target}: {worst[2].peak_vgprs} live of {worst[0].vgprs}"
        if rows else None,
        "kernels_peak_equals_numvgprs": sum(1 for g in gaps if g == 0),
        "codelen_over_encoded_median_pct": round(100 * statistics.median(over), 1) if over else None,
        "codelen_over_encoded_max_pct": round(100 * max(over), 1) if over else None,
    }


if __name__ == "__main__":
    for key, value in main().items():
        print(f"{key}: {value}")
