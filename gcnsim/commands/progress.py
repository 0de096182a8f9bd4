"""Progress of long work on stderr: a tqdm bar on a terminal; otherwise (a CI log) a plain line every few seconds
with what is done and what remains (also while one long job runs: a line every HEARTBEAT_S), and one at the end. `--quiet` (every command) silences both."""
from __future__ import annotations

import sys
import threading
import time

QUIET = False          # set from --quiet by cli.main
LINE_INTERVAL_S = 5.0  # a CI log gets a line at most this often (and the first and the last)
HEARTBEAT_S = 30.0     # ... and at least this often while a job runs long (the same counts, the time moved on)


def counter(description: str):
    """A callback(done, total) reporting progress, or None when --quiet."""
    if QUIET:
        return None
    if sys.stderr.isatty():
        return _bar(description)
    return _lines(description)


def _bar(description: str):
    from tqdm import tqdm
    state = {}

    def update(done: int, total: int) -> None:
        bar = state.get("bar")
        if bar is None:
            bar = state["bar"] = tqdm(total=total, desc=description, file=sys.stderr, leave=False)
        bar.n = done
        bar.refresh()
        if done >= total:
            bar.close()
    return update


def _lines(description: str, clock=time.monotonic, stream=None, heartbeat_s: float | None = HEARTBEAT_S):
    """Plain lines: on progress at most every LINE_INTERVAL_S, and (a daemon timer) every `heartbeat_s` while
    nothing finishes, so a CI log never goes quiet for long; none after the last job."""
    state = {"start": None, "last": None, "done": 0, "total": 0, "timer": None}
    lock = threading.Lock()

    def line(done: int, total: int, now: float) -> None:
        percent = 100.0 * done / total if total else 100.0
        print(f"{description}: {done}/{total} done, {max(total - done, 0)} remaining ({percent:.0f}%), "
              f"{now - state['start']:.0f} s", file=stream or sys.stderr, flush=True)

    def beat() -> None:
        with lock:
            if state["done"] < state["total"]:
                line(state["done"], state["total"], clock())
                arm()

    def arm() -> None:
        if heartbeat_s:
            timer = state["timer"] = threading.Timer(heartbeat_s, beat)
            timer.daemon = True
            timer.start()

    def update(done: int, total: int) -> None:
        with lock:
            now = clock()
            if state["start"] is None:
                state["start"] = now
            state["done"], state["total"] = done, total
            if state["timer"] is not None:
                state["timer"].cancel()
                state["timer"] = None
            finished = done >= total
            if not finished:
                arm()
            if state["last"] is not None and not finished and now - state["last"] < LINE_INTERVAL_S:
                return
            state["last"] = now
            line(done, total, now)
    return update
