"""`gcnsim simulate --target hd5870`: the Evergreen emulator from the command line (functional result, executed
clause counts, no timing), --check against PoCL, runaways and bad input."""
from __future__ import annotations

import json

from gcnsim.paths import SHADERS_DIR

LAUNCHES = SHADERS_DIR / "launches"


def test_source_with_check_prints_counts_and_says_no_timing(run_cli):
    code, out, err = run_cli(["simulate", LAUNCHES / "lds.cl", "--launch", LAUNCHES / "lds.toml", "--target",
                              "hd5870", "--check"])
    assert code == 0, err
    assert "check vs PoCL: pass" in out and "no timing model for TeraScale yet" in out and "bundles" in out


def test_json_is_deterministic_and_has_no_gcn_fields(run_cli):
    argv = ["simulate", LAUNCHES / "copy.cl", "--launch", LAUNCHES / "copy.toml", "--target", "hd5870", "--json"]
    first, second = run_cli(argv), run_cli(argv)
    assert first[0] == 0 and first[1] == second[1]
    doc = json.loads(first[1])
    assert doc["executed"]["bundles"] > 0 and doc["check"] == "skipped" and "vgprs" not in doc
    assert doc["gprs_128bit"] > 0 and "target_config" in doc and "timing" in doc


def test_effect_pass_checks_against_pocl(run_cli):
    code, out, err = run_cli(["simulate", "rain:spawn", "--size", "small", "--target", "hd5870", "--check",
                              "--json"])
    assert code == 0, err
    doc = json.loads(out)
    assert [p["pass"] for p in doc["passes"]] == ["spawn"] and doc["passes"][0]["check"] == "pass"


def test_runaway_is_exit_1_and_bad_options_exit_2(run_cli):
    code, _, err = run_cli(["simulate", LAUNCHES / "spin.cl", "--launch", LAUNCHES / "spin.toml", "--target",
                            "hd5870", "--max-instructions", "5000"])
    assert code == 1 and "runaway" in err and "Traceback" not in err
    code, _, err = run_cli(["simulate", LAUNCHES / "copy.cl", "--launch", LAUNCHES / "copy.toml", "--target",
                            "hd5870", "--timeline", "/tmp/x.png"])
    assert code == 2 and "timing model" in err


def test_launch_not_matching_the_kernel_is_exit_2(run_cli, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text((LAUNCHES / "copy.toml").read_text().replace('dtype = "float32"\nvalue', 'dtype = "int32"\nvalue'))
    code, _, err = run_cli(["simulate", LAUNCHES / "copy.cl", "--launch", bad, "--target", "hd5870"])
    assert code == 2 and "args[2] (scale" in err and "Traceback" not in err
