"""RADV's compute ABI as the emulator sets it up for GLSL/HLSL shaders (docs/kernel-abi.md, "RADV compute ABI").

Memory: every allocation sits below 4 GiB, because RADV's code reaches descriptor sets (directly, or through a
table of 32-bit set addresses when the sets do not fit in user SGPRs) and the push-constant block through 32-bit
pointers whose high half is the device's address32_hi (0 on the null device RADV compiles
for: ACO's code sets it with `s_mov_b32 s3, 0`). Each descriptor set is one allocation holding the descriptors at
RADV's offsets (gcnsim.compile.radv_abi.descriptor_offsets); a buffer descriptor is the 4-dword V# RADV writes
(base address, num_records = the buffer's size in bytes, dword 3 = DST_SEL xyzw, 32-bit float format).

Registers: the user SGPRs of CompiledKernel.radv_abi["user_data"] (descriptor-set pointers, inline push-constant
dwords or the push-constant pointer, the group-count pointer), then the workgroup ids, the thread-group info, the
scratch wave offset; v0-v2 the local invocation id; EXEC the group's lanes."""
from __future__ import annotations

import numpy as np

from gcnsim.isa.descriptors import SamplerState, buffer_descriptor, image_descriptor, sampler_descriptor
from gcnsim.isa.image_formats import IMAGE_FORMATS, texels_to_memory
from gcnsim.launch import BufferArg, ImageArg
from gcnsim.shader_launch import bind_buffers, push_constant_block

from .abi import ProgramResources
from .prepare import UnsupportedInstruction
from .state import EXEC_HI, EXEC_LO

RADV_BASE_ADDRESS = 0x1_0000            # first allocation: low memory, reachable by 32-bit pointers
ADDRESS32_HI = 0
LDS_SYMBOL = "compute_lds"             # RADV-LLVM: `@compute_lds` (addrspace 3), the group's LDS at offset 0
# s[0:1] of a compute shader: dwords 0-1 of the scratch V# (RADV writes the scratch buffer's address there; the
# code sets num_records -1 and dword 3 with ADD_TID_ENABLE itself and adds the wave offset). The emulator's
# scratch is a private array per batch, so the base is 0 and the wave offset SGPR selects the wave's slot.
SCRATCH_BASE = (0, 0)


def check_supported(kernel) -> None:
    abi = kernel.radv_abi
    layout = abi.get("user_data", [])
    declared = abi.get("declared_sgpr_args")
    if declared is not None and not _same_sgprs(declared, [int(a["count"]) for a in layout]):
        raise UnsupportedInstruction(
            f"kernel {kernel.name}: RADV declared SGPR arguments of sizes {list(declared)}, gcnsim's model of "
            f"RADV's compute ABI expects {[a['kind'] for a in layout]}; the emulator cannot set this shader up "
            f"(docs/kernel-abi.md, RADV compute ABI)")


def _same_sgprs(declared: list[int], modelled: list[int]) -> bool:
    """The backend's argument list covers the same SGPRs with a boundary at every modelled argument's start (ACO in
    Mesa 22.3 declares the 64-bit group-count pointer as two 1-SGPR arguments: [2, 1, 1, 1, ...] for [2, 1, 2, ...])."""
    def starts(counts):
        return {sum(counts[:i]) for i in range(len(counts))}
    return sum(declared) == sum(modelled) and starts(modelled) <= starts(list(declared))


def sgpr_layout(kernel) -> list[dict]:
    """RADV's SGPR arguments; with scratch, RADV-LLVM's code also gets the scratch wave offset LLVM appends after
    the system SGPRs (ACO declares it itself, last)."""
    layout = [dict(a) for a in kernel.radv_abi.get("user_data", [])]
    if kernel.scratch_bytes and kernel.radv_abi.get("compiler") == "llvm":
        end = layout[-1]["sgpr"] + layout[-1]["count"] if layout else 0
        layout.append({"kind": "scratch_offset", "count": 1, "sgpr": end})
    return layout


def resources(kernel) -> ProgramResources:
    layout = sgpr_layout(kernel)
    dims = {a["dim"] for a in layout if a["kind"] == "workgroup_id"}
    user = sum(int(a["count"]) for a in layout if a["kind"] not in ("workgroup_id", "tg_size", "scratch_offset"))
    return ProgramResources(vgprs=max(kernel.vgprs, 4), user_sgprs=user,
                            tgid_enabled=tuple(d in dims for d in range(3)),
                            tg_size_enabled=any(a["kind"] == "tg_size" for a in layout), tidig_components=3,
                            scratch_enabled=False, f32_denormals=False)   # RADV: FLOAT_MODE keeps f64 only


