"""What `gcnsim report` measures before the view (gcnsim/report/review.py) renders it: the kernel suite's
occupancy, every effect on PoCL (its images written), the timed passes, the talk's lessons with their sensitivity
sweep and the CU-sampling check. Everything runs through the pipeline's executor and its workload cache
(gcnsim/pipeline/cached.py): a second run with nothing changed measures nothing.

What is simulated how:
- every CU: the gate's targets (ps4, xb1) and the lesson targets, i.e. every number a verdict rests on: the
  default variants, both variants of each lesson, the anchors, and every flip's full-size confirmation;
- CU-sampled (`cu_sample` CUs with a proportional share of L2/DRAM/launch), when asked for: the default variants
  on the review's other targets only, with the check printed (fog on the first gate target, sampled vs every CU);
- the sensitivity sweep: at `sensitivity_size` with every CU, each guessed figure moved on its own by -50% and +50%;
  every lesson verdict that flips there is re-timed with the same move at full size.
Two phases on one process pool: the sweep (small), then everything at full size grouped per effect variant (one
PoCL run and one emulation per distinct code), the costliest groups first."""
from __future__ import annotations

import contextlib
import dataclasses
import functools
import time
from dataclasses import dataclass
from typing import Callable

from effects.lessons import confirm_flips, flip_jobs, load_lessons, sensitivity_jobs, verdicts
from effects.registry import effect_names, get_effect
from effects.runner import effect_ref

from ..jsonout import toolchain_versions
from ..pipeline.cached import CacheUse, plan_measurements, plan_totals, run_plans
from ..pipeline.executor import ProcessExecutor, SerialExecutor
from ..pipeline.gateset import DEFAULT_TARGETS as GATE_TARGETS
from ..pipeline.suite import analyse_suite, discover_sources
from ..report.anchors import anchor_pairs, load_anchors
from ..report.review import ANCHOR_TARGETS, ReviewData, ReviewOptions, ReviewTiming, SamplingCheck
from ..targets import load_target
from .review_jobs import costliest_first, plan_images, same_variant

StageProgress = Callable[[str, int, int], None]


@dataclass(frozen=True)
class StageStats:
    """One stage of the review: its wall time and how much of it came from the workload cache."""
    seconds: float
    cache: CacheUse | None = None


def gather_review(options: ReviewOptions, progress: StageProgress | None = None,
                  stats: dict | None = None) -> ReviewData:
    """`stats`, when given, receives a StageStats per stage (the command prints them; no file depends on them)."""
    def stage(name: str):
        return (lambda done, total: progress(name, done, total)) if progress else None

    stats = stats if stats is not None else {}
    started = time.perf_counter()
    sources = discover_sources()
    rows, failures = analyse_suite(sources, options.targets, jobs=options.jobs, progress=stage("compile + occupancy"))
    tools = toolchain_versions()
    stats["compile + occupancy"] = StageStats(time.perf_counter() - started)
    with _executor(options.jobs) as executor:
        images = plan_images([effect_ref(n, "default", options.size) for n in effect_names()], options.out_dir)
        if options.timing:
            timing = _timing(options, executor, images, stage, stats)
        else:
            started = time.perf_counter()
            run_plans([images], executor, progress=stage("effects on PoCL"), group=same_variant)
            stats["effects on PoCL"] = StageStats(time.perf_counter() - started, images.use)
            timing = None
    runs = tuple(group[0] for group in images.results())
    return ReviewData(len(sources), tuple(rows), tuple(failures), tools, runs, timing)


@contextlib.contextmanager
def _executor(jobs: int | None):
    """One process pool for the whole review (spawned workers: each its own PoCL context), or this process."""
    import os
    processes = jobs or os.cpu_count() or 1
    if processes <= 1:
        yield SerialExecutor()
        return
    with ProcessExecutor(processes) as executor:
        yield executor


