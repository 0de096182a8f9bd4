"""Review sections about the effects: per-pass ms per target, stall stacks, roofline, the slowest pass's wave
timeline, the PoCL images, and the talk's lessons measured."""
from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
from tabulate import tabulate  # noqa: E402

from ..targets import load_target  # noqa: E402
from ..timing.palette import stall_colour  # noqa: E402
from ..timing.result import STALL_CATEGORIES  # noqa: E402
from .plots import BARS_PER_ROW, PAGE_WIDTH_IN, chunks, save_figure, target_colour  # noqa: E402


def _md(frame: pd.DataFrame) -> str:
    return tabulate(frame, headers="keys", tablefmt="github", showindex=False)


def timing_section(measurements: Sequence, out_dir: Path, anchors: str = "") -> str:
    """measurements: EffectMeasurement of each effect's default variant on each target; `anchors`: the rendered
    anchor table (gcnsim.report.anchors)."""
    rows = []
    for m in measurements:
        for r in m.passes:
            rows.append({"effect": m.effect, "pass": r.pass_name, "target": m.target,
                         "cell": "-" if r.time_ms is None else f"{r.time_ms:.3f} ({r.waves_per_simd}w {r.limiter})"})
        rows.append({"effect": m.effect, "pass": "**total** (incl. between dispatches)", "target": m.target,
                     "cell": "-" if m.total_ms is None else f"**{m.total_ms:.3f}**"})
    order = list(dict.fromkeys(m.target for m in measurements))
    cells = {(r["effect"], r["pass"], r["target"]): r["cell"] for r in rows}
    keys = list(dict.fromkeys((r["effect"], r["pass"]) for r in rows))   # passes in order, then the total
    table = pd.DataFrame([{"effect": e, "pass": p, **{t: cells.get((e, p, t), "-") for t in order}}
                          for e, p in keys])
    size = measurements[0].size if measurements else "?"
    parts = ["## Predicted time per pass (default variants)", "",
             f"Simulated on the cycle-level model from the emulator's real instruction streams, scene size "
             f"`{size}`. Cells: ms (waves/SIMD, limiter). The total includes what happens between dispatches "
             "(drain, cache actions, launch), so it is more than the sum of the passes.", "", _md(table), ""]
    parts += [anchors] if anchors else []
    parts += [f"![ms per pass per target]({_per_pass_plot(measurements, out_dir).name})", ""]
    parts += [f"![stall stacks]({_stall_plot(measurements, out_dir).name})", ""]
    parts += [f"![roofline]({_roofline(measurements, out_dir).name})", ""]
    slowest = _slowest(measurements)
    if slowest is not None:
        m, index = slowest
        from ..timing import plot_timeline
        path = out_dir / "timeline-slowest.png"
        plot_timeline(m.sequence.passes[index].result, path)
        parts += [f"Wave timeline of the slowest pass, {m.effect}:{m.passes[index].pass_name} on {m.target} "
                  f"({m.passes[index].time_ms:.3f} ms):", "", f"![timeline]({path.name})", ""]
    return "\n".join(parts)


def _slowest(measurements):
    best = None
    for m in measurements:
        if m.sequence is None:
            continue
        for i, r in enumerate(m.passes):
            if r.time_ms is not None and (best is None or r.time_ms > best[0]):
                best = (r.time_ms, m, i)
    return None if best is None else best[1:]


