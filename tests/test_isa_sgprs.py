"""SGPR breakdown: image descriptors, samplers, buffer descriptors and user data, overall and at the SGPR peak."""
from __future__ import annotations

import shutil

import pytest

from gcnsim.isa import liveness, parse_program
from gcnsim.isa.sgprs import sgpr_breakdown
from gcnsim.paths import SHADERS_DIR

TWO_TEXTURES = """k:
    s_load_dwordx8 s[8:15], s[0:1], 0x0
    s_load_dwordx4 s[16:19], s[0:1], 0x8
    s_load_dwordx8 s[20:27], s[0:1], 0x10
    s_load_dwordx4 s[28:31], s[0:1], 0x18
    s_load_dwordx4 s[32:35], s[0:1], 0x20
    s_waitcnt lgkmcnt(0)
    image_sample v[2:5], v[0:1], s[8:15], s[16:19] dmask:0xf
    image_sample v[6:9], v[0:1], s[20:27], s[28:31] dmask:0xf
    s_waitcnt vmcnt(0)
    v_add_f32_e32 v2, v2, v6
    buffer_store_dword v2, v0, s[32:35], 0 offen
    s_endpgm
"""


def test_breakdown_counts_descriptors_and_peak_roles():
    program = parse_program(TWO_TEXTURES, kernel="k", generation="gfx7")
    live = liveness(program)
    b = sgpr_breakdown(program, live)
    assert (b.image_descriptors, b.samplers, b.buffer_descriptors) == (2, 2, 1)
    assert (b.image_descriptor_sgprs, b.sampler_sgprs, b.buffer_descriptor_sgprs) == (16, 8, 4)
    assert b.user_data_sgprs == 2                       # the pointer in s[0:1]
    # the peak is the last descriptor load: s[0:1] dies there, all five descriptors are live
    assert live.peak_sgprs == 28 and dict(b.peak_by_role) == {"image": 16, "sampler": 8, "buffer": 4, "other": 0}
    assert "at the SGPR peak (28): 16 image, 8 sampler, 4 buffer;" in b.summary()


@pytest.mark.toolchain
@pytest.mark.skipif(shutil.which("clang-16") is None, reason="clang-16 not installed")
def test_one_sampler_per_texture_costs_sgprs():
    """The talk's DX9-style lesson on real code: per-texture samplers hold more sampler SGPRs than a shared one."""
    source = SHADERS_DIR / "starter" / "samplers.cl"
    if not source.is_file():
        pytest.skip("shaders/starter/samplers.cl not present")
    from gcnsim.compile import compile_source
    from gcnsim.isa import program_from_kernel
    by_name = {}
    for kernel in compile_source(source, "ps4"):
        program = program_from_kernel(kernel)
        by_name[kernel.name] = sgpr_breakdown(program, liveness(program))
    if not {"sampler_per_texture", "sampler_shared"} <= set(by_name):
        pytest.skip("samplers.cl no longer has the per-texture/shared pair")
    per, shared = by_name["sampler_per_texture"], by_name["sampler_shared"]
    assert per.samplers > shared.samplers == 1
    assert dict(per.peak_by_role)["sampler"] > dict(shared.peak_by_role)["sampler"]
