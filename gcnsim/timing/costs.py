"""What each instruction of a Program costs on one chip: its issue kind, the cycles it keeps its unit busy, its
s_waitcnt thresholds and its register reads/writes. What an instruction *is* comes from the parser (Instruction.unit);
what it *costs* is decided here from the spec, once per program, into flat lists the sequencer indexes by pc.

GCN is an in-order machine: a wave issues its instructions in program order, one per issue opportunity."""
from __future__ import annotations

from dataclasses import dataclass

from ..isa.instruction import Instruction, Program
from .spec import TimingSpec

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


_FMA_LIKE = ("v_mad_f32", "v_mac_f32", "v_fma_f32", "v_madak_f32", "v_madmk_f32", "v_mac_legacy_f32",
             "v_mad_legacy_f32", "v_fmac_f32")
_ONE_FLOP = ("v_add_f32", "v_sub_f32", "v_subrev_f32", "v_mul_f32", "v_mul_legacy_f32", "v_min_f32",
             "v_max_f32")


def _base_opcode(opcode: str) -> str:
    for suffix in ("_e32", "_e64", "_sdwa", "_dpp"):
        if opcode.endswith(suffix):
            return opcode[: -len(suffix)]
    return opcode


def flops_per_lane(opcode: str) -> int:
    base = _base_opcode(opcode)
    if base in _FMA_LIKE:
        return 2
    return 1 if base in _ONE_FLOP else 0


def _valu_cycles(inst: Instruction, spec: TimingSpec) -> int:
    if inst.unit == "valu_dp":
        return spec.fp64_cycles
    if inst.unit in ("valu_trans", "valu_int_mul"):
        return spec.quarter_rate_cycles
    if _base_opcode(inst.opcode) == "v_fma_f32" and not spec.fma_full_rate:
        return spec.quarter_rate_cycles   # ACO: fast FMA only on Tahiti, Hawaii, Carrizo, GFX9+
    return spec.valu_cycles


def _fetch_penalty(inst: Instruction, busy: int, spec: TimingSpec) -> int:
    """CLRX GcnTimings (GCN 1.0/1.1): a 2-dword instruction not within the first 3 dwords of its 32-byte fetch block
    costs one penalty, unless the instruction itself runs longer than the issue period (it hides the fetch)."""
    if spec.long_instruction_penalty_cycles <= 0 or inst.size_bytes < 8 or busy > spec.issue_period_cycles:
        return 0
    first_dword = (inst.address % spec.fetch_block_bytes) // 4
    last_dword = first_dword + inst.size_bytes // 4 - 1
    return spec.long_instruction_penalty_cycles if last_dword > 2 else 0


def _operand_int(inst: Instruction, default: int) -> int:
    for operand in inst.operands:
        if operand.kind in ("inline", "literal") and isinstance(operand.value, int):
            return int(operand.value)
    return default


def _wait_cycles(inst: Instruction, spec: TimingSpec) -> tuple[int, int]:
    """(op, idle cycles) for s_nop / s_sleep: s_nop N waits N+1 wait states; s_sleep N about 64 x N clocks
    (GCN3 ISA manual, S_SLEEP)."""
    if inst.opcode == "s_sleep":
        return OP_SLEEP, 64 * max(1, _operand_int(inst, 1))
    if inst.opcode == "s_nop":
        return OP_NOP, _operand_int(inst, 0) + 1
    return OP_NOP, 0


def build_cost_table(program: Program, spec: TimingSpec) -> CostTable:
    cols: dict[str, list] = {name: [] for name in CostTable.__dataclass_fields__}
    for inst in program.instructions:
        op = _UNIT_TO_OP.get(inst.unit, OP_SALU)
        wait = 0
        if op == OP_NOP or inst.opcode == "s_sleep":
            op, wait = _wait_cycles(inst, spec)
        busy = _valu_cycles(inst, spec) if op == OP_VALU else 0
        mods = inst.modifiers
        cols["op"].append(op)
        cols["kind"].append(_OP_TO_KIND[op])
        cols["busy_cycles"].append(busy)
        cols["fetch_penalty"].append(_fetch_penalty(inst, max(busy, spec.issue_period_cycles), spec))
        cols["vmcnt"].append(int(mods.get("vmcnt", spec.vmcnt_max)) if op == OP_WAITCNT else spec.vmcnt_max)
        cols["lgkmcnt"].append(int(mods.get("lgkmcnt", spec.lgkmcnt_max)) if op == OP_WAITCNT else spec.lgkmcnt_max)
        cols["expcnt"].append(int(mods.get("expcnt", spec.expcnt_max)) if op == OP_WAITCNT else spec.expcnt_max)
        cols["wait_cycles"].append(wait)
        cols["uses"].append(frozenset(inst.uses))
        cols["defs"].append(frozenset(inst.defs) if op in (OP_VALU, OP_SALU) else frozenset())
        cols["flops_per_lane"].append(flops_per_lane(inst.opcode) if op == OP_VALU else 0)
        cols["icache_line"].append(inst.address // spec.line_bytes)
    return CostTable(**{name: tuple(values) for name, values in cols.items()})
