"""Operand and modifier syntax of GCN assembly (LLVM's AMDGPU spelling, which ACO's disassembly shares)."""
from __future__ import annotations

import functools
import re
import struct

from gcnsim.isa.instruction import Operand

# special registers -> size in dwords
SPECIALS = {
    "vcc": 2, "vcc_lo": 1, "vcc_hi": 1, "exec": 2, "exec_lo": 1, "exec_hi": 1, "m0": 1, "scc": 1,
    "flat_scratch": 2, "flat_scratch_lo": 1, "flat_scratch_hi": 1, "xnack_mask": 2, "xnack_mask_lo": 1,
    "xnack_mask_hi": 1, "tba": 2, "tba_lo": 1, "tba_hi": 1, "tma": 2, "tma_lo": 1, "tma_hi": 1,
    "vccz": 1, "execz": 1, "src_vccz": 1, "src_execz": 1, "src_scc": 1, "lds_direct": 1, "src_lds_direct": 1,
    "src_shared_base": 1, "src_shared_limit": 1, "src_private_base": 1, "src_private_limit": 1,
    "src_pops_exiting_wave_id": 1, "shared_base": 1, "shared_limit": 1, "private_base": 1, "private_limit": 1,
    "pops_exiting_wave_id": 1, "null": 1,
}
# inline float constants (GCN3 ISA 6.2.3); 1/(2*pi) exists from GFX8 on
INLINE_FLOATS = {0.5, -0.5, 1.0, -1.0, 2.0, -2.0, 4.0, -4.0}
INV_2PI = 0.15915494
# flag modifiers written as a bare word
FLAGS = frozenset("glc slc tfe lds offen idxen addr64 gds unorm da r128 r128 a16 d16 lwe clamp done vm compr high "
                  "dlc nv row_mirror row_half_mirror".split())
# modifiers written name:value
KEYED = frozenset("offset offset0 offset1 dmask mul div dst_sel dst_unused src0_sel src1_sel quad_perm row_mask "
                  "bank_mask bound_ctrl row_shl row_shr row_ror wave_shl wave_rol wave_shr wave_ror row_bcast "
                  "op_sel op_sel_hi neg_lo neg_hi format dfmt nfmt inst_offset vaddr".split())
_OTHER = re.compile(r"^(?:hwreg|sendmsg|swizzle|gpr_idx)\(.*\)$|^(?:mrt\d+|mrtz|pos\d|param\d+|prim)$|"
                    r"^attr\d+\.[xyzw]$|^p(?:10|20|0)$", re.I)
_REG_ONE = re.compile(r"^(s|v|ttmp)(\d+)$")
_REG_RANGE = re.compile(r"^(s|v|ttmp)\[(\d+)(?::(\d+))?\]$")
_INT = re.compile(r"^-?(?:0x[0-9a-f]+|\d+)$", re.I)
_FLOAT = re.compile(r"^-?(?:\d+\.\d*|\.\d+)(?:e[+-]?\d+)?$", re.I)
_LABEL = re.compile(r"^[A-Za-z_.$][\w.$]*$")
_RELOC = re.compile(r"^(?:[A-Za-z_.$][\w.$]*@[\w@]+(?:[+-]\d+)?|SCRATCH_RSRC_DWORD[01])$")
_FILES = {"s": "sgpr", "v": "vgpr", "ttmp": "ttmp"}
_LIMITS = {"sgpr": 106, "vgpr": 256, "ttmp": 16}


class OperandError(ValueError):
    """Raised for an unreadable operand; the parser adds the line and kernel."""


def split_top(text: str, seps: str) -> list[str]:
    """Split at any char of seps that is outside (), [] and |..|; empty pieces dropped."""
    out, depth, cur, in_abs = [], 0, [], False
    for ch in text:
        if ch in "([":
            depth += 1
        elif ch in ")]":
            depth -= 1
            if depth < 0:
                raise OperandError("unbalanced brackets")
        elif ch == "|":
            in_abs = not in_abs
        if ch in seps and depth == 0 and not in_abs:
            out.append("".join(cur))
            cur = []
        else:
            cur.append(ch)
    if depth != 0 or in_abs:
        raise OperandError("unbalanced brackets or |")
    out.append("".join(cur))
    return [p.strip() for p in out if p.strip()]


def _register(tok: str) -> Operand | None:
    m = _REG_ONE.match(tok)
    if m:
        first = last = int(m.group(2))
    else:
        m = _REG_RANGE.match(tok)
        if not m:
            return None
        first = int(m.group(2))
        last = int(m.group(3)) if m.group(3) is not None else first
    kind = _FILES[m.group(1)]
    if last < first or last >= _LIMITS[kind]:
        raise OperandError(f"register range out of bounds: {tok}")
    return Operand(kind=kind, index=first, count=last - first + 1)


def _number(tok: str, generation: str) -> Operand | None:
    if _INT.match(tok):
        neg = tok.startswith("-")
        value = int(tok.lstrip("-"), 0)
        value = -value if neg else value
        if -16 <= value <= 64:
            return Operand(kind="inline", value=value)
        if value < -(1 << 31) or value > 0xFFFFFFFF:
            raise OperandError(f"constant does not fit 32 bits: {tok}")
        return Operand(kind="literal", value=value & 0xFFFFFFFF)
    if _FLOAT.match(tok):
        value = float(tok)
        if value in INLINE_FLOATS or (generation in ("gfx8", "gfx9") and abs(value - INV_2PI) < 1e-8):
            return Operand(kind="inline", value=value)
        try:
            pattern = struct.unpack("<I", struct.pack("<f", value))[0]
        except OverflowError as exc:
            raise OperandError(f"float constant out of range: {tok}") from exc
        return Operand(kind="literal", value=pattern)
    return None


