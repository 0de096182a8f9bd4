"""The L2: one slice per memory channel, lines interleaved across slices, each slice an LRU with its own bandwidth
queue. Write-back: stores allocate dirty lines; a dirty line evicted (or flushed) costs a write to its pool."""
from __future__ import annotations

from .caches import LineCache
from .dram import MemoryPool


class L2Slice:
    __slots__ = ("cache", "free_at", "pool_of")

    def __init__(self, capacity_lines: int):
        self.cache = LineCache(capacity_lines)
        self.free_at = 0.0
        self.pool_of: dict[int, MemoryPool] = {}   # dirty line -> the pool it must be written back to


class L2:
    def __init__(self, spec, pools: dict[str, MemoryPool]):
        self.line_bytes = spec.line_bytes
        self.latency_cycles = spec.l2_latency_cycles
        self.cycles_per_line = spec.line_bytes / spec.l2_bytes_per_clock_per_slice
        lines = spec.l2_bytes // spec.line_bytes
        self.slices = [L2Slice(lines // spec.l2_slices) for _ in range(spec.l2_slices)]
        self.pools = pools
        self.read_bytes = 0
        self.write_bytes = 0

    def _slot(self, line: int, t: float) -> tuple[L2Slice, float]:
        sl = self.slices[line % len(self.slices)]
        start = t if t > sl.free_at else sl.free_at
        sl.free_at = start + self.cycles_per_line
        return sl, start

    def _evict(self, sl: L2Slice, victim: int | None, t: float) -> None:
        if victim is not None:
            sl.pool_of.pop(victim, self.pools["main"]).write(t, self.line_bytes)

    def read(self, line: int, t: float, pool: MemoryPool) -> float:
        """Time the line is back at the requesting L1. (Slot, lookup, eviction and the pool transfer inlined:
        this runs once per L1 miss.)"""
        self.read_bytes += self.line_bytes
        sl = self.slices[line % len(self.slices)]
        start = t if t > sl.free_at else sl.free_at
        sl.free_at = start + self.cycles_per_line
        hit, victim = sl.cache.access(line)
        if victim is not None:
            sl.pool_of.pop(victim, self.pools["main"]).write(start, self.line_bytes)
        if hit:
            return start + self.latency_cycles
        pool.read_bytes += self.line_bytes
        begin = start if start > pool.free_at else pool.free_at
        duration = self.line_bytes / pool.bytes_per_clock
        pool.free_at = begin + duration
        pool.busy_cycles += duration
        return pool.free_at + pool.latency_cycles + self.latency_cycles

    def write(self, line: int, t: float, pool: MemoryPool) -> float:
        """A store (or atomic) at the L2; returns its acknowledgement time (when vmcnt counts it done)."""
        self.write_bytes += self.line_bytes
        sl, start = self._slot(line, t)
        _, victim = sl.cache.access(line, write=True)
        sl.pool_of[line] = pool
        self._evict(sl, victim, start)
        return start + self.latency_cycles

    def flush(self, t: float) -> float:
        """Write back every dirty line (what a cache flush between dispatches implies); returns when it is done."""
        done = t
        for sl in self.slices:
            for line in sl.cache.dirty_lines():
                done = max(done, sl.pool_of.pop(line, self.pools["main"]).write(t, self.line_bytes))
            sl.cache.clean()
        return done

    @property
    def hits(self) -> int:
        return sum(sl.cache.hits for sl in self.slices)

    @property
    def misses(self) -> int:
        return sum(sl.cache.misses for sl in self.slices)
