"""Check a decoded listing against LLVM's assembler: re-assemble the text, compare with the printed words.

Used by tests/test_gcn_decode.py and benchmarks/bench_vulkan.py on ACO's GFX6/7 listings (`; <hex words>`
after each instruction, `BBn:` labels)."""
from __future__ import annotations

import re
import subprocess

MCPU = {"gfx6": "tahiti", "gfx7": "bonaire"}
WAITCNT_FIELDS = 0xFFFF0F7F   # GFX6/7 s_waitcnt reads vmcnt[3:0] expcnt[6:4] lgkmcnt[11:8]; ACO sets other bits
_HEX = re.compile(r"(\s*[0-9a-f]{8})+\s*")
_ENCODING = re.compile(r"encoding: \[([^\]]*)\]")


def listing_rows(isa_text: str) -> tuple[list[str], list[int]]:
    """Instruction texts and the words printed beside them. Branch labels become numeric SOPP offsets, because
    llvm-mc -show-encoding leaves label fixups unresolved."""
    rows, labels, offset = [], {}, 0
    for line in isa_text.splitlines():
        text, _, hexwords = line.partition(";")
        if _HEX.fullmatch(hexwords):
            words = [int(w, 16) for w in hexwords.split()]
            rows.append((text.strip(), words, offset))
            offset += 4 * len(words)
        elif text.strip().endswith(":"):
            labels[text.strip()[:-1]] = offset
    body, printed = [], []
    for text, words, at in rows:
        name, _, target = text.partition(" ")
        if (name == "s_branch" or name.startswith("s_cbranch")) and target.strip() in labels:
            text = f"{name} {(labels[target.strip()] - at - 4) // 4 & 0xFFFF}"
        body.append(text)
        printed += words
    return body, printed


def reassemble(lines: list[str], generation: str) -> list[int]:
    """Machine words llvm-mc produces for `lines` (all in one run)."""
    out = subprocess.run(["llvm-mc-16", "-arch=amdgcn", f"-mcpu={MCPU[generation]}", "-show-encoding"],
                         input="\n".join(lines) + "\n", capture_output=True, text=True, check=True).stdout
    words = []
    for enc in _ENCODING.findall(out):
        data = [int(x, 16) for x in enc.split(",")]
        words += [int.from_bytes(bytes(data[k:k + 4]), "little") for k in range(0, len(data), 4)]
    return words


def masked(words: list[int]) -> list[int]:
    return [w & WAITCNT_FIELDS if (w >> 16) == 0xBF8C else w for w in words]


def listing_round_trips(isa_text: str, generation: str) -> tuple[bool, int]:
    """(does the listing re-assemble to its own words, how many instructions it has)."""
    body, printed = listing_rows(isa_text)
    return masked(reassemble(body, generation)) == masked(printed), len(body)
