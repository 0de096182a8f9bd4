"""effects.base/registry/runner: variants, discovery, pass chaining (buffer -> image), reference checks."""
from __future__ import annotations

import numpy as np
import pytest

import effects.runner as runner
from effects.base import Buffer, Effect, EffectPlan, Image, ImageSpec, Output, Panel, PassSpec, Sampler, Scalar
from effects.base import Tolerance
from effects.registry import effect_names, get_effect, list_effects, split_pass_ref
from gcnsim.errors import BadInput

KERNELS = r"""
__kernel void scale(__global const float *x, __global float *y, float k) {
    size_t i = get_global_id(0);
    y[i] = k * x[i];
}
__kernel void blur_x(__read_only image2d_t src, sampler_t smp, __global float *dst) {
    int x = get_global_id(0), y = get_global_id(1), w = get_global_size(0);
    float2 uv = (float2)(x + 1.0f, y + 0.5f) / (float2)(w, get_global_size(1));
    dst[y * w + x] = read_imagef(src, smp, uv).x;   /* halfway between texels x and x+1 */
}
"""
W, H = 8, 4


def _toy_effect(path, wrong_reference=False) -> Effect:
    def build(choices, size):
        k = 3.0 if "triple" in choices else 2.0
        x = np.arange(W * H, dtype=np.float32).reshape(H, W)
        scale = PassSpec(name="scale", source=str(path), kernel="scale", global_size=(W * H,), local_size=(8,),
                         args=(Buffer("x", "x"), Buffer("y", "y"), Scalar("k", k)),
                         outputs=(Output("y", (H, W)),),
                         reference=lambda r: {"y": r["x"] * (k + (1 if wrong_reference else 0))})
        blur = PassSpec(name="blur", source=str(path), kernel="blur_x", global_size=(W, H), local_size=(W, 1),
                        args=(Image("src", "y"), Sampler("smp"), Buffer("dst", "z")),
                        outputs=(Output("z", (H, W)),),
                        reference=lambda r: {"z": 0.5 * (r["y"] + np.concatenate([r["y"][:, 1:], r["y"][:, -1:]],
                                                                                  axis=1))},
                        tolerance=Tolerance(max_abs=1e-2, max_rel=1e-3))
        return EffectPlan("toy", "", size, {"x": x}, (scale, blur))

    return Effect(name="toy", description="test", passes=("scale", "blur"),
                  variants={"default": "k = 2", "double": "k = 2", "triple": "k = 3"}, build=build,
                  images=lambda plan, r: [ImageSpec("toy.png", "toy", (Panel("z", r["z"]),))],
                  exclusive=(("double", "triple"),))


@pytest.fixture(scope="module")
def kernel_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("toy") / "toy.cl"
    path.write_text(KERNELS)
    return path


@pytest.fixture
def toy(kernel_path, monkeypatch):
    effect = _toy_effect(kernel_path)
    monkeypatch.setattr(runner, "get_effect", lambda name: effect)
    runner.clear_cache()
    return effect


def test_variant_parsing(toy):
    assert toy.parse_variant("default") == ("default", frozenset())
    assert toy.parse_variant(None) == ("default", frozenset())
    assert toy.parse_variant("triple") == ("triple", frozenset({"triple"}))
    with pytest.raises(BadInput, match="unknown variant 'quad'.*default, double, triple"):
        toy.parse_variant("quad")
    with pytest.raises(BadInput, match="alternatives"):
        toy.parse_variant("double+triple")
    with pytest.raises(BadInput, match="cannot be combined"):
        toy.parse_variant("default+triple")
    with pytest.raises(BadInput, match="unknown size"):
        toy.plan("default", "huge")


def test_run_chains_buffer_into_image_and_checks(toy, tmp_path):
    result = runner.run_effect("toy", "triple", "small", out_dir=tmp_path)
    assert result.reference_check == "pass"
    assert [p.name for p in result.passes] == ["scale", "blur"]
    assert result.passes[0].max_abs_err == 0.0
    x = np.arange(W * H, dtype=np.float32).reshape(H, W) * 3
    np.testing.assert_allclose(result.resources["z"][:, :-1], 0.5 * (x[:, :-1] + x[:, 1:]), atol=1e-2)
    assert result.passes[1].launch["args"][0]["type"] == "image"
    assert result.outputs[0].name == "toy.png" and result.outputs[0].stat().st_size > 1000


def test_wrong_reference_fails(kernel_path, monkeypatch):
    effect = _toy_effect(kernel_path, wrong_reference=True)
    monkeypatch.setattr(runner, "get_effect", lambda name: effect)
    runner.clear_cache()
    result = runner.run_effect("toy", "default", "small")
    assert result.reference_check == "fail"
    assert not result.passes[0].passed and result.passes[0].max_abs_err > 1
    assert result.passes[1].passed  # the next pass is checked against the same (PoCL) input, no accumulation


def test_pass_launches_carry_real_inputs(toy):
    pairs = runner.pass_launches("toy", "default", "small")
    assert runner.pass_launches("toy", "default", "small")[1][1] is pairs[1][1]  # cached
    assert [s.name for s, _ in pairs] == ["scale", "blur"]
    blur = pairs[1][1]
    image = blur.arg("src")
    assert image.data.shape == (1, H, W, 1)
    np.testing.assert_array_equal(image.data[0, :, :, 0], np.arange(W * H).reshape(H, W) * 2)
    assert not image.data.flags.writeable
    spec, launch = runner.pass_launch("toy:scale", "default", "small")
    assert launch.arg("k").value == 2.0
    with pytest.raises(BadInput, match="no pass 'nope'"):
        runner.pass_launch("toy:nope", "default", "small")


