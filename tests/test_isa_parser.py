"""ISA parser: operand syntax, encodings and sizes, defs/uses and implicit registers, waitcnt, errors, fuzzing."""
from __future__ import annotations

import shutil
import struct
import subprocess

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gcnsim.errors import BadInput
from gcnsim.isa import IsaParseError, UnknownOpcode, parse_program
from gcnsim.isa.optable import expand_braces, load_table, op_info


def one(line: str, gen: str = "gfx7"):
    program = parse_program(f"k:\n\t{line}\n\ts_endpgm\n", kernel="k", generation=gen)
    return program.instructions[0]


def test_registers_and_ranges():
    ins = one("s_load_dwordx4 s[8:11], s[0:1], 0x9")
    assert [(o.kind, o.index, o.count) for o in ins.operands] == [("sgpr", 8, 4), ("sgpr", 0, 2), ("imm", 0, 1)]
    assert ins.operands[2].value == 9
    assert ins.defs == (("sgpr", 8), ("sgpr", 9), ("sgpr", 10), ("sgpr", 11))
    assert ins.uses == (("sgpr", 0), ("sgpr", 1))
    assert ins.unit == "smem" and ins.encoding == "SMRD" and ins.size_bytes == 4
    ttmp = one("s_mov_b64 ttmp[2:3], exec")
    assert ttmp.operands[0].kind == "ttmp" and ttmp.operands[1].kind == "special" and ttmp.operands[1].count == 2


def test_inline_constants_and_literals():
    ins = one("v_mad_f32 v16, v13, 0.5, -v16")
    assert ins.operands[2].kind == "inline" and ins.operands[2].value == 0.5
    assert ins.operands[3].neg and ins.operands[3].kind == "vgpr"
    assert one("v_mov_b32_e32 v0, 64").operands[1].kind == "inline"
    assert one("v_mov_b32_e32 v0, -16").operands[1].value == -16
    lit = one("v_mov_b32_e32 v0, 0x3fc00000")
    assert lit.operands[1].kind == "literal" and lit.operands[1].value == 0x3FC00000 and lit.size_bytes == 8
    flt = one("v_mov_b32_e32 v0, 1.5")
    assert flt.operands[1].kind == "literal" and flt.operands[1].value == struct.unpack("<I", struct.pack("<f", 1.5))[0]
    assert one("v_mov_b32_e32 v0, -17").operands[1].value == 0xFFFFFFEF
    # 1/(2*pi) is an inline constant from GFX8 on only
    assert one("v_mov_b32_e32 v0, 0.15915494", "gfx8").operands[1].kind == "inline"
    assert one("v_mov_b32_e32 v0, 0.15915494", "gfx7").operands[1].kind == "literal"


def test_abs_neg_sext_modifiers():
    ins = one("v_cmp_nlt_f32_e64 s[10:11], |v4|, -s12")
    assert ins.encoding == "VOP3" and ins.size_bytes == 8 and ins.modifiers["e64"]
    assert ins.operands[1].abs and not ins.operands[1].neg
    assert ins.operands[2].neg and ins.operands[2].kind == "sgpr"
    both = one("v_add_f32_e64 v0, -|v1|, neg(v2) clamp mul:2")
    assert both.operands[1].neg and both.operands[1].abs and both.operands[2].neg
    assert both.modifiers["clamp"] is True and both.modifiers["mul"] == 2
    sdwa = one("v_add_f32_sdwa v0, sext(v1), abs(v2) dst_sel:WORD_1 dst_unused:UNUSED_PAD src0_sel:BYTE_0 "
               "src1_sel:DWORD", "gfx8")
    assert sdwa.encoding == "SDWA" and sdwa.size_bytes == 8 and sdwa.operands[1].sext and sdwa.operands[2].abs
    assert sdwa.modifiers["src0_sel"] == "BYTE_0"
    dpp = one("v_mov_b32_dpp v0, v1 quad_perm:[1,0,3,2] row_mask:0xf bank_mask:0xf", "gfx9")
    assert dpp.encoding == "DPP" and dpp.modifiers["quad_perm"] == (1, 0, 3, 2) and dpp.modifiers["row_mask"] == 15


