"""Every effect pass of the default variants, compiled for hd5870 and run on the Evergreen emulator at size small,
matches PoCL, except the passes where LLVM 16's r600 code itself is wrong (effects.vliw_coverage.KNOWN_MISCOMPILES):
those must still differ, so a fixed compiler or a changed emulator shows up here."""
from __future__ import annotations

import json

import pytest

from effects.vliw_coverage import KNOWN_MISCOMPILES


@pytest.mark.parametrize("effect", ["fog", "ssr", "pom", "rain", "gi"])
def test_effect_passes_match_pocl(run_cli, effect):
    code, out, err = run_cli(["simulate", effect, "--size", "small", "--target", "hd5870", "--check", "--json"])
    doc = json.loads(out)
    checks = {f"{effect}:{p['pass']}": p["check"] for p in doc["passes"]}
    expected = {name: "fail" if name in KNOWN_MISCOMPILES else "pass" for name in checks}
    assert checks == expected, err
    assert code == (1 if "fail" in expected.values() else 0)
    assert all(p["executed"]["bundles"] > 0 for p in doc["passes"])
