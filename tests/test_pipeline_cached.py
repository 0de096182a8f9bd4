"""gcnsim.pipeline.cached: work is looked up in the workload cache first, only the missing items run (grouped
and ordered as asked, results in job order whatever the schedule), and what ran is stored for the next run."""
from __future__ import annotations

import json

import pytest

from gcnsim.pipeline import cached, result_cache
from gcnsim.pipeline.executor import ProcessExecutor, SerialExecutor

CALLS = []


def double_all(job):
    """A work item: (name, values) -> every value doubled (module level: picklable for the process pool)."""
    name, values = job
    CALLS.append(name)
    return [2 * v for v in values]


def _plan(jobs):
    def keys_of(job):
        name, values = job
        return [f"{name}-{v}" for v in values], list(values)

    def decode(doc):
        return doc.get("value") if isinstance(doc, dict) else None
    return cached.plan(jobs, keys_of, decode, lambda job, missing: (double_all, (job[0], missing)),
                       lambda value: {"value": value})


@pytest.fixture(autouse=True)
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("GCNSIM_CACHE_DIR", str(tmp_path / "cache"))
    CALLS.clear()
    return tmp_path / "cache"


@pytest.mark.parametrize("executor", [SerialExecutor(), ProcessExecutor(2)], ids=["serial", "processes"])
def test_second_run_is_all_hits_and_equal(executor):
    jobs = [("a", [1, 2]), ("b", [3])]
    first = _plan(jobs)
    assert first.use == cached.CacheUse(0, 3) and len(first.work) == 2
    cached.run_plans([first], executor)
    assert first.results() == [[2, 4], [6]]
    second = _plan(jobs)
    assert second.use == cached.CacheUse(3, 3) and second.work == []
    cached.run_plans([second], executor)             # nothing to run: no worker needed
    assert second.results() == first.results()


def test_only_missing_items_run_and_fill_their_own_slots():
    cached.run_plans([_plan([("a", [2])])], SerialExecutor())
    CALLS.clear()
    plan = _plan([("a", [1, 2, 3])])
    assert plan.use == cached.CacheUse(1, 3) and plan.work[0][1] == ("a", [1, 3])
    cached.run_plans([plan], SerialExecutor())
    assert plan.results() == [[2, 4, 6]] and CALLS == ["a"]


def test_groups_run_together_in_plan_order_and_order_only_schedules():
    seen = []

    class Recording(SerialExecutor):
        def _run(self, fn, jobs):
            seen.extend(jobs)
            return super()._run(fn, jobs)
    p1, p2 = _plan([("x", [1]), ("y", [2])]), _plan([("x", [5])])
    cached.run_plans([p1, p2], Recording(), group=lambda item: item[1][0], order=lambda items: -len(items))
    assert [[job[1][0] for job in batch] for batch in seen] == [["x", "x"], ["y"]]   # the bigger group first
    assert p1.results() == [[2], [4]] and p2.results() == [[10]]


def test_a_corrupt_or_foreign_entry_is_a_miss(cache):
    plan = _plan([("a", [1])])
    cached.run_plans([plan], SerialExecutor())
    for path in (cache / cached.WORKLOADS).rglob("*.json"):
        path.write_text("{not json")
    again = _plan([("a", [1])])
    assert again.use.hits == 0
    cached.run_plans([again], SerialExecutor())
    assert again.results() == [[2]]
    assert [json.loads(p.read_text()) for p in (cache / cached.WORKLOADS).rglob("*.json")] == [{"value": 2}]


def test_workload_keys_differ_by_figure_and_options():
    from gcnsim.pipeline.workload import EffectRef
    from gcnsim.targets import load_target, with_overrides
    ref = EffectRef("fog", "default", "small", double_all)
    ps4 = load_target("ps4")
    key = result_cache.workload_key("measurement", ref, ps4, cu_sample=None)
    assert key == result_cache.workload_key("measurement", ref, ps4, cu_sample=None)
    moved = with_overrides(ps4, {"l2.latency_cycles": ps4.l2.latency_cycles * 2})
    others = [result_cache.workload_key("measurement", ref, moved, cu_sample=None),
              result_cache.workload_key("measurement", ref, ps4, cu_sample=2),
              result_cache.workload_key("total", ref, ps4, cu_sample=None),
              result_cache.workload_key("measurement", EffectRef("fog", "split", "small", double_all), ps4,
                                        cu_sample=None),
              result_cache.workload_key("images", ref, None)]
    assert len({key, *others}) == 6


@pytest.mark.toolchain
def test_an_effect_measures_byte_identical_cached_fresh_serial_or_pooled(tmp_path, monkeypatch):
    """The report's promise: the same JSON whether a result was just measured in this process, read back from
    the workload cache, or measured in a worker process."""
    from effects.runner import effect_ref
    from gcnsim.jsonout import to_jsonable
    jobs = [(effect_ref("pom", "default", "small"), ["ps4"])]
    fresh, use = cached.measure_many_cached(jobs, processes=1)
    again, reuse = cached.measure_many_cached(jobs, processes=1)
    assert use == cached.CacheUse(0, 1) and reuse == cached.CacheUse(1, 1)
    monkeypatch.setenv("GCNSIM_CACHE_DIR", str(tmp_path / "other"))   # an empty cache: measured again, in a worker
    with ProcessExecutor(2) as pool:
        pooled, _ = cached.measure_many_cached(jobs, executor=pool)
    texts = [json.dumps(to_jsonable(m)) for m in (fresh, again, pooled)]
    assert texts[0] == texts[1] == texts[2] and fresh[0].total_ms > 0
