"""The annotated listing: every instruction with its live VGPR/SGPR counts and a pressure bar, the peak marked
(Radeon GPU Analyzer's live-register view, as text)."""
from __future__ import annotations

import math

from gcnsim.isa.instruction import Program
from gcnsim.isa.liveness import Liveness
from gcnsim.isa.sgprs import sgpr_breakdown

BAR_CHARS = 32


def _compiler_note(live: Liveness, vgprs: int | None) -> list[str]:
    if vgprs is None:
        return []
    gap = vgprs - live.peak_vgprs
    if gap <= 0:
        return [f"; the compiler uses {vgprs} VGPRs: the peak fills them"]
    return [f"; the compiler uses {vgprs} VGPRs, {gap} more than are ever live at once (allocation slack: "
            f"tuples need contiguous registers, and the allocator does not pack below its occupancy target)"]


def _header(program: Program, live: Liveness) -> list[str]:
    code_bytes = sum(ins.size_bytes for ins in program.instructions)
    vline = f" ({live.peak_vgpr_source_line})" if live.peak_vgpr_source_line else ""
    sline = f" ({live.peak_sgpr_source_line})" if live.peak_sgpr_source_line else ""
    vaddr = program.instructions[live.peak_vgpr_index].address if live.peak_vgpr_index >= 0 else 0
    saddr = program.instructions[live.peak_sgpr_index].address if live.peak_sgpr_index >= 0 else 0
    return [
        f"; kernel {program.kernel} ({program.generation}): {len(program.instructions)} instructions, "
        f"{code_bytes} bytes, {len(program.blocks)} basic blocks",
        f"; peak live VGPRs {live.peak_vgprs} at 0x{vaddr:04x}{vline}; "
        f"peak live SGPRs {live.peak_sgprs} at 0x{saddr:04x}{sline}",
        f"; SGPRs {sgpr_breakdown(program, live).summary()}",
        "; the worst spot sets the register allocation (and so the occupancy) of the whole kernel",
        f";   addr  VGPR SGPR  {'live VGPRs':<{BAR_CHARS + 2}}  instruction",
    ]


def _bar(count: int, scale: int) -> str:
    filled = math.ceil(count / scale) if count else 0
    return "|" + "#" * filled + " " * (BAR_CHARS - filled) + "|"


def render_listing(program: Program, liveness: Liveness, *, compiler_vgprs: int | None = None) -> str:
    """The listing as text, one line per instruction plus block labels; peaks marked '<- peak'.
    compiler_vgprs: the compiler's own VGPR count (CompiledKernel.vgprs), to show the allocation slack."""
    scale = max(1, math.ceil(liveness.peak_vgprs / BAR_CHARS))
    block_label = {blk.start: blk.label for blk in program.blocks if blk.label}
    width = max((len(ins.text) for ins in program.instructions), default=0)
    lines = _header(program, liveness)
    lines[2:2] = _compiler_note(liveness, compiler_vgprs)
    last_source = None
    for ins in program.instructions:
        if ins.index in block_label:
            lines.append(f"{block_label[ins.index]}:")
        v, s = liveness.live_vgprs[ins.index], liveness.live_sgprs[ins.index]
        row = f"  0x{ins.address:04x}  {v:4d} {s:4d}  {_bar(v, scale)}  {ins.text:<{width}}"
        notes = []
        if ins.source_line and ins.source_line != last_source:
            notes.append(ins.source_line)
            last_source = ins.source_line
        if v == liveness.peak_vgprs and v:
            notes.append("<- peak VGPRs")
        if s == liveness.peak_sgprs and s and ins.index == liveness.peak_sgpr_index:
            notes.append("<- peak SGPRs")
        lines.append((row + "  ; " + ", ".join(notes)) if notes else row.rstrip())
    if scale > 1:
        lines.append(f"; bar: one '#' per {scale} VGPRs")
    return "\n".join(lines) + "\n"
