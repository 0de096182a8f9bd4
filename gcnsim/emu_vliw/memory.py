"""Fetch clauses (VTX_READ from the flat pool, TEX_SAMPLE from the images) and the CF memory exports
(MEM_RAT_CACHELESS STORE_RAW, MEM_RAT MSKOR / atomics / STORE_TYPED) of the r600 ABI (gcnsim.emu_vliw.abi)."""
from __future__ import annotations

import numpy as np

from gcnsim.emu.ops_mimg import sample

from .alu_ops import U32
from .program import CHANNELS, CfOp, FetchOp

# VTX buffer ids of LLVM's r600 loads (EvergreenInstructions.td vtx_id1/2/3): global, constant, parameter memory
GLOBAL_BUFFER, CONSTANT_BUFFER, PARAMETER_BUFFER = 1, 2, 3
_VTX_BYTES = {"VTX_READ_8": 1, "VTX_READ_16": 2, "VTX_READ_32": 4, "VTX_READ_64": 8, "VTX_READ_128": 16}


def run_fetch_clause(st, ctx, cf: CfOp, fetches: tuple[FetchOp, ...]) -> None:
    lanes = np.nonzero(st.active)[0]
    for op in fetches:
        if op.opcode in _VTX_BYTES:
            _vtx(st, ctx, cf, op, lanes)
        elif op.opcode == "TEX_SAMPLE":
            _tex(st, ctx, cf, op, lanes)
        else:
            raise ctx.unsupported(f"fetch {op.opcode}")


def _vtx(st, ctx, cf, op: FetchOp, lanes: np.ndarray) -> None:
    size = _VTX_BYTES[op.opcode]
    address = st.gpr[op.src, CHANNELS.index(op.src_swizzle)][lanes].astype(np.int64) + op.offset_bytes
    if op.buffer_id == PARAMETER_BUFFER:          # LLVM reads sub-dword kernel arguments as bytes of the inputs
        pool = ctx.dispatch.cb0.view(np.uint8)
        if address.size and (address.min() < 0 or address.max() + size > pool.size):
            raise ctx.fault(cf, f"{op.text}: parameter byte {int(address.max())} past the arguments", int(lanes[0]))
    elif op.buffer_id in (GLOBAL_BUFFER, CONSTANT_BUFFER):
        ctx.check_pool(cf, op.text, address, size, lanes)
        pool = ctx.dispatch.pool
    else:
        raise ctx.unsupported(f"VTX buffer {op.buffer_id} ({op.text})")
    if size < 4:
        values = np.zeros(lanes.size, dtype=np.int64)
        for k in range(size):
            values |= pool[address + k].astype(np.int64) << (8 * k)
        st.gpr[op.dest, CHANNELS.index(op.dest_swizzle[0]), lanes] = values.astype(U32)
        return
    for k, channel in enumerate(op.dest_swizzle):
        word = np.zeros(lanes.size, dtype=np.int64)
        for b in range(4):
            word |= pool[address + 4 * k + b].astype(np.int64) << (8 * b)
        st.gpr[op.dest, CHANNELS.index(channel), lanes] = word.astype(U32)


class _Env:
    """What gcnsim.emu.ops_mimg.sample reads: one image's bytes as the memory, at base 0."""

    def __init__(self, data: np.ndarray):
        self.mem = type("Mem", (), {"data": data})()
        self.mem_base = 0


def _tex(st, ctx, cf, op: FetchOp, lanes: np.ndarray) -> None:
    image = ctx.texture(cf, op)
    sampler = ctx.sampler(cf, op)
    coords = []
    for channel in op.src_swizzle[:3]:
        if channel in CHANNELS:
            coords.append(st.gpr[op.src, CHANNELS.index(channel)][lanes].view(np.float32))
        else:
            coords.append(np.full(lanes.size, np.float32(1.0 if channel == "1" else 0.0)))
    texels = sample(_Env(image.raw), image.resource, sampler, coords)
    for k, channel in enumerate(op.dest_swizzle):
        if channel == "_":
            continue
        value = texels[:, k] if channel in CHANNELS else np.full(lanes.size, np.float32(channel == "1"))
        st.gpr[op.dest, k, lanes] = np.ascontiguousarray(value, dtype=np.float32).view(U32)
    ctx.record_fetch(lanes.size)


