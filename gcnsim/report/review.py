"""The optimisation review (`gcnsim report`): index.md with tables and plots, written to an output folder.

A view: it renders the ReviewData it is given (gathered by gcnsim/commands/review_data.py through the pipeline)
section by section; it runs nothing itself."""
from __future__ import annotations

import csv
import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import pandas as pd
from tabulate import tabulate

from .. import MODEL_VERSION, __version__
from ..jsonout import to_jsonable
from ..pipeline.measurement import EffectMeasurement
from ..pipeline.suite import StaticFailure, StaticRow
from ..targets import load_target
from . import plots
from .anchors import anchors_section
from .effect_sections import images_section, lessons_section, timing_section

CONSOLE_TARGETS = ("ps4", "xb1", "ps4-pro", "xb1x")
ANCHOR_TARGETS = ("ps4", "xb1")     # the consoles the talk's costs come from
PC_TARGETS = ("hd7970", "r9-290x", "r9-nano", "vega64")


@dataclass(frozen=True)
class ReviewOptions:
    out_dir: Path
    targets: tuple[str, ...] = CONSOLE_TARGETS       # occupancy and per-pass timing
    lesson_targets: tuple[str, ...] = ("ps4", "xb1", "hd7970")  # PS4, Xbox One and a PC GCN part
    size: str = "full"                               # effects' scene size for images, timing and lessons
    sensitivity_size: str = "small"                  # the +-50% guess sweep re-times every pair many times
    sensitivity_target: str = "ps4"
    jobs: int | None = None
    timing: bool = True
    # the default variants on the targets no gate or lesson reads (ps4-pro, xb1x) simulate this many CUs with a
    # proportional L2/DRAM share (checked in the review); None: every CU. Gate and lesson numbers: every CU always.
    cu_sample: int | None = 2


@dataclass(frozen=True)
class SamplingCheck:
    """The CU-sampled fog default next to the same run simulating every CU (None when fog was not timed)."""
    cus: int
    target: str
    sampled: EffectMeasurement | None
    full: EffectMeasurement | None
    targets: tuple[str, ...] = ()                # the targets whose default variants were CU-sampled


@dataclass(frozen=True)
class ReviewTiming:
    defaults: tuple[EffectMeasurement, ...]      # default variants on the review's targets
    anchors: tuple[Any, ...]                     # report.anchors.Anchor, variants named as measured
    anchor_rows: tuple[EffectMeasurement, ...]   # the anchored (effect, variant) pairs on ANCHOR_TARGETS
    anchor_statistics: Mapping[str, Mapping]     # effect -> its scene statistics (Effect.statistics)
    verdicts: tuple[Any, ...]                    # effects.lessons.LessonVerdict per lesson
    statics: Mapping[tuple[str, str], Any]       # (effect, variant) -> its PassMeasurements on the first lesson target
    sampling: SamplingCheck | None               # only when the timings were CU-sampled


@dataclass(frozen=True)
class ReviewData:
    """Everything the review shows, measured before any of it is rendered."""
    sources: int
    rows: tuple[StaticRow, ...]
    failures: tuple[StaticFailure, ...]
    tools: Mapping[str, str | None]
    effect_runs: tuple[Any, ...]                 # effects.runner.EffectResult, images written under images/<name>
    timing: ReviewTiming | None


def _md_table(frame: pd.DataFrame) -> str:
    return tabulate(frame, headers="keys", tablefmt="github", showindex=False)


def targets_section(targets: Sequence[str]) -> str:
    rows = []
    for name in targets:
        t = load_target(name)
        rows.append({"target": name, "generation": t.generation, "LLVM GPU": t.mcpu, "CUs": t.cus,
                     "clock MHz": t.clock_mhz, "peak GFLOP/s": round(t.peak_gflops, 1),
                     "DRAM GB/s": t.memory.dram_gbps})
    return "## Targets\n\n" + _md_table(pd.DataFrame(rows)) + "\n"


