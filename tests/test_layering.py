"""Layers import downward only (README "The pipeline", gcnsim/api.py). Walks every import of gcnsim/, effects/ and
cli.py with the AST: module-level and function-level `import`/`from ... import`, relative imports, and
`importlib.import_module`/`__import__` calls with a constant (or f-string-prefixed) module name. An import of a
higher layer fails the test naming the file, the line and both layers; so does a module no layer claims."""
from __future__ import annotations

import ast
from pathlib import Path

from gcnsim.paths import REPO_ROOT

# Lowest first. A module belongs to the first entry whose name equals it or is a package prefix of it.
LAYERS: list[tuple[str, tuple[str, ...]]] = [
    ("base", ("gcnsim.errors", "gcnsim.paths", "gcnsim.jsonout", "gcnsim")),
    ("targets", ("gcnsim.targets",)),
    ("compile/isa", ("gcnsim.compile", "gcnsim.isa")),
    ("occupancy", ("gcnsim.occupancy", "gcnsim.occupancy_vliw")),
    ("functional reference", ("gcnsim.pocl", "gcnsim.lavapipe", "gcnsim.lavapipe_worker", "gcnsim.lavapipe_sets",
                              "gcnsim.launch",
                              "gcnsim.launchfile", "gcnsim.launch_check", "gcnsim.shader_launch",
                              "gcnsim.shader_fields")),
    ("emu", ("gcnsim.emu", "gcnsim.emu_vliw")),
    ("timing", ("gcnsim.timing",)),
    ("pipeline", ("gcnsim.api", "gcnsim.pipeline")),
    ("workloads", ("effects",)),
    ("views", ("gcnsim.report",)),
    ("commands", ("gcnsim.commands", "cli")),
]
RANK = {name: i for i, (name, _) in enumerate(LAYERS)}
INTERNAL_ROOTS = ("gcnsim", "effects", "cli")


def layer_of(module: str) -> str | None:
    """The layer of a module; the bare package `gcnsim` (its __init__) is base, sub-packages are matched first."""
    best = None
    for name, prefixes in LAYERS:
        for prefix in prefixes:
            if module == prefix or (module.startswith(prefix + ".") and prefix != "gcnsim"):
                if best is None or len(prefix) > best[1]:
                    best = (name, len(prefix))
    return best[0] if best else None


def source_files(root: Path = REPO_ROOT) -> list[Path]:
    files = sorted((root / "gcnsim").rglob("*.py")) + sorted((root / "effects").rglob("*.py"))
    return files + [root / "cli.py"]


def module_name(path: Path, root: Path = REPO_ROOT) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_package(path: Path) -> bool:
    return path.name == "__init__.py"


def _resolve_relative(module: str, level: int, name: str | None, path: Path) -> str:
    package = module.split(".") if _is_package(path) else module.split(".")[:-1]
    base = package[:len(package) - (level - 1)] if level > 1 else package
    return ".".join(base + ([name] if name else []))


def _known(module: str, root: Path) -> bool:
    """Is `module` a module or package of this repository (so `from pkg import mod` names a module)?"""
    rel = Path(*module.split("."))
    return (root / rel.with_suffix(".py")).is_file() or (root / rel / "__init__.py").is_file()


def _string_import(call: ast.Call) -> str | None:
    func = call.func
    named = (isinstance(func, ast.Attribute) and func.attr == "import_module") or \
            (isinstance(func, ast.Name) and func.id in ("import_module", "__import__"))
    if not named or not call.args:
        return None
    arg = call.args[0]
    if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
        return arg.value
    if isinstance(arg, ast.JoinedStr) and arg.values and isinstance(arg.values[0], ast.Constant):
        return str(arg.values[0].value).rstrip(".")   # f"effects.{name}": at least the package before the {}
    return "<dynamic>"


def imports_of(path: Path, root: Path = REPO_ROOT) -> list[tuple[int, str]]:
    """(line, imported module) for every import in the file that names a module of this repository."""
    module = module_name(path, root)
    found: list[tuple[int, str]] = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = _resolve_relative(module, node.level, node.module, path) if node.level else node.module or ""
            for alias in node.names:  # `from gcnsim import api` imports the module gcnsim.api
                sub = f"{base}.{alias.name}"
                found.append((node.lineno, sub if _known(sub, root) else base))
        elif isinstance(node, ast.Call):
            target = _string_import(node)
            if target is not None:
                found.append((node.lineno, target))
    return sorted((line, name) for line, name in found
                  if name == "<dynamic>" or name.split(".")[0] in INTERNAL_ROOTS)


def test_every_module_has_a_layer():
    unclaimed = [str(p.relative_to(REPO_ROOT)) for p in source_files() if layer_of(module_name(p)) is None]
    assert not unclaimed, f"modules no layer claims (add them to LAYERS in {Path(__file__).name}): {unclaimed}"


def test_imports_go_downward_only():
    upward = []
    for path in source_files():
        own = layer_of(module_name(path))
        for line, imported in imports_of(path):
            rel = path.relative_to(REPO_ROOT)
            if imported == "<dynamic>":
                upward.append(f"{rel}:{line}: an import whose module name is not a constant: layer unknown")
                continue
            theirs = layer_of(imported)
            if theirs is None:
                upward.append(f"{rel}:{line}: imports {imported}, which no layer claims")
            elif RANK[theirs] > RANK[own]:
                upward.append(f"{rel}:{line}: {own} imports {imported} from the higher layer {theirs}")
    assert not upward, "upward imports (layers: " + " -> ".join(RANK) + "):\n" + "\n".join(upward)


def test_the_walker_sees_every_kind_of_import(tmp_path):
    """The check itself can fail: a view imported from the timing layer in each way is found, line by line."""
    for pkg in ("gcnsim", "gcnsim/timing", "gcnsim/report"):
        (tmp_path / pkg).mkdir(parents=True, exist_ok=True)
        (tmp_path / pkg / "__init__.py").write_text("")
    (tmp_path / "gcnsim" / "report" / "review.py").write_text("")
    bad = tmp_path / "gcnsim" / "timing" / "bad.py"
    bad.write_text(
        "import importlib\n"
        "from ..report import review\n"
        "def f():\n"
        "    import gcnsim.report.review\n"
        "    from gcnsim.report.review import x\n"
        "    importlib.import_module('gcnsim.report.review')\n"
        "    __import__(f'gcnsim.report.{name}')\n"
        "    from . import sibling\n")
    found = [(line, name, layer_of(name)) for line, name in imports_of(bad, tmp_path)]
    assert found == [(2, "gcnsim.report.review", "views"), (4, "gcnsim.report.review", "views"),
                     (5, "gcnsim.report.review", "views"), (6, "gcnsim.report.review", "views"),
                     (7, "gcnsim.report", "views"), (8, "gcnsim.timing", "timing")]
    assert module_name(bad, tmp_path) == "gcnsim.timing.bad" and layer_of("gcnsim.timing.bad") == "timing"
    assert layer_of("gcnsim") == "base" and layer_of("gcnsim.pipeline.executor") == "pipeline"
    assert layer_of("cli") == "commands" and layer_of("gcnsim.nowhere") is None
