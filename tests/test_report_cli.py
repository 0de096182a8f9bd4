"""gcnsim report end to end in its static mode (the timed sections are covered by test_review_sections.py and
the compare/gate tests; the full review runs in `make report`)."""
import pytest

pytestmark = pytest.mark.toolchain


def test_static_review_has_tables_plots_and_images(run_cli, tmp_path):
    out = tmp_path / "review"
    code, stdout, err = run_cli(["report", "--out", out, "--static-only", "--targets", "ps4", "--size", "small",
                                 "--jobs", "1"])
    assert code == 0, err
    index = (out / "index.md").read_text()
    assert "## Occupancy of every kernel in shaders/" in index and "## The effects as PoCL renders them" in index
    assert "| shaders/starter/" in index and "reference check pass" in index
    for line in index.splitlines():
        if line.startswith("!["):
            target = out / line.split("](")[1].rstrip(")")
            assert target.is_file() and target.stat().st_size > 5000, line
    assert (out / "occupancy.csv").read_text().startswith("source,kernel,")


@pytest.mark.parametrize("argv, message", [
    (["report", "--targets", "ps5"], "ps5"),
    (["report", "--size", "huge"], "unknown size 'huge'"),
    (["report", "--jobs", "0"], "--jobs must be at least 1"),
    (["report", "--cu-sample", "-1"], "--cu-sample"),
])
def test_bad_input_exits_2(run_cli, argv, message, tmp_path):
    code, _, err = run_cli(argv + ["--out", tmp_path / "r"])
    assert code == 2 and message in err and "Traceback" not in err


def test_unwritable_out_exits_2(run_cli, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    code, _, err = run_cli(["report", "--out", blocker / "sub", "--static-only"])
    assert code == 2 and "cannot write" in err
