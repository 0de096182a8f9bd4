"""CU sampling (an option, validated against full runs in benchmarks/bench_timing.py): simulate k of the N CUs
with the workgroups the dispatcher's round-robin would give them (groups g with g mod N < k) and a k/N share of
everything the CUs share (L2 capacity and bandwidth, DRAM/ESRAM bandwidth, the wave launch rate). When the
workgroups run similar streams the sampled CUs see the same contention as in the full GPU, so the time is the
same and every count scales by N/k. It is not exact: cache sharing between sampled and unsampled CUs, load
imbalance between CUs and the dispatch tail are approximated."""
from __future__ import annotations

from dataclasses import replace

from ..emu.trace import DispatchTrace
from .result import STALL_CATEGORIES, InstructionStats, SimResult
from .spec import TimingSpec


def sampled_spec(spec: TimingSpec, k: int) -> TimingSpec:
    share = k / spec.cus
    engines = min(spec.shader_engines, k)
    launch = spec.wave_launch_cycles * engines / (share * spec.shader_engines)
    return replace(spec, cus=k, shader_engines=engines,
                   l2_bytes=max(spec.line_bytes * spec.l2_slices, int(spec.l2_bytes * share)),
                   l2_bytes_per_clock_per_slice=spec.l2_bytes_per_clock_per_slice * share,
                   dram_bytes_per_clock=spec.dram_bytes_per_clock * share,
                   dram_write_bytes_per_clock=spec.dram_write_bytes_per_clock * share,
                   esram_mixed_bytes_per_clock=spec.esram_mixed_bytes_per_clock * share,
                   esram_bytes_per_clock=spec.esram_bytes_per_clock * share,
                   wave_launch_cycles=max(1, round(launch)))


def sampled_trace(trace: DispatchTrace, n_cus: int, k: int) -> DispatchTrace:
    """The waves of the workgroups that round-robin placement would give to the first k of n_cus CUs."""
    keep, index, last = [], -1, None
    for wave in trace.waves:
        if wave.workgroup != last:
            index += 1
            last = wave.workgroup
        if index % n_cus < k:
            keep.append(wave)
    return replace(trace, waves=tuple(keep))


def _scale_stalls(stalls, factor: float, total: int) -> dict[str, int]:
    scaled = {name: int(round(stalls[name] * factor)) for name in STALL_CATEGORIES if name != "idle_slot"}
    scaled["idle_slot"] = total - sum(scaled.values())
    return {name: scaled[name] for name in STALL_CATEGORIES}


def scale_result(result: SimResult, full: DispatchTrace, part: DispatchTrace, spec: TimingSpec, k: int) -> SimResult:
    """A sampled run's result expressed for the whole GPU and dispatch."""
    groups_full = len({w.workgroup for w in full.waves})
    groups_part = len({w.workgroup for w in part.waves})
    work = groups_full / groups_part               # how much more work the full dispatch has
    cu_factor = spec.cus / k
    total = spec.cus * spec.simds * spec.wave_slots_per_simd * result.cycles
    seconds = result.time_ms / 1000.0
    flops = int(round(result.flops * work))
    dram = int(round(result.bytes["dram"] * work))
    rows = tuple(InstructionStats(index=r.index, issues=int(round(r.issues * work)),
                                  issued_cycles=int(round(r.issued_cycles * work)),
                                  stall_cycles=int(round(r.stall_cycles * work)),
                                  stalls={n: int(round(v * work)) for n, v in r.stalls.items()})
                 for r in result.instructions)
    note = (f"sampled {k} of {spec.cus} CUs ({groups_part} of {groups_full} workgroups) with a {k}/{spec.cus} "
            f"share of L2, DRAM and launch rate; counts scaled by {work:.3f}")
    return replace(result, target=spec.target, waves=len(full.waves), workgroups=groups_full,
                   wave_instructions=sum(int(w.pcs.size) for w in full.waves),
                   bytes={n: int(round(v * work)) for n, v in result.bytes.items()},
                   stalls=_scale_stalls(result.stalls, cu_factor, total), total_wave_cycles=total, flops=flops,
                   gflops=flops / seconds / 1e9 if seconds else 0.0,
                   dram_gbps=dram / seconds / 1e9 if seconds else 0.0, instructions=rows,
                   notes=result.notes + (note,))
