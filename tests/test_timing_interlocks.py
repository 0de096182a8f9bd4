"""Issue-side mechanisms of issue 10 in the cycle loop: CLRX's VCC -> SALU interlock (GFX6/7: 16 cycles, the
cadence when the SALU instruction does not read VCC), the instruction-buffer refill after a taken branch
(`alu.taken_branch_cycles`, a guess the sweep moves) and the per-wave release of wave slots and registers."""
from __future__ import annotations

import functools

import numpy as np
import pytest

from gcnsim.api import compile_kernel, emulate_launch, parse
from gcnsim.launch import BufferArg, Launch, ScalarArg
from gcnsim.paths import SHADERS_DIR
from gcnsim.targets import load_target, with_overrides
from gcnsim.timing import simulate_dispatch
from gcnsim.timing.listeners import IssueLog

pytestmark = pytest.mark.toolchain
MB = SHADERS_DIR / "microbench"


@functools.lru_cache(maxsize=None)
def _vcc_loop(target: str):
    compiled = compile_kernel(MB / "vcc_loop.cl", target)
    program = parse(compiled, target)
    a = np.linspace(1.0, 90.0, 64, dtype=np.float32)          # 2..12 loop iterations per lane
    launch = Launch(kernel="vcc_loop", global_size=(64,), local_size=(64,),
                    args=(BufferArg("a", a, read_only=True), BufferArg("b", np.zeros(64, np.int32)),
                          ScalarArg("n", np.array(1000, np.int32))))
    return compiled, program, emulate_launch(compiled, program, launch).trace


def _issues(target, overrides=None) -> list[tuple[int, int]]:
    """(cycle, pc) of every issue of the one-wave vcc_loop dispatch, in issue order."""
    compiled, program, trace = _vcc_loop(target)
    tgt = with_overrides(load_target(target), overrides or {})
    log = IssueLog()
    simulate_dispatch(trace, program, tgt, kernel=compiled, listeners=[log])
    return [(cycle, pc) for cycle, _, pc in log.issues]


@pytest.mark.parametrize("target, delay", [("ps4", 16), ("hd7970", 16), ("xb1", 16), ("r9-nano", 4)])
def test_vcc_interlock_delays_a_dependent_salu_only(target, delay):
    program = _vcc_loop(target)[1]
    insts = program.instructions
    issues = _issues(target)
    dependent, independent = [], []
    for (t0, a), (t1, b) in zip(issues, issues[1:]):
        if not (insts[a].unit.startswith("valu") and "vcc" in insts[a].modifiers.get("special_defs", ())
                and insts[b].unit == "salu"):
            continue
        reads = "vcc" in insts[b].modifiers.get("special_uses", ())
        (dependent if reads else independent).append(t1 - t0)
    assert dependent and independent
    assert all(delay <= gap < delay + 4 for gap in dependent), dependent
    assert all(gap == 4 for gap in independent), independent


def test_taken_branch_refill_costs_its_cycles_per_taken_branch():
    program = _vcc_loop("ps4")[1]
    insts = program.instructions
    base = _issues("ps4", {"alu.taken_branch_cycles": 0})
    refill = _issues("ps4", {"alu.taken_branch_cycles": 12})
    taken = sum(1 for (_, a), (_, b) in zip(base, base[1:]) if insts[a].unit == "branch" and b != a + 1)
    assert taken >= 5                                      # the loop's back edge, once per iteration
    extra = refill[-1][0] - base[-1][0]
    assert 0.9 * 12 * taken <= extra <= 12 * taken


def _uneven(groups: int) -> int:
    tgt = with_overrides(load_target("ps4"), {"cus": 1, "cu.wave_slots_per_simd": 1})
    compiled = compile_kernel(MB / "uneven_waves.cl", tgt)
    program = parse(compiled, tgt)
    items = groups * 128
    launch = Launch(kernel="uneven_waves", global_size=(items,), local_size=(128,),
                    args=(BufferArg("dst", np.zeros(items, np.float32)), ScalarArg("n", np.array(400, np.int32))))
    trace = emulate_launch(compiled, program, launch).trace
    return simulate_dispatch(trace, program, tgt, kernel=compiled).cycles


def test_a_finished_wave_frees_its_slot_before_its_group_ends():
    """One CU of 4 SIMDs with one wave slot each holds two groups of a long and a short wave. Freed per group, a
    third group waits for a long wave to end (twice the time); freed per wave, it starts in the short waves' slots
    and runs beside the long waves."""
    two, three = _uneven(2), _uneven(3)
    assert three < 1.1 * two