def occupancy_section(rows: Sequence[StaticRow], failures: Sequence[StaticFailure], targets: Sequence[str],
                      out_dir: Path) -> str:
    parts = ["## Occupancy of every kernel in shaders/", "",
             "Register and LDS counts are the real compilers' own (clang-16 AMDGPU for OpenCL C, Mesa RADV/ACO for "
             "GLSL/HLSL); waves per SIMD is the hardware rule for the allocation and the group size. "
             "`compiler` is what the compiler itself prints; a note explains any difference. "
             "All rows: [occupancy.csv](occupancy.csv).", ""]
    if rows:
        frame = pd.DataFrame([dataclasses.asdict(r) for r in rows])
        wide = frame.assign(cell=frame.waves_per_simd.astype(str) + " (" + frame.limiter + ")")
        pivot = wide.pivot_table(index=["source", "kernel"], columns="target", values="cell", aggfunc="first")
        pivot = pivot.reindex(columns=[t for t in targets if t in pivot.columns]).reset_index()
        first = frame[frame.target == targets[0]][["source", "kernel", "vgprs", "sgprs", "lds_bytes", "group_size"]]
        table = first.merge(pivot, on=["source", "kernel"], how="right")
        parts += [f"Waves per SIMD (limiter) per target; VGPRs/SGPRs/LDS bytes as compiled for {targets[0]}.", "",
                  _md_table(table), ""]
        for name in dict.fromkeys(load_target(t).generation for t in targets):
            target = next(load_target(t) for t in targets if load_target(t).generation == name)
            png = plots.occupancy_vs_vgprs(rows, target, out_dir / f"occupancy-vgprs-{target.name}.png")
            parts += [f"![Occupancy vs VGPRs on {target.name}]({png.name})", ""]
        png = plots.waves_per_kernel(rows, list(targets), out_dir / "occupancy-per-target.png")
        parts += [f"![Waves per SIMD per kernel and target]({png.name})", ""]
        notes = frame[frame.occupancy_note != ""][["kernel", "target", "waves_per_simd", "compiler_waves_per_simd",
                                                   "occupancy_note"]]
        if len(notes):
            parts += ["### Where the compiler's own occupancy differs from the hardware rule", "", _md_table(notes), ""]
    if failures:
        parts += ["### Kernels that did not compile", ""]
        parts += [f"- `{f.source}` on {f.target}: {f.message.splitlines()[0]}" for f in failures]
        parts.append("")
    return "\n".join(parts)


def write_csv(rows: Sequence[StaticRow], path: Path) -> None:
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=[f.name for f in dataclasses.fields(StaticRow)])
        writer.writeheader()
        for row in rows:
            writer.writerow(dataclasses.asdict(row))


def write_review(options: ReviewOptions, data: ReviewData) -> Path:
    """Render `data` into options.out_dir: occupancy.csv, the plots and index.md."""
    out = options.out_dir
    out.mkdir(parents=True, exist_ok=True)
    write_csv(data.rows, out / "occupancy.csv")
    header = ["# gcnsim optimisation review", "",
              f"Generated by gcnsim {__version__} (timing model {MODEL_VERSION}) with "
              + ", ".join(f"{k} {v}" for k, v in data.tools.items() if v) + ".", "",
              f"{len(data.rows)} kernel/target rows from {data.sources} sources in shaders/ on "
              + ", ".join(options.targets) + f"; effects at scene size `{options.size}`.", "",
              "Contents: targets; occupancy of every kernel; effect images; predicted time per pass with stall "
              "stacks, roofline and the slowest pass's wave timeline; the talk's lessons measured.", ""]
    body = [targets_section(tuple(dict.fromkeys(options.targets + options.lesson_targets))),
            occupancy_section(data.rows, data.failures, options.targets, out),
            images_section(data.effect_runs, out)]
    if data.timing is not None:
        body += _timing_sections(options, data.timing)
    index = out / "index.md"
    index.write_text("\n".join(header + body))
    (out / "review.json").write_text(json.dumps(review_document(options, data), indent=1, sort_keys=True) + "\n")
    return index


