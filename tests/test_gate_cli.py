"""gcnsim gate end to end: a fresh baseline passes, halved times fail with exit 1, a broken baseline exits 2."""
import json

import pytest

from gcnsim.paths import SHADERS_DIR

pytestmark = pytest.mark.toolchain


@pytest.fixture(scope="module")
def gate_config(tmp_path_factory):
    folder = tmp_path_factory.mktemp("gate")
    config = folder / "GATE.toml"
    config.write_text(f"""
targets = ["ps4", "xb1"]
[[kernel]]
name = "copy"
source = "{SHADERS_DIR / 'launches' / 'copy.cl'}"
launch = "{SHADERS_DIR / 'launches' / 'copy.toml'}"
include_dirs = ["{SHADERS_DIR}"]
""")
    return config


@pytest.fixture(scope="module")
def baseline(gate_config, tmp_path_factory):
    import cli
    path = tmp_path_factory.mktemp("base") / "baseline.json"
    assert cli.main(["gate", "--baseline", str(path), "--update", "--config", str(gate_config), "--summary", ""]) == 0
    return path


def test_fresh_baseline_passes(run_cli, gate_config, baseline, tmp_path):
    summary = tmp_path / "summary.md"
    code, out, err = run_cli(["gate", "--baseline", baseline, "--config", gate_config, "--summary", summary])
    assert code == 0, err
    assert "gate PASSED: 2 passes" in out
    assert "PASSED" in summary.read_text()
    rows = json.loads(baseline.read_text())["rows"]
    assert {r["target"] for r in rows} == {"ps4", "xb1"} and all(r["time_ms"] > 0 for r in rows)


def test_halved_baseline_times_fail_with_a_readable_table(run_cli, gate_config, baseline, tmp_path):
    doc = json.loads(baseline.read_text())
    for row in doc["rows"]:
        row["time_ms"] /= 2
    halved = tmp_path / "halved.json"
    halved.write_text(json.dumps(doc))
    summary = tmp_path / "summary.md"
    code, out, err = run_cli(["gate", "--baseline", halved, "--config", gate_config, "--summary", summary])
    assert code == 1
    assert "Your change regressed" in out and "copy/default/copy/ps4" in out and "+100.0%" in out
    assert "REGRESSION" in out and "gate FAILED: 2 regression(s)" in err
    assert "| copy/default/copy/xb1" in summary.read_text()


def test_model_change_is_reported_apart(run_cli, gate_config, baseline, tmp_path):
    doc = json.loads(baseline.read_text())
    doc["model"] = "0.0-old"
    for row in doc["rows"]:
        row["time_ms"] /= 2
    older = tmp_path / "older.json"
    older.write_text(json.dumps(doc))
    code, out, _ = run_cli(["gate", "--baseline", older, "--config", gate_config, "--summary", ""])
    assert code == 1 and "Toolchain or model changed (timing model 0.0-old ->" in out
    code, out, _ = run_cli(["gate", "--baseline", older, "--config", gate_config, "--summary", "",
                            "--accept-toolchain"])
    assert code == 0 and "accepted" in out


@pytest.mark.parametrize("text", ["{broken", '{"rows": 3}', "[]"])
def test_broken_baseline_exits_2(run_cli, gate_config, tmp_path, text):
    broken = tmp_path / "broken.json"
    broken.write_text(text)
    code, out, err = run_cli(["gate", "--baseline", broken, "--config", gate_config])
    assert code == 2 and str(broken) in err and "Traceback" not in err and out == ""


def test_missing_baseline_and_bad_config_exit_2(run_cli, tmp_path, gate_config):
    code, _, err = run_cli(["gate", "--baseline", tmp_path / "none.json", "--config", gate_config])
    assert code == 2 and "--update" in err
    bad = tmp_path / "bad.toml"
    bad.write_text('[[kernel]]\nsource = "nope.cl"\nlaunch = "nope.toml"\n')
    code, _, err = run_cli(["gate", "--baseline", tmp_path / "b.json", "--update", "--config", bad])
    assert code == 2 and "kernel[0]: source" in err


