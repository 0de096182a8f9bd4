"""Run a few lines of GCN assembly on one batch of waves with chosen register values: the unit-test harness for
opcode semantics (and a quick way to ask "what does this instruction do?").

    st = run_snippet("v_add_f32_e32 v2, v0, v1", vgprs={0: a_bits, 1: b_bits})
    st.vgpr[2]       # (waves, 64) uint32
"""
from __future__ import annotations

import numpy as np

from gcnsim.isa import parse_program

from .executor import BatchEnv, run_batch
from .memory import FlatMemory
from .state import EXEC_HI, EXEC_LO, WaveState


class _SnippetRun:
    def __init__(self, program, memory: FlatMemory, lds_bytes: int):
        self.program, self.memory, self.lds_bytes = program, memory, lds_bytes
        self.compiled = [None] * len(program.instructions)
        self.record = True

    def relocate(self, ins, *args):
        raise ValueError("snippets have no data symbols")


def run_snippet(text: str, *, generation: str = "gfx7", vgprs: dict | None = None, sgprs: dict | None = None,
                waves: int = 1, exec_mask: int = (1 << 64) - 1, scc: int = 0, lds_bytes: int = 0,
                buffers: dict[str, np.ndarray] | None = None, vgpr_count: int = 32,
                max_instructions: int = 10_000) -> WaveState:
    """Execute `text` (s_endpgm appended) and return the final WaveState. vgprs: {index: (waves, 64) or (64,) or
    scalar}; sgprs: {row: value or (waves,)}; buffers: allocated in order, their base addresses are in
    `state.buffer_addresses` and their final contents in `state.buffers`."""
    program = parse_program(text.rstrip() + "\n\ts_endpgm\n", kernel="snippet", generation=generation)
    memory = FlatMemory()
    allocs = {name: memory.allocate(name, data) for name, data in (buffers or {}).items()}
    memory.allocate("pad", b"\0" * 16)
    memory.finalize()
    st = WaveState(waves, vgpr_count)
    st.generation = generation
    st.sgpr[EXEC_LO] = np.uint32(exec_mask & 0xFFFFFFFF)
    st.sgpr[EXEC_HI] = np.uint32(exec_mask >> 32)
    st.sgpr[124] = np.uint32(0xFFFFFFFF)
    st.scc[:] = scc
    for index, value in (vgprs or {}).items():
        st.vgpr[index] = np.broadcast_to(np.asarray(value).astype(np.uint32), (waves, 64))
    for row, value in (sgprs or {}).items():
        st.sgpr[row] = np.broadcast_to(np.asarray(value).astype(np.uint32), (waves,))
    run = _SnippetRun(program, memory, lds_bytes)
    env = BatchEnv(run, st, np.zeros((waves, 3), dtype=np.int64), waves)
    with np.errstate(all="ignore"):
        run_batch(run, st, env, max_instructions)
    st.buffer_addresses = {name: a.base for name, a in allocs.items()}
    st.buffers = {name: memory.read_back(a).view(buffers[name].dtype) for name, a in allocs.items()}
    st.lds = env.lds
    st.trace = env.recorder.wave_traces(np.zeros((waves, 3), dtype=np.int64), waves)
    return st
