"""Calibration against real GCN cards: our clpeak-style kernels (shaders/calibration/) simulated on the seven
cards of ../shared/calibration/clpeak-gcn.tsv with each log's CUs and clock, predicted vs measured per card and
figure, with the mean and worst absolute error per group (bandwidth; SP+DP ALU).

Method (docs/timing-model.md, "Calibration"):
- bandwidth: global_bandwidth.cl, float and float4, both access patterns (read_local_stride, read_global_stride),
  the faster one reported as clpeak does; GB/s = bytes read / time, 10^9 bytes. Emulated (real per-lane
  addresses), then timed with CU sampling (`CU_SAMPLE` CUs, a k/N share of L2 and DRAM): the benchmark itself
  checks sampling against a full run, and the steady state by doubling the dispatch.
- ALU: compute_sp.cl (float, float4 mad chains) and compute_dp.cl (double fma chains), fully unrolled, so the
  code is straight-line and a synthetic trace (every wave runs the whole program) is its exact trace.
- Tahiti and Cape Verde ALU rows are printed but excluded from the ALU statistics (calibration_data.py says why).
Goals (issue 10): bandwidth mean |error| <= 8 %, worst <= 15 %; SP and DP mean <= 3 %, worst <= 5 %."""
from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

from calibration_data import Card, cards                        # noqa: E402
from gcnsim.api import compile_kernel, parse                    # noqa: E402
from gcnsim.emu import emulate                                  # noqa: E402
from gcnsim.launch import BufferArg, Launch, ScalarArg          # noqa: E402
from gcnsim.paths import SHADERS_DIR                            # noqa: E402
from gcnsim.targets import load_target, with_overrides          # noqa: E402
from gcnsim.timing import simulate_dispatch                     # noqa: E402
from gcnsim.timing.synthetic import synthetic_trace             # noqa: E402

SRC = SHADERS_DIR / "calibration"
CU_SAMPLE = 2            # CUs simulated per card (validated in sampling_check)
WAVES_PER_CU = 40        # one round of every wave slot (10 per SIMD; Polaris runs it in more rounds)
BW_ROUNDS = 4            # dispatch = BW_ROUNDS x WAVES_PER_CU waves per CU (steady_state_check doubles it)
ALU_ROUNDS = 8
FETCHES = 16             # clpeak: 16 fetches per work-item
MADS, FMAS = 1024, 256   # per work-item, unrolled
GROUP = 256


@dataclass(frozen=True)
class Row:
    device: str
    figure: str          # bw_float, bw_float4, sp_float, sp_float4, dp
    predicted: float
    measured: float
    excluded: str = ""   # why the row is left out of the statistics

    @property
    def error_percent(self) -> float:
        return 100.0 * (self.predicted / self.measured - 1.0)


def card_target(card: Card):
    return with_overrides(load_target(card.target), card.overrides())


def _bandwidth_launch(kernel: str, width: int, items: int) -> Launch:
    return Launch(kernel=kernel, global_size=(items,), local_size=(GROUP,),
                  args=(BufferArg("src", np.zeros(items * FETCHES * width, np.float32), read_only=True),
                        BufferArg("dst", np.zeros(items * width, np.float32))))


_TRACES: dict[tuple, tuple] = {}     # (target, cus, type, pattern, rounds) -> (kernel, program, trace)


def _bandwidth_trace(target, type_name: str, pattern: str, rounds: int) -> tuple:
    """The emulated dispatch of one bandwidth test (kept: it depends on the CU count, not on the memory figures,
    so scripts/fit_dram_run_bytes.py re-times the same traces under every candidate)."""
    key = (target.name, target.cus, type_name, pattern, rounds)
    if key not in _TRACES:
        width = 4 if type_name == "float4" else 1
        kernel = compile_kernel(SRC / "global_bandwidth.cl", target, kernel=pattern,
                                defines={"T": type_name, "FETCHES": str(FETCHES)})
        program = parse(kernel, target)
        items = target.cus * WAVES_PER_CU * 64 * rounds
        _TRACES[key] = (kernel, program, emulate(kernel, _bandwidth_launch(pattern, width, items), program).trace)
    return _TRACES[key]


def bandwidth_gbps(target, type_name: str, pattern: str, rounds: int = BW_ROUNDS,
                   cu_sample: int | None = CU_SAMPLE) -> float:
    width = 4 if type_name == "float4" else 1
    kernel, program, trace = _bandwidth_trace(target, type_name, pattern, rounds)
    items = target.cus * WAVES_PER_CU * 64 * rounds
    sample = cu_sample if cu_sample and cu_sample < target.cus else None
    result = simulate_dispatch(trace, program, target, kernel=kernel, cu_sample=sample)
    return items * FETCHES * 4 * width / (result.time_ms * 1e-3) / 1e9


def best_bandwidth_gbps(target, type_name: str, **options) -> float:
    """clpeak reports the faster of its two access patterns."""
    return max(bandwidth_gbps(target, type_name, p, **options) for p in ("read_local_stride", "read_global_stride"))


