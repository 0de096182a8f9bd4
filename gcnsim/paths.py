"""Where things are: the repository's shader sources and the compile/simulation cache."""
from __future__ import annotations

import os
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
SHADERS_DIR = REPO_ROOT / "shaders"
REPORTS_DIR = REPO_ROOT / "reports"


def cache_dir() -> Path:
    """Content-addressed cache root: $GCNSIM_CACHE_DIR, else $XDG_CACHE_HOME/gcnsim, else ~/.cache/gcnsim."""
    explicit = os.environ.get("GCNSIM_CACHE_DIR")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "gcnsim"
