"""The image-format table (gcnsim/isa/image_formats.py): the small-float and unorm conversions, the T# fields of
the console formats, the PoCL bindings of the formats PoCL cannot create, and the GCN emulator against PoCL for
every format through one kernel source (tests/data/kernels/image_formats.cl)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gcnsim.isa.descriptors import ImageResource, image_descriptor
from gcnsim.isa.image_formats import (IMAGE_FORMATS, from_pocl, quantise, small_float, texels_from_memory,
                                      texels_to_memory, to_pocl, unpack_words)
from gcnsim.launch import BufferArg, ImageArg, Launch, SamplerArg, ScalarArg

KERNEL = Path(__file__).parent / "data" / "kernels" / "image_formats.cl"
R11G11B10F = IMAGE_FORMATS["r11g11b10f"]


def test_small_float_rounds_to_nearest_even_and_saturates_as_documented():
    f11 = lambda v: float(small_float(np.float32(v), 6))              # noqa: E731
    assert f11(1.0) == 1.0 and f11(1 + 1 / 128) == 1.0                 # a tie goes to the even mantissa
    assert f11(1 + 3 / 128) == 1 + 2 / 64 and f11(1 + 1 / 100) == 1 + 1 / 64
    assert f11(65024.0) == 65024.0 and f11(1e6) == np.inf              # largest finite, then overflow
    assert f11(-3.0) == 0.0 and np.isnan(f11(np.nan))                  # unsigned: negatives store 0
    assert f11(2.0 ** -20) == 2.0 ** -20 and f11(2.0 ** -21 * 0.9) == 0.0  # denormals kept (quantum 2^-20)
    assert float(small_float(np.float32(1 + 1 / 40), 5)) == 1 + 1 / 32   # 10-bit blue: 5 mantissa bits


def test_every_packed_code_round_trips():
    codes = np.arange(1 << 11, dtype=np.uint32)
    finite = codes[(codes >> 6) < 31]
    values = unpack_words(R11G11B10F, finite)[:, 0]
    assert np.array_equal(small_float(values, 6), values)               # every f11 value is its own rounding
    assert np.array_equal(np.asarray(values, np.float16).astype(np.float32), values)   # ... and exact in half
    data = np.stack([values, values[::-1], small_float(values / 3, 5)], axis=-1).reshape(1, 1, -1, 3)
    raw = texels_to_memory(R11G11B10F, data)
    assert raw.size == 4 * finite.size
    assert np.array_equal(texels_from_memory(R11G11B10F, raw, data.shape), data)
    assert raw.view("<u4")[1] == 1 | (finite.size - 2) << 11 | int(_bits10(values[1] / 3)) << 22


def _bits10(v) -> int:
    q = float(small_float(np.float32(v), 5))
    words = np.arange(1 << 10, dtype=np.uint32)
    return int(np.flatnonzero(unpack_words(IMAGE_FORMATS["r11g11b10f"], words << 22)[:, 2] == q)[0])


@pytest.mark.parametrize("name,data_format,num_format,dst_sel", [
    ("r8", 1, 0, [4, 0, 0, 1]), ("rg8", 3, 0, [4, 5, 0, 1]), ("r16", 2, 0, [4, 0, 0, 1]),
    ("r11g11b10f", 6, 7, [4, 5, 6, 1])])
def test_console_formats_in_the_t_sharp(name, data_format, num_format, dst_sel):
    words = image_descriptor(address=0x1000, width=8, height=4, format=name)
    assert ((words[1] >> 20) & 0x3F, (words[1] >> 26) & 0xF) == (data_format, num_format)
    assert [(words[3] >> s) & 7 for s in (0, 3, 6, 9)] == dst_sel
    res = ImageResource.decode(words)
    assert res.format == name and res.texel_bytes == IMAGE_FORMATS[name].texel_bytes
    assert res.size_bytes == 8 * 4 * {"r8": 1, "rg8": 2, "r16": 2, "r11g11b10f": 4}[name]


def test_pocl_bindings_hold_the_real_values():
    rg = np.arange(2 * 3 * 2, dtype=np.uint8).reshape(1, 2, 3, 2) * 20
    bound, data = to_pocl(IMAGE_FORMATS["rg8"], rg)
    assert bound.name == "rgba8" and data.shape == (1, 2, 3, 4)
    assert (data[..., 2] == 0).all() and (data[..., 3] == 255).all()  # read as CL_RG would: (r, g, 0, 1)
    assert np.array_equal(from_pocl(IMAGE_FORMATS["rg8"], data), rg)
    colour = np.float32([[[[1.005, 0.3333, 70000.0]]]])
    bound, data = to_pocl(R11G11B10F, colour)
    assert bound.name == "rgba32f" and data[0, 0, 0, 3] == 1.0
    assert np.array_equal(data[..., :3], quantise(R11G11B10F, colour))  # pre-quantised to the real format
    assert data[0, 0, 0, 0] == 1.0 and data[0, 0, 0, 2] == np.inf


def _source_data(name: str, rng, shape) -> np.ndarray:
    fmt = IMAGE_FORMATS[name]
    if fmt.unorm:
        return rng.integers(0, np.iinfo(fmt.dtype).max + 1, size=shape + (fmt.channels,)).astype(fmt.dtype)
    values = rng.uniform(-0.5, 40.0, size=shape + (fmt.channels,)).astype(np.float32)
    values.reshape(-1)[:5] = [2.0 ** -17, 3e-5, 0.0, 1e-3, 65000.0]       # small-float denormals, the top end
    return quantise(fmt, values)


@pytest.mark.toolchain
@pytest.mark.pocl
@pytest.mark.parametrize("target", ["ps4", "hd7970"])
@pytest.mark.parametrize("name", sorted(IMAGE_FORMATS))
def test_emulator_matches_pocl_for_every_format(name, target):
    from gcnsim.compile import compile_source
    from gcnsim.emu import emulate
    from gcnsim.emu.check import compare_outputs, unorm_image_names
    from gcnsim.pocl import run_launch
    fmt = IMAGE_FORMATS[name]
    w, h = 16, 8
    src = _source_data(name, np.random.default_rng(7), (1, h, w))
    dst = np.zeros((1, h, w, fmt.channels), fmt.dtype)
    launch = Launch(kernel="formats", global_size=(w, h), local_size=(8, 8), args=(
        ImageArg(name="src", data=src, format=name), SamplerArg(name="smp", filtering="linear"),
        ImageArg(name="dst", data=dst, format=name, access="write_only"),
        BufferArg(name="sampled", data=np.zeros(4 * w * h, np.float32)),
        BufferArg(name="loaded", data=np.zeros(4 * w * h, np.float32)),
        ScalarArg(name="scale", value=np.float32(1.7))))
    kernel = compile_source(KERNEL, target, kernel="formats")[0]
    emulated = emulate(kernel, launch, record=False).outputs
    reference = run_launch(KERNEL, launch)
    assert reference["dst"].shape == dst.shape and reference["dst"].dtype == fmt.dtype
    loaded = reference["loaded"].reshape(h, w, 4)
    expected = np.zeros((h, w, 4), np.float32)
    expected[..., 3] = 1.0
    expected[..., :fmt.channels] = src[0].astype(np.float32) / (np.iinfo(fmt.dtype).max if fmt.unorm else 1)
    # PoCL's unorm16 read multiplies by 1/65535 (an ulp from the division the emulator does)
    assert np.allclose(loaded, expected, rtol=2 ** -23, atol=0), "PoCL's integer read is not the format's value"
    failures = [c.describe() for c in compare_outputs(emulated, reference, unorm_images=unorm_image_names(launch))
                if not c.ok]
    assert not failures, f"{name} on {target}: " + "; ".join(failures)
