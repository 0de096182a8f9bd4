"""The talk's lessons as measured variant pairs of the effects (lessons.toml), with a sensitivity check against every
figure the target files mark as a guess: does the winner stay the winner when that figure moves by +-50%?
Workload content: the review (gcnsim/commands/review_data.py) measures these pairs through the pipeline and the
view (gcnsim/report/effect_sections.py) renders the verdicts."""
from __future__ import annotations

import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping, Sequence

from gcnsim.targets import flat_target_config

from .registry import get_effect

LESSONS_FILE = Path(__file__).with_name("lessons.toml")
SENSITIVITY_FACTORS = (0.5, 1.5)   # every guessed figure moves by -50% and +50%


@dataclass(frozen=True)
class Lesson:
    id: str
    lesson: str
    quote: str
    effect: str
    faster: str   # the variant the talk says wins
    slower: str


@dataclass(frozen=True)
class Flip:
    """A guessed figure moved by `factor` changed the winner at the sweep's (small) size; `full_*_ms` are the same
    move re-timed at full size (None until confirmed there)."""
    parameter: str
    factor: float
    faster_ms: float
    slower_ms: float
    full_faster_ms: float | None = None
    full_slower_ms: float | None = None
    overrides: Mapping[str, Any] = field(default_factory=dict, compare=False, repr=False)

    def holds_at_full(self, unmoved: tuple[float | None, float | None]) -> bool | None:
        """Does the move also change the winner at full size? `unmoved`: the (faster, slower) full-size ms on the
        sweep's target without it. None when not re-timed."""
        fast, slow = unmoved
        if None in (self.full_faster_ms, self.full_slower_ms, fast, slow):
            return None
        return (self.full_faster_ms < self.full_slower_ms) != (fast < slow)


@dataclass(frozen=True)
class LessonVerdict:
    lesson: Lesson
    ms: Mapping[str, tuple[float | None, float | None]]   # target -> (faster variant ms, slower variant ms)
    flips: tuple[Flip, ...]                               # sensitivity runs where the winner changed
    sensitivity_target: str
    sensitivity_runs: int

    def holds(self, target: str) -> bool | None:
        fast, slow = self.ms.get(target, (None, None))
        if fast is None or slow is None:
            return None
        return fast < slow


def load_lessons(path: Path = LESSONS_FILE) -> list[Lesson]:
    doc = tomllib.loads(path.read_text())
    lessons = []
    for raw in doc["lesson"]:
        lesson = Lesson(**raw)
        effect = get_effect(lesson.effect)
        effect.parse_variant(lesson.faster)
        effect.parse_variant(lesson.slower)   # a renamed variant fails loudly here, not in the review
        lessons.append(lesson)
    return lessons


def guess_overrides(target) -> list[tuple[str, float, dict[str, Any]]]:
    """(figure, factor, overrides): every figure the target files mark as a guess, moved on its own by each factor
    (a flip names the one figure that caused it); figures marked informational (the model reads none) are left
    alone. Integers stay integers (>= 1)."""
    flat = flat_target_config(target)
    out = []
    for name in target.guesses():
        value = flat.get(name)
        if name in target.informational or not isinstance(value, (int, float)) or isinstance(value, bool):
            continue                          # informational: kept for the record, read by nothing
        for factor in SENSITIVITY_FACTORS:
            moved = value * factor
            out.append((name, factor, {name: max(1, round(moved)) if isinstance(value, int) else moved}))
    return out


def _same(effect: str, variant: str) -> str:
    return variant


def sensitivity_jobs(lessons: Sequence[Lesson], target, size: str, canonical=_same) -> list[tuple]:
    """One job per distinct (effect, variant): the un-moved target first, then every guess moved.
    `canonical(effect, variant)` names variants that are the same schedule once (e.g. "fused" -> "default")."""
    overrides = [{}] + [o for _, _, o in guess_overrides(target)]
    jobs = []
    for lesson in lessons:
        for variant in (lesson.faster, lesson.slower):
            job = (lesson.effect, canonical(lesson.effect, variant), size, target.name, overrides)
            if job not in jobs:
                jobs.append(job)
    return jobs


def verdicts(lessons: Sequence[Lesson], totals: Mapping[tuple[str, str, str], float | None], target, size: str,
             sensitivity: Mapping[tuple[str, str], Sequence[float]], canonical=_same) -> list[LessonVerdict]:
    """totals: (effect, variant, target) -> effect total ms; sensitivity: (effect, variant) -> totals of its
    sensitivity job (un-moved first) on `target` at `size`."""
    moves = guess_overrides(target)
    targets = list(dict.fromkeys(t for _, _, t in totals))
    out = []
    for lesson in lessons:
        ms = {t: (totals.get((lesson.effect, lesson.faster, t)), totals.get((lesson.effect, lesson.slower, t)))
              for t in targets}
        fast = sensitivity.get((lesson.effect, canonical(lesson.effect, lesson.faster)))
        slow = sensitivity.get((lesson.effect, canonical(lesson.effect, lesson.slower)))
        flips = []
        if fast and slow:
            base = fast[0] < slow[0]
            for (name, factor, overrides), f_ms, s_ms in zip(moves, fast[1:], slow[1:]):
                if (f_ms < s_ms) != base:
                    flips.append(Flip(name, factor, f_ms, s_ms, overrides=overrides))
        out.append(LessonVerdict(lesson, ms, tuple(flips), target.name, len(moves) if fast and slow else 0))
    return out


def flip_jobs(found: Sequence[LessonVerdict], canonical=_same) -> list[tuple[str, str, list[dict[str, Any]]]]:
    """(effect, variant, [overrides, ...]): what re-times every flip at full size on the sweep's target, one job per
    distinct variant (emulated once, timed once per move)."""
    jobs: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for verdict in found:
        lesson = verdict.lesson
        for flip in verdict.flips:
            for variant in (lesson.faster, lesson.slower):
                moves = jobs.setdefault((lesson.effect, canonical(lesson.effect, variant)), [])
                if dict(flip.overrides) not in moves:
                    moves.append(dict(flip.overrides))
    return [(effect, variant, moves) for (effect, variant), moves in jobs.items()]


def confirm_flips(found: Sequence[LessonVerdict], jobs: Sequence[tuple], totals: Sequence[Sequence[float]],
                  canonical=_same) -> list[LessonVerdict]:
    """The verdicts with every flip's full-size ms filled in from flip_jobs' totals (in job order)."""
    by_move = {(effect, variant, repr(sorted(o.items()))): total
               for (effect, variant, moves), job_totals in zip(jobs, totals) for o, total in zip(moves, job_totals)}

    def full(lesson, variant, flip):
        return by_move.get((lesson.effect, canonical(lesson.effect, variant), repr(sorted(flip.overrides.items()))))
    return [replace(v, flips=tuple(replace(f, full_faster_ms=full(v.lesson, v.lesson.faster, f),
                                           full_slower_ms=full(v.lesson, v.lesson.slower, f)) for f in v.flips))
            for v in found]
