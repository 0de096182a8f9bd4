"""Atomic read-modify-write on a dword array with per-lane addresses. Lanes are applied in order (wave by wave,
lane by lane): every lane sees the value left by the lanes before it, as the hardware serialises conflicts."""
from __future__ import annotations

import numpy as np

U32, U64, I32, I64 = np.uint32, np.uint64, np.int32, np.int64


def _signed(x):
    return x.view(I32)


ATOMIC_OPS = {
    "add": lambda old, src, cmp: old + src,
    "sub": lambda old, src, cmp: old - src,
    "rsub": lambda old, src, cmp: src - old,
    "swap": lambda old, src, cmp: src,
    "wrxchg": lambda old, src, cmp: src,
    "and": lambda old, src, cmp: old & src,
    "or": lambda old, src, cmp: old | src,
    "xor": lambda old, src, cmp: old ^ src,
    "umin": lambda old, src, cmp: np.minimum(old, src),
    "umax": lambda old, src, cmp: np.maximum(old, src),
    "min_u32": lambda old, src, cmp: np.minimum(old, src),
    "max_u32": lambda old, src, cmp: np.maximum(old, src),
    "smin": lambda old, src, cmp: np.minimum(_signed(old), _signed(src)).view(U32),
    "smax": lambda old, src, cmp: np.maximum(_signed(old), _signed(src)).view(U32),
    "min_i32": lambda old, src, cmp: np.minimum(_signed(old), _signed(src)).view(U32),
    "max_i32": lambda old, src, cmp: np.maximum(_signed(old), _signed(src)).view(U32),
    "inc": lambda old, src, cmp: np.where(old >= src, U32(0), old + U32(1)),
    "dec": lambda old, src, cmp: np.where((old == 0) | (old > src), src, old - U32(1)),
    "cmpswap": lambda old, src, cmp: np.where(old == cmp, src, old),
    "add_f32": lambda old, src, cmp: (old.view(np.float32) + src.view(np.float32)).view(U32),
}


def apply(words: np.ndarray, dword_index: np.ndarray, src: np.ndarray, cmp: np.ndarray | None,
          op: str) -> np.ndarray:
    """Apply `op` at words[dword_index] (in lane order); returns each lane's pre-op value."""
    fn = ATOMIC_OPS[op]
    src = np.asarray(src, dtype=U32)
    cmp = np.asarray(cmp, dtype=U32) if cmp is not None else np.zeros_like(src)
    old = np.empty_like(src)
    if op in ("add", "sub"):
        return _apply_sum(words, dword_index, src, op)
    pending = np.arange(dword_index.size)
    while pending.size:
        _, first = np.unique(dword_index[pending], return_index=True)
        lanes = pending[np.sort(first)]
        where = dword_index[lanes]
        current = words[where].copy()
        old[lanes] = current
        words[where] = fn(current, src[lanes], cmp[lanes]).astype(U32)
        keep = np.ones(pending.size, dtype=bool)
        keep[np.sort(first)] = False
        pending = pending[keep]
    return old


def _apply_sum(words, dword_index, src, op):
    """Add/sub with conflicts in closed form: each lane's old value is the base plus the earlier lanes' terms."""
    terms = src.astype(I64) if op == "add" else -src.astype(I64)
    order = np.argsort(dword_index, kind="stable")
    sorted_index = dword_index[order]
    sorted_terms = terms[order]
    starts = np.r_[True, sorted_index[1:] != sorted_index[:-1]]
    group = np.cumsum(starts) - 1
    running = np.cumsum(sorted_terms)
    group_start_total = (running - sorted_terms)[starts]
    exclusive = running - sorted_terms - group_start_total[group]
    base = words[sorted_index].astype(I64)
    old_sorted = (base + exclusive) & 0xFFFFFFFF
    old = np.empty_like(src)
    old[order] = old_sorted.astype(U32)
    unique_index = sorted_index[starts]
    totals = np.add.reduceat(sorted_terms, np.flatnonzero(starts))
    words[unique_index] = ((words[unique_index].astype(I64) + totals) & 0xFFFFFFFF).astype(U32)
    return old
