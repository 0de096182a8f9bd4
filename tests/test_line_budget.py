"""The line budget: every Python file of gcnsim/, effects/, cli.py and benchmarks/ has at most 500 lines and every
function (methods and nested functions included, from `def` to its last line) at most 60. A file or function over
budget is split at a concept boundary the docs name (never part_a/part_b), or listed in EXCEPTIONS — the one place
for them, at most 5, each with its reason. An exception that is back within budget must leave the list."""
from __future__ import annotations

import ast
from pathlib import Path

from gcnsim.paths import REPO_ROOT

MAX_FILE_LINES = 500
MAX_FUNCTION_LINES = 60
MAX_EXCEPTIONS = 5

# "path" (a file) or "path::function" -> why it is over budget for now.
EXCEPTIONS: dict[str, str] = {}


def source_files(root: Path = REPO_ROOT) -> list[Path]:
    files = [root / "cli.py"]
    for folder in ("gcnsim", "effects", "benchmarks"):
        files += sorted((root / folder).rglob("*.py"))
    return [f for f in files if f.is_file()]


def over_budget(path: Path, root: Path = REPO_ROOT) -> dict[str, int]:
    """{"path": lines} for a long file and {"path::function": lines} for each long function in it."""
    rel = path.relative_to(root).as_posix()
    text = path.read_text()
    found = {}
    lines = len(text.splitlines())
    if lines > MAX_FILE_LINES:
        found[rel] = lines
    for node in ast.walk(ast.parse(text, filename=rel)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            length = node.end_lineno - node.lineno + 1
            if length > MAX_FUNCTION_LINES:
                found[f"{rel}::{node.name}"] = length
    return found


def all_over_budget(root: Path = REPO_ROOT) -> dict[str, int]:
    found: dict[str, int] = {}
    for path in source_files(root):
        found.update(over_budget(path, root))
    return found


def test_files_and_functions_fit_the_budget():
    over = {name: n for name, n in all_over_budget().items() if name not in EXCEPTIONS}
    assert not over, (f"over the line budget ({MAX_FILE_LINES} lines per file, {MAX_FUNCTION_LINES} per function): "
                      + ", ".join(f"{name} ({n})" for name, n in sorted(over.items()))
                      + "; split at a concept boundary the docs name, or justify it in EXCEPTIONS "
                        f"({Path(__file__).name})")


def test_exceptions_are_few_justified_and_still_needed():
    assert len(EXCEPTIONS) <= MAX_EXCEPTIONS
    assert all(len(reason) > 20 for reason in EXCEPTIONS.values())
    stale = sorted(set(EXCEPTIONS) - set(all_over_budget()))
    assert not stale, f"back within the line budget, remove from EXCEPTIONS in {Path(__file__).name}: {stale}"


def test_the_check_finds_long_files_and_functions(tmp_path):
    body = "\n".join(f"    x{i} = {i}" for i in range(MAX_FUNCTION_LINES))
    long_function = f"def long():\n{body}\n"
    (tmp_path / "gcnsim").mkdir()
    path = tmp_path / "gcnsim" / "m.py"
    path.write_text("class C:\n    " + long_function.replace("\n", "\n    ") + "\n" * MAX_FILE_LINES)
    assert over_budget(path, tmp_path) == {"gcnsim/m.py": MAX_FUNCTION_LINES + 2 + MAX_FILE_LINES,
                                           "gcnsim/m.py::long": MAX_FUNCTION_LINES + 1}
    path.write_text(f"def short():\n" + "\n".join(f"    x{i} = {i}" for i in range(MAX_FUNCTION_LINES - 1)) + "\n")
    assert over_budget(path, tmp_path) == {}
