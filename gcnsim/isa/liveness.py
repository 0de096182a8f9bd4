"""Live-register analysis: iterative backwards dataflow per instruction over the CFG, per register file.

Approximation (docs/isa.md): GCN VGPRs are per lane, and a VGPR written while EXEC is partial keeps the old value in
the inactive lanes. Every write counts as a full definition (it ends the older value), as in the compiler's own
structured CFG; the lanes an s_*_saveexec switches off get an edge to where they rejoin (exec_skip_edges), so a
value they still need stays live through the region even where the compiler dropped the s_cbranch_execz."""
from __future__ import annotations

from dataclasses import dataclass

from gcnsim.isa.instruction import Program

# Registers that may hold a value when a compute wave starts (GCN3 ISA 4.5 / Vega ISA 4.6 "Initial Kernel State"):
# v0..v2 the work-item ids; up to 16 user SGPRs plus the work-group ids x/y/z, group info, scratch offset and
# private segment size that COMPUTE_PGM_RSRC2 may enable after them.
INPUT_VGPRS = 3
INPUT_SGPRS = 22


@dataclass(frozen=True)
class Liveness:
    kernel: str
    # per instruction: bit i of a mask is register i of that file live (vgpr / sgpr)
    vgpr_in: tuple[int, ...]      # live before the instruction
    vgpr_out: tuple[int, ...]     # live after it
    sgpr_in: tuple[int, ...]
    sgpr_out: tuple[int, ...]
    live_vgprs: tuple[int, ...]   # pressure at the instruction: max(live before, live after + written)
    live_sgprs: tuple[int, ...]
    peak_vgprs: int
    peak_vgpr_index: int          # first instruction with the peak (-1 for an empty program)
    peak_sgprs: int
    peak_sgpr_index: int
    peak_vgpr_source_line: str | None   # "file.cl:42" when the kernel was compiled with -g
    peak_sgpr_source_line: str | None

    def live_vgprs_before(self, index: int) -> int:
        return bin(self.vgpr_in[index]).count("1")

    def live_vgprs_after(self, index: int) -> int:
        return bin(self.vgpr_out[index]).count("1")

    def live_sgprs_before(self, index: int) -> int:
        return bin(self.sgpr_in[index]).count("1")

    def live_sgprs_after(self, index: int) -> int:
        return bin(self.sgpr_out[index]).count("1")

    def vgprs_live_at(self, index: int) -> tuple[int, ...]:
        """Register numbers of the VGPRs live before instruction `index`."""
        return _bits(self.vgpr_in[index])

    def sgprs_live_at(self, index: int) -> tuple[int, ...]:
        return _bits(self.sgpr_in[index])


def _bits(mask: int) -> tuple[int, ...]:
    return tuple(i for i in range(mask.bit_length()) if mask >> i & 1)


def _mask(regs, file: str) -> int:
    m = 0
    for f, i in regs:
        if f == file:
            m |= 1 << i
    return m


def exec_skip_edges(program: Program) -> list[tuple[int, int]]:
    """(i, j): lanes switched off by the s_*_saveexec at i rejoin at j (the s_or_b64 exec / else switch that reads
    the saved mask). The compiler's own view has this edge (its structured CFG skips the region); the text loses
    it where the s_cbranch_execz was dropped for a short region, and values live for the idle lanes would look
    dead inside the region without it."""
    edges = []
    ins = program.instructions
    for i, x in enumerate(ins):
        if "saveexec" not in x.opcode or not x.defs:
            continue
        saved = set(x.defs)
        for j in range(i + 1, len(ins)):
            y = ins[j]
            if saved & set(y.defs) and not saved <= set(y.uses):
                break                              # the saved mask is overwritten: no matching rejoin
            if "exec" in y.modifiers.get("special_defs", ()) and saved <= set(y.uses):
                edges.append((i, j))
                break
    return edges


