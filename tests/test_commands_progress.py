"""Progress a CI log can read (gcnsim/commands/progress.py): off a terminal, a line with done and remaining every
few seconds and at the end; --quiet silences it. Before, a non-terminal got nothing for the whole run."""
from __future__ import annotations

import io

from gcnsim.commands import progress


def test_lines_every_interval_and_at_the_end():
    now = [0.0]
    out = io.StringIO()
    update = progress._lines("gate effects", clock=lambda: now[0], stream=out)
    for done in range(11):
        now[0] = done * 1.5                 # a step every 1.5 s: lines at 0, 6, 12 s and the end (15 s)
        update(done, 10)
    lines = out.getvalue().splitlines()
    assert lines[0] == "gate effects: 0/10 done, 10 remaining (0%), 0 s"
    assert lines[-1] == "gate effects: 10/10 done, 0 remaining (100%), 15 s"
    assert len(lines) == 4


def test_counter_off_a_terminal_is_not_silent(monkeypatch):
    monkeypatch.setattr(progress, "QUIET", False)
    assert progress.counter("x") is not None          # pytest's stderr is not a terminal
    monkeypatch.setattr(progress, "QUIET", True)
    assert progress.counter("x") is None


def test_quiet_flag_on_every_command(run_cli):
    code, _, err = run_cli(["targets", "--quiet"])
    assert code == 0 and progress.QUIET
    run_cli(["targets"])
    assert not progress.QUIET


def test_a_long_job_still_gets_heartbeat_lines_and_none_after_the_end():
    import time as real_time
    out = io.StringIO()
    update = progress._lines("sweep", stream=out, heartbeat_s=0.05)
    update(0, 2)
    real_time.sleep(0.5)                     # nothing finishes: the timer repeats the counts
    beats = out.getvalue().splitlines()
    assert len(beats) >= 2 and all(l.startswith("sweep: 0/2 done, 2 remaining") for l in beats)
    update(2, 2)
    ended = len(out.getvalue().splitlines())
    real_time.sleep(0.2)
    assert len(out.getvalue().splitlines()) == ended and out.getvalue().splitlines()[-1].startswith("sweep: 2/2")
