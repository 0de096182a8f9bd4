"""The Xbox One memory plan (effects/esram.py): every effect's ESRAM-resident surfaces fit the budget left by the
900p lighting target and depth buffer at every pass; `dram-only` places nothing; on xb1 the resident surfaces move
their bytes through the ESRAM, not DDR3, and PS4 ignores the plan."""
from __future__ import annotations

import json

import numpy as np
import pytest

from effects import esram
from effects.registry import list_effects


def test_budget_is_the_esram_minus_the_reserved_frame_surfaces():
    assert esram.esram_size_bytes("xb1") == 32 * 1024 * 1024
    assert esram.budget_bytes("xb1") == 32 * 1024 * 1024 - 1600 * 900 * (8 + 4)
    assert esram.esram_size_bytes("ps4") == 0


@pytest.mark.parametrize("size", ["small", "full"])
@pytest.mark.parametrize("effect", sorted(e.name for e in list_effects()))
def test_every_effect_plan_fits_its_budget(effect, size):
    fx = next(e for e in list_effects() if e.name == effect)
    plan = fx.plan("default", size)
    assert plan.esram, f"{effect}: nothing placed in ESRAM"
    used = {b.resource for p in plan.passes for b in p.args if hasattr(b, "resource")}
    assert set(plan.esram) <= used | {o for p in plan.passes for o in p.output_names}
    assert esram.peak_usage(plan) <= esram.budget_bytes("xb1"), esram.usage_per_pass(plan)
    assert fx.plan("dram-only", size).esram == ()


def test_fit_is_greedy_in_priority_order_and_never_overflows():
    fog = next(e for e in list_effects() if e.name == "fog")
    plan = fog.plan("default", "full")
    sizes = esram.surface_bytes(plan)
    # the 160x90x64 RGBA16F froxel volume (7.4 MB) goes first, the accumulated volume fits beside it
    assert plan.esram[:2] == ("froxels", "volume") and sizes["froxels"] == 160 * 90 * 64 * 8
    deeper = fog.plan("slices128", "full")                 # 2 x 14.7 MB: the accumulated volume no longer fits
    assert sizes["froxels"] * 4 > esram.budget_bytes("xb1")
    assert "froxels" in deeper.esram and "volume" not in deeper.esram
    assert esram.peak_usage(deeper) <= esram.budget_bytes("xb1")


@pytest.mark.toolchain
@pytest.mark.pocl
def test_esram_resident_surfaces_move_no_ddr3_bytes():
    from effects.runner import effect_ref
    from gcnsim.api import compile_passes, time_dispatch
    rows = {}
    for variant, target in (("default", "xb1"), ("dram-only", "xb1"), ("default", "ps4")):
        for p, kernel in compile_passes(effect_ref("fog", variant, "small"), target):
            launch = p.launch
            if p.name == "esm_blur_x":      # reads esm_raw, writes esm_x: both resident by default
                placements = {a.name: a.placement for a in launch.args if hasattr(a, "placement")}
                rows[variant, target] = (placements, time_dispatch(kernel, launch, target).bytes)
    placements, moved = rows["default", "xb1"]
    assert placements["src"] == placements["dst"] == "esram"
    assert moved["dram"] == 0 and moved["esram"] > 0
    _, moved = rows["dram-only", "xb1"]
    assert moved["esram"] == 0 and moved["dram"] > 0
    _, moved = rows["default", "ps4"]
    assert moved["esram"] == 0 and moved["dram"] > 0        # PS4 has no ESRAM: main memory


@pytest.mark.toolchain
@pytest.mark.pocl
def test_simulate_json_reports_pools_and_the_plan_on_xb1(run_cli):
    code, out, err = run_cli(["simulate", "fog:esm_blur_x", "--target", "xb1", "--size", "small", "--json"])
    assert code == 0, err
    doc = json.loads(out)
    plan = doc["memory_plan"]
    assert plan["esram_budget_bytes"] == esram.budget_bytes("xb1")
    assert [r["resource"] for r in plan["esram_resident"]][:2] == ["froxels", "volume"]
    assert {"dram", "esram"} <= set(doc["passes"][0]["bytes"])
    assert np.isclose(sum(r["bytes"] for r in plan["esram_reserved"]), 1600 * 900 * 12)


def test_surface_bytes_are_the_formats_texel_bytes():
    gi = next(e for e in list_effects() if e.name == "gi")
    plan = gi.plan("default", "full")
    sizes = esram.surface_bytes(plan)
    assert sizes["lit"] == 1920 * 1080 * 4                   # R11G11B10F: one dword per texel (data: 3 x float32)
    assert sizes["bounce"] == 1920 * 1080 * 8                # RGBA16F buffer
    assert "lit" in plan.esram and "bounce" not in plan.esram
