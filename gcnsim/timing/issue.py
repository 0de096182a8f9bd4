"""Issuing one wave instruction (both issue paths end here: core.opportunity and the batched batch.valu_run): drive
its unit, charge its cycles to the instruction, queue its completion on the wave's counters, take the instruction
fetch, step the wave; barriers."""
from __future__ import annotations

from .costs import (OP_BARRIER, OP_ENDPGM, OP_EXPORT, OP_GDS, OP_LDS, OP_MESSAGE, OP_NOP, OP_SALU, OP_SLEEP, OP_SMEM,
                    OP_VALU, OP_VATOMIC, OP_VSTORE, SCALAR, VALU)
from .jit import njit, njit_inline
from .layout import (C_SALU, ERR_QUEUE, ERR_STREAM_END, EV_ISSUE, G_LIVE, G_NARR, G_SIZE, INF, P_BARRIER_CYCLES,
                     P_LDS_BANKS, P_LDS_LATENCY, P_LINE_BYTES, P_LOG, P_PERIOD, QUEUE, W_ACCT, W_END, W_EXN,
                     W_GROUP, W_LGN, W_PC, W_POS, W_READY, W_REASON, W_REC, W_SIDX, W_SIMD, W_UID, W_VMH, W_VMN,
                     X_ERROR, X_ERROR_WAVE, X_FRESH, X_LDS_BYTES)
from .result import BARRIER, CONFLICT, ISSUED, SLEEP, WAVE_CATEGORIES
from .schedule import log_event, schedule
from .units import export_issue, lds_issue, scalar_latency, timeline_add, vmem_busy, vmem_issue
from .wave import advance, alu, fetch, push, vm_at

WC = WAVE_CATEGORIES


@njit_inline
def record(st, w, pos):
    """The memory record of the wave's instruction at `pos` (records are in position order), or -1."""
    c, end = st.wv[w, W_REC], st.rec_start[w + 1]
    while c < end and st.rec_pos[c] < pos:
        c += 1
    st.wv[w, W_REC] = c
    return c if c < end and st.rec_pos[c] == pos else -1


