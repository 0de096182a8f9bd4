"""GLSL/HLSL compute shaders through RADV (ACO and LLVM back ends) on the emulator give lavapipe's results: every
launch in shaders/launches that names a .comp/.glsl/.hlsl source, on ps4 (GFX7), hd7970 (GFX6) and r9-nano (GFX8)
(exact integers, the documented float bound)."""
from __future__ import annotations

import functools
import tomllib

import numpy as np
import pytest

from gcnsim.compile import compile_source
from gcnsim.emu import emulate
from gcnsim.emu.check import compare_outputs, unorm_image_names
from gcnsim.launchfile import load_launch
from gcnsim.paths import SHADERS_DIR

pytestmark = [pytest.mark.toolchain]
TARGETS = ("ps4", "hd7970", "r9-nano")
SHADER_SUFFIXES = (".comp", ".glsl", ".hlsl")
LAUNCHES = sorted(p for p in (SHADERS_DIR / "launches").glob("*.toml")
                  if tomllib.loads(p.read_text()).get("source", "").endswith(SHADER_SUFFIXES))


def _source(path):
    return SHADERS_DIR / tomllib.loads(path.read_text())["source"]


@functools.lru_cache(maxsize=None)
def _reference(path):
    from gcnsim.lavapipe import run_launch
    launch = load_launch(path)
    kernel = compile_source(_source(path), "ps4", kernel=launch.kernel)[0]
    return run_launch(kernel, launch)


def test_every_starter_shader_family_has_a_launch():
    names = {p.stem for p in LAUNCHES}
    assert len(LAUNCHES) >= 28
    assert {"glsl_copy", "glsl_alu_chain", "glsl_sgpr_pressure", "glsl_lds_limit", "glsl_vgpr_live_160",
            "glsl_image_sample", "glsl_image_load", "hlsl_sample_vs_load_SampleProbes", "glsl_sampler_shared",
            "hlsl_sampler_lesson_PerTextureSamplers", "glsl_raymarch", "glsl_pom", "glsl_gi_runtime"} <= names
    sources = {tomllib.loads(p.read_text())["source"] for p in LAUNCHES}
    shaders = {str(p.relative_to(SHADERS_DIR)) for suffix in SHADER_SUFFIXES for p in SHADERS_DIR.rglob(f"*{suffix}")}
    assert shaders <= sources, f"shaders without a launch file: {sorted(shaders - sources)}"


@pytest.mark.parametrize("compiler", ("aco", "llvm"))
@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("path", LAUNCHES, ids=lambda p: p.stem)
def test_shaders_match_lavapipe(path, target, compiler):
    launch = load_launch(path)
    kernel = compile_source(_source(path), target, kernel=launch.kernel, compiler=compiler)[0]
    result = emulate(kernel, launch, record=False)
    checks = compare_outputs(result.outputs, _reference(path), "lavapipe", unorm_image_names(launch))
    failures = [c.describe() for c in checks if not c.ok]
    assert not failures, f"{kernel.name} on {target} ({compiler}): " + "; ".join(failures)


def test_lavapipe_really_runs_the_shader():
    """The reference is not the input echoed back: copy.comp's dst becomes src, alu_chain's data changes."""
    copy = _reference(SHADERS_DIR / "launches" / "glsl_copy.toml")
    assert np.array_equal(copy["dst"], copy["src"])
    launch = load_launch(SHADERS_DIR / "launches" / "glsl_alu_chain.toml")
    assert not np.allclose(_reference(SHADERS_DIR / "launches" / "glsl_alu_chain.toml")["data"], launch.args[0].data)
    sampled = _reference(SHADERS_DIR / "launches" / "glsl_image_sample.toml")["result"]    # filtered rgba8 texels
    assert sampled.shape == (1, 32, 32, 4) and len(np.unique(sampled)) > 100


def test_emulator_check_fails_on_a_wrong_push_constant():
    """A different push constant changes the emulator's result: the check against lavapipe then fails."""
    import dataclasses
    path = SHADERS_DIR / "launches" / "glsl_alu_chain.toml"
    launch = load_launch(path)
    args = list(launch.args)
    args[2] = dataclasses.replace(args[2], value=np.array(7, np.uint32))        # iterations 6 -> 7
    kernel = compile_source(_source(path), "ps4", kernel=launch.kernel)[0]
    result = emulate(kernel, dataclasses.replace(launch, args=tuple(args)), record=False)
    assert not all(c.ok for c in compare_outputs(result.outputs, _reference(path), "lavapipe"))


