"""Evergreen ALU operation semantics, one numpy function per mnemonic over all lanes: uint32 bit patterns in,
uint32 out (floats are IEEE single bit patterns). Sources: AMD "Evergreen Family Instruction Set Architecture"
(ALU instructions, chapter 9) and LLVM's R600/Evergreen instruction patterns (what each mnemonic is selected for).

Conventions worth knowing: SETxx (float compares, DX9) write 1.0/0.0; SETxx_DX10 and SETxx_INT/_UINT write
0xFFFFFFFF/0; CNDxx select on a float compare with 0.0, CNDxx_INT on an integer one; SIN/COS take their argument
in periods (LLVM scales by 1/(2 pi) first); shifts use the low 5 bits of the amount; MULADD_IEEE rounds twice
(multiply, then add), FMA once. Denormals are kept (the hardware flushes some: a documented tolerance)."""
from __future__ import annotations

import numpy as np

U32, I32, F32, U64, I64 = np.uint32, np.int32, np.float32, np.uint64, np.int64
TRUE = U32(0xFFFFFFFF)


def f(x):
    return x.view(F32)


def i(x):
    return x.view(I32)


def u(x):
    return np.asarray(x, dtype=U32)


def fb(x):
    return np.asarray(x, dtype=F32).view(U32)


def _mask(c):
    return np.where(c, TRUE, U32(0))


def _one(c):
    return fb(np.where(c, F32(1.0), F32(0.0)))


def _shift(b):
    return (b & U32(31)).astype(U32)


def _mulhi_u(a, b):
    return ((a.astype(U64) * b.astype(U64)) >> U64(32)).astype(U32)


def _mulhi_i(a, b):
    return ((i(a).astype(I64) * i(b).astype(I64)) >> I64(32)).astype(I64).astype(U32)