def _successors(program: Program) -> list[list[int]]:
    """Per instruction: the instructions that may run next (fall-through, branch targets, EXEC skip edges)."""
    n = len(program.instructions)
    succ: list[list[int]] = [[i + 1] if i + 1 < n else [] for i in range(n)]
    for blk in program.blocks:
        succ[blk.end - 1] = [program.blocks[s].start for s in blk.successors]
    for i, j in exec_skip_edges(program):
        if j not in succ[i]:
            succ[i].append(j)
    return succ


def _backward(succ: list[list[int]], defs: list[int], uses: list[int]) -> tuple[list[int], list[int]]:
    """Live-in/live-out per instruction (one register file): round-robin in reverse order to a fixed point."""
    n = len(defs)
    live_in, live_out = [0] * n, [0] * n
    changed = True
    while changed:
        changed = False
        for i in range(n - 1, -1, -1):
            out = 0
            for s in succ[i]:
                out |= live_in[s]
            new_in = uses[i] | (out & ~defs[i])
            live_out[i] = out
            if new_in != live_in[i]:
                live_in[i], changed = new_in, True
    return live_in, live_out


def _maybe_defined(succ: list[list[int]], defs: list[int], inputs: int) -> list[int]:
    """Forward: registers written on at least one path from the entry (or kernel inputs) before each instruction.
    A register read on some path but never written before (LLVM's `implicit-def`, an undefined loop value) is live
    in the backwards sense all the way up to the entry; it only holds a value where it may have been written."""
    n = len(defs)
    avail = [0] * n
    if n:
        avail[0] = inputs
    changed = True
    while changed:
        changed = False
        for i in range(n):
            out = avail[i] | defs[i]
            for s in succ[i]:
                if out & ~avail[s]:
                    avail[s] |= out
                    changed = True
    return avail


def _per_instruction(program: Program, file: str, inputs: int, succ) -> tuple[list[int], list[int], list[int]]:
    n = len(program.instructions)
    defs = [_mask(ins.defs, file) for ins in program.instructions]
    uses = [_mask(ins.uses, file) for ins in program.instructions]
    live_in, live_out = _backward(succ, defs, uses)
    avail = _maybe_defined(succ, defs, inputs)
    for i in range(n):
        live_in[i] &= avail[i]
        live_out[i] &= avail[i] | defs[i]
    pressure = [max(bin(live_in[i]).count("1"), bin(live_out[i] | defs[i]).count("1")) for i in range(n)]
    return live_in, live_out, pressure


def _peak(program: Program, pressure: list[int]) -> tuple[int, int, str | None]:
    if not pressure:
        return 0, -1, None
    peak = max(pressure)
    index = pressure.index(peak)
    line = None
    for i in range(index, -1, -1):   # nearest preceding line information (LLVM writes .loc only on changes)
        line = program.instructions[i].source_line
        if line:
            break
    return peak, index, line


def liveness(program: Program, *, input_vgprs: int = INPUT_VGPRS, input_sgprs: int = INPUT_SGPRS) -> Liveness:
    """Live registers at every instruction. input_vgprs/input_sgprs: how many of v0.. / s0.. hold values at the
    kernel's start (the work-item ids; user and system SGPRs)."""
    succ = _successors(program)
    v_in, v_out, v_p = _per_instruction(program, "vgpr", (1 << input_vgprs) - 1, succ)
    s_in, s_out, s_p = _per_instruction(program, "sgpr", (1 << input_sgprs) - 1, succ)
    vpeak, vidx, vline = _peak(program, v_p)
    speak, sidx, sline = _peak(program, s_p)
    return Liveness(kernel=program.kernel, vgpr_in=tuple(v_in), vgpr_out=tuple(v_out), sgpr_in=tuple(s_in),
                    sgpr_out=tuple(s_out), live_vgprs=tuple(v_p), live_sgprs=tuple(s_p), peak_vgprs=vpeak,
                    peak_vgpr_index=vidx, peak_sgprs=speak, peak_sgpr_index=sidx, peak_vgpr_source_line=vline,
                    peak_sgpr_source_line=sline)
