"""SPIR-V reflection, in one place for every user (RADV compile, GLSL/HLSL launches, timing):

    reflection = reflect(spv_path, source)     # spirv-cross --reflect, as a dict
    reflected_bindings(reflection)             # [{set, binding, type, count, name}] sorted by (set, binding)
    push_constant_bytes(reflection)            # what the pipeline layout's push-constant range must cover
    workgroup_size(spv_path)                   # (x, y, z) from the SPIR-V itself: LocalSize / LocalSizeId /
                                               # the WorkgroupSize built-in, spec constants at their defaults

Group sizes are read from the module's own instructions rather than from spirv-cross, whose reflection of
LocalSizeId prints the constant's id instead of its value (spirv-cross 2022, Debian bookworm).
"""
from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

from gcnsim.errors import ToolchainError

REFLECTED_SECTIONS = ("textures", "separate_images", "separate_samplers", "images", "ubos", "ssbos")


def reflect(spv: Path, source: Path) -> dict:
    """spirv-cross's JSON reflection of `spv` (compiled from `source`, named in errors)."""
    tool = shutil.which("spirv-cross")
    if not tool:
        raise ToolchainError("spirv-cross", "not found on PATH; install the Debian package spirv-cross "
                                            "(apt-get install spirv-cross, or run `make setup`)")
    proc = subprocess.run([tool, str(spv), "--reflect", "--output", "/dev/stdout"], capture_output=True, text=True)
    if proc.returncode != 0:
        raise ToolchainError("spirv-cross", f"{source}: reflection failed: {proc.stderr.strip()}")
    try:
        return json.loads(proc.stdout)
    except ValueError as exc:
        raise ToolchainError("spirv-cross", f"{source}: reflection is not JSON ({exc})") from None


def _descriptor_type(section: str, type_name: str) -> str:
    """Reflection section -> Vulkan descriptor type, by the GLSL type spirv-cross prints."""
    buffer = "Buffer" in type_name
    if section == "textures":
        return "uniform_texel_buffer" if buffer else "combined_image_sampler"
    if section == "separate_images":
        return "uniform_texel_buffer" if buffer else "sampled_image"
    if section == "images":
        return "storage_texel_buffer" if buffer else "storage_image"
    return {"separate_samplers": "sampler", "ubos": "uniform_buffer", "ssbos": "storage_buffer"}[section]


def reflected_bindings(reflection: dict) -> list[dict]:
    """Every descriptor binding of the shader: set, binding, Vulkan descriptor type, array count, name; what a
    launch is checked against before it runs: a buffer block's fixed bytes (`block_bytes`) and, when it ends in a
    runtime-sized array, where it starts and its stride (`runtime_offset_bytes`, `runtime_stride_bytes`), and its
    members (`members`: name, GLSL type, offset, array sizes and strides) for launch files that give it by field; an image's dimensions (`dims`: 1, 2, 3, or
    "cube") and a storage image's declared format (`format`, GLSL's name: rgba16f, rgba8 ...)."""
    bindings = []
    for section in REFLECTED_SECTIONS:
        for res in reflection.get(section, []):
            count = 1
            for dim in res.get("array", []):
                count *= max(int(dim), 1)   # a runtime-sized array (0) gets one descriptor here
            entry = {"set": int(res.get("set", 0)), "binding": int(res.get("binding", 0)),
                     "type": _descriptor_type(section, str(res.get("type", ""))), "count": count,
                     "name": res.get("name", "")}
            entry.update(_shape(section, res, reflection.get("types", {})))
            bindings.append(entry)
    return sorted(bindings, key=lambda b: (b["set"], b["binding"]))


