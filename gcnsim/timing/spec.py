"""The immutable timing spec: every number the model uses, read from a Target (figures and their sources live in
the target TOML files, never here). Mutable simulation state lives in the unit files; this record never changes
during a run, so one spec can be shared by many dispatches."""
from __future__ import annotations

from dataclasses import dataclass

from ..errors import BadInput
from ..targets.spec import Target
from .dram_model import channels as dram_channels
from .dram_model import direction_gbps
from .texture_rates import TextureRates


@dataclass(frozen=True)
class TimingSpec:
    target: str
    generation: str
    clock_mhz: float
    shader_engines: int
    cus: int
    # compute unit
    simds: int
    lanes_per_simd: int
    wave_size: int
    wave_slots_per_simd: int
    max_waves: int
    max_workgroups_per_cu: int
    max_single_wave_workgroups_per_cu: int
    barrier_slots: int
    # issue and ALU cadence
    issue_period_cycles: int
    valu_cycles: int
    quarter_rate_cycles: int
    fp64_cycles: int
    fma_full_rate: bool
    long_instruction_penalty_cycles: int
    # register files and LDS (allocation)
    vgprs_per_lane: int
    vgpr_granule: int
    sgprs_per_simd: int
    sgpr_granule: int
    lds_bytes_per_cu: int
    lds_granule_bytes: int
    lds_banks: int
    lds_bank_bytes: int
    # latencies (cycles)
    lds_latency_cycles: int
    smem_hit_cycles: int
    smem_miss_cycles: int
    export_cycles: int
    barrier_cycles: int
    # counters
    vmcnt_max: int
    lgkmcnt_max: int
    expcnt_max: int
    # vector memory
    l1_bytes: int
    line_bytes: int
    l1_bytes_per_clock: int
    l1_latency_cycles: int
    address_lanes_per_clock: int
    data_bytes_per_clock: int
    scalar_cache_bytes: int
    scalar_cache_cus: int
    icache_bytes: int
    icache_cus: int
    fetch_block_bytes: int
    l2_bytes: int
    l2_slices: int
    l2_bytes_per_clock_per_slice: int
    l2_latency_cycles: int
    dram_bytes_per_clock: float          # sustained read rate (dram_model: refresh, activations, other clients)
    dram_latency_cycles: int
    esram_bytes: int
    esram_bytes_per_clock: float         # one direction
    esram_latency_cycles: int
    dram_write_bytes_per_clock: float    # writes, with the read/write turnaround amortised (dram_model)
    dram_channels: int                   # lines interleaved over the channels (bus width / channel width)
    esram_mixed_bytes_per_clock: float   # reads and writes together (0: no ESRAM)
    vcc_salu_delay_cycles: int           # VALU write of VCC -> a SALU instruction reading it
    taken_branch_cycles: int             # instruction-buffer refill after a taken branch
    texture_rates: TextureRates          # per-wave texture-path rates by instruction kind (texture_rates.py)
    l1_ways: int                         # set associativity (0: fully associative)
    l2_ways: int
    scalar_cache_ways: int
    # dispatch
    wave_launch_cycles: int
    dispatch_overhead_cycles: int
    drain_overhead_cycles: int

    @property
    def peak_flops_per_cycle(self) -> int:
        """FP32 multiply-add peak per clock: CUs x SIMDs x lanes x 2."""
        return self.cus * self.simds * self.lanes_per_simd * 2

    def cycles_to_ms(self, cycles: float) -> float:
        return cycles / (self.clock_mhz * 1000.0)


def _bytes_per_clock(gbps: float, clock_mhz: float) -> float:
    """GB/s (10^9 bytes/s) -> bytes per shader clock."""
    return gbps * 1e9 / (clock_mhz * 1e6)