def _strip_modifiers(tok: str) -> tuple[str, bool, bool, bool]:
    """'-|v1|' -> ('v1', neg, abs, sext)."""
    neg = abs_ = sext = False
    for _ in range(3):
        if tok.startswith("neg(") and tok.endswith(")"):
            neg, tok = True, tok[4:-1].strip()
        elif tok.startswith("abs(") and tok.endswith(")"):
            abs_, tok = True, tok[4:-1].strip()
        elif tok.startswith("sext(") and tok.endswith(")"):
            sext, tok = True, tok[5:-1].strip()
        elif tok.startswith("-") and len(tok) > 1 and not (tok[1].isdigit() or tok[1] == "."):
            neg, tok = True, tok[1:].strip()
        elif len(tok) > 2 and tok.startswith("|") and tok.endswith("|"):
            abs_, tok = True, tok[1:-1].strip()
        else:
            break
    return tok, neg, abs_, sext


@functools.lru_cache(maxsize=65536)
def parse_operand(tok: str, generation: str, *, allow_label: bool, imm_field: bool = False) -> Operand:
    """One operand token. imm_field: a bare number is an instruction field (SOPK/SOPP simm16, SMRD offset)."""
    if imm_field and _INT.match(tok):
        value = int(tok.lstrip("-"), 0) * (-1 if tok.startswith("-") else 1)
        if not -(1 << 31) <= value <= 0xFFFFFFFF:
            raise OperandError(f"immediate does not fit 32 bits: {tok}")
        return Operand(kind="imm", value=value)
    core, neg, abs_, sext = _strip_modifiers(tok)
    op = _register(core)
    if op is None and core.lower() in SPECIALS:
        op = Operand(kind="special", name=core.lower(), count=SPECIALS[core.lower()])
    if op is None:
        op = _number(core, generation)
    if op is None and core == "off":
        op = Operand(kind="off", name="off")
    if op is None and _OTHER.match(core):
        op = Operand(kind="other", name=core)
    if op is None and _RELOC.match(core):
        op = Operand(kind="literal", value=0, name=core)   # relocated address: the linker fills the literal
    if op is None and allow_label and _LABEL.match(core):
        op = Operand(kind="label", name=core)
    if op is None:
        raise OperandError(f"unknown operand {tok!r}")
    if neg or abs_ or sext:
        op = Operand(kind=op.kind, index=op.index, count=op.count, value=op.value, name=op.name,
                     neg=neg, abs=abs_, sext=sext)
    return op


def swizzle_offset(text: str) -> int:
    """ds_swizzle_b32's offset:swizzle(...) macro (LLVM's AMDGPUModifierSyntax) as the 16-bit pattern: QUAD_PERM
    sets bit 15 and 2 bits per lane of the quad; the others are the bit-mask mode's and/or/xor masks of the lane
    id within 32 (bits 4:0, 9:5, 14:10)."""
    parts = [p.strip().strip('"') for p in text.split(",")]
    mode, args = parts[0].upper(), parts[1:]
    try:
        if mode == "QUAD_PERM" and len(args) == 4:
            return 0x8000 | sum((int(a, 0) & 3) << (2 * i) for i, a in enumerate(args))
        if mode == "BITMASK_PERM" and len(args) == 1 and len(args[0]) == 5:
            masks = [0, 0, 0]                                   # and, or, xor; the text's first char is bit 4
            for bit, ch in zip(range(4, -1, -1), args[0].lower()):
                and_, or_, xor = {"0": (0, 0, 0), "1": (0, 1, 0), "p": (1, 0, 0), "i": (1, 0, 1)}[ch]
                masks = [masks[0] | and_ << bit, masks[1] | or_ << bit, masks[2] | xor << bit]
            return masks[0] | masks[1] << 5 | masks[2] << 10
        size = int(args[0], 0) if args else 0
        if mode == "BROADCAST" and len(args) == 2:
            return (0x1F & ~(size - 1)) | (int(args[1], 0) << 5)
        if mode == "SWAP" and len(args) == 1:
            return 0x1F | size << 10
        if mode == "REVERSE" and len(args) == 1:
            return 0x1F | (size - 1) << 10
    except (ValueError, KeyError):
        pass
    raise OperandError(f"bad swizzle pattern swizzle({text})")


def _modifier_value(value: str) -> object:
    if _INT.match(value):
        return int(value, 0)
    if value.lower().startswith("swizzle(") and value.endswith(")"):
        return swizzle_offset(value[len("swizzle("):-1])
    if value.startswith("[") and value.endswith("]"):
        items = [v.strip() for v in value[1:-1].split(",")]
        return tuple(int(v, 0) if _INT.match(v) else v for v in items)
    if not re.match(r"^[\w.]+$", value):
        raise OperandError(f"bad modifier value {value!r}")
    return value


def parse_modifier(tok: str) -> tuple[str, object] | None:
    """'offset:16' -> ('offset', 16); 'glc' -> ('glc', True); None when tok is not a modifier."""
    low = tok.lower()
    if low in FLAGS:
        return low, True
    name, sep, value = tok.partition(":")
    if sep and name.lower() in KEYED and value:
        return name.lower(), _modifier_value(value.strip())
    return None