def test_memory_modifiers():
    ins = one("buffer_load_dword v2, v[0:1], s[0:3], 0 addr64 offset:16 glc slc")
    assert ins.unit == "vmem_load" and ins.encoding == "MUBUF" and ins.size_bytes == 8
    assert ins.modifiers["addr64"] and ins.modifiers["glc"] and ins.modifiers["slc"] and ins.modifiers["offset"] == 16
    assert ins.defs == (("vgpr", 2),) and ("sgpr", 3) in ins.uses and ("vgpr", 1) in ins.uses
    ds = one("ds_read2_b32 v[0:1], v2 offset0:1 offset1:2")
    assert ds.unit == "lds" and ds.modifiers["offset0"] == 1 and ds.modifiers["offset1"] == 2
    assert "m0" in ds.modifiers["implicit_uses"]          # GFX7 LDS reads M0 ...
    assert "m0" not in one("ds_read_b32 v1, v0", "gfx9").modifiers["implicit_uses"]  # ... GFX9 does not
    assert one("ds_add_u32 v0, v1 gds").unit == "gds"
    img = one("image_sample v[0:3], v[4:5], s[8:15], s[16:19] dmask:0xf unorm da")
    assert img.unit == "mimg" and img.modifiers["dmask"] == 0xF and img.modifiers["unorm"] and img.modifiers["da"]
    assert len(img.defs) == 4 and len(img.uses) == 2 + 8 + 4
    glob = one("global_load_dword v0, v[2:3], off offset:-8", "gfx9")
    assert glob.operands[2].kind == "off" and glob.modifiers["offset"] == -8 and glob.encoding == "GLOBAL"
    exp = one("exp mrt0 v0, v1, off, off done vm")
    assert exp.unit == "export" and exp.operands[0].kind == "other" and exp.modifiers["done"] and not exp.defs


def test_atomics_return_only_with_glc():
    plain = one("buffer_atomic_add v0, off, s[4:7], 0")
    assert plain.unit == "vmem_atomic" and plain.defs == () and ("vgpr", 0) in plain.uses
    ret = one("buffer_atomic_add v0, v1, s[4:7], 0 offen glc")
    assert ret.defs == (("vgpr", 0),) and ("vgpr", 0) in ret.uses
    cmp = one("buffer_atomic_cmpswap v[2:3], v1, s[4:7], 0 offen glc")
    assert cmp.defs == (("vgpr", 2),)
    flat = one("flat_atomic_add v0, v[1:2], v3 glc")
    assert flat.defs == (("vgpr", 0),) and flat.uses == (("vgpr", 1), ("vgpr", 2), ("vgpr", 3))
    assert one("flat_atomic_add v[1:2], v3").defs == ()


def test_implicit_special_registers():
    cmp = one("v_cmp_gt_i32_e32 vcc, s5, v1")
    assert cmp.modifiers["special_defs"] == ("vcc",) and "exec" in cmp.modifiers["implicit_uses"]
    assert cmp.defs == () and cmp.uses == (("sgpr", 5), ("vgpr", 1))
    cnd = one("v_cndmask_b32_e32 v18, 0, v18, vcc")
    assert "vcc" in cnd.modifiers["special_uses"]
    add = one("v_addc_u32_e32 v15, vcc, v17, v16, vcc")
    assert add.defs == (("vgpr", 15),) and "vcc" in add.modifiers["special_defs"] and "vcc" in add.modifiers["special_uses"]
    save = one("s_and_saveexec_b64 s[6:7], vcc")
    assert set(save.modifiers["implicit_defs"]) == {"exec", "scc"} and save.defs == (("sgpr", 6), ("sgpr", 7))
    assert one("s_add_u32 s6, s6, 4").modifiers["implicit_defs"] == ("scc",)
    assert one("s_cselect_b32 s0, s1, s2").modifiers["implicit_uses"] == ("scc",)
    assert "exec" in one("v_cmpx_lt_f32_e32 vcc, 0, v1").modifiers["implicit_defs"]
    assert "vcc" in one("v_div_fmas_f32 v0, v1, v2, v3").modifiers["implicit_uses"]
    mac = one("v_mac_f32_e32 v3, s4, v2")
    assert ("vgpr", 3) in mac.uses and mac.defs == (("vgpr", 3),)


