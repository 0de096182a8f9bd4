"""effects/gi.py + shaders/gi/gi.cl on PoCL: bake passes and runtime against numpy, the bake cache, the sector
texture layout, Sample == Load and DX9-style samplers == shared sampler."""
from __future__ import annotations

import os

import numpy as np
import pytest

import effects.runner as runner
from effects import gi
from gcnsim.errors import BadInput


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    cache = tmp_path_factory.mktemp("gi-cache")
    saved = os.environ.get("GCNSIM_CACHE_DIR")
    os.environ["GCNSIM_CACHE_DIR"] = str(cache)
    try:
        out = tmp_path_factory.mktemp("gi")
        results = {"rebake": runner.run_effect("gi", "rebake", "small", out_dir=out)}
        for variant in ("default", "load", "dx9-samplers", "basis6"):
            results[variant] = runner.run_effect("gi", variant, "small")
        results["cache"] = sorted(p.name for p in (cache / "gi").iterdir())
        yield results
    finally:
        if saved is None:
            os.environ.pop("GCNSIM_CACHE_DIR", None)
        else:
            os.environ["GCNSIM_CACHE_DIR"] = saved


def test_every_pass_matches_its_reference(runs):
    for variant in ("rebake", "default", "load", "dx9-samplers", "basis6"):
        result = runs[variant]
        assert result.reference_check == "pass", (variant, [(p.name, p.max_abs_err) for p in result.passes])
    assert [p.name for p in runs["rebake"].passes] == ["capture", "convolve", "runtime"]
    assert [p.name for p in runs["default"].passes] == ["runtime"]     # the bake is not a per-frame cost


def test_bake_is_cached_and_equals_the_rebake(runs):
    assert any(n.startswith("bake-small-basis4-") for n in runs["cache"])
    assert any(n.startswith("bake-small-basis6-") for n in runs["cache"])
    np.testing.assert_array_equal(runs["rebake"].resources["irr0"], runs["default"].resources["irr0"])
    np.testing.assert_array_equal(runs["rebake"].resources["lit"], runs["default"].resources["lit"])


def test_sector_texture_layout():
    """Probe (i, j), hour h, colour c, basis b -> texel (x = c*16 + i, y = h*16 + j), channel b of 48x128 RGBA."""
    cube, probes = 4, 256
    r = {"probes": np.zeros((probes, 4), np.float32),
         "capture": np.zeros((probes * 8 * 6 * cube * cube, 4), np.float32)}
    probe, hour = 3 + 16 * 5, 6                                   # probe i=3, j=5
    start = (probe * 8 + hour) * 6 * cube * cube
    r["capture"][start:start + 6 * cube * cube, 1] = 0.5           # green light from every direction
    tex = gi.convolve_reference(r, cube, basis=4, sectors=1)["irr0"]
    assert tex.shape == (128, 48, 4)
    lit = np.argwhere(tex > 0)
    assert {(y, x) for y, x, _ in lit} == {(hour * 16 + 5, 16 + 3)}
    assert set(lit[:, 2]) == {0, 1, 2, 3}
    # uniform radiance L: irradiance of each basis lobe is L (cosine lobe over pi), stored x2 in unorm8
    assert abs(int(tex[hour * 16 + 5, 19, 3]) - round(0.5 * gi.NORM_SCALE * 255)) <= 2


def test_load_equals_sample_and_dx9_samplers_equal_shared(runs):
    base = runs["default"].resources
    # load vs sample: 1e-4 apart in float32, then stored in R11G11B10F / RGBA16F: one 10-bit ulp at most
    for variant, atol, rtol in (("load", 1e-4, 2.0 ** -5), ("dx9-samplers", 0.0, 0.0)):
        other = runs[variant].resources
        np.testing.assert_allclose(other["lit"], base["lit"], atol=atol, rtol=rtol)
        np.testing.assert_allclose(other["bounce"].astype(np.float32), base["bounce"].astype(np.float32),
                                   atol=atol, rtol=rtol)
    samplers = [a for a in runs["dx9-samplers"].passes[0].launch["args"] if a["type"] == "sampler"]
    assert len(samplers) == 9 and len([a for a in runs["default"].passes[0].launch["args"]
                                       if a["type"] == "sampler"]) == 1


def test_bounce_fades_with_height_and_basis_choice_matters(runs):
    r = runs["default"].resources
    bounce = r["bounce"]
    surface = np.any(r["normal_shadow"][..., :3] != 0, axis=-1)
    assert (bounce[surface][:, :3].sum(-1) > 0).mean() > 0.5         # most surfaces receive a bounce
    faded = surface & (bounce[..., 3] == 0)
    assert faded.any() and np.all(bounce[faded][:, :3] == 0)         # far above/below the probe: none
    diff = np.abs(runs["basis6"].resources["bounce"] - bounce)[surface].max()
    assert diff > 1e-3                                               # 4 vs 6 vectors: different irradiance


def test_outputs_and_bad_combinations(runs):
    paths = runs["rebake"].outputs
    assert len(paths) == 1 and paths[0].stat().st_size > 20_000
    with pytest.raises(BadInput, match="dx9-samplers"):
        runner.plan_for("gi", "load+dx9-samplers", "small")
    with pytest.raises(BadInput, match="alternatives"):
        runner.plan_for("gi", "basis4+basis6", "small")


def test_gcn_registers_show_the_sampler_lessons():
    """Real compilers (clang-16 for OpenCL, RADV ACO for the GLSL twin): a DX9-style sampler per fetch costs
    SGPRs; Load instead of Sample frees SGPRs (no sampler descriptor); both emit MIMG instructions."""
    from gcnsim.compile import compile_source
    from gcnsim.paths import SHADERS_DIR
    figures = {}
    for source in ("gi/gi.cl", "gi/gi_runtime.comp"):
        for name, defines in (("shared", {}), ("dx9", {"DX9_SAMPLERS": 1}), ("load", {"FETCH_LOAD": 1})):
            (kernel,) = compile_source(SHADERS_DIR / source, "ps4", kernel="gi_runtime", defines=defines,
                                       include_dirs=[SHADERS_DIR])
            figures[source, name] = kernel
        shared, dx9, load = (figures[source, n] for n in ("shared", "dx9", "load"))
        assert dx9.sgprs > shared.sgprs > load.sgprs, (source, dx9.sgprs, shared.sgprs, load.sgprs)
        assert "image_sample" in shared.isa_text and "image_sample" not in load.isa_text
        assert "image_load" in load.isa_text
