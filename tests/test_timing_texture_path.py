"""The texture path in the cycle loop (issue 10): microbenchmarks (shaders/microbench/texture_rate.cl: REPS fetches
per work-item at distinct addresses every wave shares) whose per-wave cost, measured as the extra cycles of 16 more
fetches per wave on one CU, is GPUOpen's published rate ("Understanding memory coalescing on GCN": 4 clocks a
wave for a coalesced single-channel buffer load, 16 for a multi-channel one, image instructions at 4 addresses a
clock, 128-bit filtered texels at a quarter rate), trilinear/3-D linear in two steps (the inference in
_gcn.toml), and sebbbi's measured GCN2 ratio of 1-D linear loads to 2-D loads (perftest README, ±20 %)."""
from __future__ import annotations

import functools

import numpy as np
import pytest

from gcnsim.api import compile_kernel, emulate_launch, parse
from gcnsim.launch import BufferArg, ImageArg, Launch, SamplerArg
from gcnsim.paths import SHADERS_DIR
from gcnsim.targets import load_target, with_overrides
from gcnsim.timing import simulate_dispatch

pytestmark = pytest.mark.toolchain
SOURCE = SHADERS_DIR / "microbench" / "texture_rate.cl"
WAVES = 40                  # one CU, every wave slot: the vector-memory unit is the limit
CHANNELS = {"r32f": 1, "rgba32f": 4}


def _args(kernel: str, reps: int, fmt: str, filtering: str) -> tuple:
    dst = BufferArg("dst", np.zeros(WAVES * 64 * 4, np.float32))
    if kernel.startswith("buffer"):
        count = 64 * reps * (4 if kernel == "buffer4" else 1)
        return BufferArg("src", np.ones(count, np.float32), read_only=True), dst
    depth, dims = (2, 3) if kernel == "sample3d" else (1, 2)
    height, width = (8 * reps, 8) if kernel == "load2d" else (8, 64)
    image = ImageArg("src", np.ones((depth, height, width, CHANNELS[fmt]), np.float32), fmt, dims=dims)
    if kernel == "load2d":
        return image, dst
    return image, SamplerArg("smp", filtering=filtering), dst


@functools.lru_cache(maxsize=None)
def cycles(kernel: str, reps: int, fmt: str = "r32f", filtering: str = "nearest", target: str = "ps4") -> int:
    tgt = with_overrides(load_target(target), {"cus": 1})
    compiled = compile_kernel(SOURCE, tgt, kernel=kernel, defines={"REPS": str(reps)})
    program = parse(compiled, tgt)
    launch = Launch(kernel=kernel, global_size=(WAVES * 64,), local_size=(64,),
                    args=_args(kernel, reps, fmt, filtering))
    trace = emulate_launch(compiled, program, launch).trace
    return simulate_dispatch(trace, program, tgt, kernel=compiled).cycles


def per_wave(kernel: str, **options) -> float:
    """Cycles one more fetch costs per wave: (32 fetches - 16 fetches) over 16 x WAVES wave instructions."""
    return (cycles(kernel, 32, **options) - cycles(kernel, 16, **options)) / (16 * WAVES)


@pytest.mark.parametrize("kernel, options, clocks", [
    ("buffer1", {}, 4),                                           # single-channel, coalesced
    ("buffer4", {}, 16),                                          # multi-channel
    ("load2d", {"fmt": "r32f"}, 16),                              # 4 addresses a clock
    ("load2d", {"fmt": "rgba32f"}, 16),                           # four 128-bit point texels a clock
    ("sample2d", {"fmt": "r32f", "filtering": "nearest"}, 16),
    ("sample2d", {"fmt": "r32f", "filtering": "linear"}, 16),     # one filtered quad a clock
    ("sample2d", {"fmt": "rgba32f", "filtering": "linear"}, 64),  # 128-bit filtered: quarter rate
    ("sample3d", {"fmt": "r32f", "filtering": "linear"}, 32),     # 3-D linear: two bilinear steps
])
def test_per_wave_clocks_are_gpuopens_rates(kernel, options, clocks):
    assert per_wave(kernel, **options) == pytest.approx(clocks, abs=1.0)


def test_sebbbi_1d_linear_loads_against_2d_loads():
    """perftest (R9 390X, GCN2), read as rates relative to a random RGBA8 load: 1-D linear loads about 4x, 2-D
    loads 0.89x, so a 2-D load costs about 4 / 0.89 = 4.5 times a 1-D linear one per wave (±20 %)."""
    linear_1d = per_wave("buffer1")
    texture_2d = per_wave("load2d", fmt="r32f")
    assert texture_2d / linear_1d == pytest.approx(4.0 / 0.89, rel=0.2)
