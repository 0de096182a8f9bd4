"""Wave bookkeeping (compiled): charging a wave's cycles to a stall reason, blocking it until a cycle, its ALU
dependency check, the instruction fetch after an issue, the ALU result bookkeeping, stepping to the next
instruction, and its s_waitcnt counters (vmcnt in order: a ring; lgkmcnt / expcnt: unordered small lists)."""
from __future__ import annotations

from .costs import BRANCH, VALU
from .jit import njit_inline
from .layout import (C_SALU, ERR_QUEUE, INF, P_BRANCH_REFILL, P_PERIOD, P_VCC_DELAY, QUEUE, S_CU, S_VALU_BUSY,
                     S_VALU_FREE, S_VALU_OWNER, W_ACCT, W_ALU_DONE, W_ALU_PC, W_KIND, W_LINE, W_PC, W_POS, W_READY,
                     W_REASON, W_SIDX, W_VCC_READY, W_VMH, W_VMN, X_ERROR, X_ERROR_WAVE, X_FLOPS)
from .result import FETCH, ISSUED, WAVE_CATEGORIES
from .units import fetch_delay, timeline_add

WC = WAVE_CATEGORIES


@njit_inline
def charge(st, w, t, reason):
    """Charge the wave's cycles [acct, t) to its current reason (and the instruction it waits for); switch."""
    d = t - st.wv[w, W_ACCT]
    if d > 0:
        r = st.wv[w, W_REASON]
        st.inst_cycles[st.wv[w, W_PC] * WC + r] += d
        if r != ISSUED:         # the timeline derives "issued" from residency minus the waits
            timeline_add(st, st.wv[w, W_ACCT], t, r)
        st.wv[w, W_ACCT] = t
    st.wv[w, W_REASON] = reason


@njit_inline
def wait(st, w, t, reason, until):
    """Block the wave from cycle t until `until` (rounded up to its SIMD's next issue opportunity)."""
    charge(st, w, t, reason)
    if until != INF:
        period = st.P[P_PERIOD]
        st.wv[w, W_READY] = until + (st.wv[w, W_SIDX] - until) % period
    else:
        st.wv[w, W_READY] = INF
    return st.wv[w, W_READY]


@njit_inline
def depends(st, pc, alu_pc):
    """Does instruction pc read a register the wave's last ALU instruction (alu_pc) writes?"""
    if alu_pc < 0:
        return False
    for j in range(st.c_uses.shape[1]):
        if st.c_uses[pc, j] & st.c_defs[alu_pc, j]:
            return True
    return False


@njit_inline
def vcc_blocked(st, w, pc, t):
    """The cycle a SALU instruction reading VCC may issue after the wave's last VALU write of VCC (0 if now)."""
    if st.c_vccr[pc] and st.wv[w, W_VCC_READY] > t:
        return st.wv[w, W_VCC_READY]
    return 0


@njit_inline
def alu_blocked(st, w, pc, t):
    """The cycle the instruction at pc may issue as far as ALU results go (0 if now): after the in-flight ALU op
    whose register it reads, else after CLRX's VCC -> SALU delay; both charged as dependency."""
    if st.wv[w, W_ALU_DONE] > t and depends(st, pc, st.wv[w, W_ALU_PC]):
        return st.wv[w, W_ALU_DONE]
    return vcc_blocked(st, w, pc, t)


# where a wave stands at an issue opportunity (the oldest-first arbitration both issue paths share)
DUE, NOT_READY, KIND_TAKEN, VALU_BUSY = 0, 1, 2, 3


@njit_inline
def standing(st, w, t, used, valu_free):
    """Wave w at an issue opportunity at cycle t in which older waves took the instruction kinds `used`:
    NOT_READY (blocked until st.wv[w, W_READY]), KIND_TAKEN, VALU_BUSY (its VALU op waits for the SIMD's VALU,
    free at valu_free) or DUE (it issues if its unit, its counters and its ALU operands allow)."""
    if st.wv[w, W_READY] > t:
        return NOT_READY
    k = st.wv[w, W_KIND]
    if k & used:
        return KIND_TAKEN
    if k == VALU and valu_free > t:
        return VALU_BUSY
    return DUE


