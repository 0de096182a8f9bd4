"""The review's lesson and anchor sections on hand-made measurements (no simulation)."""
from gcnsim.api import EffectMeasurement
from gcnsim.report.anchors import Anchor, anchors_section, load_anchors
from gcnsim.report.effect_sections import lessons_section, timing_section
from effects.lessons import Flip, Lesson, LessonVerdict
from gcnsim.pipeline.measurement import PassMeasurement

LESSON = Lesson(id="unroll4-vs-loop", lesson="Partial x4 unrolling wins", quote="batch 4 reads", effect="pom",
                faster="unroll4", slower="loop")


def _row(variant, vgprs, waves, ms, target="ps4", name="pom"):
    return PassMeasurement(effect="pom", variant=variant, pass_name=name, target=target, vgprs=vgprs, sgprs=50,
                           lds_bytes=0, waves_per_simd=waves, limiter="vgprs", time_ms=ms)


def _verdict(fast_ms, slow_ms, flips=()):
    return LessonVerdict(LESSON, {"ps4": (fast_ms, slow_ms), "xb1": (fast_ms * 2, slow_ms * 2)}, tuple(flips),
                         "ps4", 18)


def test_a_confirmed_lesson_reads_yes_and_robust():
    text = lessons_section([_verdict(0.6, 0.75)], ["ps4", "xb1"], "full", "small")
    assert "| yes " in text and "yes (18 moves)" in text and "0.600 / 0.750 (1.25x)" in text
    assert "does not confirm" not in text


def test_a_contradicted_lesson_is_explained_from_the_passes():
    statics = {("pom", "unroll4"): [_row("unroll4", 32, 8, 0.8)], ("pom", "loop"): [_row("loop", 23, 9, 0.7)]}
    flip = Flip("latency.vmem_cycles", 1.5, 0.5, 0.4, 0.75, 0.72)     # at full size it keeps the winner
    text = lessons_section([_verdict(0.8, 0.7, [flip])], ["ps4", "xb1"], "full", "small", statics)
    assert "| no " in text and "NO: flips with latency.vmem_cycles x1.5 (kept at full)" in text
    assert "not confirmed on ps4 (no), xb1 (no)" in text
    assert "pom: unroll4 32/50, 8 waves (vgprs), 0.800 ms vs loop 23/50, 9 waves (vgprs), 0.700 ms" in text
    assert "depends on a guessed figure" in text and "(latency.vmem_cycles)" in text


def test_a_flip_confirmed_at_full_size_is_bold_and_one_not_retimed_says_so():
    confirmed = Flip("l2.latency_cycles", 0.5, 0.5, 0.4, 0.9, 0.7)     # full size: 0.9 > 0.7, winner flips too
    pending = Flip("dram.t_rfc_ns", 1.5, 0.5, 0.4)
    text = lessons_section([_verdict(0.6, 0.75, [confirmed, pending])], ["ps4", "xb1"], "full", "small")
    assert "l2.latency_cycles x0.5 (flips at full)" in text and "dram.t_rfc_ns x1.5 (not re-timed at full)" in text
    assert "(**l2.latency_cycles**, dram.t_rfc_ns)" in text


def test_near_equal_variants_are_a_tie():
    text = lessons_section([_verdict(0.700, 0.703)], ["ps4", "xb1"], "full", "small")
    assert "| tie " in text and "(tie)" in text


def test_anchor_and_timing_tables_keep_pass_order_and_totals():
    passes = (_row("default", 32, 8, 0.5, name="a"), _row("default", 32, 8, 0.25, name="b"))
    m = EffectMeasurement("ssr", "default", "full", "ps4", passes, 0.8, 0.75, None)
    anchors = anchors_section([m], {"ssr": {"reflective_fraction": 0.44}}, ["ps4"])
    assert "screen-space reflections, whole effect" in anchors and "0.800 ms (0.40x, differs)" in anchors
    assert "about 2 ms (fully reflective scene)" in anchors and "reflective_fraction 44.0%" in anchors
    import tempfile
    from pathlib import Path
    with tempfile.TemporaryDirectory() as folder:
        text = timing_section([m], Path(folder))
    lines = [l for l in text.splitlines() if l.startswith("| ssr")]
    assert [l.split("|")[2].strip() for l in lines] == ["a", "b", "**total** (incl. between dispatches)"]


def test_anchors_name_every_published_cost_and_pick_the_ssr_figure():
    anchors = load_anchors()
    whats = [a.what for a in anchors]
    assert any("double resolution" in w for w in whats) and sum(w.startswith("SSR:") for w in whats) == 5
    ssr = next(a for a in anchors if a.what == "screen-space reflections, whole effect")
    assert ssr.resolved({"ssr": {"reflective_fraction": 0.10}})[1] == 1.0
    assert ssr.resolved({"ssr": {"reflective_fraction": 0.44}})[1] == 2.0
    under = Anchor(what="x", effect="fog", passes=("accumulate",), talk="under 0.2 ms", talk_ms=0.2, bound="under")
    rows = (_row("default", 17, 10, 0.25, name="accumulate"),)
    m = EffectMeasurement("fog", "default", "full", "xb1", rows, 0.3, 0.25, None)
    text = anchors_section([m], {}, ["xb1"], [under])
    assert "0.250 ms (1.25x, differs)" in text


def test_every_guessed_figure_moves_on_its_own():
    from effects.lessons import guess_overrides
    from gcnsim.targets import flat_target_config, load_target
    target = load_target("ps4")
    moves = guess_overrides(target)
    guessed = [n for n in target.guesses() if n not in target.informational]
    assert [name for name, _, _ in moves] == [n for n in guessed for _ in (0.5, 1.5)]
    assert all(list(o) == [name] for name, _, o in moves)             # one figure per move
    flat = flat_target_config(target)
    for name, factor, o in moves:
        if isinstance(flat[name], int):
            assert isinstance(o[name], int) and o[name] == max(1, round(flat[name] * factor))


def test_flips_are_retimed_once_per_variant_and_filled_in_job_order():
    from effects.lessons import confirm_flips, flip_jobs
    a = Flip("l2.latency_cycles", 0.5, 0.5, 0.4, overrides={"l2.latency_cycles": 100})
    b = Flip("dram.t_rfc_ns", 1.5, 0.5, 0.4, overrides={"dram.t_rfc_ns": 300.0})
    verdict = _verdict(0.6, 0.75, [a, b])
    jobs = flip_jobs([verdict])
    assert jobs == [("pom", "unroll4", [{"l2.latency_cycles": 100}, {"dram.t_rfc_ns": 300.0}]),
                    ("pom", "loop", [{"l2.latency_cycles": 100}, {"dram.t_rfc_ns": 300.0}])]
    (done,) = confirm_flips([verdict], jobs, [[0.9, 0.6], [0.7, 0.8]])
    assert [(f.full_faster_ms, f.full_slower_ms) for f in done.flips] == [(0.9, 0.7), (0.6, 0.8)]
    unmoved = done.ms["ps4"]
    assert [f.holds_at_full(unmoved) for f in done.flips] == [True, False]
