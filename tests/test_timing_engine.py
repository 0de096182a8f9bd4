"""Timing model invariants: every wave-slot cycle accounted once, determinism, static bounds (hypothesis),
multi-pass sequences, the views (annotation, timeline), and the llvm-mca cross-check."""
from __future__ import annotations

import functools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from gcnsim.compile import compile_source
from gcnsim.isa.parser import program_from_kernel
from gcnsim.jsonout import dumps
from gcnsim.paths import SHADERS_DIR
from gcnsim.targets import load_target, with_overrides
from gcnsim.timing.annotate import COLUMNS
from gcnsim.timing import (STALL_CATEGORIES, plot_timeline, render_annotation, simulate_dispatch, simulate_sequence,
                           timing_spec)
from gcnsim.timing.bounds import static_bound_cycles
from gcnsim.timing.crosscheck import llvm_mca_block
from gcnsim.timing.synthetic import synthetic_trace

pytestmark = pytest.mark.toolchain
MB = SHADERS_DIR / "microbench"


@functools.lru_cache(maxsize=None)
def kernel(name: str, target: str = "ps4", **defines):
    compiled = compile_source(MB / f"{name}.cl", target, defines={k: str(v) for k, v in defines.items()})[0]
    return compiled, program_from_kernel(compiled)


def run(name, tname="ps4", waves=8, local=64, overrides=None, **defines):
    compiled, program = kernel(name, **defines)
    tgt = with_overrides(load_target(tname), overrides) if overrides else load_target(tname)
    trace = synthetic_trace(program, global_size=64 * waves, local_size=local)
    return simulate_dispatch(trace, program, tgt, kernel=compiled), program, trace, tgt


@pytest.mark.parametrize("name,tname", [("stream_copy", "ps4"), ("load_chain", "xb1"), ("lds_stride", "hd7970"),
                                        ("valu_trans", "r9-nano")])
def test_stall_categories_sum_to_all_wave_slot_cycles(name, tname):
    r, program, _, tgt = run(name, tname, waves=24)
    assert tuple(r.stalls) == STALL_CATEGORIES
    assert all(v >= 0 for v in r.stalls.values())
    spec = timing_spec(tgt)
    assert sum(r.stalls.values()) == r.total_wave_cycles == spec.cus * 4 * 10 * r.cycles
    per_inst = sum(row.issued_cycles + row.stall_cycles for row in r.instructions)
    assert per_inst == r.total_wave_cycles - r.stalls["idle_slot"]
    assert sum(row.issues for row in r.instructions) == r.wave_instructions == 24 * len(program.instructions)


def test_identical_inputs_give_byte_identical_json():
    first = run("load_chain", "ps4", waves=40)[0]
    kernel.cache_clear()
    second = run("load_chain", "ps4", waves=40)[0]
    assert dumps(first) == dumps(second)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(name=st.sampled_from(["stream_copy", "load_chain", "valu_trans", "lds_stride"]),
       tname=st.sampled_from(["ps4", "xb1", "hd7970", "vega64"]), waves=st.integers(1, 48),
       cus=st.integers(1, 6), local=st.sampled_from([64, 128, 256]))
