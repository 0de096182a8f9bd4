"""VLIW5 slot packing of clang's r600 back end against AMD's compiler: clpeak-style mad chains of our own
(shaders/microbench/vliw_mad.cl, W = 1..16) compiled for hd5870; mads per bundle from the listing and the SP
GFLOP/s that packing allows (2 flops x mads per bundle x 16 lanes x 20 SIMD engines x 850 MHz, the target's
figures), next to a public clpeak log of a Cypress card (benchmarks/clpeak_cypress.toml)."""
from __future__ import annotations

import tomllib
from pathlib import Path

from gcnsim.compile import compile_source
from gcnsim.compile.vliw_listing import listing_statistics, opcode_count
from gcnsim.paths import SHADERS_DIR
from gcnsim.targets import load_target

KERNEL = SHADERS_DIR / "microbench" / "vliw_mad.cl"
WIDTHS = {"float": 1, "float2": 2, "float4": 4, "float8": 8, "float16": 16}


def packing(width: int, mads: int = 256) -> dict:
    (kernel,) = compile_source(KERNEL, "hd5870", defines={"W": width, "MADS": mads})
    stats = listing_statistics(kernel.isa_text)
    ops = opcode_count(kernel.isa_text, "MULADD")
    return {"mads": ops, "bundles": int(stats["bundles"]), "slots_per_bundle": stats["slots_per_bundle"],
            "mads_per_bundle": round(ops / stats["bundles"], 3)}


def main() -> dict:
    target = load_target("hd5870")
    clpeak = tomllib.loads((Path(__file__).parent / "clpeak_cypress.toml").read_text())
    per_slot = 2 * target.cu.lanes_per_simd * target.cus * target.clock_mhz / 1000.0   # GFLOP/s per mad/bundle
    rows = {}
    for name, width in WIDTHS.items():
        row = packing(width)
        row["llvm_gflops"] = round(row["mads_per_bundle"] * per_slot, 1)
        measured = clpeak["sp_gflops"].get(name)
        if measured is not None:
            row["clpeak_gflops"] = measured
            row["clpeak_mads_per_bundle"] = round(measured / per_slot, 2)
            row["llvm_over_amd"] = round(row["llvm_gflops"] / measured, 3)
        rows[name] = row
    return {"gflops_per_mad_per_bundle": per_slot, "widths": rows,
            "dp": "no FP64 code: clang's r600 target refuses double (cl_khr_fp64 unsupported), clpeak's DP "
                  f"{clpeak['dp_gflops']} GFLOP/s has no LLVM counterpart"}


if __name__ == "__main__":
    import json
    print(json.dumps(main(), indent=1))
