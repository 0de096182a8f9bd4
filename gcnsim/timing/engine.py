"""The simulation: builds the streams and the state arrays from the trace and the spec, runs the compiled loop
(core.run) in chunks (progress, growing the event heap and the listener log), and assembles the SimResult."""
from __future__ import annotations

import math
import sys

import numpy as np

from .. import MODEL_VERSION
from ..emu.trace import DispatchTrace
from ..errors import BadInput, KernelFailure
from ..isa.instruction import Program
from . import core
from .costs import build_cost_table
from .dispatcher import WaveResources, static_waves_per_simd
from .layout import (C_LDS_BUSY, C_SALU, ERR_EMPTY_STREAM, ERR_QUEUE, ERR_STREAM_END, EV_ISSUE, EV_WAVE_START,
                     PF_FREE, PI_READ_BYTES, PI_WRITE_BYTES, QUEUE, RUN_BUDGET, RUN_DONE, RUN_ERROR,
                     RUN_EVENTS_FULL, RUN_HEAP_FULL, S_VALU_BUSY, V_BUSY, V_L1_BYTES, W_POS, W_STATE, W_UID,
                     WAVE_RESIDENT, X_END, X_ERROR, X_ERROR_WAVE, X_EV_LEN, X_FLOPS, X_LDS_BYTES, X_WAVES_DONE)
from .placement import place_groups
from .result import IDLE_SLOT, STALL_CATEGORIES, WAVE_CATEGORIES, InstructionStats, SimResult, Timeline
from .spec import TimingSpec
from .state import CoreState, MemoryState, core_state, cost_arrays
from .streams import build_streams

__all__ = ["MemoryState", "Simulation", "build_result"]
_CHUNK = 1 << 20                # opportunities per call into the compiled loop


def _group_starts(trace: DispatchTrace) -> np.ndarray:
    """Index of the first wave of every workgroup (waves are in dispatch order), and the wave count at the end."""
    starts, last = [], None
    for i, wave in enumerate(trace.waves):
        if wave.workgroup != last:
            starts.append(i)
            last = wave.workgroup
    return np.asarray(starts + [len(trace.waves)], np.int64)


class Simulation:
    def __init__(self, trace: DispatchTrace, program: Program, spec: TimingSpec, res: WaveResources,
                 memory: MemoryState, start_cycle: int, listeners=(), progress: bool = False):
        self.trace, self.program, self.spec, self.res, self.memory = trace, program, spec, res, memory
        self.listeners = list(listeners)
        self.start = start_cycle
        if static_waves_per_simd(spec, res) == 0:
            raise BadInput(f"a workgroup of {res.waves_per_group} waves with {res.vgprs} VGPRs, {res.sgprs} SGPRs "
                           f"and {res.lds_bytes} bytes of LDS does not fit one CU of {spec.target}")
        memory.reset_counters()
        costs = cost_arrays(build_cost_table(program, spec))
        streams = build_streams(trace, spec, memory.pool_names, program)
        self.g_first = _group_starts(trace)
        self.st: CoreState = core_state(spec, res, memory, costs, streams, self.g_first, start_cycle,
                                        bool(self.listeners))
        self._bar = _progress_bar(len(trace.waves)) if progress else None

    @property
    def groups(self) -> int:
        return self.g_first.size - 1

    def run(self) -> None:
        st = self.st
        place_groups(st, self.start + self.spec.dispatch_overhead_cycles)
        self._check(st)
        self._replay()
        while True:
            status = core.run(st, _CHUNK)
            self._replay()
            if self._bar is not None:
                self._bar.n = int(st.x[X_WAVES_DONE])
                self._bar.refresh()
            if status == RUN_DONE:
                break
            if status == RUN_HEAP_FULL:
                st = self.st = st._replace(heap=np.concatenate((st.heap, np.zeros_like(st.heap))))
            elif status == RUN_ERROR:
                self._check(st)
            elif status not in (RUN_BUDGET, RUN_EVENTS_FULL):
                raise RuntimeError(f"timing core: unexpected status {status}")
        if self._bar is not None:
            self._bar.close()
        stuck = np.flatnonzero(st.wv[:, W_STATE] == WAVE_RESIDENT)
        if stuck.size:
            w = int(stuck[0])
            pc = int(st.pcs[st.w_start[w] + st.wv[w, W_POS]])
            raise KernelFailure(f"{self.trace.kernel}: {stuck.size} waves never finished (first: wave "
                                f"{int(st.wv[w, W_UID])} at instruction {pc}); a barrier no other wave reaches?")

    def _check(self, st: CoreState) -> None:
        error = int(st.x[X_ERROR])
        if not error:
            return
        w = int(st.x[X_ERROR_WAVE])
        if error == ERR_EMPTY_STREAM:
            raise ValueError(f"wave {w} of {self.trace.kernel} has an empty instruction stream")
        what = {ERR_STREAM_END: "its instruction stream ends without s_endpgm",
                ERR_QUEUE: f"more than {QUEUE} memory operations outstanding"}.get(error, f"error {error}")
        raise KernelFailure(f"{self.trace.kernel}: wave {w}: {what}")

    def _replay(self) -> None:
        """Hand the logged events to the listeners, in order, and empty the log."""
        st = self.st
        n = int(st.x[X_EV_LEN])
        if not n:
            return
        for kind, cycle, uid, pc, cu, simd in st.ev[:n].tolist():
            for listener in self.listeners:
                if kind == EV_ISSUE:
                    listener.on_issue(cycle, uid, pc, cu, simd)
                elif kind == EV_WAVE_START:
                    listener.on_wave_start(cycle, uid, cu, simd)
                else:
                    listener.on_wave_end(cycle, uid)
        st.x[X_EV_LEN] = 0


