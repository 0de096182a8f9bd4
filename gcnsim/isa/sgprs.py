"""What the SGPRs hold: image descriptors (T#, 8 dwords), samplers (S#, 4), buffer descriptors (V#, 4) and the
user data the kernel starts with, so the cost of "one sampler per texture" shows in registers.

A register's role comes from the instructions that read it as a descriptor anywhere in the kernel (MIMG srsrc /
ssamp, MUBUF/MTBUF srsrc, s_buffer_load's base); a register used in several roles counts in the first of
image > sampler > buffer. The figures at the SGPR peak count the live registers of each role there."""
from __future__ import annotations

from dataclasses import dataclass

from gcnsim.isa.instruction import Program
from gcnsim.isa.liveness import Liveness

ROLES = ("image", "sampler", "buffer")


@dataclass(frozen=True)
class SgprBreakdown:
    image_descriptors: int          # distinct register tuples used as image descriptors
    samplers: int
    buffer_descriptors: int
    image_descriptor_sgprs: int     # SGPRs in those tuples
    sampler_sgprs: int
    buffer_descriptor_sgprs: int
    user_data_sgprs: int            # SGPRs live at the kernel's start (pointers, constants, work-group ids)
    peak_sgprs: int
    peak_by_role: tuple[tuple[str, int], ...]   # (role, live SGPRs of that role at the SGPR peak), "other" last

    def summary(self) -> str:
        parts = [f"{n} {role}" for role, n in self.peak_by_role if n]
        return (f"at the SGPR peak ({self.peak_sgprs}): {', '.join(parts) or 'none'}; descriptors in the kernel: "
                f"{self.image_descriptors} image x8, {self.samplers} sampler x4, {self.buffer_descriptors} buffer x4; "
                f"{self.user_data_sgprs} SGPRs of user data at the start")


def _descriptor_operands(ins):
    """(role, operand) pairs of the descriptor operands of one instruction."""
    ops = ins.operands
    if ins.encoding == "MIMG" and len(ops) >= 3:
        out = [("image", ops[2])]
        if len(ops) >= 4 and ops[3].kind == "sgpr" and ops[3].count == 4 and ("sample" in ins.opcode or
                                                                               "gather" in ins.opcode or
                                                                               "get_lod" in ins.opcode):
            out.append(("sampler", ops[3]))
        return out
    if ins.encoding in ("MUBUF", "MTBUF") and len(ops) >= 3:
        return [("buffer", ops[2])]
    if ins.opcode.startswith("s_buffer_") and len(ops) >= 2:
        return [("buffer", ops[1])]
    return []


def _peak_registers(program: Program, live: Liveness) -> set[int]:
    """The SGPRs counted at the peak: live before it, or live after it plus the ones it writes (the larger)."""
    i = live.peak_sgpr_index
    if i < 0:
        return set()
    after = live.sgpr_out[i]
    for f, r in program.instructions[i].defs:
        if f == "sgpr":
            after |= 1 << r
    mask = max(live.sgpr_in[i], after, key=lambda m: bin(m).count("1"))
    return {r for r in range(mask.bit_length()) if mask >> r & 1}


def sgpr_breakdown(program: Program, live: Liveness) -> SgprBreakdown:
    tuples: dict[str, set] = {role: set() for role in ROLES}
    role_of: dict[int, str] = {}
    for ins in program.instructions:
        for role, op in _descriptor_operands(ins):
            if op.kind == "sgpr":
                tuples[role].add((op.index, op.count))
    for role in ROLES:                          # priority order: the first role claims a register
        for index, count in tuples[role]:
            for r in range(index, index + count):
                role_of.setdefault(r, role)
    regs = _peak_registers(program, live)
    counts = {role: sum(1 for r in regs if role_of.get(r) == role) for role in ROLES}
    counts["other"] = len(regs) - sum(counts.values())
    return SgprBreakdown(
        image_descriptors=len(tuples["image"]), samplers=len(tuples["sampler"]),
        buffer_descriptors=len(tuples["buffer"]),
        image_descriptor_sgprs=sum(c for _, c in tuples["image"]), sampler_sgprs=sum(c for _, c in tuples["sampler"]),
        buffer_descriptor_sgprs=sum(c for _, c in tuples["buffer"]),
        user_data_sgprs=live.live_sgprs_before(0) if program.instructions else 0,
        peak_sgprs=live.peak_sgprs, peak_by_role=tuple((r, counts[r]) for r in (*ROLES, "other")))
