"""The core's state as arrays (CoreState, one record the compiled loop receives) and the memory system's state
that outlives one dispatch (MemoryState: L2, memory pools, per-CU L1s and vector-memory units, scalar and
instruction caches). Columns are named in layout.py."""
from __future__ import annotations

from collections import namedtuple

import numpy as np

from . import linecache
from .cache_geometry import CacheGeometry
from .costs import BRANCH, OP_SALU, VALU, CostTable
from .dispatcher import WaveResources, resident_group_limit
from .layout import (C_FIELDS, C_LDS_AVAIL, CH_FIELDS, D_FIELDS, D_SGPRS, D_SLOTS, D_VGPRS, F_FIELDS,
                     F_L1_CYCLES_PER_LINE, F_L2_CYCLES_PER_LINE, G_FIELDS, INF, P_BARRIER_CYCLES, P_BARRIER_SLOTS,
                     P_CUS, P_ENGINES, P_EXPORT_CYCLES, P_FIELDS, P_GROUP_LIMIT, P_ICACHE_CUS, P_ICACHE_ID,
                     P_ICACHE_MISS, P_L1_LATENCY, P_L1_SETS, P_L2_ID, P_L2_LATENCY, P_L2_SETS, P_L2_SLICES,
                     P_LDS_BANKS, P_LDS_LATENCY, P_LGKMCNT_MAX, P_LINE_BYTES, P_LOG, P_MARGIN, P_MAX_WAVES, P_PERIOD, P_RES_LDS,
                     P_RES_SGPRS, P_RES_VGPRS, P_SCALAR_CUS, P_SCALAR_ID, P_SCALAR_SETS, P_BRANCH_REFILL, P_SIMDS, P_SLOTS,
                     P_SMEM_HIT, P_SMEM_MISS, P_TA_LANES, P_TD_BYTES, P_VCC_DELAY, P_VMCNT_MAX, P_WAVE_LAUNCH, P_WPG, PF_BUSY,
                     PF_BYTES_PER_CLOCK, PF_FIELDS, PF_MIX_BYTES_PER_CLOCK, PF_WRITE_BYTES_PER_CLOCK, PI_CHANNELS,
                     PI_FIELDS, PI_LATENCY, PI_READ_BYTES, PI_WRITE_BYTES, QUEUE, S_CU, S_FIELDS, S_INDEX, S_SCHED,
                     S_VALU_OWNER, TIMELINE_BUCKETS, TIMELINE_WIDTH, V_FIELDS, V_FREE, W_FIELDS, X_FIELDS, X_FRESH)
from .result import WAVE_CATEGORIES
from .spec import TimingSpec
from .streams import Streams

CoreState = namedtuple("CoreState", (
    # per instruction of the program (costs.py)
    "c_op", "c_kind", "c_busy", "c_fetch", "c_vmcnt", "c_lgkmcnt", "c_expcnt", "c_wait", "c_flops", "c_line",
    "c_runnable", "c_hasdefs", "c_uses", "c_defs", "c_vccw", "c_vccr",
    # per wave instruction and per memory record (streams.py)
    *Streams._fields,
    # state: waves and their counters, SIMDs and their resident waves, CUs, dispatcher, workgroups
    "wv", "vmq", "lgq", "exq", "sm", "sw", "cu", "dsl", "dfree", "choice", "gr", "ga", "gs", "g_first", "se_next",
    # memory system (MemoryState) and spec figures
    "vm", "caches", "pf", "pi", "ch", "slice_free", "l2_bytes", "P", "F",
    # counters, statistics, timeline, event heap, listener log, scratch
    "x", "inst_cycles", "issues", "tl", "tlw", "heap", "ev", "scratch"))


