"""DPP lane controls (gcnsim/emu/dpp.py): which lane each lane reads, and which lanes may be written. The shaders
that use them in RADV's real code (reductions, scans, the atomic optimiser) are in tests/test_emu_radv.py."""
from __future__ import annotations

import numpy as np
import pytest

from gcnsim.emu.dpp import source_lanes, write_lanes


def test_row_and_wave_shifts():
    src, ok = source_lanes({"row_shr": 1})
    assert src[17] == 16 and not ok[16] and ok[17] and ok[15]          # lane 16 starts row 1: nothing to its left
    src, ok = source_lanes({"row_shl": 2})
    assert src[0] == 2 and not ok[14] and ok[13]
    src, ok = source_lanes({"row_ror": 1})
    assert src[16] == 31 and ok.all()
    src, ok = source_lanes({"wave_shr": 1})
    assert src[16] == 15 and not ok[0] and ok[1:].all()
    src, ok = source_lanes({"wave_rol": 1})
    assert src[63] == 0 and ok.all()


def test_permutes_mirrors_and_broadcasts():
    src, _ = source_lanes({"quad_perm": (1, 0, 3, 2)})
    assert src[:8].tolist() == [1, 0, 3, 2, 5, 4, 7, 6]
    assert source_lanes({"row_mirror": True})[0][16] == 31
    assert source_lanes({"row_half_mirror": True})[0][8] == 15
    src, ok = source_lanes({"row_bcast": 15})
    assert src[16] == 15 and src[63] == 47 and not ok[:16].any() and ok[16:].all()
    src, ok = source_lanes({"row_bcast": 31})
    assert (src[32:] == 31).all() and not ok[:32].any()


def test_row_and_bank_masks():
    lanes = write_lanes({"row_mask": 0xA, "bank_mask": 0x1})
    assert np.flatnonzero(lanes).tolist() == [16, 17, 18, 19, 48, 49, 50, 51]


def test_a_control_is_required():
    with pytest.raises(ValueError):
        source_lanes({"row_mask": 0xF})
    with pytest.raises(ValueError):
        source_lanes({"row_bcast": 7})
