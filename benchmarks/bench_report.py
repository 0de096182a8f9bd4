"""`make report` and `gcnsim gate` as a user runs them (the gcnsim command line in a subprocess, 2 processes):

- cold: a fresh cache folder (GCNSIM_CACHE_DIR): the compile cache, numba's compiled timing core (its JIT
  warm-up) and the workload cache all empty, as from a fresh clone. Goal: <= 5 minutes on 2 cores.
- warm: the same command again with nothing changed: how many results come from the workload cache, and whether
  review.json is byte-identical to the cold run's.
- serial: the warm review with 1 process (workload cache emptied first, the compile and JIT caches kept): its
  review.json must be byte-identical to the 2-process one. Skipped unless GCNSIM_BENCH_SERIAL=1 (it is long).
- gate: `gcnsim gate --update` over every effect (default variants, full size, every CU) on the gate's console
  targets (ps4, xb1) with the warm cache. Goal: <= 60 s. And the same with the workload cache emptied (compile and
  JIT caches kept): what the gate costs when every simulation runs.

Each figure is wall seconds and CPU seconds (the command and every worker process it started; the machine is
shared, so wall time includes waiting for a core), with the load average when it started. Stage times come from
the report's own `stage ...` lines (stderr)."""
from __future__ import annotations

import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

GCNSIM = str(Path(sys.executable).with_name("gcnsim"))
STAGE = re.compile(r"^stage (.+): ([0-9.]+) s(?:, (\d+)/(\d+) results from the cache)?$")


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run(argv: list[str], cache: str, label: str, figures: dict) -> str:
    """Run gcnsim with `argv` on the cache folder; record wall, CPU, load; return its stderr."""
    env = {**os.environ, "GCNSIM_CACHE_DIR": cache}
    env.pop("GCNSIM_NO_CACHE", None)
    figures[f"{label}_load_average_1min"] = round(os.getloadavg()[0], 1)
    cpu, start = _children_cpu(), time.perf_counter()
    proc = subprocess.run([GCNSIM, *argv], capture_output=True, text=True, env=env)
    figures[f"{label}_wall_seconds"] = round(time.perf_counter() - start, 1)
    figures[f"{label}_cpu_seconds"] = round(_children_cpu() - cpu, 1)
    if proc.returncode != 0:
        raise RuntimeError(f"gcnsim {' '.join(argv)} exited {proc.returncode}: {proc.stderr[-800:]}")
    for line in proc.stderr.splitlines():
        match = STAGE.match(line.strip())
        if match:
            name = re.sub(r"[^a-z0-9]+", "_", match.group(1).lower()).strip("_")
            figures[f"{label}_stage_{name}_seconds"] = float(match.group(2))
            if match.group(3):
                figures[f"{label}_stage_{name}_cache_hits"] = f"{match.group(3)}/{match.group(4)}"
    return proc.stderr


def main() -> dict:
    figures: dict = {"cpus": os.cpu_count()}
    with tempfile.TemporaryDirectory(prefix="gcnsim-bench-report-") as tmp:
        cache = f"{tmp}/cache"
        report = ["report", "--jobs", "2", "--out"]
        run(report + [f"{tmp}/cold"], cache, "report_cold", figures)
        run(report + [f"{tmp}/warm"], cache, "report_warm", figures)
        same = (Path(tmp, "cold", "review.json").read_bytes() == Path(tmp, "warm", "review.json").read_bytes())
        figures["review_json_identical_cold_vs_warm"] = same
        gate = ["gate", "--baseline", f"{tmp}/gate.json", "--update", "--jobs", "2"]
        run(gate, cache, "gate_warm", figures)
        shutil.rmtree(Path(cache, "workloads"), ignore_errors=True)
        run(gate, cache, "gate_recomputed", figures)
        if os.environ.get("GCNSIM_BENCH_SERIAL") == "1":
            shutil.rmtree(Path(cache, "workloads"), ignore_errors=True)
            run(["report", "--jobs", "1", "--out", f"{tmp}/serial"], cache, "report_serial", figures)
            figures["review_json_identical_1_vs_2_processes"] = (
                Path(tmp, "cold", "review.json").read_bytes() == Path(tmp, "serial", "review.json").read_bytes())
    figures["report_cold_goal_met"] = figures["report_cold_wall_seconds"] <= 300
    figures["gate_warm_goal_met"] = figures["gate_warm_wall_seconds"] <= 60
    return figures


if __name__ == "__main__":
    for key, value in main().items():
        print(f"{key}: {value}")
