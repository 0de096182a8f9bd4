"""gcnsim.pocl: launches with buffers, scalars, local memory, images and samplers run on PoCL; errors are clear."""
from __future__ import annotations

import numpy as np
import pytest

from gcnsim import pocl
from gcnsim.errors import BadInput
from gcnsim.launch import BufferArg, ImageArg, Launch, LocalArg, SamplerArg, ScalarArg

pytestmark = pytest.mark.pocl

SOURCE = r"""
__kernel void saxpy(__global float *y, __global const float *x, float a, float4 v) {
    size_t i = get_global_id(0);
    y[i] = a * x[i] + y[i] + v.w;
}
__kernel void reverse_local(__global int *data, __local int *tmp) {
    size_t l = get_local_id(0), n = get_local_size(0), base = get_group_id(0) * n;
    tmp[l] = data[base + l];
    barrier(CLK_LOCAL_MEM_FENCE);
    data[base + l] = tmp[n - 1 - l];
}
__kernel void sample2d(__read_only image2d_t img, sampler_t smp, __global float *out, int width) {
    int x = get_global_id(0), y = get_global_id(1);
    float2 uv = (float2)((x + 0.25f) / width, (y + 0.5f) / get_image_height(img));
    out[y * width + x] = read_imagef(img, smp, uv).x;
}
__kernel void fill3d(__global float *out, __read_only image3d_t vol) {
    const sampler_t s = CLK_NORMALIZED_COORDS_FALSE | CLK_ADDRESS_CLAMP_TO_EDGE | CLK_FILTER_NEAREST;
    int x = get_global_id(0), y = get_global_id(1), z = get_global_id(2);
    float4 c = read_imagef(vol, s, (int4)(x, y, z, 0));
    out[(z * get_image_height(vol) + y) * get_image_width(vol) + x] = c.x + c.w;
}
__kernel void write2d(__write_only image2d_t img) {
    int x = get_global_id(0), y = get_global_id(1);
    write_imagef(img, (int2)(x, y), (float4)(x, y, 0.5f, 1.0f));
}
"""


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    path = tmp_path_factory.mktemp("pocl") / "k.cl"
    path.write_text(SOURCE)
    return path


def test_buffers_and_scalars(source):
    x = np.arange(64, dtype=np.float32)
    y = np.ones(64, dtype=np.float32)
    launch = Launch("saxpy", (64,), (16,), (BufferArg("y", y), BufferArg("x", x, read_only=True),
                                             ScalarArg("a", np.float32(2.0)),
                                             ScalarArg("v", np.array([0, 0, 0, 0.5], np.float32))))
    out = pocl.run_launch(source, launch)
    np.testing.assert_array_equal(out["y"], 2 * x + 1.5)
    np.testing.assert_array_equal(out["x"], x)
    assert y[0] == 1.0  # inputs are never modified


def test_local_memory_and_groups(source):
    data = np.arange(32, dtype=np.int32)
    out = pocl.run_launch(source, Launch("reverse_local", (32,), (8,), (BufferArg("data", data),
                                                                          LocalArg("tmp", 32))))
    np.testing.assert_array_equal(out["data"], data.reshape(4, 8)[:, ::-1].reshape(-1))


def test_bilinear_image_sampling(source):
    img = np.array([[0.0, 1.0, 2.0, 3.0]], np.float32).reshape(1, 1, 4, 1)
    launch = Launch("sample2d", (4, 1), (4, 1), (ImageArg("img", img, "r32f"), SamplerArg("smp"),
                                                  BufferArg("out", np.zeros(4, np.float32)),
                                                  ScalarArg("width", np.int32(4))))
    out = pocl.run_launch(source, launch)["out"]
    # texel centres at (i + 0.5): x + 0.25 sits a quarter texel left of centre, clamped at the edge
    np.testing.assert_allclose(out, [0.0, 0.75, 1.75, 2.75], atol=1e-2)


def test_image3d_and_written_image(source):
    vol = np.random.default_rng(1).random((3, 4, 5, 4), dtype=np.float32)
    out = pocl.run_launch(source, Launch("fill3d", (5, 4, 3), (1, 1, 1),
                                         (BufferArg("out", np.zeros(60, np.float32)),
                                          ImageArg("vol", vol, "rgba32f", dims=3))))
    np.testing.assert_allclose(out["out"], (vol[..., 0] + vol[..., 3]).reshape(-1), rtol=1e-6)
    written = pocl.run_launch(source, Launch("write2d", (4, 2), (4, 2), (
        ImageArg("img", np.zeros((1, 2, 4, 4), np.float32), "rgba32f", access="write_only"),)))["img"]
    assert written.shape == (1, 2, 4, 4)
    np.testing.assert_array_equal(written[0, 1, 3], [3, 1, 0.5, 1])


def test_build_error_names_file_and_line(tmp_path):
    bad = tmp_path / "bad.cl"
    bad.write_text("__kernel void k(__global float *a) {\n  a[0] = undefined_thing;\n}\n")
    with pytest.raises(BadInput) as err:
        pocl.run_launch(bad, Launch("k", (1,), (1,), (BufferArg("a", np.zeros(1, np.float32)),)))
    assert "bad.cl" in str(err.value) and ":2:" in str(err.value)


def test_unknown_kernel_and_bad_sizes(source):
    with pytest.raises(BadInput, match="no kernel 'nope'.*saxpy"):
        pocl.run_launch(source, Launch("nope", (1,), (1,), ()))
    with pytest.raises(BadInput, match="multiple"):
        pocl.run_launch(source, Launch("saxpy", (10,), (4,), ()))


def test_build_options_are_stable(tmp_path):
    opts = pocl.build_options({"B": 2, "A": None}, [tmp_path])
    assert opts == ("-cl-std=CL1.2", f"-I{tmp_path.resolve()}", "-DA", "-DB=2")


def test_image_format_pocl_cannot_create_binds_its_nearest_exact_format(source, monkeypatch):
    """PoCL has no CL_RG channel order: an rg32f image binds RGBA32F with (r, g, 0, 1) (image_formats.to_pocl), so
    the kernel reads what CL_RG would give; a format the device cannot create at all is refused with what to do,
    not a pyopencl traceback."""
    img = np.stack([np.arange(4, dtype=np.float32), np.full(4, 7.0, np.float32)], -1).reshape(1, 1, 4, 2)
    launch = Launch("sample2d", (4, 1), (4, 1), (ImageArg("img", img, "rg32f"), SamplerArg("smp"),
                                                  BufferArg("out", np.zeros(4, np.float32)),
                                                  ScalarArg("width", np.int32(4))))
    np.testing.assert_allclose(pocl.run_launch(source, launch)["out"], [0.0, 0.75, 1.75, 2.75], atol=1e-2)
    import pyopencl as cl
    monkeypatch.setattr(cl, "get_supported_image_formats", lambda *args: [])
    with pytest.raises(BadInput, match=r"image 'img' is rg32f \(bound as rgba32f: CL_RGBA, CL_FLOAT\).*without --check"):
        pocl.run_launch(source, launch)
