"""The workgroup dispatcher (SPI): places workgroups, in dispatch order, on the CUs whose wave slots, VGPRs, SGPRs,
LDS and workgroup/barrier slots allow, walking the CUs round-robin across shader engines; a group's waves all go to
one CU, spread over its SIMDs. Each shader engine launches one wave every wave_launch_cycles. When a group's last
wave ends its resources return and the next groups are placed."""
from __future__ import annotations

from dataclasses import dataclass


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


class CuSlots:
    """Free resources of one CU (mutable)."""
    __slots__ = ("index", "shader_engine", "wave_slots", "vgprs", "sgprs", "lds_bytes", "groups", "barriers")

    def __init__(self, spec, index: int):
        self.index = index
        self.shader_engine = index % spec.shader_engines
        self.wave_slots = [spec.wave_slots_per_simd] * spec.simds
        self.vgprs = [spec.vgprs_per_lane] * spec.simds
        self.sgprs = [spec.sgprs_per_simd] * spec.simds
        self.lds_bytes = spec.lds_bytes_per_cu
        self.groups = 0
        self.barriers = 0


def static_waves_per_simd(spec, res: WaveResources) -> int:
    """The hardware occupancy rule for one SIMD (what the dispatcher below can reach at best)."""
    by_vgpr = spec.vgprs_per_lane // res.vgprs
    by_sgpr = spec.sgprs_per_simd // res.sgprs
    groups = _group_limit(spec, res)
    if res.lds_bytes:
        groups = min(groups, spec.lds_bytes_per_cu // res.lds_bytes)
    by_groups = -(-groups * res.waves_per_group // spec.simds)
    return max(0, min(spec.wave_slots_per_simd, by_vgpr, by_sgpr, by_groups))


def _group_limit(spec, res: WaveResources) -> int:
    if res.waves_per_group == 1:
        return spec.max_single_wave_workgroups_per_cu
    return min(spec.max_workgroups_per_cu, spec.simds * spec.wave_slots_per_simd // res.waves_per_group)


class Dispatcher:
    def __init__(self, spec, res: WaveResources, num_groups: int, start_cycle: int):
        self.spec = spec
        self.res = res
        self.cus = [CuSlots(spec, i) for i in range(spec.cus)]
        self.next_group = 0
        self.num_groups = num_groups
        self.group_limit = _group_limit(spec, res)
        self.se_next_launch = [start_cycle] * spec.shader_engines
        self._cursor = 0
        if static_waves_per_simd(spec, res) == 0:
            from ..errors import BadInput
            raise BadInput(f"a workgroup of {res.waves_per_group} waves with {res.vgprs} VGPRs, {res.sgprs} SGPRs and "
                           f"{res.lds_bytes} bytes of LDS does not fit one CU of {spec.target}")

    def _simds_for(self, cu: CuSlots) -> list[int] | None:
        """SIMD of each wave of one group on `cu`, or None when the group does not fit there now."""
        res, spec = self.res, self.spec
        if cu.groups >= self.group_limit or cu.lds_bytes < res.lds_bytes:
            return None
        if res.waves_per_group > 1 and cu.barriers >= spec.barrier_slots:
            return None
        slots, vgprs, sgprs = list(cu.wave_slots), list(cu.vgprs), list(cu.sgprs)
        chosen = []
        for _ in range(res.waves_per_group):
            best = -1
            for s in range(spec.simds):
                if slots[s] > 0 and vgprs[s] >= res.vgprs and sgprs[s] >= res.sgprs:
                    if best < 0 or slots[s] > slots[best]:
                        best = s
            if best < 0:
                return None
            slots[best] -= 1
            vgprs[best] -= res.vgprs
            sgprs[best] -= res.sgprs
            chosen.append(best)
        return chosen

    def place(self, t: int) -> list[tuple[int, int, list[int], list[int]]]:
        """Place as many next groups as fit now: [(group, cu, simd per wave, launch cycle per wave)]."""
        placed = []
        ncu = len(self.cus)
        while self.next_group < self.num_groups:
            for step in range(ncu):
                cu = self.cus[(self._cursor + step) % ncu]
                simds = self._simds_for(cu)
                if simds is not None:
                    break
            else:
                break
            self._commit(cu, simds)
            self._cursor = (cu.index + 1) % ncu
            se = cu.shader_engine
            launches = []
            for _ in simds:
                start = max(t, self.se_next_launch[se])
                self.se_next_launch[se] = start + self.spec.wave_launch_cycles
                launches.append(start)
            placed.append((self.next_group, cu.index, simds, launches))
            self.next_group += 1
        return placed

    def _commit(self, cu: CuSlots, simds: list[int]) -> None:
        res = self.res
        for s in simds:
            cu.wave_slots[s] -= 1
            cu.vgprs[s] -= res.vgprs
            cu.sgprs[s] -= res.sgprs
        cu.lds_bytes -= res.lds_bytes
        cu.groups += 1
        cu.barriers += res.waves_per_group > 1

    def release(self, cu_index: int, simds: list[int]) -> None:
        cu, res = self.cus[cu_index], self.res
        for s in simds:
            cu.wave_slots[s] += 1
            cu.vgprs[s] += res.vgprs
            cu.sgprs[s] += res.sgprs
        cu.lds_bytes += res.lds_bytes
        cu.groups -= 1
        cu.barriers -= res.waves_per_group > 1
