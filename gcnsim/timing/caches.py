"""An LRU cache of 64-byte lines keyed by the real line address (address // line_bytes). State is per line, not per
lane: a wave's 64 addresses are first coalesced into the few lines they touch (vmem.py), so a lookup costs one
dict operation per line. Used for the vector L1, the L2 slices, the scalar cache and the instruction cache."""
from __future__ import annotations


class LineCache:
    """Fully associative LRU (dict insertion order is the recency order). `dirty` lines are written back on eviction."""

    __slots__ = ("capacity_lines", "_lines", "hits", "misses")

    def __init__(self, capacity_lines: int):
        self.capacity_lines = max(1, int(capacity_lines))
        self._lines: dict[int, bool] = {}
        self.hits = 0
        self.misses = 0

    def access(self, line: int, write: bool = False) -> tuple[bool, int | None]:
        """Touch `line`; return (hit, evicted dirty line or None). A write marks the line dirty."""
        lines = self._lines
        dirty = lines.pop(line, None)
        if dirty is not None:
            self.hits += 1
            lines[line] = dirty or write
            return True, None
        self.misses += 1
        evicted = None
        if len(lines) >= self.capacity_lines:
            victim = next(iter(lines))
            if lines.pop(victim):
                evicted = victim
        lines[line] = write
        return False, evicted

    def invalidate(self, line: int) -> None:
        self._lines.pop(line, None)

    def clear(self) -> list[int]:
        """Drop every line; return the dirty ones (to be written back)."""
        dirty = [line for line, is_dirty in self._lines.items() if is_dirty]
        self._lines.clear()
        return dirty

    def dirty_lines(self) -> list[int]:
        return [line for line, is_dirty in self._lines.items() if is_dirty]

    def clean(self) -> None:
        for line in self._lines:
            self._lines[line] = False

    def __len__(self) -> int:
        return len(self._lines)
