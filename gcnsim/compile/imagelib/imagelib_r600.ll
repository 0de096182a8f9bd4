; gcnsim OpenCL image builtins for TeraScale (clang's r600 back end; libclc's r600 library has none).
; Linked into every r600 OpenCL C kernel with -mlink-bitcode-file; everything is alwaysinline, so after clang -O3
; each call below takes the kernel's own image/sampler argument, and llc's "R600 OpenCL Image Type Pass"
; (R600OpenCLImageTypeLoweringPass) turns the llvm.OpenCL.* getters into constants and implicit arguments:
;   image resource id = its index among the kernel's read_only (or write_only) image arguments;
;   image size        = an implicit [3 x i32] argument right after the image (format: [2 x i32] after that);
;   sampler id        = its index among the kernel's sampler arguments.
; The pass needs the old `!opencl.kernels` metadata, which gcnsim/compile/r600_images.py adds per kernel; it also
; gives constant samplers (whose getter the pass cannot resolve) the sampler ids after the sampler arguments.
; Resource ids follow Mesa's evergreen_compute.c: TEX 2.. read images (0 and 1 are the parameter and global
; buffers), RAT 1.. write images (RAT 0 is global memory). A sampler argument's 32-bit CB0 slot holds the
; OpenCL sampler bits (CLK_*); constant samplers are their bits as a pointer value.
; Every fetch is TEX_SAMPLE with unnormalised coordinates (CT:UUUU): normalised samplers scale by the image
; size first (a select on the sampler's bit 0), so one TEX serves both kinds. Integer-coordinate reads without
; a sampler sample the texel centre through the constant sampler 0x14 (unnormalised, clamp to border, nearest: out-of-range loads read 0, as PoCL and GCN image_load give):
; llvm.r600.txf (TEX_LD) and llvm.r600.txl do not select in LLVM 16. Writes are MEM_RAT STORE_TYPED.
target datalayout = "e-p:32:32-i64:64-v16:16-v24:32-v32:32-v48:64-v96:128-v192:256-v256:256-v512:512-v1024:1024-v2048:2048-n32:64-S32-A5-G1"
target triple = "r600-unknown-unknown"

declare <4 x float> @llvm.r600.tex(<4 x float>, i32, i32, i32, i32, i32, i32, i32, i32, i32)
declare void @llvm.r600.rat.store.typed(<4 x i32>, <4 x i32>, i32)
declare i32 @llvm.OpenCL.image.get.resource.id.2d(ptr addrspace(4)) nounwind readnone
declare i32 @llvm.OpenCL.image.get.resource.id.3d(ptr addrspace(4)) nounwind readnone
declare [3 x i32] @llvm.OpenCL.image.get.size.2d(ptr addrspace(4)) nounwind readnone
declare [3 x i32] @llvm.OpenCL.image.get.size.3d(ptr addrspace(4)) nounwind readnone
declare i32 @llvm.OpenCL.sampler.get.resource.id(ptr addrspace(4)) nounwind readnone

; --- samplers -----------------------------------------------------------------------------------------
define linkonce_odr ptr addrspace(4) @__translate_sampler_initializer(i32 %bits) alwaysinline {
  %p = inttoptr i32 %bits to ptr addrspace(4)
  ret ptr addrspace(4) %p
}

; texel-space coordinate: c * size when the sampler normalises (bit 0), else c
define internal float @__gcnsim_r600_texel(ptr addrspace(4) %smp, float %c, i32 %size) alwaysinline {
  %bits = ptrtoint ptr addrspace(4) %smp to i32
  %norm = and i32 %bits, 1
  %is = icmp ne i32 %norm, 0
  %f = uitofp i32 %size to float
  %s = fmul float %c, %f
  %r = select i1 %is, float %s, float %c
  ret float %r
}

define internal float @__gcnsim_r600_centre(i32 %c) alwaysinline {
  %f = sitofp i32 %c to float
  %r = fadd float %f, 5.000000e-01
  ret float %r
}

define internal <4 x float> @__gcnsim_r600_fetch2d(ptr addrspace(4) %img, ptr addrspace(4) %smp, float %x, float %y) alwaysinline {
  %rid = call i32 @llvm.OpenCL.image.get.resource.id.2d(ptr addrspace(4) %img)
  %tex = add i32 %rid, 2
  %sid = call i32 @llvm.OpenCL.sampler.get.resource.id(ptr addrspace(4) %smp)
  %c0 = insertelement <4 x float> zeroinitializer, float %x, i32 0
  %c = insertelement <4 x float> %c0, float %y, i32 1
  %v = call <4 x float> @llvm.r600.tex(<4 x float> %c, i32 0, i32 0, i32 0, i32 %tex, i32 %sid, i32 0, i32 0, i32 0, i32 0)
  ret <4 x float> %v
}

define internal <4 x float> @__gcnsim_r600_fetch3d(ptr addrspace(4) %img, ptr addrspace(4) %smp, float %x, float %y, float %z) alwaysinline {
  %rid = call i32 @llvm.OpenCL.image.get.resource.id.3d(ptr addrspace(4) %img)
  %tex = add i32 %rid, 2
  %sid = call i32 @llvm.OpenCL.sampler.get.resource.id(ptr addrspace(4) %smp)
  %c0 = insertelement <4 x float> zeroinitializer, float %x, i32 0
  %c1 = insertelement <4 x float> %c0, float %y, i32 1
  %c = insertelement <4 x float> %c1, float %z, i32 2
  %v = call <4 x float> @llvm.r600.tex(<4 x float> %c, i32 0, i32 0, i32 0, i32 %tex, i32 %sid, i32 0, i32 0, i32 0, i32 0)
  ret <4 x float> %v
}

; --- read_imagef 2D -------------------------------------------------------------------------------------
define linkonce_odr <4 x float> @_Z11read_imagef14ocl_image2d_ro11ocl_samplerDv2_f(ptr addrspace(4) %img, ptr addrspace(4) %smp, <2 x float> %c) alwaysinline {
  %size = call [3 x i32] @llvm.OpenCL.image.get.size.2d(ptr addrspace(4) %img)
  %w = extractvalue [3 x i32] %size, 0
  %h = extractvalue [3 x i32] %size, 1
  %cx = extractelement <2 x float> %c, i32 0
  %cy = extractelement <2 x float> %c, i32 1
  %x = call float @__gcnsim_r600_texel(ptr addrspace(4) %smp, float %cx, i32 %w)
  %y = call float @__gcnsim_r600_texel(ptr addrspace(4) %smp, float %cy, i32 %h)
  %v = call <4 x float> @__gcnsim_r600_fetch2d(ptr addrspace(4) %img, ptr addrspace(4) %smp, float %x, float %y)
  ret <4 x float> %v
}

define linkonce_odr <4 x float> @_Z11read_imagef14ocl_image2d_ro11ocl_samplerDv2_i(ptr addrspace(4) %img, ptr addrspace(4) %smp, <2 x i32> %c) alwaysinline {
  %ix = extractelement <2 x i32> %c, i32 0
  %iy = extractelement <2 x i32> %c, i32 1
  %x = call float @__gcnsim_r600_centre(i32 %ix)
  %y = call float @__gcnsim_r600_centre(i32 %iy)
  %v = call <4 x float> @__gcnsim_r600_fetch2d(ptr addrspace(4) %img, ptr addrspace(4) %smp, float %x, float %y)
  ret <4 x float> %v
}

define linkonce_odr <4 x float> @_Z11read_imagef14ocl_image2d_roDv2_i(ptr addrspace(4) %img, <2 x i32> %c) alwaysinline {
  %smp = call ptr addrspace(4) @__translate_sampler_initializer(i32 20)
  %v = call <4 x float> @_Z11read_imagef14ocl_image2d_ro11ocl_samplerDv2_i(ptr addrspace(4) %img, ptr addrspace(4) %smp, <2 x i32> %c)
  ret <4 x float> %v
}

; --- read_imagef 3D (coordinates are float4/int4; .w is ignored) --------------------------------------------
define linkonce_odr <4 x float> @_Z11read_imagef14ocl_image3d_ro11ocl_samplerDv4_f(ptr addrspace(4) %img, ptr addrspace(4) %smp, <4 x float> %c) alwaysinline {
  %size = call [3 x i32] @llvm.OpenCL.image.get.size.3d(ptr addrspace(4) %img)
  %w = extractvalue [3 x i32] %size, 0
  %h = extractvalue [3 x i32] %size, 1
  %d = extractvalue [3 x i32] %size, 2
  %cx = extractelement <4 x float> %c, i32 0
  %cy = extractelement <4 x float> %c, i32 1
  %cz = extractelement <4 x float> %c, i32 2
  %x = call float @__gcnsim_r600_texel(ptr addrspace(4) %smp, float %cx, i32 %w)
  %y = call float @__gcnsim_r600_texel(ptr addrspace(4) %smp, float %cy, i32 %h)
  %z = call float @__gcnsim_r600_texel(ptr addrspace(4) %smp, float %cz, i32 %d)
  %v = call <4 x float> @__gcnsim_r600_fetch3d(ptr addrspace(4) %img, ptr addrspace(4) %smp, float %x, float %y, float %z)
  ret <4 x float> %v
}

define linkonce_odr <4 x float> @_Z11read_imagef14ocl_image3d_ro11ocl_samplerDv4_i(ptr addrspace(4) %img, ptr addrspace(4) %smp, <4 x i32> %c) alwaysinline {
  %ix = extractelement <4 x i32> %c, i32 0
  %iy = extractelement <4 x i32> %c, i32 1
  %iz = extractelement <4 x i32> %c, i32 2
  %x = call float @__gcnsim_r600_centre(i32 %ix)
  %y = call float @__gcnsim_r600_centre(i32 %iy)
  %z = call float @__gcnsim_r600_centre(i32 %iz)
  %v = call <4 x float> @__gcnsim_r600_fetch3d(ptr addrspace(4) %img, ptr addrspace(4) %smp, float %x, float %y, float %z)
  ret <4 x float> %v
}

define linkonce_odr <4 x float> @_Z11read_imagef14ocl_image3d_roDv4_i(ptr addrspace(4) %img, <4 x i32> %c) alwaysinline {
  %smp = call ptr addrspace(4) @__translate_sampler_initializer(i32 20)
  %v = call <4 x float> @_Z11read_imagef14ocl_image3d_ro11ocl_samplerDv4_i(ptr addrspace(4) %img, ptr addrspace(4) %smp, <4 x i32> %c)
  ret <4 x float> %v
}

; --- write_imagef: a typed RAT store; the RAT's format converts (RAT id = write-image index + 1) ------------
define linkonce_odr void @_Z12write_imagef14ocl_image2d_woDv2_iDv4_f(ptr addrspace(4) %img, <2 x i32> %c, <4 x float> %v) alwaysinline {
  %rid = call i32 @llvm.OpenCL.image.get.resource.id.2d(ptr addrspace(4) %img)
  %rat = add i32 %rid, 1
  %x = extractelement <2 x i32> %c, i32 0
  %y = extractelement <2 x i32> %c, i32 1
  %i0 = insertelement <4 x i32> zeroinitializer, i32 %x, i32 0
  %i = insertelement <4 x i32> %i0, i32 %y, i32 1
  %d = bitcast <4 x float> %v to <4 x i32>
  call void @llvm.r600.rat.store.typed(<4 x i32> %d, <4 x i32> %i, i32 %rat)
  ret void
}

define linkonce_odr void @_Z12write_imagef14ocl_image3d_woDv4_iDv4_f(ptr addrspace(4) %img, <4 x i32> %c, <4 x float> %v) alwaysinline {
  %rid = call i32 @llvm.OpenCL.image.get.resource.id.3d(ptr addrspace(4) %img)
  %rat = add i32 %rid, 1
  %i = insertelement <4 x i32> %c, i32 0, i32 3
  %d = bitcast <4 x float> %v to <4 x i32>
  call void @llvm.r600.rat.store.typed(<4 x i32> %d, <4 x i32> %i, i32 %rat)
  ret void
}

; --- sizes: the implicit size argument the image pass adds after each image ---------------------------------
@SIZE_FUNCTIONS@
