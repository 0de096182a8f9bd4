"""LDS operations of an ALU clause (Evergreen's LDS is reached from the X slot; a *_RET operation queues its
result on OQAP, which a later operation reads in order): per work-group dwords, byte addresses from the lanes."""
from __future__ import annotations

import numpy as np

from .alu_ops import U32

_READS = {"LDS_READ_RET": (4, False), "LDS_UBYTE_READ_RET": (1, False), "LDS_BYTE_READ_RET": (1, True),
          "LDS_USHORT_READ_RET": (2, False), "LDS_SHORT_READ_RET": (2, True)}
_WRITES = {"LDS_WRITE": 4, "LDS_WRXCHG": 4, "LDS_BYTE_WRITE": 1, "LDS_SHORT_WRITE": 2}
_ATOMICS = {"LDS_ADD": np.add, "LDS_SUB": np.subtract, "LDS_AND": np.bitwise_and, "LDS_OR": np.bitwise_or,
            "LDS_XOR": np.bitwise_xor, "LDS_MAX_UINT": np.maximum, "LDS_MIN_UINT": np.minimum,
            "LDS_MAX_INT": np.maximum, "LDS_MIN_INT": np.minimum}


def _flat(st, ctx, cf, op, address: np.ndarray, lanes: np.ndarray, size: int) -> np.ndarray:
    """Byte index into st.lds viewed as bytes (one row per work-group of the block)."""
    addr = address[lanes].astype(np.int64)
    limit = st.lds.shape[1] * 4
    bad = (addr < 0) | (addr + size > limit) | (addr % size != 0)
    if bad.any():
        lane = int(lanes[np.argmax(bad)])
        raise ctx.fault(cf, f"{op.opcode} at LDS byte {int(addr[np.argmax(bad)])} outside the work-group's "
                            f"{limit} bytes (or misaligned)", lane)
    return st.group_of_lane[lanes].astype(np.int64) * limit + addr


def lds_op(st, ctx, cf, op, args: list[np.ndarray], mask: np.ndarray) -> None:
    lanes = np.nonzero(mask)[0]
    name = op.opcode
    raw = st.lds.reshape(-1).view(np.uint8)
    if name in _READS:
        size, signed = _READS[name]
        out = np.zeros(st.lanes, dtype=U32)
        flat = _flat(st, ctx, cf, op, args[0], lanes, size)
        values = raw.view(f"<{'i' if signed else 'u'}{size}")[flat // size].astype(np.int64)
        out[lanes] = values.astype(U32)
        st.oqap.append(out)
        return
    if name in _WRITES:
        size = _WRITES[name]
        flat = _flat(st, ctx, cf, op, args[0], lanes, size)
        raw.view(f"<u{size}")[flat // size] = args[1][lanes].astype(f"<u{size}")
        return
    base = name[:-4] if name.endswith("_RET") else name
    if base in _ATOMICS:
        flat = _flat(st, ctx, cf, op, args[0], lanes, 4) // 4
        words = st.lds.reshape(-1)
        view = words.view(np.int32) if base.endswith("_INT") else words
        data = args[1][lanes].view(np.int32) if base.endswith("_INT") else args[1][lanes]
        if name.endswith("_RET"):
            out = np.zeros(st.lanes, dtype=U32)
            for k, lane in enumerate(lanes):              # returning atomics: in lane order
                out[lane] = words[flat[k]]
                view[flat[k]] = _ATOMICS[base](view[flat[k]], data[k])
            st.oqap.append(out)
        else:
            _ATOMICS[base].at(view, flat, data)
        return
    raise ctx.unsupported(f"LDS operation {name} ({op.text})")
