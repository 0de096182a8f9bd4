"""The one image-format table, and the sampler-mode words: what each image format gcnsim supports is to a launch
file or an effect (channels, the numpy type of a channel), to GCN (the T#'s IMG_DATA_FORMAT / IMG_NUM_FORMAT and
DST_SEL) and to OpenCL (channel order and type). The image library, the emulator's T# decoder, launch files, PoCL and
the effects runner all read it; a new format is one row here (and its conversion in the emulator). docs/images.md
explains the fields.

Sources: AMD "Southern Islands Series ISA" / "Sea Islands Series ISA", "Image Resource" (IMG_DATA_FORMAT: 1 = 8,
2 = 16, 3 = 8_8, 4 = 32, 6 = 10_11_11, 10 = 8_8_8_8, 11 = 32_32, 12 = 16_16_16_16, 14 = 32_32_32_32; IMG_NUM_FORMAT:
0 = UNORM, 7 = FLOAT; DST_SEL: 0 = 0, 1 = 1, 4..7 = X..W), Mesa's sid.h (V_008F14_IMG_DATA_FORMAT_*; radeonsi and
RADV map R11G11B10_FLOAT to 10_11_11: R in bits 0-10, G 11-21, B 22-31), the OpenCL 1.2 spec, "read_imagef" (a
missing channel reads 0, alpha 1: CL_R -> (r, 0, 0, 1), CL_RG -> (r, g, 0, 1)) and the Vulkan spec's unsigned
11- and 10-bit floats (5-bit exponent, bias 15, 6 or 5 mantissa bits, no sign).

PoCL 3.1 cannot create every format (no CL_RG order, no packed float format; its CL_R CL_HALF_FLOAT images read
garbage and write nothing, tests/test_image_formats.py): such a row names `pocl_format`, the
nearest format PoCL creates that holds every value of the real one exactly. `to_pocl` / `from_pocl` convert: values
are quantised to the real format before binding, and a written image is quantised back, as the real store would
round. So the kernel source is the same on both paths and never unpacks by hand."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# A sampler's modes in OpenCL's words (CL_ADDRESS_* / CL_FILTER_*, lower case): launch files, effects, PoCL and the
# image library's S# encoder all name them so.
ADDRESSING_MODES = ("none", "clamp_to_edge", "clamp", "repeat", "mirrored_repeat")
FILTER_MODES = ("nearest", "linear")

IMG_NUM_FORMAT_UNORM, IMG_NUM_FORMAT_FLOAT = 0, 7
DST_SEL_0, DST_SEL_1, DST_SEL_X, DST_SEL_Y, DST_SEL_Z, DST_SEL_W = 0, 1, 4, 5, 6, 7


@dataclass(frozen=True)
class ImageFormat:
    name: str                   # gcnsim's name, as launch files and effects write it
    channels: int               # channels stored per texel
    channel_dtype: str          # numpy dtype of one stored channel ("float32"; "uint8" for unorm bytes)
    img_data_format: int        # T# word 1 DATA_FORMAT
    img_num_format: int         # T# word 1 NUM_FORMAT
    dst_sel: tuple[int, int, int, int]   # T# word 3 DST_SEL_X/Y/Z/W: OpenCL's value for each missing channel
    cl_channel_order: str       # OpenCL CL_<order> (pyopencl channel_order name)
    cl_channel_type: str        # OpenCL CL_<type> (pyopencl channel_type name)
    packed_bits: tuple[int, ...] = ()   # a packed texel (one little-endian word): each channel's bits, R first
    pocl_format: str | None = None      # the row PoCL binds instead (it cannot create this one): values exact

    @property
    def dtype(self) -> np.dtype:
        return np.dtype(self.channel_dtype)

    @property
    def channel_bytes(self) -> int:
        return self.dtype.itemsize

    @property
    def texel_bytes(self) -> int:
        return sum(self.packed_bits) // 8 if self.packed_bits else self.channels * self.channel_bytes

    @property
    def packed(self) -> bool:
        return bool(self.packed_bits)

    @property
    def unorm(self) -> bool:
        return self.img_num_format == IMG_NUM_FORMAT_UNORM


_X, _Y, _Z, _W = DST_SEL_X, DST_SEL_Y, DST_SEL_Z, DST_SEL_W
IMAGE_FORMATS: dict[str, ImageFormat] = {f.name: f for f in (
    ImageFormat(name="r32f", channels=1, channel_dtype="float32", img_data_format=4,
                img_num_format=IMG_NUM_FORMAT_FLOAT, dst_sel=(_X, DST_SEL_0, DST_SEL_0, DST_SEL_1),
                cl_channel_order="R", cl_channel_type="FLOAT"),
    ImageFormat(name="rg32f", channels=2, channel_dtype="float32", img_data_format=11,
                img_num_format=IMG_NUM_FORMAT_FLOAT, dst_sel=(_X, _Y, DST_SEL_0, DST_SEL_1),
                cl_channel_order="RG", cl_channel_type="FLOAT", pocl_format="rgba32f"),
    ImageFormat(name="rgba32f", channels=4, channel_dtype="float32", img_data_format=14,
                img_num_format=IMG_NUM_FORMAT_FLOAT, dst_sel=(_X, _Y, _Z, _W),
                cl_channel_order="RGBA", cl_channel_type="FLOAT"),
    # 16-bit float storage (GFX7 has no 16-bit ALU: read_imagef converts to f32, write_imagef rounds to nearest even)
    ImageFormat(name="r16f", channels=1, channel_dtype="float16", img_data_format=2,
                img_num_format=IMG_NUM_FORMAT_FLOAT, dst_sel=(_X, DST_SEL_0, DST_SEL_0, DST_SEL_1),
                cl_channel_order="R", cl_channel_type="HALF_FLOAT",
                pocl_format="r32f"),    # PoCL 3.1 lists CL_R CL_HALF_FLOAT but reads garbage and writes nothing
    ImageFormat(name="rgba16f", channels=4, channel_dtype="float16", img_data_format=12,
                img_num_format=IMG_NUM_FORMAT_FLOAT, dst_sel=(_X, _Y, _Z, _W),
                cl_channel_order="RGBA", cl_channel_type="HALF_FLOAT"),
    ImageFormat(name="rgba8", channels=4, channel_dtype="uint8", img_data_format=10,
                img_num_format=IMG_NUM_FORMAT_UNORM, dst_sel=(_X, _Y, _Z, _W),
                cl_channel_order="RGBA", cl_channel_type="UNORM_INT8"),
    # masks and depth views: unorm bytes / shorts (value / 255, / 65535)
    ImageFormat(name="r8", channels=1, channel_dtype="uint8", img_data_format=1,
                img_num_format=IMG_NUM_FORMAT_UNORM, dst_sel=(_X, DST_SEL_0, DST_SEL_0, DST_SEL_1),
                cl_channel_order="R", cl_channel_type="UNORM_INT8"),
    ImageFormat(name="rg8", channels=2, channel_dtype="uint8", img_data_format=3,
                img_num_format=IMG_NUM_FORMAT_UNORM, dst_sel=(_X, _Y, DST_SEL_0, DST_SEL_1),
                cl_channel_order="RG", cl_channel_type="UNORM_INT8", pocl_format="rgba8"),
    ImageFormat(name="r16", channels=1, channel_dtype="uint16", img_data_format=2,
                img_num_format=IMG_NUM_FORMAT_UNORM, dst_sel=(_X, DST_SEL_0, DST_SEL_0, DST_SEL_1),
                cl_channel_order="R", cl_channel_type="UNORM_INT16"),
    # colour only: three unsigned small floats in one dword; launch data are float32 (r, g, b), rounded to the format
    ImageFormat(name="r11g11b10f", channels=3, channel_dtype="float32", img_data_format=6,
                img_num_format=IMG_NUM_FORMAT_FLOAT, dst_sel=(_X, _Y, _Z, DST_SEL_1),
                cl_channel_order="", cl_channel_type="", packed_bits=(11, 11, 10),   # no OpenCL format
                pocl_format="rgba32f"),
)}


def format_of_descriptor(img_data_format: int, img_num_format: int) -> ImageFormat | None:
    """The table row a T#'s DATA_FORMAT / NUM_FORMAT fields name, or None."""
    for fmt in IMAGE_FORMATS.values():
        if (fmt.img_data_format, fmt.img_num_format) == (img_data_format, img_num_format):
            return fmt
    return None