def test_unorm_images_compare_within_one_lsb():
    from gcnsim.emu.check import compare_outputs
    ref = {"img": np.array([10, 200, 0, 255], np.uint8)}
    assert compare_outputs({"img": np.array([11, 199, 0, 255], np.uint8)}, ref, unorm_images=("img",))[0].ok
    assert not compare_outputs({"img": np.array([12, 200, 0, 255], np.uint8)}, ref, unorm_images=("img",))[0].ok
    assert not compare_outputs({"img": np.array([11, 200, 0, 255], np.uint8)}, ref)[0].ok     # buffers: exact


def test_only_filtered_unorm8_texels_get_the_lsb():
    """image_sample.comp filters float texels into an rgba8 image: exact. sampler_shared.comp filters rgba8 texels
    (llvmpipe's 8-bit fixed-point weights, the emulator's float ones): its rgba8 result within 1 LSB."""
    assert unorm_image_names(load_launch(SHADERS_DIR / "launches" / "glsl_image_sample.toml")) == ()
    assert unorm_image_names(load_launch(SHADERS_DIR / "launches" / "glsl_sampler_shared.toml")) == ("result",)


@pytest.mark.parametrize("compiler", ("aco", "llvm"))
@pytest.mark.parametrize("target", TARGETS)
def test_descriptor_set_table(target, compiler):
    """15 sets do not fit in RADV's user SGPRs: its code loads each set's address from a table (user SGPR 2). The
    emulator builds the table; lavapipe (8 sets at most) runs the same code with every set folded into set 0."""
    from gcnsim.lavapipe import run_launch
    folder = SHADERS_DIR.parent / "tests" / "shaders" / "radv"
    launch = load_launch(folder / "descriptor_sets.toml")
    kernel = compile_source(folder / "descriptor_sets.comp", target, compiler=compiler)[0]
    assert [a["kind"] for a in kernel.radv_abi["user_data"]][:2] == ["ring_offsets", "descriptor_set_table"]
    reference = run_launch(kernel, launch)
    inputs = [launch.arg(f"v{i}").data.astype(np.float64) for i in range(1, 15)]
    assert np.allclose(reference["v0"], np.sum(inputs, axis=0), rtol=1e-5)     # lavapipe really ran it
    checks = compare_outputs(emulate(kernel, launch, record=False).outputs, reference, "lavapipe")
    assert all(c.ok for c in checks), "; ".join(c.describe() for c in checks if not c.ok)


RADV_TESTS = SHADERS_DIR.parent / "tests" / "shaders" / "radv"


@pytest.mark.parametrize("compiler", ("aco", "llvm"))
@pytest.mark.parametrize("target", TARGETS)
def test_group_counts_pointer_shared_memory_and_atomics(target, compiler):
    """gl_NumWorkGroups: ACO declares the 64-bit group-count pointer as two 1-SGPR arguments (the emulator refused
    such shaders: 'RADV declared SGPR arguments of sizes [2, 1, 1, 1, 1, 1]')."""
    from gcnsim.lavapipe import run_launch
    launch = load_launch(RADV_TESTS / "num_workgroups.toml")
    kernel = compile_source(RADV_TESTS / "num_workgroups.comp", target, compiler=compiler)[0]
    reference = run_launch(kernel, launch)
    assert reference["hits"].tolist() == [160] * 4 and reference["data"][0] == 63 * 4
    checks = compare_outputs(emulate(kernel, launch, record=False).outputs, reference, "lavapipe")
    assert all(c.ok for c in checks), "; ".join(c.describe() for c in checks if not c.ok)


def test_subgroup_operations_are_refused_by_the_check(run_cli, tmp_path):
    """lavapipe's subgroups are 8 lanes, GCN's waves 64: --check refuses before any work, simulate alone runs."""
    source = tmp_path / "reduce.comp"
    source.write_text((RADV_TESTS / "num_workgroups.comp").read_text().replace(
        "#version 450\n", "#version 450\n#extension GL_KHR_shader_subgroup_arithmetic : require\n").replace(
        "tile[63 - gl_LocalInvocationIndex]", "subgroupAdd(tile[63 - gl_LocalInvocationIndex])"))
    launch = tmp_path / "reduce.toml"
    launch.write_text((RADV_TESTS / "num_workgroups.toml").read_text().replace('"num_workgroups"', '"reduce"'))
    code, _, err = run_cli(["simulate", source, "--launch", launch, "--check", "--no-timing"])
    assert code == 2 and "subgroup operations (SPIR-V GroupNonUniform, GroupNonUniformArithmetic)" in err
    assert "emulating" not in err
    code, _, err = run_cli(["simulate", source, "--launch", launch, "--no-timing", "--json"])
    assert code == 0, err


