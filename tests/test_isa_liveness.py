"""Live-register analysis over the CFG: straight-line code, branches, loops, dead writes, the peak's source line."""
from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from gcnsim.isa import liveness, parse_program


def prog(body: str, gen: str = "gfx7"):
    return parse_program("k:\n" + body, kernel="k", generation=gen)


def test_straight_line_counts_and_peak():
    p = prog("""
    v_mov_b32_e32 v0, 1
    v_mov_b32_e32 v1, 2
    v_mov_b32_e32 v2, 3
    v_add_f32_e32 v0, v0, v1
    v_add_f32_e32 v0, v0, v2
    buffer_store_dword v0, off, s[0:3], 0
    s_endpgm
""")
    live = liveness(p)
    assert live.live_vgprs == (1, 2, 3, 3, 2, 1, 0)
    assert [live.live_vgprs_before(i) for i in range(7)] == [0, 1, 2, 3, 2, 1, 0]
    assert [live.live_vgprs_after(i) for i in range(7)] == [1, 2, 3, 2, 1, 0, 0]
    assert live.peak_vgprs == 3 and live.peak_vgpr_index == 2
    assert live.vgprs_live_at(3) == (0, 1, 2)
    assert live.sgprs_live_at(5) == (0, 1, 2, 3) and live.peak_sgprs == 4


def test_dead_write_still_occupies_registers_at_its_instruction():
    p = prog("""
    buffer_load_dwordx4 v[0:3], off, s[0:3], 0
    buffer_store_dword v0, off, s[0:3], 0
    s_endpgm
""")
    live = liveness(p)
    assert live.live_vgprs[0] == 4 and live.live_vgprs_after(0) == 1


def test_value_live_across_a_skipped_branch():
    # v1 is defined before the if, read after it: live through the branch and inside the then-block
    p = prog("""
    v_mov_b32_e32 v1, 7
    v_cmp_lt_f32_e32 vcc, 0, v0
    s_and_saveexec_b64 s[2:3], vcc
    s_cbranch_execz .LBB0_2
    v_mov_b32_e32 v2, 1
    v_add_f32_e32 v0, v0, v2
.LBB0_2:
    s_or_b64 exec, exec, s[2:3]
    v_add_f32_e32 v0, v0, v1
    s_endpgm
""")
    assert [b.successors for b in p.blocks] == [(2, 1), (2,), ()]
    live = liveness(p)
    assert live.vgprs_live_at(4) == (0, 1)          # in the then-block, v1 waits for the join
    assert live.live_vgprs[4] == 3 and live.peak_vgprs == 3
    assert live.sgprs_live_at(4) == (2, 3)          # the saved EXEC mask is live until the join


def test_loop_keeps_loop_carried_values_live():
    p = prog("""
    v_mov_b32_e32 v5, 0
    s_mov_b32 s4, 10
.LBB0_1:
    v_mov_b32_e32 v6, 2.0
    v_mac_f32_e32 v5, v6, v0
    s_add_i32 s4, s4, -1
    s_cmp_lg_u32 s4, 0
    s_cbranch_scc1 .LBB0_1
    buffer_store_dword v5, off, s[0:3], 0
    s_endpgm
""")
    assert [b.successors for b in p.blocks] == [(1,), (1, 2), ()]
    live = liveness(p)
    # v0 (read every iteration) and v5 (the accumulator) are live at the loop head and at the back edge
    assert live.vgprs_live_at(2) == (0, 5)
    assert live.vgprs_live_at(6) == (0, 5)
    assert live.peak_vgprs == 3
    assert 4 in live.sgprs_live_at(6) and 4 in live.sgprs_live_at(2)


def test_unconditional_branch_has_no_fall_through():
    p = prog("""
    s_branch .LBB0_2
    v_mov_b32_e32 v9, 0
.LBB0_2:
    s_endpgm
""")
    assert [b.successors for b in p.blocks] == [(2,), (2,), ()]
    assert liveness(p).peak_vgprs == 1              # the unreachable write still counts at its own instruction


