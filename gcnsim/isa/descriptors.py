"""The GCN resource descriptors in one place: the T# (image resource, 8 dwords), the S# (sampler, 4 dwords) and the
V# (buffer resource, 4 dwords) as gcnsim builds them, and the T#/S# fields the emulator reads back. Below both the
compiler's image library (gcnsim.compile.imagelib, which bakes S#s into its constant-sampler table and reads T#
fields in get_image_*) and the emulator (which writes the descriptors of a launch's images, samplers and RADV
buffers and decodes them in MIMG instructions). Field layout: AMD's Southern/Sea Islands ISA manuals, "Image
Resource", "Sampler", "Buffer Resource"; docs/images.md lists the fields used."""
from __future__ import annotations

from dataclasses import dataclass

from gcnsim.errors import BadInput

from .image_formats import IMAGE_FORMATS, format_of_descriptor

# OpenCL sampler bits (CL/cl.h values, as clang passes them to __translate_sampler_initializer).
CLK_NORMALIZED_COORDS_TRUE = 0x1
CLK_ADDRESS_MASK = 0xE
CLK_FILTER_LINEAR = 0x20
ADDRESSING = {0x0: "none", 0x2: "clamp_to_edge", 0x4: "clamp", 0x6: "repeat", 0x8: "mirrored_repeat"}

# GCN SQ_TEX_CLAMP values (sampler CLAMP_X/Y/Z) for each OpenCL addressing mode.
SQ_TEX_WRAP, SQ_TEX_MIRROR, SQ_TEX_CLAMP_LAST_TEXEL, SQ_TEX_MIRROR_ONCE, SQ_TEX_CLAMP_BORDER = 0, 1, 2, 3, 6
CLAMP_FOR_ADDRESSING = {"none": SQ_TEX_CLAMP_LAST_TEXEL, "clamp_to_edge": SQ_TEX_CLAMP_LAST_TEXEL,
                        "clamp": SQ_TEX_CLAMP_BORDER, "repeat": SQ_TEX_WRAP, "mirrored_repeat": SQ_TEX_MIRROR}

SQ_RSRC_IMG_2D, SQ_RSRC_IMG_3D = 9, 10

# T# size fields: name -> (dword, shift, mask); the stored value is size - 1.
IMAGE_SIZE_FIELDS = {"width": (2, 0, 0x3FFF), "height": (2, 14, 0x3FFF), "depth": (4, 0, 0x1FFF)}

# V# dword 3 of the buffers RADV binds: DST_SEL_XYZW, NUM_FORMAT_FLOAT, DATA_FORMAT_32.
BUFFER_DWORD3 = (4 | 5 << 3 | 6 << 6 | 7 << 9) | (7 << 12) | (4 << 15)


@dataclass(frozen=True)
class SamplerState:
    """An OpenCL sampler, in OpenCL's words."""
    normalized_coords: bool = True
    addressing: str = "clamp_to_edge"
    filtering: str = "linear"

    @classmethod
    def from_bits(cls, bits: int) -> "SamplerState":
        return cls(normalized_coords=bool(bits & CLK_NORMALIZED_COORDS_TRUE),
                   addressing=ADDRESSING.get(bits & CLK_ADDRESS_MASK, "none"),
                   filtering="linear" if bits & CLK_FILTER_LINEAR else "nearest")


def _bits(value: int, low: int, width: int) -> int:
    if not 0 <= value < (1 << width):
        raise BadInput(f"descriptor field value {value} does not fit in {width} bits")
    return value << low


def sampler_descriptor(state: SamplerState) -> tuple[int, int, int, int]:
    """The 4-dword S# for an OpenCL sampler (GCN ISA manual, "Sampler"; fields in docs/images.md)."""
    if state.addressing not in CLAMP_FOR_ADDRESSING:
        raise BadInput(f"sampler addressing {state.addressing!r}: use one of {', '.join(CLAMP_FOR_ADDRESSING)}")
    if state.filtering not in ("nearest", "linear"):
        raise BadInput(f"sampler filtering {state.filtering!r}: use nearest or linear")
    clamp = CLAMP_FOR_ADDRESSING[state.addressing]
    linear = state.filtering == "linear"
    word0 = (_bits(clamp, 0, 3) | _bits(clamp, 3, 3) | _bits(clamp, 6, 3)
             | _bits(0 if state.normalized_coords else 1, 15, 1))          # FORCE_UNNORMALIZED
    word1 = 0                                                             # MIN_LOD = MAX_LOD = 0 (no mips in CL 1.2)
    word2 = (_bits(int(linear), 20, 2) | _bits(int(linear), 22, 2)       # XY_MAG/MIN_FILTER: 0 point, 1 bilinear
             | _bits(2 if linear else 1, 24, 2)                           # Z_FILTER: 1 point, 2 linear
             | _bits(0, 26, 2))                                           # MIP_FILTER: none
    word3 = _bits(0, 30, 2)                                               # BORDER_COLOR_TYPE: transparent black
    return (word0, word1, word2, word3)


