"""Uniform/storage blocks given member by member in a launch file (`fields`), packed from the SPIR-V reflection
(gcnsim/shader_fields.py): the same bytes as a hand-made .npy, and errors naming the member."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gcnsim.compile import compile_source
from gcnsim.errors import BadInput
from gcnsim.launchfile import load_launch, parse_launch
from gcnsim.paths import SHADERS_DIR
from gcnsim.shader_fields import resolve_fields

pytestmark = [pytest.mark.toolchain]
LAUNCHES = SHADERS_DIR / "launches"


def _camera_fields():
    cam = np.load(LAUNCHES / "glsl_raymarch_camera.npy")
    return {"inv_view_proj": cam[:16].tolist(), "eye": cam[16:20].tolist(),
            "light": cam[20:52].reshape(8, 4).tolist(), "fog": cam[52:56].tolist()}


def _with_fields(launch, fields):
    arg = dataclasses.replace(launch.args[0], data=np.zeros(0, np.uint32),
                              fields=tuple((k, tuple(np.asarray(v, float).reshape(-1))) for k, v in fields.items()))
    return dataclasses.replace(launch, args=(arg,) + launch.args[1:])


def test_fields_pack_to_the_same_bytes_as_the_npy():
    """raymarch.comp's Camera block: a mat4, a vec4, a vec4[8] and a vec4 at std140 offsets."""
    launch = load_launch(LAUNCHES / "glsl_raymarch.toml")
    kernel = compile_source(SHADERS_DIR / "starter" / "raymarch.comp", "ps4")[0]
    packed = resolve_fields(kernel, _with_fields(launch, _camera_fields()), "t").args[0].data
    assert packed.tobytes() == launch.args[0].data.tobytes()


def test_mixed_types_of_an_hlsl_cbuffer():
    """sample_vs_load.hlsl's Params (float2 inv_size; uint width), 12 bytes padded to 16."""
    launch = load_launch(LAUNCHES / "hlsl_sample_vs_load_SampleProbes.toml")
    kernel = compile_source(SHADERS_DIR / "starter" / "sample_vs_load.hlsl", "ps4", kernel="SampleProbes")[0]
    args = list(launch.args)
    args[3] = dataclasses.replace(args[3], data=np.zeros(0, np.uint32),
                                  fields=(("inv_size", (0.0625, 0.0625)), ("width", (16,))))
    packed = resolve_fields(kernel, dataclasses.replace(launch, args=tuple(args)), "t").args[3].data
    assert packed.tobytes() == launch.args[3].data.tobytes()


def test_errors_name_the_member():
    launch = load_launch(LAUNCHES / "glsl_raymarch.toml")
    kernel = compile_source(SHADERS_DIR / "starter" / "raymarch.comp", "ps4")[0]
    fields = _camera_fields()
    with pytest.raises(BadInput, match=r"no value for fog; the block 'Camera' has inv_view_proj \(mat4\), eye"):
        resolve_fields(kernel, _with_fields(launch, {k: v for k, v in fields.items() if k != "fog"}), "t")
    with pytest.raises(BadInput, match=r"fields.light': 4 value\(s\), the member vec4\[8\] takes 8 x 4"):
        resolve_fields(kernel, _with_fields(launch, {**fields, "light": [1, 2, 3, 4]}), "t")
    with pytest.raises(BadInput, match=r"fields.colour': the block 'Camera' has no member colour"):
        resolve_fields(kernel, _with_fields(launch, {**fields, "colour": [1.0]}), "t")


def test_the_launch_file_syntax():
    doc = {"kernel": "k", "global": [64], "local": [64],
           "args": [{"type": "buffer", "binding": 0, "fields": {"scale": 2.0, "m": [[1, 0], [0, 1]]}}]}
    arg = parse_launch(doc).args[0]
    assert arg.fields == (("scale", (2.0,)), ("m", (1, 0, 0, 1))) and arg.data.size == 0
    doc["args"][0]["dtype"] = "float32"
    with pytest.raises(BadInput, match="field 'dtype': a buffer given by fields"):
        parse_launch(doc)


def test_simulate_check_with_a_block_given_by_fields(run_cli, tmp_path):
    import re
    fields = _camera_fields()
    table = ", ".join(f"{k} = {np.asarray(v, float).reshape(-1).tolist()}" for k, v in fields.items())
    text = (LAUNCHES / "glsl_raymarch.toml").read_text()
    text = re.sub(r'dtype = "float32"\ncount = 56\ninit = "file"\npath = "glsl_raymarch_camera.npy"',
                  f"fields = {{ {table} }}", text)
    (tmp_path / "l.toml").write_text(text)
    code, out, err = run_cli(["simulate", SHADERS_DIR / "starter" / "raymarch.comp", "--launch", tmp_path / "l.toml",
                              "--check", "--no-timing"])
    assert code == 0 and "check vs lavapipe: pass" in out, err
    opencl = (LAUNCHES / "copy.toml").read_text().replace('dtype = "float32"\ncount = 1000\ninit = "random"\nseed = 1',
                                                          "fields = { x = 1.0 }")
    (tmp_path / "c.toml").write_text(opencl)
    code, _, err = run_cli(["simulate", LAUNCHES / "copy.cl", "--launch", tmp_path / "c.toml", "--no-timing"])
    assert code == 2 and "src field 'fields': only GLSL/HLSL blocks are given by member" in err