def _descriptor(run, mem, arg) -> np.ndarray:
    """The hardware descriptor RADV writes for the argument: a buffer's V#, an image's T# (the same 8-dword layout
    the image library builds, docs/images.md), a sampler's S# (all from gcnsim/isa/descriptors.py)."""
    if isinstance(arg, BufferArg):
        alloc = run.buffer_allocs[arg.name] = mem.allocate(arg.name, arg.data, "global")
        return np.array(buffer_descriptor(alloc.base, alloc.size_bytes), "<u4")
    if isinstance(arg, ImageArg):
        depth, height, width, _ = arg.data.shape
        alloc = run.buffer_allocs[arg.name] = mem.allocate(
            arg.name, texels_to_memory(IMAGE_FORMATS[arg.format], arg.data), "image")
        return np.array(image_descriptor(address=alloc.base, width=width, height=height, depth=depth,
                                         format=arg.format, dims=arg.dims), "<u4")
    return np.array(sampler_descriptor(SamplerState(normalized_coords=arg.normalized_coords,
                                                    addressing=arg.addressing, filtering=arg.filtering)), "<u4")


def lay_out_memory(run, kernel, launch) -> dict[str, int]:
    """Buffers, descriptor sets (and their table), the push-constant block, the group counts; returns the user-data
    values by kind: {"set:<n>": address, "set_table": address, "push": address, "push_bytes": bytes, "grid":
    address}."""
    mem = run.memory
    where = f"kernel {kernel.name}"
    bound = bind_buffers(kernel, launch, where)
    run.buffer_allocs = {}
    set_words: dict[int, np.ndarray] = {}
    for b in kernel.radv_abi.get("bindings", []):
        end = (int(b["offset_bytes"]) + 96 * int(b.get("count", 1))) // 4
        words = set_words.setdefault(int(b["set"]), np.zeros(0, "<u4"))
        if words.size < end:
            set_words[int(b["set"])] = np.concatenate([words, np.zeros(end - words.size, "<u4")])
    for item in bound:
        words = _descriptor(run, mem, item.arg)
        first = item.offset_bytes // 4
        set_words[item.descriptor_set][first:first + len(words)] = words
    values: dict[str, object] = {}
    for index, words in set_words.items():
        values[f"set:{index}"] = mem.allocate(f"descriptor set {index}", words, "constant").base
    if any(a["kind"] == "descriptor_set_table" for a in kernel.radv_abi.get("user_data", [])):
        table = np.array([values.get(f"set:{i}", 0) for i in range(max(set_words, default=-1) + 1)], "<u4")
        values["set_table"] = mem.allocate("descriptor set table", table, "constant").base
    push = push_constant_block(kernel, launch, where)
    values["push_bytes"] = push
    if push:
        values["push"] = mem.allocate("push constants", np.frombuffer(push + bytes(16), np.uint8),
                                      "constant").base
    groups = list(launch.num_groups) + [1] * (3 - len(launch.num_groups))
    values["grid"] = mem.allocate("num_workgroups", np.array(groups, "<u4"), "constant").base
    mem.finalize()
    return values


def initial_registers(st, kernel, values: dict, group_ids: np.ndarray, waves_per_group: int,
                      local_size: tuple[int, int, int]) -> None:
    push = values["push_bytes"]
    push_dwords = np.frombuffer(push + bytes(-len(push) % 4), "<u4") if push else np.zeros(0, "<u4")
    wave_in_group = np.arange(st.waves) % waves_per_group
    for arg in sgpr_layout(kernel):
        row, kind = int(arg["sgpr"]), arg["kind"]
        if kind == "ring_offsets":
            st.sgpr[row], st.sgpr[row + 1] = np.uint32(SCRATCH_BASE[0]), np.uint32(SCRATCH_BASE[1])
        elif kind == "descriptor_set":
            st.sgpr[row] = np.uint32(values.get(f"set:{arg['set']}", 0))
        elif kind == "descriptor_set_table":    # 32-bit set addresses, one per set index (set n at byte 4n)
            st.sgpr[row] = np.uint32(values["set_table"])
        elif kind == "push_constant_pointer":
            st.sgpr[row] = np.uint32(values.get("push", 0))
        elif kind == "push_constant":
            dword = int(arg["dword"])
            st.sgpr[row] = push_dwords[dword] if dword < push_dwords.size else np.uint32(0)
        elif kind == "num_workgroups_pointer":
            st.sgpr[row], st.sgpr[row + 1] = np.uint32(values["grid"]), np.uint32(ADDRESS32_HI)
        elif kind == "workgroup_id":
            st.sgpr[row] = group_ids[:, int(arg["dim"])].astype(np.uint32)
        elif kind == "tg_size":
            st.sgpr[row] = np.uint32(waves_per_group) | (wave_in_group.astype(np.uint32) << np.uint32(6))
        elif kind == "scratch_offset":           # this wave's slot: 64 lanes x ScratchSize bytes
            st.sgpr[row] = (np.arange(st.waves) * 64 * kernel.scratch_bytes).astype(np.uint32)
    linear = wave_in_group[:, None] * 64 + np.arange(64)[None, :]
    lx, ly, _ = local_size
    for dim, ids in enumerate((linear % lx, (linear // lx) % ly, linear // (lx * ly))):
        st.vgpr[dim] = ids.astype(np.uint32)
    words = np.packbits(linear < int(np.prod(local_size)), axis=1, bitorder="little").view("<u4")
    st.sgpr[EXEC_LO], st.sgpr[EXEC_HI] = words[:, 0], words[:, 1]
    st.sgpr[124] = np.uint32(0xFFFFFFFF)     # M0: ACO sets it itself before LDS instructions on GFX6-8
