"""Measuring workloads: an effect's passes (static figures, and their simulated dispatch sequence) or a user's
kernel + launch as measurement records; many of them through an executor; the effect's total under target-figure
overrides (what-if, sensitivity)."""
from __future__ import annotations

from typing import Any, Callable, Mapping, Sequence

from ..compile.kernel import CompiledKernel
from ..launch import Launch
from ..targets import with_overrides
from ..timing import simulate_sequence
from ..timing.result import SequenceResult, SimResult
from .dispatch import analyse, compile_kernel, emulate_launch, parse, target_of, time_dispatch
from .executor import Executor, Progress, local_executor
from .measurement import EffectMeasurement, PassMeasurement
from .workload import EffectRef, PassLaunch


def compile_passes(effect: EffectRef, target, **options) -> list[tuple[PassLaunch, CompiledKernel]]:
    """Every pass of the effect with its concrete launch (inputs from PoCL) and its kernel compiled for target
    (`options`: further compile options, e.g. denormals)."""
    return [(p, compile_kernel(p.source, target, kernel=p.kernel, **{**p.build, **options})) for p in effect.passes()]


def measure_effect(effect: EffectRef, target, *, timing: bool = True, progress: Callable[[str], None] | None = None,
                   cu_sample: int | None = None) -> EffectMeasurement:
    """Static figures of every pass, and with `timing` the simulated dispatch sequence on `target`.
    `cu_sample=k` simulates k CUs with a k/N share of L2/DRAM/launch (gcnsim.timing sampling; an approximation
    validated against full runs in benchmarks/bench_timing.py and in the review), None simulates every CU."""
    target = target_of(target)
    compiled = [(p, kernel, analyse(kernel, target, p.launch.group_size))
                for p, kernel in compile_passes(effect, target)]
    sequence = _simulate_passes(compiled, target, progress, cu_sample) if timing else None
    rows = []
    setup = {"size": effect.size, "target_config": target_digest(target)}
    for i, (p, kernel, occ) in enumerate(compiled):
        sim = sequence.passes[i].result if sequence else None
        rows.append(_row(effect.effect, effect.variant, p.name, target.name, kernel, occ.occupancy, sim, setup))
    return EffectMeasurement(effect.effect, effect.variant, effect.size, target.name, tuple(rows),
                             sequence.total_ms if sequence else None, sequence.pass_sum_ms if sequence else None,
                             sequence)


def _row(effect: str, variant: str, pass_name: str, target: str, kernel: CompiledKernel, occupancy,
         sim: SimResult | None, setup: Mapping[str, str]) -> PassMeasurement:
    return PassMeasurement(
        effect=effect, variant=variant, pass_name=pass_name, target=target, vgprs=kernel.vgprs, sgprs=kernel.sgprs,
        lds_bytes=kernel.lds_bytes, waves_per_simd=occupancy.waves_per_simd, limiter=occupancy.limiter,
        group_size=occupancy.group_size, time_ms=sim.time_ms if sim else None, cycles=sim.cycles if sim else None,
        stalls=_stall_shares(sim) if sim else {}, scratch_bytes=kernel.scratch_bytes, code_bytes=kernel.code_bytes,
        setup=dict(setup))


def target_digest(target) -> str:
    """The target's resolved figures in 12 hex digits: a changed TOML figure changes every number."""
    import hashlib
    import json

    from ..targets import target_config
    return hashlib.sha256(json.dumps(target_config(target), sort_keys=True, default=str).encode()).hexdigest()[:12]


def _simulate_passes(compiled: Sequence, target, progress, cu_sample: int | None = None) -> SequenceResult:
    items, names = [], []
    for p, kernel, _ in compiled:
        if progress:
            progress(f"emulate {p.name} on {target.name}")
        program = parse(kernel, target)
        items.append((emulate_launch(kernel, program, p.launch).trace, program, kernel))
        names.append(p.name)
    if progress:
        progress(f"simulate {len(items)} passes on {target.name}")
    return simulate_sequence(items, target, names=names, cu_sample=cu_sample)


