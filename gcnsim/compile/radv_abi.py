"""RADV's compute-shader ABI for one compiled pipeline: what each user/system SGPR holds, and where each
descriptor sits in its set's memory (docs/kernel-abi.md, "RADV compute ABI").

RADV (Mesa 22.3, src/amd/vulkan/radv_shader_args.c) declares a compute shader's SGPR arguments in this order:
the 2-SGPR ring-offsets pointer (s[0:1]); one 32-bit pointer per used descriptor set (or one pointer to a table of
them when they do not fit in the 16 user SGPRs); a 32-bit push-constant pointer unless every push constant is
passed inline; the inline push-constant dwords; a 64-bit pointer to the group counts (gl_NumWorkGroups); then the
system SGPRs: the used workgroup ids x, y, z, the thread-group info (when the local invocation index or subgroup
id is used) and, for ACO, the scratch wave offset. v0-v2 hold the local invocation id.

The usage facts come from the pipeline's final NIR (RADV's internal representation) and the reflection; the
layout is then checked against the argument list the backend itself printed (ACO's `p_startpgm`, or the
`define amdgpu_cs` signature of RADV's LLVM IR), so a disagreement is an error, never a silent guess."""
from __future__ import annotations

import base64
import re

USER_SGPR_LIMIT = 16                     # compute: 16 user SGPRs (SPI_SHADER_USER_DATA_0..15)
MAX_INLINE_PUSH_DWORDS = 32              # ac_shader_args.h AC_MAX_INLINE_PUSH_CONSTS
MAX_INLINE_PUSH_DWORDS_WITH_POINTER = 8  # AC_MAX_INLINE_PUSH_CONSTS_WITH_INDIRECT
MAX_PUSH_CONSTANT_BYTES = 256            # RADV's MAX_PUSH_CONSTANTS_SIZE (the inline mask is 64 dwords)
# RADV's descriptor-set layout: (size in bytes, alignment) per descriptor (radv_descriptor_set.c). A storage image
# is 32 bytes (no FMASK descriptor) in Mesa 22.3: raymarch.comp's code reads the combined image sampler after a
# storage image at binding 1 from byte 64, not 96 (`s_load_dwordx8 s[24:31], s[2:3], 0x40` on GFX8)
DESCRIPTOR_BYTES = {"uniform_buffer": (16, 16), "storage_buffer": (16, 16), "uniform_texel_buffer": (16, 16),
                    "storage_texel_buffer": (16, 16), "sampled_image": (64, 32), "storage_image": (32, 32),
                    "combined_image_sampler": (96, 32), "sampler": (16, 16)}

_LOAD_CONST = re.compile(r"(ssa_\d+) = load_const \((0x[0-9a-f]+)")
_PUSH = re.compile(r"vec(\d+) (\d+) (?:con |div )?(ssa_\d+) = intrinsic load_push_constant \((ssa_\d+)\) "
                   r"\(base=(\d+)")
_WGID = re.compile(r"(ssa_\d+) = intrinsic load_workgroup_id ")
_STARTPGM = re.compile(r"^(.*)= p_startpgm", re.M)
_ACO_ARG = re.compile(r"([sv])(\d+): (?:\(kill\))?%\d+:([sv])\[(\d+)(?:-(\d+))?\]")
_LLVM_DEFINE = re.compile(r"define amdgpu_cs void @\w+\((.*)\) #", re.M)


