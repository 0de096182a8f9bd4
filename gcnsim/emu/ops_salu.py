"""SALU and program-control semantics builders (SOP1/SOP2/SOPK/SOPC/SOPP). Scalar values are (W,) rows: one
per wave of the batch, written only for the waves executing the instruction."""
from __future__ import annotations

import numpy as np

from .compiled import Compiled
from .state import EXEC_LO, VCC_LO, WaveState

U32, U64, I32, I64 = np.uint32, np.uint64, np.int32, np.int64
M32 = 0xFFFFFFFF
M64 = 0xFFFFFFFFFFFFFFFF


def _rows(x, st: WaveState, dtype) -> np.ndarray:
    return np.broadcast_to(np.asarray(x, dtype=dtype), (st.waves,))


def _s(st: WaveState, ci: Compiled, i: int, wide: bool) -> np.ndarray:
    src = ci.srcs[i]
    return _rows(src.s64(st) if wide else src.s(st), st, U64 if wide else U32)


def _write(st: WaveState, ci: Compiled, value, wide: bool) -> None:
    if wide:
        st.write_s64(ci.dsts[0].index, value)
    else:
        st.write_s(ci.dsts[0].index, np.asarray(value).astype(U32, copy=False))


def sop(fn, nsrc: int, wide: bool = False, scc=None, signed: bool = False, dst_wide: bool | None = None):
    """dst = fn(src...); `scc(result, *srcs)` gives SCC ("nz": result != 0) or None to leave SCC alone."""
    out_wide = wide if dst_wide is None else dst_wide

    def run(st: WaveState, ci: Compiled):
        args = [_s(st, ci, i, wide) for i in range(nsrc)]
        if signed:
            args = [a.view(I64 if wide else I32).astype(I64) for a in args]
        result = fn(*args)
        if scc == "nz":
            st.write_scc(np.asarray(result) != 0)
        elif scc is not None:
            st.write_scc(scc(result, *args))
        mask = M64 if out_wide else M32
        result = np.asarray(result)
        if result.dtype.kind in "iu" and result.dtype != (U64 if out_wide else U32):
            result = (result.astype(I64) & mask if not out_wide else result.astype(I64).view(U64))
        _write(st, ci, np.asarray(result).astype(U64 if out_wide else U32), out_wide)
    return run


def sop_carry(kind: str):
    """s_add_u32 / s_addc_u32 / s_sub_u32 / s_subb_u32 / s_add_i32 / s_sub_i32: SCC = carry, borrow or overflow."""
    def run(st: WaveState, ci: Compiled):
        a = _s(st, ci, 0, False).astype(I64)
        b = _s(st, ci, 1, False).astype(I64)
        cin = st.scc.astype(I64) if kind in ("addc", "subb") else 0
        if kind in ("add_u", "addc"):
            r = a + b + cin
            scc = r > M32
        elif kind in ("sub_u", "subb"):
            r = a - b - cin
            scc = r < 0
        else:
            sa, sb = a.astype(U32).view(I32).astype(I64), b.astype(U32).view(I32).astype(I64)
            r = sa + sb if kind == "add_i" else sa - sb
            scc = (r > 0x7FFFFFFF) | (r < -0x80000000)
        st.write_scc(scc)
        st.write_s(ci.dsts[0].index, (r & M32).astype(U32))
    return run


def saveexec(fn):
    """s_and_saveexec_b64 & co.: dst = EXEC; EXEC = fn(src, EXEC); SCC = EXEC != 0."""
    def run(st: WaveState, ci: Compiled):
        old = st.read_s64(EXEC_LO).copy()
        new = np.asarray(fn(_s(st, ci, 0, True), old), dtype=U64)
        st.write_s64(ci.dsts[0].index, old)
        st.write_s64(EXEC_LO, new)
        st.write_scc(new != 0)
    return run


def movk(st: WaveState, ci: Compiled):
    st.write_s(ci.dsts[0].index, _simm16(ci, 0).astype(I64).astype(U32))


def _simm16(ci: Compiled, i: int):
    raw = int(ci.srcs[i].b32) & 0xFFFF
    return np.asarray(raw - 0x10000 if raw & 0x8000 else raw, dtype=I64)


def sopk(fn, scc=None, signed: bool = True):
    """SOPK: dst = fn(dst, simm16) (s_addk_i32, s_mulk_i32 ...)."""
    def run(st: WaveState, ci: Compiled):
        k = _simm16(ci, len(ci.srcs) - 1)
        if not signed:
            k = k & 0xFFFF
        reg = ci.dsts[0]
        d = st.sgpr[reg.index].view(I32).astype(I64) if signed else st.sgpr[reg.index].astype(I64)
        r = fn(d, k)
        if scc is not None:
            st.write_scc(scc(d, k, r))
        st.write_s(reg.index, (r & M32).astype(U32))
    return run


def cmpk_run(fn, signed: bool):
    def run(st: WaveState, ci: Compiled):
        k = _simm16(ci, 1)
        if not signed:
            k = k & 0xFFFF
        a = st.sgpr[ci.srcs[0].index]
        a = a.view(I32).astype(I64) if signed else a.astype(I64)
        st.write_scc(fn(a, k))
    return run