def review_document(options: ReviewOptions, data: ReviewData) -> dict:
    """review.json: the review's numbers as data (byte-identical for the same inputs, 1 or N processes)."""
    doc = {"gcnsim": __version__, "model": MODEL_VERSION, "toolchain": dict(data.tools),
           "size": options.size, "sensitivity_size": options.sensitivity_size, "targets": list(options.targets),
           "occupancy": [dataclasses.asdict(r) for r in data.rows],
           "failures": [dataclasses.asdict(f) for f in data.failures],
           "reference_checks": {r.effect: r.reference_check for r in data.effect_runs}}
    timing = data.timing
    if timing is not None:
        doc["effects"] = [{"effect": m.effect, "variant": m.variant, "target": m.target, "total_ms": m.total_ms,
                           "passes": [p.to_dict() for p in m.passes]} for m in timing.defaults]
        doc["lessons"] = [{"id": v.lesson.id, "faster": v.lesson.faster, "slower": v.lesson.slower,
                           "ms": {t: list(ms) for t, ms in v.ms.items()}, "sensitivity_runs": v.sensitivity_runs,
                           "flips": [{"figure": f.parameter, "factor": f.factor, "ms": [f.faster_ms, f.slower_ms],
                                      "full_ms": [f.full_faster_ms, f.full_slower_ms]} for f in v.flips]}
                          for v in timing.verdicts]
        if timing.sampling is not None and timing.sampling.full is not None and timing.sampling.sampled is not None:
            doc["cu_sampling"] = {"cus": timing.sampling.cus, "targets": list(timing.sampling.targets),
                                  "check": {"target": timing.sampling.target,
                                            "sampled_ms": timing.sampling.sampled.total_ms,
                                            "every_cu_ms": timing.sampling.full.total_ms}}
    return to_jsonable(doc)


def _timing_sections(options: ReviewOptions, timing: ReviewTiming) -> list[str]:
    anchors = anchors_section(timing.anchor_rows, timing.anchor_statistics, ANCHOR_TARGETS, timing.anchors)
    sections = [timing_section(timing.defaults, options.out_dir, anchors)]
    if timing.sampling is not None:
        sections.append(sampling_section(timing.sampling))
    sections.append(lessons_section(timing.verdicts, list(options.lesson_targets), options.size,
                                    options.sensitivity_size, timing.statics))
    return sections


def sampling_section(check: SamplingCheck) -> str:
    """The sampled figures are an approximation: the fog default on the first target, sampled and in full."""
    sampled, full, sample = check.sampled, check.full, check.cus
    if sampled is None or full is None:
        return ""
    rows = [{"pass": a.pass_name, f"{sample} CUs sampled (ms)": f"{a.time_ms:.4f}",
             "every CU (ms)": f"{b.time_ms:.4f}", "difference": f"{(a.time_ms - b.time_ms) / b.time_ms:+.2%}"}
            for a, b in zip(sampled.passes, full.passes)]
    rows.append({"pass": "total", f"{sample} CUs sampled (ms)": f"{sampled.total_ms:.4f}",
                 "every CU (ms)": f"{full.total_ms:.4f}",
                 "difference": f"{(sampled.total_ms - full.total_ms) / full.total_ms:+.2%}"})
    return "\n".join([
        "### How far CU sampling is from simulating every CU", "",
        f"The default variants on {', '.join(check.targets) or '-'} (targets no gate or lesson reads) simulate "
        f"{sample} CUs with a proportional share of the L2, DRAM and wave-launch rate, and scale the counts back "
        "(`gcnsim.timing` sampling); every other number in this review simulates every CU. The check: fog's "
        f"default variant on {check.target}, {sample} CUs sampled against every CU.", "",
        _md_table(pd.DataFrame(rows)), ""])
