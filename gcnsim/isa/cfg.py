"""Basic blocks and the control-flow graph of a parsed kernel."""
from __future__ import annotations

from typing import Mapping, Sequence

from gcnsim.isa.instruction import BasicBlock, Instruction

# branches whose target is not a label we can follow (indirect jumps, fork/join): fall through, see docs/isa.md
_INDIRECT = frozenset({"s_setpc_b64", "s_swappc_b64", "s_cbranch_join", "s_cbranch_g_fork", "s_cbranch_i_fork",
                       "s_rfe_b64", "s_call_b64"})


def _ends_block(ins: Instruction) -> bool:
    return ins.unit in ("branch", "endpgm")


def _leaders(instructions: Sequence[Instruction], labels: Mapping[str, int]) -> list[int]:
    """Block starts: the entry, every branch target, and the instruction after a branch or s_endpgm.
    Labels nothing branches to (LLVM's .Ltmp debug labels) do not split blocks."""
    n = len(instructions)
    targets = {ins.branch_target for ins in instructions if ins.branch_target}
    starts = {0} if n else set()
    starts.update(labels[t] for t in targets if t in labels and labels[t] < n)
    starts.update(i + 1 for i, ins in enumerate(instructions) if _ends_block(ins) and i + 1 < n)
    return sorted(starts)


def _successors(last: Instruction, end: int, n: int, labels: Mapping[str, int], block_of: dict) -> tuple[int, ...]:
    succ: list[int] = []
    if last.unit == "endpgm":
        return ()
    if last.branch_target is not None and last.opcode not in _INDIRECT:
        target = labels[last.branch_target]
        if target < n:
            succ.append(block_of[target])
        if last.opcode == "s_branch":
            return tuple(succ)
    if end < n and block_of[end] not in succ:
        succ.append(block_of[end])
    return tuple(succ)


def build_blocks(instructions: Sequence[Instruction], labels: Mapping[str, int]) -> tuple[BasicBlock, ...]:
    n = len(instructions)
    starts = _leaders(instructions, labels)
    block_of = {s: b for b, s in enumerate(starts)}
    label_at: dict[int, str] = {}
    targets = {ins.branch_target for ins in instructions if ins.branch_target}
    for name, idx in labels.items():   # the label branches name, else one that is not a debug/temporary label
        if name in targets or (idx not in label_at and not name.startswith((".Ltmp", ".Lfunc"))):
            label_at[idx] = name
    blocks = []
    for b, start in enumerate(starts):
        end = starts[b + 1] if b + 1 < len(starts) else n
        succ = _successors(instructions[end - 1], end, n, labels, block_of)
        blocks.append(BasicBlock(index=b, label=label_at.get(start), start=start, end=end, successors=succ))
    return tuple(blocks)


def predecessors(blocks: Sequence[BasicBlock]) -> tuple[tuple[int, ...], ...]:
    preds: list[list[int]] = [[] for _ in blocks]
    for blk in blocks:
        for s in blk.successors:
            preds[s].append(blk.index)
    return tuple(tuple(p) for p in preds)
