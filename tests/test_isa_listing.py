"""Golden test of the annotated listing, on clang-16's real output for a small kernel (bonaire, -O3 -g).

Source (shaders are not needed: the ISA text below is what clang-16 printed for it):

    __kernel void scale(__global float* y, float a) {
      int i = get_global_id(0);
      float v = y[i];
      if (v > 0.0f)
        y[i] = v * a + 1.0f;
    }

clang reported NumVgprs 4, NumSgprs 10 (8 SGPRs + VCC), codeLenInByte 128 (LLVM's estimate; the assembled code is 124
bytes, see docs/isa.md)."""
from __future__ import annotations

from gcnsim.isa import liveness, parse_program, render_listing

SCALE_ISA = """\
scale:                                  ; @scale
.Lfunc_begin0:
    .file    0 "/tmp/isa" "g.cl" md5 0x56459ed0efb0b4a717c930bf9eb449ee
    .loc    0 1 0                           ; g.cl:1:0
; %bb.0:
    .loc    0 2 11 prologue_end             ; g.cl:2:11
    s_load_dword s3, s[0:1], 0x6
    s_load_dword s6, s[0:1], 0xd
    .loc    0 0 0 is_stmt 0                 ; g.cl:0:0
    s_load_dwordx2 s[4:5], s[0:1], 0x9
    .loc    0 3 13 is_stmt 1                ; g.cl:3:13
    s_mov_b32 s7, 0xf000
    .loc    0 2 11                          ; g.cl:2:11
    s_waitcnt lgkmcnt(0)
    s_mul_i32 s3, s3, s2
    s_add_i32 s6, s6, s3
    v_add_i32_e32 v1, vcc, s6, v0
    .loc    0 3 13                          ; g.cl:3:13
    v_mov_b32_e32 v0, 0
    v_ashr_i64 v[0:1], v[0:1], 30
    s_mov_b32 s6, 0
.Ltmp0:
    buffer_load_dword v2, v[0:1], s[4:7], 0 addr64
.Ltmp1:
    .loc    0 4 9                           ; g.cl:4:9
    s_waitcnt vmcnt(0)
    v_cmp_lt_f32_e32 vcc, 0, v2
.Ltmp2:
    .loc    0 4 7 is_stmt 0                 ; g.cl:4:7
    s_and_saveexec_b64 s[2:3], vcc
    s_cbranch_execz .LBB0_2
.Ltmp3:
; %bb.1:
    .loc    0 0 0                           ; g.cl:0:0
    s_load_dword s0, s[0:1], 0xb
    v_mov_b32_e32 v3, s5
    v_add_i32_e32 v0, vcc, s4, v0
    v_addc_u32_e32 v1, vcc, v3, v1, vcc
.Ltmp4:
    .loc    0 5 18 is_stmt 1                ; g.cl:5:18
    s_waitcnt lgkmcnt(0)
    v_mad_f32 v2, v2, s0, 1.0
.Ltmp5:
    .loc    0 5 10 is_stmt 0                ; g.cl:5:10
    s_mov_b32 s4, s6
    s_mov_b32 s5, s6
    buffer_store_dword v2, v[0:1], s[4:7], 0 addr64
.Ltmp6:
.LBB0_2:
    .loc    0 6 1 is_stmt 1                 ; g.cl:6:1
    s_endpgm
.Ltmp7:
.Lfunc_end0:
"""

