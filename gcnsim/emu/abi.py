"""The kernel ABI of clang-16's `amdgcn--` triple (Mesa/clover), as the emulator sets it up. See docs/kernel-abi.md.

Kernel-argument segment (pointed to by the first two user SGPRs): 9 dwords of implicit values first (number of
groups x/y/z, global size x/y/z, local size x/y/z), explicit arguments from byte 36 at their natural alignment
relative to byte 36, then (4-byte aligned after the explicit arguments) work_dim and the global offset x/y/z."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gcnsim.compile.kernel import CompiledKernel
from gcnsim.errors import BadInput
from gcnsim.launch import BufferArg, ImageArg, Launch, LocalArg, SamplerArg, ScalarArg

RSRC1, RSRC2 = 0xB848, 0xB84C
EXPLICIT_OFFSET_BYTES = 36
LOCAL_ALIGN_BYTES = 16


@dataclass(frozen=True)
class ProgramResources:
    """The fields of COMPUTE_PGM_RSRC1/2 the emulator needs."""
    vgprs: int
    user_sgprs: int
    tgid_enabled: tuple[bool, bool, bool]
    tg_size_enabled: bool
    tidig_components: int          # work-item id VGPRs set: 1..3 (v0 = x, v1 = y, v2 = z)
    scratch_enabled: bool
    f32_denormals: bool            # FLOAT_MODE f32 denormal bits (0 = flush)

    @classmethod
    def from_kernel(cls, kernel: CompiledKernel) -> "ProgramResources":
        regs = kernel.config_registers
        rsrc1, rsrc2 = int(regs.get(RSRC1, 0)), int(regs.get(RSRC2, 0x1384))
        float_mode = (rsrc1 >> 12) & 0xFF
        return cls(vgprs=max(kernel.vgprs, ((rsrc1 & 0x3F) + 1) * 4), user_sgprs=(rsrc2 >> 1) & 0x1F,
                   tgid_enabled=tuple(bool(rsrc2 >> bit & 1) for bit in (7, 8, 9)),
                   tg_size_enabled=bool(rsrc2 >> 10 & 1), tidig_components=((rsrc2 >> 11) & 3) + 1,
                   scratch_enabled=bool(rsrc2 & 1), f32_denormals=((float_mode >> 4) & 3) != 0)


def _align(value: int, alignment: int) -> int:
    return -(-value // alignment) * alignment


def _scalar_bytes(arg: ScalarArg) -> tuple[bytes, int]:
    value = np.asarray(arg.value)
    count = value.size
    slots = 4 if count == 3 else count
    raw = np.zeros(slots, dtype=value.dtype)
    raw[:count] = value.reshape(-1)
    size = raw.nbytes
    return raw.tobytes(), size


def local_offsets(kernel: CompiledKernel, launch: Launch) -> tuple[dict[str, int], int]:
    """LDS byte offset of every __local pointer argument (after the static LDS) and the group's total LDS."""
    offset = _align(kernel.lds_bytes, LOCAL_ALIGN_BYTES)
    offsets = {}
    for arg in launch.args:
        if isinstance(arg, LocalArg):
            offsets[arg.name] = offset
            offset = _align(offset + arg.bytes, LOCAL_ALIGN_BYTES)
    return offsets, max(offset, kernel.lds_bytes)


