"""The pipeline's result cache for simulated dispatches (not the hardware caches the timing model simulates:
those are gcnsim/timing/caches.py). Key = (kernel hash, launch, target configuration, model version, options),
value = the SimResult as JSON-able data, stored under gcnsim.paths.cache_dir()/timing/. `simulate`, `report` and
`gate` re-simulating unchanged work hit it. Keys are content hashes: a changed kernel, launch, target figure (--set)
or model version misses. Corrupt entries are ignored and rewritten.

Whole effect measurements (every pass of an effect at a size on a target, or its total under target-figure
overrides) are cached by workload under .../workloads/: key = (effect, variant, size, target configuration,
options, `workload_digest()`), so a hit needs neither PoCL (the passes' input data) nor the emulator
(gcnsim/pipeline/cached.py)."""
from __future__ import annotations

import functools
import hashlib
import json
import os
from dataclasses import fields
from pathlib import Path
from typing import Any, Callable

from .. import MODEL_VERSION
from ..isa.optable import TABLE_PATH
from ..jsonout import to_jsonable
from ..paths import cache_dir
from ..targets import target_config
from ..timing.result import InstructionStats, SequencedPass, SequenceResult, SimResult, Timeline
from .measurement import EffectMeasurement, PassMeasurement

_TIMING_DIR = Path(__file__).resolve().parent.parent / "timing"


@functools.lru_cache(maxsize=1)
def model_digest() -> str:
    """A hash of the timing model's own source (gcnsim/timing/*.py), of the opcode table it reads (flops, FMA)
    and of this file (the stored format): any change misses the cache, even one made without bumping
    MODEL_VERSION."""
    h = hashlib.sha256()
    for path in sorted(_TIMING_DIR.glob("*.py")) + [TABLE_PATH, Path(__file__).resolve()]:
        h.update(path.name.encode() + path.read_bytes())
    return h.hexdigest()[:16]


def launch_digest(launch: Any) -> str:
    """Grid, group and every argument's name, type and contents (buffer data included)."""
    h = hashlib.sha256()
    h.update(repr((launch.kernel, tuple(launch.global_size), tuple(launch.local_size))).encode())
    for arg in launch.args:
        h.update(type(arg).__name__.encode())
        for f in fields(arg):
            value = getattr(arg, f.name)
            if hasattr(value, "tobytes"):
                h.update(str(value.dtype).encode() + str(value.shape).encode())
                h.update(value.tobytes())
            else:
                h.update(f"{f.name}={value!r}".encode())
    return h.hexdigest()


def cache_key(kernel: Any, launch: Any, target: Any, **options: Any) -> str:
    """kernel: a CompiledKernel (its ISA text and resources are hashed); target: a Target (all its figures)."""
    h = hashlib.sha256()
    h.update(MODEL_VERSION.encode() + model_digest().encode())
    h.update(kernel.isa_text.encode())
    h.update(repr((kernel.name, kernel.vgprs, kernel.sgprs, kernel.lds_bytes, kernel.mcpu)).encode())
    h.update(launch_digest(launch).encode())
    h.update(json.dumps(to_jsonable(target_config(target)), sort_keys=True).encode())
    h.update(json.dumps(to_jsonable(options), sort_keys=True).encode())
    return h.hexdigest()


def _path(key: str, kind: str = "timing") -> Path:
    return cache_dir() / kind / key[:2] / f"{key}.json"


def result_from_dict(doc: dict) -> SimResult:
    doc = dict(doc)
    doc["instructions"] = tuple(InstructionStats(**row) for row in doc.get("instructions", ()))
    tl = doc.get("timeline")
    if tl is not None:
        doc["timeline"] = Timeline(bucket_cycles=tl["bucket_cycles"],
                                   resident_waves_per_simd=tuple(tl["resident_waves_per_simd"]),
                                   stalls={k: tuple(v) for k, v in tl["stalls"].items()})
    doc["notes"] = tuple(doc.get("notes", ()))
    return SimResult(**doc)