@njit_inline
def memory_op(st, w, cu, pc, op, t, pos):
    """SMEM and vector memory: drive the unit, queue the completion on lgkmcnt / vmcnt."""
    rec = record(st, w, pos)
    lanes = st.execs[st.w_start[w] + pos]
    if op == OP_SMEM:
        st.cu[cu, C_SALU] += 1
        if rec >= 0:
            latency = scalar_latency(st, cu, st.m_l0[rec], st.m_nl[rec], 0)
        else:
            latency = scalar_latency(st, cu, 0, -1, -(pc + 1))
        push(st, st.lgq, w, W_LGN, t + latency, t)
        return
    store = op >= OP_VSTORE
    if rec < 0:         # no addresses in the trace: contiguous bytes never cached before
        n = max(1, -(-lanes * 4 // st.P[P_LINE_BYTES]))
        st.x[X_FRESH] -= n
        done = vmem_issue(st, cu, t, 0, n, st.x[X_FRESH], lanes, 4, vmem_busy(st, lanes, 4, n), store, 0)
    else:
        done = vmem_issue(st, cu, t, st.m_l0[rec], st.m_nl[rec], 0, lanes, st.m_bpl[rec], st.m_busy[rec], store,
                          st.m_pool[rec])
    n = st.wv[w, W_VMN]
    if n:
        last = vm_at(st, w, n - 1)
        if last > done:
            done = last         # vector memory returns in order
    if n >= QUEUE:
        st.x[X_ERROR] = ERR_QUEUE
        st.x[X_ERROR_WAVE] = w
        return
    st.vmq[w, (st.wv[w, W_VMH] + n) % QUEUE] = done
    st.wv[w, W_VMN] = n + 1


@njit
def unit_op(st, w, cu, op, t):
    """An instruction that drives a unit other than the ALUs (SMEM, vector memory, LDS, GDS, export, messages)
    and queues its completion on the wave's counters."""
    pos = st.wv[w, W_POS]
    if op <= OP_VATOMIC:            # SMEM and vector memory
        memory_op(st, w, cu, st.wv[w, W_PC], op, t, pos)
    elif op == OP_LDS:
        rec = record(st, w, pos)
        lanes = st.execs[st.w_start[w] + pos]
        if rec >= 0:
            cycles, bpl = st.m_lds[rec], st.m_bpl[rec]
        else:
            cycles, bpl = max(1, -(-lanes // st.P[P_LDS_BANKS])), 4
        push(st, st.lgq, w, W_LGN, lds_issue(st, cu, t, cycles), t)
        st.x[X_LDS_BYTES] += lanes * bpl
    elif op == OP_GDS or op == OP_MESSAGE:
        push(st, st.lgq, w, W_LGN, t + st.P[P_LDS_LATENCY], t)
    elif op == OP_EXPORT:
        push(st, st.exq, w, W_EXN, export_issue(st, cu, t), t)


@njit_inline
def issue(st, w, s, cu, pc, op, t):
    """Issue the wave's next instruction at t: drive its unit, charge its cycles, advance the wave."""
    period = st.P[P_PERIOD]
    d = t - st.wv[w, W_ACCT]
    base = pc * WC
    if d > 0:                                   # the wait that ends now, charged to this instruction
        r = st.wv[w, W_REASON]
        st.inst_cycles[base + r] += d
        if r != ISSUED:
            timeline_add(st, st.wv[w, W_ACCT], t, r)
    st.issues[pc] += 1
    cadence = period                            # cycles until the wave may issue again
    if op == OP_VALU:
        alu(st, w, s, pc, t, VALU)
    elif op == OP_SALU:
        alu(st, w, s, pc, t, SCALAR)
    elif op <= OP_EXPORT or op == OP_MESSAGE:   # a call: the ALU-only issue path stays small
        unit_op(st, w, cu, op, t)
    elif op == OP_NOP or op == OP_SLEEP:
        cadence = max(period, st.c_wait[pc])
    st.inst_cycles[base] += period
    ready = t + cadence
    if cadence > period:
        st.inst_cycles[base + SLEEP] += cadence - period
        timeline_add(st, t + period, ready, SLEEP)
    ready = fetch(st, w, cu, pc, ready, base)
    st.wv[w, W_ACCT] = ready
    st.wv[w, W_REASON] = CONFLICT   # if it does not issue as soon as it is ready, something else took the slot
    st.wv[w, W_READY] = ready
    more = advance(st, w)
    if st.P[P_LOG]:
        log_event(st, EV_ISSUE, t, st.wv[w, W_UID], pc, cu, st.wv[w, W_SIDX])
    if op == OP_ENDPGM:
        st.wv[w, W_END] = ready
    elif not more:
        st.x[X_ERROR] = ERR_STREAM_END
        st.x[X_ERROR_WAVE] = w
    elif op == OP_BARRIER and st.gr[st.wv[w, W_GROUP], G_SIZE] > 1:
        barrier(st, w, ready)


@njit
def barrier(st, w, ready):
    g = st.wv[w, W_GROUP]
    st.wv[w, W_REASON] = BARRIER
    st.wv[w, W_READY] = INF
    st.ga[g, st.gr[g, G_NARR]] = w
    st.gr[g, G_NARR] += 1
    if st.gr[g, G_NARR] >= st.gr[g, G_LIVE]:
        release_barrier(st, g, ready)


@njit
def release_barrier(st, g, t):
    release = t + st.P[P_BARRIER_CYCLES]
    period = st.P[P_PERIOD]
    for i in range(st.gr[g, G_NARR]):
        v = st.ga[g, i]
        ready = max(release, st.wv[v, W_ACCT])
        ready += (st.wv[v, W_SIDX] - ready) % period
        st.wv[v, W_READY] = ready
        schedule(st, st.wv[v, W_SIMD], ready)
    st.gr[g, G_NARR] = 0
