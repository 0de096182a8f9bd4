"""GFX6/GFX7 machine code -> LLVM-syntax assembly text, one instruction at a time.

The opcode tables (gfx6.json, gfx7.json) come from LLVM's assembler (generate.py): for each (format, opcode)
they give the mnemonic as LLVM prints it and, per operand, the encoding field and register width. This module
only reads fields and spells operands; format-specific details (waitcnt, branch targets, buffer and image flags)
are handled here. Anything not in the tables raises DecodeError: the caller then falls back to other ISA text.
"""
from __future__ import annotations

import functools
import json
from dataclasses import dataclass
from pathlib import Path

from gcnsim.compile.gcn_decode.formats import TWO_DWORD, bits, classify, field, opcode_of

HERE = Path(__file__).parent
LITERAL = 255
_SPECIAL = {106: ("vcc_lo", "vcc"), 107: ("vcc_hi", None), 104: ("flat_scratch_lo", "flat_scratch"),
            105: ("flat_scratch_hi", None), 108: ("tba_lo", "tba"), 109: ("tba_hi", None), 110: ("tma_lo", "tma"),
            111: ("tma_hi", None), 124: ("m0", None), 126: ("exec_lo", "exec"), 127: ("exec_hi", None),
            251: ("vccz", None), 252: ("execz", None), 253: ("scc", None), 254: ("src_lds_direct", None)}
_FLOATS = {240: "0.5", 241: "-0.5", 242: "1.0", 243: "-1.0", 244: "2.0", 245: "-2.0", 246: "4.0", 247: "-4.0"}
_OMOD = {1: " mul:2", 2: " mul:4", 3: " div:2"}


class DecodeError(ValueError):
    """Bytes the decoder cannot spell (unknown opcode, unsupported format)."""


@dataclass(frozen=True)
class ImageHints:
    """Base address counts for MIMG, which GFX6/7 encodings do not carry: coordinates of the sampled images
    (image_sample*, image_gather4*) and of the loaded/stored ones (image_load*, image_store*, atomics).
    The RADV worker passes them from SPIR-V reflection when all images of a kind agree; 2D otherwise."""
    sample_coords: int = 2
    load_coords: int = 2


@dataclass(frozen=True)
class Decoded:
    offset_bytes: int
    words: tuple[int, ...]
    text: str


@functools.lru_cache(maxsize=None)
def table(generation: str) -> dict[tuple[str, int], dict]:
    entries = json.loads((HERE / f"{generation}.json").read_text())
    found = {(e["format"], e["opcode"]): e for e in entries}
    for e in found.values():
        if e["name"] == "v_writelane_b32" and e["format"] == "VOP2":   # lane select sits in vsrc1 as an SGPR
            e["operands"] = [["vdst", "v", 1], ["src0", "s", 1], ["vsrc1", "s", 1]]
    return found


def _range(prefix: str, index: int, width: int) -> str:
    return f"{prefix}{index}" if width == 1 else f"{prefix}[{index}:{index + width - 1}]"


def source(value: int, width: int, literal: int | None = None) -> str:
    """A 9-bit source operand (also used for 7/8-bit scalar fields) at `width` dwords."""
    if value >= 256:
        return _range("v", value - 256, width)
    if value < 104:
        return _range("s", value, width)
    if 112 <= value <= 123:
        return _range("ttmp", value - 112, width)
    if value in _SPECIAL:
        single, pair = _SPECIAL[value]
        return pair if width == 2 and pair else single
    if value == 128:
        return "0"
    if 129 <= value <= 192:
        return str(value - 128)
    if 193 <= value <= 208:
        return str(192 - value)
    if value in _FLOATS:
        return _FLOATS[value]
    if value == LITERAL:
        if literal is None:
            raise DecodeError("literal constant missing")
        return f"0x{literal:x}"
    raise DecodeError(f"operand value {value} has no meaning on GFX6/7")