def image_descriptor(*, address: int, width: int, height: int, depth: int = 1, format: str = "rgba32f",
                     dims: int = 2, pitch: int | None = None) -> tuple[int, ...]:
    """The 8-dword T# for a linear (untiled) image at byte `address` (256-byte aligned); fields in docs/images.md."""
    if format not in IMAGE_FORMATS:
        raise BadInput(f"image format {format!r}: use one of {', '.join(IMAGE_FORMATS)}")
    if address % 256:
        raise BadInput(f"image address {address:#x} is not 256-byte aligned (T# BASE_ADDRESS holds address >> 8)")
    if dims not in (2, 3) or min(width, height, depth) < 1:
        raise BadInput(f"image {width}x{height}x{depth} ({dims}D): sizes must be >= 1 and dims 2 or 3")
    fmt = IMAGE_FORMATS[format]                     # the one format table (gcnsim/isa/image_formats.py)
    data_format, num_format, dst_sel = fmt.img_data_format, fmt.img_num_format, fmt.dst_sel
    base = address >> 8
    word0 = base & 0xFFFFFFFF
    word1 = _bits(base >> 32, 0, 8) | _bits(data_format, 20, 6) | _bits(num_format, 26, 4)
    word2 = _bits(width - 1, 0, 14) | _bits(height - 1, 14, 14)
    word3 = (_bits(dst_sel[0], 0, 3) | _bits(dst_sel[1], 3, 3) | _bits(dst_sel[2], 6, 3) | _bits(dst_sel[3], 9, 3)
             | _bits(SQ_RSRC_IMG_3D if dims == 3 else SQ_RSRC_IMG_2D, 28, 4))  # BASE/LAST_LEVEL 0, linear tiling
    word4 = _bits(depth - 1, 0, 13) | _bits((pitch or width) - 1, 13, 14)
    return (word0, word1, word2, word3, word4, 0, 0, 0)


def buffer_descriptor(address: int, size_bytes: int, dword3: int = BUFFER_DWORD3) -> tuple[int, int, int, int]:
    """The 4-dword V# of a raw buffer: BASE_ADDRESS (48 bits, stride 0), NUM_RECORDS = size in bytes, dword 3."""
    return (address & 0xFFFFFFFF, (address >> 32) & 0xFFFF, size_bytes, dword3)


@dataclass(frozen=True)
class ImageResource:
    """The T# fields the emulator's MIMG instructions read."""
    base: int
    width: int
    height: int
    depth: int
    pitch: int
    channels: int
    channel_bytes: int
    unorm: bool
    dst_sel: tuple
    dims: int
    format: str = ""              # the row of gcnsim/isa/image_formats.py the DATA/NUM_FORMAT fields name

    @classmethod
    def decode(cls, words) -> "ImageResource":
        w = [int(x) for x in words]
        data_format = (w[1] >> 20) & 0x3F
        num_format = (w[1] >> 26) & 0xF
        fmt = format_of_descriptor(data_format, num_format)      # gcnsim/isa/image_formats.py
        if fmt is None:
            raise ValueError(f"image data format {data_format} (num format {num_format}) is not one the emulator "
                             f"decodes")
        size = {name: ((w[word] >> shift) & mask) + 1 for name, (word, shift, mask) in IMAGE_SIZE_FIELDS.items()}
        kind = (w[3] >> 28) & 0xF
        return cls(base=(w[0] | ((w[1] & 0xFF) << 32)) << 8, width=size["width"], height=size["height"],
                   depth=size["depth"], pitch=((w[4] >> 13) & 0x3FFF) + 1, channels=fmt.channels,
                   channel_bytes=fmt.channel_bytes, unorm=fmt.unorm,
                   dst_sel=tuple((w[3] >> (3 * i)) & 7 for i in range(4)), dims=3 if kind == SQ_RSRC_IMG_3D else 2,
                   format=fmt.name)

    @property
    def packed(self) -> bool:
        return self.format in IMAGE_FORMATS and IMAGE_FORMATS[self.format].packed

    @property
    def texel_bytes(self) -> int:
        if self.format in IMAGE_FORMATS:
            return IMAGE_FORMATS[self.format].texel_bytes
        return self.channels * self.channel_bytes

    @property
    def size_bytes(self) -> int:
        return self.pitch * self.height * self.depth * self.texel_bytes


@dataclass(frozen=True)
class SamplerFields:
    """The S# fields the emulator's image_sample instructions read."""
    clamp: tuple
    unnormalized: bool
    linear_xy: bool
    linear_z: bool

    @classmethod
    def decode(cls, words) -> "SamplerFields":
        w = [int(x) for x in words]
        return cls(clamp=((w[0] >> 0) & 7, (w[0] >> 3) & 7, (w[0] >> 6) & 7), unnormalized=bool(w[0] >> 15 & 1),
                   linear_xy=((w[2] >> 20) & 3) == 1 or ((w[2] >> 22) & 3) == 1, linear_z=((w[2] >> 24) & 3) == 2)
