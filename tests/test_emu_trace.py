"""The dispatch trace the timing model consumes: per wave PCs, EXEC popcounts, memory addresses and sizes."""
from __future__ import annotations

import numpy as np
import pytest

from gcnsim.compile import compile_source
from gcnsim.emu import emulate
from gcnsim.launchfile import load_launch
from gcnsim.paths import SHADERS_DIR

pytestmark = pytest.mark.toolchain
LAUNCHES = SHADERS_DIR / "launches"


@pytest.fixture(scope="module")
def copy_run():
    launch = load_launch(LAUNCHES / "copy.toml")
    kernel = compile_source(LAUNCHES / "copy.cl", "ps4", kernel="copy")[0]
    return kernel, launch, emulate(kernel, launch)


def test_one_trace_per_wave_in_dispatch_order(copy_run):
    _, launch, result = copy_run
    trace = result.trace
    assert trace.waves_per_group == 1 and len(trace.waves) == 16 == result.waves
    assert [w.workgroup for w in trace.waves] == [(g, 0, 0) for g in range(16)]
    assert sum(w.instructions for w in trace.waves) == result.wave_instructions


def test_exec_popcounts_follow_the_bounds_test(copy_run):
    kernel, _, result = copy_run
    from gcnsim.isa import program_from_kernel
    program = program_from_kernel(kernel)
    last = result.trace.waves[-1]                  # work-items 960..1023, n = 1000: 40 lanes pass `i < n`
    stores = [i for i, pc in enumerate(last.pcs) if program.instructions[pc].opcode.startswith("buffer_store")]
    assert last.exec_counts[0] == 64 and last.exec_counts[stores[0]] == 40
    assert program.instructions[last.pcs[-1]].opcode == "s_endpgm"


def test_memory_accesses_name_their_buffer(copy_run):
    _, launch, result = copy_run
    wave = result.trace.waves[3]
    ranges = result.trace.buffer_ranges
    by_space = {}
    for position, access in sorted(wave.memory.items()):
        by_space.setdefault(access.space, []).append(access)
    assert {a.buffer for a in by_space["constant"]} == {"kernarg"}
    loads = [a for a in by_space["global"] if a.buffer == "src"]
    stores = [a for a in by_space["global"] if a.buffer == "dst"]
    assert len(loads) == 1 and len(stores) == 1
    base, size = ranges["src"]
    assert loads[0].bytes_per_lane == 4 and loads[0].lanes.tolist() == list(range(64))
    assert np.array_equal(loads[0].addresses, base + 4 * (192 + np.arange(64)))
    assert result.trace.buffer_placement == {"src": "main", "dst": "main"}


def test_barriers_are_counted():
    launch = load_launch(LAUNCHES / "lds.toml")
    kernel = compile_source(LAUNCHES / "lds.cl", "ps4", kernel="reduce")[0]
    trace = emulate(kernel, launch).trace
    assert trace.waves_per_group == 4
    assert {w.barriers for w in trace.waves} == {9}          # 1 + log2(256) reduction steps
    assert any(a.space == "lds" for w in trace.waves for a in w.memory.values())


def test_private_arrays_run_in_scratch_and_are_traced():
    launch = load_launch(LAUNCHES / "scratch.toml")
    kernel = compile_source(LAUNCHES / "scratch.cl", "hd7970", kernel="scratch")[0]
    assert kernel.scratch_bytes > 0
    trace = emulate(kernel, launch).trace
    private = [a for w in trace.waves for a in w.memory.values() if a.space == "scratch"]
    assert private and all(int(a.addresses.max()) < kernel.scratch_bytes for a in private)
