"""The units behind the sequencer, compiled, over the state arrays of engine.CoreState (`st`). Each unit has the
same small contract: `<unit>_issue(st, cu, t, ...)` takes one wave instruction the sequencer issued at cycle t (the
unit was free) and returns the cycle its result (or acknowledgement) is back, updating the unit's own rows of state
(busy-until, counters, cache contents). Costs that depend only on the instruction and the spec (lines touched,
busy cycles, LDS bank cycles) were computed once when the streams were built (streams.py).

  vector memory (TA/TD + vector L1) -> L2 slice (per channel, write-back) -> memory pool (DRAM / ESRAM queue)
  scalar cache (SMEM), instruction cache (fetch), LDS (banked), and the timeline recorder."""
from __future__ import annotations

import numpy as np

from . import linecache
from .jit import njit, njit_inline
from .layout import (C_EXPORT_FREE, C_LDS_BUSY, C_LDS_FREE, CH_MIX_FREE, CH_READ_FREE, CH_WRITE_FREE,
                     F_L1_CYCLES_PER_LINE, F_L2_CYCLES_PER_LINE, P_EXPORT_CYCLES, P_ICACHE_CUS, P_ICACHE_ID,
                     P_ICACHE_MISS, P_L1_LATENCY, P_L1_SETS, P_L2_ID, P_L2_LATENCY, P_L2_SETS, P_L2_SLICES,
                     P_LDS_LATENCY, P_LINE_BYTES, P_PERIOD, P_SCALAR_CUS, P_SCALAR_ID, P_SCALAR_SETS, P_SMEM_HIT,
                     P_SMEM_MISS, P_TA_LANES, P_TD_BYTES, PF_BUSY, PF_BYTES_PER_CLOCK, PF_FREE,
                     PF_MIX_BYTES_PER_CLOCK, PF_WRITE_BYTES_PER_CLOCK, PI_CHANNELS, PI_LATENCY, PI_READ_BYTES,
                     PI_WRITE_BYTES, V_BUSY, V_FREE, V_INSTRUCTIONS, V_L1_BYTES, V_REQUESTED_BYTES)


@njit_inline
def _queue(st, pool, c, col, t, duration):
    free = st.ch[pool, c, col]
    start = t if t > free else free
    st.ch[pool, c, col] = start + duration
    return start + duration


@njit_inline
def pool_transfer(st, pool, t, nbytes, line, write):
    """Queue `nbytes` of `line` on its channel of a memory pool at time t (float); returns when it ends. A DRAM
    channel is half duplex (reads and write-backs share its bus; writes at the slower write rate, which carries
    the read/write turnaround); a full-duplex pool (ESRAM) has a queue per direction and, as its own queue, the
    combined rate both directions share: a transfer ends when both of its queues have moved it."""
    n = st.pi[pool, PI_CHANNELS]
    c = line % n
    mix = st.pf[pool, PF_MIX_BYTES_PER_CLOCK]
    rate = st.pf[pool, PF_WRITE_BYTES_PER_CLOCK] if write else st.pf[pool, PF_BYTES_PER_CLOCK]
    duration = nbytes * n / rate
    end = _queue(st, pool, c, CH_WRITE_FREE if (write and mix > 0) else CH_READ_FREE, t, duration)
    if mix > 0:
        end_mix = _queue(st, pool, c, CH_MIX_FREE, t, nbytes * n / mix)
        if end_mix > end:
            end = end_mix
    st.pf[pool, PF_BUSY] += duration / n
    if end > st.pf[pool, PF_FREE]:
        st.pf[pool, PF_FREE] = end
    return end