def _progress_bar(total: int):
    if not sys.stderr.isatty():
        return None
    from tqdm import tqdm
    return tqdm(total=total, unit="wave", desc="simulate", file=sys.stderr, leave=False)


def build_result(sim: Simulation, kernel: str) -> SimResult:
    spec, res, st, mem = sim.spec, sim.res, sim.st, sim.memory
    # the dispatch ends when its last wave ended and the memory pools finished the transfers it queued
    # (write-backs of evicted dirty lines), then the drain overhead
    traffic_end = math.ceil(max(mem.pf[:, PF_FREE].tolist()))
    end = max(sim.start, int(st.x[X_END]), traffic_end)
    cycles = end - sim.start + spec.drain_overhead_cycles
    nsimd = spec.cus * spec.simds
    slot_cycles = nsimd * spec.wave_slots_per_simd * cycles
    cells = st.inst_cycles.reshape(-1, WAVE_CATEGORIES)
    per_cat = cells.sum(axis=0).tolist()
    resident = sum(per_cat)
    stalls = {name: per_cat[i] for i, name in enumerate(STALL_CATEGORIES[:IDLE_SLOT])}
    stalls["idle_slot"] = slot_cycles - resident
    time_ms = spec.cycles_to_ms(cycles)
    pi = mem.pi.tolist()
    dram = pi[0][PI_READ_BYTES] + pi[0][PI_WRITE_BYTES]
    esram = pi[1][PI_READ_BYTES] + pi[1][PI_WRITE_BYTES] if len(pi) > 1 else 0
    l1_hits, l1_misses = mem.hits_misses(0, mem.l2_id)
    l2_hits, l2_misses = mem.hits_misses(mem.l2_id, mem.scalar_id - mem.l2_id)
    sc_hits, sc_misses = mem.hits_misses(mem.scalar_id, mem.icache_id - mem.scalar_id)
    cu_cycles = max(1, cycles * spec.cus)
    seconds = time_ms / 1000.0
    flops = int(st.x[X_FLOPS])
    return SimResult(
        kernel=kernel, target=spec.target, cycles=cycles, time_ms=time_ms, clock_mhz=spec.clock_mhz,
        waves=len(sim.trace.waves), workgroups=sim.groups,
        wave_instructions=int(st.issues.sum()), waves_per_simd=static_waves_per_simd(spec, res),
        achieved_waves_per_simd=resident / max(1, nsimd * cycles),
        utilisation={
            "valu": int(st.sm[:, S_VALU_BUSY].sum()) / max(1, nsimd * cycles),
            "salu": int(st.cu[:, C_SALU].sum()) / cu_cycles,
            "vmem": int(mem.vm[:, V_BUSY].sum()) / cu_cycles,
            "lds": int(st.cu[:, C_LDS_BUSY].sum()) / cu_cycles,
        },
        bytes={"l1": int(mem.vm[:, V_L1_BYTES].sum()), "l2": int(mem.l2_bytes.sum()), "dram": dram,
               "esram": esram, "lds": int(st.x[X_LDS_BYTES])},
        hit_rates={"l1": _rate(l1_hits, l1_hits + l1_misses), "l2": _rate(l2_hits, l2_hits + l2_misses),
                   "scalar_cache": _rate(sc_hits, sc_hits + sc_misses)},
        stalls=stalls, total_wave_cycles=slot_cycles, flops=flops,
        gflops=flops / seconds / 1e9 if seconds > 0 else 0.0,
        dram_gbps=dram / seconds / 1e9 if seconds > 0 else 0.0,
        model=MODEL_VERSION,
        resources={"vgprs": res.vgprs, "sgprs": res.sgprs, "lds_bytes": res.lds_bytes,
                   "waves_per_group": res.waves_per_group},
        instructions=_instruction_stats(st), timeline=_timeline(st, spec, end - sim.start),
    )


def _rate(hits: int, total: int) -> float | None:
    return hits / total if total else None


def _instruction_stats(st: CoreState) -> tuple[InstructionStats, ...]:
    rows = []
    cells_all = st.inst_cycles.reshape(-1, WAVE_CATEGORIES).tolist()
    for pc, (issues, cells) in enumerate(zip(st.issues.tolist(), cells_all)):
        if not issues and not any(cells):
            continue
        stalls = {STALL_CATEGORIES[c]: v for c, v in enumerate(cells) if v and c != 0}
        rows.append(InstructionStats(index=pc, issues=issues, issued_cycles=cells[0],
                                     stall_cycles=sum(stalls.values()), stalls=stalls))
    return tuple(rows)


def _timeline(st: CoreState, spec: TimingSpec, span_cycles: int) -> Timeline:
    width = int(st.tlw[0])
    buckets = st.tl.shape[1]
    used = min(buckets, max(1, -(-span_cycles // width)))
    nsimd = spec.cus * spec.simds
    scale = 1.0 / (width * nsimd)
    data = st.tl[:, :used].tolist()
    rows = {STALL_CATEGORIES[c]: tuple(round(v * scale, 4) for v in data[c]) for c in range(1, WAVE_CATEGORIES)}
    resident = tuple(round(v * scale, 4) for v in data[WAVE_CATEGORIES])
    rows = {STALL_CATEGORIES[0]: tuple(round(max(0.0, resident[b] - sum(r[b] for r in rows.values())), 4)
                                       for b in range(used)), **rows}
    return Timeline(bucket_cycles=width, resident_waves_per_simd=resident, stalls=rows)
