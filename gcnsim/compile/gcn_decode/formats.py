"""GFX6/GFX7 instruction formats: which format a first dword belongs to, and where its opcode field is.

Bit layouts are the "Microcode Formats" chapter of AMD's Southern Islands (GFX6) and Sea Islands (GFX7) ISA
reference guides; llvm-mc's encodings (generate.py, tests/test_gcn_decode.py) confirm them.
"""
from __future__ import annotations

# (format, value of the identifying top bits, how many top bits) in match order: longer prefixes first.
_PREFIXES = (
    ("SOP1", 0b101111101, 9), ("SOPC", 0b101111110, 9), ("SOPP", 0b101111111, 9),
    ("VOP1", 0b0111111, 7), ("VOPC", 0b0111110, 7),
    ("VOP3", 0b110100, 6), ("VINTRP", 0b110010, 6), ("DS", 0b110110, 6), ("FLAT", 0b110111, 6),
    ("MUBUF", 0b111000, 6), ("MTBUF", 0b111010, 6), ("MIMG", 0b111100, 6), ("EXP", 0b111110, 6),
    ("SMRD", 0b11000, 5), ("SOPK", 0b1011, 4), ("SOP2", 0b10, 2), ("VOP2", 0b0, 1),
)

# format -> (low bit, width) of the opcode field in the first dword
OPCODE_FIELD = {
    "SOP2": (23, 7), "SOPK": (23, 5), "SOP1": (8, 8), "SOPC": (16, 7), "SOPP": (16, 7), "SMRD": (22, 5),
    "VOP2": (25, 6), "VOP1": (9, 8), "VOPC": (17, 8), "VOP3": (17, 9), "VINTRP": (16, 2), "DS": (18, 8),
    "FLAT": (18, 7), "MUBUF": (18, 7), "MTBUF": (16, 3), "MIMG": (18, 7), "EXP": (0, 0),
}

# Formats whose instructions take a second dword of their own (not counting a literal constant).
TWO_DWORD = {"VOP3", "DS", "FLAT", "MUBUF", "MTBUF", "MIMG", "EXP"}


def classify(word: int) -> str:
    for name, value, bits in _PREFIXES:
        if (word >> (32 - bits)) == value:
            return name
    raise ValueError(f"0x{word:08x}: no GFX6/7 format")


def bits(word: int, low: int, width: int) -> int:
    return (word >> low) & ((1 << width) - 1)


def opcode_of(fmt: str, word: int) -> int:
    low, width = OPCODE_FIELD[fmt]
    return bits(word, low, width)


# format -> operand field name -> (dword, low bit, width, register file of an 8-bit/7-bit field).
# 9-bit "src" fields address everything (SGPRs, VCC, EXEC, M0, inline constants, literal, VGPRs as 256+n).
FIELDS = {
    "SOP2": {"sdst": (0, 16, 7, "s"), "ssrc0": (0, 0, 8, "src"), "ssrc1": (0, 8, 8, "src")},
    "SOP1": {"sdst": (0, 16, 7, "s"), "ssrc0": (0, 0, 8, "src")},
    "SOPC": {"ssrc0": (0, 0, 8, "src"), "ssrc1": (0, 8, 8, "src")},
    "SOPK": {"sdst": (0, 16, 7, "s")},
    "SOPP": {},
    "SMRD": {"sdst": (0, 15, 7, "s"), "sbase": (0, 9, 6, "s2")},
    "VOP2": {"vdst": (0, 17, 8, "v"), "src0": (0, 0, 9, "src"), "vsrc1": (0, 9, 8, "v")},
    "VOP1": {"vdst": (0, 17, 8, "v"), "src0": (0, 0, 9, "src")},
    "VOPC": {"src0": (0, 0, 9, "src"), "vsrc1": (0, 9, 8, "v")},
    "VOP3": {"vdst": (0, 0, 8, "v"), "sdst": (0, 8, 7, "s"), "src0": (1, 0, 9, "src"), "src1": (1, 9, 9, "src"),
             "src2": (1, 18, 9, "src")},
    "DS": {"addr": (1, 0, 8, "v"), "data0": (1, 8, 8, "v"), "data1": (1, 16, 8, "v"), "vdst": (1, 24, 8, "v")},
    "MUBUF": {"vaddr": (1, 0, 8, "v"), "vdata": (1, 8, 8, "v"), "srsrc": (1, 16, 5, "s4"), "soffset": (1, 24, 8, "src")},
    "MTBUF": {"vaddr": (1, 0, 8, "v"), "vdata": (1, 8, 8, "v"), "srsrc": (1, 16, 5, "s4"), "soffset": (1, 24, 8, "src")},
    "MIMG": {"vaddr": (1, 0, 8, "v"), "vdata": (1, 8, 8, "v"), "srsrc": (1, 16, 5, "s4"), "ssamp": (1, 21, 5, "s4")},
    "FLAT": {"addr": (1, 0, 8, "v"), "data": (1, 8, 8, "v"), "vdst": (1, 24, 8, "v")},
}


def field(words: list[int], fmt: str, name: str) -> int:
    dword, low, width, _ = FIELDS[fmt][name]
    return bits(words[dword], low, width)


def register_in_field(words: list[int], fmt: str, name: str) -> tuple[str, int] | None:
    """(register file 's'/'v', index) a field names, or None for a constant/special operand."""
    dword, low, width, kind = FIELDS[fmt][name]
    value = bits(words[dword], low, width)
    if kind == "v":
        return ("v", value)
    if kind == "s":
        return ("s", value) if value < 104 else None
    if kind == "s2":
        return ("s", value * 2)
    if kind == "s4":
        return ("s", value * 4)
    if value >= 256:
        return ("v", value - 256)
    return ("s", value) if value < 104 else None
