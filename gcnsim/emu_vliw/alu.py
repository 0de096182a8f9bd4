"""One ALU clause on a block of lanes: VLIW5 bundles with every read of a bundle before its writes, PV/PS from the
previous bundle, literals, kcache constants, MOVA_INT relative addressing, predication (PRED_SET* into the
predicate or the active mask, Pred_sel_zero/one), LDS operations through the OQAP queue and GROUP_BARRIER (a no-op
here: the lanes of a block run in lock-step, so every wave of a group has arrived)."""
from __future__ import annotations

import numpy as np

from .alu_ops import OPS, PRED_OPS, U32, evaluate
from .lds import lds_op
from .program import AluOp, Bundle, Operand

SIGN = U32(0x80000000)


def run_alu_clause(st, ctx, cf, bundles: tuple[Bundle, ...]) -> None:
    for bundle in bundles:
        if bundle.barrier:
            continue
        _run_bundle(st, ctx, cf, bundle)


def _read(st, ctx, cf, bundle: Bundle, src: Operand) -> np.ndarray:
    n = st.lanes
    kind = src.kind
    if kind == "gpr":
        value = st.gpr[src.index, src.channel].copy()     # a write later in the bundle must not change it
    elif kind == "pv":
        value = st.pv[src.channel]
    elif kind == "ps":
        value = st.pv[4]
    elif kind == "const":
        value = np.full(n, src.index, dtype=U32)
    elif kind == "literal":
        if src.index >= len(bundle.literals):
            raise ctx.unsupported(f"bundle reads literal {src.index} of {len(bundle.literals)}")
        literal = bundle.literals[src.index]
        value = np.full(n, ctx.symbol(literal) if isinstance(literal, str) else literal, dtype=U32)
    elif kind == "kcache":
        buffer, first = cf.kcache[src.channel]
        value = np.full(n, ctx.constant(buffer, first * 4 + src.index), dtype=U32)
    elif kind == "rel":
        regs = src.index + st.ar
        if regs.min() < 0 or regs.max() >= st.gpr.shape[0]:
            raise ctx.fault(cf, f"relative register T{src.index} + AR.x out of range", int(np.argmax(regs)))
        value = st.gpr[regs, src.channel, np.arange(n)]
    elif kind == "oqap":
        if not st.oqap:
            raise ctx.unsupported("OQAP read with no LDS result queued")
        value = st.oqap.pop(0)
    else:
        raise ctx.unsupported(f"operand kind {kind}")
    if src.abs:
        value = value & ~SIGN
    if src.neg:
        value = value ^ SIGN
    return value


def _mask_of(st, op: AluOp) -> np.ndarray:
    if op.pred_sel == 1:
        return st.active & ~st.pred
    if op.pred_sel == 2:
        return st.active & st.pred
    return st.active


def _run_bundle(st, ctx, cf, bundle: Bundle) -> None:
    results = []
    for op in bundle.ops:
        args = [_read(st, ctx, cf, bundle, s) for s in op.sources]
        mask = _mask_of(st, op)
        if op.opcode.startswith("LDS_"):
            lds_op(st, ctx, cf, op, args, mask)
            results.append((op, None, mask))
        elif op.opcode in PRED_OPS:
            with np.errstate(all="ignore"):
                cond = PRED_OPS[op.opcode](*args)
            results.append((op, cond, mask))
        elif op.opcode == "MOVA_INT":
            results.append((op, args[0].view(np.int32).astype(np.int64), mask))
        elif op.opcode in OPS:
            results.append((op, evaluate(op.opcode, args), mask))
        else:
            raise ctx.unsupported(f"ALU opcode {op.opcode} ({op.text})")
    pv = st.pv.copy()
    for op, value, mask in results:
        if value is None:
            continue
        if op.opcode in PRED_OPS:
            st.pred = np.where(mask, value, st.pred)
            if op.pred_dest == "ExecMask":
                st.active = st.active & value
            pv[op.slot] = np.where(value, U32(0x3F800000), U32(0))
        elif op.writes_ar:
            st.ar = np.where(mask, value, st.ar)
        else:
            pv[op.slot] = value
            if op.dest is not None:
                _write(st, ctx, cf, op.dest, value, mask)
    st.pv = pv


def _write(st, ctx, cf, dest: Operand, value: np.ndarray, mask: np.ndarray) -> None:
    if dest.kind == "gpr":
        row = st.gpr[dest.index, dest.channel]
        st.gpr[dest.index, dest.channel] = np.where(mask, value, row)
        return
    if dest.kind == "rel":
        regs = dest.index + st.ar
        lanes = np.nonzero(mask)[0]
        if lanes.size and (regs[lanes].min() < 0 or regs[lanes].max() >= st.gpr.shape[0]):
            raise ctx.fault(cf, f"relative register T{dest.index} + AR.x out of range", int(lanes[0]))
        st.gpr[regs[lanes], dest.channel, lanes] = value[lanes]
        return
    raise ctx.unsupported(f"destination kind {dest.kind}")
