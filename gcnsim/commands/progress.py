"""A progress bar on stderr when it is a terminal; nothing otherwise (CI logs stay clean)."""
from __future__ import annotations

import sys


def counter(description: str):
    """A callback(done, total) drawing a tqdm bar, or None when stderr is not a terminal."""
    if not sys.stderr.isatty():
        return None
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