def test_registry_discovers_modules():
    names = effect_names()
    assert "base" not in names and "runner" not in names
    with pytest.raises(BadInput, match="unknown effect 'nosuch'"):
        get_effect("nosuch")
    assert split_pass_ref("fog:apply") == ("fog", "apply") and split_pass_ref("fog") == ("fog", None)
    assert all(isinstance(e, Effect) for e in list_effects())
    # every listed name is an effect (the review and the default gate run each; discovery: tests/test_effects_registry.py)
    assert [e.name for e in list_effects()] == names


SAMPLING = r"""
__kernel void sample2(__read_only image2d_t img, sampler_t s, __global const float2 *uv, __global float4 *out) {
    int i = get_global_id(0);
    out[i] = read_imagef(img, s, uv[i]);
}
__kernel void sample3(__read_only image3d_t img, sampler_t s, __global const float4 *uvw, __global float4 *out) {
    int i = get_global_id(0);
    out[i] = read_imagef(img, s, uvw[i]);
}
"""


def test_numpy_sampling_matches_pocl(tmp_path):
    """effects.scene's linear sampling (used by references) is what PoCL's read_imagef does, edges included."""
    from effects.scene import sample_linear_2d, sample_linear_3d
    from gcnsim import pocl
    from gcnsim.launch import BufferArg, ImageArg, Launch, SamplerArg
    path = tmp_path / "s.cl"
    path.write_text(SAMPLING)
    rng = np.random.default_rng(4)
    img2 = rng.random((5, 7, 4), dtype=np.float32)
    uv = rng.uniform(-0.2, 1.2, (64, 2)).astype(np.float32)
    out = pocl.run_launch(path, Launch("sample2", (64,), (16,), (
        ImageArg("img", img2[None], "rgba32f"), SamplerArg("s"), BufferArg("uv", uv.reshape(-1)),
        BufferArg("out", np.zeros(256, np.float32)))))["out"].reshape(64, 4)
    expected = sample_linear_2d(img2.astype(np.float64), uv[:, 0].astype(np.float64), uv[:, 1].astype(np.float64))
    np.testing.assert_allclose(out, expected, atol=1e-5)
    vol = rng.random((3, 4, 6, 4), dtype=np.float32)
    uvw = np.concatenate([rng.uniform(-0.2, 1.2, (64, 3)), np.zeros((64, 1))], axis=1).astype(np.float32)
    out = pocl.run_launch(path, Launch("sample3", (64,), (16,), (
        ImageArg("img", vol, "rgba32f", dims=3), SamplerArg("s"), BufferArg("uvw", uvw.reshape(-1)),
        BufferArg("out", np.zeros(256, np.float32)))))["out"].reshape(64, 4)
    u, v, w = (uvw[:, i].astype(np.float64) for i in range(3))
    np.testing.assert_allclose(out, sample_linear_3d(vol.astype(np.float64), u, v, w), atol=1e-5)


def test_rg32f_image_binding_has_two_channels():
    """rg32f is IMG_DATA_FORMAT_32_32 (2 float channels, docs/images.md): an effect's (h, w, 2) resource binds as
    a 2-channel image, as launch files, the image library and the emulator have it (it used to be taken as 1)."""
    uv = np.arange(W * H * 2, dtype=np.float32).reshape(H, W, 2)
    spec = PassSpec(name="p", source="k.cl", kernel="k", global_size=(W, H), local_size=(W, 1),
                    args=(Image("src", "uv", format="rg32f"),), outputs=(), reference=lambda r: {})
    arg = runner.build_launch(spec, {"uv": uv}).args[0]
    assert arg.format == "rg32f" and arg.data.shape == (1, H, W, 2)
    np.testing.assert_array_equal(arg.data[0], uv)


def test_effects_and_launch_files_share_the_argument_vocabulary():
    from gcnsim.launch import ARG_TYPES, BufferArg, ImageArg, Launch, LocalArg, SamplerArg, ScalarArg
    from gcnsim.launchfile import parse_launch
    from effects.base import Local

    assert Sampler is SamplerArg and Local is LocalArg
    assert [b.kind for b in (Buffer, Scalar, Local, Image, Sampler)] == list(ARG_TYPES)
    launch = Launch("k", (4,), (4,), (BufferArg("b", np.zeros(4, np.float32)), ScalarArg("s", np.float32(1)),
                                      LocalArg("l", 64), ImageArg("i", np.zeros((1, 1, 4, 1), np.float32), "r32f"),
                                      SamplerArg("smp")))
    assert [a["type"] for a in runner.launch_summary(launch)["args"]] == list(ARG_TYPES)
    doc = {"kernel": "k", "global": [4], "local": [4], "args": [
        {"type": "buffer", "dtype": "float32", "count": 4}, {"type": "scalar", "dtype": "float32", "value": 1.0},
        {"type": "local", "bytes": 64}, {"type": "image", "format": "r32f", "width": 4}, {"type": "sampler"}]}
    parsed = parse_launch(doc)
    assert [a.kind for a in parsed.args] == list(ARG_TYPES)
    assert parsed.args[4] == Sampler("arg4")            # a launch file's defaults are the effects' defaults
