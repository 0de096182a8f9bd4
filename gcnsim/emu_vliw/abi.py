"""The r600 kernel ABI as clang's r600 back end and Mesa's r600 compute driver (evergreen_compute.c) use it, and the
"driver" gcnsim plays for a launch (docs/older-targets.md, "Kernel ABI"):

- Constant buffer 0 holds the dispatch: dwords 0-2 the number of work-groups (x, y, z), 3-5 the global size,
  6-8 the local size (Mesa's evergreen_compute_upload_input: "reserve 9 dwords (36 bytes) for implicit kernel
  parameters"); the explicit arguments follow from byte 36 (LLVM: R600 getExplicitKernelArgOffset = 36), each at
  its type's ABI alignment, then the implicit parameters libclc's r600 library reads through
  llvm.r600.implicitarg.ptr: work_dim, then the global offsets x, y, z, at the explicit size aligned to 4.
- An image argument is followed by the implicit size ([3 x i32]) and format ([2 x i32], CL channel type and
  order) arguments LLVM's R600 OpenCL image pass adds; a sampler argument's slot holds its OpenCL sampler bits.
- Global memory is one flat pool (Mesa's compute memory pool): a `__global`/`__constant` pointer is a byte offset
  into it, read through VTX buffer 1 (global) or 2 (constant) and written through RAT 0 (STORE_RAW takes a dword
  index); images are TEX resources 2.. and RATs 1.. (gcnsim.compile.r600_images).
- Work-item ids arrive in T0.xyz (local id x, y, z) and work-group ids in T1.xyz (Mesa: SPI_COMPUTE_INPUT_CNTL
  TID_IN_GROUP_ENA, TGID_ENA; LLVM R600: llvm.r600.read.tidig.* = T0, read.tgid.* = T1).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gcnsim.errors import BadInput
from gcnsim.launch import BufferArg, ImageArg, Launch, LocalArg, SamplerArg, ScalarArg

EXPLICIT_OFFSET_BYTES = 36
POOL_ALIGN_BYTES = 256
LOCAL_ALIGN_BYTES = 16
# OpenCL channel type / order values (CL/cl.h) for the implicit format argument
CL_CHANNEL_TYPE = {"FLOAT": 0x10DE, "HALF_FLOAT": 0x10DD, "UNORM_INT8": 0x10D2, "UNORM_INT16": 0x10D3}
CL_CHANNEL_ORDER = {"R": 0x10B0, "RG": 0x10B2, "RGBA": 0x10B5}     # a format OpenCL has no name for: 0
SAMPLER_ADDRESS_BITS = {"none": 0x0, "clamp_to_edge": 0x2, "clamp": 0x4, "repeat": 0x6, "mirrored_repeat": 0x8}


@dataclass(frozen=True)
class Allocation:
    name: str
    offset_bytes: int        # byte offset in the pool (what the kernel's pointer holds)
    size_bytes: int


@dataclass(frozen=True)
class ArgSlot:
    """Where one explicit argument (and its implicit companions) lives in constant buffer 0."""
    name: str
    kind: str                # buffer | local | image | sampler | scalar
    offset_bytes: int
    size_bytes: int


@dataclass
class Dispatch:
    """A launch laid out for the emulator: constant buffer 0, the pool and where everything went."""
    cb0: np.ndarray                  # uint32 dwords
    pool: np.ndarray                 # uint8 bytes (global memory)
    allocations: dict                # name -> Allocation
    slots: tuple                     # ArgSlot per explicit argument
    lds_bytes: int
    local_offsets: dict              # local argument name -> LDS byte offset
    symbols: dict                    # constant-table symbol -> pool byte offset


def sampler_bits(arg: SamplerArg) -> int:
    return ((1 if arg.normalized_coords else 0) | SAMPLER_ADDRESS_BITS[arg.addressing] |
            (0x20 if arg.filtering == "linear" else 0x10))


def _scalar_bytes(arg: ScalarArg) -> bytes:
    value = np.atleast_1d(np.asarray(arg.value))
    if value.size == 3:
        value = np.concatenate([value, np.zeros(1, value.dtype)])
    return value.tobytes()


def _align(value: int, to: int) -> int:
    return (value + to - 1) // to * to


def lay_out(kernel_name: str, static_lds_bytes: int, kernel_args, launch: Launch,
            constant_data: tuple = ()) -> Dispatch:
    """`constant_data`: the kernel's constant tables (resources of kind constant_data), loaded as one region (the
    code object's .text, which VTX buffer 2 reads on the hardware)."""
    if kernel_args and len(kernel_args) != len(launch.args):
        names = ", ".join(m.get("name", "?") for m in kernel_args)
        raise BadInput(f"kernel {kernel_name} takes {len(kernel_args)} arguments ({names}) but the launch gives "
                       f"{len(launch.args)}")
    pool_parts, allocations, cursor = [], {}, POOL_ALIGN_BYTES
    for arg in launch.args:
        if isinstance(arg, BufferArg):
            raw = np.ascontiguousarray(arg.data).view(np.uint8).reshape(-1)
            allocations[arg.name] = Allocation(arg.name, cursor, raw.size)
            pool_parts.append((cursor, raw))
            cursor = _align(cursor + max(raw.size, 4), POOL_ALIGN_BYTES)
    symbols = {}
    if constant_data:
        end = max(d["offset_bytes"] + len(d["hex"]) // 2 for d in constant_data)
        region = np.zeros(end, dtype=np.uint8)
        for d in constant_data:
            data = np.frombuffer(bytes.fromhex(d["hex"]), dtype=np.uint8)
            region[d["offset_bytes"]:d["offset_bytes"] + data.size] = data
            symbols[d["symbol"]] = cursor + d["offset_bytes"]
        allocations["(constant data)"] = Allocation("(constant data)", cursor, end)
        pool_parts.append((cursor, region))
        cursor = _align(cursor + end, POOL_ALIGN_BYTES)
    pool = np.zeros(cursor + POOL_ALIGN_BYTES, dtype=np.uint8)
    for offset, raw in pool_parts:
        pool[offset:offset + raw.size] = raw
    local_offsets, lds = {}, _align(static_lds_bytes, LOCAL_ALIGN_BYTES)
    for arg in launch.args:
        if isinstance(arg, LocalArg):
            local_offsets[arg.name] = lds
            lds = _align(lds + arg.bytes, LOCAL_ALIGN_BYTES)
    cb0, slots = _constant_buffer(kernel_name, launch, allocations, local_offsets)
    return Dispatch(cb0=cb0, pool=pool, allocations=allocations, slots=slots, lds_bytes=lds,
                    local_offsets=local_offsets, symbols=symbols)


def _arg_parts(arg, allocations, local_offsets) -> list[tuple[bytes, int]]:
    """(bytes, alignment) of an argument and the implicit arguments LLVM appends to it."""
    if isinstance(arg, BufferArg):
        return [(int(allocations[arg.name].offset_bytes).to_bytes(4, "little"), 4)]
    if isinstance(arg, LocalArg):
        return [(int(local_offsets[arg.name]).to_bytes(4, "little"), 4)]
    if isinstance(arg, SamplerArg):
        return [(sampler_bits(arg).to_bytes(4, "little"), 4)]
    if isinstance(arg, ImageArg):
        from gcnsim.isa.image_formats import IMAGE_FORMATS
        depth, height, width, _ = arg.data.shape
        fmt = IMAGE_FORMATS[arg.format]
        size = np.array([width, height, depth if arg.dims == 3 else 0], dtype="<u4").tobytes()
        form = np.array([CL_CHANNEL_TYPE.get(fmt.cl_channel_type, 0), CL_CHANNEL_ORDER.get(fmt.cl_channel_order, 0)],
                        dtype="<u4").tobytes()
        return [(bytes(4), 4), (size, 4), (form, 4)]
    if isinstance(arg, ScalarArg):
        raw = _scalar_bytes(arg)
        return [(raw, 1 << (len(raw) - 1).bit_length())]      # LLVM's ABI alignment: a vector's size
    raise BadInput(f"argument {getattr(arg, 'name', '?')}: {type(arg).__name__} is not an OpenCL kernel argument")


def _constant_buffer(kernel_name: str, launch: Launch, allocations, local_offsets):
    global_size = list(launch.global_size) + [1] * (3 - len(launch.global_size))
    local_size = list(launch.local_size) + [1] * (3 - len(launch.local_size))
    groups = [g // l for g, l in zip(global_size, local_size)]
    segment = bytearray(np.array(groups + global_size + local_size, dtype="<u4").tobytes())
    slots = []
    for arg in launch.args:
        first = None
        for raw, alignment in _arg_parts(arg, allocations, local_offsets):
            # LLVM aligns each argument within the explicit argument area, which starts at byte 36
            offset = EXPLICIT_OFFSET_BYTES + _align(len(segment) - EXPLICIT_OFFSET_BYTES, alignment)
            segment.extend(bytes(offset - len(segment)))
            segment.extend(raw)
            first = offset if first is None else first
        slots.append(ArgSlot(arg.name, arg.kind, first, len(segment) - first))
    implicit = EXPLICIT_OFFSET_BYTES + _align(len(segment) - EXPLICIT_OFFSET_BYTES, 4)
    segment.extend(bytes(implicit - len(segment)))
    segment.extend(np.array([len(launch.global_size), 0, 0, 0], dtype="<u4").tobytes())
    segment.extend(bytes(_align(len(segment), 16) - len(segment) + 16 * 4))
    if len(segment) > 4096 * 16:
        raise BadInput(f"kernel {kernel_name}: {len(segment)} bytes of arguments exceed constant buffer 0 "
                       f"(4096 constants of 16 bytes)")
    return np.frombuffer(bytes(segment), dtype="<u4").copy(), tuple(slots)
