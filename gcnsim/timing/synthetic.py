"""Traces without the emulator, for microbenchmarks, tests and benchmarks: every wave runs the same instruction
stream (by default the whole program in order, which is exactly the trace of straight-line code; pass `pcs` to
unroll a loop) with every lane active, and each memory instruction's lane addresses come from an address pattern.

Patterns (per memory instruction, keyed by its Program index; `default` for the rest):
  "linear"     lane i of the dispatch reads base + i x bytes   (coalesced, streaming)
  "uniform"    every lane reads base                           (one line per wave)
  "stride:N"   lane i reads base + i x N x bytes               (LDS bank conflicts, partially coalesced VMEM)
  "random:S"   a PCG64(seed S) permutation of the linear slots (uncoalesced gathers)
A pattern may also be a callable (inst, global lane ids) -> uint64 addresses."""
from __future__ import annotations

import re
from dataclasses import replace
from typing import Callable, Mapping, Sequence

import numpy as np

from ..emu.trace import DispatchTrace, MemoryAccess, WaveTrace
from ..emu.trace_columns import WaveAccesses, from_mappings
from ..isa.instruction import Instruction, Program

_SIZES = (("dwordx4", 16), ("dwordx3", 12), ("dwordx2", 8), ("dword", 4), ("short", 2), ("byte", 1),
          ("b128", 16), ("b96", 12), ("b64", 8), ("b32", 4), ("b16", 2), ("b8", 1), ("xyzw", 16), ("xyz", 12),
          ("xy", 8), ("x", 4))
_MEMORY_UNITS = ("smem", "vmem_load", "vmem_store", "vmem_atomic", "mimg", "lds")


def bytes_per_lane(inst: Instruction) -> int:
    """Bytes one lane moves, from the opcode (ds_read2_* moves two elements)."""
    name = inst.opcode
    for token, size in _SIZES:
        if re.search(rf"_{token}(_|$)", name):
            return size * (2 if re.match(r"ds_(read|write)2", name) else 1)
    if inst.unit == "mimg":
        return 4 * bin(int(inst.modifiers.get("dmask", 1))).count("1")
    return 4


def _space(inst: Instruction) -> str:
    return {"lds": "lds", "smem": "constant", "mimg": "image"}.get(inst.unit, "global")


def _addresses(pattern, inst: Instruction, lanes: np.ndarray, base: int, size: int, total: int) -> np.ndarray:
    if callable(pattern):
        return np.asarray(pattern(inst, lanes), dtype=np.uint64)
    kind, _, arg = str(pattern).partition(":")
    if kind == "linear":
        offsets = lanes * size
    elif kind == "uniform":
        offsets = np.zeros_like(lanes)
    elif kind == "stride":
        offsets = lanes * int(arg or 1) * size
    elif kind == "random":
        perm = np.random.Generator(np.random.PCG64(int(arg or 0))).permutation(total)
        offsets = perm[lanes % total] * size
    else:
        raise ValueError(f"unknown address pattern {pattern!r}")
    return (np.uint64(base) + offsets.astype(np.uint64)).astype(np.uint64)


def synthetic_trace(program: Program, *, global_size: int, local_size: int, wave_size: int = 64,
                    pcs: Sequence[int] | None = None, patterns: Mapping[int, object] | None = None,
                    default: str | Callable = "linear", lds_default: str | Callable = "linear",
                    placement: Mapping[str, str] | None = None) -> DispatchTrace:
    """A 1-D dispatch of `global_size` work-items in groups of `local_size`, every wave running `pcs`."""
    if global_size % local_size:
        raise ValueError("global_size must be a multiple of local_size")
    stream = np.asarray(range(len(program.instructions)) if pcs is None else pcs, dtype=np.int32)
    patterns = dict(patterns or {})
    waves_per_group = -(-local_size // wave_size)
    groups = global_size // local_size
    mem_positions = [(pos, program.instructions[pc]) for pos, pc in enumerate(stream)
                     if program.instructions[pc].unit in _MEMORY_UNITS]
    bases = {pc: (pc + 1) << 32 for pc in {inst.index for _, inst in mem_positions}}
    waves, memories = [], []
    for g in range(groups):
        for w in range(waves_per_group):
            first_local = w * wave_size
            active = min(wave_size, local_size - first_local)
            local = np.arange(first_local, first_local + active, dtype=np.int64)
            glob = g * local_size + local
            memory = {}
            for pos, inst in mem_positions:
                if inst.unit == "smem":
                    lanes_ids, pattern, base = np.zeros(1, dtype=np.int64), "uniform", 0
                elif inst.unit == "lds":
                    lanes_ids, pattern, base = local, patterns.get(inst.index, lds_default), 0
                else:
                    lanes_ids, pattern, base = glob, patterns.get(inst.index, default), bases[inst.index]
                size = bytes_per_lane(inst)
                addresses = _addresses(pattern, inst, lanes_ids, base, size, global_size)
                memory[pos] = MemoryAccess(addresses=addresses, lanes=(lanes_ids % wave_size).astype(np.uint8),
                                           bytes_per_lane=size, space=_space(inst),
                                           buffer=f"buf{inst.index}" if inst.unit not in ("lds", "smem") else "")
            memories.append(memory)
            waves.append(WaveTrace(workgroup=(g, 0, 0), wave_in_group=w, pcs=stream,
                                   exec_counts=np.full(stream.size, active, dtype=np.uint8)))
    columns = from_mappings(memories)          # recorded as the emulator records them (emu/trace_columns.py)
    waves = [replace(wave, memory=WaveAccesses(columns, i)) for i, wave in enumerate(waves)]
    buffers = {f"buf{pc}": "main" for pc in bases}
    buffers.update(placement or {})
    return DispatchTrace(kernel=program.kernel, global_size=(global_size,), local_size=(local_size,),
                         waves_per_group=waves_per_group, waves=tuple(waves), buffer_placement=buffers)
