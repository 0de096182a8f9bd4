"""The scalar side shared by a group of CUs: the scalar data cache (SMEM loads; a miss goes to the L2) and the
instruction cache (a wave entering a code line no wave of its group fetched yet waits for the L2)."""
from __future__ import annotations

from .caches import LineCache


class ScalarCache:
    __slots__ = ("cache", "hit_cycles", "miss_cycles", "line_bytes")

    def __init__(self, spec):
        self.cache = LineCache(spec.scalar_cache_bytes // spec.line_bytes)
        self.hit_cycles = spec.smem_hit_cycles
        self.miss_cycles = spec.smem_miss_cycles
        self.line_bytes = spec.line_bytes

    def load_latency(self, lines: list[int]) -> int:
        """Latency of one SMEM load touching `lines` (a miss on any line costs the miss latency)."""
        latency = self.hit_cycles
        for line in lines:
            hit, _ = self.cache.access(line)
            if not hit:
                latency = self.miss_cycles
        return latency


class InstructionCache:
    __slots__ = ("cache", "miss_cycles")

    def __init__(self, spec):
        self.cache = LineCache(spec.icache_bytes // spec.line_bytes)
        self.miss_cycles = spec.l2_latency_cycles

    def fetch_delay(self, line: int) -> int:
        hit, _ = self.cache.access(line)
        return 0 if hit else self.miss_cycles
