"""POM on PoCL at --size small: the pass matches its reference, the three schedules give the same picture, and
the search does what the talk says (guard, fade, mip once, closest hit)."""
from __future__ import annotations

import numpy as np
import pytest

from effects import pom
from effects.runner import run_effect

pytestmark = pytest.mark.pocl


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("pom")
    cache = {}

    def get(variant):
        if variant not in cache:
            cache[variant] = run_effect("pom", variant, "small", out_dir=out if variant == "default" else None)
        return cache[variant]
    return get


def test_default_matches_reference_and_writes_images(runs):
    result = runs("default")
    assert result.reference_check == "pass"
    (p,) = result.passes
    assert p.name == "pom" and p.launch["local"] == [8, 8] and p.bad_fraction <= 0.01
    assert {x.name for x in result.outputs} == {"pom_texcoords.png", "pom_shading.png"}
    assert all(x.stat().st_size > 5000 for x in result.outputs)


@pytest.mark.parametrize("variant", ["loop", "unroll-full"])
def test_schedules_give_the_same_output(runs, variant):
    base, other = runs("unroll4"), runs(variant)
    assert other.reference_check == "pass"
    for name in ("texcoords", "shaded"):
        np.testing.assert_allclose(other.resources[name], base.resources[name], rtol=1e-5, atol=1e-5)


def test_parallax_moves_texcoords_and_fades_with_distance(runs):
    r = runs("default").resources
    uv0, uv = r["uv_grad"][..., :2], r["texcoords"]
    distance = r["view_ts"][..., 3]
    shift = np.linalg.norm(uv - uv0, axis=2)
    near = (distance >= 0) & (distance < pom.PARAMS.fade_start_m)
    far = distance > pom.PARAMS.fade_end_m
    assert shift[near].mean() > 1e-3
    assert np.all(shift[far] == 0.0)        # beyond the fade no search at all
    # the offset goes away from the eye (into the surface): against the tangent-space view direction
    view = r["view_ts"][..., :2]
    assert np.mean(np.sum((uv - uv0)[near] * view[near], axis=1) <= 1e-7) > 0.99
    depth = r["shaded"][..., 3]
    assert depth.min() >= 0.0 and depth.max() <= 1.0


def test_mip_atlas_wraps_and_mips_average():
    heights = pom.brick_heights(32)
    atlas, mips = pom.mip_atlas(heights)
    assert mips.shape == (4, 4) and list(mips[:, 2]) == [32, 16, 8, 4]
    np.testing.assert_array_equal(atlas[1:33, 1:33], heights)
    np.testing.assert_array_equal(atlas[0, 1:33], heights[-1])  # wrapped border row
    x, y, s, _ = mips[1].astype(int)
    np.testing.assert_allclose(atlas[y + 1:y + 1 + s, x + 1:x + 1 + s].mean(), heights.mean(), rtol=1e-5)


def test_reference_search_guard_and_closest_hit():
    # a flat height field at 0.5: every ray hits at depth 0.5 exactly (closest hit, refined), whatever the angle
    atlas, mips = pom.mip_atlas(np.full((8, 8), 0.5, np.float32))
    view = np.array([[[0.3, 0.2, 0.93, 2.0], [0.6, 0.0, 0.2, 3.0], [0.0, 0.0, 1.0, -1.0]]], np.float32)
    grad = np.array([[[0.1, 0.2, 1e-3, 1e-3]] * 3], np.float32)
    atlas = np.rint(atlas * pom.R16_MAX).astype(np.uint16)          # the R16 (unorm) height atlas
    out = pom.reference({"height_atlas": atlas, "mips": mips, "uv_grad": grad, "view_ts": view}, len(mips))
    np.testing.assert_allclose(out["shaded"][0, :2, 3], 1.0 - 32768 / pom.R16_MAX, atol=1e-3)   # RGBA16F
    assert np.all(out["texcoords"][0, 2] == 0.0)  # no surface
