"""Rain (AC4 talk, "Rain drop system"): 3x3 clusters of drops around the camera in the Havana alley of effects.ssr.
Per frame: spawn (dead slots re-born on top of their cluster where the rain occlusion map allows, from a
pre-computed random buffer), update (velocity, mass, wind; screen-space collision against the depth buffer turns a
drop into 6 splash drops that die quickly; occluders from the rain map kill drops), expand (points to sprite quads
written to a vertex buffer, with or without frustum culling). The state is carried from frame to frame; frame 0
starts from a warmed-up population. Kernels: shaders/rain/rain.cl.

The camera walks down the alley and crosses a cluster border at frame 3: slot group g owns the cells congruent to
(g % 3, g / 3) mod 3, so the clusters re-centre by wrapping drops 48 m, never by moving slots.
Pass names: frame 0's passes are `spawn`, `update`, `expand`; frame k > 0's are `spawn@k`, `update@k`, `expand@k`.
Slots are fixed (drop i owns splash slots 6i..6i+5), so there are no atomics and the outputs are deterministic.
"""
from __future__ import annotations

import functools
from dataclasses import replace

import numpy as np

from . import esram
from .base import Buffer, Effect, EffectPlan, Image, ImageSpec, Output, Panel, PassSpec, Scalar, Tolerance
from . import ssr

SOURCE = "rain/rain.cl"
F32 = np.float32
SIZES = {"small": dict(per_cluster=1024, frames=6, screen=(320, 180), randoms=4096),
         "full": dict(per_cluster=4096, frames=6, screen=(960, 540), randoms=65536)}
CLUSTER_M, TOP_M, SPAWN_BAND_M, MAP_TEXEL_M = 16.0, 20.0, 2.0, 0.25
SPLASHES, SPLASH_LIFE_S, SPLASH_SPEED, SPLASH_MASS = 6, 0.2, 1.4, 0.3
DRAG, THICKNESS_M, DROP_WIDTH_M, SPLASH_WIDTH_M, STREAK_S = 0.6, 0.5, 0.01, 0.03, 0.016
WIND = (1.5, 0.0, 0.8, 0.0)
SPAWN_RATE, DT_S, NEAR_M, FAR_M, DRIFT_M = 0.5, 1.0 / 30.0, 0.1, 200.0, 6.0
# The camera walks down the alley and crosses a cluster border (z = 16 m) at frame 3: the clusters re-centre.
CAMERA_START_Z_M, CAMERA_SPEED_MPS = 15.6, 4.0
COS60 = np.array([1.0, 0.5, -0.5, -1.0, -0.5, 0.5], F32)
SIN60 = np.array([0.0, 0.8660254, 0.8660254, 0.0, -0.8660254, -0.8660254], F32)

VARIANTS = {
    "default": "expansion without culling (every live particle gets a quad)",
    "nocull": "expansion without frustum culling (same as default)",
    "cull": "cluster then particle frustum culling in the expansion (the talk doubled GS speed with it)",
    "relaxed": "built as a console HLSL compiler builds: -cl-fast-relaxed-math, native sqrt/divide (default)",
    "ieee": "the same source built with OpenCL's correctly rounded math",
}
VARIANTS.update(esram.VARIANTS)
EXCLUSIVE = (("cull", "nocull"), ("relaxed", "ieee"), esram.EXCLUSIVE)
PASS_NAMES = ("spawn", "update", "expand")
EXACT = Tolerance(max_abs=1e-5, max_rel=1e-5)   # plain float32 arithmetic, no contraction: bit-equal in practice
UPDATE_TOL = Tolerance(max_abs=1e-5, max_rel=1e-5, max_bad_fraction=0.001)  # a depth test may flip on rounding


# ---------------------------------------------------------------- scene: camera, depth, rain map, warm state
def eye(frame: int = 0) -> np.ndarray:
    return np.array([ssr.CAMERA_POS_M[0], ssr.CAMERA_POS_M[1],
                     CAMERA_START_Z_M + CAMERA_SPEED_MPS * DT_S * frame])


