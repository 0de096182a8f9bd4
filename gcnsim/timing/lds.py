"""LDS of one CU: banks x bank_bytes; a wave's access is processed `banks` lanes at a time (a half-wave with 32
banks). Within a group of lanes, the cycles are the largest number of distinct dwords that map to one bank (lanes
reading the same dword are served by one broadcast). A conflict-free ds_read_b32 of a wave64 takes 2 cycles."""
from __future__ import annotations

import numpy as np

from ..emu.trace import MemoryAccess


def bank_cycles(access: MemoryAccess, banks: int, bank_bytes: int) -> int:
    """Cycles the LDS needs for this access, from its real per-lane byte offsets: per group of `banks` lanes the
    most distinct dwords on one bank, summed over the groups."""
    addresses = np.asarray(access.addresses, dtype=np.int64)
    if addresses.size == 0:
        return 1
    group = np.asarray(access.lanes, dtype=np.int64) // banks
    dwords_per_lane = max(1, -(-access.bytes_per_lane // bank_bytes))
    words = addresses // bank_bytes
    if dwords_per_lane > 1:
        words = (words[:, None] + np.arange(dwords_per_lane)[None, :]).ravel()
        group = np.repeat(group, dwords_per_lane)
    # distinct (group, dword) pairs, then how many fall on each (group, bank)
    pairs = np.unique(group * (1 << 40) + words)
    per_bank = np.bincount((pairs >> 40) * banks + (pairs & ((1 << 40) - 1)) % banks)
    per_group = per_bank.reshape(-1, banks).max(axis=1) if per_bank.size % banks == 0 else \
        np.pad(per_bank, (0, -per_bank.size % banks)).reshape(-1, banks).max(axis=1)
    return max(1, int(per_group.sum()))


class LocalDataShare:
    __slots__ = ("free_at", "busy_cycles", "banks", "bank_bytes", "latency", "conflict_cycles", "instructions",
                 "_memo")

    def __init__(self, spec):
        self.free_at = 0
        self.busy_cycles = 0
        self.banks = spec.lds_banks
        self.bank_bytes = spec.lds_bank_bytes
        self.latency = spec.lds_latency_cycles
        self.conflict_cycles = 0   # cycles beyond the conflict-free minimum
        self.instructions = 0
        self._memo: dict[int, tuple[int, int]] = {}

    def cycles_for(self, access: MemoryAccess | None, lanes: int) -> tuple[int, int]:
        """(cycles, conflict-free cycles) of one access; memoised per access record."""
        ideal = max(1, -(-lanes // self.banks))
        if access is None:
            return ideal, ideal
        key = id(access)
        found = self._memo.get(key)
        if found is None:
            dwords = max(1, -(-access.bytes_per_lane // self.bank_bytes))
            found = (bank_cycles(access, self.banks, self.bank_bytes), max(1, -(-lanes * dwords // self.banks)))
            self._memo[key] = found
        return found

    def issue(self, t: int, access: MemoryAccess | None, lanes: int) -> int:
        """Issue at t (unit free); return when the data is back (lgkmcnt decrements)."""
        cycles, ideal = self.cycles_for(access, lanes)
        self.free_at = t + cycles
        self.busy_cycles += cycles
        self.conflict_cycles += cycles - min(cycles, ideal)
        self.instructions += 1
        return t + cycles + self.latency