def _shape(section: str, res: dict, types: dict) -> dict:
    if section in ("ubos", "ssbos"):
        shape = {"block_bytes": int(res.get("block_size", 0))}
        members = types.get(str(res.get("type", "")), {}).get("members", [])
        shape["members"] = [{"name": str(m.get("name", "")), "type": str(m.get("type", "")),
                             "offset_bytes": int(m.get("offset", 0)), "array": [int(d) for d in m.get("array", [])],
                             "array_stride": int(m.get("array_stride", 0)),
                             "matrix_stride": int(m.get("matrix_stride", 16)), "row_major": bool(m.get("row_major")),
                             "struct": str(m.get("type", "")) in types} for m in members]
        if members and list(members[-1].get("array", []))[:1] == [0]:     # `vec4 data[];`
            shape.update(runtime_offset_bytes=int(members[-1].get("offset", 0)),
                         runtime_stride_bytes=int(members[-1].get("array_stride", 0)))
        return shape
    dim = _DIMENSION.search(str(res.get("type", "")))
    if dim is None or "Buffer" in str(res.get("type", "")):
        return {}
    shape = {"dims": "cube" if dim.group(1) == "Cube" else _COORDS[dim.group(1)] if dim.group(1) != "1D" else 1}
    if section == "images" and res.get("format") not in (None, "", "unknown"):
        shape["format"] = GLSL_FORMATS.get(str(res["format"]), str(res["format"]))
    return shape


def binding_collisions(bindings: list[dict]) -> list[tuple[dict, dict]]:
    """Pairs of resources on one (set, binding): the descriptor set layout, and so the code, would be wrong."""
    seen: dict[tuple[int, int], dict] = {}
    clashes = []
    for b in bindings:
        key = (b["set"], b["binding"])
        if key in seen:
            clashes.append((seen[key], b))
        else:
            seen[key] = b
    return clashes


_SCALAR_BYTES = {"float": 4, "int": 4, "uint": 4, "bool": 4, "double": 8, "int64_t": 8, "uint64_t": 8,
                 "half": 2, "float16_t": 2}
_VECTOR = re.compile(r"^(|i|u|b|d)vec([234])$")
_MATRIX = re.compile(r"^(|d)mat([234])(?:x([234]))?$")


def _type_bytes(type_name: str, types: dict, member: dict | None = None) -> int:
    if type_name in types:
        return _struct_bytes(types[type_name], types)
    if type_name in _SCALAR_BYTES:
        return _SCALAR_BYTES[type_name]
    vec = _VECTOR.match(type_name)
    if vec:
        return int(vec.group(2)) * (8 if vec.group(1) == "d" else 4)
    mat = _MATRIX.match(type_name)
    if mat:
        columns = int(mat.group(2))
        stride = int((member or {}).get("matrix_stride", 16))
        return columns * stride
    return 16   # an unknown type: a conservative vec4


def _struct_bytes(struct: dict, types: dict) -> int:
    end = 0
    for m in struct.get("members", []):
        size = _type_bytes(str(m.get("type", "")), types, m)
        for dim in m.get("array", []):
            size = max(int(dim), 1) * int(m.get("array_stride", size))
        end = max(end, int(m.get("offset", 0)) + size)
    return end


def push_constant_bytes(reflection: dict) -> int:
    """Size of the push-constant block (what the pipeline layout's range must cover), rounded to dwords."""
    types = reflection.get("types", {})
    total = 0
    for block in reflection.get("push_constants", []):
        total = max(total, _type_bytes(str(block.get("type", "")), types))
    return (total + 3) // 4 * 4


GLSL_FORMATS = {"r11f_g11f_b10f": "r11g11b10f"}      # GLSL format qualifiers spelled otherwise in launch files
_DIMENSION = re.compile(r"(1D|2D|3D|Cube|Rect)(MS)?")
_COORDS = {"1D": 1, "2D": 2, "Rect": 2, "3D": 3, "Cube": 2}   # a cube's face (and any array layer) comes with DA


def mimg_coords(reflection: dict) -> str:
    """Image coordinate counts for the GFX6/7 decoder, e.g. "sample=3,load=2", from the image types: sampled
    images (textures, separate images) and all images for loads/stores. A kind whose images disagree is left out
    (the decoder then assumes 2D)."""
    def coords(sections):
        found = set()
        for section in sections:
            for res in reflection.get(section, []):
                dim = _DIMENSION.search(str(res.get("type", "")))
                if dim and "Buffer" not in str(res.get("type", "")):
                    found.add(_COORDS[dim.group(1)] + (1 if dim.group(2) else 0))
        return found.pop() if len(found) == 1 else None
    parts = {"sample": coords(("textures", "separate_images")), "load": coords(("images",))}
    if parts["load"] is None:
        parts["load"] = coords(("textures", "separate_images", "images"))
    return ",".join(f"{k}={v}" for k, v in parts.items() if v is not None)


