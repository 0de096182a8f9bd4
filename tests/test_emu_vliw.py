"""The Evergreen emulator: bundle semantics on hand-checked listings (every read before any write, PV/PS from the
previous bundle, literals, predication), the r600 ABI on small kernels, and launches against PoCL."""
from __future__ import annotations

import numpy as np
import pytest

from gcnsim.compile import compile_source
from gcnsim.emu.check import compare_outputs, unorm_image_names
from gcnsim.emu_vliw import VliwRunaway, emulate
from gcnsim.emu_vliw.abi import lay_out
from gcnsim.emu_vliw.alu import run_alu_clause
from gcnsim.emu_vliw.machine import BlockState
from gcnsim.emu_vliw.program import parse_program
from gcnsim.launch import BufferArg, Launch, ScalarArg
from gcnsim.launchfile import launch_defines, load_launch
from gcnsim.paths import SHADERS_DIR
from gcnsim.pocl import run_launch

LAUNCHES = SHADERS_DIR / "launches"

SWAP = """\
\tALU 5, @2, KC0[CB0:0-32], KC1[]
\tCF_END
\tALU clause starting at 2:
\t  MOV   T2.X, T3.X,
\t  MOV * T3.X, T2.X,
\t  ADD_INT   T4.X, PV.X, literal.x,
\t  MULLO_INT * T4.Y, PV.X, KC0[0].Y,
\t7(9.809089e-45), 0(0.000000e+00)
\t  ADD_INT * T4.Z, PS, 1,
\t  MOV * T4.W, PV.Z,
"""


class _Ctx:
    def constant(self, buffer, dword):
        return [0, 3][dword] if dword < 2 else 0

    def unsupported(self, what):
        return AssertionError(what)


def _state(lanes=4, registers=8):
    st = BlockState(lanes=lanes, gpr=np.zeros((registers, 4, lanes), np.uint32), active=np.ones(lanes, bool),
                    group_of_lane=np.zeros(lanes, int), wave_of_lane=np.zeros(lanes, int),
                    lds=np.zeros((1, 4), np.uint32))
    return st


def test_slots_follow_destination_channel_and_order():
    program = parse_program(SWAP)
    b = program.alu_clauses[2]
    assert [[op.slot for op in bundle.ops] for bundle in b] == [[0, 4], [0, 4], [2], [3]]
    assert b[1].literals == (7, 0)


def test_bundle_reads_before_writes_and_pv_ps_forwarding():
    program = parse_program(SWAP)
    st = _state()
    st.gpr[2, 0], st.gpr[3, 0] = 10, 20
    run_alu_clause(st, _Ctx(), program.cf[0], program.alu_clauses[2])
    assert list(st.gpr[2, 0]) == [20] * 4 and list(st.gpr[3, 0]) == [10] * 4     # a swap: reads see old values
    assert list(st.gpr[4, 0]) == [27] * 4           # PV.X = T2.X's new value 20 (X slot), + literal 7
    assert list(st.gpr[4, 1]) == [60] * 4           # the same PV.X (not the T-slot MOV's 10) times KC0[0].Y = 3
    assert list(st.gpr[4, 2]) == [61] * 4           # PS = the previous bundle's T slot (MULLO_INT) + 1
    assert list(st.gpr[4, 3]) == [61] * 4           # PV.Z: a lone vector op sits in its channel's slot


PREDICATED = """\
\tALU 3, @2, KC0[], KC1[]
\tCF_END
\tALU clause starting at 2:
\t  PRED_SETGT_INT * Pred,PredicateBit (MASKED), T0.X, 1,
\t  MOV * T1.X, 1.0, Pred_sel_zero
\t  MOV * T1.Y, 1.0, Pred_sel_one
"""


def test_predicate_selects_lanes():
    program = parse_program(PREDICATED)
    st = _state()
    st.gpr[0, 0] = [0, 1, 2, 3]
    run_alu_clause(st, _Ctx(), program.cf[0], program.alu_clauses[2])
    one = np.float32(1).view(np.uint32)
    assert list(st.gpr[1, 0] == one) == [True, True, False, False]
    assert list(st.gpr[1, 1] == one) == [False, False, True, True]


ABI_SOURCE = """
__kernel void abi(__global uint *out, char c, short s, float4 f4, float3 f3, int2 i2, float16 f16, uint u) {
    size_t g = get_global_id(0) + get_global_size(0) * get_global_id(1);
    __global uint *o = out + g;      /* strided: LLVM 16 r600 cannot select the uint4 stores it would merge */
    o[0 * 64] = get_work_dim(); o[1 * 64] = get_global_size(0); o[2 * 64] = get_global_size(1); o[3 * 64] = get_local_size(0);
    o[4 * 64] = get_local_size(1); o[5 * 64] = get_num_groups(0); o[6 * 64] = get_num_groups(1); o[7 * 64] = get_group_id(1);
    o[8 * 64] = get_local_id(1); o[9 * 64] = (uint)(c + s); o[10 * 64] = as_uint(f4.w + f3.z); o[11 * 64] = (uint)(i2.y - i2.x);
    o[12 * 64] = as_uint(f16.sf); o[13 * 64] = u; o[14 * 64] = get_global_offset(0); o[15 * 64] = get_local_id(0);
}
"""


