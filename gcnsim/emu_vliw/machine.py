"""The CF program of one block of work-groups, run in lock-step (all lanes of the block at once, each with its own
active bit): ALU/TEX clauses, MEM_RAT exports, the push/pop stack of the active mask, DX10 loops (LOOP_START_DX10,
LOOP_BREAK, END_LOOP) and JUMP/ELSE/POP with their pop counts. Semantics (AMD "Evergreen Family ISA", control flow):
- ALU_PUSH_BEFORE pushes the active mask, then runs its clause (whose PRED_SET* narrows the mask);
  ALU_POP_AFTER / ALU_POP2_AFTER pop one / two entries after their clause.
- JUMP @a POP:n: when no lane is active, pop n entries and continue at a. ELSE: the lanes of the entry below that
  are not active become active (and the same jump rule). POP n: restore the mask n entries down.
- LOOP_START_DX10 @a pushes the loop (jumping to a when no lane enters); LOOP_BREAK takes the active lanes out of
  the loop and out of every entry pushed inside it; END_LOOP @b continues at b while a lane is still looping, else
  restores the mask the loop started with.
Lanes of one wave that all sit out a clause would skip it on the hardware (a JUMP guards every branch LLVM
emits); the per-wave streams count a clause for a wave only if one of its lanes is active (docs/older-targets.md).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .alu import run_alu_clause
from .memory import run_fetch_clause, run_rat

CLAUSE_KINDS = {"ALU": "alu", "ALU_PUSH_BEFORE": "alu", "ALU_POP_AFTER": "alu", "ALU_POP2_AFTER": "alu",
                "TEX": "fetch", "MEM_RAT": "export", "MEM_RAT_CACHELESS": "export"}


@dataclass
class BlockState:
    """The mutable state of a block of lanes (whole work-groups, padded to whole waves)."""
    lanes: int
    gpr: np.ndarray                  # (registers, 4, lanes) uint32
    active: np.ndarray               # (lanes,) bool
    group_of_lane: np.ndarray        # index of the lane's work-group in the block
    wave_of_lane: np.ndarray         # index of the lane's wave in the block
    lds: np.ndarray                  # (groups, dwords) uint32
    pred: np.ndarray = None
    ar: np.ndarray = None
    pv: np.ndarray = None
    oqap: list = field(default_factory=list)
    stack: list = field(default_factory=list)    # (kind, mask) entries: "push" | "loop"

    def __post_init__(self):
        self.pred = np.zeros(self.lanes, dtype=bool)
        self.ar = np.zeros(self.lanes, dtype=np.int64)
        self.pv = np.zeros((5, self.lanes), dtype=np.uint32)


def _pop(st: BlockState, count: int) -> None:
    for _ in range(count):
        if not st.stack:
            break
        _, mask = st.stack.pop()
        st.active = mask


def _break(st: BlockState) -> None:
    broken = st.active
    for k in range(len(st.stack) - 1, -1, -1):
        kind, mask = st.stack[k]
        st.stack[k] = (kind, mask & ~broken) if kind == "push" else (kind, mask)
        if kind == "loop":
            break
    st.active = np.zeros_like(broken)


def run_block(st: BlockState, ctx, program) -> None:
    """Run the whole CF program on the block; ctx counts, records streams, enforces the budget."""
    pc, cf_ops = 0, program.cf
    while pc < len(cf_ops):
        op = cf_ops[pc]
        ctx.step(pc, st)
        name = op.opcode
        if name.startswith("ALU"):
            if name == "ALU_PUSH_BEFORE":
                st.stack.append(("push", st.active.copy()))
            ctx.record_clause(pc, st)
            run_alu_clause(st, ctx, op, program.alu_clauses[op.address])
            _pop(st, {"ALU_POP_AFTER": 1, "ALU_POP2_AFTER": 2}.get(name, 0))
        elif name == "TEX":
            ctx.record_clause(pc, st)
            run_fetch_clause(st, ctx, op, program.fetch_clauses[op.address])
        elif name.startswith("MEM_RAT"):
            ctx.record_clause(pc, st)
            run_rat(st, ctx, op)
        elif name in ("JUMP", "ELSE"):
            if name == "ELSE":
                below = st.stack[-1][1] if st.stack else np.ones_like(st.active)
                st.active = below & ~st.active
            if not st.active.any():
                _pop(st, op.pop_count)
                pc = op.address
                continue
        elif name == "POP":
            _pop(st, op.pop_count)
        elif name == "PUSH":
            st.stack.append(("push", st.active.copy()))
        elif name == "LOOP_START_DX10":
            st.stack.append(("loop", st.active.copy()))
            if not st.active.any():
                _pop(st, 1)
                pc = op.address
                continue
        elif name == "LOOP_BREAK":
            _break(st)
        elif name == "END_LOOP":
            if st.active.any():
                pc = op.address
                continue
            _pop(st, 1)
        elif name == "CF_END":
            return
        elif name != "PAD":
            raise ctx.unsupported(f"CF instruction {name}")
        pc += 1