def spec_from_target(target: Target) -> TimingSpec:
    """Flatten a GCN Target into the model's spec. Raises BadInput for a target the model cannot run."""
    missing = [name for name in ("vgpr", "sgpr", "lds", "latency", "l1", "scalar_cache", "icache", "l2",
                                 "texture", "waitcnt") if getattr(target, name) is None]
    if not target.is_gcn or missing:
        raise BadInput(f"target {target.name!r} ({target.family}) cannot be simulated: the timing model covers GCN "
                       f"targets only (missing sections: {', '.join(missing) or 'none'}); pick a GCN target "
                       f"(see `gcnsim targets`)")
    cu, alu, lat, mem = target.cu, target.alu, target.latency, target.memory
    esram = target.esram
    read_gbps, write_gbps = direction_gbps(target)
    return TimingSpec(
        target=target.name, generation=target.generation, clock_mhz=float(target.clock_mhz),
        shader_engines=target.shader_engines, cus=target.cus,
        simds=cu.simds, lanes_per_simd=cu.lanes_per_simd, wave_size=cu.wave_size,
        wave_slots_per_simd=cu.wave_slots_per_simd, max_waves=cu.max_waves, max_workgroups_per_cu=cu.max_workgroups,
        max_single_wave_workgroups_per_cu=cu.max_single_wave_workgroups, barrier_slots=cu.barrier_slots,
        issue_period_cycles=alu.issue_period_cycles, valu_cycles=alu.valu_cycles,
        quarter_rate_cycles=alu.quarter_rate_cycles,
        fp64_cycles=max(alu.valu_cycles, round(alu.valu_cycles / alu.fp64_rate)),
        fma_full_rate=alu.fma_full_rate, long_instruction_penalty_cycles=alu.long_instruction_penalty_cycles,
        vgprs_per_lane=target.vgpr.per_lane, vgpr_granule=target.vgpr.granule,
        sgprs_per_simd=target.sgpr.total_per_simd, sgpr_granule=target.sgpr.granule,
        lds_bytes_per_cu=target.lds.bytes_per_cu, lds_granule_bytes=target.lds.granule_bytes,
        lds_banks=target.lds.banks, lds_bank_bytes=target.lds.bank_bytes,
        lds_latency_cycles=lat.lds_cycles, smem_hit_cycles=lat.smem_cycles, smem_miss_cycles=lat.smem_miss_cycles,
        export_cycles=lat.export_cycles, barrier_cycles=lat.barrier_cycles,
        vmcnt_max=target.waitcnt.vmcnt_max, lgkmcnt_max=target.waitcnt.lgkmcnt_max,
        expcnt_max=target.waitcnt.expcnt_max,
        l1_bytes=target.l1.size_bytes, line_bytes=target.l1.line_bytes,
        l1_bytes_per_clock=target.l1.bytes_per_clock, l1_latency_cycles=target.l1.latency_cycles,
        address_lanes_per_clock=target.texture.address_lanes_per_clock,
        data_bytes_per_clock=target.texture.data_bytes_per_clock,
        scalar_cache_bytes=target.scalar_cache.size_bytes, scalar_cache_cus=target.scalar_cache.cus_sharing,
        icache_bytes=target.icache.size_bytes, icache_cus=target.icache.cus_sharing,
        fetch_block_bytes=target.icache.fetch_block_bytes,
        l2_bytes=target.l2.size_bytes, l2_slices=target.l2.slices,
        l2_bytes_per_clock_per_slice=target.l2.bytes_per_clock_per_slice, l2_latency_cycles=target.l2.latency_cycles,
        dram_bytes_per_clock=_bytes_per_clock(read_gbps, target.clock_mhz),
        dram_latency_cycles=mem.dram_latency_cycles,
        esram_bytes=esram.size_bytes if esram else 0,
        esram_bytes_per_clock=_bytes_per_clock(esram.gbps, target.clock_mhz) if esram else 0.0,
        esram_latency_cycles=esram.latency_cycles if esram else 0,
        dram_write_bytes_per_clock=_bytes_per_clock(write_gbps, target.clock_mhz),
        dram_channels=dram_channels(target),
        esram_mixed_bytes_per_clock=_bytes_per_clock(esram.mixed_gbps or esram.peak_gbps, target.clock_mhz)
        if esram else 0.0,
        vcc_salu_delay_cycles=alu.vcc_salu_delay_cycles or alu.issue_period_cycles,
        taken_branch_cycles=alu.taken_branch_cycles or 0,
        texture_rates=TextureRates.from_target(target),
        l1_ways=target.l1.ways or 0, l2_ways=target.l2.ways or 0, scalar_cache_ways=target.scalar_cache.ways or 0,
        wave_launch_cycles=target.dispatch.wave_launch_cycles,
        dispatch_overhead_cycles=target.dispatch.dispatch_overhead_cycles,
        drain_overhead_cycles=target.dispatch.drain_overhead_cycles,
    )
