"""Per-kernel r600 compiles (one failing kernel is not its file's end) and the VLIW listing figures."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from gcnsim.compile import compile_source
from gcnsim.compile.terascale import PartialCompile, vliw_fields
from gcnsim.compile.vliw_listing import listing_statistics
from gcnsim.errors import BadInput
from gcnsim.paths import SHADERS_DIR

RAIN = SHADERS_DIR / "rain" / "rain.cl"
STARTER = SHADERS_DIR / "starter"
GCNSIM = str(Path(sys.executable).with_name("gcnsim"))

LISTING = """\
\tALU 4, @4, KC0[CB0:0-32], KC1[]
\tCF_END
\tFetch clause starting at 2:
\t  VTX_READ_32 T2.X, T2.X, 0, #1
\tALU clause starting at 4:
\t  MULLO_INT * T0.Y, KC0[1].Z, T1.X,
\t  ADD_INT T0.X, PS, T0.X,
\t  LSHL * T0.W, PV.W, literal.x,
\t2(2.802597e-45), 0(0.000000e+00)
\t  GROUP_BARRIER
\tALU clause starting at 9:
\t  MOV T0.X, T1.X,
\t  MOV T0.Y, T1.Y,
\t  MOV T0.Z, T1.Z,
\t  MOV * T0.W, T1.W,
"""


def test_listing_counts_bundles_by_their_star_and_skips_literals():
    # bundles: {MULLO_INT*}, {ADD_INT, LSHL*}, {GROUP_BARRIER} (clause end closes it), {MOV x4*}: 4 bundles, 8 ops
    stats = listing_statistics(LISTING)
    assert stats == {"alu_clauses": 2.0, "fetch_clauses": 1.0, "bundles": 4.0, "alu_slots_filled": 8.0,
                     "slots_per_bundle": 2.0}


MIXED = """
__kernel void fine(__global float *o) { o[get_global_id(0)] = 1.0f; }
__kernel void unresolved(read_only image2d_t img, __global uint4 *o) { o[0] = read_imageui(img, (int2)(0, 0)); }
__kernel void other(__global float4 *o) { o[0] = 2.0f; }
"""


@pytest.fixture(scope="module")
def mixed(tmp_path_factory):
    path = tmp_path_factory.mktemp("r600") / "mixed.cl"
    path.write_text(MIXED)
    return path


def test_a_failing_kernel_does_not_take_the_others_with_it(mixed):
    with pytest.raises(PartialCompile) as caught:
        compile_source(mixed, "hd5870")
    partial = caught.value
    assert sorted(k.name for k in partial.kernels) == ["fine", "other"]
    assert [f.name for f in partial.failures] == ["unresolved"]
    assert all("read_imageui" in f.reason and "0x" not in f.reason for f in partial.failures)
    assert partial.exit_code == 2
    (ok,) = compile_source(mixed, "hd5870", kernel="fine")
    assert ok.statistics["bundles"] > 0 and ok.code_bytes > 0
    with pytest.raises(BadInput, match="kernel unresolved calls _Z12read_imageui"):
        compile_source(mixed, "hd5870", kernel="unresolved")


def test_llvm_crash_is_a_reason_naming_the_kernel():
    with pytest.raises(BadInput, match="crashed on kernel live_200 .*register allocation failed"):
        compile_source(STARTER / "vgpr_pressure.cl", "hd5870", kernel="live_200")


def test_every_effect_kernel_compiles_for_cypress_with_images_as_tex_and_rat():
    kernels = {k.name: k for k in compile_source(RAIN, "hd5870", include_dirs=(SHADERS_DIR,))}
    assert sorted(kernels) == ["rain_expand", "rain_spawn", "rain_update"]
    update = kernels["rain_update"]
    assert "TEX_SAMPLE" in update.isa_text and "RID:2" in update.isa_text and "RID:3" in update.isa_text
    assert [(b["kind"], b["id"], b.get("arg")) for b in update.resources if b["kind"] == "tex"] == \
        [("tex", 2, 6), ("tex", 3, 7)]


def test_llvm_failures_with_a_remedy_compile_and_say_so():
    # ssr_mask: images reach a helper LLVM did not inline, and a float2 is widened into a float4
    (mask,) = compile_source(SHADERS_DIR / "ssr" / "ssr.cl", "hd5870", kernel="ssr_mask",
                             include_dirs=(SHADERS_DIR,))
    assert any("internalize,inline,globaldce" in w for w in mask.warnings)
    assert any("opt-16" in c for c in mask.command)


def test_vliw_fields_have_no_gcn_only_fields():
    (k,) = compile_source(STARTER / "copy.cl", "hd5870")
    fields = vliw_fields(k)
    assert not {"vgprs", "sgprs", "vgpr_spills", "sgpr_spills", "compiler_waves_per_simd"} & set(fields)
    assert fields["gprs_128bit"] == k.config_registers[0x288D4] & 0xFF
    assert 1 <= fields["slots_per_bundle"] <= 5


def test_compile_json_on_hd5870_is_honest():
    proc = subprocess.run([GCNSIM, "compile", str(STARTER / "copy.cl"), "--target",
                           "hd5870", "--json"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    (row,) = json.loads(proc.stdout)["kernels"]
    assert "sgprs" not in row and "vgprs" not in row and row["gprs_128bit"] > 0 and row["bundles"] > 0
    text = subprocess.run([GCNSIM, "compile", str(STARTER / "vgpr_pressure.cl"), "--target", "hd5870"],
                          capture_output=True, text=True)
    assert text.returncode == 2 and "1 of 10 kernels do not compile" in text.stderr and "Traceback" not in text.stderr


def test_mad_packing_is_read_from_the_listing():
    from gcnsim.compile.vliw_listing import opcode_count
    per_bundle = {}
    for width in (1, 2):
        (k,) = compile_source(SHADERS_DIR / "microbench" / "vliw_mad.cl", "hd5870", defines={"W": width, "MADS": 64})
        mads = opcode_count(k.isa_text, "MULADD")
        assert mads >= 64 * width - 1
        per_bundle[width] = mads / k.statistics["bundles"]
    assert 0.9 <= per_bundle[1] <= 1.0 and 1.5 <= per_bundle[2] <= 2.0     # one chain per slot, two side by side