# --- values: what a store rounds to, the bytes in memory, what a read returns (emulator, PoCL binding, effects) ---
SMALL_FLOAT_EXPONENT_BIAS = 15         # the unsigned 11/10-bit floats: 5-bit exponent (Vulkan spec, "fp11"/"fp10")


def small_float(values: np.ndarray, mantissa_bits: int) -> np.ndarray:
    """float32 values rounded to an unsigned small float (5-bit exponent, `mantissa_bits` of mantissa) with round
    to nearest even, as float32: negative values and -0 store 0, overflow stores +inf, NaN stays NaN, denormals are
    kept (an assumption: GCN's rounding for these formats is not documented)."""
    x = np.asarray(values, dtype=np.float64)
    nan = np.isnan(x)
    x = np.where(nan | (x < 0), 0.0, x)
    _, e = np.frexp(x)
    exponent = np.maximum(e - 1, 1 - SMALL_FLOAT_EXPONENT_BIAS)             # denormals share the smallest exponent
    quantum = np.ldexp(1.0, exponent - mantissa_bits)
    q = np.where(np.isinf(x), x, np.rint(x / quantum) * quantum)
    largest = (2.0 - 2.0 ** -mantissa_bits) * 2.0 ** SMALL_FLOAT_EXPONENT_BIAS
    q = np.where(q > largest, np.inf, q)
    return np.where(nan, np.nan, q).astype(np.float32)


