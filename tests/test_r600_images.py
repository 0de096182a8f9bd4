"""The r600 image library and the per-kernel image step: fixed TEX/RAT/sampler ids per argument (LLVM's R600
OpenCL image pass with the `!opencl.kernels` metadata gcnsim adds), constant samplers after the sampler arguments,
implicit size arguments, typed RAT stores (docs/older-targets.md)."""
from __future__ import annotations

from gcnsim.compile import compile_source
from gcnsim.compile.r600_images import with_image_metadata
from gcnsim.paths import SHADERS_DIR

IMAGES = SHADERS_DIR / "launches" / "images.cl"

IR = """define dso_local amdgpu_kernel void @k(ptr addrspace(4) %0, ptr addrspace(4) %1) !kernel_arg_addr_space !4 \
!kernel_arg_access_qual !5 !kernel_arg_type !6 !kernel_arg_base_type !6 !kernel_arg_type_qual !7 {
  %3 = tail call i32 @llvm.OpenCL.sampler.get.resource.id(ptr addrspace(4) nonnull inttoptr (i32 23 to ptr addrspace(4)))
  %4 = tail call i32 @llvm.OpenCL.sampler.get.resource.id(ptr addrspace(4) %1)
  ret void
}
!4 = !{i32 1, i32 0}
!5 = !{!"read_only", !"none"}
!6 = !{!"image2d_t", !"sampler_t"}
!7 = !{!"", !""}
"""


def test_metadata_step_numbers_arguments_and_constant_samplers():
    text, bindings = with_image_metadata(IR, "k")
    assert bindings == ({"kind": "tex", "id": 2, "arg": 0, "image": "image2d_t"},
                        {"kind": "sampler", "id": 0, "arg": 1},
                        {"kind": "sampler", "id": 1, "sampler_bits": 23})
    assert "%3 = add i32 1, 0" in text and "get.resource.id(ptr addrspace(4) %1)" in text
    assert "!opencl.kernels = !{!8}" in text
    assert '!9 = !{!"kernel_arg_addr_space", i32 1, i32 0}' in text
    assert '!8 = !{ptr @k, !9, !10, !11, !12, !13}' in text


def test_kernels_without_images_are_left_alone():
    plain = "define amdgpu_kernel void @k() {\n  ret void\n}\n"
    assert with_image_metadata(plain, "k") == (plain, ())


def test_images_launch_compiles_to_tex_sample_and_a_typed_rat_store():
    (k,) = compile_source(IMAGES, "hd5870")
    by_kind = {}
    for b in k.resources:
        by_kind.setdefault(b["kind"], []).append(b)
    assert [(b["id"], b["arg"]) for b in by_kind["tex"]] == [(2, 0), (3, 1), (4, 2)]
    assert [(b["id"], b["arg"]) for b in by_kind["rat"]] == [(1, 4)]
    # the sampler argument is 0; the five constant samplers and the load sampler (0x12) follow
    assert sorted(b.get("sampler_bits", -1) for b in by_kind["sampler"]) == [-1, 20, 23, 34, 35, 37, 41]
    assert k.isa_text.count("TEX_SAMPLE ") == 8 and "CT:UUUU" in k.isa_text
    assert "MEM_RAT STORE_TYPED RAT(1)" in k.isa_text
