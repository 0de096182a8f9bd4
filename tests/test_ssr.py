"""effects/ssr.py + shaders/ssr/ssr.cl on PoCL: every pass against its numpy reference, the schedule-changing
variants (fused-lds vs separate, hiz vs linear) give the same output, the mask's early-out matters."""
from __future__ import annotations

import numpy as np
import pytest

import effects.runner as runner
from effects import ssr
from gcnsim.errors import BadInput
from gcnsim.isa.image_formats import IMAGE_FORMATS, quantise


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("ssr")
    results = {"default": runner.run_effect("ssr", "default", "small", out_dir=out)}
    for variant in ("hiz", "fused-lds", "no-earlyout", "ieee"):
        results[variant] = runner.run_effect("ssr", variant, "small")
    return results


def test_every_pass_matches_its_reference(runs):
    for variant, result in runs.items():
        assert result.reference_check == "pass", (variant, [(p.name, p.max_abs_err, p.bad_fraction)
                                                            for p in result.passes])
    names = [p.name for p in runs["default"].passes]
    assert names == ["mask", "raymarch", "blur_h", "blur_v", "upsample"]   # the talk's 5 steps
    assert [p.name for p in runs["hiz"].passes][:3] == ["hiz", "mask", "raymarch"]
    assert [p.name for p in runs["fused-lds"].passes][0] == "mask_raymarch"


def test_launch_shapes_follow_the_talk(runs):
    launches = {p.name: p.launch for p in runs["default"].passes}
    hw, hh = 256, 144
    assert launches["mask"]["local"] == [64]                     # 64 rays per 64x64 block
    assert launches["mask"]["groups"] == [-(-hw // 64) * -(-hh // 64)]
    assert launches["raymarch"]["local"] == [8, 8]               # one group per 8x8 mask tile
    depth = next(a for a in launches["raymarch"]["args"] if a["name"] == "depth")
    assert (depth["type"], depth["width"], depth["height"]) == ("image", hw, hh)   # half-resolution input
    assert launches["upsample"]["global"] == [512, 288]


def test_fused_lds_equals_separate(runs):
    a, b = runs["default"].resources, runs["fused-lds"].resources
    np.testing.assert_array_equal(a["mask"], b["mask"])
    np.testing.assert_allclose(a["raw"], b["raw"], atol=1e-6)
    np.testing.assert_allclose(a["final"], b["final"], atol=1e-6)


def test_hiz_march_equals_linear_march(runs):
    a, b = runs["default"].resources, runs["hiz"].resources
    assert (a["raw"][..., 3] > 0).mean() > 0.05                   # there are reflections to compare
    np.testing.assert_allclose(a["raw"], b["raw"], atol=1e-6)
    atlas = b["hiz"]
    assert atlas.shape == ssr.hiz_atlas_shape(256, 144, ssr.HIZ_LEVELS)[::-1]
    level1_min = atlas[:72, :128]
    assert np.all(level1_min <= b["depth_half"][0::2, 0::2] + 1e-6)


def test_early_out_skips_unmasked_groups(runs):
    masked, everything = runs["default"].resources, runs["no-earlyout"].resources
    tiles = np.kron(masked["mask"], np.ones((8, 8)))[:144, :256] > 0
    assert np.all(masked["raw"][~tiles] == 0)                     # whole groups left early
    np.testing.assert_allclose(masked["raw"][tiles], everything["raw"][tiles], atol=1e-6)
    assert (everything["raw"][~tiles][:, 3] > 0).sum() > 0        # the mask trades a few hits for work
    assert 0.05 < masked["mask"].mean() < 0.9


def test_reflections_are_scene_colours_and_blur_fills_holes(runs):
    r = runs["default"].resources
    hits = r["raw"][..., 3] > 0
    # RGBA16F surfaces: a reflection is a scene texel carried over bit for bit
    assert r["raw"].dtype == r["colour_half"].dtype == np.float16
    palette = {tuple(c) for c in r["colour_half"][..., :3].reshape(-1, 3).astype(np.float32)}
    assert all(tuple(c) in palette for c in r["raw"][hits][:, :3].astype(np.float32))
    reflective = r["colour_half"][..., 3] >= 0.05
    holes = reflective & ~hits & (np.kron(r["mask"], np.ones((8, 8)))[:144, :256] > 0)
    assert holes.sum() > 0 and (r["blurred"][holes][:, 3] > 0).mean() > 0.3   # push-pull filled them


def test_reference_would_catch_a_wrong_kernel(runs):
    r = runs["default"].resources
    spec = runner.plan_for("ssr", "default", "small").pass_named("raymarch")
    reference = spec.reference(r)["raw"]
    np.testing.assert_allclose(reference, r["raw"], atol=1e-4)
    cam = ssr.camera("small")
    shorter = ssr.raymarch_pass(r, cam, max_steps=ssr.MAX_STEPS["small"] // 2, early_out=True)
    assert np.abs(shorter - r["raw"]).max() > 0.1                # a different march is visibly different


def test_images_and_bad_variants(runs):
    paths = runs["default"].outputs
    assert len(paths) == 1 and paths[0].stat().st_size > 20_000
    with pytest.raises(BadInput, match="alternatives"):
        runner.plan_for("ssr", "hiz+linear", "small")
    with pytest.raises(BadInput, match="unknown variant"):
        runner.plan_for("ssr", "hi-z", "small")


def test_gcn_registers_show_the_talks_ssr_lessons():
    """clang-16 for bonaire (ps4): the Hi-Z march needs more VGPRs than the simple loop; the fused kernel holds its
    mask in 64 bytes of LDS; the image reads are MIMG loads."""
    from gcnsim.compile import compile_source
    from gcnsim.paths import SHADERS_DIR
    source = SHADERS_DIR / ssr.SOURCE
    (linear,) = compile_source(source, "ps4", kernel="ssr_raymarch")
    (hiz,) = compile_source(source, "ps4", kernel="ssr_raymarch", defines={"HIZ": 1})
    (fused,) = compile_source(source, "ps4", kernel="ssr_mask_raymarch")
    assert hiz.vgprs > linear.vgprs
    assert fused.lds_bytes == 64 and linear.lds_bytes == 0
    assert "image_load" in linear.isa_text


def test_relaxed_equals_ieee_and_the_composite_is_in_the_upsample(runs):
    relaxed, ieee = runs["default"], runs["ieee"]
    assert {p.math for p in relaxed.passes} == {"relaxed"} and {p.math for p in ieee.passes} == {"ieee"}
    # a few rays may flip on a rounding difference (MARCH_TOL); the pictures agree
    changed = np.any(np.abs(relaxed.resources["final"] - ieee.resources["final"]) > 1e-4, axis=-1)
    assert changed.mean() < 0.002
    final, scene = relaxed.resources["final"], relaxed.resources["colour_full"]
    assert "refl_full" not in relaxed.resources and final.shape == scene.shape[:2] + (3,)   # R11G11B10F colour
    scene_rgb = quantise(IMAGE_FORMATS["r11g11b10f"], scene[..., :3].astype(np.float32))
    reflected = np.any(np.abs(final - scene_rgb) > 1e-6, axis=-1)
    assert 0.02 < reflected.mean() < 0.6


def test_reflective_fraction_is_the_share_of_pixels_that_trace_rays():
    stats = ssr.statistics("small")
    refl = ssr.scene("small")["colour_full"][..., 3]
    assert stats["reflective_fraction"] == pytest.approx(float(np.mean(refl >= ssr.REFL_MIN)), abs=1e-4)
    assert 0.05 <= stats["reflective_fraction"] <= 0.6     # inside the talk's 5-60 % of the screen
