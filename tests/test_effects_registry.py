"""effects.registry: an effect is a module that defines EFFECT at its top level; every other module is framework."""
from __future__ import annotations

import importlib
import pkgutil
import textwrap

import pytest

from effects import registry
from gcnsim.errors import BadInput


def _write(folder, name, text):
    (folder / f"{name}.py").write_text(textwrap.dedent(text))


def test_discovery_reads_top_level_effect_assignments(tmp_path):
    _write(tmp_path, "fogish", "from .base import Effect\nEFFECT = Effect(name='fogish')\n")
    _write(tmp_path, "typed", "EFFECT: 'Effect' = make()\n")
    _write(tmp_path, "helper", "def scene():\n    EFFECT = 1\n    return EFFECT\nOTHER = 2\n")   # not top level
    _write(tmp_path, "mentions", "'''uses EFFECT from the effects'''\nfrom .fog import EFFECT as FOG\n")
    _write(tmp_path, "_private", "EFFECT = None\n")
    _write(tmp_path, "broken", "EFFECT = (\n")           # listed: loading it must fail loudly, not hide it
    (tmp_path / "pkg").mkdir()
    _write(tmp_path / "pkg", "__init__", "EFFECT = None\n")
    assert registry.effect_names(tmp_path) == ["broken", "fogish", "typed"]


def test_new_helper_module_needs_no_registration(tmp_path):
    _write(tmp_path, "one", "EFFECT = 1\n")
    assert registry.effect_names(tmp_path) == ["one"]
    _write(tmp_path, "new_scene_helpers", "import numpy as np\nGRID = np.zeros(3)\n")
    assert registry.effect_names(tmp_path) == ["one"]
    _write(tmp_path, "new_scene_helpers", "EFFECT = 2\n")  # edited into an effect: seen (mtime is in the key)
    import os
    os.utime(tmp_path / "new_scene_helpers.py", ns=(1, 1))
    assert registry.effect_names(tmp_path) == ["new_scene_helpers", "one"]


def test_discovery_agrees_with_importing_every_module():
    """The repository's own modules: exactly those whose import yields an EFFECT are listed."""
    names = registry.effect_names()
    imported = []
    for module in pkgutil.iter_modules([str(registry._PACKAGE_DIR)]):
        if not module.name.startswith("_"):
            if getattr(importlib.import_module(f"effects.{module.name}"), "EFFECT", None) is not None:
                imported.append(module.name)
    assert names == sorted(imported) and len(names) >= 5
    assert "runner" not in names and "lessons" not in names
    assert [e.name for e in registry.list_effects()] == names


def test_unknown_effect_lists_the_valid_ones():
    with pytest.raises(BadInput, match=r"unknown effect 'nosuch'; effects: fog, gi"):
        registry.get_effect("nosuch")
    with pytest.raises(BadInput, match="unknown effect 'runner'"):
        registry.get_effect("runner")