def _recip_uint(a):
    d = a.astype(U64)
    q = np.where(d == 0, U64(0xFFFFFFFF), (U64(1) << U64(32)) // np.maximum(d, U64(1)))
    return np.minimum(q, U64(0xFFFFFFFF)).astype(U32)


def _bfe_u(a, off, width):
    o, w = _shift(off).astype(U64), _shift(width).astype(U64)
    out = (a.astype(U64) >> o) & ((U64(1) << w) - U64(1))
    return np.where(w == 0, U32(0), out.astype(U32))


def _bfe_i(a, off, width):
    w = _shift(width).astype(I64)
    raw = _bfe_u(a, off, width).astype(I64)
    sign = np.where(w > 0, (raw >> np.maximum(w - 1, 0)) & 1, 0)
    return np.where(w == 0, U32(0), (raw - (sign << w)).astype(U32))


def _bit_align(a, b, c):
    wide = (a.astype(U64) << U64(32)) | b.astype(U64)
    return (wide >> _shift(c).astype(U64)).astype(U32)


def _ffbh(a):
    out = np.full(a.shape, TRUE, dtype=U32)
    nz = a != 0
    out[nz] = (31 - np.floor(np.log2(a[nz].astype(np.float64))).astype(I64)).astype(U32)
    return out


def _ffbl(a):
    out = np.full(a.shape, TRUE, dtype=U32)
    nz = a != 0
    low = a[nz] & (~a[nz] + U32(1))
    out[nz] = np.floor(np.log2(low.astype(np.float64))).astype(U32)
    return out


def _bcnt(a):
    x = a.astype(U64)
    count = np.zeros(a.shape, dtype=U32)
    for bit in range(32):
        count += ((x >> U64(bit)) & U64(1)).astype(U32)
    return count


def _f2i(a):
    x = np.nan_to_num(f(a).astype(np.float64), nan=0.0)
    return np.clip(np.trunc(x), -2 ** 31, 2 ** 31 - 1).astype(I64).astype(U32)


def _f2u(a):
    x = np.nan_to_num(f(a).astype(np.float64), nan=0.0)
    return np.clip(np.trunc(x), 0, 2 ** 32 - 1).astype(U64).astype(U32)


def _fma(a, b, c):
    exact = f(a).astype(np.float64) * f(b).astype(np.float64) + f(c).astype(np.float64)
    return fb(exact.astype(F32))


def _dx9_mul(a, b):
    out = f(a) * f(b)
    return fb(np.where((f(a) == 0) | (f(b) == 0), F32(0.0), out))


def _max_dx9(a, b):
    return fb(np.where(f(a) >= f(b), f(a), f(b)))


def _min_dx9(a, b):
    return fb(np.where(f(a) < f(b), f(a), f(b)))


def _half(a):
    return f(a).astype(np.float16).view(np.uint16).astype(U32)


def _from_half(a):
    return fb((a & U32(0xFFFF)).astype(np.uint16).view(np.float16).astype(F32))


OPS = {
    # float arithmetic
    "ADD": lambda a, b: fb(f(a) + f(b)),
    "MUL": _dx9_mul,
    "MUL_IEEE": lambda a, b: fb(f(a) * f(b)),
    "MULADD": lambda a, b, c: fb(f(_dx9_mul(a, b)) + f(c)),
    "MULADD_IEEE": lambda a, b, c: fb((f(a) * f(b)) + f(c)),
    "FMA": _fma,
    "MAX": _max_dx9,
    "MIN": _min_dx9,
    "MAX_DX10": lambda a, b: fb(np.fmax(f(a), f(b))),
    "MIN_DX10": lambda a, b: fb(np.fmin(f(a), f(b))),
    "FLOOR": lambda a: fb(np.floor(f(a))),
    "CEIL": lambda a: fb(np.ceil(f(a))),
    "TRUNC": lambda a: fb(np.trunc(f(a))),
    "RNDNE": lambda a: fb(np.rint(f(a))),
    "FRACT": lambda a: fb(f(a) - np.floor(f(a))),
    "RECIP_IEEE": lambda a: fb(F32(1.0) / f(a)),
    "RECIP_CLAMPED": lambda a: fb(np.clip(F32(1.0) / f(a), -np.finfo(F32).max, np.finfo(F32).max)),
    "RECIPSQRT_IEEE": lambda a: fb(F32(1.0) / np.sqrt(f(a))),
    "RECIPSQRT_CLAMPED": lambda a: fb(np.clip(F32(1.0) / np.sqrt(f(a)), -np.finfo(F32).max, np.finfo(F32).max)),
    "SQRT_IEEE": lambda a: fb(np.sqrt(f(a))),
    "EXP_IEEE": lambda a: fb(np.exp2(f(a))),
    "LOG_IEEE": lambda a: fb(np.log2(f(a))),
    "SIN": lambda a: fb(np.sin(f(a).astype(np.float64) * 2 * np.pi).astype(F32)),
    "COS": lambda a: fb(np.cos(f(a).astype(np.float64) * 2 * np.pi).astype(F32)),
    "MOV": lambda a: a,
    # float compares and selects
    "SETE": lambda a, b: _one(f(a) == f(b)),
    "SETNE": lambda a, b: _one(f(a) != f(b)),
    "SETGT": lambda a, b: _one(f(a) > f(b)),
    "SETGE": lambda a, b: _one(f(a) >= f(b)),
    "SETE_DX10": lambda a, b: _mask(f(a) == f(b)),
    "SETNE_DX10": lambda a, b: _mask(f(a) != f(b)),
    "SETGT_DX10": lambda a, b: _mask(f(a) > f(b)),
    "SETGE_DX10": lambda a, b: _mask(f(a) >= f(b)),
    "CNDE": lambda a, b, c: np.where(f(a) == 0, b, c),
    "CNDGT": lambda a, b, c: np.where(f(a) > 0, b, c),
    "CNDGE": lambda a, b, c: np.where(f(a) >= 0, b, c),
    # conversions
    "FLT_TO_INT": _f2i,
    "FLT_TO_UINT": _f2u,
    "INT_TO_FLT": lambda a: fb(i(a).astype(F32)),
    "UINT_TO_FLT": lambda a: fb(a.astype(F32)),
    "FLT32_TO_FLT16": _half,
    "FLT16_TO_FLT32": _from_half,
    # integer arithmetic and logic
    "ADD_INT": lambda a, b: a + b,
    "SUB_INT": lambda a, b: a - b,
    "MULLO_INT": lambda a, b: a * b,
    "MULLO_UINT": lambda a, b: a * b,
    "MULHI_INT": _mulhi_i,
    "MULHI": _mulhi_u,
    "MULHI_UINT": _mulhi_u,
    "MUL_UINT24": lambda a, b: (a & U32(0xFFFFFF)) * (b & U32(0xFFFFFF)),
    "MULADD_UINT24": lambda a, b, c: (a & U32(0xFFFFFF)) * (b & U32(0xFFFFFF)) + c,
    "RECIP_UINT": _recip_uint,
    "AND_INT": lambda a, b: a & b,
    "OR_INT": lambda a, b: a | b,
    "XOR_INT": lambda a, b: a ^ b,
    "NOT_INT": lambda a: ~a,
    "LSHL": lambda a, b: a << _shift(b),
    "LSHR": lambda a, b: a >> _shift(b),
    "ASHR": lambda a, b: (i(a) >> _shift(b).astype(I32)).view(U32),
    "MAX_INT": lambda a, b: np.maximum(i(a), i(b)).view(U32),
    "MIN_INT": lambda a, b: np.minimum(i(a), i(b)).view(U32),
    "MAX_UINT": np.maximum,
    "MIN_UINT": np.minimum,
    "SETE_INT": lambda a, b: _mask(a == b),
    "SETNE_INT": lambda a, b: _mask(a != b),
    "SETGT_INT": lambda a, b: _mask(i(a) > i(b)),
    "SETGE_INT": lambda a, b: _mask(i(a) >= i(b)),
    "SETGT_UINT": lambda a, b: _mask(a > b),
    "SETGE_UINT": lambda a, b: _mask(a >= b),
    "CNDE_INT": lambda a, b, c: np.where(a == 0, b, c),
    "CNDGT_INT": lambda a, b, c: np.where(i(a) > 0, b, c),
    "CNDGE_INT": lambda a, b, c: np.where(i(a) >= 0, b, c),
    "BFE_UINT": _bfe_u,
    "BFE_INT": _bfe_i,
    "BFI_INT": lambda m, a, b: (m & a) | (~m & b),
    "BFM_INT": lambda w, o: (((U64(1) << _shift(w).astype(U64)) - U64(1)) << _shift(o).astype(U64)).astype(U32),
    "BIT_ALIGN_INT": _bit_align,
    "BCNT_INT": _bcnt,
    "FFBH_UINT": _ffbh,
    "FFBL_INT": _ffbl,
    "ADDC_UINT": lambda a, b: ((a.astype(U64) + b.astype(U64)) >> U64(32)).astype(U32),
    "SUBB_UINT": lambda a, b: (a < b).astype(U32),
}

# predicate-setting compares: the condition each one tests
PRED_OPS = {
    "PRED_SETE": lambda a, b: f(a) == f(b),
    "PRED_SETNE": lambda a, b: f(a) != f(b),
    "PRED_SETGT": lambda a, b: f(a) > f(b),
    "PRED_SETGE": lambda a, b: f(a) >= f(b),
    "PRED_SETE_INT": lambda a, b: a == b,
    "PRED_SETNE_INT": lambda a, b: a != b,
    "PRED_SETGT_INT": lambda a, b: i(a) > i(b),
    "PRED_SETGE_INT": lambda a, b: i(a) >= i(b),
}


def evaluate(opcode: str, args: list[np.ndarray]) -> np.ndarray:
    with np.errstate(all="ignore"):
        return np.asarray(OPS[opcode](*args), dtype=U32)
