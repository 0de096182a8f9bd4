"""gcnsim simulate end to end: a launch file on the emulator, --check against PoCL, --json, faults and runaways,
an effect pass."""
from __future__ import annotations

import json

import pytest

from gcnsim.paths import SHADERS_DIR

LAUNCHES = SHADERS_DIR / "launches"
pytestmark = [pytest.mark.toolchain, pytest.mark.pocl]


def test_copy_check_passes_in_text(run_cli):
    code, out, err = run_cli(["simulate", LAUNCHES / "copy.cl", "--launch", LAUNCHES / "copy.toml", "--check"])
    assert code == 0, err
    assert "check vs PoCL: pass" in out and "dst: 1000 elements match" in out and "gfx7 (bonaire)" in out


def test_json_document(run_cli):
    code, out, err = run_cli(["simulate", LAUNCHES / "alu.cl", "--launch", LAUNCHES / "alu.toml", "--check",
                              "--target", "r9-nano", "--json"])
    assert code == 0, err
    doc = json.loads(out)
    for key in ("version", "model", "toolchain", "target_config"):
        assert key in doc
    assert doc["check"] == "pass" and doc["generation"] == "gfx8" and doc["target"] == "r9-nano"
    assert doc["waves"] == 8 and doc["wave_instructions"] > 1000
    assert {b["name"] for b in doc["buffers"]} >= {"out_f", "out_u", "out_i"}
    mix = doc["instructions_by_unit"]
    # a[i], b[i] and two libclc log2 table lookups per wave
    assert sum(mix.values()) == doc["wave_instructions"] and mix["vmem_load"] == 4 * doc["waves"]
    assert 0.5 < doc["valu_lane_utilisation"] < 1.0           # the data-dependent loop diverges


def test_without_check_is_skipped(run_cli):
    code, out, _ = run_cli(["simulate", LAUNCHES / "copy.cl", "--launch", LAUNCHES / "copy.toml", "--json",
                            "--target", "hd7970"])
    assert code == 0 and json.loads(out)["check"] == "skipped"


def test_out_of_bounds_fault_exits_1_naming_the_buffer(run_cli, tmp_path):
    text = (LAUNCHES / "copy.toml").read_text().replace('name = "dst"\ntype = "buffer"\ndtype = "float32"\n'
                                                       'count = 1000', 'name = "dst"\ntype = "buffer"\n'
                                                       'dtype = "float32"\ncount = 100')
    launch = tmp_path / "short.toml"
    launch.write_text(text)
    code, _, err = run_cli(["simulate", LAUNCHES / "copy.cl", "--launch", launch])
    assert code == 1
    assert "workgroup (1, 0, 0), wave 0, lane 36" in err and "argument 'dst'" in err and "400 bytes" in err
    assert "buffer_store_dword" in err


def test_runaway_wave_exits_1_naming_the_loop(run_cli):
    code, _, err = run_cli(["simulate", LAUNCHES / "spin.cl", "--launch", LAUNCHES / "spin.toml",
                            "--max-instructions", "3000"])
    assert code == 1 and "more than 3000 instructions" in err and "back-branching at PC" in err


def test_bad_input_exits_2(run_cli, tmp_path):
    code, _, err = run_cli(["simulate", LAUNCHES / "copy.cl"])
    assert code == 2 and "--launch" in err
    bad = tmp_path / "bad.toml"
    bad.write_text('kernel = "copy"\nglobal = [64]\nlocal = [64]\n')
    code, _, err = run_cli(["simulate", LAUNCHES / "copy.cl", "--launch", bad])
    assert code == 2 and "arguments" in err
    code, _, err = run_cli(["simulate", "fog:nonexistent", "--size", "small"])
    assert code == 2 and "no pass" in err


def test_effect_pass_with_check(run_cli):
    code, out, err = run_cli(["simulate", "fog:accumulate", "--size", "small", "--check", "--json"])
    assert code == 0, err
    doc = json.loads(out)
    assert doc["effect"] == "fog" and [p["pass"] for p in doc["passes"]] == ["accumulate"]
    assert doc["passes"][0]["check"] == "pass" and "target_config" in doc


