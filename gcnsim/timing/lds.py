"""LDS of one CU: banks x bank_bytes; a wave's access is processed `banks` lanes at a time (a half-wave with 32
banks). Within a group of lanes, the cycles are the largest number of distinct dwords that map to one bank (lanes
reading the same dword are served by one broadcast). A conflict-free ds_read_b32 of a wave64 takes 2 cycles.
The cycles of every LDS access of a trace are computed once, compiled, when its streams are built (streams.py);
the LDS unit itself (busy-until, latency) is units.lds_issue."""
from __future__ import annotations

import numpy as np

from ..emu.trace import MemoryAccess
from ..emu.trace_columns import SPACES, from_mappings
from .jit import njit

_LDS = SPACES.index("lds")
_GROUP_SHIFT = 40                  # a (lane group, dword) pair as one key: group << 40 | dword


@njit
def insert_distinct(buf, n, value):
    """Insert `value` into the ascending distinct buf[:n] in place (nothing if it is there); returns the new
    length. Lanes mostly come in address order, so this is usually an append (used for LDS dwords and for the
    cache lines of a vector access, streams.py)."""
    j = n
    while j > 0 and buf[j - 1] > value:
        j -= 1
    if j > 0 and buf[j - 1] == value:
        return n
    for i in range(n, j, -1):
        buf[i] = buf[i - 1]
    buf[j] = value
    return n + 1


@njit
def _bank_cycles(lane_start, addresses, lanes, bytes_per_lane, is_lds, banks, bank_bytes, scratch, per_bank, out):
    """out[r]: the bank cycles of row r if is_lds[r] (else 0): per group of `banks` lanes the most distinct
    dwords on one bank, summed over the groups (at least 1)."""
    for r in range(lane_start.size - 1):
        out[r] = 0
        if not is_lds[r]:
            continue
        dwords = max(1, -(-bytes_per_lane[r] // bank_bytes))
        n = 0
        for i in range(lane_start[r], lane_start[r + 1]):
            word = np.int64(addresses[i]) // bank_bytes
            for d in range(dwords):
                n = insert_distinct(scratch, n, (np.int64(lanes[i]) // banks << _GROUP_SHIFT) + word + d)
        if n == 0:
            out[r] = 1
            continue
        groups = (scratch[n - 1] >> _GROUP_SHIFT) + 1
        for j in range(groups * banks):
            per_bank[j] = 0
        for j in range(n):
            key = scratch[j]
            per_bank[(key >> _GROUP_SHIFT) * banks + (key & ((1 << _GROUP_SHIFT) - 1)) % banks] += 1
        total = 0
        for g in range(groups):
            most = 0
            for b in range(banks):
                most = max(most, per_bank[g * banks + b])
            total += most
        out[r] = max(1, total)


def bank_cycles_of_rows(columns, banks: int, bank_bytes: int, lds_only: bool = True) -> np.ndarray:
    """The bank cycles of every row of access columns (0 for the rows that are not LDS accesses, unless
    lds_only is False)."""
    rows = columns.rows
    out = np.zeros(rows, np.int64)
    if not rows:
        return out
    is_lds = columns.space == _LDS if lds_only else np.ones(rows, np.bool_)
    widest = int(np.diff(columns.lane_start).max())
    dwords = max(1, -(-int(columns.bytes_per_lane[is_lds].max(initial=1)) // bank_bytes))
    groups = int(columns.lanes.max(initial=0)) // banks + 1
    _bank_cycles(columns.lane_start.astype(np.int64, copy=False), columns.addresses, columns.lanes,
                 columns.bytes_per_lane.astype(np.int64, copy=False), is_lds, banks, bank_bytes,
                 np.zeros(widest * dwords + 1, np.int64), np.zeros(groups * banks, np.int64), out)
    return out


def bank_cycles(access: MemoryAccess, banks: int, bank_bytes: int) -> int:
    """Cycles the LDS needs for one access, from its real per-lane byte offsets."""
    return int(bank_cycles_of_rows(from_mappings([{0: access}]), banks, bank_bytes, lds_only=False)[0])
