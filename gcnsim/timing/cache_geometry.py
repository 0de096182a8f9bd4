"""Set-associative cache geometry from the target files (`l1.ways`, `l2.ways`, `scalar_cache.ways`; sources there).
A line maps to set `line % sets` (an L2 slice uses the line bits above its slice interleave); each set is a
true-LRU of `ways` lines, one cache id of the compiled core's line caches (linecache). `ways = None` (or 0, or a
way count of at least the capacity) is a fully associative cache."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class CacheGeometry:
    size_bytes: int
    line_bytes: int
    ways: int | None

    @property
    def lines(self) -> int:
        return max(1, self.size_bytes // self.line_bytes)

    @property
    def effective_ways(self) -> int:
        return self.lines if not self.ways else max(1, min(self.ways, self.lines))

    @property
    def sets(self) -> int:
        return max(1, self.lines // self.effective_ways)