def camera(frame: int = 0) -> dict[str, np.ndarray]:
    pitch = np.radians(ssr.CAMERA_PITCH_DEG)
    tan_y = np.tan(np.radians(ssr.CAMERA["fov_y_deg"]) / 2)
    return {"eye": np.append(eye(frame), 0.0).astype(F32), "right": np.array([1, 0, 0, 0], F32),
            "up": np.array([0, np.cos(pitch), np.sin(pitch), 0], F32),
            "fwd": np.array([0, -np.sin(pitch), np.cos(pitch), 0], F32), "tan_y": F32(tan_y)}


def camera_cell(frame: int = 0) -> np.ndarray:
    return np.floor(eye(frame)[[0, 2]] / CLUSTER_M).astype(F32)


def cluster_origin(cluster: np.ndarray, cell: np.ndarray) -> np.ndarray:
    """(x, z) corner of the cell that slot group `cluster` owns around camera cell `cell` (kernel: cluster_origin)."""
    base = cell.astype(np.int64) - 1
    want = np.stack([cluster % 3, cluster // 3], -1)
    return ((base + (want - base) % 3) * CLUSTER_M).astype(F32)


def rain_map(frame: int = 0) -> np.ndarray:
    """Top-down height of the highest occluder over the 3x3 clusters (what a rain-map depth render gives)."""
    origin = (camera_cell(frame) - 1) * CLUSTER_M
    n = int(3 * CLUSTER_M / MAP_TEXEL_M)
    x = origin[0] + (np.arange(n) + 0.5) * MAP_TEXEL_M
    z = origin[1] + (np.arange(n) + 0.5) * MAP_TEXEL_M
    xx, zz = np.meshgrid(x, z)
    height = np.zeros_like(xx)
    inside_z = zz >= 0
    height = np.where((xx < -ssr.ALLEY_HALF_WIDTH_M) & inside_z, ssr._wall_height(zz, 0), height)
    height = np.where((xx > ssr.ALLEY_HALF_WIDTH_M) & inside_z, ssr._wall_height(zz, 1), height)
    height = np.where(zz >= ssr.BACK_WALL_Z_M, ssr.BACK_WALL_HEIGHT_M, height)
    for box in ssr.BOXES:
        over = (xx >= box.lo[0]) & (xx <= box.hi[0]) & (zz >= box.lo[2]) & (zz <= box.hi[2])
        height = np.where(over, np.maximum(height, box.hi[1]), height)
    return height.astype(F32)


@functools.lru_cache(maxsize=2)
def scene(size: str) -> dict[str, np.ndarray]:
    cfg = SIZES[size]
    width, height = cfg["screen"]
    drops = 9 * cfg["per_cluster"]
    rng = np.random.default_rng(1807)
    randoms = rng.random((cfg["randoms"], 4)).astype(F32)
    occ = rain_map(0)
    origin = (camera_cell(0) - 1) * CLUSTER_M
    # Warm start: the population a few seconds into the shower, drops spread through each cluster's volume.
    corner = cluster_origin(np.arange(drops) // cfg["per_cluster"], camera_cell(0))
    x = corner[:, 0] + rng.random(drops) * CLUSTER_M
    z = corner[:, 1] + rng.random(drops) * CLUSTER_M
    ground = occ[((z - origin[1]) / MAP_TEXEL_M).astype(int), ((x - origin[0]) / MAP_TEXEL_M).astype(int)]
    y = ground + 0.2 + rng.random(drops) * (TOP_M - ground - 0.2)
    alive = (rng.random(drops) < 0.85) & (ground < TOP_M - 1)
    pos = np.stack([x, y, z, alive.astype(float)], -1) * alive[:, None]
    vel = np.stack([np.full(drops, WIND[0]), -7.0 - rng.random(drops), np.full(drops, WIND[2]),
                    0.8 + 0.4 * rng.random(drops)], -1)
    per_frame = {}
    for frame in range(cfg["frames"]):
        per_frame[f"rain_map@{frame}"] = rain_map(frame)
        per_frame[f"depth@{frame}"] = ssr.render_alley(width, height, ssr.CAMERA["fov_y_deg"], eye(frame))["depth"]
    return {"drops_pos": pos.astype(F32), "drops_vel": vel.astype(F32),
            "splash_pos": np.zeros((drops * SPLASHES, 4), F32), "splash_vel": np.zeros((drops * SPLASHES, 4), F32),
            "randoms": randoms, **per_frame}


def _camera_args(size: str, frame: int) -> tuple[Scalar, ...]:
    cam = camera(frame)
    width, height = SIZES[size]["screen"]
    tan = [cam["tan_y"] * width / height, cam["tan_y"], NEAR_M, FAR_M]
    return (Scalar("eye", cam["eye"]), Scalar("right", cam["right"]), Scalar("up", cam["up"]),
            Scalar("fwd", cam["fwd"]), Scalar("tan", tan), Scalar("screen", [width, height], "int32"))


def _tan(size: str) -> np.ndarray:
    return np.asarray(_camera_args(size, 0)[4].value, F32)


# ---------------------------------------------------------------- numpy references (float32, kernel order)
def _occluder(rmap, origin, x, z):
    tx = np.floor((x - origin[0]) / F32(MAP_TEXEL_M)).astype(np.int64)
    tz = np.floor((z - origin[1]) / F32(MAP_TEXEL_M)).astype(np.int64)
    n = rmap.shape[0]
    return rmap[np.clip(tz, 0, n - 1), np.clip(tx, 0, n - 1)]


def spawn_reference(r, frame: int, per_cluster: int) -> dict[str, np.ndarray]:
    pos, vel, rnd = r["drops_pos"].copy(), r["drops_vel"].copy(), r["randoms"]
    i = np.nonzero(pos[:, 3] <= 0)[0]
    q = rnd[(i * 7 + frame * 131) % len(rnd)]
    i, q = i[q[:, 3] < F32(SPAWN_RATE)], q[q[:, 3] < F32(SPAWN_RATE)]
    origin = (camera_cell(frame) - F32(1)) * F32(CLUSTER_M)
    corner = cluster_origin(i // per_cluster, camera_cell(frame))
    x = corner[:, 0] + q[:, 0] * F32(CLUSTER_M)
    z = corner[:, 1] + q[:, 1] * F32(CLUSTER_M)
    y = F32(TOP_M) - q[:, 2] * F32(SPAWN_BAND_M)
    span_end = F32(3 * CLUSTER_M - MAP_TEXEL_M)
    free = _occluder(r[f"rain_map@{frame}"], origin, np.minimum(x, origin[0] + span_end),
                     np.minimum(z, origin[1] + span_end)) < y
    i, q, x, y, z = i[free], q[free], x[free], y[free], z[free]
    pos[i] = np.stack([x, y, z, np.ones_like(x)], -1)
    vel[i] = np.stack([np.full_like(x, WIND[0]), F32(-6) - F32(2) * q[:, 2], np.full_like(x, WIND[2]),
                       F32(0.8) + F32(0.4) * q[:, 0]], -1)
    return {"drops_pos": pos, "drops_vel": vel}


def _to_view(p, cam):
    d = p - cam["eye"][:3]
    return np.stack([d[:, 0] * cam["right"][0] + d[:, 1] * cam["right"][1] + d[:, 2] * cam["right"][2],
                     d[:, 0] * cam["up"][0] + d[:, 1] * cam["up"][1] + d[:, 2] * cam["up"][2],
                     d[:, 0] * cam["fwd"][0] + d[:, 1] * cam["fwd"][1] + d[:, 2] * cam["fwd"][2]], -1)


def _update_splashes(spos, svel, dt):
    spos, svel = spos.copy(), svel.copy()
    live = spos[:, 3] > 0
    sv, sp = svel[live], spos[live]
    sv[:, 1] = sv[:, 1] - F32(9.81) * dt
    sp[:, :3] = sp[:, :3] + sv[:, :3] * dt
    sp[:, 3] = sp[:, 3] - dt
    sp[sp[:, 3] <= 0] = 0
    spos[live], svel[live] = sp, sv
    return spos, svel


def update_reference(r, frame: int, size: str) -> dict[str, np.ndarray]:
    dt, wind = F32(DT_S), np.asarray(WIND, F32)
    spos, svel = _update_splashes(r["splash_pos"], r["splash_vel"], dt)
    pos, vel = r["drops_pos"].copy(), r["drops_vel"].copy()
    i = np.nonzero(pos[:, 3] > 0)[0]
    p, v = pos[i], vel[i]
    drag = F32(DRAG) / v[:, 3]
    v[:, 0] = v[:, 0] + (wind[0] - v[:, 0]) * drag * dt
    v[:, 1] = v[:, 1] + ((wind[1] - v[:, 1]) * drag - F32(9.81)) * dt
    v[:, 2] = v[:, 2] + (wind[2] - v[:, 2]) * drag * dt
    origin = (camera_cell(frame) - F32(1)) * F32(CLUSTER_M)
    p[:, :3] = p[:, :3] + v[:, :3] * dt
    span = F32(3 * CLUSTER_M)
    corner = cluster_origin(i // SIZES[size]["per_cluster"], camera_cell(frame))
    for axis, c in ((0, corner[:, 0]), (2, corner[:, 1])):
        centre = c + F32(0.5 * CLUSTER_M)
        p[:, axis] = np.where(p[:, axis] < centre - F32(0.5) * span, p[:, axis] + span, p[:, axis])
        p[:, axis] = np.where(p[:, axis] >= centre + F32(0.5) * span, p[:, axis] - span, p[:, axis])
    vel[i] = v
    hit, scene_z, c = _depth_collision(r[f"depth@{frame}"], p[:, :3], size, frame)
    under = ~hit & (p[:, 1] < _occluder(r[f"rain_map@{frame}"], origin, p[:, 0], p[:, 2]))
    p[under] = 0
    pos[i] = p
    _spawn_splashes(pos, spos, svel, i[hit], p[hit], scene_z[hit], c[hit], r["randoms"], frame)
    return {"drops_pos": pos, "drops_vel": vel, "splash_pos": spos, "splash_vel": svel}


def _depth_collision(depth, p, size, frame):
    cam, tan = camera(frame), _tan(size)
    height, width = depth.shape
    c = _to_view(p, cam)
    with np.errstate(divide="ignore", invalid="ignore"):
        sx = (c[:, 0] / (c[:, 2] * tan[0]) * F32(0.5) + F32(0.5)) * F32(width)
        sy = (F32(0.5) - c[:, 1] / (c[:, 2] * tan[1]) * F32(0.5)) * F32(height)
        on = (c[:, 2] > tan[2]) & (sx >= 0) & (sy >= 0) & (sx < F32(width)) & (sy < F32(height))
        ix = np.clip(np.nan_to_num(sx), 0, width - 1).astype(np.int64)
        iy = np.clip(np.nan_to_num(sy), 0, height - 1).astype(np.int64)
    scene_z = depth[iy, ix]
    hit = on & (c[:, 2] > scene_z) & (c[:, 2] - scene_z < F32(THICKNESS_M))
    return hit, scene_z, c


def _spawn_splashes(pos, spos, svel, idx, p, scene_z, c, rnd, frame):
    eye_m = camera(frame)["eye"][:3]
    at = eye_m + (p[:, :3] - eye_m) * (scene_z / c[:, 2])[:, None]
    q = rnd[(idx * 13 + frame * 71 + 5) % len(rnd)]
    cs = q[:, 0] * F32(2) - F32(1)
    sn = np.sqrt(F32(1) - cs * cs)
    speed = F32(SPLASH_SPEED) * (F32(0.6) + F32(0.4) * q[:, 1])
    life = F32(SPLASH_LIFE_S) * (F32(0.5) + F32(0.5) * q[:, 2])
    for k in range(SPLASHES):
        dx = COS60[k] * cs - SIN60[k] * sn
        dz = SIN60[k] * cs + COS60[k] * sn
        j = idx * SPLASHES + k
        spos[j] = np.concatenate([at + np.array([0, 0.02, 0], F32), life[:, None]], -1)
        svel[j] = np.stack([dx * speed, F32(1.2) * speed, dz * speed, np.full_like(dx, SPLASH_MASS)], -1)
    pos[idx] = 0


def _sphere_visible(c, radius, tan):
    kx, ky = np.sqrt(F32(1) + tan[0] * tan[0]), np.sqrt(F32(1) + tan[1] * tan[1])
    depth_ok = ~((c[:, 2] + radius < tan[2]) | (c[:, 2] - radius > tan[3]))
    return depth_ok & (np.abs(c[:, 0]) - c[:, 2] * tan[0] <= radius * kx) & \
        (np.abs(c[:, 1]) - c[:, 2] * tan[1] <= radius * ky)


def expand_reference(r, size: str, cull: bool, per_cluster: int, frame: int) -> np.ndarray:
    cam, tan = camera(frame), _tan(size)
    drops = len(r["drops_pos"])
    pos = np.concatenate([r["drops_pos"], r["splash_pos"]])
    vel = np.concatenate([r["drops_vel"], r["splash_vel"]])
    g = np.arange(len(pos))
    splash = g >= drops
    cluster = np.where(splash, (g - drops) // SPLASHES, g) // per_cluster
    keep = pos[:, 3] > 0
    streak = vel[:, :3] * F32(STREAK_S)
    width = np.where(splash, F32(SPLASH_WIDTH_M), F32(DROP_WIDTH_M))
    if cull:
        corner = cluster_origin(cluster, camera_cell(frame))
        centre = np.stack([corner[:, 0] + F32(0.5 * CLUSTER_M), np.full(len(g), F32(0.5 * TOP_M)),
                           corner[:, 1] + F32(0.5 * CLUSTER_M)], -1)
        radius = F32(0.5) * np.sqrt(F32(2 * CLUSTER_M * CLUSTER_M + TOP_M * TOP_M)) + F32(DRIFT_M)
        keep &= _sphere_visible(_to_view(centre, cam), radius, tan)
        reach = np.sqrt(streak[:, 0] ** 2 + streak[:, 1] ** 2 + streak[:, 2] ** 2) + width
        keep &= _sphere_visible(_to_view(pos[:, :3], cam), reach, tan)
    p, s, w = pos[keep, :3], streak[keep], width[keep]
    e = cam["eye"][:3] - p
    side = np.stack([s[:, 1] * e[:, 2] - s[:, 2] * e[:, 1], s[:, 2] * e[:, 0] - s[:, 0] * e[:, 2],
                     s[:, 0] * e[:, 1] - s[:, 1] * e[:, 0]], -1)
    length = np.sqrt(side[:, 0] * side[:, 0] + side[:, 1] * side[:, 1] + side[:, 2] * side[:, 2])
    with np.errstate(invalid="ignore", divide="ignore"):
        side = np.where((length > 0)[:, None], side * (w / length)[:, None], np.stack(
            [w, np.zeros_like(w), np.zeros_like(w)], -1))
    kind = np.where(splash[keep], F32(2), F32(1))[:, None]
    verts = np.zeros((len(pos), 4, 4), F32)
    ends = p + s
    for corner, xyz in enumerate((p - side, p + side, ends + side, ends - side)):
        verts[keep, corner] = np.concatenate([xyz, kind], -1)
    return verts.reshape(-1, 4)


# ---------------------------------------------------------------- plan
def _frame_passes(size: str, frame: int, cull: bool) -> list[PassSpec]:
    cfg = SIZES[size]
    drops = 9 * cfg["per_cluster"]
    suffix = "" if frame == 0 else f"@{frame}"
    defines = {"CULL": int(cull), "PER_CLUSTER": cfg["per_cluster"]}
    cell = Scalar("camera_cell", camera_cell(frame))
    state = (Output("drops_pos", (drops, 4), fresh=False), Output("drops_vel", (drops, 4), fresh=False))
    splash_state = (Output("splash_pos", (drops * SPLASHES, 4), fresh=False),
                    Output("splash_vel", (drops * SPLASHES, 4), fresh=False))
    rnd = (Buffer("randoms", "randoms"), Scalar("random_count", cfg["randoms"], "int32"))
    spawn = PassSpec(
        name="spawn" + suffix, source=SOURCE, kernel="rain_spawn", global_size=(drops,), local_size=(64,),
        args=(Buffer("pos", "drops_pos", read_only=False), Buffer("vel", "drops_vel", read_only=False)) + rnd
        + (Image("rain_map", f"rain_map@{frame}"), cell, Scalar("wind", WIND), Scalar("rate", SPAWN_RATE),
           Scalar("frame", frame, "int32")),
        outputs=state, defines=defines, tolerance=EXACT,
        reference=lambda r: spawn_reference(r, frame, cfg["per_cluster"]),
        description="dead slots re-born on top of their cluster where the rain map is lower (random buffer)")
    update = PassSpec(
        name="update" + suffix, source=SOURCE, kernel="rain_update", global_size=(drops,), local_size=(64,),
        args=(Buffer("pos", "drops_pos", read_only=False), Buffer("vel", "drops_vel", read_only=False),
              Buffer("spos", "splash_pos", read_only=False), Buffer("svel", "splash_vel", read_only=False)) + rnd
        + (Image("rain_map", f"rain_map@{frame}"), Image("depth", f"depth@{frame}"), cell, Scalar("wind", WIND),
           Scalar("dt", DT_S), Scalar("frame", frame, "int32")) + _camera_args(size, frame),
        outputs=state + splash_state, defines=defines, tolerance=UPDATE_TOL,
        reference=lambda r: update_reference(r, frame, size),
        description="velocity, mass, wind; rain-map occlusion; depth-buffer collision -> 6 splash drops")
    expand = PassSpec(
        name="expand" + suffix, source=SOURCE, kernel="rain_expand", global_size=(drops * (1 + SPLASHES),),
        local_size=(64,),
        args=(Buffer("pos", "drops_pos"), Buffer("vel", "drops_vel"), Buffer("spos", "splash_pos"),
              Buffer("svel", "splash_vel"), Buffer("verts", f"verts@{frame}", read_only=False),
              Scalar("drop_count", drops, "int32"), cell) + _camera_args(size, frame),
        outputs=(Output(f"verts@{frame}", (drops * (1 + SPLASHES) * 4, 4)),), defines=defines, tolerance=EXACT,
        reference=lambda r: {f"verts@{frame}": expand_reference(r, size, cull, cfg["per_cluster"], frame)},
        description="points to camera-facing quads stretched along velocity, into a vertex buffer"
        + (" (cluster + particle frustum culling)" if cull else ""))
    return [spawn, update, expand]


def build(choices: frozenset[str], size: str) -> EffectPlan:
    cull = "cull" in choices
    passes = []
    for frame in range(SIZES[size]["frames"]):
        passes.extend(_frame_passes(size, frame, cull))
    math = "ieee" if "ieee" in choices else "relaxed"
    plan = EffectPlan("rain", "", size, scene(size), tuple(replace(p, math=math) for p in passes))
    return esram.planned(plan, choices, _esram_candidates(plan))


def _esram_candidates(plan: EffectPlan) -> tuple[str, ...]:
    """Xbox One ESRAM candidates in priority order (effects/esram.py): the particle state, the random buffer,
    each frame's depth buffer and rain map, then each frame's vertex buffer."""
    names = [n for s in plan.passes for n in s.output_names] + list(plan.resources)
    state = ("drops_pos", "drops_vel", "splash_pos", "splash_vel", "randoms")
    frames = sorted({n for n in names if n.startswith(("depth@", "rain_map@"))})
    return state + tuple(frames) + tuple(sorted({n for n in names if n.startswith("verts@")}))


def _splat(image, verts, size, frame, colour):
    """Draw each quad's streak (from its first two corners' midpoint along the streak) into `image`."""
    cam, tan = camera(frame), _tan(size)
    height, width = image.shape[:2]
    quads = verts.reshape(-1, 4, 4)
    quads = quads[quads[:, 0, 3] > 0]
    for kind, rgb in ((1.0, colour[0]), (2.0, colour[1])):
        q = quads[quads[:, 0, 3] == kind]
        for t in np.linspace(0.0, 1.0, 4):
            p = (q[:, 0, :3] + q[:, 1, :3]) * 0.5 * (1 - t) + (q[:, 2, :3] + q[:, 3, :3]) * 0.5 * t
            c = _to_view(p.astype(F32), cam)
            with np.errstate(divide="ignore", invalid="ignore"):
                sx = (c[:, 0] / (c[:, 2] * tan[0]) * 0.5 + 0.5) * width
                sy = (0.5 - c[:, 1] / (c[:, 2] * tan[1]) * 0.5) * height
            ok = (c[:, 2] > NEAR_M) & (sx >= 0) & (sy >= 0) & (sx < width) & (sy < height)
            image[sy[ok].astype(int), sx[ok].astype(int)] = rgb


def images(plan: EffectPlan, r) -> list[ImageSpec]:
    panels = []
    frames = SIZES[plan.size]["frames"]
    for frame in range(frames):
        shade = np.clip(1.0 - np.minimum(r[f"depth@{frame}"], 60.0) / 70.0, 0, 1) * 0.5
        image = np.repeat(shade[..., None], 3, axis=-1)
        _splat(image, r[f"verts@{frame}"], plan.size, frame, ((0.55, 0.75, 1.0), (1.0, 0.6, 0.2)))
        panels.append(Panel(f"frame {frame} (camera z {eye(frame)[2]:.2f} m): drops, splashes (orange)", image))
    last = frames - 1
    occ = r[f"rain_map@{last}"]
    top = np.repeat((occ / max(float(occ.max()), 1.0))[..., None] * 0.6, 3, axis=-1)
    origin = (camera_cell(last) - 1) * CLUSTER_M
    for name, rgb in (("drops_pos", (0.55, 0.75, 1.0)), ("splash_pos", (1.0, 0.6, 0.2))):
        p = r[name][r[name][:, 3] > 0]
        tx = ((p[:, 0] - origin[0]) / MAP_TEXEL_M).astype(int)
        tz = ((p[:, 2] - origin[1]) / MAP_TEXEL_M).astype(int)
        ok = (tx >= 0) & (tz >= 0) & (tx < top.shape[1]) & (tz < top.shape[0])
        top[tz[ok], tx[ok]] = rgb
    panels.append(Panel("top-down: rain map (occluder height) + 3x3 clusters, last frame", top[::-1]))
    return [ImageSpec(f"rain-{plan.variant}-{plan.size}.png", f"Rain ({plan.variant}, {plan.size})",
                      tuple(panels))]


EFFECT = Effect(name="rain", description="GPU rain: spawn from a rain map, update + depth collision + splashes, "
                "expand to sprite quads", passes=PASS_NAMES, variants=VARIANTS, build=build, images=images,
                exclusive=EXCLUSIVE)
