"""Effect discovery: every module `effects/<name>.py` that defines `EFFECT` (an effects.base.Effect) at its top level
is an effect; every other module (base, runner, scene helpers, ...) is framework. Adding an effect is adding one
module, adding a helper is adding one module: nothing here lists either. Discovery reads each module's syntax tree
(no import), so listing the effects stays cheap and a helper never needs registering."""
from __future__ import annotations

import ast
import functools
import importlib
import pkgutil
from pathlib import Path

from gcnsim.errors import BadInput, GcnsimError

from .base import Effect

_PACKAGE_DIR = Path(__file__).resolve().parent


def defines_effect(path: Path) -> bool:
    """True when the module at `path` assigns `EFFECT` at its top level (`EFFECT = ...` or `EFFECT: T = ...`)."""
    return _defines_effect(path, path.stat().st_mtime_ns)


@functools.lru_cache(maxsize=None)
def _defines_effect(path: Path, mtime_ns: int) -> bool:
    try:
        tree = ast.parse(path.read_bytes(), filename=str(path))
    except SyntaxError:
        return True        # a broken effect module must fail loudly when loaded, not vanish from the list
    for node in tree.body:
        targets = node.targets if isinstance(node, ast.Assign) else [node.target] if isinstance(
            node, ast.AnnAssign) else []
        if any(isinstance(t, ast.Name) and t.id == "EFFECT" for t in targets):
            return True
    return False


def effect_names(package_dir: Path = _PACKAGE_DIR) -> list[str]:
    """Names of the modules in `package_dir` that define EFFECT, sorted."""
    names = (m.name for m in pkgutil.iter_modules([str(package_dir)]) if not m.ispkg)
    return sorted(n for n in names if not n.startswith("_") and defines_effect(package_dir / f"{n}.py"))


def _load(name: str) -> Effect:
    try:
        module = importlib.import_module(f"effects.{name}")
    except Exception as err:  # a broken effect module is an internal error naming the module, not a traceback
        raise GcnsimError(f"effects/{name}.py failed to import: {type(err).__name__}: {err}") from err
    effect = getattr(module, "EFFECT", None)
    if not isinstance(effect, Effect) or effect.name != name:
        raise GcnsimError(f"effects/{name}.py: EFFECT must be an effects.base.Effect named '{name}'")
    return effect


def get_effect(name: str) -> Effect:
    """The effect called `name` (its module effects/<name>.py); unknown names -> BadInput listing the valid ones."""
    names = effect_names()
    if name not in names:
        raise BadInput(f"unknown effect '{name}'; effects: {', '.join(names) or 'none'}")
    return _load(name)


def list_effects() -> list[Effect]:
    """Every effect, sorted by name."""
    return [_load(n) for n in effect_names()]


def split_pass_ref(ref: str) -> tuple[str, str | None]:
    """'fog:accumulate' -> ('fog', 'accumulate'); 'fog' -> ('fog', None)."""
    effect, _, pass_name = ref.partition(":")
    return effect.strip(), (pass_name.strip() or None)
