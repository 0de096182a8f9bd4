"""A GLSL/HLSL uniform or storage block given member by member in a launch file (`fields = { ... }`), packed into
the bytes the shader reads: each member at the offset, array stride and matrix stride of the SPIR-V reflection
(std140 / std430 / HLSL cbuffer packing, whichever the front end chose), in the member's own type.

    resolve_fields(kernel, launch, where) -> Launch     # every `fields` buffer packed; others unchanged

Errors name the argument, the member and what the block declares (exit 2)."""
from __future__ import annotations

import dataclasses
import re

import numpy as np

from gcnsim.errors import BadInput
from gcnsim.launch import BufferArg, Launch

_SCALARS = {"float": "<f4", "int": "<i4", "uint": "<u4", "bool": "<u4", "double": "<f8", "half": "<f2",
            "float16_t": "<f2", "int64_t": "<i8", "uint64_t": "<u8"}
_VECTOR_BASE = {"": "float", "i": "int", "u": "uint", "b": "bool", "d": "double"}
_VECTOR = re.compile(r"^(|i|u|b|d)vec([234])$")
_MATRIX = re.compile(r"^(|d)mat([234])(?:x([234]))?$")


def resolve_fields(kernel, launch: Launch, where: str) -> Launch:
    if not any(isinstance(a, BufferArg) and a.fields for a in launch.args):
        return launch
    if not kernel.radv_abi:
        name = next(a.name for a in launch.args if isinstance(a, BufferArg) and a.fields)
        raise BadInput(f"{where}: {name} field 'fields': only GLSL/HLSL blocks are given by member; an OpenCL "
                       f"buffer takes dtype, count and init")
    declared = {(int(b["set"]), int(b["binding"])): b for b in kernel.radv_abi.get("bindings", [])}
    args = []
    for index, arg in enumerate(launch.args):
        if isinstance(arg, BufferArg) and arg.fields:
            block = declared.get((arg.descriptor_set, arg.binding))
            if block is None or "members" not in block:
                raise BadInput(f"{where}: args[{index}] ({arg.name}) field 'fields': set {arg.descriptor_set} "
                               f"binding {arg.binding} is not a uniform or storage block of the shader")
            arg = dataclasses.replace(arg, data=pack_block(arg, block, f"{where}: args[{index}] ({arg.name})"))
        args.append(arg)
    return dataclasses.replace(launch, args=tuple(args))


def _layout(member: dict) -> tuple[str, int, int, int]:
    """(numpy dtype, components per column, columns, column stride in bytes) of one member's element."""
    type_name = member["type"]
    if type_name in _SCALARS:
        return _SCALARS[type_name], 1, 1, 0
    vec = _VECTOR.match(type_name)
    if vec:
        return _SCALARS[_VECTOR_BASE[vec.group(1)]], int(vec.group(2)), 1, 0
    mat = _MATRIX.match(type_name)
    if mat:
        columns, rows = int(mat.group(2)), int(mat.group(3) or mat.group(2))
        return _SCALARS["double" if mat.group(1) else "float"], rows, columns, int(member["matrix_stride"])
    raise ValueError(type_name)


def pack_block(arg: BufferArg, block: dict, where: str) -> np.ndarray:
    """The block's bytes (as dwords, rounded up to 16 bytes: RADV reads uniform blocks 16 bytes at a time)."""
    members = {m["name"]: m for m in block["members"]}
    names = ", ".join(f"{m['name']} ({m['type']}{''.join(f'[{d}]' for d in m['array'])})"
                      for m in block["members"])
    missing = [n for n in members if n not in dict(arg.fields)]
    if missing:
        raise BadInput(f"{where} field 'fields': no value for {', '.join(missing)}; the block "
                       f"'{block.get('name', '')}' has {names}")
    placed, end = [], int(block.get("block_bytes", 0))
    for name, values in arg.fields:
        member = members.get(name)
        if member is None:
            raise BadInput(f"{where} field 'fields.{name}': the block '{block.get('name', '')}' has no member "
                           f"{name}; it has {names}")
        placed.append((member, values, *_member_bytes(member, values, f"{where} field 'fields.{name}'")))
        end = max(end, placed[-1][-1])
    raw = np.zeros(-(-end // 16) * 16, np.uint8)
    for member, values, dtype, offsets, _ in placed:
        raw[offsets[:, None] + np.arange(np.dtype(dtype).itemsize)] = \
            np.asarray(values, dtype=dtype).view(np.uint8).reshape(len(values), -1)
    return raw.view("<u4")


def _member_bytes(member: dict, values: tuple, where: str) -> tuple[str, np.ndarray, int]:
    """(dtype, byte offset of every value, end of the member) for the given values."""
    if member.get("struct"):
        raise BadInput(f"{where}: {member['name']} is a struct; give the block as a buffer with dtype, count and "
                       f"init = \"file\"")
    try:
        dtype, rows, columns, column_stride = _layout(member)
    except ValueError:
        raise BadInput(f"{where}: the member's type {member['type']} is not one gcnsim packs; give the block as a "
                       f"buffer with dtype, count and init = \"file\"") from None
    size = np.dtype(dtype).itemsize
    per_element = rows * columns
    dims = member["array"]
    count = int(np.prod(dims)) if dims and 0 not in dims else (None if dims else 1)
    if count is not None and len(values) != count * per_element or count is None and len(values) % per_element:
        shape = f"{count} x {per_element}" if count is not None else f"a multiple of {per_element}"
        raise BadInput(f"{where}: {len(values)} value(s), the member {member['type']}"
                       f"{''.join(f'[{d}]' for d in dims)} takes {shape}")
    k = np.arange(len(values))
    element, within = k // per_element, k % per_element
    column, row = within // rows, within % rows
    if member.get("row_major") and columns > 1:
        offsets_in = row * column_stride + column * size
    else:
        offsets_in = column * column_stride + row * size
    offsets = member["offset_bytes"] + element * int(member["array_stride"]) + offsets_in
    return dtype, offsets.astype(np.int64), int(offsets.max()) + size if len(values) else member["offset_bytes"]
