"""Memory pools behind the L2: GDDR5/DDR3 main memory and, on Xbox One, the ESRAM, each with its bandwidth (a queue
that serialises transfers at bytes_per_clock) and its latency. Which pool a buffer lives in is part of the launch
(DispatchTrace.buffer_placement)."""
from __future__ import annotations


class MemoryPool:
    __slots__ = ("name", "bytes_per_clock", "latency_cycles", "free_at", "read_bytes", "write_bytes", "busy_cycles")

    def __init__(self, name: str, bytes_per_clock: float, latency_cycles: int):
        self.name = name
        self.bytes_per_clock = float(bytes_per_clock)
        self.latency_cycles = int(latency_cycles)
        self.free_at = 0.0        # when the pool's interface finishes its queued transfers
        self.read_bytes = 0
        self.write_bytes = 0
        self.busy_cycles = 0.0

    def _transfer(self, t: float, nbytes: int) -> float:
        start = t if t > self.free_at else self.free_at
        duration = nbytes / self.bytes_per_clock
        self.free_at = start + duration
        self.busy_cycles += duration
        return self.free_at

    def read(self, t: float, nbytes: int) -> float:
        """Time the data is back at the L2: queued behind earlier transfers, then the pool's latency."""
        self.read_bytes += nbytes
        return self._transfer(t, nbytes) + self.latency_cycles

    def write(self, t: float, nbytes: int) -> float:
        """A write-back: consumes bandwidth; nobody waits for it except later transfers behind it in the queue."""
        self.write_bytes += nbytes
        return self._transfer(t, nbytes)


def build_pools(spec) -> dict[str, MemoryPool]:
    pools = {"main": MemoryPool("main", spec.dram_bytes_per_clock, spec.dram_latency_cycles)}
    if spec.esram_bytes > 0 and spec.esram_bytes_per_clock > 0:
        pools["esram"] = MemoryPool("esram", spec.esram_bytes_per_clock, spec.esram_latency_cycles)
    return pools
