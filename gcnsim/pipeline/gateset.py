"""What the gate measures: by default every effect's default variant on ps4 and xb1; with a GATE.toml, the
studio's own kernels (source + launch file + compile options) and/or effects, on its own targets.

GATE.toml (paths relative to the file):
    targets = ["ps4", "xb1"]              # default targets of every entry
    size = "full"                         # effects' scene size
    [[kernel]]
    name = "bloom"                        # row label (default: the kernel name)
    source = "shaders/bloom.cl"
    launch = "launches/bloom.toml"
    kernel = "bloom_down"                 # optional when the source has one kernel
    defines = { TAPS = 9 }                # optional
    include_dirs = ["shaders"]            # optional
    targets = ["ps4"]                     # optional
    compiler = "llvm"                     # optional, GLSL/HLSL: RADV's backend (default aco)
    lang = "hlsl"                         # optional: the language when the suffix does not say (.inc, .h ...)
    shifts = { u = [1000, 1], b = 208 }   # optional, HLSL: register shifts N [SPACE], as --shift-u 1000 1
    [[effect]]
    name = "fog"
    variant = "split"                     # optional, default "default"
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from ..errors import BadInput

DEFAULT_TARGETS = ("ps4", "xb1")


@dataclass(frozen=True)
class KernelEntry:
    name: str
    source: Path
    launch: Path
    kernel: str | None
    defines: Mapping[str, str] = field(default_factory=dict)
    include_dirs: tuple[str, ...] = ()
    targets: tuple[str, ...] = DEFAULT_TARGETS
    compiler: str = "aco"          # GLSL/HLSL: RADV's backend, aco or llvm (OpenCL C: clang, this is ignored)
    language: str | None = None    # opencl | glsl | hlsl, overriding the suffix
    shifts: tuple[tuple[str, ...], ...] = ()   # HLSL register shifts, as the --shift-* options give them


@dataclass(frozen=True)
class EffectEntry:
    name: str
    variant: str = "default"
    targets: tuple[str, ...] = DEFAULT_TARGETS


@dataclass(frozen=True)
class GateSet:
    kernels: tuple[KernelEntry, ...]
    effects: tuple[EffectEntry, ...]
    size: str = "full"


def default_gate_set(effects: list[str], targets: list[str] | None, size: str) -> GateSet:
    """The default variant of each named effect (the gate command names every effect when none is asked for)."""
    return GateSet((), tuple(EffectEntry(n, "default", tuple(targets or DEFAULT_TARGETS)) for n in effects), size)


_KERNEL_KEYS = {"name", "source", "launch", "kernel", "defines", "include_dirs", "targets", "compiler", "lang",
                "shifts"}
_EFFECT_KEYS = {"name", "variant", "targets"}


def load_gate_config(path: str | Path, targets_override: list[str] | None = None) -> GateSet:
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise BadInput(f"--config {path}: no such file") from None
    except (OSError, UnicodeDecodeError) as err:
        raise BadInput(f"--config {path}: cannot read it: {err}") from None
    except tomllib.TOMLDecodeError as err:
        raise BadInput(f"--config {path}: not valid TOML: {err}") from None
    unknown = sorted(set(doc) - {"targets", "size", "kernel", "effect"})
    if unknown:
        raise BadInput(f"--config {path}: unknown key(s) {', '.join(unknown)}; expected targets, size, "
                       "[[kernel]], [[effect]]")
    base = path.parent
    targets = tuple(targets_override or _strings(doc.get("targets", list(DEFAULT_TARGETS)), f"{path}: targets"))
    kernels = tuple(_kernel(raw, i, path, base, targets) for i, raw in enumerate(doc.get("kernel", [])))
    effect_entries = tuple(_effect(raw, i, path, targets) for i, raw in enumerate(doc.get("effect", [])))
    if not kernels and not effect_entries:
        raise BadInput(f"--config {path}: no [[kernel]] or [[effect]] entries to gate")
    return GateSet(kernels, effect_entries, str(doc.get("size", "full")))


def _strings(value: Any, where: str) -> list[str]:
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value) or not value:
        raise BadInput(f"{where}: expected a non-empty list of strings, got {value!r}")
    return value


def _check_keys(raw: Any, allowed: set[str], where: str) -> dict:
    if not isinstance(raw, dict):
        raise BadInput(f"{where}: expected a table")
    unknown = sorted(set(raw) - allowed)
    if unknown:
        raise BadInput(f"{where}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(sorted(allowed))}")
    return raw


def _kernel(raw: Any, index: int, path: Path, base: Path, targets: tuple[str, ...]) -> KernelEntry:
    where = f"{path}: kernel[{index}]"
    raw = _check_keys(raw, _KERNEL_KEYS, where)
    for key in ("source", "launch"):
        if not isinstance(raw.get(key), str):
            raise BadInput(f"{where}: '{key}' (a path) is required")
    source, launch = base / raw["source"], base / raw["launch"]
    for key, file in (("source", source), ("launch", launch)):
        if not file.is_file():
            raise BadInput(f"{where}: {key} {file} does not exist")
    defines = raw.get("defines", {})
    if not isinstance(defines, dict):
        raise BadInput(f"{where}: 'defines' must be a table of NAME = value")
    kernel = raw.get("kernel")
    name = raw.get("name") or kernel or source.stem
    compiler = raw.get("compiler", "aco")
    if compiler not in ("aco", "llvm"):
        raise BadInput(f"{where}: 'compiler' must be \"aco\" or \"llvm\" (RADV's backends for GLSL/HLSL)")
    return KernelEntry(name=str(name), source=source, launch=launch, kernel=kernel,
                       defines={str(k): str(v) for k, v in defines.items()},
                       include_dirs=tuple(str(base / d) for d in _strings(raw.get("include_dirs", ["."]),
                                                                          f"{where}: include_dirs")),
                       targets=tuple(_strings(raw.get("targets", list(targets)), f"{where}: targets")),
                       compiler=compiler, language=_language(raw, where), shifts=_shifts(raw, where))


def _language(raw: dict, where: str) -> str | None:
    from ..compile.options import LANGUAGES
    lang = raw.get("lang")
    if lang is not None and lang not in LANGUAGES:
        raise BadInput(f"{where}: 'lang' must be one of {', '.join(LANGUAGES)}")
    return lang


def _shifts(raw: dict, where: str) -> tuple[tuple[str, ...], ...]:
    """shifts = { u = [1000, 1], b = 208 } -> (("u", "1000", "1"), ("b", "208")), checked as --shift-* are."""
    from ..compile.bindings import BindingShifts
    table = raw.get("shifts", {})
    if not isinstance(table, dict):
        raise BadInput(f"{where}: 'shifts' must be a table such as {{ u = [1000, 1], b = 208 }}")
    items = []
    for cls, value in table.items():
        values = value if isinstance(value, list) else [value]
        if not values or not all(isinstance(v, int) and not isinstance(v, bool) for v in values):
            raise BadInput(f"{where}: shifts.{cls}: give N or [N, SPACE] (integers), as --shift-{cls} N [SPACE]")
        items.append((str(cls), *(str(v) for v in values)))
    try:
        BindingShifts.parse(items)
    except BadInput as err:
        raise BadInput(f"{where}: shifts: {err}") from None
    return tuple(items)


def _effect(raw: Any, index: int, path: Path, targets: tuple[str, ...]) -> EffectEntry:
    where = f"{path}: effect[{index}]"
    raw = _check_keys(raw, _EFFECT_KEYS, where)
    if not isinstance(raw.get("name"), str):
        raise BadInput(f"{where}: 'name' (an effect, see gcnsim effects) is required")
    return EffectEntry(raw["name"], str(raw.get("variant", "default")),
                       tuple(_strings(raw.get("targets", list(targets)), f"{where}: targets")))
