"""The compiled cycle loop: the per-SIMD issue opportunity and what issuing each kind of instruction does, over the
state arrays of engine.CoreState (`st`; columns in layout.py). GCN is an in-order machine: a wave issues its
instructions in program order, one per issue opportunity.

One SIMD of a CU gets an issue opportunity per cycle, round-robin, so SIMD s issues on cycles t with
t % issue_period == s. In an opportunity the resident waves are scanned oldest first; each may issue its next
instruction (in order, at most one per opportunity) if no older wave took that instruction kind in this
opportunity, its unit is free, its s_waitcnt is satisfied and no in-flight ALU result it reads is pending.
The hardware does not interlock on memory results: the compiler's s_waitcnt does, so a memory result is modelled
only through the counters (vmcnt in order, lgkmcnt/expcnt by count, SMEM possibly out of order).

Event-driven: each SIMD has at most one pending wake-up (its next issue opportunity at which some wave may
issue), kept in a binary heap keyed by (cycle, SIMD); cycles in which nothing can happen are skipped. Every
wave-cycle is charged to exactly one category (result.STALL_CATEGORIES) and to the instruction it was spent on."""
from __future__ import annotations

from .batch import valu_run
from .costs import BRANCH, EXPORT, LDS, OP_ENDPGM, OP_SMEM, OP_WAITCNT, SCALAR, VALU, VMEM
from .issue import issue, release_barrier
from .jit import njit, njit_inline
from .layout import (C_EXPORT_FREE, C_LDS_FREE, EV_WAVE_END, G_LIVE, G_NARR, INF, P_LGKMCNT_MAX, P_LOG, P_MARGIN,
                     P_PERIOD, P_VMCNT_MAX, P_WPG, RUN_BUDGET, RUN_DONE, RUN_ERROR, RUN_EVENTS_FULL, RUN_HEAP_FULL, S_CU,
                     S_INDEX, S_NW, S_SCHED, S_VALU_FREE, S_VALU_OWNER, V_FREE, W_END, W_EXN,
                     W_GROUP, W_KIND, W_LGN, W_PC, W_PLACED, W_READY, W_REASON, W_STATE, W_UID, W_VMN, WAVE_DONE,
                     X_END, X_ERROR, X_EV_LEN, X_HEAP_LEN, X_WAVES_DONE)
from .placement import dispatcher_release, place_groups, release_wave
from .result import CONFLICT, DEPENDENCY, EXPCNT, ISSUED, LGKMCNT, VMCNT, WAVE_CATEGORIES
from .schedule import heap_pop, heap_push, log_event
from .units import timeline_add
from .wave import KIND_TAKEN, NOT_READY, VALU_BUSY, alu_blocked, charge, kth, prune, standing, vm_at, vm_prune, wait

WC = WAVE_CATEGORIES


# --- counters (vmcnt in order: a ring; lgkmcnt / expcnt: unordered small lists) ---

@njit_inline
def _blocked(st, w, cu, pc, k, op, t):
    """0 if a non-VALU wave may issue now, else the cycle to look again (having charged the reason)."""
    if k == VMEM:
        free = st.vm[cu, V_FREE]
        if free > t:
            charge(st, w, t, CONFLICT)
            return free
        vm_prune(st, w, t)
        if st.wv[w, W_VMN] >= st.P[P_VMCNT_MAX]:
            return wait(st, w, t, VMCNT, vm_at(st, w, 0))
        return 0
    if k == LDS or op == OP_SMEM:
        if k == LDS and st.cu[cu, C_LDS_FREE] > t:
            charge(st, w, t, CONFLICT)
            return st.cu[cu, C_LDS_FREE]
        n = prune(st.lgq, w, st.wv[w, W_LGN], t)
        st.wv[w, W_LGN] = n
        if n >= st.P[P_LGKMCNT_MAX]:
            return wait(st, w, t, LGKMCNT, kth(st.lgq, w, n, 0))
        return 0
    if k == EXPORT and st.cu[cu, C_EXPORT_FREE] > t:
        charge(st, w, t, CONFLICT)
        return st.cu[cu, C_EXPORT_FREE]
    if op == OP_WAITCNT:
        return _waitcnt(st, w, pc, t)
    return 0


@njit_inline
def _waitcnt(st, w, pc, t):
    vm_prune(st, w, t)
    n, limit = st.wv[w, W_VMN], st.c_vmcnt[pc]
    if n > limit:
        return wait(st, w, t, VMCNT, vm_at(st, w, n - limit - 1))
    n, limit = prune(st.lgq, w, st.wv[w, W_LGN], t), st.c_lgkmcnt[pc]
    st.wv[w, W_LGN] = n
    if n > limit:
        return wait(st, w, t, LGKMCNT, kth(st.lgq, w, n, n - limit - 1))
    n, limit = prune(st.exq, w, st.wv[w, W_EXN], t), st.c_expcnt[pc]
    st.wv[w, W_EXN] = n
    if n > limit:
        return wait(st, w, t, EXPCNT, kth(st.exq, w, n, n - limit - 1))
    return 0


