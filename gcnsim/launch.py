"""Launch: one dispatch of an OpenCL kernel or a GLSL/HLSL compute shader (grid, group size, arguments with their
data; for shaders, buffers carry their descriptor set and binding and scalars are push constants). Effects build them in
Python; launch files (docs/launch-files.md) are parsed into the same records. Run by PoCL (gcnsim.pocl) and by
the emulator (gcnsim.emu).

This module is also the kernel-argument vocabulary, the one for launch files and effects: each record's `kind` is
the `type` a launch file's [[args]] entry names and the `type` in run/simulate JSON; the tuples below are the values
a field takes (gcnsim/launchfile.py checks a file against them; effects/base.py binds samplers and __local memory
with these very records, and buffers, images and scalars to its resources in the same words)."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from .isa.image_formats import ADDRESSING_MODES, FILTER_MODES  # noqa: F401  (the sampler words: part of this vocabulary)

# numpy names of scalar and buffer element types (a vector is one of them and a width: float4 = float32 x 4)
SCALAR_DTYPES = ("int8", "int16", "int32", "int64", "uint8", "uint16", "uint32", "uint64", "float16", "float32",
                 "float64")
IMAGE_ACCESS = ("read_only", "write_only")


@dataclass(frozen=True)
class BufferArg:
    """A __global or __constant buffer. `data` is the initial contents (a 1-D numpy array of dtype)."""
    kind: ClassVar[str] = "buffer"
    name: str
    data: np.ndarray
    placement: str = "main"        # "main" | "esram" (Xbox One) ...
    read_only: bool = False        # an input the kernel never writes (PoCL: CL_MEM_READ_ONLY)
    descriptor_set: int = 0        # GLSL/HLSL: the buffer's `set` and `binding` (unused for OpenCL C)
    binding: int | None = None
    array_index: int = 0           # GLSL/HLSL: the element of a descriptor array (`layer[8]`)
    # GLSL/HLSL: the block given member by member, ((name, values), ...); `data` is then packed from the shader's
    # reflection before anything runs (gcnsim.shader_fields.resolve_fields)
    fields: tuple[tuple[str, tuple[float, ...]], ...] = ()

    @property
    def dtype(self) -> np.dtype:
        return self.data.dtype


@dataclass(frozen=True)
class ScalarArg:
    """A by-value argument; vector types (float4 ...) are a numpy array of the component dtype with 2/3/4/8/16 items
    (a 3-component vector occupies 4 slots, as in OpenCL)."""
    kind: ClassVar[str] = "scalar"
    name: str
    value: np.ndarray              # shape () for scalars, (n,) for vectors
    offset_bytes: int | None = None   # GLSL/HLSL: byte offset in the push-constant block (None: its member's)


@dataclass(frozen=True)
class LocalArg:
    """A __local pointer argument of `bytes` bytes per workgroup."""
    kind: ClassVar[str] = "local"
    name: str
    bytes: int


@dataclass(frozen=True)
class ImageArg:
    """An image2d_t / image3d_t argument. `data` has shape (depth, height, width, channels) (depth 1 for 2-D),
    dtype float32 (CL_FLOAT) or uint8 (CL_UNORM_INT8) per `format`. Written images are outputs like buffers."""
    kind: ClassVar[str] = "image"
    name: str
    data: np.ndarray
    format: str                    # a name of gcnsim.isa.image_formats.IMAGE_FORMATS ("r32f", "rgba8", ...)
    dims: int = 2                  # 2 or 3
    access: str = "read_only"      # IMAGE_ACCESS
    placement: str = "main"        # memory pool of the whole surface: "main" | "esram" (Xbox One), as buffers
    descriptor_set: int = 0        # GLSL/HLSL: the image's set and binding
    binding: int | None = None
    array_index: int = 0           # GLSL/HLSL: the element of a descriptor array (`layer[8]`)


@dataclass(frozen=True)
class SamplerArg:
    """A sampler_t argument (or the constant sampler a kernel declares): normalised coords, address and filter
    modes as OpenCL names them."""
    kind: ClassVar[str] = "sampler"
    name: str
    normalized_coords: bool = True
    addressing: str = "clamp_to_edge"   # ADDRESSING_MODES
    filtering: str = "linear"           # FILTER_MODES
    descriptor_set: int = 0             # GLSL/HLSL: the sampler's set and binding (an image's for a combined one)
    binding: int | None = None
    array_index: int = 0           # GLSL/HLSL: the element of a descriptor array (`layer[8]`)


KernelArg = BufferArg | ScalarArg | LocalArg | ImageArg | SamplerArg
ARG_TYPES = tuple(record.kind for record in (BufferArg, ScalarArg, LocalArg, ImageArg, SamplerArg))


@dataclass(frozen=True)
class Launch:
    kernel: str
    global_size: tuple[int, ...]   # work-items per dimension (OpenCL convention), each a multiple of local_size
    local_size: tuple[int, ...]
    args: tuple[KernelArg, ...] = field(default_factory=tuple)

    @property
    def group_size(self) -> int:
        return int(np.prod(self.local_size))

    @property
    def num_groups(self) -> tuple[int, ...]:
        return tuple(g // l for g, l in zip(self.global_size, self.local_size))

    def check_grid(self, where: str) -> None:
        """The grid rules both PoCL and the emulator rely on; `where` names the source or launch for the message."""
        from .errors import BadInput
        if len(self.global_size) != len(self.local_size) or not 1 <= len(self.global_size) <= 3:
            raise BadInput(f"{where}: kernel {self.kernel}: global {self.global_size} and local {self.local_size} "
                           "need the same number (1-3) of dimensions")
        for g, l in zip(self.global_size, self.local_size):
            if l <= 0 or g % l:
                raise BadInput(f"{where}: kernel {self.kernel}: global size {self.global_size} is not a multiple "
                               f"of local size {self.local_size}")

    def arg(self, name: str) -> KernelArg:
        for a in self.args:
            if a.name == name:
                return a
        raise KeyError(name)