def test_carry_out_adds_per_generation():
    assert one("v_add_i32_e32 v1, vcc, v3, v0", "gfx7").modifiers["special_defs"] == ("vcc",)
    vop3b = one("v_add_i32_e64 v1, s[0:1], v3, v0", "gfx6")
    assert vop3b.encoding == "VOP3B" and vop3b.defs == (("vgpr", 1), ("sgpr", 0), ("sgpr", 1))
    assert one("v_add_u32_e32 v1, vcc, v3, v0", "gfx8").defs == (("vgpr", 1),)
    gfx9 = one("v_add_u32_e32 v1, v3, v0", "gfx9")
    assert gfx9.uses == (("vgpr", 3), ("vgpr", 0)) and gfx9.modifiers["special_defs"] == ()
    assert one("v_add_co_u32_e32 v1, vcc, v3, v0", "gfx9").modifiers["special_defs"] == ("vcc",)
    with pytest.raises(UnknownOpcode, match="gfx9"):
        one("v_add_co_u32_e32 v1, vcc, v3, v0", "gfx8")


def test_sizes_per_encoding_and_generation():
    assert one("s_load_dword s0, s[0:1], 0xff", "gfx7").size_bytes == 4
    assert one("s_load_dword s0, s[0:1], 0x100", "gfx7").size_bytes == 8     # CI literal offset
    assert one("s_load_dword s0, s[0:1], 0x100", "gfx8").size_bytes == 8     # SMEM
    assert one("s_load_dword s0, s[0:1], 0x10", "gfx8").encoding == "SMEM"
    assert one("v_madak_f32 v16, v14, v16, 0x3636df25").size_bytes == 8
    assert one("s_movk_i32 s20, 0xff88").size_bytes == 4
    assert one("s_mov_b32 s3, 0xf000").size_bytes == 8
    assert one("v_readlane_b32 s0, v1, 0", "gfx7").size_bytes == 4          # VOP2 on GFX6/7
    assert one("v_readlane_b32 s0, v1, 0", "gfx8").size_bytes == 8          # VOP3 only from GFX8
    assert one("s_setreg_imm32_b32 hwreg(HW_REG_MODE, 0, 4), 3").size_bytes == 8
    assert one("v_interp_p1_f32_e32 v2, v0, attr0.x", "gfx8").size_bytes == 4


def test_waitcnt_counts_and_defaults():
    w = one("s_waitcnt vmcnt(0) & lgkmcnt(1)")
    assert (w.modifiers["vmcnt"], w.modifiers["lgkmcnt"], w.modifiers["expcnt"]) == (0, 1, 7)
    assert one("s_waitcnt lgkmcnt(0)", "gfx9").modifiers["vmcnt"] == 63
    assert one("s_waitcnt lgkmcnt(0)", "gfx8").modifiers["vmcnt"] == 15
    raw = one("s_waitcnt 0x70", "gfx7")
    assert (raw.modifiers["vmcnt"], raw.modifiers["expcnt"], raw.modifiers["lgkmcnt"]) == (0, 7, 0)
    assert one("s_waitcnt vmcnt(1) expcnt(0)").unit == "waitcnt"


ACO_TEXT = """main:
BB0:
\ts_mov_b32 s0, s3                                            ; be800003
\ts_load_dwordx4 s[12:15], s[2:3], 0x0                        ; c00a0301 00000000
\tv_lshlrev_b32_e32 v0, 4, v0                                 ; 24000084
\ts_waitcnt lgkmcnt(0)                                        ; bf8cc07f
BB1:
\ts_cmp_ge_u32 s1, s7                                         ; bf090701
\ts_cbranch_scc1 BB5                                          ; bf850014
BB4:
\tbuffer_load_dwordx4 v[4:7], v0, s[12:15], 0 offen           ; e05c1000 80030400
\ts_add_u32 s1, s1, 1                                         ; 80018101
\ts_branch BB1                                                ; bf82ffea
BB5:
\ts_endpgm                                                    ; bf810000
"""


