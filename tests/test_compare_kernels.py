"""`gcnsim compare` over the user's own kernels (gcnsim/commands/compare_kernels.py): define-set variants and
file variants of a GLSL shader or OpenCL kernel, measured on the emulator + timing model and rendered like an
effect's variants. Before, compare took only the built-in effects."""
from __future__ import annotations

import json

import pytest

from gcnsim.commands.compare_kernels import kernel_variants, parse_define_set
from gcnsim.errors import BadInput
from gcnsim.paths import SHADERS_DIR

SHADER = """#version 450
#ifndef TAPS
#define TAPS 5
#endif
layout(local_size_x = 64) in;
layout(set = 0, binding = 0) readonly buffer Src { float src[]; };
layout(set = 0, binding = 1) writeonly buffer Dst { float dst[]; };
void main()
{
    uint i = gl_GlobalInvocationID.x;
    float sum = 0.0;
    for (int t = 0; t < TAPS; ++t)
        sum += src[(i + uint(t)) % 4096u] * (1.0 / float(TAPS));
    dst[i] = sum;
}
"""
LAUNCH = """kernel = "taps"
global = [4096]
local = [64]
[[args]]
name = "src"
type = "buffer"
binding = 0
dtype = "float32"
count = 4096
init = "random"
seed = 1
[[args]]
name = "dst"
type = "buffer"
binding = 1
dtype = "float32"
count = 4096
"""


def test_define_sets_parse_as_a_compiler_would():
    assert parse_define_set("-D TAPS=5 -DFAST -D MODE=2") == {"TAPS": "5", "FAST": None, "MODE": "2"}
    assert parse_define_set("TAPS=9") == {"TAPS": "9"}
    with pytest.raises(BadInput, match="not a macro name"):
        parse_define_set("-D 9TAPS=1")
    with pytest.raises(BadInput, match="a set of defines"):
        parse_define_set("-O3")


def test_one_version_is_not_a_comparison(tmp_path):
    (tmp_path / "a.cl").write_text("x")
    with pytest.raises(BadInput, match="needs two versions"):
        kernel_variants(str(tmp_path / "a.cl"), "-D A=1")
    assert [v.label for v in kernel_variants(str(tmp_path / "a.cl"), "-D A=1,-D A=2")] == ["-D A=1", "-D A=2"]


@pytest.fixture
def taps(tmp_path):
    (tmp_path / "taps.comp").write_text(SHADER)
    (tmp_path / "taps.toml").write_text(LAUNCH)
    return tmp_path


@pytest.mark.toolchain
def test_a_glsl_variant_pair_through_compare(run_cli, taps):
    code, out, err = run_cli(["compare", taps / "taps.comp", "--launch", taps / "taps.toml", "--variants",
                              "-D TAPS=5,-D TAPS=17", "--targets", "ps4", "--json", "--quiet"])
    assert code == 0, err
    rows = {r["variant"]: r for r in json.loads(out)}
    assert set(rows) == {"-D TAPS=5", "-D TAPS=17"}
    assert rows["-D TAPS=17"]["time_ms"] > rows["-D TAPS=5"]["time_ms"]          # more taps, more work
    assert rows["-D TAPS=5"]["winner"] and not rows["-D TAPS=17"]["winner"]
    assert rows["-D TAPS=5"]["setup"]["defines"] == "TAPS=5"


@pytest.mark.toolchain
def test_two_files_through_compare_with_a_plot(run_cli, taps):
    (taps / "taps9.comp").write_text(SHADER.replace("#define TAPS 5", "#define TAPS 9"))
    png = taps / "c.png"
    code, out, err = run_cli(["compare", f"{taps / 'taps.comp'},{taps / 'taps9.comp'}", "--launch",
                              taps / "taps.toml", "--targets", "ps4,xb1", "--plot", png, "--quiet"])
    assert code == 0, err
    assert "taps.comp" in out and "taps9.comp" in out and "wins with" in out and png.stat().st_size > 5000


def test_kernel_compare_bad_input(run_cli, taps):
    code, _, err = run_cli(["compare", taps / "taps.comp", "--variants", "-D TAPS=5,-D TAPS=9"])
    assert code == 2 and "needs --launch" in err
    code, _, err = run_cli(["compare", taps / "nope.comp", "--launch", taps / "taps.toml", "--variants", "A=1,A=2"])
    assert code == 2 and "no such source file" in err
    code, _, err = run_cli(["compare", "pom", "--targets", "ps4"])
    assert code == 2 and "--variants is required" in err


@pytest.mark.toolchain
def test_an_hlsl_include_with_register_shifts(run_cli, tmp_path):
    """--lang and --shift-* reach the compile: the launch binds the shifted registers (before, compare compiled with
    the default shifts and the launch check refused binding 20)."""
    launches = SHADERS_DIR / "launches"
    (tmp_path / "probes.inc").write_text((SHADERS_DIR / "starter" / "sample_vs_load.hlsl").read_text())
    launch = tmp_path / "probes.toml"
    launch.write_text((launches / "hlsl_sample_vs_load_SampleProbes.toml").read_text()
                      .replace("binding = 128", "binding = 20").replace("binding = 144", "binding = 30")
                      .replace("binding = 208", "binding = 40")
                      .replace('path = "hlsl_probe_params.npy"', f'path = "{launches / "hlsl_probe_params.npy"}"'))
    code, out, err = run_cli(["compare", tmp_path / "probes.inc", "--lang", "hlsl", "--launch", launch,
                              "--shift-s", "20", "--shift-u", "30", "--shift-b", "40", "--variants",
                              "-D A=1,-D A=2", "--targets", "ps4", "--json"])
    assert code == 0, err
    assert {row["variant"] for row in json.loads(out)} == {"-D A=1", "-D A=2"}
