"""DPP (GFX8+ data-parallel primitives): a VOP1/VOP2/VOPC instruction whose src0 is read from another lane.

Lanes form 4 rows of 16, each row 4 banks of 4 lanes. The control picks the source lane of every lane:
quad_perm:[a,b,c,d] (within each quad), row_shl/row_shr/row_ror:N (within the row: lane+N, lane-N, (lane-N) mod 16),
wave_shl/wave_shr/wave_rol/wave_ror:1 (across the wave), row_mirror, row_half_mirror, row_bcast:15 (each row reads
the previous row's lane 15) and row_bcast:31 (rows 2 and 3 read lane 31). A source lane outside the row (or the
wave) or disabled by EXEC is invalid: with bound_ctrl the lane reads 0, otherwise it is not written. row_mask and
bank_mask (one bit per row, per bank) disable writes to whole rows and banks. LLVM prints bound_ctrl:0 and
bound_ctrl:1 for the same set bit (its AMDGPUModifierSyntax notes)."""
from __future__ import annotations

import numpy as np

from .compiled import Compiled

LANES = np.arange(64)
ROW, IN_ROW = LANES // 16, LANES % 16
_CONTROLS = ("quad_perm", "row_shl", "row_shr", "row_ror", "wave_shl", "wave_shr", "wave_rol", "wave_ror",
             "row_mirror", "row_half_mirror", "row_bcast")


def source_lanes(mods: dict) -> tuple[np.ndarray, np.ndarray]:
    """(source lane per lane, whether it lies in range), both (64,)."""
    found = [k for k in _CONTROLS if k in mods]
    if len(found) != 1:
        raise ValueError(f"DPP needs one lane control ({', '.join(_CONTROLS)}), found {found or 'none'}")
    kind, value = found[0], mods[found[0]]
    n = int(value) if not isinstance(value, (tuple, list, bool)) else 0
    if kind == "quad_perm":
        src = (LANES & ~3) + np.asarray(value)[LANES & 3]
    elif kind in ("row_shl", "row_shr"):
        moved = IN_ROW + (n if kind == "row_shl" else -n)
        return ROW * 16 + np.clip(moved, 0, 15), (moved >= 0) & (moved < 16)
    elif kind == "row_ror":
        src = ROW * 16 + (IN_ROW - n) % 16
    elif kind in ("wave_shl", "wave_shr"):
        moved = LANES + (1 if kind == "wave_shl" else -1)
        return np.clip(moved, 0, 63), (moved >= 0) & (moved < 64)
    elif kind in ("wave_rol", "wave_ror"):
        src = (LANES + (1 if kind == "wave_rol" else -1)) % 64
    elif kind == "row_mirror":
        src = ROW * 16 + 15 - IN_ROW
    elif kind == "row_half_mirror":
        src = (LANES & ~7) + 7 - (LANES & 7)
    elif n == 15:                                   # row_bcast:15
        return np.maximum(ROW * 16 - 1, 0), ROW > 0
    elif n == 31:
        return np.full(64, 31), ROW >= 2
    else:
        raise ValueError(f"row_bcast:{n}: only 15 and 31 exist")
    return src, np.ones(64, dtype=bool)


def write_lanes(mods: dict) -> np.ndarray:
    """(64,) bool: lanes row_mask and bank_mask leave writable."""
    row_mask, bank_mask = int(mods.get("row_mask", 0xF)), int(mods.get("bank_mask", 0xF))
    return ((row_mask >> ROW) & 1).astype(bool) & ((bank_mask >> (IN_ROW // 4)) & 1).astype(bool)


class _FromLane:
    """src0 read from the DPP source lanes (0 where invalid and bound_ctrl is set)."""
    is_vgpr = True

    def __init__(self, inner, src: np.ndarray, valid_of):
        self.inner, self.src, self.valid_of = inner, src, valid_of
        self.index, self.count = inner.index, inner.count

    def v(self, st):
        value = np.asarray(self.inner.v(st))[:, self.src]
        return np.where(self.valid_of(st), value, np.uint32(0))

    def v64(self, st, as_float=False):
        raise ValueError("DPP reads 32-bit lanes")

    def s(self, st):
        return self.inner.s(st)


def wrap_dpp(ci: Compiled) -> None:
    """Make `ci` read src0 through its DPP lane control and write only the lanes DPP allows. Raises ValueError for
    a control the hardware does not have."""
    mods = ci.ins.modifiers
    src, in_range = source_lanes(mods)
    writable = write_lanes(mods)
    bound_ctrl = "bound_ctrl" in mods

    def valid_of(st):
        return in_range[None, :] & st.exec_lanes()[:, src]

    if not ci.srcs or not getattr(ci.srcs[0], "is_vgpr", False):
        raise ValueError("DPP's src0 must be a VGPR")
    ci.srcs[0] = _FromLane(ci.srcs[0], src, valid_of)
    inner = ci.sem.run

    def run(st, ci2):
        allowed = writable[None, :] & (True if bound_ctrl else valid_of(st))
        mask = st.lane_mask() & allowed
        st._lane_mask, st._mask_full = mask, bool(mask.all())
        try:
            inner(st, ci2)
        finally:
            st._lane_mask = None
    ci.run = run
