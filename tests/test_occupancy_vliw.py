"""The TeraScale occupancy rule (gcnsim.occupancy_vliw) on hand-checked cases, and on real cypress kernels."""
from __future__ import annotations

import csv
import io
import json
import sys
from pathlib import Path

import pytest
import subprocess

from gcnsim.compile import compile_source
from gcnsim.errors import BadInput
from gcnsim.occupancy_vliw import gpr_pool, kernel_vliw_occupancy, vliw_occupancy
from gcnsim.paths import SHADERS_DIR
from gcnsim.targets import load_target

GCNSIM = str(Path(sys.executable).with_name("gcnsim"))
HD5870 = load_target("hd5870")


def test_the_pool_is_the_compute_stage_limit():
    # 256 per lane slot - 2 x 4 clause temporaries = 248, but the LS stage's dynamic limit is 240
    assert gpr_pool(HD5870) == 240


@pytest.mark.parametrize("gprs, stack, lds, group, waves, limiter", [
    (3, 1, 1024, 256, 24, "waves"),      # nothing binds below the 24-wavefront limit (496 / 20 engines)
    (20, 1, 0, 256, 12, "gprs"),         # 240 // 20 = 12 wavefronts = 3 groups of 4
    (50, 1, 0, 256, 4, "gprs"),          # 240 // 50 = 4: exactly one group of 4
    (60, 2, 0, 64, 4, "gprs"),           # 240 // 60 = 4 single-wave groups
    (2, 0, 0, 64, 8, "workgroup"),       # 8 work-groups per SIMD engine x 1 wave
    (3, 0, 16384, 64, 2, "lds"),         # 32768 // 16384 = 2 groups
    (3, 100, 0, 64, 5, "stack"),         # 512 // 100 = 5 wavefronts' stacks
    (100, 1, 0, 256, 0, "gprs"),         # 240 // 100 = 2 < 4 wavefronts of one group: does not fit
])
def test_golden_rows(gprs, stack, lds, group, waves, limiter):
    occ = vliw_occupancy(HD5870, gprs_128bit=gprs, stack_size=stack, lds_bytes=lds, group_size=group)
    assert (occ.waves_per_simd, occ.limiter) == (waves, limiter)


def test_headroom_names_the_gprs_for_one_more_group():
    occ = vliw_occupancy(HD5870, gprs_128bit=20, stack_size=1, lds_bytes=0, group_size=256)
    (h,) = occ.headroom
    assert (h.resource, h.limit, h.free, h.next_waves_per_simd) == ("gprs", 15, 5, 16)   # 240 // 16 = 15
    lds = vliw_occupancy(HD5870, gprs_128bit=3, stack_size=0, lds_bytes=16384, group_size=64).headroom[0]
    assert (lds.limit, lds.next_waves_per_simd) == (10752, 3)   # 32768 / 3 = 10922, down to the 256-byte granule


def test_bad_input():
    with pytest.raises(BadInput, match="group size 1024 must be 1..256"):
        vliw_occupancy(HD5870, gprs_128bit=3, stack_size=0, lds_bytes=0, group_size=1024)
    with pytest.raises(BadInput, match="no VLIW occupancy figures"):
        vliw_occupancy(load_target("ps4"), gprs_128bit=3, stack_size=0, lds_bytes=0, group_size=64)


def test_a_real_kernel_uses_its_compiled_gprs_and_stack():
    (k,) = compile_source(SHADERS_DIR / "starter" / "lds_reduce.cl", "hd5870", kernel="lds_reduce_256")
    occ = kernel_vliw_occupancy(k, HD5870)
    assert occ.gprs_128bit == k.config_registers[0x288D4] & 0xFF and occ.stack_size == (
        k.config_registers[0x288D4] >> 8) & 0xFF
    assert (occ.group_size, occ.lds_bytes) == (256, 1024)


def _cli(*argv):
    return subprocess.run([GCNSIM, *argv], capture_output=True, text=True)


def test_cli_json_and_csv_have_no_gcn_only_fields():
    copy = str(SHADERS_DIR / "starter" / "copy.cl")
    proc = _cli("occupancy", copy, "--target", "hd5870", "--json")
    assert proc.returncode == 0, proc.stderr
    (row,) = json.loads(proc.stdout)
    assert not {"vgprs", "sgprs", "by_vgprs", "by_sgprs", "vgpr_spills"} & set(row)
    assert row["gprs_128bit"] >= 1 and row["limiter"] == "workgroup" and row["waves_per_simd"] == 8
    pressure = str(SHADERS_DIR / "starter" / "vgpr_pressure.cl")
    out = _cli("occupancy", copy, pressure, "--target", "hd5870", "--csv")
    assert out.returncode == 1     # a batch with failed kernels
    rows = {r["KERNEL"]: r for r in csv.DictReader(io.StringIO(out.stdout))}
    assert rows["copy"]["USED_SGPRs"] == "" and rows["copy"]["GPRS_128BIT"] == str(row["gprs_128bit"])
    assert "register allocation failed" in rows["live_200"]["ERROR"] and rows["live_120"]["WAVES_PER_SIMD"]


def test_cli_refuses_gcn_options_and_xenos():
    proc = _cli("occupancy", "--vgprs", "4", "--sgprs", "8", "--target", "hd5870")
    assert proc.returncode == 2 and "are GCN figures" in proc.stderr and "Traceback" not in proc.stderr
    proc = _cli("occupancy", str(SHADERS_DIR / "starter" / "copy.cl"), "--target", "xenos")
    assert proc.returncode == 2 and "no occupancy rule applies" in proc.stderr