EXPECTED = """\
; kernel scale (gfx7): 26 instructions, 124 bytes, 3 basic blocks
; peak live VGPRs 4 at 0x0050 (g.cl:4); peak live SGPRs 8 at 0x000c (g.cl:3)
; SGPRs at the SGPR peak (8): 4 buffer, 4 other; descriptors in the kernel: 0 image x8, 0 sampler x4, 1 buffer x4; 3 SGPRs of user data at the start
; the worst spot sets the register allocation (and so the occupancy) of the whole kernel
;   addr  VGPR SGPR  live VGPRs                          instruction
scale:
  0x0000     1    4  |#                               |  s_load_dword s3, s[0:1], 0x6                     ; g.cl:2
  0x0004     1    5  |#                               |  s_load_dword s6, s[0:1], 0xd
  0x0008     1    7  |#                               |  s_load_dwordx2 s[4:5], s[0:1], 0x9
  0x000c     1    8  |#                               |  s_mov_b32 s7, 0xf000                             ; g.cl:3, <- peak SGPRs
  0x0014     1    8  |#                               |  s_waitcnt lgkmcnt(0)                             ; g.cl:2
  0x0018     1    8  |#                               |  s_mul_i32 s3, s3, s2
  0x001c     1    7  |#                               |  s_add_i32 s6, s6, s3
  0x0020     1    6  |#                               |  v_add_i32_e32 v1, vcc, s6, v0
  0x0024     2    5  |##                              |  v_mov_b32_e32 v0, 0                              ; g.cl:3
  0x0028     2    5  |##                              |  v_ashr_i64 v[0:1], v[0:1], 30
  0x0030     2    6  |##                              |  s_mov_b32 s6, 0
  0x0034     3    6  |###                             |  buffer_load_dword v2, v[0:1], s[4:7], 0 addr64
  0x003c     3    6  |###                             |  s_waitcnt vmcnt(0)                               ; g.cl:4
  0x0040     3    6  |###                             |  v_cmp_lt_f32_e32 vcc, 0, v2
  0x0044     3    8  |###                             |  s_and_saveexec_b64 s[2:3], vcc
  0x0048     3    6  |###                             |  s_cbranch_execz .LBB0_2
  0x004c     3    6  |###                             |  s_load_dword s0, s[0:1], 0xb
  0x0050     4    5  |####                            |  v_mov_b32_e32 v3, s5                             ; <- peak VGPRs
  0x0054     4    4  |####                            |  v_add_i32_e32 v0, vcc, s4, v0                    ; <- peak VGPRs
  0x0058     4    3  |####                            |  v_addc_u32_e32 v1, vcc, v3, v1, vcc              ; <- peak VGPRs
  0x005c     3    3  |###                             |  s_waitcnt lgkmcnt(0)                             ; g.cl:5
  0x0060     3    3  |###                             |  v_mad_f32 v2, v2, s0, 1.0
  0x0068     3    3  |###                             |  s_mov_b32 s4, s6
  0x006c     3    4  |###                             |  s_mov_b32 s5, s6
  0x0070     3    4  |###                             |  buffer_store_dword v2, v[0:1], s[4:7], 0 addr64
.LBB0_2:
  0x0078     0    0  |                                |  s_endpgm                                         ; g.cl:6
"""


def test_listing_golden():
    program = parse_program(SCALE_ISA, kernel="scale", generation="gfx7")
    assert render_listing(program, liveness(program)) == EXPECTED


def test_listing_figures():
    program = parse_program(SCALE_ISA, kernel="scale", generation="gfx7")
    live = liveness(program)
    assert live.peak_vgprs == 4                     # = clang's NumVgprs
    assert live.peak_sgprs == 8                     # NumSgprs 10 includes the 2 VCC SGPRs
    assert live.peak_vgpr_source_line == "g.cl:4"        # nearest .loc before the peak
    assert sum(i.size_bytes for i in program.instructions) == 124
    text = render_listing(program, live)
    assert text.count("<- peak VGPRs") == 3 and text.count("<- peak SGPRs") == 1


def test_listing_names_the_allocation_slack():
    program = parse_program(SCALE_ISA, kernel="scale", generation="gfx7")
    live = liveness(program)
    assert "; the compiler uses 4 VGPRs: the peak fills them" in render_listing(program, live, compiler_vgprs=4)
    slack = render_listing(program, live, compiler_vgprs=6).splitlines()[2]
    assert slack.startswith("; the compiler uses 6 VGPRs, 2 more than are ever live at once")
    assert render_listing(program, live) == EXPECTED