def sopc(fn, signed: bool = False, wide: bool = False):
    def run(st: WaveState, ci: Compiled):
        a, b = _s(st, ci, 0, wide), _s(st, ci, 1, wide)
        if signed:
            a, b = a.view(I32).astype(I64), b.view(I32).astype(I64)
        st.write_scc(fn(a, b))
    return run


def bitcmp(value: int, wide: bool = False):
    def run(st: WaveState, ci: Compiled):
        a = _s(st, ci, 0, wide).astype(U64)
        b = _s(st, ci, 1, False).astype(U64) & U64(63 if wide else 31)
        st.write_scc(((a >> b) & U64(1)) == value)
    return run


def cselect(wide: bool):
    def run(st: WaveState, ci: Compiled):
        a, b = _s(st, ci, 0, wide), _s(st, ci, 1, wide)
        _write(st, ci, np.where(st.scc != 0, a, b), wide)
    return run


def cmov(wide: bool):
    def run(st: WaveState, ci: Compiled):
        cur = st.read_s64(ci.dsts[0].index) if wide else st.sgpr[ci.dsts[0].index]
        _write(st, ci, np.where(st.scc != 0, _s(st, ci, 0, wide), cur), wide)
    return run


def bfe(signed: bool, wide: bool):
    def run(st: WaveState, ci: Compiled):
        a = _s(st, ci, 0, wide).astype(U64)
        ctl = _s(st, ci, 1, False).astype(U64)
        off = ctl & U64(63 if wide else 31)
        width = (ctl >> U64(16)) & U64(0x7F)
        bits = 64 if wide else 32
        width = np.minimum(width, U64(bits))
        mask = np.where(width >= 64, U64(M64), (U64(1) << np.minimum(width, U64(63))) - U64(1))
        v = (a >> off) & mask
        if signed:
            sign = (width > 0) & (((v >> np.maximum(width, U64(1)) - U64(1)) & U64(1)) == 1)
            v = np.where(sign & (width < 64), v | ~mask, v)
        if not wide:
            v = v & U64(M32)
        st.write_scc(v != 0)
        _write(st, ci, v.astype(U64 if wide else U32), wide)
    return run


def ff1(wide: bool):
    def run(st: WaveState, ci: Compiled):
        a = _s(st, ci, 0, wide).astype(U64)
        low = a & (~a + U64(1))
        idx = np.where(a == 0, -1, np.log2(np.maximum(low, U64(1)).astype(np.float64)).astype(I64))
        st.write_s(ci.dsts[0].index, idx.astype(I64).astype(U32))
    return run


def flbit(wide: bool, signed: bool = False):
    bits = 64 if wide else 32

    def run(st: WaveState, ci: Compiled):
        a = _s(st, ci, 0, wide).astype(U64)
        if signed:
            top = (a >> U64(bits - 1)) & U64(1)
            a = np.where(top == 1, ~a & U64(M64 if wide else M32), a)
        hi = np.floor(np.log2(np.maximum(a, U64(1)).astype(np.float64))).astype(I64)
        hi = np.where(a >> U64(bits - 1) == 1, bits - 1, hi)   # log2 rounding near 2^64
        r = np.where(a == 0, -1, bits - 1 - hi)
        st.write_s(ci.dsts[0].index, r.astype(I64).astype(U32))
    return run


def getpc(st: WaveState, ci: Compiled):
    st.write_s64(ci.dsts[0].index, np.full(st.waves, ci.extra["next_address"], dtype=U64))


def setpc(st: WaveState, ci: Compiled):
    address = int(np.asarray(_s(st, ci, 0, True))[st.active][0])
    st.next_pc[st.active] = ci.env.pc_of_address(address, ci)


def branch(cond):
    """SOPP branches: next PC per wave. cond(st) -> (W,) bool, None for s_branch."""
    def run(st: WaveState, ci: Compiled):
        take = st.active if cond is None else (cond(st) & st.active)
        st.next_pc[take] = ci.target
    return run


def _vcc_zero(st: WaveState):
    return (st.sgpr[VCC_LO] == 0) & (st.sgpr[VCC_LO + 1] == 0)


def _exec_zero(st: WaveState):
    return (st.sgpr[EXEC_LO] == 0) & (st.sgpr[EXEC_LO + 1] == 0)


BRANCH_CONDITIONS = {
    "s_branch": None,
    "s_cbranch_scc0": lambda st: st.scc == 0,
    "s_cbranch_scc1": lambda st: st.scc != 0,
    "s_cbranch_vccz": _vcc_zero,
    "s_cbranch_vccnz": lambda st: ~_vcc_zero(st),
    "s_cbranch_execz": _exec_zero,
    "s_cbranch_execnz": lambda st: ~_exec_zero(st),
}


def nop(st: WaveState, ci: Compiled):
    """No architectural effect (s_waitcnt, s_nop, cache hints): recorded in the trace only."""


def endpgm(st: WaveState, ci: Compiled):
    st.done |= st.active


def barrier(st: WaveState, ci: Compiled):
    """Released by the executor once every live wave of the group waits at a barrier."""


def setreg(st: WaveState, ci: Compiled):
    """s_setreg_b32 / s_setreg_imm32_b32 of the MODE register: the f32 denormal bits switch flushing."""
    ci.env.set_mode(st, ci)


def getreg(st: WaveState, ci: Compiled):
    st.write_s(ci.dsts[0].index, np.full(st.waves, ci.env.get_mode(ci), dtype=U32))
