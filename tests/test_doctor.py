"""`gcnsim doctor` on this machine (everything installed by make setup), and what it says when a tool is missing."""
from __future__ import annotations

import json

import pytest

from gcnsim.commands import doctor

COMPONENTS = ("clang-16 (amdgcn)", "clang-16 (r600)", "libclc", "glslangValidator", "spirv-val", "spirv-cross",
              "python vulkan", "PoCL", "RADV null device (bonaire)", "RADV null device (tahiti)")


@pytest.mark.toolchain
def test_doctor_on_this_machine(run_cli):
    code, out, err = run_cli(["doctor"])
    assert code == 0, out + err
    for component in COMPONENTS:
        line = next(l for l in out.splitlines() if component in l)
        assert line.startswith("ok"), line
    assert "Null hardware (RADV BONAIRE)" in out and "16.0.6" in out
    assert "all required components work" in out


@pytest.mark.toolchain
def test_doctor_json_checks_every_radv_family(run_cli):
    code, out, _ = run_cli(["doctor", "--json"])
    doc = json.loads(out)
    assert code == 0 and doc["ok"] is True and {"version", "toolchain"} <= set(doc)
    radv = [c["component"] for c in doc["checks"] if c["component"].startswith("RADV")]
    assert len(radv) == len(doctor.radv_families()) >= 5


def test_missing_tool_gets_the_exact_fix(monkeypatch):
    check = doctor.check_tool("glslangValidator-missing", ["--version"], r"(\S+)", "glslang-tools")
    assert not check.ok and check.fix == "apt-get install glslang-tools"


def test_missing_required_component_exits_1(monkeypatch, run_cli):
    broken = doctor.Check("clang-16 (amdgcn)", False, "clang-16 not found", "apt-get install clang-16")
    monkeypatch.setattr(doctor, "run_checks", lambda: [broken])
    code, out, _ = run_cli(["doctor"])
    assert code == 1 and "MISSING" in out and "fix: apt-get install clang-16" in out
