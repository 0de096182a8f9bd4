"""The review's own work items beside the pipeline's measurements: an effect's PoCL run with its reference check
and images (cached by workload like every measurement, the PNGs with it), and how the review groups and orders
its jobs on the executor (gcnsim.pipeline.cached.run_plans)."""
from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from effects.runner import run_effect

from ..paths import cache_dir
from ..pipeline import cached, result_cache


@dataclass(frozen=True)
class PoclRun:
    """One effect run on PoCL and checked pass by pass against its numpy reference; its PNGs as written."""
    effect: str
    variant: str
    size: str
    reference_check: str                     # "pass" when every pass is within its tolerance, else "fail"
    passes: tuple[tuple[str, bool], ...]     # (pass name, within tolerance)
    outputs: tuple[Path, ...]


def images_job(job: tuple) -> list[PoclRun]:
    """(EffectRef, folder): the effect on PoCL, checked, its images written to the folder (runs in a worker)."""
    effect, folder = job
    result = run_effect(effect.effect, effect.variant, effect.size, out_dir=folder)
    return [PoclRun(result.effect, result.variant, result.size, result.reference_check,
                    tuple((p.name, bool(p.passed)) for p in result.passes), tuple(Path(p) for p in result.outputs))]


def _stored_images(key: str) -> Path:
    return cache_dir() / cached.WORKLOADS / "images" / key


def plan_images(refs: Sequence, out_dir: Path) -> cached.Plan:
    """The PoCL run of each EffectRef, images under out_dir/images/<effect>/: from the cache (its PNGs copied
    there) when nothing it depends on changed."""
    folders = {ref: out_dir / "images" / ref.effect for ref in refs}

    def keys_of(ref):
        return [result_cache.workload_key("images", ref, None)], [ref]

    def decode(doc):
        try:
            folder = folders[_ref_of(doc)]
            stored = _stored_images(doc["key"])
            folder.mkdir(parents=True, exist_ok=True)
            outputs = []
            for name in doc["files"]:
                shutil.copyfile(stored / name, folder / name)
                outputs.append(folder / name)
        except (KeyError, TypeError, OSError):
            return None
        return PoclRun(doc["effect"], doc["variant"], doc["size"], doc["reference_check"],
                       tuple((str(n), bool(p)) for n, p in doc["passes"]), tuple(outputs))

    def encode(run: PoclRun):
        ref = next(r for r in refs if (r.effect, r.size) == (run.effect, run.size))
        key = result_cache.workload_key("images", ref, None)
        stored = _stored_images(key)
        try:
            stored.mkdir(parents=True, exist_ok=True)
            for path in run.outputs:
                shutil.copyfile(path, stored / Path(path).name)
        except OSError:
            return None                       # a read-only cache only costs speed
        return {"key": key, "effect": run.effect, "variant": ref.variant, "size": run.size,
                "reference_check": run.reference_check, "passes": [list(p) for p in run.passes],
                "files": [Path(p).name for p in run.outputs]}

    def _ref_of(doc):
        return next(r for r in refs if (r.effect, r.variant, r.size) == (doc["effect"], doc["variant"], doc["size"]))

    return cached.plan(list(refs), keys_of, decode, lambda ref, _: (images_job, (ref, folders[ref])), encode)


def same_variant(item: tuple) -> tuple:
    """run_plans' group: every work item of one (effect, variant, size) runs in one worker, one after another
    (the PoCL run first: its inputs and the emulated traces are then reused by the measurements)."""
    ref = item[1][0]
    return (ref.effect, ref.variant, ref.size)


def costliest_first(items: list[tuple]) -> tuple:
    """run_plans' order: full-size work before small, then the groups with the most work items, then by name
    (deterministic; only the schedule depends on it)."""
    ref = items[0][1][0]
    return (ref.size != "full", -len(items), ref.effect, ref.variant)