def _small_float_bits(q: np.ndarray, mantissa_bits: int) -> np.ndarray:
    x = np.asarray(q, dtype=np.float64)
    one = 2.0 ** mantissa_bits
    _, e = np.frexp(np.where(np.isfinite(x), x, 1.0))
    normal = x >= 2.0 ** (1 - SMALL_FLOAT_EXPONENT_BIAS)
    with np.errstate(invalid="ignore", over="ignore"):
        mant_n = (x / np.ldexp(1.0, e - 1) - 1.0) * one
        mant_d = x / 2.0 ** (1 - SMALL_FLOAT_EXPONENT_BIAS - mantissa_bits)
    exp_field = np.where(normal, e - 1 + SMALL_FLOAT_EXPONENT_BIAS, 0)
    mant = np.where(normal, mant_n, mant_d)
    exp_field = np.where(np.isfinite(x), exp_field, 31)
    mant = np.where(np.isnan(x), 1.0, np.where(np.isinf(x), 0.0, mant))
    return (exp_field.astype(np.uint32) << np.uint32(mantissa_bits)) | np.rint(mant).astype(np.uint32)


def _small_float_values(bits: np.ndarray, mantissa_bits: int) -> np.ndarray:
    bits = np.asarray(bits, dtype=np.uint32)
    exp_field = (bits >> np.uint32(mantissa_bits)).astype(np.int64)
    mant = (bits & np.uint32((1 << mantissa_bits) - 1)).astype(np.float64)
    one = 2.0 ** mantissa_bits
    value = np.where(exp_field == 0, mant * 2.0 ** (1 - SMALL_FLOAT_EXPONENT_BIAS - mantissa_bits),
                     (1.0 + mant / one) * np.ldexp(1.0, exp_field - SMALL_FLOAT_EXPONENT_BIAS))
    value = np.where(exp_field == 31, np.where(mant == 0, np.inf, np.nan), value)
    return value.astype(np.float32)


def quantise(fmt: ImageFormat, values: np.ndarray) -> np.ndarray:
    """Channel values (float32 for float and packed formats, the stored integers for unorm ones) in the format's
    launch dtype, rounded as a store rounds them: f32/f16 to nearest even, packed small floats to nearest even."""
    if fmt.packed:
        values = np.asarray(values, dtype=np.float32)
        return np.stack([small_float(values[..., c], bits - 5) for c, bits in enumerate(fmt.packed_bits)], axis=-1)
    with np.errstate(over="ignore"):                      # f16 overflow stores +-inf, as the hardware
        return np.asarray(values).astype(fmt.dtype, copy=False)


def texels_to_memory(fmt: ImageFormat, data: np.ndarray) -> np.ndarray:
    """(..., channels) launch data -> the image's bytes in memory (uint8, row-major texels)."""
    if not fmt.packed:
        return np.ascontiguousarray(np.asarray(data).astype(fmt.dtype, copy=False)).view(np.uint8).reshape(-1)
    values = quantise(fmt, data)
    word = np.zeros(values.shape[:-1], dtype=np.uint32)
    shift = 0
    for c, bits in enumerate(fmt.packed_bits):
        word |= _small_float_bits(values[..., c], bits - 5) << np.uint32(shift)
        shift += bits
    return np.ascontiguousarray(word.astype("<u4")).view(np.uint8).reshape(-1)


def texels_from_memory(fmt: ImageFormat, raw: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """The image's bytes -> launch data of `shape` (..., channels) in the format's launch dtype."""
    raw = np.ascontiguousarray(raw, dtype=np.uint8)
    if not fmt.packed:
        return raw.view(fmt.dtype).reshape(shape).copy()
    return unpack_words(fmt, raw.view("<u4")).reshape(shape)


def unpack_words(fmt: ImageFormat, words: np.ndarray) -> np.ndarray:
    """Packed texel words (n,) -> (n, channels) float32 channel values."""
    words = np.asarray(words, dtype=np.uint32)
    out, shift = [], 0
    for bits in fmt.packed_bits:
        out.append(_small_float_values((words >> np.uint32(shift)) & np.uint32((1 << bits) - 1), bits - 5))
        shift += bits
    return np.stack(out, axis=-1)


def to_pocl(fmt: ImageFormat, data: np.ndarray) -> tuple[ImageFormat, np.ndarray]:
    """The format PoCL creates for `fmt` and the launch data in it: the values quantised to `fmt` first; missing
    channels are filled as OpenCL reads them (0, alpha 1), so read_imagef returns the same on both paths."""
    if fmt.pocl_format is None:
        return fmt, quantise(fmt, data)
    bound = IMAGE_FORMATS[fmt.pocl_format]
    values = quantise(fmt, data)
    one = 255 if bound.unorm else 1.0
    fill = [0, 0, 0, one][fmt.channels:bound.channels]
    pad = np.broadcast_to(np.asarray(fill, dtype=bound.dtype), values.shape[:-1] + (len(fill),))
    return bound, np.concatenate([values.astype(bound.dtype), pad], axis=-1)


def from_pocl(fmt: ImageFormat, data: np.ndarray) -> np.ndarray:
    """What PoCL wrote in `fmt`'s binding -> launch data of `fmt`, rounded as the real format's store rounds."""
    return quantise(fmt, np.asarray(data)[..., :fmt.channels])