class MemoryState:
    """Everything that outlives one dispatch in a sequence. A barrier between dispatches invalidates the L1s and
    scalar caches (see sequence.py); the L2 (dirty lines included), the pools' queues and the instruction caches
    carry over."""

    def __init__(self, spec: TimingSpec):
        esram = spec.esram_bytes > 0 and spec.esram_bytes_per_clock > 0
        self.pool_names = ("main", "esram") if esram else ("main",)
        n = len(self.pool_names)
        self.pf = np.zeros((n, PF_FIELDS))
        self.pi = np.zeros((n, PI_FIELDS), np.int64)
        self.pf[0, PF_BYTES_PER_CLOCK], self.pi[0, PI_LATENCY] = float(spec.dram_bytes_per_clock), \
            spec.dram_latency_cycles
        self.pf[0, PF_WRITE_BYTES_PER_CLOCK] = float(spec.dram_write_bytes_per_clock)
        self.pi[0, PI_CHANNELS] = max(1, spec.dram_channels)
        if esram:     # full duplex: each direction at esram_bytes_per_clock, both together at the mixed rate
            self.pf[1, PF_BYTES_PER_CLOCK], self.pi[1, PI_LATENCY] = float(spec.esram_bytes_per_clock), \
                spec.esram_latency_cycles
            self.pf[1, PF_WRITE_BYTES_PER_CLOCK] = float(spec.esram_bytes_per_clock)
            self.pf[1, PF_MIX_BYTES_PER_CLOCK] = float(spec.esram_mixed_bytes_per_clock)
            self.pi[1, PI_CHANNELS] = 1
        self.ch = np.zeros((n, int(self.pi[:, PI_CHANNELS].max()), CH_FIELDS))
        self.slice_free = np.zeros(spec.l2_slices)
        self.l2_bytes = np.zeros(2, np.int64)              # read, write
        self.vm = np.zeros((spec.cus, V_FIELDS), np.int64)
        self.scalar_groups = -(-spec.cus // spec.scalar_cache_cus)
        icache_groups = -(-spec.cus // spec.icache_cus)
        line = spec.line_bytes
        # set-associative caches: every set is its own LRU cache id (linecache), `ways` lines each
        self.l1_sets = _sets(spec.l1_bytes // line, spec.l1_ways)
        self.l2_sets = _sets((spec.l2_bytes // line) // spec.l2_slices, spec.l2_ways)
        self.scalar_sets = _sets(spec.scalar_cache_bytes // line, spec.scalar_cache_ways)
        caps = ([(spec.l1_bytes // line) // self.l1_sets] * (spec.cus * self.l1_sets)
                + [((spec.l2_bytes // line) // spec.l2_slices) // self.l2_sets] * (spec.l2_slices * self.l2_sets)
                + [(spec.scalar_cache_bytes // line) // self.scalar_sets] * (self.scalar_groups * self.scalar_sets)
                + [spec.icache_bytes // line] * icache_groups)
        self.caches = linecache.new_caches(caps)
        self.l2_id = spec.cus * self.l1_sets
        self.scalar_id = self.l2_id + spec.l2_slices * self.l2_sets
        self.icache_id = self.scalar_id + self.scalar_groups * self.scalar_sets
        self.cus = spec.cus

    def reset_counters(self) -> None:
        """Zero the statistics (not the contents) so a dispatch in a sequence reports only its own traffic."""
        self.caches.hits[:] = 0
        self.caches.misses[:] = 0
        self.l2_bytes[:] = 0
        self.pi[:, PI_READ_BYTES] = 0
        self.pi[:, PI_WRITE_BYTES] = 0
        self.pf[:, PF_BUSY] = 0.0
        free = self.vm[:, V_FREE].copy()
        self.vm[:] = 0
        self.vm[:, V_FREE] = free

    def invalidate_l1(self) -> None:
        for k in list(range(self.l2_id)) + list(range(self.scalar_id, self.icache_id)):
            linecache.clear(self.caches, k)

    def hits_misses(self, first: int, count: int) -> tuple[int, int]:
        return (int(self.caches.hits[first:first + count].sum()), int(self.caches.misses[first:first + count].sum()))


def _sets(lines: int, ways: int) -> int:
    """Sets of a cache of `lines` lines and `ways` ways (0: fully associative, one set)."""
    return CacheGeometry(size_bytes=lines, line_bytes=1, ways=ways or None).sets


def _register_bits(costs: CostTable) -> tuple[np.ndarray, np.ndarray]:
    regs = sorted({r for s in costs.uses + costs.defs for r in s})
    bit = {r: i for i, r in enumerate(regs)}
    words = max(1, -(-len(regs) // 64))
    uses = np.zeros((len(costs.op), words), np.uint64)
    defs = np.zeros((len(costs.op), words), np.uint64)
    for table, sets in ((uses, costs.uses), (defs, costs.defs)):
        for pc, regset in enumerate(sets):
            for r in regset:
                table[pc, bit[r] // 64] |= np.uint64(1) << np.uint64(bit[r] % 64)
    return uses, defs


def cost_arrays(costs: CostTable) -> dict:
    i64 = lambda values: np.asarray(values, np.int64)  # noqa: E731
    uses, defs = _register_bits(costs)
    runnable = [k in (VALU, BRANCH) or op == OP_SALU for k, op in zip(costs.kind, costs.op)]
    return dict(c_op=i64(costs.op), c_kind=i64(costs.kind), c_busy=i64(costs.busy_cycles),
                c_fetch=i64(costs.fetch_penalty), c_vmcnt=i64(costs.vmcnt), c_lgkmcnt=i64(costs.lgkmcnt),
                c_expcnt=i64(costs.expcnt), c_wait=i64(costs.wait_cycles), c_flops=i64(costs.flops_per_lane),
                c_line=i64(costs.icache_line), c_runnable=np.asarray(runnable, np.bool_),
                c_hasdefs=np.asarray([bool(d) for d in costs.defs], np.bool_), c_uses=uses, c_defs=defs,
                c_vccw=np.asarray(costs.vcc_write, np.bool_), c_vccr=np.asarray(costs.vcc_read, np.bool_))


def spec_figures(spec: TimingSpec, res: WaveResources, memory: MemoryState, log: bool) -> tuple:
    P = np.zeros(P_FIELDS, np.int64)
    values = {
        P_PERIOD: spec.issue_period_cycles, P_VMCNT_MAX: spec.vmcnt_max, P_LGKMCNT_MAX: spec.lgkmcnt_max,
        P_LDS_LATENCY: spec.lds_latency_cycles, P_EXPORT_CYCLES: spec.export_cycles,
        P_BARRIER_CYCLES: spec.barrier_cycles, P_LINE_BYTES: spec.line_bytes, P_L1_LATENCY: spec.l1_latency_cycles,
        P_L2_LATENCY: spec.l2_latency_cycles, P_L2_SLICES: spec.l2_slices, P_SMEM_HIT: spec.smem_hit_cycles,
        P_SMEM_MISS: spec.smem_miss_cycles, P_ICACHE_MISS: spec.l2_latency_cycles,
        P_WAVE_LAUNCH: spec.wave_launch_cycles, P_ENGINES: spec.shader_engines, P_SIMDS: spec.simds,
        P_SLOTS: spec.wave_slots_per_simd, P_BARRIER_SLOTS: spec.barrier_slots,
        P_GROUP_LIMIT: resident_group_limit(spec, res), P_RES_VGPRS: res.vgprs, P_RES_SGPRS: res.sgprs,
        P_RES_LDS: res.lds_bytes, P_WPG: res.waves_per_group, P_CUS: spec.cus,
        P_SCALAR_CUS: spec.scalar_cache_cus, P_ICACHE_CUS: spec.icache_cus, P_L2_ID: memory.l2_id,
        P_SCALAR_ID: memory.scalar_id, P_ICACHE_ID: memory.icache_id, P_LOG: int(log), P_LDS_BANKS: spec.lds_banks,
        P_MARGIN: spec.cus * spec.simds * spec.wave_slots_per_simd * 2 + 64,
        P_TA_LANES: spec.address_lanes_per_clock, P_TD_BYTES: spec.data_bytes_per_clock,
        P_L1_SETS: memory.l1_sets, P_L2_SETS: memory.l2_sets, P_SCALAR_SETS: memory.scalar_sets,
        P_VCC_DELAY: spec.vcc_salu_delay_cycles, P_BRANCH_REFILL: spec.taken_branch_cycles,
        P_MAX_WAVES: spec.max_waves}
    for index, value in values.items():
        P[index] = int(value)
    F = np.zeros(F_FIELDS)
    F[F_L1_CYCLES_PER_LINE] = spec.line_bytes / spec.l1_bytes_per_clock
    F[F_L2_CYCLES_PER_LINE] = spec.line_bytes / spec.l2_bytes_per_clock_per_slice
    return P, F


def core_state(spec: TimingSpec, res: WaveResources, memory: MemoryState, costs: dict, streams: Streams,
               g_first: np.ndarray, start_cycle: int, log: bool) -> CoreState:
    nw = streams.w_start.size - 1
    ng = g_first.size - 1
    nsimd = spec.cus * spec.simds
    wpg = res.waves_per_group
    P, F = spec_figures(spec, res, memory, log)
    sm = np.zeros((nsimd, S_FIELDS), np.int64)
    sm[:, S_VALU_OWNER] = -1
    sm[:, S_SCHED] = INF
    sm[:, S_INDEX] = np.arange(nsimd) % spec.simds
    sm[:, S_CU] = np.arange(nsimd) // spec.simds
    cu = np.zeros((spec.cus, C_FIELDS), np.int64)
    cu[:, C_LDS_AVAIL] = spec.lds_bytes_per_cu
    dsl = np.zeros((spec.cus, spec.simds, D_FIELDS), np.int64)
    dsl[:, :, D_SLOTS], dsl[:, :, D_VGPRS], dsl[:, :, D_SGPRS] = (spec.wave_slots_per_simd, spec.vgprs_per_lane,
                                                                  spec.sgprs_per_simd)
    x = np.zeros(X_FIELDS, np.int64)
    x[X_FRESH] = -(1 << 40)
    margin = int(P[P_MARGIN])
    return CoreState(
        **costs, **streams._asdict(),
        wv=np.zeros((nw, W_FIELDS), np.int64), vmq=np.zeros((nw, QUEUE), np.int64),
        lgq=np.zeros((nw, QUEUE), np.int64), exq=np.zeros((nw, QUEUE), np.int64), sm=sm,
        sw=np.zeros((nsimd, max(1, spec.wave_slots_per_simd)), np.int64), cu=cu, dsl=dsl,
        dfree=np.zeros((spec.simds, D_FIELDS), np.int64), choice=np.zeros(max(1, wpg), np.int64),
        gr=np.zeros((ng, G_FIELDS), np.int64), ga=np.zeros((ng, max(1, wpg)), np.int64),
        gs=np.zeros((ng, max(1, wpg)), np.int64), g_first=g_first,
        se_next=np.full(spec.shader_engines, start_cycle + spec.dispatch_overhead_cycles, np.int64),
        vm=memory.vm, caches=memory.caches, pf=memory.pf, pi=memory.pi, ch=memory.ch, slice_free=memory.slice_free,
        l2_bytes=memory.l2_bytes, P=P, F=F, x=x,
        inst_cycles=np.zeros(costs["c_op"].size * WAVE_CATEGORIES, np.int64), issues=np.zeros(costs["c_op"].size, np.int64),
        tl=np.zeros((WAVE_CATEGORIES + 1, TIMELINE_BUCKETS), np.int64),
        tlw=np.array([TIMELINE_WIDTH, start_cycle], np.int64),
        heap=np.zeros(4 * margin + 1024, np.int64), ev=np.zeros((4 * margin + 1024 if log else 1, 6), np.int64),
        scratch=np.zeros(max(64, spec.wave_slots_per_simd), np.int64))