def run_rat(st, ctx, cf: CfOp) -> None:
    lanes = np.nonzero(st.active)[0]
    if not lanes.size:
        return
    data = [st.gpr[cf.data_gpr, CHANNELS.index(c)][lanes] for c in cf.data_mask]
    if cf.rat_op == "STORE_TYPED":
        index = [st.gpr[cf.index_gpr, k][lanes].view(np.int32) for k in range(3)]
        ctx.image_store(cf, cf.rat_id, index, np.stack([st.gpr[cf.data_gpr, k][lanes] for k in range(4)], 1))
        return
    dword = st.gpr[cf.index_gpr, cf.index_channel][lanes].astype(np.int64)
    words = ctx.dispatch.pool.view(np.uint32)
    if cf.rat_op == "STORE_RAW":
        ctx.check_pool(cf, cf.text, dword * 4, 4 * len(data), lanes)
        for k, value in enumerate(data):
            words[dword + k] = value
    elif cf.rat_op == "MSKOR":
        ctx.check_pool(cf, cf.text, dword * 4, 4, lanes)
        value, mask = data[0], data[-1]
        np.bitwise_and.at(words, dword, ~mask)
        np.bitwise_or.at(words, dword, value & mask)
    elif cf.rat_op.startswith("ATOMIC_"):
        # LLVM 16 gives RAT atomics the byte address (its STORE_RAW index is shifted to dwords; no atomic's is)
        ctx.check_pool(cf, cf.text, dword, 4, lanes)
        _atomic(cf, ctx, words, dword >> 2, data, lanes)
    else:
        raise ctx.unsupported(f"RAT operation {cf.rat_op} ({cf.text})")
    ctx.record_store(lanes.size)


_ATOMIC_UFUNCS = {"ATOMIC_ADD": (np.add, False), "ATOMIC_SUB": (np.subtract, False),
                  "ATOMIC_AND": (np.bitwise_and, False), "ATOMIC_OR": (np.bitwise_or, False),
                  "ATOMIC_XOR": (np.bitwise_xor, False), "ATOMIC_MAX_UINT": (np.maximum, False),
                  "ATOMIC_MIN_UINT": (np.minimum, False), "ATOMIC_MAX_INT": (np.maximum, True),
                  "ATOMIC_MIN_INT": (np.minimum, True)}


def _atomic(cf, ctx, words, dword, data, lanes) -> None:
    op = cf.rat_op
    if op in _ATOMIC_UFUNCS:
        ufunc, signed = _ATOMIC_UFUNCS[op]
        view = words.view(np.int32) if signed else words
        ufunc.at(view, dword, data[0].view(np.int32) if signed else data[0])
    elif op == "ATOMIC_XCHG_INT":
        words[dword] = data[0]
    elif op in ("ATOMIC_INC_UINT", "ATOMIC_DEC_UINT"):
        for k in range(lanes.size):                       # old >= limit wraps (INC) / old == 0 or > limit (DEC)
            old, limit = words[dword[k]], data[0][k]
            if op == "ATOMIC_INC_UINT":
                words[dword[k]] = U32(0) if old >= limit else old + U32(1)
            else:
                words[dword[k]] = limit if (old == 0 or old > limit) else old - U32(1)
    elif op == "ATOMIC_CMPXCHG_INT":
        for k in range(lanes.size):
            if words[dword[k]] == data[-1][k]:
                words[dword[k]] = data[0][k]
    else:
        raise ctx.unsupported(f"RAT atomic {op}")
