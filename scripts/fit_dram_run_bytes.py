"""Fit `dram.row_run_bytes` (bytes a DRAM channel serves per row activation while many waves stream) to all seven
clpeak read logs at once, through the simulation: every candidate re-times the calibration benchmark's bandwidth
dispatches (benchmarks/calibration.py: float and float4, both access patterns, the faster reported, 2 sampled
CUs) with the datasheet timings of _gddr5.toml / _ddr3.toml held fixed, and is scored by the mean absolute error
of the 14 bandwidth rows (the issue's statistic). The traces are emulated once; only the timing is repeated.
Prints every candidate and the best; the result is written by hand into both base files as `calibrated: …`.
One figure for every card: never fitted to one card alone.

    .venv/bin/python scripts/fit_dram_run_bytes.py                  # 96..512 bytes in steps of 32
    .venv/bin/python scripts/fit_dram_run_bytes.py --step 16 --low 160 --high 320
    .venv/bin/python scripts/fit_dram_run_bytes.py --analytic       # the old fit: dram_model's rate, no simulation
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from calibration_data import cards                         # noqa: E402
from gcnsim.targets import load_target, with_overrides      # noqa: E402
from gcnsim.timing.dram_model import sustained_gbps         # noqa: E402


def simulated_errors(run_bytes: int) -> list[tuple[str, str, float, float]]:
    """(device, figure, predicted GB/s, error %) of every bandwidth row with `run_bytes`."""
    from calibration import bandwidth_rows
    out = []
    for card in cards():
        for row in bandwidth_rows(card, {"dram.row_run_bytes": run_bytes}):
            out.append((row.device, row.figure, row.predicted, row.error_percent))
    return out


def analytic_errors(run_bytes: int) -> list[tuple[str, str, float, float]]:
    """dram_model's sustained read rate against the faster of each log's two figures (no simulation)."""
    out = []
    for card in cards():
        target = with_overrides(load_target(card.target), {"dram.row_run_bytes": run_bytes, **card.overrides()})
        rate = sustained_gbps(target)
        out.append((card.device, "bw", rate, 100.0 * (rate / card.bw_gbps - 1.0)))
    return out


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--low", type=int, default=96)
    parser.add_argument("--high", type=int, default=512)
    parser.add_argument("--step", type=int, default=32)
    parser.add_argument("--analytic", action="store_true", help="score dram_model's rate instead of simulating")
    args = parser.parse_args(argv)
    score = analytic_errors if args.analytic else simulated_errors
    best = None
    for run_bytes in range(args.low, args.high + 1, args.step):
        rows = score(run_bytes)
        errors = [abs(e) for *_, e in rows]
        mean_abs, worst = sum(errors) / len(errors), max(errors)
        print(f"row_run_bytes {run_bytes:5d}: mean |error| {mean_abs:6.2f} %, worst {worst:6.2f} %", flush=True)
        if best is None or mean_abs < best[1]:
            best = (run_bytes, mean_abs, worst, rows)
    run_bytes, mean_abs, worst, rows = best
    print(f"best row_run_bytes = {run_bytes}: mean |error| {mean_abs:.2f} %, worst {worst:.2f} %")
    for device, figure, predicted, err in rows:
        print(f"  {device:34s} {figure:10s} predicted {predicted:8.2f} GB/s  error {err:+6.2f} %")
    return {"row_run_bytes": run_bytes, "mean_abs_error_percent": round(mean_abs, 2),
            "worst_abs_error_percent": round(worst, 2)}


if __name__ == "__main__":
    main()