def build_kernarg(kernel: CompiledKernel, launch: Launch, addresses: dict[str, int],
                  lds_offsets: dict[str, int]) -> bytes:
    """The kernel-argument segment for this launch; `addresses` maps buffer/image argument names to addresses."""
    dims = 3
    global_size = list(launch.global_size) + [1] * (dims - len(launch.global_size))
    local_size = list(launch.local_size) + [1] * (dims - len(launch.local_size))
    groups = [g // l for g, l in zip(global_size, local_size)]
    segment = bytearray(np.array(groups + global_size + local_size, dtype="<u4").tobytes())
    meta = list(kernel.kernel_args)
    if meta and len(meta) != len(launch.args):
        names = ", ".join(m.get("name", "?") for m in meta)
        raise BadInput(f"kernel {kernel.name} takes {len(meta)} arguments ({names}) but the launch gives "
                       f"{len(launch.args)}")
    cursor = EXPLICIT_OFFSET_BYTES
    for index, arg in enumerate(launch.args):
        raw = _arg_bytes(kernel, index, arg, addresses, lds_offsets)
        if meta and "offset_bytes" in meta[index]:
            offset = int(meta[index]["offset_bytes"])
            expected = int(meta[index].get("size_bytes", len(raw)))
            if expected != len(raw):
                raise BadInput(f"kernel {kernel.name} argument {index} ({arg.name}): the kernel's type "
                               f"{meta[index].get('type', '?')} takes {expected} bytes, the launch gives {len(raw)}")
        else:
            offset = EXPLICIT_OFFSET_BYTES + _align(cursor - EXPLICIT_OFFSET_BYTES, min(len(raw), 16) or 1)
        segment.extend(bytes(max(0, offset + len(raw) - len(segment))))
        segment[offset:offset + len(raw)] = raw
        cursor = offset + len(raw)
    implicit = EXPLICIT_OFFSET_BYTES + _align(cursor - EXPLICIT_OFFSET_BYTES, 4)
    segment.extend(bytes(max(0, implicit - len(segment))))
    segment[implicit:] = np.array([len(launch.global_size), 0, 0, 0], dtype="<u4").tobytes()
    segment.extend(bytes(64))                     # slack: clang may load an s_load_dwordx4 past the end
    return bytes(segment)


def _arg_bytes(kernel, index, arg, addresses, lds_offsets) -> bytes:
    if isinstance(arg, (BufferArg, ImageArg, SamplerArg)):
        if arg.name not in addresses:
            raise BadInput(f"kernel {kernel.name} argument {index} ({arg.name}): {type(arg).__name__} arguments "
                           f"are not supported by the emulator yet")
        return int(addresses[arg.name]).to_bytes(8, "little")
    if isinstance(arg, ScalarArg):
        return _scalar_bytes(arg)[0]
    if isinstance(arg, LocalArg):
        return int(lds_offsets[arg.name]).to_bytes(4, "little")
    raise BadInput(f"kernel {kernel.name} argument {index}: unknown argument record {type(arg).__name__}")


def initial_registers(st, res: ProgramResources, kernarg_address: int, group_ids: np.ndarray,
                      waves_per_group: int, local_size: tuple[int, int, int], scratch_bytes: int = 0) -> None:
    """User and system SGPRs, work-item ids in v0..v2 and EXEC for every wave of the batch.
    group_ids: (W, 3) workgroup id of each wave."""
    from .state import EXEC_HI, EXEC_LO
    st.sgpr[0] = np.uint32(kernarg_address & 0xFFFFFFFF)
    st.sgpr[1] = np.uint32(kernarg_address >> 32)
    row = res.user_sgprs
    for dim in range(3):
        if res.tgid_enabled[dim]:
            st.sgpr[row] = group_ids[:, dim].astype(np.uint32)
            row += 1
    group_size = int(np.prod(local_size))
    wave_in_group = np.arange(st.waves) % waves_per_group
    if res.tg_size_enabled:
        st.sgpr[row] = np.uint32(waves_per_group) | (wave_in_group.astype(np.uint32) << np.uint32(6))
        row += 1
    if res.scratch_enabled:
        # scratch wave offset: this wave's slot (64 lanes x ScratchSize bytes) in the batch's scratch array
        st.sgpr[row] = (np.arange(st.waves) * 64 * scratch_bytes).astype(np.uint32)
        row += 1
    linear = wave_in_group[:, None] * 64 + np.arange(64)[None, :]
    lx, ly, lz = local_size
    ids = (linear % lx, (linear // lx) % ly, linear // (lx * ly))
    for dim in range(min(res.tidig_components, 3)):
        st.vgpr[dim] = ids[dim].astype(np.uint32)
    present = linear < group_size
    words = np.packbits(present, axis=1, bitorder="little").view("<u4")
    st.sgpr[EXEC_LO] = words[:, 0]
    st.sgpr[EXEC_HI] = words[:, 1]
    st.sgpr[124] = np.uint32(0xFFFFFFFF)     # M0: the LDS limit clang sets itself; -1 until it does
