"""Instruction -> Compiled: look the opcode up in the semantics table (what it does) and the opcode table (how many
leading operands it writes) and build its operand accessors."""
from __future__ import annotations

import re

from gcnsim.errors import EXIT_BAD_INPUT, GcnsimError
from gcnsim.isa.instruction import Instruction, Operand, Program
from gcnsim.isa.optable import op_info

from .compiled import Compiled, omod_of
from .operands import SCRATCH_SYMBOLS, EmuSetupError, make_dst, make_src
from .dpp import wrap_dpp
from .sdwa import wrap_sdwa
from .semantics import lookup

_SUFFIX = re.compile(r"_(e32|e64|sdwa|dpp)$")


class UnsupportedInstruction(GcnsimError):
    """An opcode (or operand form, or ABI feature) the emulator does not implement: never skipped silently. Exit 2:
    the input (a kernel using it) is what the user can change."""
    exit_code = EXIT_BAD_INPUT


def base_opcode(opcode: str) -> str:
    return _SUFFIX.sub("", opcode)


def unsupported(program: Program, ins: Instruction, what: str) -> UnsupportedInstruction:
    return UnsupportedInstruction(
        f"kernel {program.kernel}, line {ins.line}: {what} (`{ins.text.strip()}`) is not implemented by the "
        f"emulator; docs/opcodes.md lists the supported opcodes per generation")


def prepare(program: Program, ins: Instruction, reloc) -> Compiled:
    opcode = base_opcode(ins.opcode)
    generation = program.generation or "gfx7"
    sem, info = lookup(opcode, generation), op_info(generation, ins.opcode)
    if sem is None or info is None:
        raise unsupported(program, ins, f"opcode {opcode}")
    ci = Compiled(ins=ins, sem=sem, info=info)
    mods = ins.modifiers
    ci.clamp = bool(mods.get("clamp"))
    ci.omod = omod_of(mods)
    if ins.branch_target is not None:
        if ins.branch_target not in program.labels:
            raise unsupported(program, ins, f"branch to unknown label {ins.branch_target}")
        ci.target = program.labels[ins.branch_target]
    ci.extra["next_address"] = 0
    if sem.raw:
        values = [op for op in ins.operands if op.kind in ("sgpr", "vgpr", "special", "inline", "literal", "imm")]
        try:
            ci.dsts = [make_dst(op) for op in values[:info.dst]]
            ci.srcs = [_src(op, reloc, ins) for op in values[info.dst:]]
        except EmuSetupError:
            ci.dsts, ci.srcs = [], []
        ci.extra["operands"] = ins.operands
    else:
        operands = list(ins.operands)
        try:
            ci.dsts = [make_dst(op) for op in operands[:info.dst]]
            ci.srcs = [_src(op, reloc, ins) for op in operands[info.dst:]]
        except EmuSetupError as err:
            raise unsupported(program, ins, str(err)) from err
        srcs_ops = operands[info.dst:]
        ci.neg = tuple(op.neg for op in srcs_ops) + (False,) * 4
        ci.abs = tuple(op.abs for op in srcs_ops) + (False,) * 4
    if not ci.neg:
        ci.neg, ci.abs = (False,) * 8, (False,) * 8
    if ins.opcode.endswith("_sdwa"):
        wrap_sdwa(ci)
    if ins.opcode.endswith("_dpp"):
        try:
            wrap_dpp(ci)
        except ValueError as err:
            raise unsupported(program, ins, f"this DPP form ({err})") from None
    return ci


def _src(op: Operand, reloc, ins: Instruction):
    if op.kind == "imm":
        op = Operand(kind="inline", value=int(op.value or 0))
    if op.kind == "literal" and op.name and op.name not in SCRATCH_SYMBOLS:
        return make_src(Operand(kind="other", name=op.name), lambda *a: reloc(ins, *a))
    return make_src(op, lambda *a: reloc(ins, *a))