def _operand(words: list[int], fmt: str, spec: list, literal: int | None) -> str:
    name, kind = spec[0], spec[1]
    if name is None:
        return kind if kind in ("vcc", "off") else (f"0x{literal:x}" if literal is not None else kind)
    width = spec[2]
    value = field(words, fmt, name)
    if name in ("sbase",):
        return _range("s", value * 2, width)
    if name in ("srsrc", "ssamp"):
        return _range("s", value * 4, width)
    if fmt in ("VOP1", "VOP2", "VOPC", "VOP3", "DS", "MUBUF", "MTBUF", "MIMG", "FLAT") and name in (
            "vdst", "vsrc1", "addr", "data0", "data1", "vaddr", "vdata", "data"):
        return _range("v", value, width) if kind == "v" else source(value, width)
    return source(value, width, literal)


def _needs_literal(fmt: str, words: list[int], entry: dict) -> bool:
    if entry["words"] > (2 if fmt in TWO_DWORD else 1):
        return True   # v_madmk/v_madak and s_setreg_imm32: a literal always follows
    if fmt in ("SOP2", "SOPC"):
        return LITERAL in (bits(words[0], 0, 8), bits(words[0], 8, 8))
    if fmt in ("SOP1", "VOP1", "VOP2", "VOPC"):
        return bits(words[0], 0, 9 if fmt.startswith("VOP") else 8) == LITERAL
    if fmt == "SMRD":
        return bits(words[0], 8, 1) == 0 and bits(words[0], 0, 8) == LITERAL
    return False


def decode_one(code: list[int], pos: int, generation: str, hints: ImageHints = ImageHints()) -> Decoded:
    fmt = classify(code[pos])
    entry = table(generation).get((fmt, opcode_of(fmt, code[pos])))
    if entry is None:
        raise DecodeError(f"offset 0x{pos * 4:x}: {fmt} opcode {opcode_of(fmt, code[pos])} unknown on {generation}")
    size = 2 if fmt in TWO_DWORD else 1
    words = code[pos:pos + size]
    literal = None
    if _needs_literal(fmt, words, entry):
        literal = code[pos + size] if pos + size < len(code) else None
        size += 1
    if len(code) < pos + size:
        raise DecodeError(f"offset 0x{pos * 4:x}: instruction runs past the end of the code")
    if fmt == "MIMG":
        text = _mimg(entry, code[pos:pos + size], hints)
    else:
        text = _FORMATTERS.get(fmt, _generic)(entry, code[pos:pos + size], pos, literal)
    return Decoded(offset_bytes=pos * 4, words=tuple(code[pos:pos + size]), text=text)


def decode(code: list[int], generation: str, hints: ImageHints = ImageHints()) -> list[Decoded]:
    out, pos = [], 0
    while pos < len(code):
        ins = decode_one(code, pos, generation, hints)
        out.append(ins)
        pos += len(ins.words)
    return out


def _join(name: str, operands: list[str], suffix: str = "") -> str:
    return (f"{name} {', '.join(operands)}" if operands else name) + suffix


def _generic(entry: dict, words: list[int], pos: int, literal: int | None) -> str:
    fmt = entry["format"]
    return _join(entry["name"], [_operand(words, fmt, s, literal) for s in entry["operands"]])


def _sopp(entry: dict, words: list[int], pos: int, literal: int | None) -> str:
    name, simm = entry["name"], bits(words[0], 0, 16)
    if name == "s_waitcnt":
        vm, exp, lgkm = bits(simm, 0, 4), bits(simm, 4, 3), bits(simm, 8, 4)
        parts = [f"vmcnt({vm})" if vm != 15 else "", f"expcnt({exp})" if exp != 7 else "",
                 f"lgkmcnt({lgkm})" if lgkm != 15 else ""]
        parts = [p for p in parts if p] or ["vmcnt(15)", "expcnt(7)", "lgkmcnt(15)"]
        return f"{name} {' '.join(parts)}"
    if name == "s_branch" or name.startswith("s_cbranch"):
        delta = simm - 0x10000 if simm & 0x8000 else simm
        return f"{name} .L{(pos + 1 + delta) * 4}_0"   # ACO renames .L<byte offset>_0 to its block label
    if not entry["operands"]:
        return name
    return f"{name} {simm}"


