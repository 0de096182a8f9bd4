"""Descriptor sets folded into one for the lavapipe reference.

lavapipe (Mesa 22.3) binds at most 8 descriptor sets (its maxBoundDescriptorSets, read with
vkGetPhysicalDeviceProperties on the null-GPU machine this runs on); RADV takes 32 and passes more sets than fit
in the 16 user SGPRs through a table. A shader with more than 8 sets runs on lavapipe with every (set, binding) moved
to set 0, binding = its rank in (set, binding) order: only the DescriptorSet/Binding decorations of the SPIR-V
change, not one instruction of the code, so the reference computes the same function of the same data."""
from __future__ import annotations

import sys

LVP_MAX_SETS = 8
_OP_DECORATE, _BINDING, _DESCRIPTOR_SET = 71, 33, 34


def needs_folding(bindings: list[dict]) -> bool:
    return bool(bindings) and max(int(b["set"]) for b in bindings) + 1 > LVP_MAX_SETS


def folded_bindings(bindings: list[dict]) -> dict[tuple[int, int], int]:
    """(set, binding) -> its binding in set 0."""
    keys = sorted({(int(b["set"]), int(b["binding"])) for b in bindings})
    return {key: rank for rank, key in enumerate(keys)}


def fold_spirv(spirv: bytes, mapping: dict[tuple[int, int], int]) -> bytes:
    """The module with every decorated (set, binding) rewritten to (0, mapping[(set, binding)])."""
    words = [int.from_bytes(spirv[i:i + 4], sys.byteorder) for i in range(0, len(spirv) - len(spirv) % 4, 4)]
    sets: dict[int, tuple[int, int]] = {}        # target id -> (word index of its set literal, set)
    bindings: dict[int, tuple[int, int]] = {}
    pos = 5
    while pos < len(words):
        count, opcode = words[pos] >> 16, words[pos] & 0xFFFF
        if count == 0:
            break
        if opcode == _OP_DECORATE and count >= 4 and words[pos + 2] in (_BINDING, _DESCRIPTOR_SET):
            table = sets if words[pos + 2] == _DESCRIPTOR_SET else bindings
            table[words[pos + 1]] = (pos + 3, words[pos + 3])
        pos += count
    for target, (binding_at, binding) in bindings.items():
        set_at, set_index = sets.get(target, (None, 0))
        words[binding_at] = mapping[(set_index, binding)]
        if set_at is not None:
            words[set_at] = 0
    return b"".join(w.to_bytes(4, sys.byteorder) for w in words)
