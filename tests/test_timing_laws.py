"""Microbenchmarks (shaders/microbench, compiled by the real clang-16) against the laws the timing model must obey.
Traces are synthetic (straight-line code: every wave runs the whole program in order) with explicit address
patterns; dispatches are small (often one CU via --set cus=1) to keep the tests fast."""
from __future__ import annotations

import functools

import numpy as np
import pytest

from gcnsim.compile import compile_source
from gcnsim.isa.parser import program_from_kernel
from gcnsim.paths import SHADERS_DIR
from gcnsim.targets import load_target, with_overrides
from gcnsim.timing import simulate_dispatch, timing_spec
from gcnsim.timing.lds import bank_cycles
from gcnsim.timing.listeners import IssueLog
from gcnsim.timing.synthetic import synthetic_trace
from gcnsim.emu.trace import MemoryAccess

pytestmark = pytest.mark.toolchain
MB = SHADERS_DIR / "microbench"


@functools.lru_cache(maxsize=None)
def kernel(name: str, target: str = "ps4", entry: str | None = None, **defines):
    compiled = compile_source(MB / f"{name}.cl", target, kernel=entry,
                              defines={k: str(v) for k, v in defines.items()})[0]
    return compiled, program_from_kernel(compiled)


def target(name: str, **overrides):
    return with_overrides(load_target(name), overrides) if overrides else load_target(name)


def opcode_issue_gaps(log: IssueLog, program, opcode_prefix: str) -> list[int]:
    """Issue-time gaps between back-to-back one-dword instructions (pc, pc + 1) that both start with opcode_prefix
    (instructions with a literal are 2 dwords and may pay the fetch-block penalty, tested elsewhere)."""
    def match(pc):
        inst = program.instructions[pc]
        return inst.opcode.startswith(opcode_prefix) and inst.size_bytes == 4
    pairs = zip(log.issues, log.issues[1:])
    return [b[0] - a[0] for a, b in pairs if b[2] == a[2] + 1 and match(a[2]) and match(b[2])]


@pytest.mark.parametrize("tname", ["ps4", "hd7970", "r9-nano"])
def test_single_wave_independent_valu_issue_4_cycles_apart(tname):
    compiled, program = kernel("valu_fma", tname, ADD_ONLY=1, ITERS=8)
    log = IssueLog()
    simulate_dispatch(synthetic_trace(program, global_size=64, local_size=64), program, tname, kernel=compiled,
                      listeners=[log])
    gaps = opcode_issue_gaps(log, program, "v_add_f32")
    assert len(gaps) >= 60
    assert set(gaps) == {4}


@pytest.mark.parametrize("tname", ["ps4", "xb1", "vega64"])
def test_quarter_rate_chain_issues_16_cycles_apart(tname):
    compiled, program = kernel("valu_trans", tname)
    log = IssueLog()
    simulate_dispatch(synthetic_trace(program, global_size=64, local_size=64), program, tname, kernel=compiled,
                      listeners=[log])
    gaps = opcode_issue_gaps(log, program, "v_rsq_f32")
    assert len(gaps) >= 28 and set(gaps) == {16}


@pytest.mark.parametrize("tname", ["ps4", "xb1"])
def test_alu_bound_kernel_reaches_but_never_exceeds_peak_flops(tname):
    compiled, program = kernel("valu_fma", tname, ITERS=512)
    tgt = target(tname, cus=1)
    spec = timing_spec(tgt)
    waves = spec.simds * spec.wave_slots_per_simd
    r = simulate_dispatch(synthetic_trace(program, global_size=64 * waves, local_size=64), program, tgt,
                          kernel=compiled)
    peak_per_cycle = spec.cus * 128
    assert r.flops <= peak_per_cycle * r.cycles
    # steady state: the fixed dispatch start-up and drain (target figures) are not ALU time
    busy = r.cycles - spec.dispatch_overhead_cycles - spec.drain_overhead_cycles
    assert r.flops >= 0.95 * peak_per_cycle * busy
    assert r.utilisation["valu"] <= 1.0


def test_streaming_kernel_scales_with_cus_until_dram_rate():
    compiled, program = kernel("stream_copy")
    trace = synthetic_trace(program, global_size=64 * 2048, local_size=64)
    from gcnsim.timing.dram_model import sustained_gbps
    sustained = sustained_gbps(load_target("ps4"), copy=True)   # a copy: the calibrated DRAM's read+write rate
    rates = {}
    for cus in (1, 2, 4, 18):
        r = simulate_dispatch(trace, program, target("ps4", cus=cus), kernel=compiled)
        assert r.dram_gbps <= sustained * 1.01
        rates[cus] = r.dram_gbps
    assert rates[2] > 1.7 * rates[1]          # CU-bound: twice the CUs, nearly twice the rate
    assert rates[18] >= 0.85 * sustained      # saturated: approaches the sustained DRAM rate
    assert rates[18] < 1.5 * rates[4]         # ... and more CUs no longer help much


def _per_wave_cycles(name, vgprs, pattern="linear", waves=80, **defines):
    compiled, program = kernel(name, **defines)
    tgt = target("ps4", cus=1)
    r = simulate_dispatch(synthetic_trace(program, global_size=64 * waves, local_size=64, default=pattern),
                          program, tgt, kernel=compiled, vgprs=vgprs)
    return r, r.cycles / waves


def test_latency_chain_gets_faster_per_wave_with_occupancy_alu_work_does_not():
    chain = [_per_wave_cycles("load_chain", v)[1] for v in (256, 128, 64, 24)]   # 1, 2, 4, 10 waves per SIMD
    assert all(a > 1.2 * b for a, b in zip(chain, chain[1:]))
    alu = [_per_wave_cycles("valu_fma", v, waves=40, ADD_ONLY=1, ITERS=256)[1] for v in (256, 64, 24)]
    assert max(alu) <= 1.1 * min(alu)