def test_targets_and_sources_outside_the_emulator_are_bad_input(run_cli):
    code, _, err = run_cli(["simulate", LAUNCHES / "copy.cl", "--launch", LAUNCHES / "copy.toml", "--target",
                            "xenos"])
    assert code == 2 and "GFX6-GFX9" in err
    code, _, err = run_cli(["simulate", SHADERS_DIR / "starter" / "copy.comp", "--launch", LAUNCHES / "copy.toml"])
    assert code == 2 and "args[0] (src) field 'binding'" in err and "set 0 binding 0 storage_buffer" in err
    code, _, err = run_cli(["simulate", SHADERS_DIR / "starter" / "copy.metal", "--launch", LAUNCHES / "copy.toml"])
    assert code == 2 and "OpenCL C" in err and ".comp" in err


# ---- GLSL/HLSL through RADV, checked against lavapipe --------------------------------------------------------
def test_glsl_shader_check_against_lavapipe_with_timing(run_cli):
    code, out, err = run_cli(["simulate", SHADERS_DIR / "starter" / "alu_chain.comp", "--launch",
                              LAUNCHES / "glsl_alu_chain.toml", "--check", "--target", "r9-nano"])
    assert code == 0, err
    assert "check vs lavapipe: pass" in out and "data: 512 elements match" in out and "predicted" in out


def test_glsl_shader_json_names_the_reference(run_cli):
    code, out, err = run_cli(["simulate", SHADERS_DIR / "starter" / "copy.comp", "--launch",
                              LAUNCHES / "glsl_copy.toml", "--check", "--json", "--compiler", "llvm"])
    assert code == 0, err
    doc = json.loads(out)
    assert doc["reference"] == "lavapipe" and doc["check"] == "pass" and doc["time_ms"] > 0


def test_glsl_launch_errors_name_the_argument(run_cli, tmp_path):
    text = (LAUNCHES / "glsl_alu_chain.toml").read_text()
    bad = tmp_path / "bad_binding.toml"
    bad.write_text(text.replace("binding = 0", "binding = 3"))
    code, _, err = run_cli(["simulate", SHADERS_DIR / "starter" / "alu_chain.comp", "--launch", bad])
    assert code == 2 and "args[0] (data): the shader has no descriptor at set 0 binding 3" in err
    bad.write_text(text.replace('dtype = "float4"', 'dtype = "float2"').replace(
        "value = [0.5, -0.25, 0.125, 0.75]", "value = [0.5, -0.25]"))
    code, _, err = run_cli(["simulate", SHADERS_DIR / "starter" / "alu_chain.comp", "--launch", bad])
    assert code == 2 and "args[1] (k) field 'dtype': push-constant member 'k' is a vec4 (16 bytes)" in err
    bad.write_text(text[:text.index("[[args]]\nname = \"iterations\"")])
    code, _, err = run_cli(["simulate", SHADERS_DIR / "starter" / "alu_chain.comp", "--launch", bad])
    assert code == 2 and "1 scalar arguments but the shader's push-constant block has 2 members" in err


def test_hlsl_register_shifts_reach_the_emulator_and_lavapipe(run_cli, tmp_path):
    """--shift-* moves the bindings of both sides: RADV's code (the emulator) and lavapipe's run of the same SPIR-V
    (before, simulate compiled without the shifts and lavapipe rebuilt the SPIR-V with the default ones)."""
    text = (LAUNCHES / "hlsl_sample_vs_load_SampleProbes.toml").read_text()
    moved = text.replace("binding = 128", "binding = 20").replace("binding = 144", "binding = 30").replace(
        "binding = 208", "binding = 40").replace('path = "hlsl_probe_params.npy"',
                                                 f'path = "{LAUNCHES / "hlsl_probe_params.npy"}"')
    launch = tmp_path / "shifted.toml"
    launch.write_text(moved)
    source = tmp_path / "probes.inc"                     # any suffix with --lang hlsl
    source.write_text((SHADERS_DIR / "starter" / "sample_vs_load.hlsl").read_text())
    code, out, err = run_cli(["simulate", source, "--lang", "hlsl", "--launch", launch, "--check", "--no-timing",
                              "--shift-s", "20", "--shift-u", "30", "--shift-b", "40", "--json"])
    assert code == 0, err
    doc = json.loads(out)
    assert doc["reference"] == "lavapipe" and doc["check"] == "pass"
    code, _, err = run_cli(["simulate", source, "--lang", "hlsl", "--launch", launch, "--no-timing"])
    assert code == 2 and "no descriptor at set 0 binding 20" in err and "binding 128 sampler" in err
