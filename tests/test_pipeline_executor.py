"""The pipeline's executor interface: every backend returns the same outcomes in job order, reports a failing job
with its inputs while the other jobs go on, calls progress per finished job, and re-raises like serial code."""
from __future__ import annotations

import pickle

import pytest

from gcnsim.errors import BadInput, ToolchainError
from gcnsim.pipeline.executor import (JobError, ProcessExecutor, SerialExecutor, local_executor, run_job)


def square_or_fail(job):
    if job == 3:
        raise BadInput(f"job input {job} is bad")
    return job * job


BACKENDS = [SerialExecutor(), ProcessExecutor(2), ProcessExecutor(2, start_method="fork")]


@pytest.mark.parametrize("executor", BACKENDS, ids=lambda e: f"{e.name}")
def test_outcomes_in_job_order_with_the_failure_named(executor):
    seen = []
    outcomes = executor.map(square_or_fail, [5, 3, 1, 4], progress=lambda done, total: seen.append((done, total)))
    assert outcomes[0] == 25 and outcomes[2] == 1 and outcomes[3] == 16   # the others went on
    failure = outcomes[1]
    assert isinstance(failure, JobError) and failure.index == 1 and failure.job == 3
    assert isinstance(failure.error, BadInput) and "job input 3 is bad" in failure.describe()
    assert "square_or_fail" in failure.traceback
    assert seen == [(0, 4), (1, 4), (2, 4), (3, 4), (4, 4)]


@pytest.mark.parametrize("executor", BACKENDS, ids=lambda e: f"{e.name}")
def test_results_reraise_the_first_failure_with_its_type(executor):
    assert executor.results(square_or_fail, [1, 2]) == [1, 4]
    with pytest.raises(BadInput, match="job input 3 is bad"):
        executor.results(square_or_fail, [1, 3, 3])


def test_serial_and_processes_agree_and_empty_work_is_fine():
    jobs = list(range(12))
    assert SerialExecutor().map(square_or_fail, jobs)[:3] == ProcessExecutor(2).map(square_or_fail, jobs)[:3]
    assert ProcessExecutor(2).map(square_or_fail, []) == []


def test_local_executor_is_serial_for_one_process_or_one_job():
    assert isinstance(local_executor(1, 10), SerialExecutor)
    assert isinstance(local_executor(4, 1), SerialExecutor)
    assert isinstance(local_executor(2, 10), ProcessExecutor)


def test_errors_cross_process_boundaries_intact():
    for err in (ToolchainError("clang-16", "crashed"), BadInput("f.cl: line 3")):
        back = pickle.loads(pickle.dumps(err))
        assert type(back) is type(err) and str(back) == str(err) and back.__dict__ == err.__dict__
    index, outcome = run_job(square_or_fail, 7, 3)
    assert index == 7 and pickle.loads(pickle.dumps(outcome)).describe() == outcome.describe()