@pytest.mark.parametrize("compiler", ("aco", "llvm"))
@pytest.mark.parametrize("target", TARGETS)
def test_subgroup_reductions_over_64_lanes(target, compiler):
    """subgroupAdd / subgroupInclusiveAdd: GFX8 code reduces with DPP (row_shr, row_bcast, mirrors: exit 2 'the DPP
    form' before), RADV-LLVM's GFX6/7 code with ds_swizzle_b32 offset:swizzle(QUAD_PERM, ...) (an ISA parse error
    before). Compared with numpy: lavapipe's subgroups are 8 lanes."""
    launch = load_launch(RADV_TESTS / "subgroup_add.toml")
    kernel = compile_source(RADV_TESTS / "subgroup_add.comp", target, compiler=compiler)[0]
    out = emulate(kernel, launch, record=False).outputs
    lanes = np.arange(256).reshape(4, 64)
    assert np.array_equal(out["data"], np.repeat(lanes.sum(axis=1), 64).astype(np.float32))
    assert np.array_equal(out["sums"], np.cumsum(lanes, axis=1).reshape(-1))
    if target == "r9-nano":
        assert "_dpp" in kernel.isa_text


@pytest.mark.parametrize("compiler", ("aco", "llvm"))
@pytest.mark.parametrize("target", TARGETS)
def test_uniform_atomic_reduced_across_the_wave(target, compiler):
    from gcnsim.lavapipe import run_launch
    launch = load_launch(RADV_TESTS / "uniform_atomic.toml")
    kernel = compile_source(RADV_TESTS / "uniform_atomic.comp", target, compiler=compiler)[0]
    reference = run_launch(kernel, launch)
    assert reference["hits"].tolist() == [2016 * (g + 1) for g in range(4)]
    checks = compare_outputs(emulate(kernel, launch, record=False).outputs, reference, "lavapipe")
    assert all(c.ok for c in checks), "; ".join(c.describe() for c in checks if not c.ok)


@pytest.mark.parametrize("compiler", ("aco", "llvm"))
@pytest.mark.parametrize("target", TARGETS)
def test_r11g11b10f_texture_and_storage_image(target, compiler):
    """lavapipe takes R11G11B10F images as packed words (it refused them before); its stores round toward zero,
    the emulator's to nearest even: within one step of each channel's small float, and no more."""
    from gcnsim.emu.check import small_float_image_names
    from gcnsim.lavapipe import run_launch
    launch = load_launch(RADV_TESTS / "r11g11b10f.toml")
    kernel = compile_source(RADV_TESTS / "r11g11b10f.comp", target, compiler=compiler)[0]
    reference = run_launch(kernel, launch)
    assert reference["result"].shape == (1, 32, 32, 3) and len(np.unique(reference["result"])) > 100
    emulated = emulate(kernel, launch, record=False).outputs
    names = small_float_image_names(launch)
    assert names == ("result",)
    checks = compare_outputs(emulated, reference, "lavapipe", small_float_images=names)
    assert all(c.ok for c in checks), "; ".join(c.describe() for c in checks if not c.ok)
    assert not compare_outputs(emulated, reference, "lavapipe")[0].ok        # not bit-equal: the rounding differs


def test_small_float_images_allow_one_step_only():
    value = np.array([[[[0.375, 1.0, 2.0]]]], np.float32)
    one_step = np.array([[[[0.375 + 2 ** -8, 1.0, 2.0]]]], np.float32)       # G: 6-bit mantissa at 0.25-0.5
    two_steps = np.array([[[[0.375 + 2 ** -7, 1.0, 2.0]]]], np.float32)
    assert compare_outputs({"i": one_step}, {"i": value}, small_float_images=("i",))[0].ok
    assert not compare_outputs({"i": two_steps}, {"i": value}, small_float_images=("i",))[0].ok