@njit
def _wave_done(st, w):
    g = st.wv[w, W_GROUP]
    st.gr[g, G_LIVE] -= 1
    end = st.wv[w, W_END]
    if end > st.x[X_END]:
        st.x[X_END] = end
    timeline_add(st, st.wv[w, W_PLACED], end, WC)     # the residency row
    st.x[X_WAVES_DONE] += 1
    st.wv[w, W_STATE] = WAVE_DONE
    if st.P[P_LOG]:
        log_event(st, EV_WAVE_END, end, st.wv[w, W_UID], 0, 0, 0)
    if st.gr[g, G_NARR] and st.gr[g, G_NARR] >= st.gr[g, G_LIVE]:
        release_barrier(st, g, end)
    release_wave(st, g, w - st.g_first[g])
    if st.gr[g, G_LIVE] == 0:
        for j in range(st.g_first[g + 1] - st.g_first[g], st.P[P_WPG]):   # slots of waves the trace lacks
            release_wave(st, g, j)
        dispatcher_release(st, g)
    place_groups(st, end)


@njit_inline
def _remove(st, s, w):
    n = st.sm[s, S_NW]
    j = 0
    for i in range(n):
        v = st.sw[s, i]
        if v != w:
            st.sw[s, j] = v
            j += 1
    st.sm[s, S_NW] = j


@njit_inline
def _finish(st, s, nfin):
    """The waves of SIMD s that issued s_endpgm in this opportunity (st.scratch[:nfin]) leave it."""
    for j in range(nfin):
        w = st.scratch[j]
        _remove(st, s, w)
        _wave_done(st, w)


@njit_inline
def opportunity(st, s, t):
    """One issue opportunity of SIMD s at cycle t; returns the next cycle it has something to try."""
    cu = st.sm[s, S_CU]
    valu_free = st.sm[s, S_VALU_FREE]
    used = 0
    nxt = INF
    retry = False           # some ready wave lost its slot: try again next opportunity
    nfin = 0
    for i in range(st.sm[s, S_NW]):
        w = st.sw[s, i]
        state = standing(st, w, t, used, valu_free)
        if state == NOT_READY:
            nxt = min(nxt, st.wv[w, W_READY])
            continue
        if state == KIND_TAKEN:
            if st.wv[w, W_REASON] != CONFLICT:
                charge(st, w, t, CONFLICT)
            retry = True
            continue
        if state == VALU_BUSY:
            reason = ISSUED if st.sm[s, S_VALU_OWNER] == w else CONFLICT
            if st.wv[w, W_REASON] != reason:
                charge(st, w, t, reason)
            nxt = min(nxt, valu_free)
            continue
        k, pc = st.wv[w, W_KIND], st.wv[w, W_PC]
        op = 0 if k == VALU else st.c_op[pc]
        blocked = 0 if k == VALU else _blocked(st, w, cu, pc, k, op, t)
        if blocked:
            nxt = min(nxt, blocked)
            continue
        until = alu_blocked(st, w, pc, t)
        if until:
            nxt = min(nxt, wait(st, w, t, DEPENDENCY, until))
            continue
        used |= k
        issue(st, w, s, cu, pc, op, t)
        valu_free = st.sm[s, S_VALU_FREE]
        if op == OP_ENDPGM:
            st.scratch[nfin] = w
            nfin += 1
        else:
            nxt = min(nxt, st.wv[w, W_READY])
    if nfin:
        _finish(st, s, nfin)
    elif used and not used & ~(VALU | SCALAR | BRANCH) and not st.P[P_LOG]:
        return valu_run(st, s, t + st.P[P_PERIOD])
    if retry or nxt <= t:
        return t + st.P[P_PERIOD]
    return nxt


@njit
def run(st, budget):
    """Pop SIMD wake-ups until the heap is empty (RUN_DONE), `budget` opportunities ran (RUN_BUDGET), the heap or
    the event log needs room (the caller grows it and calls again) or a wave failed (RUN_ERROR)."""
    period = st.P[P_PERIOD]
    margin = st.P[P_MARGIN]
    done = 0
    while st.x[X_HEAP_LEN] > 0:
        if done >= budget:
            return RUN_BUDGET
        if st.x[X_HEAP_LEN] > st.heap.size - margin:
            return RUN_HEAP_FULL
        if st.P[P_LOG] and st.x[X_EV_LEN] > st.ev.shape[0] - margin:
            return RUN_EVENTS_FULL
        t, s = heap_pop(st)
        if t != st.sm[s, S_SCHED]:
            continue
        st.sm[s, S_SCHED] = INF
        nxt = opportunity(st, s, t)
        if st.x[X_ERROR]:
            return RUN_ERROR
        done += 1
        if nxt != INF:
            nxt += (st.sm[s, S_INDEX] - nxt) % period
            if nxt < st.sm[s, S_SCHED]:
                st.sm[s, S_SCHED] = nxt
                heap_push(st, nxt, s)
    return RUN_DONE
