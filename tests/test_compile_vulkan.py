"""GLSL/HLSL front end against the real toolchain: glslang, spirv-val, spirv-cross and RADV on a null device.

Golden values are what RADV 22.3.6 (Debian bookworm) printed; a Mesa update may change them legitimately."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcnsim.compile import cache, radv, reflection, sgpr_breakdown, vulkan
from gcnsim.compile.bindings import BindingShifts
from gcnsim.compile.vulkan import compile_vulkan
from gcnsim.errors import BadInput, ToolchainError
from gcnsim.paths import SHADERS_DIR

pytestmark = pytest.mark.toolchain
STARTER = SHADERS_DIR / "starter"


@pytest.fixture(autouse=True, scope="module")
def _private_cache(tmp_path_factory):
    """A cold cache of our own: the tests compile for real, once per (shader, target, compiler)."""
    mp = pytest.MonkeyPatch()
    mp.setenv("GCNSIM_CACHE_DIR", str(tmp_path_factory.mktemp("vk-cache")))
    mp.delenv("GCNSIM_NO_CACHE", raising=False)
    yield
    mp.undo()


def one(path, target, **kw):
    kernels = compile_vulkan(path, target, **kw)
    assert len(kernels) == 1
    return kernels[0]


def test_fields_equal_radv_statistics_from_an_independent_worker_run(tmp_path):
    kernel = one(STARTER / "raymarch.comp", "r9-nano")
    spv = tmp_path / "r.spv"
    subprocess.run(["glslangValidator", "-V", "--target-env", "vulkan1.1", "-o", str(spv),
                    str(STARTER / "raymarch.comp")], check=True, capture_output=True)
    reflected = json.loads(subprocess.run(["spirv-cross", str(spv), "--reflect", "--output", "/dev/stdout"],
                                          check=True, capture_output=True, text=True).stdout)
    request = {"spirv_path": str(spv), "entry": "main", "bindings": reflection.reflected_bindings(reflected),
               "push_constant_bytes": reflection.push_constant_bytes(reflected)}
    (tmp_path / "xdg").mkdir()
    proc = subprocess.run([sys.executable, str(radv.WORKER)], input=json.dumps(request), text=True,
                          capture_output=True, env=radv.worker_env("fiji", "aco", str(tmp_path / "xdg")))
    reply = json.loads(proc.stdout)
    assert reply["device_name"] == "Null hardware (RADV FIJI)"
    stats = reply["executables"][0]["statistics"]
    assert (kernel.vgprs, kernel.sgprs, kernel.code_bytes, kernel.lds_bytes) == (
        stats["VGPRs"], stats["SGPRs"], stats["Code size"], stats["LDS size"])
    assert kernel.compiler_waves_per_simd == stats["Subgroups per SIMD"]
    for name in ("Instructions", "Latency", "Inverse Throughput", "SMEM Clause", "Pre-Sched VGPRs"):
        assert kernel.statistics[name] == stats[name]
    # golden: RADV 22.3.6 ACO on Fiji
    assert (kernel.vgprs, kernel.sgprs, kernel.code_bytes, kernel.compiler_waves_per_simd) == (36, 80, 1320, 7)


def test_aco_and_llvm_on_gfx8_both_give_their_own_disassembly():
    aco = one(STARTER / "copy.comp", "r9-nano")
    llvm = one(STARTER / "copy.comp", "r9-nano", compiler="llvm")
    assert (aco.compiler, llvm.compiler) == ("aco", "llvm")
    assert aco.isa_source.startswith("RADV ACO") and llvm.isa_source.startswith("RADV LLVM")
    for k in (aco, llvm):
        assert "buffer_load_dwordx4" in k.isa_text and "s_endpgm" in k.isa_text
        assert 0 < k.vgprs <= 256 and 0 < k.sgprs <= 104 and k.code_bytes % 4 == 0 and k.code_bytes > 0
        assert k.reqd_work_group_size == (64, 1, 1) and k.name == "copy" and k.language == "glsl"
    assert "Instructions" in aco.statistics and "Instructions" not in llvm.statistics   # ACO-only figures


def _listed_code_bytes(isa_text: str) -> int:
    """Bytes of the encodings printed after the instructions (not ACO's constant data, not comments)."""
    rows = [line.split(";", 1) for line in isa_text.splitlines() if ";" in line]
    return 4 * sum(len(hexwords.split()) for text, hexwords in rows
                   if text.strip() and not text.strip().startswith(".") and
                   all(len(w) == 8 for w in hexwords.split()))


def test_gfx7_aco_code_is_decoded_by_the_clrxdisasm_stand_in():
    aco = one(STARTER / "image_sample.comp", "ps4")
    assert aco.mcpu == "bonaire" and aco.compiler == "aco"
    assert "GFX6/7 code decoded by gcnsim's clrxdisasm stand-in" in aco.isa_source
    assert "image_sample" in aco.isa_text and "s_endpgm" in aco.isa_text
    assert _listed_code_bytes(aco.isa_text) == aco.code_bytes    # every byte of ACO's code is in the listing
    # golden: ACO's own figures differ from LLVM's (32 vs 24 SGPRs): statistics really are ACO's
    llvm = one(STARTER / "image_sample.comp", "ps4", compiler="llvm")
    assert (aco.vgprs, aco.sgprs, aco.code_bytes) == (8, 32, 180)
    assert (llvm.vgprs, llvm.sgprs, llvm.code_bytes) == (8, 24, 200)


def test_gfx6_aco_without_the_decoder_takes_isa_text_from_radv_llvm_clearly_labelled(monkeypatch):
    monkeypatch.setattr(radv, "clrxdisasm_dir", lambda: None)
    monkeypatch.setattr(vulkan, "_code_stamps", lambda: ("without the GFX6/7 decoder",))   # its own cache key
    aco = one(STARTER / "image_sample.comp", "hd7970")
    assert aco.warnings == (f"{STARTER / 'image_sample.comp'}: main: gcnsim's GFX6/7 decoder could not spell ACO's "
                            f"code (it is not installed): the ISA text is RADV's LLVM backend's code for the same "
                            f"SPIR-V, the statistics are ACO's",)
    assert "ACO prints no GFX6/7 disassembly" in aco.isa_source and "statistics are ACO's" in aco.isa_source
    assert "image_sample" in aco.isa_text
    assert _listed_code_bytes(aco.isa_text) == 200 != aco.code_bytes == 180   # LLVM's code, ACO's figures


def test_hlsl_entry_points_are_found_and_selectable():
    both = compile_vulkan(STARTER / "sampler_lesson.hlsl", "ps4", compiler="llvm")
    assert [k.name for k in both] == ["PerTextureSamplers", "SharedSampler"]
    shared = one(STARTER / "sampler_lesson.hlsl", "ps4", compiler="llvm", entry="SharedSampler")
    assert shared.language == "hlsl" and shared.statistics == both[1].statistics
    assert any("-e SharedSampler -S comp" in c for c in shared.command)
    with pytest.raises(BadInput, match="PerTextureSamplers, SharedSampler"):
        compile_vulkan(STARTER / "sampler_lesson.hlsl", "ps4", entry="CSMain")


def test_one_sampler_per_texture_costs_sgprs_the_talks_lesson_measured():
    per = one(STARTER / "sampler_per_texture.comp", "ps4", compiler="llvm")
    shared = one(STARTER / "sampler_shared.comp", "ps4", compiler="llvm")
    assert per.sgprs > shared.sgprs                       # 56 vs 48 on bonaire
    assert per.compiler_waves_per_simd < shared.compiler_waves_per_simd   # 9 vs 10 waves
    b_per, b_shared = per.statistics, shared.statistics
    assert b_per["sgpr_breakdown.declared.sampler_descriptors"] == 32
    assert b_shared["sgpr_breakdown.declared.sampler_descriptors"] == 4
    assert b_per["sgpr_breakdown.sampler_descriptors"] == 32 and b_shared["sgpr_breakdown.sampler_descriptors"] == 4
    assert b_per["sgpr_breakdown.image_descriptors"] == b_shared["sgpr_breakdown.image_descriptors"] == 72
    hlsl = compile_vulkan(STARTER / "sampler_lesson.hlsl", "ps4", compiler="llvm")
    assert hlsl[0].sgprs > hlsl[1].sgprs


def test_breakdown_of_a_buffer_only_shader():
    k = one(STARTER / "copy.comp", "hd7970", compiler="llvm")
    s = k.statistics
    assert s["sgpr_breakdown.buffer_descriptors"] == s["sgpr_breakdown.declared.buffer_descriptors"] == 8
    assert s["sgpr_breakdown.image_descriptors"] == s["sgpr_breakdown.sampler_descriptors"] == 0
    assert s["sgpr_breakdown.descriptor_total"] == 8 and s["sgpr_breakdown.sgprs"] == k.sgprs


def test_reflection_sizes_push_constants_and_bindings(tmp_path):
    spv = tmp_path / "a.spv"
    subprocess.run(["glslangValidator", "-V", "-o", str(spv), str(STARTER / "alu_chain.comp")], check=True,
                   capture_output=True)
    reflected = reflection.reflect(spv, spv)
    assert reflection.push_constant_bytes(reflected) == 20          # vec4 k + uint iterations
    (binding,) = reflection.reflected_bindings(reflected)
    assert {k: binding[k] for k in ("set", "binding", "type", "count", "name")} == \
        {"set": 0, "binding": 0, "type": "storage_buffer", "count": 1, "name": "Data"}
    # what a launch is checked against: `vec4 data[]` from byte 0, 16 bytes a element
    assert binding["runtime_offset_bytes"] == 0 and binding["runtime_stride_bytes"] == 16
    assert [m["name"] for m in binding["members"]] == ["data"]


def test_vgpr_ladder_lands_on_every_occupancy_level_with_aco():
    waves = {one(p, "r9-nano").compiler_waves_per_simd for p in sorted(STARTER.glob("vgpr_live_*.comp"))}
    assert waves == set(range(1, 11))


def test_glsl_syntax_error_is_exit_2_with_glslangs_file_line(tmp_path, run_cli):
    bad = tmp_path / "bad.comp"
    bad.write_text("#version 450\nlayout(local_size_x = 64) in;\nvoid main() { float x = undefined_name; }\n")
    with pytest.raises(BadInput, match=r"bad\.comp:3: 'undefined_name' : undeclared identifier"):
        compile_vulkan(bad, "ps4")
    code, out, err = run_cli(["compile", bad, "--target", "ps4"])
    assert code == 2 and "bad.comp:3:" in err and "Traceback" not in err


def test_hlsl_syntax_error_and_plain_glsl_suffix(tmp_path):
    bad = tmp_path / "bad.hlsl"
    bad.write_text("[numthreads(64, 1, 1)]\nvoid CSMain(uint3 id : SV_DispatchThreadID)\n{\n  float x = ;\n}\n")
    with pytest.raises(BadInput, match=r"bad\.hlsl:4:"):
        compile_vulkan(bad, "r9-nano")
    plain = tmp_path / "plain.glsl"
    plain.write_text("#version 450\nlayout(local_size_x = 32) in;\nvoid main() {}\n")
    k = one(plain, "r9-nano")
    assert k.name == "plain" and k.reqd_work_group_size == (32, 1, 1) and "s_endpgm" in k.isa_text


def test_hlsl_registers_get_distinct_bindings_and_collisions_are_bad_input(tmp_path):
    spv = tmp_path / "s.spv"
    job = vulkan.ShaderJob(source=STARTER / "sample_vs_load.hlsl", language="hlsl", entry="LoadProbes")
    subprocess.run(["glslangValidator", *vulkan.glslang_flags(job), "-o", str(spv), str(job.source)], check=True,
                   capture_output=True)
    bindings = {b["name"]: b["binding"] for b in reflection.reflected_bindings(reflection.reflect(spv, spv))}
    assert bindings == {"probes": 0, "result": 144, "Params": 208}     # t0, u0, b0 with the default shifts
    clash = tmp_path / "clash.comp"
    clash.write_text("#version 450\nlayout(local_size_x = 64) in;\nlayout(binding = 0) buffer A { float a[]; };\n"
                     "layout(binding = 0) uniform sampler2D t;\nvoid main() { a[0] = textureLod(t, vec2(0), 0).x; }\n")
    with pytest.raises(BadInput, match="'t' and 'A' share descriptor set 0 binding 0"):
        compile_vulkan(clash, "r9-nano")


def test_defines_and_include_dirs_reach_glslang(tmp_path):
    (tmp_path / "inc").mkdir()
    (tmp_path / "inc" / "body.inc").write_text("layout(local_size_x = GROUP) in;\nvoid main() {}\n")
    src = tmp_path / "d.comp"
    src.write_text("#version 450\n#extension GL_GOOGLE_include_directive : require\n#include \"body.inc\"\n")
    k = one(src, "r9-nano", defines={"GROUP": 128}, include_dirs=[str(tmp_path / "inc")])
    assert k.reqd_work_group_size == (128, 1, 1)


def test_driver_crash_is_a_toolchain_error_naming_radv_and_family():
    broken = SimpleNamespace(name="broken", radv_family="nosuchchip", generation="gfx7")
    with pytest.raises(ToolchainError) as info:
        compile_vulkan(STARTER / "copy.comp", broken)
    assert info.value.exit_code == 3
    assert "RADV" in str(info.value) and "nosuchchip" in str(info.value) and "crashed (SIGABRT)" in str(info.value)


def test_worker_hang_is_killed_and_reported(monkeypatch):
    monkeypatch.setattr(radv, "WORKER_TIMEOUT_S", 0.05)
    monkeypatch.setenv("GCNSIM_NO_CACHE", "1")
    with pytest.raises(ToolchainError, match="hung"):
        compile_vulkan(STARTER / "copy.comp", "r9-nano")


def test_missing_tool_names_the_debian_package(monkeypatch):
    monkeypatch.setattr(vulkan.shutil, "which", lambda name: None)
    monkeypatch.setattr(reflection.shutil, "which", lambda name: None)
    monkeypatch.setenv("GCNSIM_NO_CACHE", "1")
    with pytest.raises(ToolchainError, match="glslang-tools"):
        compile_vulkan(STARTER / "copy.comp", "r9-nano")


def test_bad_inputs_are_exit_2():
    with pytest.raises(BadInput, match="no such source file"):
        compile_vulkan("nope.comp", "ps4")
    with pytest.raises(BadInput, match="one entry point"):
        compile_vulkan(STARTER / "copy.comp", "ps4", entry="other")
    with pytest.raises(BadInput, match="GCN target"):
        compile_vulkan(STARTER / "copy.comp", "xenos")


def test_cache_hit_and_deterministic_records():
    first = one(STARTER / "lds_reduce_256.comp", "r9-nano")
    hits = cache.stats["hits"]
    again = one(STARTER / "lds_reduce_256.comp", "r9-nano")
    assert cache.stats["hits"] == hits + 1 and again == first
    assert first.lds_bytes == 256 * 16 and first.reqd_work_group_size == (256, 1, 1)


def test_aco_constant_data_becomes_long_directives(tmp_path):
    src = tmp_path / "table.comp"
    src.write_text("#version 450\nlayout(local_size_x = 64) in;\nlayout(binding = 0) buffer D { float d[]; };\n"
                   "const float t[16] = float[16](1.0, 2.5, 3.25, 4.0, 5.5, 6.0, 7.75, 8.0, 9.0, 10.5, 11.0, 12.0,"
                   " 13.5, 14.0, 15.25, 16.0);\nvoid main() { uint i = gl_GlobalInvocationID.x;"
                   " d[i] = t[uint(d[i]) & 15u] * 3.0; }\n")
    k = one(src, "r9-nano")
    assert "\t.long 0x3f800000, 0x40200000" in k.isa_text and "/*" not in k.isa_text
    assert _listed_code_bytes(k.isa_text) == k.code_bytes          # "Code size" excludes the constant data
    parser = pytest.importorskip("gcnsim.isa.parser")
    assert parser.program_from_kernel(k).instructions


_LINE = st.one_of(
    st.builds(lambda w, n: f"s_load_dwordx{w} s[{n}:{n + w - 1}], s[2:3], 0x0", st.sampled_from([4, 8, 16]),
              st.integers(0, 80)),
    st.builds(lambda a, b: f"image_sample v0, v1, s[{a}:{a + 7}], s[{b}:{b + 3}] dmask:0xf", st.integers(0, 90),
              st.integers(0, 96)),
    st.builds(lambda a: f"buffer_load_dword v0, v1, s[{a}:{a + 3}], 0 offen", st.integers(0, 96)),
    st.builds(lambda d, r: f"s_mov_b64 s[{d}:{d + 1}], s[{r}:{r + 1}]", st.integers(0, 98), st.integers(0, 98)),
    st.just("v_add_f32_e32 v0, v1, v2"))


@settings(max_examples=200, deadline=None)
@given(st.lists(_LINE, max_size=40))
def test_loaded_descriptor_sgprs_add_up_to_every_loaded_sgpr(lines):
    counts = sgpr_breakdown._loaded_descriptors("\n".join(lines))
    loaded = sum(int(line.split("x")[1].split()[0]) for line in lines if line.startswith("s_load"))
    assert sum(counts.values()) == loaded and min(counts.values()) >= 0


def test_aco_repeat_folding_is_unfolded():
    text = "BB0:\n\ts_nop 0   ; bf800000\n\t(then repeated 2 times)\n\ts_endpgm   ; bf810000\n"
    assert vulkan._clean_assembly(text).splitlines() == [
        "BB0:", "\ts_nop 0   ; bf800000", "\ts_nop 0   ; bf800000", "\ts_nop 0   ; bf800000", "\ts_endpgm   ; bf810000"]


def test_fresh_compiles_are_deterministic(monkeypatch):
    monkeypatch.setenv("GCNSIM_NO_CACHE", "1")
    first, second = (one(STARTER / "image_load.comp", "ps4") for _ in range(2))
    assert first == second and "$TMP/shader.spv" in first.command[0]


def test_every_starter_isa_line_parses():
    parser = pytest.importorskip("gcnsim.isa.parser")
    for path in ("raymarch.comp", "lds_reduce_64.comp", "image_load.comp", "vgpr_live_36.comp"):
        for target, compiler in (("ps4", "aco"), ("r9-nano", "aco"), ("hd7970", "llvm")):
            program = parser.program_from_kernel(one(STARTER / path, target, compiler=compiler))
            assert program.instructions