def _timing(options: ReviewOptions, executor, images, stage, stats: dict) -> ReviewTiming:
    started = time.perf_counter()
    lessons = load_lessons()
    anchors = load_anchors()
    sens_target = load_target(options.sensitivity_target)
    # phase 1: the sweep at the small size, every CU; its flips decide what phase 2 re-times at full size
    sjobs = sensitivity_jobs(lessons, sens_target, options.sensitivity_size, _canonical)
    totals_jobs = [(effect_ref(e, v, s), t, o) for e, v, s, t, o in sjobs]
    if totals_jobs and not isinstance(executor, SerialExecutor) and _jit_cold():
        # numba compiles the timing core once and caches it; workers starting together would each compile it
        run_plans([plan_totals(totals_jobs[:1])], SerialExecutor())      # stored: the sweep below reuses it
    sweep = plan_totals(totals_jobs)
    run_plans([sweep], executor, progress=stage("sensitivity (each guess -50%/+50%)"), group=same_variant,
              order=costliest_first)
    stats[f"sensitivity ({options.sensitivity_size})"] = StageStats(time.perf_counter() - started, sweep.use)
    started = time.perf_counter()
    sensitivity = {(job[0], job[1]): result for job, result in zip(sjobs, sweep.results())}
    flipped = verdicts(lessons, {}, sens_target, options.sensitivity_size, sensitivity, _canonical)
    fjobs = flip_jobs(flipped, _canonical)
    # phase 2: everything at full size, grouped per effect variant
    every, sampled = _full_size_jobs(options, lessons, anchors)
    every_plan = plan_measurements([(effect_ref(e, v, options.size), ts) for (e, v), ts in every.items()])
    sample = options.cu_sample if options.size == "full" and sampled else None
    check_target = GATE_TARGETS[0]
    sampled_plan = plan_measurements(
        [(effect_ref(e, v, options.size), ts) for (e, v), ts in sampled.items()] +
        ([(effect_ref("fog", "default", options.size), [check_target])] if sample else []), cu_sample=sample)
    flips = plan_totals([(effect_ref(e, v, options.size), sens_target, moves) for e, v, moves in fjobs])
    label = f"PoCL + emulate + simulate ({options.size})"
    run_plans([images, every_plan, sampled_plan, flips], executor, progress=stage(label), group=same_variant,
              order=costliest_first)
    use = images.use + every_plan.use + sampled_plan.use + flips.use
    stats[label] = StageStats(time.perf_counter() - started, use)
    measured = [m for group in every_plan.results() for m in group]
    sampled_rows = [m for group in sampled_plan.results() for m in group]
    found = verdicts(lessons, _lesson_totals(lessons, measured, options), sens_target, options.sensitivity_size,
                     sensitivity, _canonical)
    found = confirm_flips(found, fjobs, flips.results(), _canonical)
    return _review_timing(options, lessons, anchors, measured, sampled_rows, found, sample, check_target)


def _jit_cold() -> bool:
    """True when numba's cache holds no compiled timing core for this source yet (a fresh clone or a changed
    core). numba keeps one folder per source directory: <basename>_<sha1 of its absolute path>."""
    import hashlib
    import os

    from ..timing import jit
    folder = os.path.abspath(os.path.dirname(jit.__file__))
    mine = jit.CACHE_DIR / f"{os.path.basename(folder)}_{hashlib.sha1(folder.encode()).hexdigest()}"
    return not any(mine.glob("*.nbi"))