@njit_inline
def _l2_slot(st, line, t):
    """The line's slice (line % slices, its bandwidth queue) and the cache id of its set in that slice (the line
    bits above the slice interleave pick the set)."""
    n = st.P[P_L2_SLICES]
    s = line % n
    free = st.slice_free[s]
    start = t if t > free else free
    st.slice_free[s] = start + st.F[F_L2_CYCLES_PER_LINE]
    sets = st.P[P_L2_SETS]
    return st.P[P_L2_ID] + s * sets + (line // n) % sets, start


@njit_inline
def l1_id(st, cu, line):
    """Cache id of the line's set in the CU's vector L1."""
    sets = st.P[P_L1_SETS]
    return cu * sets + line % sets


@njit_inline
def _write_back(st, evicted, victim, victim_pool, start):
    if evicted:
        st.pi[victim_pool, PI_WRITE_BYTES] += st.P[P_LINE_BYTES]
        pool_transfer(st, victim_pool, start, st.P[P_LINE_BYTES], victim, True)


@njit_inline
def l2_read(st, line, t, pool):
    """A line read at the L2 at time t (an L1 miss): when it is back at the requesting L1."""
    line_bytes = st.P[P_LINE_BYTES]
    st.l2_bytes[0] += line_bytes
    k, start = _l2_slot(st, line, t)
    hit, _, evicted, victim, victim_pool = linecache.access(st.caches, k, line, False)
    _write_back(st, evicted, victim, victim_pool, start)
    if hit:
        return start + st.P[P_L2_LATENCY]
    st.pi[pool, PI_READ_BYTES] += line_bytes
    end = pool_transfer(st, pool, start, line_bytes, line, False)
    return end + st.pi[pool, PI_LATENCY] + st.P[P_L2_LATENCY]


@njit_inline
def l2_write(st, line, t, pool):
    """A store (or atomic) of one line at the L2: allocates it dirty; returns its acknowledgement time."""
    st.l2_bytes[1] += st.P[P_LINE_BYTES]
    k, start = _l2_slot(st, line, t)
    _, node, evicted, victim, victim_pool = linecache.access(st.caches, k, line, True)
    st.caches.pool[node] = pool
    _write_back(st, evicted, victim, victim_pool, start)
    return start + st.P[P_L2_LATENCY]


@njit_inline
def vmem_busy(st, lanes, bytes_per_lane, nlines):
    """Cycles the CU's vector memory path is occupied by one instruction: max(TA, TD, L1 lines) (streams.py
    computes the same for every recorded access)."""
    ta = -(-lanes // st.P[P_TA_LANES])
    td = -(-(lanes * bytes_per_lane) // st.P[P_TD_BYTES])
    l1 = int(np.ceil(nlines * st.F[F_L1_CYCLES_PER_LINE]))
    return max(1, ta, td, l1)


@njit_inline
def vmem_issue(st, cu, t, l0, nlines, fresh, lanes, bytes_per_lane, busy, store, pool):
    """One wave's load/store at cycle t: lines st.lines[l0:l0+nlines] (or fresh..fresh+nlines when the trace has
    no addresses). Returns when its data (or ack) is back."""
    st.vm[cu, V_FREE] = t + busy
    st.vm[cu, V_BUSY] += busy
    st.vm[cu, V_INSTRUCTIONS] += 1
    st.vm[cu, V_REQUESTED_BYTES] += lanes * bytes_per_lane
    st.vm[cu, V_L1_BYTES] += nlines * st.P[P_LINE_BYTES]
    latency = st.P[P_L1_LATENCY]
    done = float(t + busy + latency)
    step = st.F[F_L1_CYCLES_PER_LINE]
    t_line = float(t + latency)
    for i in range(nlines):
        line = st.lines[l0 + i] if fresh == 0 else fresh + i
        if store:
            linecache.invalidate(st.caches, l1_id(st, cu, line), line)       # write-through, no allocate
            ready = l2_write(st, line, t_line, pool)
            if ready > done:
                done = ready
        else:
            hit, _, _, _, _ = linecache.access(st.caches, l1_id(st, cu, line), line, False)
            if not hit:
                ready = l2_read(st, line, t_line, pool)
                if ready > done:
                    done = ready
        t_line += step
    return int(np.ceil(done))


@njit_inline
def scalar_latency(st, cu, l0, nlines, line):
    """Latency of one SMEM load (a miss on any of its lines costs the miss latency); nlines < 0: the single
    pseudo-line `line` (no addresses in the trace)."""
    sets = st.P[P_SCALAR_SETS]
    k = st.P[P_SCALAR_ID] + (cu // st.P[P_SCALAR_CUS]) * sets
    latency = st.P[P_SMEM_HIT]
    n = 1 if nlines < 0 else nlines
    for i in range(n):
        ln = line if nlines < 0 else st.lines[l0 + i]
        hit, _, _, _, _ = linecache.access(st.caches, k + ln % sets, ln, False)
        if not hit:
            latency = st.P[P_SMEM_MISS]
    return latency


@njit
def fetch_delay(st, cu, line):
    """Instruction fetch of a code line: 0 on an instruction-cache hit, else the L2 latency."""
    k = st.P[P_ICACHE_ID] + cu // st.P[P_ICACHE_CUS]
    hit, _, _, _, _ = linecache.access(st.caches, k, line, False)
    return 0 if hit else st.P[P_ICACHE_MISS]


@njit_inline
def lds_issue(st, cu, t, cycles):
    """One wave's LDS access taking `cycles` bank cycles (streams.py): when its data is back (lgkmcnt)."""
    st.cu[cu, C_LDS_FREE] = t + cycles
    st.cu[cu, C_LDS_BUSY] += cycles
    return t + cycles + st.P[P_LDS_LATENCY]


@njit_inline
def export_issue(st, cu, t):
    """An export (or GDS-less message path): the CU's export bus for one issue period; done after export_cycles."""
    st.cu[cu, C_EXPORT_FREE] = t + st.P[P_PERIOD]
    return t + st.P[P_EXPORT_CYCLES]


@njit
def _merge(st):
    half = st.tl.shape[1] // 2
    for c in range(st.tl.shape[0]):
        for i in range(half):
            st.tl[c, i] = st.tl[c, 2 * i] + st.tl[c, 2 * i + 1]
        for i in range(half, st.tl.shape[1]):
            st.tl[c, i] = 0
    st.tlw[0] *= 2


@njit_inline
def timeline_add(st, t0, t1, category):
    """Wave-cycles [t0, t1) of a category into fixed-width buckets; the width doubles (pairs merge) when the
    dispatch outgrows the buckets, so no cycle is ever dropped."""
    if t1 <= t0:
        return
    t0 -= st.tlw[1]
    t1 -= st.tlw[1]
    buckets = st.tl.shape[1]
    while (t1 - 1) // st.tlw[0] >= buckets:
        _merge(st)
    width = st.tlw[0]
    b0, b1 = t0 // width, (t1 - 1) // width
    if b0 == b1:
        st.tl[category, b0] += t1 - t0
        return
    st.tl[category, b0] += (b0 + 1) * width - t0
    for b in range(b0 + 1, b1):
        st.tl[category, b] += width
    st.tl[category, b1] += t1 - b1 * width

