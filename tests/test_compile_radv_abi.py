"""RADV's compute ABI model (gcnsim/compile/radv_abi.py): usage facts from NIR text, the SGPR argument order, the
descriptor-set offsets, and the backend's own argument list it is checked against."""
from __future__ import annotations

import pytest

from gcnsim.compile import radv_abi

NIR_PUSH = """
	vec3 32 con ssa_0 = intrinsic load_workgroup_id () ()
	vec1 32 con ssa_3 = ishl ssa_0.x, ssa_2
	vec1 32 con ssa_8 = load_const (0x00000000 = 0.000000)
	vec1 32 con ssa_22 = load_const (0x00000010 = 0.000000)
		vec1 32 con ssa_23 = intrinsic load_push_constant (ssa_22) (base=0, range=20)
		vec4 32 con ssa_25 = intrinsic load_push_constant (ssa_8) (base=0, range=20)
"""


def test_push_constants_inline_mask_from_constant_offsets():
    mask, inline_all = radv_abi.push_constant_usage(NIR_PUSH)
    assert mask == 0b11111 and inline_all


def test_dynamic_push_constant_offset_needs_the_pointer():
    nir = NIR_PUSH + "\t\tvec1 32 div ssa_30 = intrinsic load_push_constant (ssa_29) (base=0, range=20)\n"
    layout = radv_abi.user_data_layout(nir, [{"set": 0, "binding": 0, "type": "storage_buffer"}], "aco")
    kinds = [a["kind"] for a in layout]
    assert kinds[:3] == ["ring_offsets", "descriptor_set", "push_constant_pointer"]
    assert kinds.count("push_constant") == 5                   # still inlined, next to the pointer


def test_layout_order_and_sgpr_numbers():
    bindings = [{"set": 0, "binding": 0, "type": "storage_buffer"}, {"set": 1, "binding": 0, "type": "uniform_buffer"}]
    nir = NIR_PUSH.replace("ssa_0.x", "ssa_0.xy") + "\tvec3 32 con ssa_40 = intrinsic load_num_workgroups () ()\n"
    layout = radv_abi.user_data_layout(nir, bindings, "aco")
    assert [(a["kind"], a["sgpr"]) for a in layout] == [
        ("ring_offsets", 0), ("descriptor_set", 2), ("descriptor_set", 3), ("push_constant", 4),
        ("push_constant", 5), ("push_constant", 6), ("push_constant", 7), ("push_constant", 8),
        ("num_workgroups_pointer", 9), ("workgroup_id", 11), ("workgroup_id", 12), ("scratch_offset", 13)]
    llvm = radv_abi.user_data_layout(nir, bindings, "llvm")
    assert llvm[-1]["kind"] == "workgroup_id"                  # RADV-LLVM: no explicit scratch offset argument


def test_descriptor_offsets_follow_radv_sizes_and_alignment():
    bindings = [{"set": 0, "binding": 2, "type": "combined_image_sampler"},
                {"set": 0, "binding": 0, "type": "uniform_buffer"},
                {"set": 0, "binding": 1, "type": "storage_image"}, {"set": 1, "binding": 0, "type": "sampler"}]
    # a storage image takes 32 bytes in Mesa 22.3 (raymarch.comp's code: the combined sampler after it at byte 64)
    assert radv_abi.descriptor_offsets(bindings) == {(0, 0): 0, (0, 1): 32, (0, 2): 64, (1, 0): 0}


def test_declared_arguments_from_aco_and_llvm_text():
    aco = {"ACO IR": "\t s2: (kill)%15:s[0-1],  s1: %16:s[2],  s1: %17:s[3],  s1: (kill)%18:s[4],  "
                     "v3: %19:v[0-2] = p_startpgm\n"}
    assert radv_abi.declared_sgpr_args(aco, "aco") == [2, 1, 1, 1]
    llvm = {"LLVM IR": "define amdgpu_cs void @main(ptr addrspace(6) inreg noalias align 4 "
                       "dereferenceable(18446744073709551615) %0, i32 inreg %1, <3 x i32> %2) #0 {\n"}
    assert radv_abi.declared_sgpr_args(llvm, "llvm") == [2, 1, 1]
    assert radv_abi.declared_sgpr_args({}, "aco") is None


@pytest.mark.toolchain
@pytest.mark.parametrize("compiler", ("aco", "llvm"))
def test_compiled_shaders_carry_a_checked_layout(compiler):
    from gcnsim.compile import compile_source
    kernel = compile_source("shaders/starter/alu_chain.comp", "ps4", compiler=compiler)[0]
    abi = kernel.radv_abi
    assert abi["declared_sgpr_args"] == [a["count"] for a in abi["user_data"]]
    assert [m["name"] for m in abi["push_constant_members"]] == ["k", "iterations"]
    assert abi["push_constant_bytes"] == 20