def test_uncoalesced_chain_saturates_on_the_vector_memory_path():
    # random gathers touch 64 lines per load: the CU's L1/texture path (64 B/clk) saturates with few waves
    few = _per_wave_cycles("load_chain", 64, pattern="random:3")[1]
    many = _per_wave_cycles("load_chain", 24, pattern="random:3")[1]
    assert many >= 0.9 * few


def test_fewer_resident_waves_when_vgprs_rise_hide_less_latency():
    r10, t10 = _per_wave_cycles("load_chain", 24)
    r2, t2 = _per_wave_cycles("load_chain", 128)
    assert (r10.waves_per_simd, r2.waves_per_simd) == (10, 2)
    assert r2.achieved_waves_per_simd < r10.achieved_waves_per_simd
    assert t2 > 3 * t10
    # the same vmcnt wait per wave, but with 2 waves nothing else covers it: the SIMDs sit idle
    idle10 = r10.stalls["idle_slot"] / r10.total_wave_cycles
    idle2 = r2.stalls["idle_slot"] / r2.total_wave_cycles
    assert idle2 > idle10


@pytest.mark.parametrize("stride", [1, 2, 4, 8, 16, 32, 64])
def test_lds_bank_cycles_follow_the_address_pattern(stride):
    lanes = np.arange(64, dtype=np.uint8)
    access = MemoryAccess(addresses=(lanes.astype(np.uint64) * 4 * stride), lanes=lanes, bytes_per_lane=4,
                          space="lds")
    # two half-waves of 32 lanes, 32 banks: a stride of s dwords puts gcd(s, 32) lanes on one bank
    assert bank_cycles(access, 32, 4) == 2 * np.gcd(stride, 32)
    broadcast = MemoryAccess(addresses=np.zeros(64, dtype=np.uint64), lanes=lanes, bytes_per_lane=4, space="lds")
    assert bank_cycles(broadcast, 32, 4) == 2


def test_lds_conflicts_cost_end_to_end():
    def run(stride):
        compiled, program = kernel("lds_stride", STRIDE=stride)

        def pattern(inst, lanes):
            return (lanes * stride + int(inst.modifiers.get("offset0", 0))) * 4
        trace = synthetic_trace(program, global_size=64 * 8, local_size=64, lds_default=pattern)
        return simulate_dispatch(trace, program, target("ps4", cus=1), kernel=compiled)
    base, bad = run(1), run(32)
    lds_cycles = {s: r.utilisation["lds"] * r.cycles for s, r in ((1, base), (32, bad))}
    # ds_read2_b32: stride 1 needs 2 cycles per half-wave (64 dwords), stride 32 puts 32 dwords on one bank
    assert lds_cycles[32] / lds_cycles[1] == pytest.approx(16, rel=0.1)
    assert bad.cycles > base.cycles


def test_write_backs_count_against_the_dram_rate():
    # 2 MiB read + 2 MiB written through a 512 KiB L2: dirty lines are written back during and after the waves;
    # the dispatch is not over before its write traffic is, so bytes / time never exceeds the DDR3 rate
    compiled, program = kernel("stream_copy", "xb1")
    trace = synthetic_trace(program, global_size=64 * 2048, local_size=64)
    r = simulate_dispatch(trace, program, "xb1", kernel=compiled)
    assert r.bytes["dram"] >= 4 * 2 ** 20 - 512 * 1024
    from gcnsim.timing.dram_model import sustained_gbps
    sustained = sustained_gbps(load_target("xb1"), copy=True)    # DDR3's calibrated read+write rate, clients off
    assert 0.8 * sustained <= r.dram_gbps <= sustained * 1.01


def _single_wave_gaps(entry: str, tname: str, prefix: str) -> list[int]:
    compiled, program = kernel("rate_chain", tname, entry=entry)
    log = IssueLog()
    simulate_dispatch(synthetic_trace(program, global_size=64, local_size=64), program, tname, kernel=compiled,
                      listeners=[log])
    def match(pc):
        return program.instructions[pc].opcode.startswith(prefix)
    pairs = zip(log.issues, log.issues[1:])
    return [b[0] - a[0] for a, b in pairs if b[2] == a[2] + 1 and match(a[2]) and match(b[2])]


@pytest.mark.parametrize("tname,cycles", [("ps4", 16), ("xb1", 16)])
def test_v_fma_f32_is_quarter_rate_without_fast_fma(tname, cycles):
    assert set(_single_wave_gaps("fma_chain", tname, "v_fma_f32")) == {cycles}


def test_v_fma_f32_is_full_rate_on_tahiti():
    gaps = _single_wave_gaps("fma_chain", "hd7970", "v_fma_f32")
    # full rate; a VOP3 outside its fetch block's first 3 dwords adds the 4-cycle GCN 1.0 penalty
    assert min(gaps) == 4 and set(gaps) <= {4, 8}


@pytest.mark.parametrize("tname,cycles", [("ps4", 64), ("hd7970", 16), ("r9-290x", 32)])
def test_fp64_chain_runs_at_the_chips_fp64_rate(tname, cycles):
    assert set(_single_wave_gaps("dp_chain", tname, "v_fma_f64")) == {cycles}


def test_s_sleep_idles_64_clocks_per_unit():
    compiled, program = kernel("rate_chain", "ps4", entry="sleep_wave")
    r = simulate_dispatch(synthetic_trace(program, global_size=64, local_size=64), program, "ps4", kernel=compiled)
    assert r.stalls["sleep"] == 64 * 4 - 4      # s_sleep 4: its own issue period counts as issued
