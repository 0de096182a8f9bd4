"""numba, configured once for the compiled timing core. Its on-disk cache lives under the project's cache
directory, never in site-packages (which may be read-only), so every process and every worker reuses the compiled
core: cache_dir()/numba/<digest of the compiled modules' source>. numba only checks the file of a cached function,
not the files of the functions it calls nor the constants it froze, so the digest (over every module the compiled
functions call or take constants from) is what makes a change to units.py recompile core.run. No fastmath and no
parallel: the cycle loop must give byte-identical results run to run."""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

from ..paths import cache_dir


# the modules with compiled functions, and those whose constants they freeze (a new compiled module goes here)
COMPILED_MODULES = ("jit", "layout", "linecache", "units", "wave", "issue", "batch", "core", "placement", "schedule",
                    "costs", "result", "streams", "lds")


def _source_digest() -> str:
    h = hashlib.sha256()
    for name in COMPILED_MODULES:
        path = Path(__file__).parent / f"{name}.py"
        h.update(path.name.encode() + path.read_bytes())
    return h.hexdigest()[:16]


CACHE_DIR = cache_dir() / "numba" / _source_digest()
os.environ["NUMBA_CACHE_DIR"] = str(CACHE_DIR)

import numba  # noqa: E402

numba.config.CACHE_DIR = str(CACHE_DIR)      # also when numba was imported before this module


def njit(fn):
    """Compile `fn` in nopython mode with the on-disk cache (the only decorator the core uses). Without numba's
    reference-counting runtime (_nrt=False): the state arrays are owned by the caller for the whole run, so the
    compiled functions borrow them, and every call would otherwise incref and decref each of the state record's
    arrays (measured: about half of the loop's time). A compiled function therefore allocates nothing (no arrays,
    lists or sorted())."""
    return numba.njit(cache=True, _nrt=False)(fn)


def njit_inline(fn):
    """njit, inlined into every compiled caller (numba IR inlining). A call between compiled functions passes the
    state record flattened, every field of each of its ~70 arrays as one argument (~600 words per call, measured
    ~170 ns); the small and the per-instruction functions are therefore inlined and only the big, rarer pieces
    stay calls (issue.unit_op, valu_run, _wave_done, barriers, placement, fetch_delay). Inlining the
    whole tree into its two issue paths made the JIT warm-up several minutes."""
    return numba.njit(cache=True, _nrt=False, inline="always")(fn)
