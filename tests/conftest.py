"""Shared test helpers. `run_cli(["occupancy", ...])` runs the command line in-process and returns
(exit_code, stdout, stderr)."""
from __future__ import annotations

import contextlib
import io

import pytest

import cli


def _run_cli(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli.main([str(a) for a in argv])
        except SystemExit as exc:  # argparse exits
            code = exc.code if isinstance(exc.code, int) else 2
    return code, out.getvalue(), err.getvalue()


@pytest.fixture
def run_cli():
    return _run_cli