def test_aco_syntax_labels_and_encodings():
    p = parse_program(ACO_TEXT, kernel="main", generation="gfx8")
    assert [i.modifiers["encoding_dwords"] * 4 for i in p.instructions] == [i.size_bytes for i in p.instructions]
    assert not any("table_size_bytes" in i.modifiers for i in p.instructions)
    assert p.labels["BB5"] == 9 and p.instructions[5].branch_target == "BB5"
    assert [(b.label, b.successors) for b in p.blocks] == [("main", (1,)), ("BB1", (3, 2)), ("BB4", (1,)),
                                                           ("BB5", ())]


def test_multi_kernel_file_selects_kernel():
    text = ("\t.type a,@function\na:\n\ts_endpgm\n.Lfunc_end0:\n\t.type b,@function\nb:\n\tv_mov_b32_e32 v0, 0\n"
            "\ts_endpgm\n.Lfunc_end1:\n")
    assert len(parse_program(text, kernel="b", generation="gfx6").instructions) == 2
    with pytest.raises(BadInput, match="holds a, b"):
        parse_program(text, kernel="c", generation="gfx6")


def test_errors_name_opcode_and_line():
    with pytest.raises(UnknownOpcode) as err:
        parse_program("k:\n\ts_mov_b32 s0, 0\n\tv_frobnicate_f32 v0, v1\n", kernel="k", generation="gfx7")
    assert "v_frobnicate_f32" in str(err.value) and "line 3" in str(err.value) and err.value.line == 3
    with pytest.raises(IsaParseError, match="line 2.*unknown operand"):
        parse_program("k:\n\tv_mov_b32_e32 v0, %%x\n", kernel="k", generation="gfx7")
    with pytest.raises(IsaParseError, match="out of bounds"):
        one("v_mov_b32_e32 v300, 0")
    with pytest.raises(IsaParseError, match="unknown label"):
        one("s_branch .LBB9_9")
    with pytest.raises(BadInput, match="unknown GCN GPU"):
        parse_program("", kernel="k", generation="gfx11")


def test_table_is_consistent():
    assert expand_braces("v_cmp{,x}_{lt,gt}_f32") == ["v_cmp_lt_f32", "v_cmp_gt_f32", "v_cmpx_lt_f32", "v_cmpx_gt_f32"]
    table = load_table()
    for gen in ("gfx6", "gfx7", "gfx8", "gfx9"):
        assert len(table.names(gen)) > 700
    assert table.lookup("gfx6", "flat_load_dword") is None and table.lookup("gfx7", "flat_load_dword")
    assert table.lookup("gfx9", "v_mul_lo_u32").unit == "valu_int_mul"
    assert table.lookup("gfx7", "v_rsq_f32").unit == "valu_trans"
    assert table.lookup("gfx7", "v_fma_f64").unit == "valu_dp"


def test_op_info_flops_and_fma():
    assert op_info("gfx7", "v_mac_f32_e32").flops_per_lane == 2 and op_info("gfx7", "v_mac_f32").dst_read
    assert op_info("gfx8", "v_add_f32_e64").flops_per_lane == 1
    assert op_info("gfx7", "v_mul_i32_i24").flops_per_lane == 0 and op_info("gfx7", "v_fma_f64").flops_per_lane == 0
    assert op_info("gfx6", "flat_load_dword") is None and op_info("gfx7", "v_no_such_op") is None
    for gen in ("gfx6", "gfx7", "gfx8", "gfx9"):
        rows = [load_table().lookup(gen, name) for name in load_table().names(gen)]
        assert [r.name for r in rows if r.fma] == ["v_fma_f32"]
        flops = {r.name: r.flops_per_lane for r in rows if r.flops_per_lane}
        assert all(r.unit == "valu" for r in rows if r.flops_per_lane)
        assert all(name.endswith("_f32") and value in (1, 2) for name, value in flops.items())
        assert flops["v_mad_f32"] == flops["v_madak_f32"] == flops["v_fma_f32"] == 2 and flops["v_max_f32"] == 1


