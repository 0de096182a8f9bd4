"""gcnsim compare: the JSON contract, the winner, the plot and bad input."""
import json

import pytest

pytestmark = pytest.mark.toolchain

FIELDS = {"effect", "variant", "target", "pass", "vgprs", "sgprs", "lds_bytes", "waves_per_simd", "limiter",
          "time_ms", "version", "model", "toolchain", "target_config", "effect_total_ms", "winner"}


@pytest.fixture(scope="module")
def pom_rows(tmp_path_factory):
    import contextlib
    import io

    import cli
    plot = tmp_path_factory.mktemp("cmp") / "pom.png"
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = cli.main(["compare", "pom", "--variants", "loop,unroll4", "--targets", "ps4,hd7970", "--size",
                         "small", "--json", "--plot", str(plot), "--jobs", "1"])
    assert code == 0
    return json.loads(out.getvalue()), plot


def test_json_rows_cover_every_variant_target_and_pass(pom_rows):
    rows, _ = pom_rows
    assert {(r["variant"], r["target"], r["pass"]) for r in rows} == {
        (v, t, "pom") for v in ("loop", "unroll4") for t in ("ps4", "hd7970")}
    for row in rows:
        assert FIELDS <= set(row)
        assert row["time_ms"] > 0 and 1 <= row["waves_per_simd"] <= 10
        assert row["target_config"]["name"] == row["target"]


def test_one_winner_per_target_and_it_is_the_fastest(pom_rows):
    rows, _ = pom_rows
    for target in ("ps4", "hd7970"):
        mine = [r for r in rows if r["target"] == target]
        (win,) = [r for r in mine if r["winner"]]
        assert win["effect_total_ms"] == min(r["effect_total_ms"] for r in mine)


def test_plot_is_written(pom_rows):
    _, plot = pom_rows
    assert plot.stat().st_size > 10_000


@pytest.mark.parametrize("argv, message", [
    (["compare", "pom", "--variants", "loop,nope", "--size", "small"], "unknown variant 'nope'"),
    (["compare", "nope", "--variants", "a,b"], "nope"),
    (["compare", "pom", "--variants", "loop", "--targets", "ps5", "--size", "small"], "ps5"),
    (["compare", "pom", "--variants", "loop", "--size", "huge"], "unknown size 'huge'"),
    (["compare", "pom", "--variants", ",", "--size", "small"], "--variants is empty"),
])
def test_bad_input_exits_2(run_cli, argv, message):
    code, out, err = run_cli(argv)
    assert code == 2 and message in err and "Traceback" not in err