def test_default_gate_set_on_an_effect(run_cli, tmp_path):
    path = tmp_path / "fx.json"
    code, out, err = run_cli(["gate", "--baseline", path, "--update", "--effects", "pom", "--targets", "ps4",
                              "--size", "small", "--jobs", "1"])
    assert code == 0, err
    rows = json.loads(path.read_text())["rows"]
    assert [(r["effect"], r["variant"], r["pass"], r["target"]) for r in rows] == [("pom", "default", "pom", "ps4")]
    code, out, err = run_cli(["gate", "--baseline", path, "--effects", "pom", "--targets", "ps4", "--size", "small",
                              "--jobs", "1", "--summary", ""])
    assert code == 0 and "PASSED" in out


# ---- a gate over the user's own GLSL shader --------------------------------------------------------------------
@pytest.fixture
def glsl_gate(tmp_path):
    shader = tmp_path / "alu_chain.comp"
    shader.write_text((SHADERS_DIR / "starter" / "alu_chain.comp").read_text())
    launch = tmp_path / "alu.toml"
    launch.write_text((SHADERS_DIR / "launches" / "glsl_alu_chain.toml").read_text())
    config = tmp_path / "GATE.toml"
    config.write_text('targets = ["ps4"]\n[[kernel]]\nname = "alu_chain"\nsource = "alu_chain.comp"\n'
                      'launch = "alu.toml"\ncompiler = "aco"\n')
    baseline = tmp_path / "b.json"
    import cli
    assert cli.main(["gate", "--baseline", str(baseline), "--update", "--config", str(config), "--quiet"]) == 0
    return shader, launch, config, baseline


def test_glsl_gate_fails_when_the_work_doubles(run_cli, glsl_gate, tmp_path):
    shader, _, config, baseline = glsl_gate
    code, out, err = run_cli(["gate", "--baseline", baseline, "--config", config, "--summary", ""])
    assert code == 0, out + err
    shader.write_text(shader.read_text().replace("n < params.iterations", "n < 2u * params.iterations"))
    code, out, err = run_cli(["gate", "--baseline", baseline, "--config", config, "--summary", ""])
    assert code == 1 and "REGRESSION" in out and "alu_chain/default/alu_chain/ps4  time_ms" in out


def test_glsl_gate_with_another_launch_says_the_setup_differs(run_cli, glsl_gate):
    _, launch, config, baseline = glsl_gate
    launch.write_text(launch.read_text().replace("global = [128]", "global = [256]").replace("count = 512",
                                                                                             "count = 1024"))
    code, out, err = run_cli(["gate", "--baseline", baseline, "--config", config, "--summary", ""])
    assert code == 1 and "SETUP DIFFERS" in out and "grid global 128 local 64 -> global 256 local 64" in out
    assert "REGRESSION" not in out


def test_hlsl_gate_takes_lang_and_register_shifts(run_cli, tmp_path):
    """An engine's HLSL include (no .hlsl suffix) with custom register shifts gates like any kernel; a bad shift is
    exit 2 naming the entry."""
    launches = SHADERS_DIR / "launches"
    (tmp_path / "probes.inc").write_text((SHADERS_DIR / "starter" / "sample_vs_load.hlsl").read_text())
    (tmp_path / "probes.toml").write_text(
        (launches / "hlsl_sample_vs_load_SampleProbes.toml").read_text().replace("binding = 128", "binding = 20")
        .replace("binding = 144", "binding = 30").replace("binding = 208", "binding = 40")
        .replace('path = "hlsl_probe_params.npy"', f'path = "{launches / "hlsl_probe_params.npy"}"'))
    config = tmp_path / "GATE.toml"
    config.write_text('targets = ["ps4"]\n[[kernel]]\nname = "probes"\nsource = "probes.inc"\nlaunch = "probes.toml"\n'
                      'kernel = "SampleProbes"\nlang = "hlsl"\nshifts = { s = 20, u = [30, 0], b = 40 }\n')
    baseline = tmp_path / "b.json"
    code, _, err = run_cli(["gate", "--baseline", baseline, "--update", "--config", config])
    assert code == 0, err
    code, out, err = run_cli(["gate", "--baseline", baseline, "--config", config])
    assert code == 0 and "gate PASSED" in out + err, err
    config.write_text(config.read_text().replace("b = 40", 'b = "x"'))
    code, _, err = run_cli(["gate", "--baseline", baseline, "--config", config])
    assert code == 2 and "kernel[0]: shifts.b: give N or [N, SPACE]" in err