# ---------------------------------------------------------------- group size from the SPIR-V words

SPIRV_MAGIC = 0x07230203
_OP_ENTRY_POINT, _OP_EXECUTION_MODE, _OP_EXECUTION_MODE_ID = 15, 16, 331
_OP_CONSTANT, _OP_CONSTANT_COMPOSITE, _OP_SPEC_CONSTANT, _OP_SPEC_CONSTANT_COMPOSITE = 43, 44, 50, 51
_OP_DECORATE, _DECORATION_BUILTIN, _BUILTIN_WORKGROUP_SIZE = 71, 11, 25
_MODE_LOCAL_SIZE, _MODE_LOCAL_SIZE_ID = 17, 38
EXECUTION_MODELS = {0: "vertex", 1: "hull", 2: "domain", 3: "geometry", 4: "pixel", 5: "compute"}


def _instructions(words: list[int]):
    pos = 5
    while pos < len(words):
        count, opcode = words[pos] >> 16, words[pos] & 0xFFFF
        if count == 0:
            return
        yield opcode, words[pos + 1:pos + count]
        pos += count


def spirv_words(spv: Path) -> list[int]:
    data = Path(spv).read_bytes()
    words = [int.from_bytes(data[i:i + 4], sys.byteorder) for i in range(0, len(data) - len(data) % 4, 4)]
    if not words or words[0] != SPIRV_MAGIC:
        raise ToolchainError("glslang", f"{spv}: not a SPIR-V module")
    return words


def workgroup_size(spv: Path) -> tuple[int, int, int] | None:
    """The compute entry point's group size: a WorkgroupSize built-in constant if the module has one (it
    overrides the mode), else LocalSize, else LocalSizeId with its constants resolved. Specialization constants
    count at their default values, which is what the pipeline is created with. None if there is no compute
    entry point."""
    constants: dict[int, int] = {}
    composites: dict[int, list[int]] = {}
    modes: list[tuple[int, list[int]]] = []
    builtin_ids: set[int] = set()
    for opcode, ops in _instructions(spirv_words(spv)):
        if opcode in (_OP_CONSTANT, _OP_SPEC_CONSTANT) and len(ops) >= 3:
            constants[ops[1]] = ops[2]
        elif opcode in (_OP_CONSTANT_COMPOSITE, _OP_SPEC_CONSTANT_COMPOSITE) and len(ops) >= 5:
            composites[ops[1]] = ops[2:5]
        elif opcode in (_OP_EXECUTION_MODE, _OP_EXECUTION_MODE_ID) and len(ops) >= 5:
            modes.append((ops[1] + (1000 if opcode == _OP_EXECUTION_MODE_ID else 0), ops[2:5]))
        elif opcode == _OP_DECORATE and ops[1:3] == [_DECORATION_BUILTIN, _BUILTIN_WORKGROUP_SIZE]:
            builtin_ids.add(ops[0])
    for ident in builtin_ids & set(composites):
        return tuple(constants.get(c, 1) for c in composites[ident])
    for mode, values in modes:
        if mode == _MODE_LOCAL_SIZE:
            return tuple(values)
        if mode == 1000 + _MODE_LOCAL_SIZE_ID:
            return tuple(constants.get(v, 1) for v in values)
    return None


def entry_points(spv: Path) -> list[tuple[str, str]]:
    """(name, stage) of every OpEntryPoint, stage as in EXECUTION_MODELS."""
    out = []
    for opcode, ops in _instructions(spirv_words(spv)):
        if opcode == _OP_ENTRY_POINT:
            raw = b"".join(w.to_bytes(4, "little") for w in ops[2:])
            out.append((raw.split(b"\0", 1)[0].decode(), EXECUTION_MODELS.get(ops[0], f"model {ops[0]}")))
    return out