SEED_LINES = ["v_mad_f32 v16, v13, 0.5, -v16", "buffer_load_dword v2, v[0:1], s[0:3], 0 addr64 offset:16",
              "s_waitcnt vmcnt(0) & lgkmcnt(0)", "v_cmp_nlt_f32_e64 s[10:11], |v4|, s12", "s_cbranch_execz .L1",
              "ds_read2_b32 v[0:1], v2 offset0:1 offset1:2", "image_sample v[0:3], v[4:5], s[8:15], s[16:19] dmask:0xf",
              "exp mrt0 v0, v1, off, off done vm", ".loc 0 3 9 ; k.cl:3:9", "s_mov_b32 s3, 0xf000 ; be8303ff"]


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.sampled_from(SEED_LINES), cut=st.integers(0, 80), junk=st.text(max_size=8),
       gen=st.sampled_from(["gfx6", "gfx7", "gfx8", "gfx9"]))
def test_mutated_lines_parse_or_raise_isa_error(seed, cut, junk, gen):
    line = seed[:cut] + junk + seed[cut:]
    try:
        parse_program(f"k:\n{line}\n.L1:\n\ts_endpgm\n", kernel="k", generation=gen)
    except IsaParseError:
        pass


@settings(max_examples=200, deadline=None)
@given(st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=60))
def test_garbage_lines_parse_or_raise_isa_error(text):
    try:
        parse_program(text, kernel="k", generation="gfx7")
    except IsaParseError:
        pass


LLVM_MC_LINES = {
    "gfx6": ["s_load_dword s0, s[0:1], 0xff", "v_readlane_b32 s0, v1, 0", "v_mov_b32_e32 v0, 0x3e22f983",
             "v_lshl_b64 v[0:1], v[2:3], 2", "ds_write_b32 v0, v1 offset:4", "tbuffer_load_format_x v0, v1, s[0:3], 0 offen",
             "v_cmp_class_f32_e64 s[0:1], v0, v1", "s_setreg_imm32_b32 hwreg(HW_REG_MODE, 0, 4), 3"],
    "gfx7": ["s_load_dword s0, s[0:1], 0x100", "v_mad_u64_u32 v[3:4], s[2:3], s6, v3, v[1:2]",
             "flat_load_dword v0, v[0:1] glc", "v_madak_f32 v16, v14, v16, 0x3636df25", "buffer_wbinvl1_vol"],
    "gfx8": ["s_load_dword s0, s[0:1], 0x10", "v_add_u32_e32 v0, vcc, v1, v2", "v_add_f16_e32 v0, v1, v2",
             "v_add_f32_sdwa v0, v1, v2 dst_sel:WORD_1 dst_unused:UNUSED_PAD src0_sel:BYTE_0 src1_sel:DWORD",
             "v_mov_b32_dpp v0, v1 quad_perm:[1,0,3,2] row_mask:0xf bank_mask:0xf", "s_memrealtime s[0:1]",
             "v_interp_p1_f32_e32 v2, v0, attr0.x", "v_readlane_b32 s0, v1, 0"],
    "gfx9": ["global_load_dword v0, v[2:3], off offset:-8", "v_add_co_u32_e32 v0, vcc, v1, v2", "v_lshl_add_u32 v0, v1, 2, v2",
             "v_pk_fma_f16 v0, v1, v2, v3", "v_add_u32_e32 v0, v1, v2", "s_lshl2_add_u32 s0, s1, s2"],
}
_MCPU = {"gfx6": "tahiti", "gfx7": "bonaire", "gfx8": "fiji", "gfx9": "gfx900"}


