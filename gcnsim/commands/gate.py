"""gcnsim gate --baseline FILE.json [--update] [--tolerance PCT] [--config GATE.toml] [--effects ..] [--targets ..]

Exit 0: no regression (or --update wrote the baseline); 1: a regression; 2: bad input or a malformed baseline."""
from __future__ import annotations

import json
from pathlib import Path

from .. import MODEL_VERSION, __version__
from ..errors import BadInput, KernelFailure
from .progress import counter


def add_arguments(parser) -> None:
    parser.add_argument("--baseline", required=True, help="baseline JSON file (written by --update)")
    parser.add_argument("--update", action="store_true", help="measure and (re)write the baseline, then exit 0")
    parser.add_argument("--tolerance", type=float, default=2.0, help="allowed time increase in percent (default 2)")
    parser.add_argument("--config", help="GATE.toml: your own kernels/effects and targets (see docs/gate.md)")
    parser.add_argument("--effects", help="comma-separated effects (default: all, default variants)")
    parser.add_argument("--targets", help="comma-separated targets (default: ps4,xb1)")
    parser.add_argument("--size", default=None, help="effects' scene size (default: full, or the config's size)")
    parser.add_argument("--summary", default="gate-summary.md", help="markdown summary for CI (default: "
                        "gate-summary.md; '' for none)")
    parser.add_argument("--accept-toolchain", action="store_true",
                        help="accept differences when the tool, model or compiler version changed")
    parser.add_argument("--jobs", type=int, help="parallel processes (default: all cores)")


def _list(text: str | None) -> list[str] | None:
    return [t.strip() for t in text.split(",") if t.strip()] if text else None


def run(args) -> int:
    from ..jsonout import toolchain_versions
    from effects.registry import effect_names
    from ..pipeline import gate, gateset
    from ..report.gate import render_markdown, render_text, verdict_line
    from .outputs import check_output_file
    baseline = None if args.update else gate.load_baseline(args.baseline)  # malformed -> exit 2 before any work
    if args.update:
        check_output_file(args.baseline, "--baseline")                    # unwritable -> exit 2 before any work
    if args.summary and not args.update:
        check_output_file(args.summary, "--summary")
    if args.config:
        if args.effects:
            raise BadInput("--effects and --config exclude each other: list effects in the config's [[effect]]")
        chosen = gateset.load_gate_config(args.config, _list(args.targets))
    else:
        chosen = gateset.default_gate_set(_list(args.effects) or effect_names(), _list(args.targets),
                                          args.size or "full")
    if args.size:
        from dataclasses import replace
        chosen = replace(chosen, size=args.size)
    _validate(chosen)
    rows = measure_gate_set(chosen, args.jobs)
    provenance = gate.Provenance(__version__, MODEL_VERSION, toolchain_versions())
    if args.update:
        _write(Path(args.baseline), gate.baseline_document(rows, provenance))
        print(f"wrote baseline {args.baseline}: {len(rows)} passes")
        return 0
    result = gate.compare(baseline, rows, provenance, tolerance_pct=args.tolerance,
                          accept_toolchain=args.accept_toolchain)
    if args.summary:                       # first: a failed write never follows a printed verdict
        _write_text(Path(args.summary), render_markdown(result))
    print(render_text(result), end="")
    if not result.passed:
        raise KernelFailure(verdict_line(result))
    return 0


def _validate(chosen) -> None:
    from effects.registry import get_effect
    from ..targets import load_target
    for entry in chosen.effects:
        effect = get_effect(entry.name)
        effect.parse_variant(entry.variant)
        effect.check_size(chosen.size)
    for entry in list(chosen.effects) + list(chosen.kernels):
        for target in entry.targets:
            load_target(target)


def measure_gate_set(chosen, jobs: int | None):
    from effects.runner import effect_ref
    from ..api import measure_kernel
    from ..launchfile import launch_defines, load_launch
    from ..pipeline.cached import measure_many_cached
    work = [(effect_ref(e.name, e.variant, chosen.size), list(e.targets)) for e in chosen.effects]
    measured, _ = measure_many_cached(work, processes=jobs, progress=counter("gate effects"))  # every CU
    rows = [r for m in measured for r in m.passes]
    for entry in chosen.kernels:
        launch = load_launch(entry.launch)
        defines = {**launch_defines(entry.launch), **dict(entry.defines)}     # the config's win
        for target in entry.targets:
            rows.append(measure_kernel(entry.source, launch, target, label=entry.name, kernel=entry.kernel,
                                       defines=defines, include_dirs=list(entry.include_dirs),
                                       compiler=entry.compiler, language=entry.language, shifts=entry.shifts))
    return rows


def _write(path: Path, doc: dict) -> None:
    _write_text(path, json.dumps(doc, indent=2) + "\n")


def _write_text(path: Path, text: str) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(text)
        tmp.replace(path)
    except OSError as err:
        raise BadInput(f"cannot write {path}: {err.strerror}") from None
