"""gi (runtime), pom and rain built as a console HLSL compiler builds them (shaders/common/console_math.h), as the
fog and SSR are: on the compiled bonaire ISA the relaxed default has no IEEE divide (v_div_scale / v_div_fmas),
no 64-bit address arithmetic and no 64-bit work-item ids; the ieee variant is the same source built without
-cl-fast-relaxed-math; both match their references (tests/test_gi.py, test_pom.py, test_rain.py run them)."""
from __future__ import annotations

import pytest

from effects.registry import get_effect
from effects.runner import build_settings, source_path
from gcnsim.compile import compile_source
from test_fog_relaxed import _count, address_pairs

pytestmark = pytest.mark.toolchain
# LLVM folds a per-lane choice between two loads into one load through a selected address and computes that one in
# 64 bits (the source has no 64-bit arithmetic; an HLSL compiler keeps two loads): the ambient-cube face in
# gi_runtime (a v_lshl_b64 of the selected offset), drop or splash state in rain_expand (pointer select + v_addc)
SELECTED_ADDRESSES = {"gi_runtime": 1, "rain_expand": 2}


def _kernels(effect: str, variant: str) -> dict[str, object]:
    kernels = {}
    for spec in get_effect(effect).plan(variant, "small").passes:
        if spec.kernel not in kernels:
            kernels[spec.kernel] = (spec, compile_source(source_path(spec), "ps4", kernel=spec.kernel,
                                                         **build_settings(spec))[0])
    return kernels


@pytest.mark.parametrize("effect", ["gi", "pom", "rain"])
def test_relaxed_build_on_bonaire(effect):
    for name, (spec, kernel) in _kernels(effect, "default").items():
        assert spec.math == "relaxed", name
        assert _count(kernel, "v_div_scale") == 0 and _count(kernel, "v_div_fmas") == 0, name
        pairs = address_pairs(kernel.isa_text)
        assert len(pairs) == SELECTED_ADDRESSES.get(name, 0), (name, pairs)
        assert _count(kernel, "v_mad_u64_u32") == 0, name
        assert _count(kernel, "buffer_load_ushort") == 0 and _count(kernel, "buffer_store_short") == 0, name


@pytest.mark.parametrize("effect", ["gi", "pom", "rain"])
def test_ieee_variant_is_the_same_source(effect):
    fx = get_effect(effect)
    relaxed, ieee = fx.plan("default", "small"), fx.plan("ieee", "small")
    assert [(p.source, p.kernel, dict(p.defines)) for p in relaxed.passes] == \
        [(p.source, p.kernel, dict(p.defines)) for p in ieee.passes]
    assert all(p.math == "ieee" and not build_settings(p)["fast_math"] for p in ieee.passes)
