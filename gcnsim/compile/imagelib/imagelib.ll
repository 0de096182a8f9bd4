; gcnsim OpenCL image builtins for amdgcn (libclc has none). Linked into every OpenCL C kernel with
; -mlink-bitcode-file; everything is alwaysinline, so a kernel keeps only the MIMG instructions it uses.
; Image arguments are constant pointers to an 8-dword image resource (T#), samplers constant pointers to a
; 4-dword sampler (S#). Layouts: docs/images.md (GCN ISA manual "Image Resource" and "Sampler").
; @__gcnsim_samplers is filled in by gcnsim/compile/imagelib/__init__.py (one S# per OpenCL sampler value).
target datalayout = "e-p:64:64-p1:64:64-p2:32:32-p3:32:32-p4:64:64-p5:32:32-p6:32:32-i64:64-v16:16-v24:32-v32:32-v48:64-v96:128-v192:256-v256:256-v512:512-v1024:1024-v2048:2048-n32:64-S32-A5-G1-ni:7"
target triple = "amdgcn-unknown-unknown"

@__gcnsim_samplers = internal addrspace(4) constant [64 x <4 x i32>] [@SAMPLER_TABLE@], align 16

declare <4 x float> @llvm.amdgcn.image.sample.lz.2d.v4f32.f32(i32 immarg, float, float, <8 x i32>, <4 x i32>, i1 immarg, i32 immarg, i32 immarg)
declare <4 x float> @llvm.amdgcn.image.sample.lz.3d.v4f32.f32(i32 immarg, float, float, float, <8 x i32>, <4 x i32>, i1 immarg, i32 immarg, i32 immarg)
declare <4 x float> @llvm.amdgcn.image.load.2d.v4f32.i32(i32 immarg, i32, i32, <8 x i32>, i32 immarg, i32 immarg)
declare <4 x float> @llvm.amdgcn.image.load.3d.v4f32.i32(i32 immarg, i32, i32, i32, <8 x i32>, i32 immarg, i32 immarg)
declare void @llvm.amdgcn.image.store.2d.v4f32.i32(<4 x float>, i32 immarg, i32, i32, <8 x i32>, i32 immarg, i32 immarg)
declare void @llvm.amdgcn.image.store.3d.v4f32.i32(<4 x float>, i32 immarg, i32, i32, i32, <8 x i32>, i32 immarg, i32 immarg)

; --- descriptors ---------------------------------------------------------------------------------------
define internal <8 x i32> @__gcnsim_tsharp(ptr addrspace(4) %img) alwaysinline {
  %t = load <8 x i32>, ptr addrspace(4) %img, align 32, !invariant.load !0
  ret <8 x i32> %t
}

define internal <4 x i32> @__gcnsim_ssharp(ptr addrspace(4) %smp) alwaysinline {
  %s = load <4 x i32>, ptr addrspace(4) %smp, align 16, !invariant.load !0
  ret <4 x i32> %s
}

; OpenCL constant samplers: clang lowers `const sampler_t s = CLK_...;` to this call with the sampler bits.
define linkonce_odr ptr addrspace(4) @__translate_sampler_initializer(i32 %bits) alwaysinline {
  %i = and i32 %bits, 63
  %p = getelementptr inbounds [64 x <4 x i32>], ptr addrspace(4) @__gcnsim_samplers, i32 0, i32 %i
  ret ptr addrspace(4) %p
}

; Integer coordinates with a sampler: OpenCL requires unnormalised, nearest samplers there, so the texel centre
; (x + 0.5) sampled through the S# honours its addressing mode.
define internal float @__gcnsim_centre(i32 %c) alwaysinline {
  %f = sitofp i32 %c to float
  %r = fadd float %f, 5.000000e-01
  ret float %r
}

; --- read_imagef 2D ------------------------------------------------------------------------------------
define linkonce_odr <4 x float> @_Z11read_imagef14ocl_image2d_ro11ocl_samplerDv2_f(ptr addrspace(4) %img, ptr addrspace(4) %smp, <2 x float> %c) alwaysinline {
  %t = call <8 x i32> @__gcnsim_tsharp(ptr addrspace(4) %img)
  %s = call <4 x i32> @__gcnsim_ssharp(ptr addrspace(4) %smp)
  %x = extractelement <2 x float> %c, i32 0
  %y = extractelement <2 x float> %c, i32 1
  %v = call <4 x float> @llvm.amdgcn.image.sample.lz.2d.v4f32.f32(i32 15, float %x, float %y, <8 x i32> %t, <4 x i32> %s, i1 false, i32 0, i32 0)
  ret <4 x float> %v
}

define linkonce_odr <4 x float> @_Z11read_imagef14ocl_image2d_ro11ocl_samplerDv2_i(ptr addrspace(4) %img, ptr addrspace(4) %smp, <2 x i32> %c) alwaysinline {
  %ix = extractelement <2 x i32> %c, i32 0
  %iy = extractelement <2 x i32> %c, i32 1
  %x = call float @__gcnsim_centre(i32 %ix)
  %y = call float @__gcnsim_centre(i32 %iy)
  %f0 = insertelement <2 x float> undef, float %x, i32 0
  %f = insertelement <2 x float> %f0, float %y, i32 1
  %v = call <4 x float> @_Z11read_imagef14ocl_image2d_ro11ocl_samplerDv2_f(ptr addrspace(4) %img, ptr addrspace(4) %smp, <2 x float> %f)
  ret <4 x float> %v
}

define linkonce_odr <4 x float> @_Z11read_imagef14ocl_image2d_roDv2_i(ptr addrspace(4) %img, <2 x i32> %c) alwaysinline {
  %t = call <8 x i32> @__gcnsim_tsharp(ptr addrspace(4) %img)
  %x = extractelement <2 x i32> %c, i32 0
  %y = extractelement <2 x i32> %c, i32 1
  %v = call <4 x float> @llvm.amdgcn.image.load.2d.v4f32.i32(i32 15, i32 %x, i32 %y, <8 x i32> %t, i32 0, i32 0)
  ret <4 x float> %v
}

; --- read_imagef 3D (coordinates are float4/int4; .w is ignored) ------------------------------------------
define linkonce_odr <4 x float> @_Z11read_imagef14ocl_image3d_ro11ocl_samplerDv4_f(ptr addrspace(4) %img, ptr addrspace(4) %smp, <4 x float> %c) alwaysinline {
  %t = call <8 x i32> @__gcnsim_tsharp(ptr addrspace(4) %img)
  %s = call <4 x i32> @__gcnsim_ssharp(ptr addrspace(4) %smp)
  %x = extractelement <4 x float> %c, i32 0
  %y = extractelement <4 x float> %c, i32 1
  %z = extractelement <4 x float> %c, i32 2
  %v = call <4 x float> @llvm.amdgcn.image.sample.lz.3d.v4f32.f32(i32 15, float %x, float %y, float %z, <8 x i32> %t, <4 x i32> %s, i1 false, i32 0, i32 0)
  ret <4 x float> %v
}

define linkonce_odr <4 x float> @_Z11read_imagef14ocl_image3d_ro11ocl_samplerDv4_i(ptr addrspace(4) %img, ptr addrspace(4) %smp, <4 x i32> %c) alwaysinline {
  %ix = extractelement <4 x i32> %c, i32 0
  %iy = extractelement <4 x i32> %c, i32 1
  %iz = extractelement <4 x i32> %c, i32 2
  %x = call float @__gcnsim_centre(i32 %ix)
  %y = call float @__gcnsim_centre(i32 %iy)
  %z = call float @__gcnsim_centre(i32 %iz)
  %f0 = insertelement <4 x float> undef, float %x, i32 0
  %f1 = insertelement <4 x float> %f0, float %y, i32 1
  %f = insertelement <4 x float> %f1, float %z, i32 2
  %v = call <4 x float> @_Z11read_imagef14ocl_image3d_ro11ocl_samplerDv4_f(ptr addrspace(4) %img, ptr addrspace(4) %smp, <4 x float> %f)
  ret <4 x float> %v
}

define linkonce_odr <4 x float> @_Z11read_imagef14ocl_image3d_roDv4_i(ptr addrspace(4) %img, <4 x i32> %c) alwaysinline {
  %t = call <8 x i32> @__gcnsim_tsharp(ptr addrspace(4) %img)
  %x = extractelement <4 x i32> %c, i32 0
  %y = extractelement <4 x i32> %c, i32 1
  %z = extractelement <4 x i32> %c, i32 2
  %v = call <4 x float> @llvm.amdgcn.image.load.3d.v4f32.i32(i32 15, i32 %x, i32 %y, i32 %z, <8 x i32> %t, i32 0, i32 0)
  ret <4 x float> %v
}

; --- write_imagef ----------------------------------------------------------------------------------------
define linkonce_odr void @_Z12write_imagef14ocl_image2d_woDv2_iDv4_f(ptr addrspace(4) %img, <2 x i32> %c, <4 x float> %v) alwaysinline {
  %t = call <8 x i32> @__gcnsim_tsharp(ptr addrspace(4) %img)
  %x = extractelement <2 x i32> %c, i32 0
  %y = extractelement <2 x i32> %c, i32 1
  call void @llvm.amdgcn.image.store.2d.v4f32.i32(<4 x float> %v, i32 15, i32 %x, i32 %y, <8 x i32> %t, i32 0, i32 0)
  ret void
}

define linkonce_odr void @_Z12write_imagef14ocl_image3d_woDv4_iDv4_f(ptr addrspace(4) %img, <4 x i32> %c, <4 x float> %v) alwaysinline {
  %t = call <8 x i32> @__gcnsim_tsharp(ptr addrspace(4) %img)
  %x = extractelement <4 x i32> %c, i32 0
  %y = extractelement <4 x i32> %c, i32 1
  %z = extractelement <4 x i32> %c, i32 2
  call void @llvm.amdgcn.image.store.3d.v4f32.i32(<4 x float> %v, i32 15, i32 %x, i32 %y, i32 %z, <8 x i32> %t, i32 0, i32 0)
  ret void
}

; --- sizes, decoded from the T# with scalar bit operations (no MIMG resinfo) --------------------------------
; width-1 is word 2 bits [13:0], height-1 word 2 bits [27:14], depth-1 word 4 bits [12:0].
define internal i32 @__gcnsim_field(ptr addrspace(4) %img, i32 %word, i32 %shift, i32 %mask) alwaysinline {
  %t = call <8 x i32> @__gcnsim_tsharp(ptr addrspace(4) %img)
  %w = extractelement <8 x i32> %t, i32 %word
  %s = lshr i32 %w, %shift
  %m = and i32 %s, %mask
  %r = add i32 %m, 1
  ret i32 %r
}

@SIZE_FUNCTIONS@

!0 = !{}