def load(key: str) -> SimResult | None:
    doc = load_document(key)
    try:
        return None if doc is None else result_from_dict(doc)
    except (ValueError, TypeError, KeyError):
        return None


def store(key: str, result: SimResult) -> None:
    store_document(key, to_jsonable(result))


def load_document(key: str, kind: str = "timing") -> Any:
    try:
        return json.loads(_path(key, kind).read_text())
    except (OSError, ValueError):
        return None


def store_document(key: str, doc: Any, kind: str = "timing") -> None:
    path = _path(key, kind)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".tmp{os.getpid()}")
        tmp.write_text(json.dumps(doc))
        tmp.replace(path)            # atomic: concurrent readers never see half a file
    except OSError:
        pass                         # a read-only cache only costs speed


# What a workload's numbers depend on besides its (effect, variant, size, target, options): the code that builds,
# compiles, runs and times it. The views and the command line only render or parse: they change no number.
_WORKLOAD_FOLDERS = ("gcnsim", "effects", "shaders")
_NOT_WORKLOAD = ("gcnsim/report", "gcnsim/commands")


@functools.lru_cache(maxsize=1)
def workload_digest() -> str:
    """A hash of gcnsim's measuring code and data (all of gcnsim/ but its views and commands), effects/, shaders/,
    the compilers' and runtimes' versions (toolchain_versions: clang, Mesa, PoCL, numba, ...) and numpy's."""
    import numpy
    from ..jsonout import toolchain_versions
    from ..paths import REPO_ROOT
    h = hashlib.sha256(json.dumps([toolchain_versions(), numpy.__version__, MODEL_VERSION]).encode())
    for folder in _WORKLOAD_FOLDERS:
        for path in sorted((REPO_ROOT / folder).rglob("*")):
            rel = path.relative_to(REPO_ROOT).as_posix()
            if path.is_file() and "__pycache__" not in path.parts and not rel.startswith(_NOT_WORKLOAD):
                h.update(rel.encode() + b"\0" + path.read_bytes())
    return h.hexdigest()[:16]


def workload_key(kind: str, effect: Any, target: Any, **options: Any) -> str:
    """kind: what is stored ("measurement", "total", ...); effect: an EffectRef; target: a Target (every figure,
    so an override is its own key) or None (a target-independent result: the PoCL run)."""
    h = hashlib.sha256(workload_digest().encode())
    config = None if target is None else to_jsonable(target_config(target))
    h.update(json.dumps([kind, effect.effect, effect.variant, effect.size, config, to_jsonable(options)],
                        sort_keys=True).encode())
    return h.hexdigest()


def measurement_from_dict(doc: dict) -> EffectMeasurement:
    """The inverse of to_jsonable(EffectMeasurement): equal to the measurement stored, field for field."""
    passes = tuple(PassMeasurement(**row) for row in doc["passes"])
    seq = doc.get("sequence")
    if seq is not None:
        seq = SequenceResult(seq["target"], tuple(SequencedPass(p["name"], result_from_dict(p["result"]),
                                                                p["start_cycle"], p["gap_cycles"])
                                                  for p in seq["passes"]),
                             seq["total_cycles"], seq["total_ms"], seq["pass_sum_ms"])
    return EffectMeasurement(doc["effect"], doc["variant"], doc["size"], doc["target"], passes, doc["total_ms"],
                             doc["pass_sum_ms"], seq)


def cached_simulation(kernel: Any, launch: Any, target: Any, compute: Callable[[], SimResult],
                      **options: Any) -> tuple[SimResult, bool]:
    """(result, hit): the cached result for these inputs, or compute() stored for next time."""
    key = cache_key(kernel, launch, target, **options)
    found = load(key)
    if found is not None:
        return found, True
    result = compute()
    store(key, result)
    return result, False
