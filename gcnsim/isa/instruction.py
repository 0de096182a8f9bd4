"""The parsed program: the contract between the ISA parser, the liveness analysis, the emulator and the timing
model. Records are frozen; the parser builds them from GCN assembly text (LLVM or ACO syntax)."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping


@dataclass(frozen=True)
class Operand:
    """One operand as written. kind is one of:
    "sgpr" | "vgpr" | "ttmp" (index, count: s[4:7] -> index 4, count 4),
    "special" (name: vcc, vcc_lo, vcc_hi, exec, exec_lo, exec_hi, m0, scc, flat_scratch, ..., count in dwords),
    "inline" (value: an inline constant, int or float as written), "literal" (value: the 32-bit pattern, int;
    a relocated address such as `table@rel32@lo+4` is a literal with value 0 and that text in name),
    "imm" (value: an instruction field that is not a source: SOPK/SOPP simm16, the SMRD/SMEM offset),
    "label" (name), "off" (the `off` keyword of FLAT/GLOBAL/MUBUF), "other" (name: anything else, e.g. hwreg(...)).
    neg/abs/sext are the VOP3/SDWA input modifiers written on this operand."""
    kind: str
    index: int = 0
    count: int = 1
    value: int | float | None = None
    name: str = ""
    neg: bool = False
    abs: bool = False
    sext: bool = False

    def registers(self) -> tuple[tuple[str, int], ...]:
        """(file, index) of every 32-bit register this operand touches, e.g. (("vgpr", 4), ("vgpr", 5))."""
        if self.kind in ("sgpr", "vgpr", "ttmp"):
            return tuple((self.kind, self.index + i) for i in range(self.count))
        return ()


@dataclass(frozen=True)
class Instruction:
    index: int                         # position in Program.instructions
    line: int                          # 1-based line in CompiledKernel.isa_text
    text: str                          # the line as written (without comments)
    opcode: str                        # e.g. "v_mac_f32", "s_waitcnt", "buffer_load_dword"
    encoding: str                      # SOP1 SOP2 SOPK SOPC SOPP SMRD SMEM VOP1 VOP2 VOPC VOP3 VOP3B VOP3P VINTRP
                                       # SDWA DPP DS MUBUF MTBUF MIMG FLAT GLOBAL SCRATCH EXP (as encoded /
                                       # implied by suffix)
    unit: str                          # class: salu valu valu_trans valu_dp valu_int_mul smem vmem_load vmem_store
                                       # vmem_atomic mimg lds gds export branch waitcnt barrier nop endpgm message
    operands: tuple[Operand, ...]      # in written order (destination(s) first where the syntax has them)
    defs: tuple[tuple[str, int], ...]  # registers written ("sgpr"/"vgpr", index), from the opcode table
    uses: tuple[tuple[str, int], ...]  # registers read, from the opcode table. Only the sgpr/vgpr/ttmp files;
                                       # implicit vcc/exec/m0/scc reads and writes are named in
                                       # modifiers["implicit_uses"] / modifiers["implicit_defs"]
    modifiers: Mapping[str, object] = field(default_factory=dict)
    # e.g. offset=16, offset0/offset1, glc/slc/tfe/lds/offen/idxen/addr64/gds: True, dmask=0xf, unorm, da,
    # clamp/omod, "e32"/"e64" (written suffix), vmcnt/lgkmcnt/expcnt (s_waitcnt), sdwa selectors, dpp ...
    # also "special_defs"/"special_uses" (every special register written/read, explicit or implicit) and
    # "encoding_dwords" when the text carries the encoding words (docs/isa.md)
    branch_target: str | None = None   # label for s_branch / s_cbranch_* / s_cbranch_execz ...
    size_bytes: int = 4                # encoded size (4, 8 or 12 with a literal)
    address: int = 0                   # byte offset from the kernel start (sum of size_bytes before it)
    source_line: str | None = None     # "file.cl:42" when compiled with -g


@dataclass(frozen=True)
class BasicBlock:
    index: int
    label: str | None                  # the label that starts it, if any
    start: int                         # first instruction index
    end: int                           # one past the last instruction index
    successors: tuple[int, ...] = ()   # block indices


@dataclass(frozen=True)
class Program:
    kernel: str
    instructions: tuple[Instruction, ...]
    labels: Mapping[str, int]          # label -> instruction index it precedes
    blocks: tuple[BasicBlock, ...] = ()
    generation: str = ""               # "gfx6" | "gfx7" | "gfx8" | "gfx9"
