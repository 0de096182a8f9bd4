"""Launch files checked against the compiled kernel before anything runs (gcnsim/launch_check.py): group size vs
reqd_work_group_size / local_size, argument count, kind and scalar type vs clang's metadata; exit 2 naming the
argument (each of these ran, or faulted, before the check existed)."""
from __future__ import annotations

import pytest

pytestmark = [pytest.mark.toolchain]

KERNEL = """__kernel __attribute__((reqd_work_group_size(16, 16, 1)))
void blur(__global const float* src, __global float* dst, int width)
{
    int x = get_global_id(0), y = get_global_id(1);
    dst[y * width + x] = src[y * width + x] * 0.5f;
}
"""
LAUNCH = """kernel = "blur"
global = [32, 32]
local = [16, 16]
[[args]]
name = "src"
type = "buffer"
dtype = "float32"
count = 1024
init = "ramp"
[[args]]
name = "dst"
type = "buffer"
dtype = "float32"
count = 1024
[[args]]
name = "width"
type = "scalar"
dtype = "int32"
value = 32
"""


@pytest.fixture
def blur(tmp_path):
    (tmp_path / "blur.cl").write_text(KERNEL)

    def launch(text=LAUNCH):
        path = tmp_path / "blur.toml"
        path.write_text(text)
        return ["simulate", tmp_path / "blur.cl", "--launch", path, "--no-timing"]
    return launch


def test_a_good_launch_runs(run_cli, blur):
    code, out, err = run_cli(blur())
    assert code == 0, err


def test_group_size_must_match_reqd_work_group_size(run_cli, blur):
    code, _, err = run_cli(blur(LAUNCH.replace("local = [16, 16]", "local = [8, 8]")))
    assert code == 2 and "field 'local': [8, 8] but kernel blur requires a group of 16x16x1" in err
    assert "set local = [16, 16, 1]" in err


def test_scalar_type_must_match_the_kernel(run_cli, blur):
    code, _, err = run_cli(blur(LAUNCH.replace('dtype = "int32"\nvalue = 32', 'dtype = "float32"\nvalue = 32.0')))
    assert code == 2 and "args[2] (width, the kernel's int width) field 'dtype'" in err
    assert "gives float32, the kernel takes int" in err


def test_argument_kind_and_count(run_cli, blur):
    code, _, err = run_cli(blur(LAUNCH.replace('name = "width"\ntype = "scalar"', 'name = "width"\ntype = "local"\n'
                                               'bytes = 64\n#')))
    assert code == 2 and "args[2] (width, the kernel's int width): the launch gives a local" in err
    code, _, err = run_cli(blur(LAUNCH[:LAUNCH.index('[[args]]\nname = "width"')]))
    assert code == 2 and "takes 3 arguments (float* src, float* dst, int width); the launch gives 2" in err


def test_glsl_group_size_comes_from_local_size(run_cli, tmp_path):
    from gcnsim.paths import SHADERS_DIR
    text = (SHADERS_DIR / "launches" / "glsl_copy.toml").read_text().replace("local = [64]", "local = [32]")
    (tmp_path / "l.toml").write_text(text)
    code, _, err = run_cli(["simulate", SHADERS_DIR / "starter" / "copy.comp", "--launch", tmp_path / "l.toml"])
    assert code == 2 and "requires a group of 64x1x1 (layout(local_size_*)/[numthreads])" in err


def _shader_launch(tmp_path, stem: str, *edits: tuple[str, str]):
    """A copy of shaders/launches/<stem>.toml with its .npy paths made absolute and `edits` applied."""
    import re

    from gcnsim.paths import SHADERS_DIR
    folder = SHADERS_DIR / "launches"
    text = re.sub(r'path = "([^"/]+\.npy)"', lambda m: f'path = "{folder / m.group(1)}"',
                  (folder / f"{stem}.toml").read_text())
    for old, new in edits:
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / f"{stem}.toml"
    path.write_text(text)
    return path


def test_uniform_block_must_fit_in_its_buffer(run_cli, tmp_path):
    """raymarch.comp's Camera block is 224 bytes: a 200-byte buffer is refused before anything runs."""
    from gcnsim.paths import SHADERS_DIR
    path = _shader_launch(tmp_path, "glsl_raymarch", ("count = 56\ninit = \"file\"", "count = 50\ninit = \"zeros\""))
    code, _, err = run_cli(["simulate", SHADERS_DIR / "starter" / "raymarch.comp", "--launch", path, "--no-timing"])
    assert code == 2 and "args[0] (camera) field 'count': 200 bytes" in err
    assert "uniform_buffer 'Camera' (set 0 binding 0) is 224 bytes; give count = 56 float32" in err


def test_runtime_array_buffer_in_whole_elements(run_cli, tmp_path):
    from gcnsim.paths import SHADERS_DIR
    path = _shader_launch(tmp_path, "glsl_pom", ("count = 2048", "count = 2047"))
    code, _, err = run_cli(["simulate", SHADERS_DIR / "pom" / "pom.comp", "--launch", path, "--no-timing"])
    assert code == 2 and "args[4] (texcoords) field 'count': 8188 bytes is not a whole number of 8-byte" in err


def test_storage_image_format_and_image_dimensions(run_cli, tmp_path):
    from gcnsim.paths import SHADERS_DIR
    source = SHADERS_DIR / "starter" / "raymarch.comp"
    path = _shader_launch(tmp_path, "glsl_raymarch", ('format = "rgba16f"', 'format = "rgba8"'))
    code, _, err = run_cli(["simulate", source, "--launch", path, "--no-timing"])
    assert code == 2 and "args[1] (result) field 'format': rgba8, but the shader declares the storage image " \
                         "'result' rgba16f" in err
    path = _shader_launch(tmp_path, "glsl_raymarch", ("depth = 16\n", ""))
    code, _, err = run_cli(["simulate", source, "--launch", path, "--no-timing"])
    assert code == 2 and "args[2] (density): a 2-D image for the shader's 3-D combined_image_sampler" in err