def _stall_shares(sim: SimResult) -> dict[str, float]:
    total = sum(sim.stalls.values()) or 1
    return {name: round(cycles / total, 4) for name, cycles in sim.stalls.items()}


def _measure_job(job: tuple) -> list[EffectMeasurement]:
    effect, targets, timing, cu_sample = job
    if isinstance(targets, (str, bytes)) or not isinstance(targets, (list, tuple)):
        targets = [targets]
    return [measure_effect(effect, t, timing=timing, cu_sample=cu_sample) for t in targets]


def measure_many(jobs: Sequence[tuple[EffectRef, Any]], *, timing: bool = True, processes: int | None = None,
                 progress: Progress | None = None, cu_sample: int | None = None,
                 executor: Executor | None = None) -> list[EffectMeasurement]:
    """measure_effect for every (EffectRef, target or list of targets), on `executor` (default: a spawned process
    pool of `processes` workers, each with its own PoCL context, or inline for one), results flattened in job
    order. A job with several targets emulates each distinct code once."""
    work = [(effect, targets, timing, cu_sample) for effect, targets in jobs]
    executor = executor or local_executor(processes, len(work))
    return [m for group in executor.results(_measure_job, work, progress=progress) for m in group]


def measure_kernel(source, launch: Launch, target, *, label: str | None = None, kernel: str | None = None,
                   timing: bool = True, variant: str = "default", **options) -> PassMeasurement:
    """A user's own kernel + launch as one gate/compare row: (label, variant, kernel name, target). The launch is
    checked against the compiled kernel first (gcnsim.launch_check)."""
    from ..launch_check import check_launch
    from .result_cache import launch_digest
    target = target_of(target)
    compiled = compile_kernel(source, target, kernel=kernel or launch.kernel, **options)
    check_launch(compiled, launch, f"{source} ({launch.kernel})")
    occ = analyse(compiled, target, launch.group_size).occupancy
    sim = time_dispatch(compiled, launch, target) if timing else None
    defines = options.get("defines") or {}
    grid = f"global {'x'.join(map(str, launch.global_size))} local {'x'.join(map(str, launch.local_size))}"
    setup = {"grid": grid, "launch": launch_digest(launch)[:12], "target_config": target_digest(target),
             "defines": " ".join(f"{k}={v}" for k, v in sorted(dict(defines).items())),
             "compiler": str(options.get("compiler", "aco" if compiled.language != "opencl" else "llvm"))}
    if options.get("shifts"):                   # HLSL register shifts decide the bindings (only when given)
        setup["shifts"] = " ".join("-".join(map(str, s)) for s in options["shifts"])
    return _row(label or compiled.name, variant, compiled.name, target.name, compiled, occ, sim, setup)


def totals_under_overrides(effect: EffectRef, target, overrides: Sequence[Mapping[str, Any]]) -> list[float]:
    """The effect's total ms on `target` with each set of target-field overrides (what-if / sensitivity). The
    passes are compiled and emulated once; only the timing model runs per override."""
    target = target_of(target)
    items, names = [], []
    for p, kernel in compile_passes(effect, target):
        program = parse(kernel, target)
        items.append((emulate_launch(kernel, program, p.launch).trace, program, kernel))   # shared with measure_effect
        names.append(p.name)
    return [simulate_sequence(items, with_overrides(target, dict(o)), names=names).total_ms for o in overrides]


def _totals_job(job):
    return totals_under_overrides(*job)


def totals_many(jobs: Sequence[tuple], *, processes: int | None = None, progress: Progress | None = None,
                executor: Executor | None = None) -> list[list[float]]:
    """totals_under_overrides for every (EffectRef, target, overrides) job, on `executor` (default as
    measure_many)."""
    jobs = list(jobs)
    return (executor or local_executor(processes, len(jobs))).results(_totals_job, jobs, progress=progress)
