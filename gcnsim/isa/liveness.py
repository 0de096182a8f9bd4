"""Live-register analysis: iterative backwards dataflow over the CFG, per register file.

Approximation (docs/isa.md): GCN VGPRs are per lane, and a VGPR written while EXEC is partial keeps the old value in
the inactive lanes. We treat every write as a full definition (it kills the older value), as register allocators
for GCN do for counting; a value that really survives a partial write stays live anyway when the CFG has the
EXEC-skip edge (s_cbranch_execz) around the write, which LLVM and ACO emit for all but very short blocks."""
from __future__ import annotations

from dataclasses import dataclass

from gcnsim.isa.cfg import predecessors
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


def _block_dataflow(program: Program, defs: list[int], uses: list[int]) -> list[int]:
    """Live-out mask of every block (one register file), iterated to a fixed point."""
    blocks = program.blocks
    preds = predecessors(blocks)
    gen, kill = [], []
    for blk in blocks:
        g = k = 0
        for i in range(blk.end - 1, blk.start - 1, -1):
            g = (g & ~defs[i]) | uses[i]
            k |= defs[i]
        gen.append(g)
        kill.append(k)
    live_in = [0] * len(blocks)
    live_out = [0] * len(blocks)
    work = list(range(len(blocks) - 1, -1, -1))
    queued = set(work)
    while work:
        b = work.pop()
        queued.discard(b)
        out = 0
        for s in blocks[b].successors:
            out |= live_in[s]
        live_out[b] = out
        new_in = gen[b] | (out & ~kill[b])
        if new_in != live_in[b]:
            live_in[b] = new_in
            for p in preds[b]:
                if p not in queued:
                    queued.add(p)
                    work.append(p)
    return live_out


def _maybe_defined(program: Program, defs: list[int], inputs: int) -> list[int]:
    """Forward dataflow: registers written on at least one path from the entry (or kernel inputs), per block entry.
    A register read on some path but never written before (LLVM's `implicit-def`, an undefined loop value) is live
    in the backwards sense all the way up to the entry; it only holds a value where it may have been written."""
    blocks = program.blocks
    preds = predecessors(blocks)
    out = [0] * len(blocks)
    block_defs = [0] * len(blocks)
    for blk in blocks:
        for i in range(blk.start, blk.end):
            block_defs[blk.index] |= defs[i]
    avail_in = [0] * len(blocks)
    changed = True
    while changed:
        changed = False
        for blk in blocks:
            a = inputs if blk.index == 0 else 0
            for p in preds[blk.index]:
                a |= out[p]
            new_out = a | block_defs[blk.index]
            if new_out != out[blk.index] or a != avail_in[blk.index]:
                out[blk.index], avail_in[blk.index], changed = new_out, a, True
    return avail_in


def _per_instruction(program: Program, file: str, inputs: int) -> tuple[list[int], list[int], list[int]]:
    n = len(program.instructions)
    defs = [_mask(ins.defs, file) for ins in program.instructions]
    uses = [_mask(ins.uses, file) for ins in program.instructions]
    block_out = _block_dataflow(program, defs, uses)
    avail_in = _maybe_defined(program, defs, inputs)
    live_in, live_out = [0] * n, [0] * n
    for blk in program.blocks:
        live = block_out[blk.index]
        for i in range(blk.end - 1, blk.start - 1, -1):
            live_out[i] = live
            live = (live & ~defs[i]) | uses[i]
            live_in[i] = live
        avail = avail_in[blk.index]
        for i in range(blk.start, blk.end):
            live_in[i] &= avail
            avail |= defs[i]
            live_out[i] &= avail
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
    v_in, v_out, v_p = _per_instruction(program, "vgpr", (1 << input_vgprs) - 1)
    s_in, s_out, s_p = _per_instruction(program, "sgpr", (1 << input_sgprs) - 1)
    vpeak, vidx, vline = _peak(program, v_p)
    speak, sidx, sline = _peak(program, s_p)
    return Liveness(kernel=program.kernel, vgpr_in=tuple(v_in), vgpr_out=tuple(v_out), sgpr_in=tuple(s_in),
                    sgpr_out=tuple(s_out), live_vgprs=tuple(v_p), live_sgprs=tuple(s_p), peak_vgprs=vpeak,
                    peak_vgpr_index=vidx, peak_sgprs=speak, peak_sgpr_index=sidx, peak_vgpr_source_line=vline,
                    peak_sgpr_source_line=sline)
