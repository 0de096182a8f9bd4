"""Clause and bundle figures read from clang's r600 text listing (TeraScale VLIW5 code; no disassembler exists).

The listing has a CF program, then clause bodies headed `ALU clause starting at N:` / `Fetch clause starting at N:`.
In an ALU clause each line is one slot's operation; the operation whose mnemonic is followed by ` * ` is the last of
its bundle (instruction group), and a line like `2(2.802597e-45), 0(0.000000e+00)` is the bundle's literal pair,
not an operation. So:
  bundles            = ALU bundles in all ALU clauses (a clause ending without `*` closes its open bundle)
  alu_slots_filled   = ALU operations (GROUP_BARRIER and the LDS_* operations included: they take a slot)
  slots_per_bundle   = alu_slots_filled / bundles (of at most 5 on VLIW5)
"""
from __future__ import annotations

import re

_ALU_HEAD = re.compile(r"^\s*ALU clause starting at")
_FETCH_HEAD = re.compile(r"^\s*Fetch clause starting at")
_LITERALS = re.compile(r"^\s*-?\d+\(")
_OPERATION = re.compile(r"^\s*([A-Z][A-Z0-9_]*)(\s+\*)?")


def listing_statistics(isa_text: str) -> dict[str, float]:
    """alu_clauses, fetch_clauses, bundles, alu_slots_filled and slots_per_bundle of one kernel's listing."""
    alu = fetch = bundles = slots = 0
    in_alu = open_bundle = False
    for line in isa_text.splitlines():
        if _LITERALS.match(line):
            continue
        if _ALU_HEAD.match(line) or _FETCH_HEAD.match(line) or not line.startswith(("\t  ", "  ")):
            bundles += open_bundle and in_alu
            open_bundle = False
            in_alu = bool(_ALU_HEAD.match(line))
            alu += in_alu
            fetch += bool(_FETCH_HEAD.match(line))
            continue
        if not in_alu:
            continue
        op = _OPERATION.match(line)
        if op is None:
            continue
        slots += 1
        open_bundle = True
        if op.group(2):
            bundles += 1
            open_bundle = False
    bundles += open_bundle and in_alu
    return {"alu_clauses": float(alu), "fetch_clauses": float(fetch), "bundles": float(bundles),
            "alu_slots_filled": float(slots), "slots_per_bundle": round(slots / bundles, 3) if bundles else 0.0}


def opcode_count(isa_text: str, prefix: str) -> int:
    """ALU operations of the listing whose mnemonic starts with `prefix` (e.g. "MULADD": MULADD and MULADD_IEEE)."""
    count, in_alu = 0, False
    for line in isa_text.splitlines():
        if _ALU_HEAD.match(line) or _FETCH_HEAD.match(line) or not line.startswith(("\t  ", "  ")):
            in_alu = bool(_ALU_HEAD.match(line))
            continue
        op = _OPERATION.match(line)
        count += bool(in_alu and op and op.group(1).startswith(prefix))
    return count