def test_peak_source_line_from_loc():
    p = parse_program("""k:
    .file 1 "dir" "fx.cl"
    .loc 1 10 0
    v_mov_b32_e32 v0, 0
    .loc 1 12 3
    v_mov_b32_e32 v1, 0
    .loc 1 0 0
    v_mov_b32_e32 v2, 0
    .loc 1 14 3
    v_add_f32_e32 v0, v0, v1
    v_add_f32_e32 v0, v0, v2
    s_endpgm
""", kernel="k", generation="gfx9")
    assert [i.source_line for i in p.instructions] == ["fx.cl:10", "fx.cl:12", None, "fx.cl:14", "fx.cl:14",
                                                       "fx.cl:14"]
    live = liveness(p)
    assert live.peak_vgprs == 3 and live.peak_vgpr_index == 2
    assert live.peak_vgpr_source_line == "fx.cl:12"   # line 0 = no location: the nearest preceding line


def test_empty_program():
    live = liveness(prog(""))
    assert live.peak_vgprs == 0 and live.peak_vgpr_index == -1 and live.peak_vgpr_source_line is None


def test_exec_skip_edge_without_a_branch():
    # LLVM drops s_cbranch_execz around short regions; the lanes the region switches off still need v1 = 7
    p = prog("""
    v_mov_b32_e32 v1, 7
    v_cmp_lt_f32_e32 vcc, 0, v0
    s_and_saveexec_b64 s[2:3], vcc
    v_mov_b32_e32 v1, 1
    s_or_b64 exec, exec, s[2:3]
    v_add_f32_e32 v0, v0, v1
    s_endpgm
""")
    from gcnsim.isa.liveness import exec_skip_edges
    assert exec_skip_edges(p) == [(2, 4)]
    live = liveness(p)
    assert live.vgprs_live_at(2) == (0, 1) and live.live_vgprs_after(2) == 2   # without the edge v1 is dead here


def test_if_else_masks_pair_up():
    p = prog("""
    v_cmp_lt_f32_e32 vcc, 0, v0
    s_and_saveexec_b64 s[4:5], vcc
    s_xor_b64 s[4:5], exec, s[4:5]
    v_sqrt_f32_e32 v6, v0
    s_andn2_saveexec_b64 s[4:5], s[4:5]
    v_mov_b32_e32 v6, 0
    s_or_b64 exec, exec, s[4:5]
    v_add_f32_e32 v0, v0, v6
    s_endpgm
""")
    from gcnsim.isa.liveness import exec_skip_edges
    assert exec_skip_edges(p) == [(1, 4), (4, 6)]
    # the else-region's write of v6 does not end the then-value's life: the then-lanes still hold it
    assert liveness(p).vgprs_live_at(4) == (0, 6)


_OPS = st.tuples(st.sampled_from(["mov", "add", "mac"]), st.integers(0, 7), st.integers(0, 7), st.integers(0, 7))


@settings(max_examples=150, deadline=None)
@given(st.lists(_OPS, max_size=25))
def test_straight_line_matches_brute_force(ops):
    """Against the definition: r is live before i if some later instruction reads r with no write in between,
    and r may hold a value there (a kernel input v0..v2 or written earlier)."""
    text = {"mov": "v_mov_b32_e32 v{d}, 0", "add": "v_add_f32_e32 v{d}, v{a}, v{b}",
            "mac": "v_mac_f32_e32 v{d}, v{a}, v{b}"}
    lines = [text[kind].format(d=d, a=a, b=b) for kind, d, a, b in ops]
    p = prog("".join(f"    {ln}\n" for ln in lines) + "    s_endpgm\n")
    live = liveness(p)
    reads = [{a, b} | ({d} if kind == "mac" else set()) if kind != "mov" else set() for kind, d, a, b in ops]
    writes = [{d} for _, d, _, _ in ops]
    for i in range(len(ops)):
        expected = set()
        for r in range(8):
            for j in range(i, len(ops)):
                if r in reads[j]:
                    expected.add(r)
                    break
                if r in writes[j]:
                    break
        available = {0, 1, 2}.union(*writes[:i])
        assert set(live.vgprs_live_at(i)) == expected & available
