"""Per-wave clause streams: what part 2's clause timing model consumes (docs/older-targets.md, "Streams").

A stream is the sequence of clauses one wavefront executed, as indices into the program's clause table; the table
gives each clause's kind (alu | fetch | export), its CF instruction, and its static shape (bundles, filled slots,
fetches, literal slots). Arrays are int32 so a compiled (numba) consumer takes them as they are."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

KIND_CODES = {"alu": 0, "fetch": 1, "export": 2}


@dataclass(frozen=True)
class ClauseInfo:
    cf_index: int
    kind: str                  # alu | fetch | export
    opcode: str                # the CF instruction (ALU_PUSH_BEFORE, TEX, MEM_RAT_CACHELESS ...)
    bundles: int = 0           # ALU: VLIW bundles
    slots_filled: int = 0      # ALU: operations (of at most 5 per bundle)
    literals: int = 0          # ALU: literal dwords
    fetches: int = 0           # fetch: VTX/TEX instructions
    lds_ops: int = 0           # ALU: LDS operations
    barrier: bool = False      # ALU: holds a GROUP_BARRIER


@dataclass(frozen=True)
class WaveStreams:
    """Every wave's clause sequence: `order[offsets[w]:offsets[w + 1]]` are wave w's clause-table indices."""
    clauses: tuple[ClauseInfo, ...]
    offsets: np.ndarray        # (waves + 1,) int64
    order: np.ndarray          # (total,) int32
    wave_groups: np.ndarray    # (waves,) int32: the work-group (linear id) of each wave

    @property
    def waves(self) -> int:
        return len(self.offsets) - 1

    def wave(self, index: int) -> np.ndarray:
        return self.order[self.offsets[index]:self.offsets[index + 1]]

    def table(self) -> np.ndarray:
        """(clauses, 6) int32: kind code, bundles, slots filled, fetches, lds ops, barrier."""
        return np.array([[KIND_CODES[c.kind], c.bundles, c.slots_filled, c.fetches, c.lds_ops, int(c.barrier)]
                         for c in self.clauses], dtype=np.int32).reshape(-1, 6)

    def totals(self) -> dict:
        counts = np.bincount(self.order, minlength=len(self.clauses)) if self.order.size else \
            np.zeros(len(self.clauses), dtype=np.int64)
        out = {"waves": self.waves, "clauses": int(counts.sum())}
        for name in ("alu", "fetch", "export"):
            out[f"{name}_clauses"] = int(sum(n for c, n in zip(self.clauses, counts) if c.kind == name))
        out["bundles"] = int(sum(c.bundles * n for c, n in zip(self.clauses, counts)))
        out["slots_filled"] = int(sum(c.slots_filled * n for c, n in zip(self.clauses, counts)))
        out["fetches"] = int(sum(c.fetches * n for c, n in zip(self.clauses, counts)))
        out["slots_per_bundle"] = round(out["slots_filled"] / out["bundles"], 3) if out["bundles"] else 0.0
        return out


def clause_table(program) -> tuple[tuple[ClauseInfo, ...], dict]:
    """The program's clauses (one per clause-running CF instruction) and the CF index -> table index map."""
    table, index = [], {}
    for pc, op in enumerate(program.cf):
        name = op.opcode
        if name.startswith("ALU"):
            bundles = program.alu_clauses.get(op.address, ())
            info = ClauseInfo(pc, "alu", name, bundles=len(bundles),
                              slots_filled=sum(len(b.ops) for b in bundles if not b.barrier),
                              literals=sum(len(b.literals) for b in bundles),
                              lds_ops=sum(1 for b in bundles for o in b.ops if o.opcode.startswith("LDS_")),
                              barrier=any(b.barrier for b in bundles))
        elif name == "TEX":
            info = ClauseInfo(pc, "fetch", name, fetches=len(program.fetch_clauses.get(op.address, ())))
        elif name.startswith("MEM_RAT"):
            info = ClauseInfo(pc, "export", f"{name} {op.rat_op}")
        else:
            continue
        index[pc] = len(table)
        table.append(info)
    return tuple(table), index


def assemble(clauses, records: list, waves: int, wave_groups: np.ndarray) -> WaveStreams:
    """records: (clause-table index, global wave indices that ran it) in execution order."""
    per_wave = [[] for _ in range(waves)]
    for clause, wave_ids in records:
        for w in wave_ids:
            per_wave[w].append(clause)
    lengths = np.array([len(p) for p in per_wave], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
    order = np.array([c for p in per_wave for c in p], dtype=np.int32)
    return WaveStreams(clauses=clauses, offsets=offsets, order=order, wave_groups=wave_groups.astype(np.int32))
