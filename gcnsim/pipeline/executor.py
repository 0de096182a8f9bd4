"""One executor interface for the pipeline's many-job work (compare, gate, report, sensitivity sweeps).

`executor.map(fn, jobs, progress=...)` runs `fn(job)` for every job and returns one outcome per job in job order
(the key of a job is its index), identical whatever the backend: the result of `fn`, or a `JobError` naming the
job's inputs when `fn` raised. A failing job never stops the others. `executor.results(...)` is `map` that, once
every job ran, re-raises the first failed job's error (in job order), as serial code would. `progress(done, total)`
is called once before the first job (done = 0) and after each finished job.

A backend is one small class: `_run(fn, jobs)` yields `run_job(fn, index, job)` for every job, in any order. Serial
and a process pool are here; a distributed backend is the same few lines, e.g. with Dask:

    class DaskExecutor(Executor):
        def __init__(self, client): self.client = client
        def _run(self, fn, jobs):
            futures = self.client.map(run_job, [fn] * len(jobs), range(len(jobs)), jobs, pure=False)
            for future in distributed.as_completed(futures):
                yield future.result()

`fn` and the jobs must be picklable for the process and distributed backends (module-level functions, plain
records).
"""
from __future__ import annotations

import multiprocessing
import os
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Iterator, Sequence

Progress = Callable[[int, int], None]


class RemoteTraceback(Exception):
    """The traceback of a job's error as text (attached as the cause when the error is re-raised)."""


@dataclass(frozen=True)
class JobError:
    """A job whose function raised: which job, its inputs, the error and where it was raised."""
    index: int
    job: Any
    error: BaseException
    traceback: str

    def describe(self) -> str:
        return f"job {self.index} {self.job!r}: {type(self.error).__name__}: {self.error}"

    def reraise(self):
        if self.error.__traceback__ is not None:   # raised in this process: the original traceback is intact
            raise self.error
        raise self.error from RemoteTraceback(self.traceback)


def run_job(fn: Callable[[Any], Any], index: int, job: Any) -> tuple[int, Any]:
    """(index, fn(job)) or (index, JobError): what every backend runs for one job, wherever it runs."""
    try:
        return index, fn(job)
    except Exception as err:  # noqa: BLE001 - reported per job, with its inputs; the caller decides
        return index, JobError(index, job, err, traceback.format_exc())


class Executor:
    """Runs a function over jobs; subclasses only say where (`_run`)."""
    name = "executor"

    def _run(self, fn: Callable[[Any], Any], jobs: Sequence[Any]) -> Iterable[tuple[int, Any]]:
        raise NotImplementedError

    def map(self, fn: Callable[[Any], Any], jobs: Iterable[Any], *, progress: Progress | None = None) -> list[Any]:
        """One outcome per job, in job order: fn(job), or a JobError when it raised."""
        jobs = list(jobs)
        outcomes: list[Any] = [None] * len(jobs)
        if progress and jobs:
            progress(0, len(jobs))          # the clock starts with the work, and a log says what is coming
        for done, (index, outcome) in enumerate(self._run(fn, jobs), start=1):
            outcomes[index] = outcome
            if progress:
                progress(done, len(jobs))
        return outcomes

    def results(self, fn: Callable[[Any], Any], jobs: Iterable[Any], *,
                progress: Progress | None = None) -> list[Any]:
        """map, then the first failed job's error (in job order) is raised; else the results in job order."""
        outcomes = self.map(fn, jobs, progress=progress)
        for outcome in outcomes:
            if isinstance(outcome, JobError):
                outcome.reraise()
        return outcomes


class SerialExecutor(Executor):
    """In this process, one job after another."""
    name = "serial"

    def _run(self, fn, jobs) -> Iterator[tuple[int, Any]]:
        for index, job in enumerate(jobs):
            yield run_job(fn, index, job)


class ProcessExecutor(Executor):
    """A local process pool. `start_method` "spawn" (the default) gives every worker fresh state (its own PoCL
    context); "fork" starts faster where the parent holds no such state. Used as a context manager, the pool (and
    what its workers loaded: numba's compiled core, PoCL) lives across `map` calls; otherwise each call starts
    its own."""
    name = "processes"

    def __init__(self, processes: int, start_method: str = "spawn"):
        self.processes = max(1, processes)
        self.start_method = start_method
        self._pool: ProcessPoolExecutor | None = None

    def _new_pool(self, jobs: int) -> ProcessPoolExecutor:
        context = multiprocessing.get_context(self.start_method)
        return ProcessPoolExecutor(max_workers=min(self.processes, jobs), mp_context=context)

    def __enter__(self) -> "ProcessExecutor":
        self._pool = self._new_pool(self.processes)
        return self

    def __exit__(self, *exc) -> None:
        pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)

    def _run(self, fn, jobs) -> Iterator[tuple[int, Any]]:
        if not jobs:
            return
        if self._pool is not None:
            yield from self._submit(self._pool, fn, jobs)
            return
        with self._new_pool(len(jobs)) as pool:
            yield from self._submit(pool, fn, jobs)

    @staticmethod
    def _submit(pool, fn, jobs) -> Iterator[tuple[int, Any]]:
        futures = [pool.submit(run_job, fn, index, job) for index, job in enumerate(jobs)]
        for future in as_completed(futures):
            yield future.result()


def local_executor(processes: int | None, jobs: int, start_method: str = "spawn") -> Executor:
    """Serial for one process or one job, else a process pool of `processes` (default: every core) workers."""
    processes = max(1, min(processes or os.cpu_count() or 1, jobs))
    return SerialExecutor() if processes == 1 else ProcessExecutor(processes, start_method)
