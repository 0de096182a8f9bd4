"""Hooks for measurement. The simulator reports events to listeners; it never formats anything itself.
With no listener registered the hot loop pays one falsy check per issue."""
from __future__ import annotations


class Listener:
    """Subclass and override what you need; register with simulate_dispatch(..., listeners=[...])."""

    def on_wave_start(self, cycle: int, wave_uid: int, cu: int, simd: int) -> None:
        pass

    def on_issue(self, cycle: int, wave_uid: int, pc: int, cu: int, simd: int) -> None:
        pass

    def on_wave_end(self, cycle: int, wave_uid: int) -> None:
        pass


class IssueLog(Listener):
    """Records (cycle, wave, pc) of every issue: the tests' view of the issue cadence."""

    def __init__(self):
        self.issues: list[tuple[int, int, int]] = []

    def on_issue(self, cycle, wave_uid, pc, cu, simd):
        self.issues.append((cycle, wave_uid, pc))


class TimelineRecorder:
    """Wave-cycles by category in fixed-width buckets; the width doubles (pairs merge) when the dispatch outgrows
    max_buckets, so memory stays bounded and no cycle is ever dropped."""

    def __init__(self, categories: int, max_buckets: int = 256, width_cycles: int = 16, origin_cycle: int = 0):
        self.origin = origin_cycle
        self.width = width_cycles
        self.max_buckets = max_buckets
        self.data = [[0] * max_buckets for _ in range(categories)]

    def _merge(self) -> None:
        for row in self.data:
            merged = [row[2 * i] + row[2 * i + 1] for i in range(self.max_buckets // 2)]
            row[:] = merged + [0] * (self.max_buckets - len(merged))
        self.width *= 2

    def add(self, t0: int, t1: int, category: int) -> None:
        if t1 <= t0:
            return
        t0 -= self.origin
        t1 -= self.origin
        while (t1 - 1) // self.width >= self.max_buckets:
            self._merge()
        width, row = self.width, self.data[category]
        b0, b1 = t0 // width, (t1 - 1) // width
        if b0 == b1:
            row[b0] += t1 - t0
            return
        row[b0] += (b0 + 1) * width - t0
        for b in range(b0 + 1, b1):
            row[b] += width
        row[b1] += t1 - b1 * width

    def buckets_used(self, end_cycle: int) -> int:
        return min(self.max_buckets, max(1, -(-end_cycle // self.width)))
