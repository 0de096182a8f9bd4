"""VALU: what a vector ALU op costs on a chip (cycles on its SIMD16, the 64-bit fetch-block penalty) and how many
FP32 flops it does per active lane. The VALU issue itself (one op per SIMD at a time) is in the sequencer."""
from __future__ import annotations

from ..isa.instruction import Instruction
from .spec import TimingSpec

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


def valu_cycles(inst: Instruction, spec: TimingSpec) -> int:
    if inst.unit == "valu_dp":
        return spec.fp64_cycles
    if inst.unit in ("valu_trans", "valu_int_mul"):
        return spec.quarter_rate_cycles
    if _base_opcode(inst.opcode) == "v_fma_f32" and not spec.fma_full_rate:
        return spec.quarter_rate_cycles   # ACO: fast FMA only on Tahiti, Hawaii, Carrizo, GFX9+
    return spec.valu_cycles


def fetch_penalty(inst: Instruction, busy: int, spec: TimingSpec) -> int:
    """CLRX GcnTimings (GCN 1.0/1.1): a 2-dword instruction not within the first 3 dwords of its 32-byte fetch block
    costs one penalty, unless the instruction itself runs longer than the issue period (it hides the fetch)."""
    if spec.long_instruction_penalty_cycles <= 0 or inst.size_bytes < 8 or busy > spec.issue_period_cycles:
        return 0
    first_dword = (inst.address % spec.fetch_block_bytes) // 4
    last_dword = first_dword + inst.size_bytes // 4 - 1
    return spec.long_instruction_penalty_cycles if last_dword > 2 else 0