@pytest.mark.toolchain
@pytest.mark.skipif(shutil.which("llvm-mc-16") is None, reason="llvm-mc-16 not installed")
@pytest.mark.parametrize("gen", sorted(LLVM_MC_LINES))
def test_sizes_match_llvm_mc(gen):
    """LLVM's own assembler is the golden encoder: every size in the table agrees with it."""
    lines = LLVM_MC_LINES[gen]
    out = subprocess.run(["llvm-mc-16", "-arch=amdgcn", f"-mcpu={_MCPU[gen]}", "-show-encoding"],
                         input="\n".join(lines) + "\n", capture_output=True, text=True, check=True).stdout
    encodings = [ln.split("encoding: [")[1] for ln in out.splitlines() if "encoding:" in ln]
    assert len(encodings) == len(lines)
    for line, enc in zip(lines, encodings):
        assert one(line, gen).size_bytes == enc.count(",") + 1, line


def test_relocations_messages_and_hardware_registers():
    lo = one("s_add_u32 s4, s4, table@rel32@lo+4")
    assert lo.operands[2].kind == "literal" and lo.operands[2].name == "table@rel32@lo+4" and lo.size_bytes == 8
    assert one("s_mov_b32 s48, SCRATCH_RSRC_DWORD0").operands[1].kind == "literal"
    msg = one("s_sendmsg sendmsg(MSG_GS_DONE, GS_OP_NOP)")
    assert msg.unit == "message" and msg.operands[0].kind == "other" and "m0" in msg.modifiers["implicit_uses"]
    get = one("s_getreg_b32 s0, hwreg(HW_REG_MODE, 0, 4)")
    assert get.defs == (("sgpr", 0),) and get.operands[1].name.startswith("hwreg(")
    assert one("s_getpc_b64 s[4:5]").defs == (("sgpr", 4), ("sgpr", 5))
    assert one("s_nop 0").operands[0].kind == "imm" and one("s_nop 0").unit == "nop"
    assert one("s_barrier").unit == "barrier" and one("s_endpgm").unit == "endpgm"


def test_label_on_instruction_line_and_comment_text():
    p = parse_program("k:\n.L1: s_branch .L1 ; loop forever\n", kernel="k", generation="gfx8")
    ins = p.instructions[0]
    assert p.labels[".L1"] == 0 and ins.text == "s_branch .L1" and ins.branch_target == ".L1"
    assert p.blocks[0].successors == (0,)


_MCPUS_OF = {"gfx6": ("tahiti",), "gfx7": ("bonaire",), "gfx8": ("fiji",), "gfx9": ("gfx900", "gfx906")}


def _rejected_by_llvm_mc(names: list[str], mcpu: str) -> set[str]:
    out = subprocess.run(["llvm-mc-16", "-arch=amdgcn", f"-mcpu={mcpu}", "-o", "/dev/null"],
                         input="\n".join(names) + "\n", capture_output=True, text=True).stderr
    rejected = set()
    for line in out.splitlines():
        parts = line.split(":", 4)
        if len(parts) == 5 and parts[1].isdigit() and ("invalid instruction" in parts[4] or "not supported" in parts[4]):
            rejected.add(names[int(parts[1]) - 1])
    return rejected


@pytest.mark.toolchain
@pytest.mark.skipif(shutil.which("llvm-mc-16") is None, reason="llvm-mc-16 not installed")
@pytest.mark.parametrize("gen", ["gfx6", "gfx7", "gfx8", "gfx9"])
def test_every_table_opcode_exists_in_llvm(gen):
    """Each opcode the table lists for a generation is one LLVM's assembler knows for that generation's GPUs
    (operands left out: a known opcode fails with 'too few operands', an unknown one with 'invalid instruction')."""
    names = load_table().names(gen)
    rejected = set(names)
    for mcpu in _MCPUS_OF[gen]:
        rejected &= _rejected_by_llvm_mc(names, mcpu)
    assert not rejected


