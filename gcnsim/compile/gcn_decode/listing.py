"""RADV's disassembly listings (ACO's and RADV-LLVM's, every generation) -> the syntax gcnsim.isa reads.

Fixes, each seen in real RADV 22.3 output: RADV-LLVM defines labels `BB0_2:` but branches to `.LBB0_2`; ACO
appends constant data as `/* constant data */` + `[000032] <words>` lines; ACO (GFX8+) folds runs of identical
instructions into `(then repeated N times)`. Encodings stay as `;` comments.
"""
from __future__ import annotations

import re

_LOCAL_LABEL_USE = re.compile(r"(?<=[\s,])\.L(BB\d+_\d+)\b")
_REPEATED = re.compile(r"^\s*\(then repeated (\d+) times\)\s*$")
_ACO_DATA = re.compile(r"^\[(\d+)\]((?:\s+[0-9a-f]{8})+)\s*$")


def _clean_line(line: str) -> str:
    """ACO appends constant data as `/* constant data */` and `[000032] 41100000 ...` lines: they become a `;`
    comment and `.long` directives (the data follows the code; s_getpc_b64-relative loads read it)."""
    line = _LOCAL_LABEL_USE.sub(r"\1", line.rstrip())
    if line.strip() == "/* constant data */":
        return "; constant data (ACO), placed right after the code:"
    data = _ACO_DATA.match(line)
    if data:
        return f"\t.long {', '.join('0x' + w for w in data.group(2).split())}   ; byte {int(data.group(1))}"
    return line


def clean_assembly(text: str) -> str:
    """RADV's text, minus blank trailing lines; encodings stay as `;` comments. RADV's LLVM text defines labels
    as `BB0_2:` but branches to `.LBB0_2`: the branches are renamed to the labels as printed."""
    lines: list[str] = []
    for line in text.splitlines():
        repeat = _REPEATED.match(line)
        if repeat and lines:   # ACO (GFX8+) folds runs of identical instructions: unfold them for the parser
            lines += [lines[-1]] * int(repeat.group(1))
        else:
            lines.append(_clean_line(line))
    while lines and not lines[-1]:
        lines.pop()
    return "\n".join(lines) + "\n" if lines else ""
