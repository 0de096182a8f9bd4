"""Collects the dynamic instruction stream of a batch in bulk (one record per step, not per wave) and turns it
into per-wave WaveTrace records (gcnsim.emu.trace) at the end."""
from __future__ import annotations

import numpy as np

from .memory import FlatMemory
from .state import WaveState
from .trace import MemoryAccess, WaveTrace


_ALL_LANES = np.arange(64, dtype=np.uint8)
_ALL_LANES.flags.writeable = False          # shared by every access with all 64 lanes active


def _slices(values: np.ndarray, sizes: np.ndarray) -> list[np.ndarray]:
    """Consecutive views of `values` with the given lengths (np.split is slow for thousands of pieces)."""
    ends = np.cumsum(sizes).tolist()
    starts = [0] + ends[:-1]
    return [values[a:b] for a, b in zip(starts, ends)]


class Recorder:
    def __init__(self, waves: int, memory: FlatMemory):
        self.waves = waves
        self.memory = memory
        self._all = np.arange(waves)
        self.pcs: list[int] = []
        self.wave_ids: list[np.ndarray] = []
        self.exec_counts: list[np.ndarray] = []
        self.position = np.zeros(waves, dtype=np.int64)     # next index in each wave's pcs
        self.memory_records: list[tuple] = []
        self.barriers = np.zeros(waves, dtype=np.int64)
        self._current: np.ndarray | None = None

    def step(self, pc: int, active: np.ndarray, st: WaveState) -> None:
        ids = self._all if st.all_active else np.flatnonzero(active)
        self._current = ids
        self.pcs.append(pc)
        self.wave_ids.append(ids)
        self.exec_counts.append(st.exec_counts()[ids])
        self._positions = self.position[ids].copy()
        self.position[ids] += 1

    def vector(self, st: WaveState, mask: np.ndarray, addresses: np.ndarray, size_bytes: int, space: str) -> None:
        ids = self._current
        addr = np.broadcast_to(addresses, (st.waves, 64))
        addr = addr if ids is self._all else addr[ids]
        rows = mask.copy() if ids is self._all else mask[ids]
        self.memory_records.append((ids, self._positions, rows, np.asarray(addr, dtype=np.uint64), size_bytes, space))

    def scalar(self, waves: np.ndarray, addresses: np.ndarray, size_bytes: int) -> None:
        ids = self._current
        positions = self._positions
        addr = np.zeros((ids.size, 64), dtype=np.uint64)
        mask = np.zeros((ids.size, 64), dtype=bool)
        lookup = {int(w): i for i, w in enumerate(ids)}
        for w, a in zip(waves, addresses):
            addr[lookup[int(w)], 0] = a
            mask[lookup[int(w)], 0] = True
        self.memory_records.append((ids, positions, mask, addr, size_bytes, "constant"))

    def note_barrier(self, ids: np.ndarray) -> None:
        self.barriers[ids] += 1

    def wave_traces(self, group_ids: np.ndarray, waves_per_group: int, first_wave: int = 0) -> list[WaveTrace]:
        if self.pcs:
            ids = np.concatenate(self.wave_ids)
            pcs = np.repeat(np.array(self.pcs, dtype=np.int32), [len(w) for w in self.wave_ids])
            counts = np.concatenate(self.exec_counts).astype(np.uint8)
            order = np.argsort(ids, kind="stable")
            per_wave_pcs = _slices(pcs[order], np.bincount(ids, minlength=self.waves))
            per_wave_counts = _slices(counts[order], np.bincount(ids, minlength=self.waves))
        else:
            per_wave_pcs = [np.zeros(0, np.int32)] * self.waves
            per_wave_counts = [np.zeros(0, np.uint8)] * self.waves
        memory: list[dict[int, MemoryAccess]] = [dict() for _ in range(self.waves)]
        for ids, positions, mask, addr, size_bytes, space in self.memory_records:
            names = self._buffer_names(addr, mask) if space != "lds" else [""] * len(ids)
            rows, lanes = np.nonzero(mask)
            sizes = np.bincount(rows, minlength=len(ids))
            lane_lists = _slices(lanes.astype(np.uint8), sizes)
            addr_lists = _slices(addr[rows, lanes], sizes)
            full = sizes == 64
            for row, wave in enumerate(ids.tolist()):
                memory[wave][int(positions[row])] = MemoryAccess(
                    addresses=addr_lists[row], lanes=_ALL_LANES if full[row] else lane_lists[row],
                    bytes_per_lane=size_bytes, space=space, buffer=names[row])
        barrier_counts = self.barriers
        return [WaveTrace(workgroup=tuple(int(g) for g in group_ids[w]), wave_in_group=w % waves_per_group,
                          pcs=per_wave_pcs[w], exec_counts=per_wave_counts[w], memory=memory[w],
                          barriers=int(barrier_counts[w])) for w in range(self.waves)]

    def _buffer_names(self, addr: np.ndarray, mask: np.ndarray) -> list[str]:
        bases = self.memory._bases
        names = [a.name for a in self.memory.allocations]
        if not len(bases):
            return [""] * len(addr)
        slot = np.searchsorted(bases, addr, side="right") - 1
        big = np.where(mask, slot, -2)
        low = np.where(mask, slot, 1 << 30).min(axis=1)
        high = big.max(axis=1)
        return [names[int(lo)] if lo == hi and lo >= 0 else "" for lo, hi in zip(low, high)]