def _full_size_jobs(options: ReviewOptions, lessons, anchors) -> tuple[dict, dict]:
    """(effect, variant) -> targets simulated with every CU, and -> targets CU-sampled (the default variants on
    the review's targets that neither the gate nor a lesson reads, when sampling is asked for)."""
    deciding = list(dict.fromkeys(GATE_TARGETS + options.lesson_targets))
    spare = [t for t in options.targets if t not in deciding] if options.cu_sample else []
    default_targets = [t for t in dict.fromkeys(options.targets + options.lesson_targets) if t not in spare]
    every: dict[tuple[str, str], list[str]] = {}

    def add(pair, targets):
        every.setdefault(pair, [])
        every[pair] += [t for t in targets if t not in every[pair]]
    for name in effect_names():
        add((name, "default"), default_targets)
    for lesson in lessons:
        for v in (lesson.faster, lesson.slower):
            add((lesson.effect, _canonical(lesson.effect, v)), options.lesson_targets)
    for e, v in anchor_pairs(anchors):
        add((e, _canonical(e, v)), ANCHOR_TARGETS)
    sampled = {(name, "default"): spare for name in effect_names()} if spare else {}
    return every, sampled


def _lesson_totals(lessons, measured, options: ReviewOptions) -> dict:
    by_pair = {(m.effect, m.variant, m.target): m.total_ms for m in measured}
    totals = {}
    for lesson in lessons:  # a lesson may name the default's own choice (e.g. "fused"): the default's numbers
        for v in (lesson.faster, lesson.slower):
            for t in options.lesson_targets:
                totals[(lesson.effect, v, t)] = by_pair.get((lesson.effect, _canonical(lesson.effect, v), t))
    return totals


def _review_timing(options: ReviewOptions, lessons, anchors, measured, sampled_rows, found, sample,
                   check_target) -> ReviewTiming:
    everything = measured + [m for m in sampled_rows if m.target in options.targets and m.target != check_target]
    order = {t: i for i, t in enumerate(options.targets)}
    defaults = sorted((m for m in everything if m.variant == "default" and m.target in options.targets),
                      key=lambda m: (m.effect, order[m.target]))
    anchored = {(e, _canonical(e, v)) for e, v in anchor_pairs(anchors)}
    anchor_rows = [m for m in measured if (m.effect, m.variant) in anchored and m.target in ANCHOR_TARGETS]
    anchors = [dataclasses.replace(a, variant=_canonical(a.effect, a.variant)) for a in anchors]
    first = options.lesson_targets[0]
    by_variant = {(m.effect, m.variant): m.passes for m in measured if m.target == first}
    statics = {(l.effect, v): by_variant.get((l.effect, _canonical(l.effect, v)))
               for l in lessons for v in (l.faster, l.slower)}
    sampling = None
    if sample:
        spare = tuple(t for t in options.targets if t not in GATE_TARGETS + options.lesson_targets)
        check = next((m for m in sampled_rows if m.effect == "fog" and m.target == check_target), None)
        full = next((m for m in measured if m.effect == "fog" and m.variant == "default"
                     and m.target == check_target), None)
        sampling = SamplingCheck(sample, check_target, check, full, spare)
    return ReviewTiming(tuple(defaults), tuple(anchors), tuple(anchor_rows), _statistics(anchors, options.size),
                        tuple(found), statics, sampling)


def _statistics(anchors, size: str) -> dict:
    """The scene statistics the anchors pick their figure from (effects' Effect.statistics)."""
    out = {}
    for name in dict.fromkeys(a.effect for a in anchors if a.pick):
        effect = get_effect(name)
        out[name] = effect.statistics(size) if effect.statistics else {}
    return out


@functools.lru_cache(maxsize=None)
def _canonical(effect: str, variant: str, size: str = "small") -> str:
    """'default' when the variant only names a choice the default already makes (same passes, sources, defines,
    launches), so it is measured once."""
    fx = get_effect(effect)
    name = fx.parse_variant(variant)[0]
    if name != "default" and _schedule(fx.plan(name, size)) == _schedule(fx.plan("default", size)):
        return "default"
    return name


def _schedule(plan) -> list:
    return [(p.name, p.source, p.kernel, sorted((str(k), str(v)) for k, v in p.defines.items()),
             tuple(p.global_size), tuple(p.local_size), p.math) for p in plan.passes]
