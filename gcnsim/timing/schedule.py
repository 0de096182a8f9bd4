"""The event heap of SIMD wake-ups (a binary heap of cycle x 4096 + SIMD in an int64 array: pops in (cycle, SIMD)
order, the order Python's heapq gave (cycle, uid) tuples) and the listener event log."""
from __future__ import annotations

from .jit import njit_inline
from .layout import P_PERIOD, S_INDEX, S_SCHED, X_EV_LEN, X_HEAP_LEN

_SIMD_BITS = 12


@njit_inline
def heap_push(st, t, s):
    h = st.heap
    i = st.x[X_HEAP_LEN]
    st.x[X_HEAP_LEN] = i + 1
    key = (t << _SIMD_BITS) | s
    while i > 0:
        parent = (i - 1) >> 1
        if h[parent] <= key:
            break
        h[i] = h[parent]
        i = parent
    h[i] = key


@njit_inline
def heap_pop(st):
    """(cycle, SIMD) of the smallest entry, removed."""
    h = st.heap
    top = h[0]
    n = st.x[X_HEAP_LEN] - 1
    st.x[X_HEAP_LEN] = n
    if n > 0:
        last = h[n]
        i = 0
        while True:
            c = 2 * i + 1
            if c >= n:
                break
            if c + 1 < n and h[c + 1] < h[c]:
                c += 1
            if h[c] >= last:
                break
            h[i] = h[c]
            i = c
        h[i] = last
    return top >> _SIMD_BITS, top & ((1 << _SIMD_BITS) - 1)


@njit_inline
def schedule(st, s, t):
    """Wake SIMD s at its first issue opportunity at or after t, unless it is already due earlier."""
    t += (st.sm[s, S_INDEX] - t) % st.P[P_PERIOD]
    if t < st.sm[s, S_SCHED]:
        st.sm[s, S_SCHED] = t
        heap_push(st, t, s)


@njit_inline
def log_event(st, kind, cycle, uid, pc, cu, simd):
    i = st.x[X_EV_LEN]
    st.ev[i, 0] = kind
    st.ev[i, 1] = cycle
    st.ev[i, 2] = uid
    st.ev[i, 3] = pc
    st.ev[i, 4] = cu
    st.ev[i, 5] = simd
    st.x[X_EV_LEN] = i + 1
