"""effects/rain.py + shaders/rain/rain.cl on PoCL: spawn/update/expand per frame against numpy, cull == nocull on
the visible set, splashes of 6 short-lived drops from depth-buffer collisions, state carried between frames."""
from __future__ import annotations

import numpy as np
import pytest

import effects.runner as runner
from effects import rain


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("rain")
    return {"nocull": runner.run_effect("rain", "nocull", "small", out_dir=out),
            "cull": runner.run_effect("rain", "cull", "small")}


def _quads(verts):
    return verts.reshape(-1, 4, 4)


def test_every_pass_of_every_frame_matches_its_reference(runs):
    frames = rain.SIZES["small"]["frames"]
    for variant, result in runs.items():
        assert result.reference_check == "pass", (variant, [(p.name, p.max_abs_err) for p in result.passes])
        assert len(result.passes) == 3 * frames
    names = [p.name for p in runs["cull"].passes]
    assert names[:4] == ["spawn", "update", "expand", "spawn@1"] and names[-1] == f"expand@{frames - 1}"


def test_cull_equals_nocull_on_the_visible_set(runs):
    frames = rain.SIZES["small"]["frames"]
    for key in ("drops_pos", "splash_pos"):                          # culling never changes the simulation
        np.testing.assert_array_equal(runs["cull"].resources[key], runs["nocull"].resources[key])
    for frame in range(frames):
        culled = _quads(runs["cull"].resources[f"verts@{frame}"])
        full = _quads(runs["nocull"].resources[f"verts@{frame}"])
        written = culled[:, 0, 3] > 0
        np.testing.assert_array_equal(culled[written], full[written])
        assert np.all(culled[~written] == 0)
        assert 0 < written.sum() < 0.8 * (full[:, 0, 3] > 0).sum()  # the clusters behind the camera are skipped


def test_culled_quads_are_outside_the_frustum(runs):
    size, cam = "small", rain.camera()
    tan = rain._tan(size)
    culled = _quads(runs["cull"].resources["verts@0"])
    full = _quads(runs["nocull"].resources["verts@0"])
    dropped = (full[:, 0, 3] > 0) & (culled[:, 0, 3] == 0)
    centre = rain._to_view(full[dropped, 0, :3].astype(np.float32), cam)
    outside = (centre[:, 2] < tan[2]) | (np.abs(centre[:, 0]) > centre[:, 2] * tan[0]) | \
        (np.abs(centre[:, 1]) > centre[:, 2] * tan[1])
    assert outside.mean() > 0.99


def test_splashes_are_six_short_lived_drops_at_collisions(runs):
    r = runs["nocull"].resources
    spos = r["splash_pos"].reshape(-1, rain.SPLASHES, 4)
    alive = spos[..., 3] > 0
    assert alive.any(axis=1).sum() >= 3                              # some drops hit the alley this far
    assert np.all(spos[..., 3] <= rain.SPLASH_LIFE_S + 1e-6)
    groups = spos[alive.all(axis=1)]
    spread = np.linalg.norm(groups[:, :, [0, 2]] - groups[:, :1, [0, 2]], axis=-1).max()
    assert spread < 0.5                                              # all six start at one surface point
    kinds = _quads(r[f"verts@{rain.SIZES['small']['frames'] - 1}"])[:, 0, 3]
    assert (kinds == 2).any() and (kinds == 1).any()


def test_state_is_carried_and_deterministic(runs):
    first = runner.run_effect("rain", "nocull", "small").resources
    for key in ("drops_pos", "drops_vel", "splash_pos", "verts@3"):
        np.testing.assert_array_equal(first[key], runs["nocull"].resources[key])
    start = rain.scene("small")["drops_pos"]
    end = runs["nocull"].resources["drops_pos"]
    both = (start[:, 3] > 0) & (end[:, 3] > 0) & (end[:, 1] < start[:, 1])
    frames = rain.SIZES["small"]["frames"]
    fall = start[both, 1] - end[both, 1]
    assert np.median(fall) > 6.0 * frames * rain.DT_S                # fell ~7 m/s for every frame
    assert runs["nocull"].outputs[0].stat().st_size > 20_000


def test_kernels_compile_for_gcn_with_image_loads():
    from gcnsim.compile import compile_source
    from gcnsim.paths import SHADERS_DIR
    kernels = {k.name: k for k in compile_source(SHADERS_DIR / rain.SOURCE, "ps4", defines={"CULL": 1},
                                                        include_dirs=[SHADERS_DIR], fast_math=True)}
    assert set(kernels) == {"rain_spawn", "rain_update", "rain_expand"}
    assert "image_load" in kernels["rain_update"].isa_text            # depth buffer and rain map are images
    assert all(k.scratch_bytes == 0 for k in kernels.values())


def test_clusters_recentre_on_the_moving_camera(runs):
    frames = rain.SIZES["small"]["frames"]
    first, last = rain.camera_cell(0), rain.camera_cell(frames - 1)
    assert not np.array_equal(first, last)                          # the camera crossed a cluster border
    pos = runs["nocull"].resources["drops_pos"]
    live = pos[:, 3] > 0
    origin = (last - 1) * rain.CLUSTER_M
    for axis, o in ((0, origin[0]), (2, origin[1])):                 # around the new region, up to the drift
        assert np.all(pos[live, axis] >= o - rain.DRIFT_M)
        assert np.all(pos[live, axis] < o + 3 * rain.CLUSTER_M + rain.DRIFT_M)
    # every slot group's drops sit in the cell it owns around the new camera cell (within the wind drift)
    group = np.arange(len(pos)) // rain.SIZES["small"]["per_cluster"]
    corner = rain.cluster_origin(group, last)
    offset = pos[:, [0, 2]] - corner
    inside = (offset >= -rain.DRIFT_M) & (offset < rain.CLUSTER_M + rain.DRIFT_M)
    assert inside[live].all()