def _per_pass_plot(measurements, out_dir: Path) -> Path:
    targets = list(dict.fromkeys(m.target for m in measurements))
    labels = list(dict.fromkeys(f"{m.effect}:{r.pass_name}" for m in measurements for r in m.passes))
    values = {(f"{m.effect}:{r.pass_name}", m.target): r.time_ms or 0 for m in measurements for r in m.passes}
    width = 0.8 / max(1, len(targets))
    parts = chunks(labels, max(1, BARS_PER_ROW // max(1, len(targets))))
    fig, axes = plt.subplots(len(parts), 1, figsize=(PAGE_WIDTH_IN, 4.2 * len(parts)), squeeze=False)
    for row, (ax, part) in enumerate(zip(axes[:, 0], parts)):
        for i, t in enumerate(targets):
            ax.bar([x + i * width for x in range(len(part))], [values.get((l, t), 0) for l in part], width,
                   label=t, color=target_colour(t))
        ax.set_xticks([x + 0.4 - width / 2 for x in range(len(part))])
        ax.set_xticklabels(part, rotation=60, ha="right", fontsize=7)
        ax.set_ylabel("predicted time (ms)")
        ax.grid(axis="y", alpha=0.3)
        if row == 0:
            ax.set_title("Predicted time per pass and target (default variants)")
            ax.legend(ncol=min(len(targets), 6))
    return save_figure(fig, out_dir / "ms-per-pass.png")


def _stall_plot(measurements, out_dir: Path) -> Path:
    first = measurements[0].target if measurements else ""
    mine = [(f"{m.effect}:{r.pass_name}", r.stalls) for m in measurements if m.target == first for r in m.passes
            if r.stalls]
    present = {c for _, s in mine for c in s}
    categories = [c for c in STALL_CATEGORIES if c in present] + sorted(present - set(STALL_CATEGORIES))
    fig, ax = plt.subplots(figsize=(min(PAGE_WIDTH_IN, max(9, 0.45 * len(mine))), 5))
    bottom = [0.0] * len(mine)
    for c in categories:   # the timeline's colours: one per category in every plot (gcnsim.timing.palette)
        vals = [s.get(c, 0) * 100 for _, s in mine]
        ax.bar(range(len(mine)), vals, bottom=bottom, label=c, color=stall_colour(c))
        bottom = [b + v for b, v in zip(bottom, vals)]
    ax.set_xticks(range(len(mine)))
    ax.set_xticklabels([n for n, _ in mine], rotation=60, ha="right", fontsize=7)
    ax.set_ylabel("share of wave-slot cycles (%)")
    ax.set_title(f"Where the wave slots' time goes, per pass on {first} (stall breakdown)")
    if categories:
        ax.legend(fontsize=7, ncol=2, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    return save_figure(fig, out_dir / "stall-stacks.png")


def _roofline(measurements, out_dir: Path) -> Path:
    """One panel per target, two per row; points numbered, the numbers keyed in each panel's legend (labels
    written next to the points piled up)."""
    targets = list(dict.fromkeys(m.target for m in measurements))
    rows = chunks(targets, 2)
    fig, axes = plt.subplots(len(rows), 2, figsize=(PAGE_WIDTH_IN, 5.5 * len(rows)), squeeze=False)
    for ax in axes.flat[len(targets):]:
        ax.set_visible(False)
    for ax, name in zip(axes.flat, targets):
        _roofline_panel(ax, name, [m for m in measurements if m.target == name and m.sequence is not None])
    return save_figure(fig, out_dir / "roofline.png")


def _roofline_panel(ax, name: str, measurements) -> None:
    target = load_target(name)
    ceiling, bandwidth = target.peak_gflops, target.memory.dram_gbps
    xs = [2 ** e for e in range(-6, 9)]
    ax.plot(xs, [min(ceiling, bandwidth * x) for x in xs], color="k", label="roof: peak ALU / DRAM")
    number = 0
    for m in measurements:
        for r, p in zip(m.passes, m.sequence.passes):
            sim = p.result
            moved = sim.bytes.get("dram", 0) + sim.bytes.get("esram", 0)
            if sim.time_ms <= 0 or sim.flops <= 0 or moved <= 0:
                continue
            number += 1
            x, y = sim.flops / moved, sim.flops / (sim.time_ms * 1e6)
            ax.scatter(x, y, s=25, color=target_colour(name), label=f"{number}  {m.effect}:{r.pass_name}")
            ax.annotate(str(number), (x, y), fontsize=7, xytext=(3, 3), textcoords="offset points")
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel("arithmetic intensity (FLOP per DRAM byte)")
    ax.set_ylabel("achieved GFLOP/s")
    ax.set_title(f"Roofline on {name} ({ceiling:.0f} GFLOP/s, {bandwidth:g} GB/s)", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=6, loc="lower right", ncol=2 if number > 12 else 1)


def images_section(results: Sequence, out_dir: Path) -> str:
    parts = ["## The effects as PoCL renders them", "",
             "Every pass ran on PoCL and was checked against its numpy reference."]
    for result in results:
        parts += ["", f"### {result.effect} ({result.size}): reference check {result.reference_check}", ""]
        for path in result.outputs:
            rel = Path(path).resolve().relative_to(out_dir.resolve())
            parts.append(f"![{result.effect} {Path(path).stem}]({rel.as_posix()})")
    return "\n".join(parts) + "\n"


TIE_FRACTION = 0.01  # a reporting choice, not hardware: closer than 1% is a tie, not a winner


def _verdict(fast: float | None, slow: float | None) -> str | None:
    if fast is None or slow is None:
        return None
    if abs(slow - fast) <= TIE_FRACTION * max(fast, slow):
        return "tie"
    return "yes" if fast < slow else "no"


def lessons_section(verdicts: Sequence, targets: Sequence[str], size: str, sensitivity_size: str,
                    statics: Mapping | None = None) -> str:
    """statics: (effect, variant as named in the lesson) -> that variant's PassMeasurements on targets[0]."""
    rows = []
    for v in verdicts:
        row = {"lesson (talk)": v.lesson.lesson, "pair (faster? / slower?)":
               f"{v.lesson.effect}: {v.lesson.faster} / {v.lesson.slower}"}
        found = []
        for t in targets:
            fast, slow = v.ms.get(t, (None, None))
            row[t] = "-" if fast is None or slow is None else f"{fast:.3f} / {slow:.3f} ({slow / fast:.2f}x)"
            found.append(_verdict(fast, slow))
        known = [f for f in found if f is not None]
        row["talk's claim holds"] = (known[0] if known and all(f == known[0] for f in known) else
                                     ", ".join(f"{t}: {f}" for t, f in zip(targets, found) if f))
        if v.sensitivity_runs == 0:
            row["winner robust to guesses (+-50%)"] = "not checked"
        elif not v.flips:
            row["winner robust to guesses (+-50%)"] = f"yes ({v.sensitivity_runs} moves)"
        else:
            row["winner robust to guesses (+-50%)"] = "NO: flips with " + ", ".join(
                f"{f.parameter} x{f.factor:g} ({_at_full(v, f, size)})" for f in v.flips)
        rows.append(row)
    text = ["## Lessons from the talk, measured", "",
            f"Each lesson is a pair of variants of one effect (scene size `{size}`): the variant the talk says is "
            "faster, and the one it says is slower. Cells: ms of the faster / slower variant (ratio slower/faster), "
            f"effect totals including the cost between dispatches, every CU simulated; closer than "
            f"{TIE_FRACTION:.0%} is a tie. Where the model disagrees with the talk it says so; no number was tuned "
            "to agree.", "",
            f"Sensitivity: on {verdicts[0].sensitivity_target if verdicts else '-'} at size `{sensitivity_size}`, "
            "every figure marked as a guess in the target file is moved on its own by -50% and by +50%; a lesson "
            "whose winner changes under a move depends on that guess. Every such flip is re-timed with the same move "
            f"at size `{size}` and said whether the winner changes there too (\"flips at {size}\") or not "
            f"(\"kept at {size}\"). A tie that flips is expected: its two variants cost the same.", "",
            _md(pd.DataFrame(rows)), ""]
    dependent = [v for v in verdicts if v.flips and _verdict(*v.ms.get(targets[0], (None, None))) != "tie"]
    if dependent:
        text += ["Lessons whose winner depends on a guessed figure (not counting ties), the figures whose move "
                 f"flips it at size `{size}` too in bold: " +
                 "; ".join(f"**{v.lesson.id}** ({', '.join(_figures(v))})" for v in dependent) + ".", ""]
    disagree = [v for v in verdicts if any(_verdict(*v.ms.get(t, (None, None))) in ("no", "tie") for t in targets)]
    if disagree:
        text += ["### Where the model does not confirm the talk, and why", "",
                 f"Per pass on {targets[0]}: VGPRs / SGPRs, waves per SIMD and ms of each variant "
                 "(the passes where they differ).", ""]
    for v in disagree:
        where = [f"{t} ({_verdict(*v.ms.get(t, (None, None)))})" for t in targets
                 if _verdict(*v.ms.get(t, (None, None))) in ("no", "tie")]
        text.append(f"- **{v.lesson.id}** — not confirmed on {', '.join(where)}. The talk: \"{v.lesson.quote}\". "
                    + _why(v, statics or {}))
    return "\n".join(text) + "\n"


def _at_full(verdict, flip, size: str) -> str:
    """Whether the flip's move changes the winner at the review's size too (its ms there without the move)."""
    holds = flip.holds_at_full(verdict.ms.get(verdict.sensitivity_target, (None, None)))
    return f"not re-timed at {size}" if holds is None else (f"flips at {size}" if holds else f"kept at {size}")


def _figures(verdict) -> list[str]:
    out = {}
    for f in verdict.flips:
        bold = f.holds_at_full(verdict.ms.get(verdict.sensitivity_target, (None, None)))
        out[f.parameter] = out.get(f.parameter, False) or bool(bold)
    return [f"**{name}**" if bold else name for name, bold in out.items()]


def _why(verdict, statics: Mapping) -> str:
    """The static facts behind a disagreement: the passes whose registers, occupancy or time differ."""
    lesson = verdict.lesson
    fast, slow = statics.get((lesson.effect, lesson.faster)), statics.get((lesson.effect, lesson.slower))
    if not fast or not slow:
        return f"See `gcnsim compare {lesson.effect} --variants {lesson.faster},{lesson.slower}`."
    by_name = {r.pass_name: r for r in slow}
    parts = []
    for a in fast:
        b = by_name.get(a.pass_name)
        if b is None:
            parts.append(f"{a.pass_name} only in {lesson.faster}")
            continue
        if (a.vgprs, a.sgprs, a.waves_per_simd) != (b.vgprs, b.sgprs, b.waves_per_simd) or (
                a.time_ms and b.time_ms and abs(a.time_ms - b.time_ms) > TIE_FRACTION * max(a.time_ms, b.time_ms)):
            parts.append(f"{a.pass_name}: {lesson.faster} {a.vgprs}/{a.sgprs}, {a.waves_per_simd} waves "
                         f"({a.limiter}), {a.time_ms:.3f} ms vs {lesson.slower} {b.vgprs}/{b.sgprs}, "
                         f"{b.waves_per_simd} waves ({b.limiter}), {b.time_ms:.3f} ms")
    parts += [f"{r.pass_name} only in {lesson.slower}" for r in slow if r.pass_name not in {a.pass_name for a in fast}]
    return ("In the model: " + "; ".join(parts) + ".") if parts else "Both variants compile to the same resources."
