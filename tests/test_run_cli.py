"""`gcnsim run` and `gcnsim effects`: the JSON contract, exit codes for bad input (2) and a failed check (1)."""
from __future__ import annotations

import json

import pytest

import effects.registry as registry
import effects.runner as runner
from test_effects_framework import KERNELS, _toy_effect

pytestmark = pytest.mark.pocl


@pytest.fixture(scope="module")
def pom_json(tmp_path_factory):
    from conftest import _run_cli
    out = tmp_path_factory.mktemp("run")
    code, stdout, stderr = _run_cli(["run", "pom", "--size", "small", "--variant", "loop", "--out", out, "--json"])
    return code, stdout, stderr, out


def test_run_json_contract(pom_json):
    code, stdout, stderr, out = pom_json
    assert code == 0, stderr
    doc = json.loads(stdout)
    for key in ("version", "model", "toolchain", "effect", "variant", "reference_check", "passes", "outputs"):
        assert key in doc
    assert doc["effect"] == "pom" and doc["variant"] == "loop" and doc["reference_check"] == "pass"
    (p,) = doc["passes"]
    assert {"name", "launch", "max_abs_err", "max_rel_err", "tolerance", "reference_check"} <= set(p)
    assert p["launch"]["kernel"] == "pom" and p["launch"]["global"] == [256, 144]
    assert [a["type"] for a in p["launch"]["args"]][:2] == ["image", "buffer"]
    assert all(path.startswith(str(out)) for path in doc["outputs"]) and len(doc["outputs"]) == 2


@pytest.mark.parametrize("argv, message", [
    (["run", "nosuch"], "unknown effect 'nosuch'"),
    (["run", "fog", "--variant", "fused+nope"], "unknown variant 'nope'"),
    (["run", "fog", "--variant", "fused+split"], "alternatives"),
    (["run", "pom", "--size", "huge"], "unknown size 'huge'"),
])
def test_bad_input_exits_2(run_cli, argv, message):
    code, stdout, stderr = run_cli(argv + ["--json"])
    assert code == 2 and message in stderr and stdout == ""


def test_unwritable_out_exits_2(run_cli, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code, _, stderr = run_cli(["run", "pom", "--size", "small", "--out", blocker / "sub"])
    assert code == 2 and "--out" in stderr


def test_reference_mismatch_exits_1(run_cli, tmp_path, monkeypatch):
    path = tmp_path / "toy.cl"
    path.write_text(KERNELS)
    toy = _toy_effect(path, wrong_reference=True)
    monkeypatch.setattr(registry, "get_effect", lambda name: toy)
    monkeypatch.setattr(runner, "get_effect", lambda name: toy)
    code, stdout, _ = run_cli(["run", "toy", "--size", "small", "--out", tmp_path / "o", "--json"])
    assert code == 1 and json.loads(stdout)["reference_check"] == "fail"


def test_effects_listing(run_cli):
    code, stdout, _ = run_cli(["effects", "--json"])
    assert code == 0
    rows = {row["effect"]: row for row in json.loads(stdout)["effects"]}
    assert {"fused", "split", "slices64", "slices128", "pcf16", "esm", "default"} <= set(rows["fog"]["variants"])
    assert {"loop", "unroll4", "unroll-full", "default"} <= set(rows["pom"]["variants"])
    assert "accumulate" in rows["fog"]["passes"] and rows["pom"]["passes"] == ["pom"]
    code, text, _ = run_cli(["effects"])
    assert code == 0 and "fog:" in text and "unroll-full" in text


def test_run_json_is_deterministic(run_cli, tmp_path, monkeypatch):
    path = tmp_path / "toy.cl"
    path.write_text(KERNELS)
    toy = _toy_effect(path)
    monkeypatch.setattr(registry, "get_effect", lambda name: toy)
    monkeypatch.setattr(runner, "get_effect", lambda name: toy)
    first = run_cli(["run", "toy", "--size", "small", "--out", tmp_path / "o", "--json"])
    second = run_cli(["run", "toy", "--size", "small", "--out", tmp_path / "o", "--json"])
    assert first[0] == 0 and first[1] == second[1]
    code, text, _ = run_cli(["run", "toy", "--size", "small", "--out", tmp_path / "o"])
    assert code == 0 and "reference check pass" in text and "PoCL s" in text
