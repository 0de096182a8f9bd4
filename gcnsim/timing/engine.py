"""The simulation: builds the units from the spec, runs the event loop, and assembles the SimResult.

Event-driven: each SIMD has at most one pending wake-up (its next issue opportunity at which some wave may
issue); cycles in which nothing can happen are skipped. All waiting times are known when a wait starts (memory
completion times are computed at issue), so no unit needs to be ticked."""
from __future__ import annotations

import heapq
import math
import sys

from .. import MODEL_VERSION
from ..emu.trace import DispatchTrace, MemoryAccess
from ..isa.instruction import Program
from .caches import LineCache
from .costs import BRANCH, OP_SALU, VALU, build_cost_table
from .dispatcher import Dispatcher, WaveResources, static_waves_per_simd
from .dram import build_pools
from .l2 import L2
from .lds import LocalDataShare
from .listeners import TimelineRecorder
from .result import (IDLE_SLOT, STALL_CATEGORIES, WAVE_CATEGORIES, InstructionStats, SimResult, Timeline)
from .scalar import InstructionCache, ScalarCache
from .sequencer import INF, Group, IssueLogic, Simd, Wave
from .spec import TimingSpec
from .vmem import VectorMemory, coalesce


class MemoryState:
    """Everything that outlives one dispatch in a sequence: L2, memory pools, per-CU L1s, scalar and instruction
    caches. A barrier between dispatches invalidates the L1s and scalar caches (see sequence.py)."""

    def __init__(self, spec: TimingSpec):
        self.pools = build_pools(spec)
        self.l2 = L2(spec, self.pools)
        self.vmem = [VectorMemory(spec, self.l2) for _ in range(spec.cus)]
        groups = -(-spec.cus // spec.scalar_cache_cus)
        self.scalar = [ScalarCache(spec) for _ in range(groups)]
        self.icache = [InstructionCache(spec) for _ in range(-(-spec.cus // spec.icache_cus))]

    def reset_counters(self) -> None:
        """Zero the statistics (not the contents) so a dispatch in a sequence reports only its own traffic."""
        for unit in self.vmem:
            unit.busy_cycles = unit.requested_bytes = unit.l1_bytes = unit.instructions = 0
            unit.l1.hits = unit.l1.misses = 0
        self.l2.read_bytes = self.l2.write_bytes = 0
        for sl in self.l2.slices:
            sl.cache.hits = sl.cache.misses = 0
        for pool in self.pools.values():
            pool.read_bytes = pool.write_bytes = 0
            pool.busy_cycles = 0.0
        for cache in self.scalar + self.icache:
            cache.cache.hits = cache.cache.misses = 0

    def invalidate_l1(self) -> None:
        for unit in self.vmem:
            unit.invalidate()
        for sc in self.scalar:
            sc.cache = LineCache(sc.cache.capacity_lines)


class CuState:
    __slots__ = ("index", "simds", "vmem", "lds", "export_free", "scalar", "icache", "salu_issued")

    def __init__(self, spec, index, memory: MemoryState, first_uid):
        self.index = index
        self.simds = [Simd(first_uid + s, self, s) for s in range(spec.simds)]
        self.vmem = memory.vmem[index]
        self.lds = LocalDataShare(spec)
        self.export_free = 0
        self.scalar = memory.scalar[index // spec.scalar_cache_cus]
        self.icache = memory.icache[index // spec.icache_cus]
        self.salu_issued = 0


class Simulation(IssueLogic):
    def __init__(self, trace: DispatchTrace, program: Program, spec: TimingSpec, res: WaveResources,
                 memory: MemoryState, start_cycle: int, listeners=(), progress: bool = False):
        self.trace, self.program, self.spec, self.res = trace, program, spec, res
        self.costs = build_cost_table(program, spec)
        c = self.costs
        self.c_op, self.c_kind, self.c_uses, self.c_defs = c.op, c.kind, c.uses, c.defs
        # kinds the batched loop may issue: VALU, SALU (not SMEM), branch (sequencer._valu_run)
        self.c_runnable = tuple(k in (VALU, BRANCH) or op == OP_SALU for k, op in zip(c.kind, c.op))
        self.c_busy, self.c_flops, self.c_fetch, self.c_line = c.busy_cycles, c.flops_per_lane, c.fetch_penalty, \
            c.icache_line
        self.period = spec.issue_period_cycles
        self.memory = memory
        memory.reset_counters()
        self.pools = memory.pools
        self.placement = dict(trace.buffer_placement)
        self.cus = [CuState(spec, i, memory, i * spec.simds) for i in range(spec.cus)]
        self.simds = [s for cu in self.cus for s in cu.simds]
        self.listeners = list(listeners)
        self.inst_cycles = [0] * (len(program.instructions) * WAVE_CATEGORIES)
        self.issues = [0] * len(program.instructions)
        self.timeline = TimelineRecorder(WAVE_CATEGORIES + 1, origin_cycle=start_cycle)  # + residency row
        self.flops = 0
        self.lds_bytes = 0
        self.heap: list = []
        self.start = start_cycle
        self._fresh = -(1 << 40)
        self._groups = _split_groups(trace)
        self.dispatcher = Dispatcher(spec, res, len(self._groups), start_cycle + spec.dispatch_overhead_cycles)
        self.end = start_cycle
        self.waves_done = 0
        self._bar = _progress_bar(len(trace.waves)) if progress else None

    # --- helpers used by the sequencer ---
    def _align(self, t, index: int) -> int:
        if t.__class__ is not int:
            t = math.ceil(t)
        return t + (index - t) % self.period

    def _schedule(self, simd: Simd, t) -> None:
        t = self._align(t, simd.index)
        if t < simd.scheduled:
            simd.scheduled = t
            heapq.heappush(self.heap, (t, simd.uid))

    def _lines(self, access: MemoryAccess) -> list[int]:
        return coalesce(access, self.spec.line_bytes)

    def _fresh_lines(self, lanes: int) -> list[int]:
        """A memory op without addresses in the trace: its bytes are assumed contiguous and never cached before."""
        n = max(1, -(-lanes * 4 // self.spec.line_bytes))
        self._fresh -= n
        return list(range(self._fresh, self._fresh + n))

    @staticmethod
    def _bytes_per_lane(access) -> int:
        return access.bytes_per_lane if access is not None else 4

    # --- dispatch ---
    def _place(self, t: int) -> None:
        for group_index, cu_index, simds, launches in self.dispatcher.place(t):
            cu = self.cus[cu_index]
            group = Group(group_index, cu, simds)
            for wave_trace, s, launch in zip(self._groups[group_index], simds, launches):
                simd = cu.simds[s]
                w = Wave(len(self._wave_index), group, cu, simd, wave_trace.pcs.tolist(),
                         wave_trace.exec_counts.tolist(), wave_trace.memory, t, launch)
                self._wave_index.append(w)
                if not w.pcs:
                    raise ValueError(f"wave {w.uid} of {self.trace.kernel} has an empty instruction stream")
                w.kind = self.c_kind[w.pc]
                w.ready = self._align(launch, s)
                simd.waves.append(w)
                self._schedule(simd, w.ready)
                for listener in self.listeners:
                    listener.on_wave_start(launch, w.uid, cu_index, s)

    def _wave_done(self, w: Wave) -> None:
        group = w.group
        group.live -= 1
        w.pcs, w.execs, w.mem = (), (), {}     # a finished wave's stream is no longer needed (memory)
        self.end = max(self.end, w.end)
        self.timeline.add(w.placed, w.end, WAVE_CATEGORIES)
        self.waves_done += 1
        for listener in self.listeners:
            listener.on_wave_end(w.end, w.uid)
        if self._bar is not None:
            self._bar.update(1)
        if group.arrived and len(group.arrived) >= group.live:
            self._release_barrier(group, w.end)
        if group.live == 0:
            self.dispatcher.release(group.cu.index, group.simds)
            self._place(w.end)

    def run(self) -> None:
        self._wave_index: list[Wave] = []
        self._place(self.start + self.spec.dispatch_overhead_cycles)
        heap, simds, period = self.heap, self.simds, self.period
        pop, push = heapq.heappop, heapq.heappush
        opportunity = self._opportunity
        while heap:
            t, uid = pop(heap)
            simd = simds[uid]
            if t != simd.scheduled:
                continue
            simd.scheduled = INF
            nxt = opportunity(simd, t)
            if nxt != INF:
                if nxt.__class__ is not int:
                    nxt = math.ceil(nxt)
                nxt += (simd.index - nxt) % period
                if nxt < simd.scheduled:
                    simd.scheduled = nxt
                    push(heap, (nxt, uid))
        if self._bar is not None:
            self._bar.close()
        stuck = [w for w in self._wave_index if w.pos < len(w.pcs)]
        if stuck:
            from ..errors import KernelFailure
            raise KernelFailure(f"{self.trace.kernel}: {len(stuck)} waves never finished (first: wave {stuck[0].uid} "
                                f"at instruction {stuck[0].pcs[stuck[0].pos]}); a barrier no other wave reaches?")


def _split_groups(trace: DispatchTrace) -> list[list]:
    groups: list[list] = []
    last = None
    for wave in trace.waves:
        if wave.workgroup != last:
            groups.append([])
            last = wave.workgroup
        groups[-1].append(wave)
    return groups


def _progress_bar(total: int):
    if not sys.stderr.isatty():
        return None
    from tqdm import tqdm
    return tqdm(total=total, unit="wave", desc="simulate", file=sys.stderr, leave=False)


def build_result(sim: Simulation, kernel: str) -> SimResult:
    spec, res = sim.spec, sim.res
    # the dispatch ends when its last wave ended and the memory pools finished the transfers it queued
    # (write-backs of evicted dirty lines), then the drain overhead
    traffic_end = math.ceil(max(pool.free_at for pool in sim.memory.pools.values()))
    sim.end = max(sim.end, traffic_end)
    cycles = sim.end - sim.start + spec.drain_overhead_cycles
    nsimd = spec.cus * spec.simds
    slot_cycles = nsimd * spec.wave_slots_per_simd * cycles
    per_cat = [0] * WAVE_CATEGORIES
    cells = sim.inst_cycles
    for i, value in enumerate(cells):
        if value:
            per_cat[i % WAVE_CATEGORIES] += value
    resident = sum(per_cat)
    stalls = {name: per_cat[i] for i, name in enumerate(STALL_CATEGORIES[:IDLE_SLOT])}
    stalls["idle_slot"] = slot_cycles - resident
    time_ms = spec.cycles_to_ms(cycles)
    mem = sim.memory
    dram = mem.pools["main"]
    esram = mem.pools.get("esram")
    l1_hits = sum(cu.vmem.l1.hits for cu in sim.cus)
    l1_misses = sum(cu.vmem.l1.misses for cu in sim.cus)
    sc_hits = sum(sc.cache.hits for sc in mem.scalar)
    sc_total = sc_hits + sum(sc.cache.misses for sc in mem.scalar)
    cu_cycles = max(1, cycles * spec.cus)
    seconds = time_ms / 1000.0
    return SimResult(
        kernel=kernel, target=spec.target, cycles=cycles, time_ms=time_ms, clock_mhz=spec.clock_mhz,
        waves=len(sim.trace.waves), workgroups=len(sim._groups),
        wave_instructions=sum(sim.issues), waves_per_simd=static_waves_per_simd(spec, res),
        achieved_waves_per_simd=resident / max(1, nsimd * cycles),
        utilisation={
            "valu": sum(s.valu_busy for s in sim.simds) / max(1, nsimd * cycles),
            "salu": sum(cu.salu_issued for cu in sim.cus) / cu_cycles,
            "vmem": sum(cu.vmem.busy_cycles for cu in sim.cus) / cu_cycles,
            "lds": sum(cu.lds.busy_cycles for cu in sim.cus) / cu_cycles,
        },
        bytes={"l1": sum(cu.vmem.l1_bytes for cu in sim.cus), "l2": mem.l2.read_bytes + mem.l2.write_bytes,
               "dram": dram.read_bytes + dram.write_bytes,
               "esram": (esram.read_bytes + esram.write_bytes) if esram else 0, "lds": sim.lds_bytes},
        hit_rates={"l1": _rate(l1_hits, l1_hits + l1_misses), "l2": _rate(mem.l2.hits, mem.l2.hits + mem.l2.misses),
                   "scalar_cache": _rate(sc_hits, sc_total)},
        stalls=stalls, total_wave_cycles=slot_cycles, flops=sim.flops,
        gflops=sim.flops / seconds / 1e9 if seconds > 0 else 0.0,
        dram_gbps=(dram.read_bytes + dram.write_bytes) / seconds / 1e9 if seconds > 0 else 0.0,
        model=MODEL_VERSION,
        resources={"vgprs": res.vgprs, "sgprs": res.sgprs, "lds_bytes": res.lds_bytes,
                   "waves_per_group": res.waves_per_group},
        instructions=_instruction_stats(sim), timeline=_timeline(sim, cycles),
    )


def _rate(hits: int, total: int) -> float | None:
    return hits / total if total else None


def _instruction_stats(sim: Simulation) -> tuple[InstructionStats, ...]:
    rows = []
    nc = WAVE_CATEGORIES
    for pc in range(len(sim.issues)):
        cells = sim.inst_cycles[pc * nc:(pc + 1) * nc]
        if not sim.issues[pc] and not any(cells):
            continue
        stalls = {STALL_CATEGORIES[c]: v for c, v in enumerate(cells) if v and c != 0}
        rows.append(InstructionStats(index=pc, issues=sim.issues[pc], issued_cycles=cells[0],
                                     stall_cycles=sum(stalls.values()), stalls=stalls))
    return tuple(rows)


def _timeline(sim: Simulation, cycles: int) -> Timeline:
    rec = sim.timeline
    first = 0
    used = rec.buckets_used(sim.end - sim.start)
    nsimd = sim.spec.cus * sim.spec.simds
    scale = 1.0 / (rec.width * nsimd)
    rows = {STALL_CATEGORIES[c]: tuple(round(v * scale, 4) for v in rec.data[c][first:first + used])
            for c in range(1, WAVE_CATEGORIES)}
    resident = tuple(round(v * scale, 4) for v in rec.data[WAVE_CATEGORIES][first:first + used])
    rows = {STALL_CATEGORIES[0]: tuple(round(max(0.0, resident[b] - sum(r[b] for r in rows.values())), 4)
                                       for b in range(used)), **rows}
    return Timeline(bucket_cycles=rec.width, resident_waves_per_simd=resident, stalls=rows)
