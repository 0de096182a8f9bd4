"""SALU and the sequencer-internal instructions: the scalar unit takes one instruction per CU per cycle (so one
per SIMD per issue period) with no further cost on GCN; s_nop and s_sleep idle the wave."""
from __future__ import annotations

from ..isa.instruction import Instruction

def _operand_int(inst: Instruction, default: int) -> int:
    for operand in inst.operands:
        if operand.kind in ("inline", "literal", "imm") and isinstance(operand.value, int):
            return int(operand.value)
    return default


def wait_cycles(inst: Instruction) -> int:
    """Idle cycles of s_nop / s_sleep: s_nop N waits N+1 wait states; s_sleep N about 64 x N clocks
    (GCN3 ISA manual, S_SLEEP)."""
    if inst.opcode == "s_sleep":
        return 64 * max(1, _operand_int(inst, 1))
    if inst.opcode == "s_nop":
        return _operand_int(inst, 0) + 1
    return 0