def alu_gflops(target, source: str, kernel_name: str, defines: dict[str, str], flops_per_item: int,
               rounds: int = ALU_ROUNDS, cu_sample: int | None = CU_SAMPLE) -> float:
    kernel = compile_kernel(SRC / source, target, kernel=kernel_name, defines=defines)
    program = parse(kernel, target)
    items = target.cus * WAVES_PER_CU * 64 * rounds
    trace = synthetic_trace(program, global_size=items, local_size=GROUP)
    sample = cu_sample if cu_sample and cu_sample < target.cus else None
    result = simulate_dispatch(trace, program, target, kernel=kernel, cu_sample=sample)
    return items * flops_per_item / (result.time_ms * 1e-3) / 1e9


def alu_figures(target) -> dict[str, float]:
    return {
        "sp_float": alu_gflops(target, "compute_sp.cl", "mad_chain", {"T": "float", "MADS": str(MADS)}, 2 * MADS),
        "sp_float4": alu_gflops(target, "compute_sp.cl", "mad_chain",
                                {"T": "float4", "MADS": str(MADS), "SPREAD4": "1"},
                                8 * MADS),
        "dp": alu_gflops(target, "compute_dp.cl", "fma_chain", {"FMAS": str(FMAS)}, 2 * FMAS),
    }


def bandwidth_rows(card: Card, overrides: dict | None = None) -> list[Row]:
    """The card's two bandwidth rows (float, float4), optionally with figures overridden (the fit's candidates)."""
    target = card_target(card) if not overrides else with_overrides(card_target(card), overrides)
    return [Row(card.device, "bw_float", best_bandwidth_gbps(target, "float"), card.bw_float_gbps),
            Row(card.device, "bw_float4", best_bandwidth_gbps(target, "float4"), card.bw_float4_gbps)]


def card_rows(card: Card) -> list[Row]:
    target = card_target(card)
    rows = bandwidth_rows(card)
    measured = {"sp_float": card.sp_float_gflops, "sp_float4": card.sp_float4_gflops, "dp": card.dp_gflops}
    for figure, value in alu_figures(target).items():
        rows.append(Row(card.device, figure, value, measured[figure], excluded=card.alu_excluded))
    return rows


def statistics(rows: list[Row]) -> dict[str, float]:
    out = {}
    groups = {"bandwidth": ("bw_float", "bw_float4"), "sp": ("sp_float", "sp_float4"), "dp": ("dp",)}
    for group, figures in groups.items():
        errors = [abs(r.error_percent) for r in rows if r.figure in figures and not r.excluded]
        out[f"{group}_mean_abs_error_percent"] = round(sum(errors) / len(errors), 2)
        out[f"{group}_worst_abs_error_percent"] = round(max(errors), 2)
    return out


def render(rows: list[Row]) -> str:
    lines = [f"{'device':34s} {'figure':10s} {'predicted':>10s} {'measured':>10s} {'error %':>8s}"]
    for r in rows:
        note = f"  (excluded: {r.excluded})" if r.excluded else ""
        lines.append(f"{r.device:34s} {r.figure:10s} {r.predicted:10.2f} {r.measured:10.2f} "
                     f"{r.error_percent:+8.2f}{note}")
    return "\n".join(lines)


def steady_state_check() -> dict[str, float]:
    """GB/s at BW_ROUNDS and twice that on one card: the dispatch is long enough when they agree."""
    target = card_target(next(c for c in cards() if c.chip == "tahiti"))
    base = bandwidth_gbps(target, "float4", "read_local_stride")
    double = bandwidth_gbps(target, "float4", "read_local_stride", rounds=2 * BW_ROUNDS)
    return {"steady_state_gbps": round(base, 2), "steady_state_double_size_gbps": round(double, 2),
            "steady_state_change_percent": round(100 * (double / base - 1), 2)}


def sampling_check() -> dict[str, float]:
    """CU-sampled against full on the smallest discrete card (8 CUs): both patterns, float4."""
    target = card_target(next(c for c in cards() if c.chip == "capeverde"))
    out = {}
    for pattern in ("read_local_stride", "read_global_stride"):
        full = bandwidth_gbps(target, "float4", pattern, cu_sample=None)
        sampled = bandwidth_gbps(target, "float4", pattern)
        out[f"sampling_{pattern}_full_gbps"] = round(full, 2)
        out[f"sampling_{pattern}_error_percent"] = round(100 * (sampled / full - 1), 2)
    return out


def main() -> dict:
    rows = []
    for card in cards():
        rows.extend(card_rows(card))
        print(render(rows[-5:]), flush=True)
    figures = statistics(rows)
    figures.update(sampling_check())
    figures.update(steady_state_check())
    figures["rows"] = [{"device": r.device, "figure": r.figure, "predicted": round(r.predicted, 2),
                        "measured": r.measured, "error_percent": round(r.error_percent, 2),
                        "excluded": r.excluded} for r in rows]
    return figures


if __name__ == "__main__":
    result = main()
    for key, value in result.items():
        if key != "rows":
            print(f"{key}: {value}")