def descriptor_offsets(bindings: list[dict]) -> dict[tuple[int, int], int]:
    """(set, binding) -> byte offset of the descriptor in its set, RADV's rule: bindings in ascending order, each
    aligned to its type's alignment, arrays of `count` descriptors."""
    offsets: dict[tuple[int, int], int] = {}
    for set_index in sorted({int(b["set"]) for b in bindings}):
        cursor = 0
        for b in sorted((b for b in bindings if int(b["set"]) == set_index), key=lambda b: int(b["binding"])):
            size, align = DESCRIPTOR_BYTES[b["type"]]
            cursor = -(-cursor // align) * align
            offsets[(set_index, int(b["binding"]))] = cursor
            cursor += size * int(b.get("count", 1))
    return offsets


def push_constant_usage(nir: str) -> tuple[int, bool]:
    """(inline mask of push-constant dwords, whether every load can be inlined), as RADV gathers them."""
    consts = {name: int(value, 16) for name, value in _LOAD_CONST.findall(nir)}
    mask, inline_all = 0, True
    for width, bits, _, offset_ssa, base in _PUSH.findall(nir):
        width, bits, base = int(width), int(bits), int(base)
        if offset_ssa in consts and bits >= 32:
            start = (base + consts[offset_ssa]) // 4
            size = width * bits // 32
            if start + size <= MAX_PUSH_CONSTANT_BYTES // 4:
                mask |= ((1 << size) - 1) << start
                continue
        inline_all = False
    return mask, inline_all


def _workgroup_ids_used(nir: str) -> list[bool]:
    used = [False, False, False]
    for name in _WGID.findall(nir):
        for use in re.finditer(rf"\b{name}(\.[xyzw]+)?\b(?! =)", nir):
            components = use.group(1)
            for dim, letter in enumerate("xyz"):
                if components is None or letter in components[1:]:
                    used[dim] = True
    return used


def user_data_layout(nir: str, bindings: list[dict], compiler: str) -> list[dict]:
    """The SGPR arguments in order: [{"kind", "sgpr", "count", ...}] (kinds: ring_offsets, descriptor_set
    (+ "set"), descriptor_set_table, push_constant_pointer, push_constant (+ "dword"), num_workgroups_pointer,
    workgroup_id (+ "dim"), tg_size, scratch_offset)."""
    sets = sorted({int(b["set"]) for b in bindings})
    uses_push = "load_push_constant" in nir
    uses_grid = "load_num_workgroups" in nir
    mask, inline_all = push_constant_usage(nir)
    fixed = 2 + (1 if uses_push else 0) + (2 if uses_grid else 0)
    remaining = USER_SGPR_LIMIT - fixed
    indirect_sets = remaining < len(sets)
    remaining = remaining - 1 if indirect_sets else remaining - len(sets)
    dwords = [d for d in range(64) if mask >> d & 1]
    pointer = uses_push
    if dwords and len(dwords) <= min(remaining + 1, MAX_INLINE_PUSH_DWORDS) and inline_all:
        pointer = False
    else:
        dwords = dwords[:min(remaining, MAX_INLINE_PUSH_DWORDS_WITH_POINTER)]
    args: list[dict] = [{"kind": "ring_offsets", "count": 2}]
    if indirect_sets:
        args.append({"kind": "descriptor_set_table", "count": 1})
    else:
        args += [{"kind": "descriptor_set", "set": s, "count": 1} for s in sets]
    if pointer:
        args.append({"kind": "push_constant_pointer", "count": 1})
    args += [{"kind": "push_constant", "dword": d, "count": 1} for d in dwords]
    if uses_grid:
        args.append({"kind": "num_workgroups_pointer", "count": 2})
    args += [{"kind": "workgroup_id", "dim": d, "count": 1} for d, used in enumerate(_workgroup_ids_used(nir))
             if used]
    if any(f"intrinsic {name} " in nir for name in ("load_local_invocation_index", "load_subgroup_id",
                                                      "load_num_subgroups")):
        args.append({"kind": "tg_size", "count": 1})
    if compiler == "aco":
        args.append({"kind": "scratch_offset", "count": 1})
    sgpr = 0
    for arg in args:
        arg["sgpr"] = sgpr
        sgpr += arg["count"]
    return args


def declared_sgpr_args(representations: dict[str, str], compiler: str) -> list[int] | None:
    """SGPR counts of the arguments the backend declared, in order (None when the text has no argument list)."""
    if compiler == "aco":
        match = _STARTPGM.search(representations.get("ACO IR", ""))
        if not match:
            return None
        return [int(size) for file, size, *_ in _ACO_ARG.findall(match.group(1)) if file == "s"]
    match = _LLVM_DEFINE.search(representations.get("LLVM IR", ""))
    if not match:
        return None
    counts = [2]                                        # s[0:1]: the ring offsets LLVM's mesa3d ABI reserves
    for param in _split_params(match.group(1)):
        if " inreg " in f" {param} ":
            counts.append(_llvm_sgprs(param))
    return counts


def _split_params(text: str) -> list[str]:
    params, depth, current = [], 0, ""
    for ch in text:
        depth += ch in "<([{"
        depth -= ch in ">)]}"
        if ch == "," and depth == 0:
            params.append(current.strip())
            current = ""
        else:
            current += ch
    return params + ([current.strip()] if current.strip() else [])


def _llvm_sgprs(param: str) -> int:
    vector = re.match(r"<(\d+) x i32>", param)
    if vector:
        return int(vector.group(1))
    if param.startswith("ptr addrspace(4)") or param.startswith("i64"):
        return 2
    return 1


def push_constant_members(reflection: dict) -> list[dict]:
    """The push-constant block's members: name, byte offset, byte size, GLSL type (from spirv-cross)."""
    from gcnsim.compile.reflection import _type_bytes
    types = reflection.get("types", {})
    members = []
    for block in reflection.get("push_constants", []):
        for m in types.get(str(block.get("type", "")), {}).get("members", []):
            size = _type_bytes(str(m.get("type", "")), types, m)
            for dim in m.get("array", []):
                size = max(int(dim), 1) * int(m.get("array_stride", size))
            members.append({"name": str(m.get("name", "")), "offset_bytes": int(m.get("offset", 0)),
                            "size_bytes": size, "type": str(m.get("type", ""))})
    return members


def abi_record(representations: dict[str, str], reflection_bindings: list[dict], compiler: str,
               reflection: dict, spirv: bytes = b"") -> dict:
    """What the emulator and the lavapipe reference need to set a RADV dispatch up (CompiledKernel.radv_abi),
    with the SPIR-V RADV compiled (base64): lavapipe runs that very module, so its bindings (HLSL register shifts
    included), defines and entry point are the kernel's."""
    from gcnsim.compile.reflection import push_constant_bytes
    nir = representations.get("NIR Shader(s)", "")
    offsets = descriptor_offsets(reflection_bindings)
    return {"compiler": compiler, "spirv_base64": base64.b64encode(spirv).decode("ascii"),
            "user_data": user_data_layout(nir, reflection_bindings, compiler),
            "declared_sgpr_args": declared_sgpr_args(representations, compiler),
            "bindings": [{**b, "offset_bytes": offsets[(int(b["set"]), int(b["binding"]))]}
                         for b in reflection_bindings],
            "push_constant_bytes": push_constant_bytes(reflection),
            "push_constant_members": push_constant_members(reflection)}