def _sopk(entry: dict, words: list[int], pos: int, literal: int | None) -> str:
    name, simm = entry["name"], bits(words[0], 0, 16)
    sdst = source(bits(words[0], 16, 7), 1)
    if name in ("s_getreg_b32", "s_setreg_b32", "s_setreg_imm32_b32"):
        hwreg = f"hwreg({bits(simm, 0, 6)}, {bits(simm, 6, 5)}, {bits(simm, 11, 5) + 1})"
        if name == "s_getreg_b32":
            return f"{name} {sdst}, {hwreg}"
        return f"{name} {hwreg}, {sdst if name == 's_setreg_b32' else f'0x{literal:x}'}"
    return f"{name} {sdst}, 0x{simm:x}"


def _smrd(entry: dict, words: list[int], pos: int, literal: int | None) -> str:
    ops = [_operand(words, "SMRD", s, None) for s in entry["operands"] if s[0] is not None]
    if any(s[0] is None for s in entry["operands"]):   # the offset operand
        w = words[0]
        if bits(w, 8, 1):
            ops.append(f"0x{bits(w, 0, 8):x}")
        elif bits(w, 0, 8) == LITERAL:
            ops.append(f"0x{literal:x}")
        else:
            ops.append(source(bits(w, 0, 8), 1))
    return _join(entry["name"], ops)


def _vop3_source(words: list[int], index: int, width: int, has_abs: bool) -> str:
    text = source(field(words, "VOP3", f"src{index}"), width)
    if has_abs and bits(words[0], 8 + index, 1):
        text = f"|{text}|"
    if bits(words[1], 29 + index, 1):
        text = f"-{text}"
    return text


def _vop3(entry: dict, words: list[int], pos: int, literal: int | None) -> str:
    specs = entry["operands"]
    vop3b = any(s[0] == "sdst" for s in specs)
    ops = []
    for s in specs:
        if s[0] and s[0].startswith("src"):
            ops.append(_vop3_source(words, int(s[0][3]), s[2], not vop3b))
        else:
            ops.append(_operand(words, "VOP3", s, None))
    suffix = (" clamp" if not vop3b and bits(words[0], 11, 1) else "") + _OMOD.get(bits(words[1], 27, 2), "")
    return _join(entry["name"], ops, suffix)


def _buffer(entry: dict, words: list[int], pos: int, literal: int | None) -> str:
    w0, fmt = words[0], entry["format"]
    offen, idxen, addr64 = bits(w0, 12, 1), bits(w0, 13, 1), bits(w0, 15, 1)
    ops = []
    for s in entry["operands"]:
        if s[0] == "vaddr":
            width = 2 if (offen and idxen) or addr64 else 1
            ops.append(_range("v", field(words, fmt, "vaddr"), width) if (offen or idxen or addr64) else "off")
        elif s[0] is not None:
            ops.append(_operand(words, fmt, s, None))
    if fmt == "MTBUF":
        ops.append(f"dfmt:{bits(w0, 19, 4)}")
        ops.append(f"nfmt:{bits(w0, 23, 3)}")
    ops.append(source(field(words, fmt, "soffset"), 1))
    flags = [f for f, on in (("idxen", idxen), ("offen", offen), ("addr64", addr64)) if on]   # LLVM's order
    if bits(w0, 0, 12):
        flags.append(f"offset:{bits(w0, 0, 12)}")
    flags += [f for f, on in (("glc", bits(w0, 14, 1)), ("slc", bits(words[1], 22, 1)),
                              ("lds", fmt == "MUBUF" and bits(w0, 16, 1)), ("tfe", bits(words[1], 23, 1))) if on]
    return _join(entry["name"], ops, "".join(f" {f}" for f in flags))


