"""A Launch matched against a compiled GLSL/HLSL shader's interface (SPIR-V reflection, kept in
CompiledKernel.radv_abi): every buffer argument to its (set, binding), every scalar argument to its place in the
push-constant block. Used by the lavapipe reference and by the emulator's RADV setup, so both run one dispatch.

Errors name the launch argument and what the shader declares (exit 2)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gcnsim.errors import BadInput
from gcnsim.launch import BufferArg, ImageArg, Launch, LocalArg, SamplerArg, ScalarArg

BUFFER_TYPES = ("storage_buffer", "uniform_buffer")
IMAGE_TYPES = ("sampled_image", "storage_image", "combined_image_sampler")
SAMPLER_TYPES = ("sampler", "combined_image_sampler")
ACCEPTS = {BufferArg: BUFFER_TYPES, ImageArg: IMAGE_TYPES, SamplerArg: SAMPLER_TYPES}
# RADV 22.3: a combined image sampler's 96 bytes hold the image's T# first and the sampler's S# at byte 80 (read from
# its code: `s_load_dwordx4 s[24:27], s[2:3], 0x50` on GFX8, offset 0x14 dwords on GFX7)
COMBINED_SAMPLER_OFFSET_BYTES = 80


@dataclass(frozen=True)
class BoundBuffer:
    """A launch argument (buffer, image or sampler) at its descriptor."""
    arg: BufferArg | ImageArg | SamplerArg
    descriptor_set: int
    binding: int
    type: str                    # the shader's descriptor type there
    offset_bytes: int            # where this argument's descriptor goes in its set (RADV's layout)
    array_index: int = 0         # the element of a descriptor array


def _label(index: int, arg) -> str:
    return f"args[{index}] ({arg.name})"


def _declared(kernel) -> str:
    items = [f"set {b['set']} binding {b['binding']} {b['type']} '{b.get('name', '')}'"
             for b in kernel.radv_abi.get("bindings", [])]
    return "; ".join(items) or "no descriptors"


def bind_buffers(kernel, launch: Launch, where: str) -> list[BoundBuffer]:
    """Every buffer, image and sampler argument with its descriptor; every descriptor the shader declares must be
    given (a combined image+sampler takes an image and a sampler argument with the same set and binding)."""
    declared = {(int(b["set"]), int(b["binding"])): b for b in kernel.radv_abi.get("bindings", [])}
    bound, seen = [], set()
    for index, arg in enumerate(launch.args):
        if isinstance(arg, LocalArg):
            raise BadInput(f"{where}: {_label(index, arg)}: GLSL/HLSL shaders have no local (shared) arguments; "
                           f"declare `shared` arrays in the shader")
        if type(arg) not in ACCEPTS:
            continue
        item = _bind(kernel, index, arg, declared, where)
        key = (item.descriptor_set, item.binding, item.array_index, type(arg))
        if key in seen:
            raise BadInput(f"{where}: {_label(index, arg)}: a second {arg.kind} for set {item.descriptor_set} "
                           f"binding {item.binding} index {item.array_index}")
        seen.add(key)
        bound.append(item)
    missing = [f"set {s} binding {b}{f' index {i}' if int(d.get('count', 1)) > 1 else ''} ({d['type']} "
               f"'{d.get('name', '')}')" for (s, b), d in sorted(declared.items())
               for i in range(int(d.get("count", 1)))
               if not all((s, b, i, kind) in seen for kind, types in ACCEPTS.items() if d["type"] in types)]
    if missing:
        raise BadInput(f"{where}: the launch gives no argument for {', '.join(missing)}; add [[args]] entries with "
                       f"set and binding (a combined image sampler: an image and a sampler; docs/launch-files.md)")
    return bound


def _bind(kernel, index: int, arg, declared: dict, where: str) -> BoundBuffer:
    if arg.binding is None:
        raise BadInput(f"{where}: {_label(index, arg)} field 'binding': a GLSL/HLSL {arg.kind} needs binding = N "
                       f"(and set = S when not 0); the shader declares: {_declared(kernel)}")
    key = (arg.descriptor_set, arg.binding)
    b = declared.get(key)
    if b is None:
        raise BadInput(f"{where}: {_label(index, arg)}: the shader has no descriptor at set {key[0]} binding "
                       f"{key[1]}; it declares: {_declared(kernel)}")
    if b["type"] not in ACCEPTS[type(arg)]:
        raise BadInput(f"{where}: {_label(index, arg)}: set {key[0]} binding {key[1]} is a {b['type']} in the "
                       f"shader, not a {arg.kind}")
    count = int(b.get("count", 1))
    if arg.array_index >= count:
        raise BadInput(f"{where}: {_label(index, arg)} field 'index': {arg.array_index}, but set {key[0]} binding "
                       f"{key[1]} holds {count} descriptor(s)")
    if isinstance(arg, BufferArg):
        _check_buffer_size(index, arg, b, where)
    elif isinstance(arg, ImageArg):
        _check_image_shape(index, arg, b, where)
    from gcnsim.compile.radv_abi import DESCRIPTOR_BYTES
    offset = int(b["offset_bytes"]) + arg.array_index * DESCRIPTOR_BYTES[b["type"]][0]
    if isinstance(arg, SamplerArg) and b["type"] == "combined_image_sampler":
        offset += COMBINED_SAMPLER_OFFSET_BYTES
    return BoundBuffer(arg=arg, descriptor_set=key[0], binding=key[1], type=b["type"], offset_bytes=offset,
                       array_index=arg.array_index)


def _check_buffer_size(index: int, arg: BufferArg, b: dict, where: str) -> None:
    """The buffer against the block the shader declares there: at least its fixed bytes (all of a uniform block),
    and a runtime-sized array `T data[]` at its end in whole elements."""
    size, name = arg.data.nbytes, f"{b['type']} '{b.get('name', '')}' (set {b['set']} binding {b['binding']})"
    stride = int(b.get("runtime_stride_bytes", 0))
    start = int(b.get("runtime_offset_bytes", 0)) if stride else int(b.get("block_bytes", 0))
    if size < start:
        raise BadInput(f"{where}: {_label(index, arg)} field 'count': {size} bytes, but the shader's {name} is "
                       f"{start} bytes; give count = {-(-start // arg.data.dtype.itemsize)} {arg.data.dtype.name}")
    if stride and (size - start) % stride:
        raise BadInput(f"{where}: {_label(index, arg)} field 'count': {size} bytes is not "
                       f"{f'a {start}-byte header and ' if start else ''}a whole number of {stride}-byte elements "
                       f"of the shader's {name} array")


def _check_image_shape(index: int, arg: ImageArg, b: dict, where: str) -> None:
    dims, fmt = b.get("dims"), b.get("format")
    if isinstance(dims, int) and dims in (2, 3) and arg.dims != dims:
        raise BadInput(f"{where}: {_label(index, arg)}: a {arg.dims}-D image for the shader's {dims}-D "
                       f"{b['type']} '{b.get('name', '')}' (give depth > 1 for a 3-D image, none for 2-D)")
    if fmt and b["type"] == "storage_image" and fmt != arg.format:
        raise BadInput(f"{where}: {_label(index, arg)} field 'format': {arg.format}, but the shader declares the "
                       f"storage image '{b.get('name', '')}' {fmt}; use format = \"{fmt}\"")


def push_constant_block(kernel, launch: Launch, where: str) -> bytes:
    """The push-constant bytes: scalar arguments in the order of the block's members (or at `offset`)."""
    members = list(kernel.radv_abi.get("push_constant_members", []))
    size = int(kernel.radv_abi.get("push_constant_bytes", 0))
    scalars = [(i, a) for i, a in enumerate(launch.args) if isinstance(a, ScalarArg)]
    if len(scalars) != len(members) and not all(a.offset_bytes is not None for _, a in scalars):
        names = ", ".join(f"{m['name']} ({m['type']}, {m['size_bytes']} bytes at {m['offset_bytes']})"
                          for m in members) or "none"
        raise BadInput(f"{where}: the launch gives {len(scalars)} scalar arguments but the shader's push-constant "
                       f"block has {len(members)} members: {names}; give one scalar per member, in order")
    block = bytearray(size)
    for k, (index, arg) in enumerate(scalars):
        raw = np.asarray(arg.value).tobytes()
        offset = arg.offset_bytes
        if offset is None:
            member = members[k]
            offset = int(member["offset_bytes"])
            if len(raw) != int(member["size_bytes"]):
                raise BadInput(f"{where}: {_label(index, arg)} field 'dtype': push-constant member "
                               f"'{member['name']}' is a {member['type']} ({member['size_bytes']} bytes), the "
                               f"launch gives {len(raw)} bytes")
        if offset + len(raw) > size:
            raise BadInput(f"{where}: {_label(index, arg)}: bytes {offset}-{offset + len(raw) - 1} lie outside the "
                           f"shader's {size}-byte push-constant block")
        block[offset:offset + len(raw)] = raw
    return bytes(block)

