"""A functional emulator of the Evergreen (TeraScale 2, VLIW5) ISA as clang's r600 back end prints it: the CF
program, ALU clauses of VLIW5 bundles, TEX/VTX fetch clauses and MEM_RAT exports, over the r600 kernel ABI
(gcnsim.emu_vliw.abi). Checked against PoCL like the GCN emulator; yields per-wave clause streams for the clause
timing model (docs/older-targets.md)."""
from __future__ import annotations

from .run import VliwFault, VliwRun, VliwRunaway, emulate
from .streams import ClauseInfo, WaveStreams

__all__ = ["emulate", "VliwRun", "VliwFault", "VliwRunaway", "WaveStreams", "ClauseInfo"]
