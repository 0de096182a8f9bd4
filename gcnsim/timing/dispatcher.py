"""What one wave and one workgroup of a kernel allocate, and the occupancy rule the dispatcher (placement.py) works
under: how many workgroups fit one CU and how many waves one SIMD can hold at best."""
from __future__ import annotations

from dataclasses import dataclass

from ..occupancy import waves_per_simd_by, workgroups_per_cu_limit


def _align(value: int, granule: int) -> int:
    return -(-max(value, 1) // granule) * granule


@dataclass(frozen=True)
class WaveResources:
    """What one wave and one group of this kernel allocate (rounded to the hardware granules)."""
    vgprs: int
    sgprs: int
    lds_bytes: int          # per workgroup
    waves_per_group: int

    @classmethod
    def for_kernel(cls, spec, vgprs: int, sgprs: int, lds_bytes: int, waves_per_group: int) -> "WaveResources":
        return cls(vgprs=_align(vgprs, spec.vgpr_granule), sgprs=_align(sgprs, spec.sgpr_granule),
                   lds_bytes=_align(lds_bytes, spec.lds_granule_bytes) if lds_bytes > 0 else 0,
                   waves_per_group=waves_per_group)


def static_waves_per_simd(spec, res: WaveResources) -> int:
    """The hardware occupancy rule for one SIMD (what the dispatcher can reach at best): the static occupancy's own
    rule (gcnsim.occupancy.waves_per_simd_by) on the timing spec's figures."""
    by = waves_per_simd_by(waves_per_group=res.waves_per_group, simds=spec.simds,
                           wave_slots_per_simd=spec.wave_slots_per_simd, vgprs_per_lane=spec.vgprs_per_lane,
                           vgprs_allocated=res.vgprs, sgprs_per_simd=spec.sgprs_per_simd, sgprs_allocated=res.sgprs,
                           lds_bytes_per_cu=spec.lds_bytes_per_cu, lds_allocated_bytes=res.lds_bytes,
                           workgroups_per_cu=group_limit(spec, res))
    return max(0, min(by.values()))


def resident_group_limit(spec, res: WaveResources) -> int:
    """The workgroup counter the dispatcher checks as it places groups (the hardware's own limit: 16 groups of
    several waves, 40 single-wave ones); the wave limits are its wave-slot and per-CU wave counters, freed wave by
    wave. While every resident group is whole this gives group_limit's number of groups."""
    return spec.max_single_wave_workgroups_per_cu if res.waves_per_group == 1 else spec.max_workgroups_per_cu


def group_limit(spec, res: WaveResources) -> int:
    """Workgroups per CU by the workgroup and wave limits (gcnsim.occupancy.workgroups_per_cu_limit)."""
    return workgroups_per_cu_limit(res.waves_per_group, simds=spec.simds, wave_slots_per_simd=spec.wave_slots_per_simd,
                                   max_waves=spec.max_waves, max_workgroups=spec.max_workgroups_per_cu,
                                   max_single_wave_workgroups=spec.max_single_wave_workgroups_per_cu)