@njit_inline
def advance(st, w):
    """Step the wave to its next instruction; after a taken branch the instruction buffer refills first
    (alu.taken_branch_cycles, charged as fetch to the branch)."""
    pos = st.wv[w, W_POS] + 1
    st.wv[w, W_POS] = pos
    if pos < st.w_start[w + 1] - st.w_start[w]:
        prev = st.wv[w, W_PC]
        pc = st.pcs[st.w_start[w] + pos]
        st.wv[w, W_PC] = pc
        st.wv[w, W_KIND] = st.c_kind[pc]
        refill = st.P[P_BRANCH_REFILL]
        if refill and st.c_kind[prev] == BRANCH and pc != prev + 1:
            ready = st.wv[w, W_READY]
            end = ready + refill
            end += (st.wv[w, W_SIDX] - end) % st.P[P_PERIOD]
            st.inst_cycles[prev * WC + FETCH] += end - ready
            timeline_add(st, ready, end, FETCH)
            st.wv[w, W_READY] = end
            st.wv[w, W_ACCT] = end
        return True
    return False


@njit_inline
def fetch(st, w, cu, pc, ready, base):
    """The instruction fetch after an issue: the 64-bit fetch-block penalty and, on a jump to a code line no
    wave of the CU group fetched yet, the instruction-cache miss. Returns the wave's next ready cycle."""
    period = st.P[P_PERIOD]
    penalty = st.c_fetch[pc]
    line = st.c_line[pc]
    if line != st.wv[w, W_LINE]:
        delay = fetch_delay(st, cu, line)   # sequential prefetch hides a miss on the next line
        if line != st.wv[w, W_LINE] + 1 and delay:
            penalty += delay
            timeline_add(st, ready, ready + delay, FETCH)
        st.wv[w, W_LINE] = line
    if penalty:                 # (the timeline shows the frequent 64-bit penalty as issued time)
        end = ready + penalty
        end += (st.wv[w, W_SIDX] - end) % period
        st.inst_cycles[base + FETCH] += end - ready
        ready = end
    return ready


@njit_inline
def alu(st, w, s, pc, t, k):
    """VALU (k == VALU) or SALU result bookkeeping at issue."""
    if k == VALU:
        busy = st.c_busy[pc]
        st.sm[s, S_VALU_FREE] = t + busy
        st.sm[s, S_VALU_OWNER] = w
        st.sm[s, S_VALU_BUSY] += busy
        flops = st.c_flops[pc]
        if flops:
            st.x[X_FLOPS] += flops * st.execs[st.w_start[w] + st.wv[w, W_POS]]
        st.wv[w, W_ALU_DONE] = t + busy
        if st.c_vccw[pc]:       # CLRX: a SALU reading this VCC issues vcc_salu_delay_cycles later at the earliest
            st.wv[w, W_VCC_READY] = t + st.P[P_VCC_DELAY]
    else:
        st.cu[st.sm[s, S_CU], C_SALU] += 1
        st.wv[w, W_ALU_DONE] = t + st.P[P_PERIOD]
    st.wv[w, W_ALU_PC] = pc if st.c_hasdefs[pc] else -1


# --- counters (vmcnt in order: a ring; lgkmcnt / expcnt: unordered small lists) ---

@njit_inline
def vm_prune(st, w, t):
    while st.wv[w, W_VMN] and st.vmq[w, st.wv[w, W_VMH]] <= t:
        st.wv[w, W_VMH] = (st.wv[w, W_VMH] + 1) % QUEUE
        st.wv[w, W_VMN] -= 1


@njit_inline
def vm_at(st, w, i):
    return st.vmq[w, (st.wv[w, W_VMH] + i) % QUEUE]


@njit_inline
def prune(q, w, n, t):
    """Keep the entries > t of q[w, :n] (in order); returns the new count."""
    j = 0
    for i in range(n):
        if q[w, i] > t:
            q[w, j] = q[w, i]
            j += 1
    return j


@njit_inline
def kth(q, w, n, k):
    """The k-th smallest (0-based) of q[w, :n], found in place (n is at most QUEUE, and the loop allocates nothing):
    the entry with fewer than k+1 entries below it and at least k+1 at or below it."""
    for i in range(n):
        v = q[w, i]
        below = 0
        at_or_below = 0
        for j in range(n):
            if q[w, j] < v:
                below += 1
            if q[w, j] <= v:
                at_or_below += 1
        if below <= k < at_or_below:
            return v
    return q[w, 0]


@njit_inline
def push(st, q, w, col, value, t):
    n = st.wv[w, col]
    if n >= QUEUE:
        n = prune(q, w, n, t)     # entries <= t would be dropped before any count is read
        if n >= QUEUE:
            st.x[X_ERROR] = ERR_QUEUE
            st.x[X_ERROR_WAVE] = w
            return
    q[w, n] = value
    st.wv[w, col] = n + 1
