"""What each instruction of a Program costs on one chip: its issue kind, the cycles it keeps its unit busy, its
s_waitcnt thresholds and its register reads/writes. What an instruction *is* comes from the parser (Instruction.unit)
and the opcode table (gcnsim.isa.op_info: FP32 flops, the FMA flag); what it *costs* is decided here from the spec, once per program, into flat lists the sequencer indexes by pc.

GCN is an in-order machine: a wave issues its instructions in program order, one per issue opportunity."""
from __future__ import annotations

from dataclasses import dataclass

from ..isa.instruction import Program
from ..isa.optable import op_info
from .salu import wait_cycles
from .spec import TimingSpec
from .valu import fetch_penalty, valu_cycles

# Issue kinds: one instruction of each kind per SIMD issue opportunity, each from a different wave.
VALU, SCALAR, VMEM, LDS, EXPORT, BRANCH, INTERNAL = 1, 2, 4, 8, 16, 32, 0
KIND_NAMES = {VALU: "valu", SCALAR: "salu", VMEM: "vmem", LDS: "lds", EXPORT: "export", BRANCH: "branch",
              INTERNAL: "internal"}

# Operation classes the sequencer dispatches on (small ints: cheap comparisons in the hot loop).
(OP_VALU, OP_SALU, OP_SMEM, OP_VLOAD, OP_VSTORE, OP_VATOMIC, OP_LDS, OP_GDS, OP_EXPORT, OP_BRANCH, OP_WAITCNT,
 OP_BARRIER, OP_NOP, OP_SLEEP, OP_ENDPGM, OP_MESSAGE) = range(16)

_UNIT_TO_OP = {
    "valu": OP_VALU, "valu_trans": OP_VALU, "valu_dp": OP_VALU, "valu_int_mul": OP_VALU,
    "salu": OP_SALU, "smem": OP_SMEM, "vmem_load": OP_VLOAD, "mimg": OP_VLOAD, "vmem_store": OP_VSTORE,
    "vmem_atomic": OP_VATOMIC, "lds": OP_LDS, "gds": OP_GDS, "export": OP_EXPORT, "branch": OP_BRANCH,
    "waitcnt": OP_WAITCNT, "barrier": OP_BARRIER, "nop": OP_NOP, "endpgm": OP_ENDPGM, "message": OP_MESSAGE,
}
_OP_TO_KIND = {OP_VALU: VALU, OP_SALU: SCALAR, OP_SMEM: SCALAR, OP_VLOAD: VMEM, OP_VSTORE: VMEM,
               OP_VATOMIC: VMEM, OP_LDS: LDS, OP_GDS: EXPORT, OP_EXPORT: EXPORT, OP_BRANCH: BRANCH,
               OP_WAITCNT: INTERNAL, OP_BARRIER: INTERNAL, OP_NOP: INTERNAL, OP_SLEEP: INTERNAL,
               OP_ENDPGM: INTERNAL, OP_MESSAGE: SCALAR}


@dataclass(frozen=True)
class CostTable:
    """Per Program instruction index: parallel tuples (the hot loop indexes them by pc)."""
    op: tuple[int, ...]
    kind: tuple[int, ...]
    busy_cycles: tuple[int, ...]      # VALU: cycles the SIMD is occupied; SALU: cadence; others: 0
    fetch_penalty: tuple[int, ...]    # extra cycles before the wave's next issue (64-bit fetch-block effect)
    vmcnt: tuple[int, ...]            # s_waitcnt thresholds (the counter max when not given)
    lgkmcnt: tuple[int, ...]
    expcnt: tuple[int, ...]
    wait_cycles: tuple[int, ...]      # s_nop / s_sleep: cycles the wave idles
    uses: tuple[frozenset, ...]       # registers read
    defs: tuple[frozenset, ...]       # registers written
    flops_per_lane: tuple[int, ...]   # FP32 flops one active lane performs (2 for mad/fma/mac, 1 for add/mul)
    icache_line: tuple[int, ...]      # instruction-cache line of the instruction (for fetch misses)
    vcc_write: tuple[bool, ...]       # a VALU instruction writing VCC (CLRX's VCC -> SALU delay starts)
    vcc_read: tuple[bool, ...]        # a SALU instruction reading VCC (it waits for that delay)


def build_cost_table(program: Program, spec: TimingSpec) -> CostTable:
    cols: dict[str, list] = {name: [] for name in CostTable.__dataclass_fields__}
    for inst in program.instructions:
        op = _UNIT_TO_OP.get(inst.unit, OP_SALU)
        wait = 0
        if op == OP_NOP or inst.opcode == "s_sleep":
            op, wait = (OP_SLEEP if inst.opcode == "s_sleep" else OP_NOP), wait_cycles(inst)
        info = op_info(program.generation, inst.opcode)    # what the op is: class, flops, FMA (opcodes.toml)
        busy = valu_cycles(inst, info, spec) if op == OP_VALU else 0
        mods = inst.modifiers
        cols["op"].append(op)
        cols["kind"].append(_OP_TO_KIND[op])
        cols["busy_cycles"].append(busy)
        cols["fetch_penalty"].append(fetch_penalty(inst, max(busy, spec.issue_period_cycles), spec))
        cols["vmcnt"].append(int(mods.get("vmcnt", spec.vmcnt_max)) if op == OP_WAITCNT else spec.vmcnt_max)
        cols["lgkmcnt"].append(int(mods.get("lgkmcnt", spec.lgkmcnt_max)) if op == OP_WAITCNT else spec.lgkmcnt_max)
        cols["expcnt"].append(int(mods.get("expcnt", spec.expcnt_max)) if op == OP_WAITCNT else spec.expcnt_max)
        cols["wait_cycles"].append(wait)
        cols["uses"].append(frozenset(inst.uses))
        cols["defs"].append(frozenset(inst.defs) if op in (OP_VALU, OP_SALU) else frozenset())
        cols["flops_per_lane"].append(info.flops_per_lane if op == OP_VALU and info is not None else 0)
        cols["icache_line"].append(inst.address // spec.line_bytes)
        cols["vcc_write"].append(op == OP_VALU and "vcc" in mods.get("special_defs", ()))
        cols["vcc_read"].append(op == OP_SALU and "vcc" in mods.get("special_uses", ()))
    return CostTable(**{name: tuple(values) for name, values in cols.items()})
