"""Effect measurements and effect totals through the workload cache (result_cache.workload_key): what the report
and the gate run. The cache is read and written in the calling process, before and after the executor runs: only
the missing work becomes jobs, so a run with nothing changed starts no worker (no PoCL, emulator or timing model).
Results come back in job order, equal field for field whether cached or just measured (exact JSON round trip).

    measured, use = measure_many_cached([(effect_ref, ["ps4", "xb1"])], processes=2)
    totals, use = totals_many_cached([(effect_ref, "ps4", [{}, {"l2.latency_cycles": 300}])], processes=2)

Several kinds of work share one executor (one pool, both cores busy to the end) as `Plan`s:

    plans = [plan_measurements(jobs_a), plan_totals(jobs_b)]
    run_plans(plans, executor)              # then plans[0].results(), plans[1].results()
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

from ..jsonout import to_jsonable
from ..targets import with_overrides
from . import result_cache
from .dispatch import target_of
from .executor import Executor, Progress, local_executor
from .measure import _measure_job, _totals_job
from .measurement import EffectMeasurement

WORKLOADS = "workloads"   # the cache folder (under gcnsim.paths.cache_dir()) of whole-workload results


@dataclass(frozen=True)
class CacheUse:
    """How many of the asked-for results came from the cache."""
    hits: int
    asked: int

    def __add__(self, other: "CacheUse") -> "CacheUse":
        return CacheUse(self.hits + other.hits, self.asked + other.asked)


class Plan:
    """Results looked up in the cache, the missing ones as (function, job) work items, and what to store."""

    def __init__(self, slots: list[list[Any]], work: list[tuple[Callable, tuple]], owners: list[int],
                 keys: list[list[str]], encode: Callable[[Any], Any]):
        self.slots, self.work, self.owners, self.keys, self.encode = slots, work, owners, keys, encode
        asked = sum(len(s) for s in slots)
        self.use = CacheUse(asked - sum(v is None for s in slots for v in s), asked)

    def finish(self, outcomes: Sequence[Any]) -> None:
        """Fill the missing slots with the work's outcomes (one list per work item, in its slots' order) and
        store each in the cache."""
        for index, outcome in zip(self.owners, outcomes):
            fresh = iter(outcome)
            for i, value in enumerate(self.slots[index]):
                if value is None:
                    self.slots[index][i] = value = next(fresh)
                    doc = self.encode(value)
                    if doc is not None:
                        result_cache.store_document(self.keys[index][i], doc, WORKLOADS)

    def results(self) -> list[list[Any]]:
        return self.slots


def _as_list(targets) -> list:
    return [targets] if isinstance(targets, str) or not isinstance(targets, (list, tuple)) else list(targets)


def _measurement_key(effect, target, timing: bool, cu_sample: int | None) -> str:
    return result_cache.workload_key("measurement", effect, target, timing=timing, cu_sample=cu_sample)


def _total_key(effect, target, overrides: Mapping[str, Any]) -> str:
    return result_cache.workload_key("total", effect, with_overrides(target, dict(overrides)) if overrides else target)


def _decode_measurement(doc) -> EffectMeasurement | None:
    try:
        return None if doc is None else result_cache.measurement_from_dict(doc)
    except (KeyError, TypeError, ValueError):
        return None


def _decode_total(doc) -> float | None:
    value = doc.get("total_ms") if isinstance(doc, dict) else None
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else None


def plan(jobs: Sequence[Any], keys_of: Callable, decode: Callable, make_work: Callable, encode: Callable) -> Plan:
    """The generic plan: `keys_of(job)` -> (cache keys, items), one result per item; `decode(doc)` -> the result
    or None (a miss); `make_work(job, missing items)` -> the (function, job) work item computing them, in order;
    `encode(result)` -> the document stored."""
    slots, work, owners, keys = [], [], [], []
    for index, job in enumerate(jobs):
        job_keys, items = keys_of(job)
        found = [decode(result_cache.load_document(k, WORKLOADS)) for k in job_keys]
        slots.append(found)
        keys.append(job_keys)
        missing = [item for item, value in zip(items, found) if value is None]
        if missing:
            work.append(make_work(job, missing))
            owners.append(index)
    return Plan(slots, work, owners, keys, encode)


def plan_measurements(jobs: Sequence[tuple[Any, Any]], *, timing: bool = True,
                      cu_sample: int | None = None) -> Plan:
    """measure_many's jobs, (EffectRef, target or targets): one result per target; a job's missing targets stay
    one work item (one PoCL run and one emulation per distinct code)."""
    def keys_of(job):
        targets = _as_list(job[1])
        return [_measurement_key(job[0], target_of(t), timing, cu_sample) for t in targets], targets
    return plan(jobs, keys_of, _decode_measurement,
                 lambda job, missing: (_measure_job, (job[0], missing, timing, cu_sample)), to_jsonable)


def plan_totals(jobs: Sequence[tuple]) -> Plan:
    """totals_many's jobs, (EffectRef, target, [overrides, ...]): one total ms per set of overrides; a job's
    missing overrides stay one work item (one emulation)."""
    def keys_of(job):
        effect, target, overrides = job
        target = target_of(target)
        return [_total_key(effect, target, o) for o in overrides], list(overrides)
    return plan(jobs, keys_of, _decode_total,
                 lambda job, missing: (_totals_job, (job[0], target_of(job[1]), missing)),
                 lambda total: {"total_ms": total})


def call(items: Sequence[tuple[Callable, Any]]) -> list[Any]:
    """Work items, (function, job), one after another in one worker (they share its in-process memos: the
    passes' PoCL inputs, the emulated traces): what run_plans maps over."""
    return [fn(job) for fn, job in items]


def run_plans(plans: Sequence[Plan], executor: Executor | None = None, *, processes: int | None = None,
              progress: Progress | None = None, group: Callable[[tuple], Any] | None = None,
              order: Callable[[list[tuple]], Any] | None = None) -> None:
    """Every plan's missing work on one executor, then every plan finished. `group(item)`: items with the same
    key run as one job, in plan order (e.g. everything of one effect variant: emulated once); `order(items)`: a
    sort key of the jobs (e.g. the costliest first, so no core idles at the end). The results depend on
    neither."""
    jobs: dict[Any, list[tuple[Plan, int, tuple]]] = {}
    for p_index, plan in enumerate(plans):
        for i, item in enumerate(plan.work):
            key = group(item) if group else (p_index, i)
            jobs.setdefault(key, []).append((plan, i, item))
    batches = list(jobs.values())
    if order is not None:
        batches.sort(key=lambda batch: order([item for _, _, item in batch]))
    executor = executor or local_executor(processes, len(batches))
    outcomes = executor.results(call, [[item for _, _, item in batch] for batch in batches], progress=progress)
    by_plan: dict[int, list] = {id(p): [None] * len(p.work) for p in plans}
    for batch, results in zip(batches, outcomes):
        for (plan, i, _), outcome in zip(batch, results):
            by_plan[id(plan)][i] = outcome
    for plan in plans:
        plan.finish(by_plan[id(plan)])


def measure_many_cached(jobs: Sequence[tuple[Any, Any]], *, timing: bool = True, processes: int | None = None,
                        progress: Progress | None = None, cu_sample: int | None = None,
                        executor: Executor | None = None) -> tuple[list[EffectMeasurement], CacheUse]:
    """measure_many (gcnsim.pipeline.measure), flattened in job order, with each (effect, target) from the cache
    when there."""
    plan = plan_measurements(jobs, timing=timing, cu_sample=cu_sample)
    run_plans([plan], executor, processes=processes, progress=progress)
    return [m for group in plan.results() for m in group], plan.use


def totals_many_cached(jobs: Sequence[tuple], *, processes: int | None = None, progress: Progress | None = None,
                       executor: Executor | None = None) -> tuple[list[list[float]], CacheUse]:
    """totals_many with each total from the cache when there."""
    plan = plan_totals(jobs)
    run_plans([plan], executor, processes=processes, progress=progress)
    return plan.results(), plan.use