def test_numeric_branch_offsets_become_labels():
    # raw disassembly (llvm-objdump style): simm16 in dwords from the next instruction
    p = parse_program("k:\n\ts_cmp_eq_u32 s0, 0\n\ts_cbranch_scc1 3\n\tv_mov_b32_e32 v0, 0x3f800000\n"
                      "\ts_branch 65531\n\ts_endpgm\n", kernel="k", generation="gfx8")
    scc1, back = p.instructions[1], p.instructions[3]
    assert p.labels[scc1.branch_target] == 4          # 0x4 + 4 + 3*4 = 0x14: s_endpgm
    assert p.labels[back.branch_target] == 0          # 0x10 + 4 - 5*4 = 0x0: the loop head
    assert [b.successors for b in p.blocks] == [(2, 1), (0,), ()]
    with pytest.raises(IsaParseError, match="not on an instruction"):
        parse_program("k:\n\ts_branch 7\n\ts_endpgm\n", kernel="k", generation="gfx8")


LOOP_CL = """__kernel void k(__global float* y, __global const float* x, int n) {
  int i = get_global_id(0); float acc = 0.0f;
  for (int j = 0; j < n; ++j) { if (x[j] > 0.0f) acc += sqrt(x[j]) * 1.5f; }
  y[i] = acc;
}
"""


@pytest.mark.toolchain
@pytest.mark.skipif(shutil.which("clang-16") is None or shutil.which("llvm-objdump-16") is None,
                    reason="clang-16 / llvm-objdump-16 not installed")
@pytest.mark.parametrize("mcpu", ["fiji", "gfx900"])   # llvm-objdump-16 cannot disassemble GFX6/7
def test_objdump_disassembly_parses_like_the_assembly(mcpu, tmp_path):
    """clang -S text and llvm-objdump -d of the same code give the same instructions, sizes and CFG
    (the disassembly writes branch targets as offsets and pads the function with s_nop)."""
    src = tmp_path / "k.cl"
    src.write_text(LOOP_CL)
    base = ["clang-16", "-x", "cl", "-cl-std=CL1.2", "-target", "amdgcn--", f"-mcpu={mcpu}", "-O3",
            "-Xclang", "-finclude-default-header"]
    subprocess.run(base + ["-S", "-o", str(tmp_path / "k.s"), str(src)], check=True, capture_output=True)
    subprocess.run(base + ["-c", "-o", str(tmp_path / "k.o"), str(src)], check=True, capture_output=True)
    dis = subprocess.run(["llvm-objdump-16", "-d", f"--mcpu={mcpu}", str(tmp_path / "k.o")], check=True,
                         capture_output=True, text=True).stdout
    a = parse_program((tmp_path / "k.s").read_text(), kernel="k", generation=mcpu)
    b = parse_program(dis, kernel="k", generation=mcpu)
    key = [(i.opcode, i.size_bytes, i.defs, i.uses) for i in a.instructions]
    assert key == [(i.opcode, i.size_bytes, i.defs, i.uses) for i in b.instructions]
    assert [(blk.start, blk.successors) for blk in a.blocks] == [(blk.start, blk.successors) for blk in b.blocks]
    # relocated literals (calls, constant tables) print as their addend in an unlinked object: the encoding
    # words still give the size; everywhere else the table agrees with them
    assert [i.address for i in a.instructions] == [i.address for i in b.instructions]
    relocated = {i.index for i in a.instructions if any(op.kind == "literal" and op.name for op in i.operands)}
    assert all(i.index in relocated for i in b.instructions if "table_size_bytes" in i.modifiers)


def test_ds_swizzle_macro_offsets_match_the_encodings():
    """RADV-LLVM prints offset:swizzle(...); the values are the ones its encodings carry (D8D480B1: 0x80B1 ...)."""
    from gcnsim.isa.operands import OperandError, parse_modifier, swizzle_offset
    assert parse_modifier("offset:swizzle(QUAD_PERM,1,0,3,2)") == ("offset", 0x80B1)
    assert swizzle_offset("QUAD_PERM,2,3,0,1") == 0x804E and swizzle_offset("SWAP,4") == 0x101F
    assert swizzle_offset("REVERSE,8") == 0x1C1F and swizzle_offset("BROADCAST,8,3") == 0x0078
    assert swizzle_offset('BITMASK_PERM,"01pip"') == (0b00111 | 0b01000 << 5 | 0b00010 << 10)
    with pytest.raises(OperandError):
        swizzle_offset("QUAD_PERM,1,2")