def _abi_launch():
    out = BufferArg("out", np.zeros(16 * 64, np.uint32))
    scalars = [ScalarArg("c", np.array(-3, np.int8)), ScalarArg("s", np.array(300, np.int16)),
               ScalarArg("f4", np.array([1, 2, 3, 4.5], np.float32)), ScalarArg("f3", np.array([5, 6, 7.25], np.float32)),
               ScalarArg("i2", np.array([9, 40], np.int32)), ScalarArg("f16", np.arange(16, dtype=np.float32) + 0.5),
               ScalarArg("u", np.array(0xDEADBEEF, np.uint32))]
    return Launch("abi", (8, 8), (4, 2), (out, *scalars))


def test_abi_matches_pocl(tmp_path):
    path = tmp_path / "abi.cl"
    path.write_text(ABI_SOURCE)
    (kernel,) = compile_source(path, "hd5870")
    launch = _abi_launch()
    ours = emulate(kernel, launch).outputs["out"]
    assert np.array_equal(ours, run_launch(path, launch)["out"])
    assert list(ours[:9 * 64:64]) == [2, 8, 8, 4, 2, 2, 4, 0, 0]


def test_abi_layout_aligns_within_the_explicit_area():
    layout = lay_out("abi", 0, (), _abi_launch())
    offsets = {s.name: s.offset_bytes for s in layout.slots}
    # out at 36; char 40; short 42; float4 16-aligned from byte 36 (36 + 16); float3 as float4; float16 64-aligned
    assert offsets == {"out": 36, "c": 40, "s": 42, "f4": 52, "f3": 68, "i2": 84, "f16": 100, "u": 164}
    assert list(layout.cb0[:9]) == [2, 4, 1, 8, 8, 1, 4, 2, 1]
    assert list(layout.cb0[42:46]) == [2, 0, 0, 0]      # work_dim, then the global offsets, after byte 168


@pytest.mark.parametrize("name", ["copy", "alu", "lds", "atomics", "types", "many_args", "images", "images_half",
                                  "native_math", "starter_samplers_sampler_per_texture",
                                  "starter_lds_reduce_lds_reduce_256", "microbench_lds_stride_lds_stride"])
def test_launch_matches_pocl(name):
    path = LAUNCHES / f"{name}.toml"
    launch = load_launch(path)
    source = SHADERS_DIR / __import__("tomllib").loads(path.read_text())["source"]
    defines = launch_defines(path)
    (kernel,) = compile_source(source, "hd5870", kernel=launch.kernel, defines=defines)
    run = emulate(kernel, launch)
    checks = compare_outputs(run.outputs, run_launch(source, launch, defines=defines), "PoCL",
                             unorm_image_names(launch))
    assert all(c.ok for c in checks), [c.describe() for c in checks if not c.ok]
    totals = run.streams.totals()
    assert totals["bundles"] == run.counts["bundles"] and totals["waves"] == run.streams.waves > 0
    assert all(run.streams.wave(w).size for w in range(run.streams.waves))


def test_runaway_loop_is_a_kernel_failure():
    launch = load_launch(LAUNCHES / "spin.toml")
    (kernel,) = compile_source(SHADERS_DIR / "launches" / "spin.cl", "hd5870")
    with pytest.raises(VliwRunaway, match="LOOP_START_DX10"):
        emulate(kernel, launch, max_bundles=20000)


def test_unknown_listing_is_bad_input_naming_kernel_and_line():
    from gcnsim.errors import BadInput
    with pytest.raises(BadInput, match=r"kernel k: ALU opcode FROB_INT \(FROB_INT"):
        program = parse_program("\tALU 0, @2, KC0[], KC1[]\n\tCF_END\n\tALU clause starting at 2:\n"
                                "\t  FROB_INT * T0.X, T1.X,\n", "k")
        st = _state()
        ctx = _Ctx()
        ctx.unsupported = lambda what: BadInput(f"kernel k: {what}")
        run_alu_clause(st, ctx, program.cf[0], program.alu_clauses[2])
    with pytest.raises(BadInput, match="kernel k: r600 listing line 'WAIT_ACK 3'"):
        parse_program("\tWAIT_ACK 3\n", "k")