def _image_addresses(name: str, da: int, hints: ImageHints) -> int:
    """MIMG has no address-count field on GFX6/7: the resource's coordinates (hints) plus the opcode's extra
    operands (compare, offset, bias, LOD or mip level, derivatives) plus the layer/face when `da` is set."""
    if name.startswith("image_get_resinfo"):
        return 1
    sampled = name.startswith(("image_sample", "image_gather4"))
    coords = hints.sample_coords if sampled else hints.load_coords
    tagged = name + "_"
    extra = sum(1 for tag in ("_c_", "_o_", "_b_", "_l_", "_cl_") if tag in tagged) + (1 if name.endswith("_mip") else 0)
    extra += 2 * coords if ("_d_" in tagged or "_cd" in name) else 0
    return coords + extra + da


def _mimg(entry: dict, words: list[int], hints: ImageHints) -> str:
    w0, name = words[0], entry["name"]
    dmask, tfe, da, r128 = bits(w0, 8, 4), bits(w0, 16, 1), bits(w0, 14, 1), bits(w0, 15, 1)
    data_width = (4 if "gather4" in name else max(bin(dmask).count("1"), 1)) + tfe
    if "atomic" in name:
        data_width = entry["operands"][0][2]
    ops = [_range("v", field(words, "MIMG", "vdata"), data_width),
           _range("v", field(words, "MIMG", "vaddr"), _image_addresses(name, da, hints)),
           _range("s", field(words, "MIMG", "srsrc") * 4, 4 if r128 else 8)]
    if any(s[0] == "ssamp" for s in entry["operands"]):
        ops.append(_range("s", field(words, "MIMG", "ssamp") * 4, 4))
    flags = [f"dmask:0x{dmask:x}"] if dmask else []
    flags += [f for f, on in (("unorm", bits(w0, 12, 1)), ("glc", bits(w0, 13, 1)), ("slc", bits(w0, 25, 1)),
                              ("r128", r128), ("tfe", tfe), ("lwe", bits(w0, 17, 1)), ("da", da)) if on]
    return _join(name, ops, "".join(f" {f}" for f in flags))


def _ds(entry: dict, words: list[int], pos: int, literal: int | None) -> str:
    name = entry["name"]
    ops = [_operand(words, "DS", s, None) for s in entry["operands"] if s[0] is not None]
    off0, off1 = bits(words[0], 0, 8), bits(words[0], 8, 8)
    if "2" in name.split("_")[1] and ("read2" in name or "write2" in name or "wrxchg2" in name):
        suffix = (f" offset0:{off0}" if off0 else "") + (f" offset1:{off1}" if off1 else "")
    else:
        offset = off1 << 8 | off0
        suffix = f" offset:{offset}" if offset else ""
    return _join(name, ops, suffix + (" gds" if bits(words[0], 17, 1) else ""))


def _flat(entry: dict, words: list[int], pos: int, literal: int | None) -> str:
    specs = [s for s in entry["operands"] if s[0] is not None]
    ops = [_operand(words, "FLAT", s, None) for s in specs]
    if "atomic" in entry["name"] and bits(words[0], 16, 1) and not any(s[0] == "vdst" for s in specs):
        data = next((s[2] for s in specs if s[0] == "data"), 1)   # glc: the pre-op value comes back in vdst
        width = data // 2 if "cmpswap" in entry["name"] else data
        ops.insert(0, _range("v", field(words, "FLAT", "vdst"), max(width, 1)))
    flags = [f for f, on in (("glc", bits(words[0], 16, 1)), ("slc", bits(words[0], 17, 1)),
                             ("tfe", bits(words[1], 23, 1))) if on]
    return _join(entry["name"], ops, "".join(f" {f}" for f in flags))


_FORMATTERS = {"SOPP": _sopp, "SOPK": _sopk, "SMRD": _smrd, "VOP3": _vop3, "MUBUF": _buffer, "MTBUF": _buffer,
               "DS": _ds, "FLAT": _flat}
