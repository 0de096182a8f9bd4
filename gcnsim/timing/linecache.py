"""Fully associative LRU caches of 64-byte lines as arrays (compiled): every cache of the memory system (the vector
L1 of each CU, the L2 slices, the scalar and instruction caches) is one `cache id` in one LineCaches record. A cache
is a doubly linked recency list of `cap` nodes (empty nodes first, then least to most recently used) and an
open-addressing table (linear probing, backward-shift deletion) from line address to node. A line is keyed by its
real address // line_bytes; a wave's lanes are coalesced into lines when its stream is built (streams.py).

A set-associative cache is a different index function over the same node arrays: give each set its own cache id."""
from __future__ import annotations

from collections import namedtuple

import numpy as np

from .jit import njit, njit_inline

LineCaches = namedtuple("LineCaches", "key dirty pool prev next head tail count cap node_base table table_base "
                                      "table_mask hits misses")
_EMPTY = np.int64(-(1 << 62))


def new_caches(capacities) -> LineCaches:
    """One LRU per entry of `capacities` (lines, at least 1 each), ids in that order, all empty."""
    caps = np.array([max(1, int(c)) for c in capacities], dtype=np.int64)
    base = np.concatenate(([0], np.cumsum(caps)[:-1])).astype(np.int64)
    sizes = np.array([1 << int(2 * c - 1).bit_length() for c in caps], dtype=np.int64)
    tbase = np.concatenate(([0], np.cumsum(sizes)[:-1])).astype(np.int64)
    total = int(caps.sum())
    c = LineCaches(key=np.full(total, _EMPTY, np.int64), dirty=np.zeros(total, np.int8),
                   pool=np.zeros(total, np.int8), prev=np.zeros(total, np.int64), next=np.zeros(total, np.int64),
                   head=base.copy(), tail=np.zeros(len(caps), np.int64), count=np.zeros(len(caps), np.int64),
                   cap=caps, node_base=base, table=np.full(int(sizes.sum()), -1, np.int64), table_base=tbase,
                   table_mask=sizes - 1, hits=np.zeros(len(caps), np.int64), misses=np.zeros(len(caps), np.int64))
    for k in range(len(caps)):
        clear(c, k)
    return c


@njit_inline
def _hash(line, mask):
    h = line * -7046029254386353131
    return (h ^ (h >> 29)) & mask


@njit_inline
def _find(c, k, line):
    """(table slot, node) of `line` in cache k; node -1 (and the free slot) when absent."""
    base, mask = c.table_base[k], c.table_mask[k]
    h = _hash(line, mask)
    while True:
        n = c.table[base + h]
        if n < 0 or c.key[n] == line:
            return base + h, n
        h = (h + 1) & mask


@njit_inline
def _table_delete(c, k, slot):
    base, mask = c.table_base[k], c.table_mask[k]
    j = slot - base
    c.table[slot] = -1
    h = (j + 1) & mask
    while c.table[base + h] >= 0:
        n = c.table[base + h]
        ideal = _hash(c.key[n], mask)
        if ((h - ideal) & mask) >= ((h - j) & mask):
            c.table[base + j] = n
            c.table[base + h] = -1
            j = h
        h = (h + 1) & mask


@njit_inline
def _unlink(c, k, n):
    p, q = c.prev[n], c.next[n]
    if p >= 0:
        c.next[p] = q
    else:
        c.head[k] = q
    if q >= 0:
        c.prev[q] = p
    else:
        c.tail[k] = p


@njit_inline
def _push(c, k, n, to_tail):
    """Link node n at the tail (most recently used) or at the head (evicted next) of cache k's recency list."""
    inward, outward = (c.prev, c.next) if to_tail else (c.next, c.prev)
    end, other_end = (c.tail, c.head) if to_tail else (c.head, c.tail)
    e = end[k]
    inward[n] = e
    outward[n] = -1
    if e >= 0:
        outward[e] = n
    else:
        other_end[k] = n
    end[k] = n


@njit_inline
def access(c, k, line, write):
    """Touch `line` in cache k: (hit, node, evicted dirty line?, that line, its pool). A write marks it dirty."""
    slot, n = _find(c, k, line)
    if n >= 0:
        c.hits[k] += 1
        if write:
            c.dirty[n] = 1
        _unlink(c, k, n)
        _push(c, k, n, True)
        return True, n, False, _EMPTY, 0
    c.misses[k] += 1
    n = c.head[k]
    evicted, victim, victim_pool = False, _EMPTY, 0
    if c.count[k] >= c.cap[k]:
        victim = c.key[n]
        evicted = c.dirty[n] != 0
        victim_pool = c.pool[n]
        vslot, _ = _find(c, k, victim)
        _table_delete(c, k, vslot)
        slot, _ = _find(c, k, line)
    else:
        c.count[k] += 1
    _unlink(c, k, n)
    c.key[n] = line
    c.dirty[n] = 1 if write else 0
    c.pool[n] = 0
    c.table[slot] = n
    _push(c, k, n, True)
    return False, n, evicted, victim, victim_pool


@njit_inline
def invalidate(c, k, line):
    slot, n = _find(c, k, line)
    if n >= 0:
        _table_delete(c, k, slot)
        c.key[n] = _EMPTY
        c.dirty[n] = 0
        c.count[k] -= 1
        _unlink(c, k, n)
        _push(c, k, n, False)


@njit
def clear(c, k):
    """Drop every line of cache k (the statistics stay)."""
    first = c.node_base[k]
    cap = c.cap[k]
    for i in range(cap):
        n = first + i
        c.key[n] = _EMPTY
        c.dirty[n] = 0
        c.prev[n] = n - 1 if i > 0 else -1
        c.next[n] = n + 1 if i < cap - 1 else -1
    c.head[k] = first
    c.tail[k] = first + cap - 1
    c.count[k] = 0
    tb = c.table_base[k]
    for i in range(c.table_mask[k] + 1):
        c.table[tb + i] = -1
