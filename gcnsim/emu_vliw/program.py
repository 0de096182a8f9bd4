"""Evergreen programs as clang's r600 back end prints them (no disassembler exists): the CF program, then ALU
clauses (VLIW5 bundles) and fetch clauses, parsed into frozen records the emulator runs (docs/older-targets.md).

Listing conventions (read off llc-16 -march=r600 output and LLVM's R600 instruction definitions):
- CF instructions come first, one per line; `@N` in a branch names CF instruction N (0-based, in print order) and
  in a clause instruction (`ALU 4, @10`, `TEX 0 @8`) the clause's address, which heads its body
  (`ALU clause starting at 10:`). `ALU n` / `TEX n` count n + 1 slots / fetches.
- `KC0[CB0:0-32]` locks constants 0..31 of constant buffer 0 as bank KC0; `KC0[n].c` is constant start + n.
- In an ALU clause each line is one slot; a mnemonic followed by ` *` is the last of its bundle (GROUP_BARRIER is a
  bundle of its own). The line after a bundle that uses `literal.x..w` holds its literal pairs (`int(float), ...`).
- A vector-slot operation sits in the slot of its destination channel; an operation whose channel is not past the
  previous operation's, or that only the transcendental unit runs, is the bundle's T slot (PS), as the printer
  orders slots X, Y, Z, W, T.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

from gcnsim.errors import BadInput

CHANNELS = "XYZW"
# operations only the T (transcendental) slot executes on Evergreen (LLVM R600 TransOnly / Evergreen ISA guide)
TRANS_ONLY = frozenset({"MULLO_INT", "MULHI_INT", "MULLO_UINT", "MULHI", "MULHI_UINT", "RECIP_IEEE",
                        "RECIP_CLAMPED", "RECIP_UINT", "RECIPSQRT_IEEE", "RECIPSQRT_CLAMPED", "EXP_IEEE", "LOG_IEEE",
                        "LOG_CLAMPED", "SIN", "COS", "INT_TO_FLT", "UINT_TO_FLT", "FLT_TO_UINT"})
INLINE_CONSTANTS = {"0.0": 0, "0.5": 0x3F000000, "1.0": 0x3F800000, "1": 1, "-1": 0xFFFFFFFF}
_TRAILER = re.compile(r"\s*(Pred_sel_zero|Pred_sel_one)?\s*(BS:\S+)?\s*,?\s*$")
_PRED_DEST = re.compile(r"^(ExecMask|Pred),PredicateBit \(MASKED\)\s*,\s*")
_LITERAL = r"(-?\d+)\([^)]*\)|@([\w.$]+)"
_LITERALS = re.compile(rf"^\t(?:{_LITERAL}), (?:{_LITERAL})\s*$")
_REG = re.compile(r"^T(\d+)\.([XYZW])$")
_REL = re.compile(r"^T\((\d+) \+ AR\.x\)\.([XYZW])\+?$")
_KC = re.compile(r"^KC([01])\[(\d+)\]\.([XYZW])$")


@dataclass(frozen=True)
class Operand:
    kind: str            # gpr | rel | pv | ps | kcache | literal | const | oqap
    index: int = 0       # GPR number, kcache constant (absolute), literal number, constant bits
    channel: int = 0     # 0..3
    neg: bool = False
    abs: bool = False


@dataclass(frozen=True)
class AluOp:
    opcode: str
    slot: int                      # 0..3 = X..W, 4 = T
    dest: Operand | None           # None: no GPR write (MASKED, LDS, barriers, predicate-only)
    sources: tuple[Operand, ...]
    pred_sel: int = 0              # 0 always, 1 = Pred_sel_zero (run where the predicate is 0), 2 = Pred_sel_one
    pred_dest: str = ""            # "ExecMask" | "Pred": a PRED_SET* that updates the active mask / the predicate
    writes_ar: bool = False        # MOVA_INT into AR.x
    text: str = ""


@dataclass(frozen=True)
class Bundle:
    ops: tuple[AluOp, ...]
    literals: tuple[int | str, ...]     # 32-bit values; a str is a symbol whose address the loader supplies
    barrier: bool = False

    @property
    def slots_used(self) -> int:
        return len(self.ops)


@dataclass(frozen=True)
class FetchOp:
    opcode: str                    # VTX_READ_8/16/32/64/128 | TEX_SAMPLE
    dest: int
    dest_swizzle: str              # e.g. "XYZW", "X", "XY" (VTX); TEX: 4 chars of XYZW01_
    src: int
    src_swizzle: str               # VTX: the address channel; TEX: 4 chars of XYZW01
    offset_bytes: int = 0
    buffer_id: int = 0             # VTX: 1 global, 2 constant; TEX: the resource id (RID)
    sampler_id: int = 0
    text: str = ""


@dataclass(frozen=True)
class CfOp:
    opcode: str                    # ALU, ALU_PUSH_BEFORE, ALU_POP_AFTER, JUMP, ELSE, POP, TEX, LOOP_*, MEM_RAT..., CF_END
    address: int = 0               # branch target (CF index) or clause address
    count: int = 0
    pop_count: int = 0
    kcache: tuple[tuple[int, int], ...] = ()     # (bank index 0/1 -> constant buffer, first constant)
    rat_op: str = ""               # STORE_RAW | STORE_TYPED | MSKOR | ATOMIC_ADD ...
    rat_id: int = 0
    data_gpr: int = 0
    data_mask: str = ""
    index_gpr: int = 0
    index_channel: int = 0
    text: str = ""


@dataclass(frozen=True)
class VliwProgram:
    name: str
    cf: tuple[CfOp, ...]
    alu_clauses: dict             # address -> tuple[Bundle, ...]
    fetch_clauses: dict           # address -> tuple[FetchOp, ...]


def parse_program(isa_text: str, name: str = "kernel") -> VliwProgram:
    cf, alu, fetch = [], {}, {}
    clause_kind, clause_addr, lines = None, 0, []

    def close():
        if clause_kind == "alu":
            alu[clause_addr] = _bundles(lines, name)
        elif clause_kind == "fetch":
            fetch[clause_addr] = tuple(_fetch(line, name) for line in lines)

    for raw in isa_text.splitlines():
        head = re.match(r"^\s*(ALU|Fetch) clause starting at (\d+):", raw)
        if head:
            close()
            clause_kind, clause_addr, lines = ("alu" if head.group(1) == "ALU" else "fetch"), int(head.group(2)), []
            continue
        if not raw.startswith("\t") or raw.startswith(("\t.", "\t;")) or not raw.strip():
            continue
        if clause_kind is None:
            if re.match(r"^\t[A-Z]", raw):
                cf.append(_cf(raw.strip(), name))
        else:
            lines.append(raw)
    close()
    return VliwProgram(name=name, cf=tuple(cf), alu_clauses=alu, fetch_clauses=fetch)


def _bad(name: str, line: str, what: str) -> BadInput:
    return BadInput(f"kernel {name}: r600 listing line {line.strip()!r}: {what}")


def _cf(line: str, name: str) -> CfOp:
    op, _, rest = line.partition(" ")
    rest = rest.strip()
    if op.startswith("ALU"):
        m = re.match(r"^(\d+), @(\d+), KC0\[(.*?)\], KC1\[(.*?)\]$", rest)
        if not m:
            raise _bad(name, line, "an ALU clause instruction the parser does not know")
        return CfOp(op, address=int(m.group(2)), count=int(m.group(1)) + 1,
                    kcache=(_kcache(m.group(3)), _kcache(m.group(4))), text=line)
    if op in ("TEX", "VTX"):
        m = re.match(r"^(\d+) @(\d+)$", rest)
        return CfOp("TEX", address=int(m.group(2)), count=int(m.group(1)) + 1, text=line)
    if op in ("JUMP", "ELSE", "POP", "PUSH"):
        m = re.match(r"^@(\d+) POP:(\d+)$", rest)
        return CfOp(op, address=int(m.group(1)), pop_count=int(m.group(2)), text=line)
    if op in ("LOOP_START_DX10", "LOOP_BREAK", "END_LOOP", "CONTINUE"):
        return CfOp(op, address=int(rest.lstrip("@")), text=line)
    if op in ("CF_END", "PAD"):
        return CfOp(op, text=line)
    if op in ("MEM_RAT_CACHELESS", "MEM_RAT"):
        return _rat(op, rest, line, name)
    raise _bad(name, line, f"CF opcode {op} is not one the emulator runs")


def _kcache(text: str) -> tuple[int, int]:
    if not text:
        return (-1, 0)
    m = re.match(r"^CB(\d+):(\d+)-(\d+)$", text)
    return (int(m.group(1)), int(m.group(2)))


def _rat(op: str, rest: str, line: str, name: str) -> CfOp:
    m = re.match(r"^STORE_TYPED RAT\((\d+)\) T(\d+), T(\d+)(?:, \d+)?$", rest)
    if m:
        return CfOp(op, rat_op="STORE_TYPED", rat_id=int(m.group(1)), data_gpr=int(m.group(2)), data_mask="XYZW",
                    index_gpr=int(m.group(3)), text=line)
    m = re.match(r"^(\w+) T(\d+)(?:\.([XYZW]+))?, T(\d+)\.([XYZW])(?:, \d+)?$", rest)
    if not m:
        raise _bad(name, line, "a RAT instruction the parser does not know")
    return CfOp(op, rat_op=m.group(1), data_gpr=int(m.group(2)), data_mask=m.group(3) or "XYZW",
                index_gpr=int(m.group(4)), index_channel=CHANNELS.index(m.group(5)), text=line)


def _bundles(lines: list[str], name: str) -> tuple[Bundle, ...]:
    bundles, ops = [], []
    for line in lines:
        lit = _LITERALS.match(line)
        if lit:
            target = bundles[-1] if bundles and not ops else None
            values = tuple(int(lit.group(k)) & 0xFFFFFFFF if lit.group(k) is not None else lit.group(k + 1)
                           for k in (1, 3))      # a symbol's address (`@LOG2_TBL`) is resolved when loaded
            if target is None:
                raise _bad(name, line, "literals before their bundle ends")
            bundles[-1] = Bundle(target.ops, target.literals + values, target.barrier)
            continue
        body = line.strip()
        if body == "GROUP_BARRIER":
            if ops:
                bundles.append(Bundle(tuple(ops), ()))
                ops = []
            bundles.append(Bundle((AluOp("GROUP_BARRIER", 0, None, ()),), (), barrier=True))
            continue
        op, last = _alu(body, ops, name)
        ops.append(op)
        if last:
            bundles.append(Bundle(tuple(ops), ()))
            ops = []
    if ops:
        bundles.append(Bundle(tuple(ops), ()))
    return tuple(bundles)


def _alu(body: str, previous: list[AluOp], name: str) -> tuple[AluOp, bool]:
    m = re.match(r"^([A-Z][A-Z0-9_]*)(\s+\*)?\s*(.*)$", body)
    opcode, last, rest = m.group(1), bool(m.group(2)), m.group(3)
    trailer = _TRAILER.search(rest)
    pred_sel = {"Pred_sel_zero": 1, "Pred_sel_one": 2}.get(trailer.group(1) or "", 0)
    rest = rest[:trailer.start()].strip().rstrip(",")
    pred_dest, dest, writes_ar = "", None, False
    pd = _PRED_DEST.match(rest)
    if pd:
        pred_dest, rest = pd.group(1), rest[pd.end():]
    parts = [p.strip() for p in rest.split(",") if p.strip()]
    if opcode.startswith("LDS_") and not opcode.endswith("READ_RET") and opcode != "LDS_READ_RET":
        dest_text = None if not parts or parts[0] != "OQAP" else parts.pop(0)
    elif opcode in ("LDS_READ_RET", "LDS_UBYTE_READ_RET", "LDS_BYTE_READ_RET", "LDS_SHORT_READ_RET",
                    "LDS_USHORT_READ_RET") or (opcode.startswith("LDS_") and parts and parts[0] == "OQAP"):
        dest_text = parts.pop(0)
    elif pred_dest:
        dest_text = None
    else:
        dest_text = parts.pop(0) if parts else None
    if dest_text and dest_text.startswith("AR.x"):
        writes_ar, dest_text = True, None
    elif dest_text and dest_text.endswith("(MASKED)"):
        dest_text = None
    if dest_text == "OQAP":
        dest_text = None
    if dest_text is not None:
        dest = _operand(dest_text, name, body)
    sources = tuple(_operand(p, name, body) for p in parts)
    channel = dest.channel if dest is not None else 0
    slot = _slot(opcode, channel, dest is not None, previous)
    return AluOp(opcode, slot, dest, sources, pred_sel, pred_dest, writes_ar, body), last


def _slot(opcode: str, channel: int, has_dest: bool, previous: list[AluOp]) -> int:
    last_vector = max((p.slot for p in previous if p.slot < 4), default=-1)
    if opcode in TRANS_ONLY or (has_dest and channel <= last_vector) or (not has_dest and last_vector >= 0):
        return 4
    return channel


def _operand(text: str, name: str, line: str) -> Operand:
    neg = abs_ = False
    t = text
    if t in INLINE_CONSTANTS:
        return Operand("const", INLINE_CONSTANTS[t])
    if t.startswith("-"):
        neg, t = True, t[1:]
    if t.startswith("|") and t.endswith("|"):
        abs_, t = True, t[1:-1]
    if t in INLINE_CONSTANTS:
        return Operand("const", INLINE_CONSTANTS[t], neg=neg, abs=abs_)
    for pattern, kind in ((_REG, "gpr"), (_REL, "rel")):
        m = pattern.match(t)
        if m:
            return Operand(kind, int(m.group(1)), CHANNELS.index(m.group(2)), neg, abs_)
    if t.startswith("PV.") and t[3:] in CHANNELS and len(t) == 4:
        return Operand("pv", 0, CHANNELS.index(t[3]), neg, abs_)
    if t == "PS":
        return Operand("ps", 0, 0, neg, abs_)
    if t == "OQAP":
        return Operand("oqap", 0, 0, neg, abs_)
    m = _KC.match(t)
    if m:
        return Operand("kcache", int(m.group(2)) * 4 + CHANNELS.index(m.group(3)), int(m.group(1)), neg, abs_)
    m = re.match(r"^literal\.([xyzw])$", t)
    if m:
        return Operand("literal", "xyzw".index(m.group(1)), 0, neg, abs_)
    raise BadInput(f"kernel {name}: r600 listing line {line!r}: operand {text!r} is not one the emulator reads")


def _fetch(line: str, name: str) -> FetchOp:
    body = line.strip()
    m = re.match(r"^(VTX_READ_\d+) T(\d+)\.([XYZW]+), T(\d+)\.([XYZW]), (-?\d+), #(\d+)$", body)
    if m:
        return FetchOp(m.group(1), int(m.group(2)), m.group(3), int(m.group(4)), m.group(5),
                       offset_bytes=int(m.group(6)), buffer_id=int(m.group(7)), text=body)
    m = re.match(r"^(TEX_SAMPLE) T(\d+)\.([XYZW01_]{4}), T(\d+)\.([XYZW01_]{4}) RID:(\d+) SID:(\d+) CT:([UN]{4})$",
                 body)
    if m:
        if m.group(8) != "UUUU":
            raise _bad(name, line, "normalised TEX coordinates (gcnsim's image library always uses CT:UUUU)")
        return FetchOp(m.group(1), int(m.group(2)), m.group(3), int(m.group(4)), m.group(5),
                       buffer_id=int(m.group(6)), sampler_id=int(m.group(7)), text=body)
    raise _bad(name, line, "a fetch instruction the emulator does not run")
