"""Batched opportunities: while every due wave of a SIMD wants the VALU, the SALU or a branch, its opportunities
are run here back to back with the same arbitration as core.opportunity (wave.standing: oldest first, one per
kind, VALU busy; then ALU dependencies) without going through the event heap; no other SIMD can observe them.
The cycles a wave waited are charged as the general path would have (charge_ready_wait), then the instruction goes
through the one issue path (issue.issue)."""
from __future__ import annotations

from .costs import VALU
from .jit import njit, njit_inline
from .layout import (INF, P_PERIOD, S_CU, S_INDEX, S_NW, S_VALU_FREE, W_ACCT, W_ALU_DONE, W_KIND, W_PC,
                     W_READY, W_REASON, X_ERROR)
from .result import CONFLICT, DEPENDENCY, ISSUED
from .issue import issue
from .wave import KIND_TAKEN, NOT_READY, VALU_BUSY, alu_blocked, charge, standing, wait


@njit_inline
def charge_ready_wait(st, w, tau, k):
    """Before a batched issue at tau: charge the wave's wait as the general path would have, i.e. a VALU wave's
    wait for its own multi-cycle op as issued, a wait that ended at its ready cycle to its reason, the rest as
    issue conflict."""
    acct = st.wv[w, W_ACCT]
    if acct >= tau:
        return
    if k == VALU and st.wv[w, W_REASON] == CONFLICT and st.wv[w, W_ALU_DONE] > acct:
        st.wv[w, W_REASON] = ISSUED
        charge(st, w, min(st.wv[w, W_ALU_DONE], tau), CONFLICT)
    elif st.wv[w, W_REASON] != CONFLICT and st.wv[w, W_READY] > acct:
        charge(st, w, min(st.wv[w, W_READY], tau), CONFLICT)
    charge(st, w, tau, ISSUED)


@njit_inline
def _scan(st, s, tau):
    """(cut, others) before a batch: the first cycle a wave whose next instruction is not batchable is due
    (tau itself if one is due now), and how many batchable waves want the SALU or a branch."""
    cut = INF
    others = 0
    for i in range(st.sm[s, S_NW]):
        w = st.sw[s, i]
        if not st.c_runnable[st.wv[w, W_PC]]:
            if st.wv[w, W_READY] <= tau:
                return tau, others
            if st.wv[w, W_READY] < cut:
                cut = st.wv[w, W_READY]
        elif st.wv[w, W_KIND] != VALU:
            others += 1
    return cut, others


@njit
def valu_run(st, s, tau):
    """Run SIMD s's opportunities from tau while only VALU / SALU / branch work is due. Returns the cycle the
    general path must resume (a wave whose next instruction is another kind is due) or the SIMD's next wake-up."""
    period = st.P[P_PERIOD]
    index = st.sm[s, S_INDEX]
    cu = st.sm[s, S_CU]
    cut, others = _scan(st, s, tau)
    if cut == tau:
        return tau
    while tau < cut:
        if not others and st.sm[s, S_VALU_FREE] > tau:     # only VALU work and the VALU is busy: skip ahead
            tau = st.sm[s, S_VALU_FREE]
            tau += (index - tau) % period
            continue
        used = 0
        soonest = INF
        valu_free = st.sm[s, S_VALU_FREE]
        for i in range(st.sm[s, S_NW]):
            w = st.sw[s, i]
            state = standing(st, w, tau, used, valu_free)
            if state == NOT_READY:
                soonest = min(soonest, st.wv[w, W_READY])
                continue
            if state == KIND_TAKEN:
                continue
            if state == VALU_BUSY:
                soonest = min(soonest, valu_free)
                continue
            k = st.wv[w, W_KIND]
            until = alu_blocked(st, w, st.wv[w, W_PC], tau) if k != VALU else 0
            if until:
                r = wait(st, w, tau, DEPENDENCY, until)
                if r < soonest:
                    soonest = r
                continue
            used |= k
            charge_ready_wait(st, w, tau, k)
            issue(st, w, s, cu, st.wv[w, W_PC], st.c_op[st.wv[w, W_PC]], tau)
            if st.x[X_ERROR]:
                return INF
            valu_free = st.sm[s, S_VALU_FREE]
            if k != VALU:
                others -= 1
            if not st.c_runnable[st.wv[w, W_PC]]:
                if st.wv[w, W_READY] < cut:
                    cut = st.wv[w, W_READY]
            elif st.wv[w, W_KIND] != VALU:
                others += 1
            if not others and k == VALU:
                break           # every other wave wants the VALU this wave just took
        if used:
            tau += period
        else:
            if soonest >= cut:
                return cut
            tau = soonest + (index - soonest) % period
    return cut