def test_simulated_cycles_never_beat_the_static_bound(name, tname, waves, cus, local):
    waves = -(-waves * 64 // local) * local // 64
    r, program, trace, tgt = run(name, tname, waves=waves, local=local, overrides={"cus": cus})
    assert r.cycles >= static_bound_cycles(trace, program, timing_spec(tgt))
    assert r.dram_gbps <= tgt.memory.dram_gbps + 1e-9
    assert 0 <= r.utilisation["valu"] <= 1 and 0 <= r.utilisation["vmem"] <= 1


def test_multi_wave_groups_meet_at_barriers():
    r, *_ = run("lds_stride", "ps4", waves=16, local=256, STRIDE=2)
    assert r.workgroups == 4 and r.waves == 16
    assert r.resources["waves_per_group"] == 4


def test_sequence_total_includes_the_gaps_and_keeps_the_l2():
    compiled, program = kernel("stream_copy")
    trace = synthetic_trace(program, global_size=64 * 64, local_size=64)
    seq = simulate_sequence([(trace, program, compiled), (trace, program, compiled)], "ps4", names=["a", "b"])
    a, b = seq.passes
    assert seq.total_cycles == a.result.cycles + b.result.cycles
    assert seq.total_ms > seq.pass_sum_ms
    assert b.start_cycle == a.result.cycles
    # the second pass re-reads the same 256 KiB: it is in the L2 now, so it moves less DRAM and hits the L2
    assert b.result.hit_rates["l2"] > 0.9 > (a.result.hit_rates["l2"] or 0)
    assert b.result.cycles < a.result.cycles


def test_esram_placement_uses_the_esram_pool():
    compiled, program = kernel("stream_copy", "xb1")
    trace = synthetic_trace(program, global_size=64 * 256, local_size=64)
    names = sorted(trace.buffer_placement)
    main = simulate_dispatch(trace, program, "xb1", kernel=compiled)
    esram_trace = synthetic_trace(program, global_size=64 * 256, local_size=64,
                                  placement={n: "esram" for n in names})
    fast = simulate_dispatch(esram_trace, program, "xb1", kernel=compiled)
    assert main.bytes["esram"] == 0 and fast.bytes["esram"] > 0
    assert fast.cycles < main.cycles      # 109 GB/s ESRAM vs 68 GB/s DDR3


def test_annotation_and_timeline(tmp_path):
    from gcnsim.isa.liveness import liveness
    r, program, *_ = run("load_chain", "ps4", waves=40)
    text = render_annotation(program, r, liveness(program))
    assert " v  " in text and " s " in text
    lines = text.splitlines()
    # a title, the column legend, the column header, then one line per instruction (labels end with ":")
    assert len([line for line in lines if not line.endswith(":")]) == 2 + len(COLUMNS) + len(program.instructions)
    waits = [line for line in lines if "s_waitcnt vmcnt(0)" in line]
    assert waits and all("vmcnt" in line.split("s_waitcnt")[0] for line in waits)
    path = tmp_path / "timeline.png"
    plot_timeline(r, path)
    assert path.stat().st_size > 10_000
    tl = r.timeline
    assert abs(sum(tl.resident_waves_per_simd) * tl.bucket_cycles * 72 - (r.total_wave_cycles
               - r.stalls["idle_slot"])) < 0.01 * r.total_wave_cycles


@pytest.mark.parametrize("name,defines", [("valu_fma", {"ADD_ONLY": 1, "ITERS": 8}), ("valu_trans", {})])
def test_issue_bound_cycles_agree_with_llvm_mca(name, defines):
    """One wave's issue-bound cycles (everything but memory waits) vs llvm-mca's block throughput x 4.
    llvm-mca does not model quarter-rate SIMD occupancy: add 12 cycles per quarter-rate op to its figure."""
    compiled, program = kernel(name, **defines)
    r = simulate_dispatch(synthetic_trace(program, global_size=64, local_size=64), program, "ps4", kernel=compiled)
    mca = llvm_mca_block(program, "bonaire")
    spec = timing_spec("ps4")
    quarter = sum(1 for i in program.instructions if i.unit in ("valu_trans", "valu_int_mul"))
    expected = 4 * mca["block_rthroughput"] + (spec.quarter_rate_cycles - spec.valu_cycles) * quarter
    ours = r.stalls["issued"] + r.stalls["fetch"] + r.stalls["dependency"] + r.stalls["issue_conflict"]
    assert ours == pytest.approx(expected, rel=0.10)


@pytest.mark.parametrize("shader, margin", [("copy", 0.35), ("image_sample", 0.40), ("sampler_shared", 0.35)])
def test_single_wave_latency_is_near_acos_estimate(shader, margin):
    """ACO's "Latency" statistic (RADV, straight-line GLSL) vs one simulated wave without the dispatch overheads.
    Documented margin 35%: ours pays a cold L1+L2+DRAM miss (620 cycles) where ACO assumes 320 per VMEM; 40% for
    image_sample, whose image instructions also take GPUOpen's 16 clocks per wave (4 addresses a clock)."""
    compiled = compile_source(SHADERS_DIR / "starter" / f"{shader}.comp", "ps4", compiler="aco")[0]
    program = program_from_kernel(compiled)
    assert not any(i.unit == "branch" for i in program.instructions)
    r = simulate_dispatch(synthetic_trace(program, global_size=64, local_size=64), program, "ps4", kernel=compiled)
    spec = timing_spec("ps4")
    ours = r.cycles - spec.dispatch_overhead_cycles - spec.drain_overhead_cycles
    assert ours == pytest.approx(compiled.statistics["Latency"], rel=margin)


def test_bad_inputs_are_named_errors():
    from gcnsim.errors import BadInput
    compiled, program = kernel("stream_copy")
    trace = synthetic_trace(program, global_size=64, local_size=64)
    with pytest.raises(BadInput, match="GCN targets only"):
        simulate_dispatch(trace, program, "xenos", kernel=compiled)
    with pytest.raises(BadInput, match="does not fit one CU"):
        simulate_dispatch(trace, program, "ps4", vgprs=300)
    other = program_from_kernel(kernel("valu_fma")[0])
    with pytest.raises(BadInput, match="different compiles"):
        simulate_dispatch(synthetic_trace(other, global_size=64, local_size=64), program, "ps4")


def test_cu_sampling_matches_the_full_run_on_uniform_work():
    compiled, program = kernel("load_chain")
    trace = synthetic_trace(program, global_size=64 * 18 * 12, local_size=64)
    full = simulate_dispatch(trace, program, "ps4", kernel=compiled)
    sampled = simulate_dispatch(trace, program, "ps4", kernel=compiled, cu_sample=2)
    assert sampled.time_ms == pytest.approx(full.time_ms, rel=0.03)
    assert (sampled.waves, sampled.workgroups, sampled.wave_instructions) == (full.waves, full.workgroups,
                                                                              full.wave_instructions)
    assert sum(sampled.stalls.values()) == sampled.total_wave_cycles
    assert any("sampled 2 of 18 CUs" in note for note in sampled.notes)
    seq_full = simulate_sequence([(trace, program, compiled)] * 2, "ps4")
    seq_sampled = simulate_sequence([(trace, program, compiled)] * 2, "ps4", cu_sample=2)
    assert seq_sampled.total_ms == pytest.approx(seq_full.total_ms, rel=0.03)
