"""Wave state for a batch of waves that the executor steps together.

Lanes are laid out as (waves, 64): a VGPR is a (W, 64) uint32 array, an SGPR a (W,) uint32 row, so a scalar
operand broadcasts to its wave's lanes as `row[:, None]`. The scalar file is indexed by the hardware operand
numbers (s0..s103, vcc_lo 106, vcc_hi 107, m0 124, exec_lo 126, exec_hi 127), so named registers need no
special cases. Writes only touch the waves that execute the current instruction (`active`) and, for VGPRs,
the lanes EXEC enables.
"""
from __future__ import annotations

import numpy as np

SGPR_ROWS = 128
VCC_LO, VCC_HI, M0, EXEC_LO, EXEC_HI = 106, 107, 124, 126, 127
FLAT_SCRATCH = {"gfx7": 104, "gfx8": 102, "gfx6": 104}
SPECIAL_ROWS = {"vcc": VCC_LO, "vcc_lo": VCC_LO, "vcc_hi": VCC_HI, "m0": M0, "exec": EXEC_LO,
                "exec_lo": EXEC_LO, "exec_hi": EXEC_HI, "flat_scratch": 104, "flat_scratch_lo": 104,
                "flat_scratch_hi": 105, "tba": 108, "tba_lo": 108, "tba_hi": 109, "tma": 110, "tma_lo": 110,
                "tma_hi": 111}
TTMP_BASE = 112
_BITS = np.arange(32, dtype=np.uint32)


class WaveState:
    """Registers of W waves. `active` (W,) bool: the waves executing the current instruction."""

    def __init__(self, waves: int, vgprs: int):
        self.waves = waves
        self.sgpr = np.zeros((SGPR_ROWS, waves), dtype=np.uint32)
        self.vgpr = np.zeros((max(vgprs, 1), waves, 64), dtype=np.uint32)
        self.scc = np.zeros(waves, dtype=np.uint32)
        self.pc = np.zeros(waves, dtype=np.int64)
        self.next_pc = np.zeros(waves, dtype=np.int64)
        self.done = np.zeros(waves, dtype=bool)
        self.active = np.ones(waves, dtype=bool)
        self.all_active = True
        self._exec_lanes: np.ndarray | None = None
        self._lane_mask: np.ndarray | None = None
        self._mask_full = False
        self._exec_counts: np.ndarray | None = None
        self.float_flush_f32 = True      # FLOAT_MODE f32 denormals 0: flush inputs/outputs
        self.generation = "gfx7"

    # ---- step bookkeeping ---------------------------------------------------------------------------------
    def begin(self, active: np.ndarray) -> None:
        self.active = active
        self.all_active = bool(active.all())
        self._lane_mask = None

    def exec_lanes(self) -> np.ndarray:
        """(W, 64) bool: EXEC bits per lane."""
        if self._exec_lanes is None:
            self._exec_lanes = self.read_mask(EXEC_LO)
            self._exec_counts = None
        return self._exec_lanes

    def lane_mask(self) -> np.ndarray:
        """(W, 64) bool: lanes that execute (EXEC and the wave is active)."""
        if self._lane_mask is None:
            lanes = self.exec_lanes()
            self._lane_mask = lanes if self.all_active else lanes & self.active[:, None]
            self._mask_full = bool(self._lane_mask.all())
        return self._lane_mask

    def exec_counts(self) -> np.ndarray:
        lanes = self.exec_lanes()
        if self._exec_counts is None:
            self._exec_counts = lanes.sum(axis=1).astype(np.uint8)
        return self._exec_counts

    # ---- scalar registers ---------------------------------------------------------------------------------
    def write_s(self, row: int, value) -> None:
        if row >= EXEC_LO - 2 and row in (EXEC_LO, EXEC_HI):
            self._exec_lanes = None
            self._lane_mask = None
        if self.all_active:
            self.sgpr[row] = value
        else:
            np.copyto(self.sgpr[row], np.asarray(value, dtype=np.uint32), where=self.active)

    def read_s64(self, row: int) -> np.ndarray:
        return self.sgpr[row].astype(np.uint64) | (self.sgpr[row + 1].astype(np.uint64) << np.uint64(32))

    def write_s64(self, row: int, value) -> None:
        value = np.asarray(value, dtype=np.uint64)
        self.write_s(row, (value & np.uint64(0xFFFFFFFF)).astype(np.uint32))
        self.write_s(row + 1, (value >> np.uint64(32)).astype(np.uint32))

    def write_scc(self, value) -> None:
        value = np.asarray(value).astype(np.uint32)
        if self.all_active:
            self.scc[:] = value
        else:
            np.copyto(self.scc, value, where=self.active)

    def write_mask(self, row: int, lanes: np.ndarray) -> None:
        """Write a (W, 64) bool lane mask as a 64-bit SGPR pair (VOPC, carry-out)."""
        packed = np.packbits(lanes, axis=1, bitorder="little")           # (W, 8) bytes
        words = np.ascontiguousarray(packed).view("<u4")                  # (W, 2)
        self.write_s(row, words[:, 0])
        self.write_s(row + 1, words[:, 1])

    def read_mask(self, row: int) -> np.ndarray:
        """(W, 64) bool lane mask from an SGPR pair."""
        words = np.ascontiguousarray(self.sgpr[row:row + 2].T).astype("<u4")      # (W, 2)
        return np.unpackbits(words.view(np.uint8), axis=1, bitorder="little").astype(bool)

    # ---- vector registers ---------------------------------------------------------------------------------
    def write_v(self, reg: int, value, lanes: np.ndarray | None = None) -> None:
        if lanes is None:
            mask = self.lane_mask()
            if self._mask_full:
                self.vgpr[reg][...] = np.asarray(value).astype(np.uint32, copy=False)
                return
        else:
            mask = lanes
        np.copyto(self.vgpr[reg], np.asarray(value).astype(np.uint32, copy=False), where=mask)

    def write_v64(self, reg: int, value, lanes: np.ndarray | None = None) -> None:
        value = np.asarray(value, dtype=np.uint64)
        self.write_v(reg, (value & np.uint64(0xFFFFFFFF)).astype(np.uint32), lanes)
        self.write_v(reg + 1, (value >> np.uint64(32)).astype(np.uint32), lanes)

    def read_v64(self, reg: int) -> np.ndarray:
        return self.vgpr[reg].astype(np.uint64) | (self.vgpr[reg + 1].astype(np.uint64) << np.uint64(32))
