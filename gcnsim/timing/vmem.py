"""Vector memory of one CU: the texture address unit (TA: address_lanes_per_clock lanes per clock), the data path
(TD: data_bytes_per_clock back to the SIMDs), and the 16 KiB vector L1 (write-through, LRU on real addresses).
A wave's lanes are coalesced into the 64-byte lines they touch; each line is one L1 lookup, and each L1 miss is one
L2 request. The unit is busy for max(TA, TD, L1 line) cycles per instruction: that is the CU's VMEM issue rate."""
from __future__ import annotations

import math

import numpy as np

from ..emu.trace import MemoryAccess
from .caches import LineCache
from .dram import MemoryPool
from .l2 import L2


def coalesce(access: MemoryAccess, line_bytes: int) -> list[int]:
    """The distinct lines (address // line_bytes) the active lanes touch, in ascending order. (A set over the
    lanes' first and last byte: cheaper than numpy's unique for 64 lanes.)"""
    addresses = access.addresses
    if addresses.size == 0:
        return []
    shift = line_bytes.bit_length() - 1
    if addresses.dtype != np.uint64:
        addresses = addresses.astype(np.uint64)
    lines = set((addresses >> np.uint64(shift)).tolist())
    span = max(1, access.bytes_per_lane) - 1
    if span:
        lines.update(((addresses + np.uint64(span)) >> np.uint64(shift)).tolist())
    return sorted(lines)


class VectorMemory:
    __slots__ = ("l1", "l2", "free_at", "busy_cycles", "line_bytes", "l1_latency", "ta_lanes", "td_bytes",
                 "l1_cycles_per_line", "requested_bytes", "l1_bytes", "instructions")

    def __init__(self, spec, l2: L2):
        self.l1 = LineCache(spec.l1_bytes // spec.line_bytes)
        self.l2 = l2
        self.free_at = 0
        self.busy_cycles = 0
        self.line_bytes = spec.line_bytes
        self.l1_latency = spec.l1_latency_cycles
        self.ta_lanes = spec.address_lanes_per_clock
        self.td_bytes = spec.data_bytes_per_clock
        self.l1_cycles_per_line = spec.line_bytes / spec.l1_bytes_per_clock
        self.requested_bytes = 0   # bytes the lanes asked for
        self.l1_bytes = 0          # bytes through the L1 (lines x line size)
        self.instructions = 0

    def busy(self, lanes: int, bytes_per_lane: int, nlines: int) -> int:
        ta = math.ceil(lanes / self.ta_lanes)
        td = math.ceil(lanes * bytes_per_lane / self.td_bytes)
        l1 = math.ceil(nlines * self.l1_cycles_per_line)
        return max(1, ta, td, l1)

    def issue(self, t: int, lines: list[int], lanes: int, bytes_per_lane: int, store: bool,
              pool: MemoryPool) -> int:
        """Issue one wave's load/store at cycle t (the unit is free); return when its data (or ack) is back."""
        busy = self.busy(lanes, bytes_per_lane, len(lines))
        self.free_at = t + busy
        self.busy_cycles += busy
        self.instructions += 1
        self.requested_bytes += lanes * bytes_per_lane
        self.l1_bytes += len(lines) * self.line_bytes
        done = t + busy + self.l1_latency
        step = self.l1_cycles_per_line
        l1, l2 = self.l1, self.l2
        t_line = t + self.l1_latency
        if store:
            for line in lines:
                l1.invalidate(line)     # write-through, no allocate
                ready = l2.write(line, t_line, pool)
                if ready > done:
                    done = ready
                t_line += step
        else:
            access, read = l1.access, l2.read
            for line in lines:
                if not access(line)[0]:
                    ready = read(line, t_line, pool)
                    if ready > done:
                        done = ready
                t_line += step
        return math.ceil(done)

    def invalidate(self) -> None:
        self.l1.clear()
