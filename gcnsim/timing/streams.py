"""Per-wave instruction streams as flat arrays, built once per trace: the executed pcs and EXEC counts of every
wave back to back, and one record per memory access (a row of the trace's access columns, emu/trace_columns.py)
with what the core needs — the distinct cache lines it touches (coalesced by a compiled pass over the rows), its
bytes per lane, the memory pool of its buffer, its vector-memory busy cycles and its LDS bank cycles.
Spec-independent parts are cached per trace (a sensitivity sweep re-times the same traces under many specs); the
spec-dependent costs are cheap numpy over the records."""
from __future__ import annotations

import weakref
from collections import namedtuple

import numpy as np

from ..emu.trace import DispatchTrace
from ..emu.trace_columns import access_columns
from .jit import njit
from .lds import bank_cycles_of_rows, insert_distinct
from .texture_rates import cycles_many, record_kind

Streams = namedtuple("Streams", "pcs execs w_start rec_start rec_pos m_l0 m_nl m_bpl m_pool m_busy m_lds lines")
_RAW: dict[int, dict] = {}                 # id(trace) -> its spec-independent arrays (dropped with the trace)


def _raw(trace: DispatchTrace) -> dict:
    key = id(trace)
    found = _RAW.get(key)
    if found is not None:
        return found
    waves = trace.waves
    w_start = np.zeros(len(waves) + 1, np.int64)
    w_start[1:] = np.cumsum([w.pcs.size for w in waves])
    columns = access_columns(trace)
    raw = {
        "pcs": np.concatenate([w.pcs for w in waves]).astype(np.int32) if waves else np.zeros(0, np.int32),
        "execs": np.concatenate([w.exec_counts for w in waves]).astype(np.int64) if waves else np.zeros(0, np.int64),
        "w_start": w_start, "rec_start": columns.wave_start, "rec_pos": columns.position, "columns": columns,
        "bpl": columns.bytes_per_lane, "buffer": columns.buffer.astype(np.int64),
        "buffer_names": columns.buffer_names, "lines": {}, "lds": {},
    }
    _RAW[key] = raw
    weakref.finalize(trace, _RAW.pop, key, None)
    return raw


@njit
def _coalesce(lane_start, addresses, span, shift, scratch, counts, out):
    """Per row r, the ascending distinct lines (byte >> shift) of the first and the last byte of its lanes
    (addresses[lane_start[r]:lane_start[r + 1]], each span[r] bytes further): their count into counts[r] and, when
    out is not empty, the lines into out, rows back to back."""
    total = 0
    for r in range(lane_start.size - 1):
        n = 0
        for i in range(lane_start[r], lane_start[r + 1]):
            n = insert_distinct(scratch, n, np.int64(addresses[i] >> shift))
            n = insert_distinct(scratch, n, np.int64((addresses[i] + span[r]) >> shift))
        if out.size:
            for j in range(n):
                out[total + j] = scratch[j]
        counts[r] = n
        total += n
    return total


def coalesce_columns(columns, line_bytes: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(first line index, line count) per access row and the flat ascending distinct lines each row's active lanes
    touch (first and last byte of every lane), rows back to back."""
    shift = np.uint64(line_bytes.bit_length() - 1)
    rows = columns.rows
    span = (np.maximum(1, columns.bytes_per_lane) - 1).astype(np.uint64)
    widest = int(np.diff(columns.lane_start).max()) if rows else 0
    scratch = np.zeros(2 * widest + 1, np.int64)
    counts = np.zeros(rows, np.int64)
    lane_start = columns.lane_start.astype(np.int64, copy=False)
    total = _coalesce(lane_start, columns.addresses, span, shift, scratch, counts, np.zeros(0, np.int64))
    flat = np.zeros(total, np.int64)
    _coalesce(lane_start, columns.addresses, span, shift, scratch, counts, flat)
    first = np.zeros(rows, np.int64)
    if rows:
        first[1:] = np.cumsum(counts)[:-1]
    return first, counts, flat


def _lines(raw: dict, line_bytes: int):
    if line_bytes not in raw["lines"]:
        raw["lines"][line_bytes] = coalesce_columns(raw["columns"], line_bytes)
    return raw["lines"][line_bytes]


def _lds_cycles(raw: dict, banks: int, bank_bytes: int) -> np.ndarray:
    key = (banks, bank_bytes)
    if key not in raw["lds"]:
        raw["lds"][key] = bank_cycles_of_rows(raw["columns"], banks, bank_bytes)
    return raw["lds"][key]


def _record_kinds(trace: DispatchTrace, raw: dict, program) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per memory record: its texture-path kind (texture_rates), its image's texel bits and whether it is 3-D."""
    n = raw["rec_pos"].size
    kinds, bits, volume = np.zeros(n, np.int64), np.zeros(n, np.int64), np.zeros(n, np.bool_)
    if program is None or not n:
        return kinds, bits, volume
    pcs = raw["pcs"][raw["w_start"][:-1].repeat(np.diff(raw["rec_start"])) + raw["rec_pos"]]
    insts = program.instructions
    by_pc = np.asarray([record_kind(i.opcode, i.unit, trace.linear_sampling) for i in insts], np.int64)
    kinds = by_pc[pcs]
    names = raw["buffer_names"]
    info = [trace.image_info.get(name, (0, 2)) for name in names]
    if info:
        bits = np.asarray([b for b, _ in info], np.int64)[raw["buffer"]]
        volume = np.asarray([d == 3 for _, d in info], np.bool_)[raw["buffer"]]
    return kinds, bits, volume


def _texture_cycles(trace, raw, spec, program, lanes, bpl, counts) -> np.ndarray:
    """TA/filter/TD cycles of every record (texture_rates, GPUOpen's rates); image texels of unknown size count as
    the lane's bytes."""
    kinds, bits, volume = _record_kinds(trace, raw, program)
    bits = np.where(bits > 0, bits, bpl * 8)
    return cycles_many(spec.texture_rates, kinds, lanes, bpl, counts, bits, volume)


def build_streams(trace: DispatchTrace, spec, pools: tuple[str, ...], program=None) -> Streams:
    """The flat streams of `trace` with the costs of every memory record on `spec`; `pools` names the memory
    pools by id (main first)."""
    raw = _raw(trace)
    first, counts, flat = _lines(raw, spec.line_bytes)
    placement = dict(trace.buffer_placement)
    pool_of_buffer = np.asarray([pools.index(placement.get(name, "main")) if placement.get(name, "main") in pools
                                 else 0 for name in raw["buffer_names"]], np.int64)
    m_pool = pool_of_buffer[raw["buffer"]] if raw["buffer"].size else np.zeros(0, np.int64)
    lanes = raw["execs"][raw["w_start"][:-1].repeat(np.diff(raw["rec_start"])) + raw["rec_pos"]] \
        if raw["rec_pos"].size else np.zeros(0, np.int64)
    bpl = raw["bpl"]
    l1 = np.ceil(counts * (spec.line_bytes / spec.l1_bytes_per_clock)).astype(np.int64)
    busy = np.maximum(_texture_cycles(trace, raw, spec, program, lanes, bpl, counts), l1)
    return Streams(pcs=raw["pcs"], execs=raw["execs"], w_start=raw["w_start"], rec_start=raw["rec_start"],
                   rec_pos=raw["rec_pos"], m_l0=first, m_nl=counts, m_bpl=bpl, m_pool=m_pool, m_busy=busy,
                   m_lds=_lds_cycles(raw, spec.lds_banks, spec.lds_bank_bytes), lines=flat)
