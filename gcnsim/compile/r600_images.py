"""OpenCL images for TeraScale: the r600 image library (imagelib/imagelib_r600.ll) and the per-kernel IR step that
lets LLVM's own "R600 OpenCL Image Type Pass" give every image and sampler a fixed id (docs/older-targets.md).

The pass (R600OpenCLImageTypeLoweringPass, run by llc-16 before instruction selection) reads the pre-2015
`!opencl.kernels` metadata, which clang-16 no longer writes: `with_image_metadata` adds it to a kernel's extracted
IR from the kernel's own `kernel_arg_*` nodes. With it the pass numbers read_only images, write_only images and
samplers by their order among the kernel's arguments of that kind, and appends an implicit `[3 x i32]` size and
`[2 x i32]` format argument after every image (so the constant-buffer layout changes; gcnsim.compile.r600_abi).
Constant samplers (`__constant sampler_t s = CLK_...`) reach the sampler-id getter as constants, which the pass
does not resolve: they get the ids after the sampler arguments, one per distinct sampler value, here.
`bindings` records every id so the emulator binds the same resources (a TEX resource, a RAT, a sampler state).
"""
from __future__ import annotations

import re
from pathlib import Path

from gcnsim.compile.imagelib import assemble_library


LIBRARY_SOURCE = Path(__file__).parent / "imagelib" / "imagelib_r600.ll"
TEX_FIRST_ID = 2      # Mesa evergreen_compute.c: TEX/VTX 0 parameters, 1 global memory, read images from 2
RAT_FIRST_ID = 1      # RAT 0 global memory, write images from 1
MAX_SAMPLERS = 18     # sampler ids 0..17 per stage (Evergreen: SQ_TEX_SAMPLER_WORD* has 18 per shader stage)
_ARG_KINDS = ("kernel_arg_addr_space", "kernel_arg_access_qual", "kernel_arg_type", "kernel_arg_base_type",
              "kernel_arg_type_qual")
_CONST_SAMPLER = re.compile(r"(%[\w.]+) = (?:tail )?call i32 @llvm\.OpenCL\.sampler\.get\.resource\.id\(ptr "
                            r"addrspace\(4\) (?:nonnull |noundef )*inttoptr \(i32 (-?\d+) to ptr addrspace\(4\)\)\)[^\n]*")
_METADATA = re.compile(r"^(![\w.]+) = (?:distinct )?!\{(.*)\}\s*$", re.M)


def render_library() -> str:
    out = []
    for image, lanes in (("image2d", 2), ("image3d", 3)):
        names = ["width", "height", "depth"][:lanes]
        dim = image[-2:]
        for access in ("ro", "wo"):
            mangled = f"14ocl_{image}_{access}"
            for i, name in enumerate(names):
                fn = f"get_image_{name}"
                out.append(f"define linkonce_odr i32 @_Z{len(fn)}{fn}{mangled}(ptr addrspace(4) %i) alwaysinline {{\n"
                           f"  %s = call [3 x i32] @llvm.OpenCL.image.get.size.{dim}(ptr addrspace(4) %i)\n"
                           f"  %r = extractvalue [3 x i32] %s, {i}\n  ret i32 %r\n}}\n")
            vec = 2 if lanes == 2 else 4
            body = [f"define linkonce_odr <{vec} x i32> @_Z13get_image_dim{mangled}(ptr addrspace(4) %i) "
                    f"alwaysinline {{", f"  %s = call [3 x i32] @llvm.OpenCL.image.get.size.{dim}(ptr addrspace(4) %i)"]
            prev = "zeroinitializer"
            for i in range(lanes):
                body += [f"  %e{i} = extractvalue [3 x i32] %s, {i}",
                         f"  %v{i} = insertelement <{vec} x i32> {prev}, i32 %e{i}, i32 {i}"]
                prev = f"%v{i}"
            out.append("\n".join(body + [f"  ret <{vec} x i32> {prev}\n}}\n"]))
    return LIBRARY_SOURCE.read_text().replace("@SIZE_FUNCTIONS@", "\n".join(out))


def library_bitcode() -> Path:
    """The assembled r600 library (.bc), built once per library text under cache_dir()/imagelib."""
    return assemble_library(render_library(), "imagelib-r600", "the r600 image library")


def _metadata_nodes(text: str) -> dict[str, str]:
    return {m.group(1): m.group(2) for m in _METADATA.finditer(text)}


def _kernel_arg_nodes(text: str, kernel: str) -> dict[str, str] | None:
    head = re.search(rf"^define [^\n]*@{re.escape(kernel)}\((?:[^\n]*)$", text, re.M)
    if head is None:
        return None
    refs = dict(re.findall(r"!(kernel_arg_\w+) (![\w.]+)", head.group(0)))
    nodes = _metadata_nodes(text)
    if any(kind not in refs or refs[kind] not in nodes for kind in _ARG_KINDS):
        return None
    return {kind: nodes[refs[kind]] for kind in _ARG_KINDS}


def _strings(node: str) -> list[str]:
    return re.findall(r'!"([^"]*)"', node)


def with_image_metadata(text: str, kernel: str) -> tuple[str, tuple[dict, ...]]:
    """`text` (one kernel's IR) with `!opencl.kernels` for the image pass and its constant samplers resolved, and
    the kernel's resource bindings: kind (tex | rat | sampler), id, and the argument index or sampler bits."""
    nodes = _kernel_arg_nodes(text, kernel)
    if nodes is None or "llvm.OpenCL." not in text:
        return text, ()
    types, access = _strings(nodes["kernel_arg_type"]), _strings(nodes["kernel_arg_access_qual"])
    bindings, counts = [], {"tex": 0, "rat": 0, "sampler": 0}
    for index, (kind, qual) in enumerate(zip(types, access)):
        if kind in ("image2d_t", "image3d_t"):
            what = "tex" if qual == "read_only" else "rat"
            first = TEX_FIRST_ID if what == "tex" else RAT_FIRST_ID
            bindings.append({"kind": what, "id": first + counts[what], "arg": index, "image": kind})
            counts[what] += 1
        elif kind == "sampler_t":
            bindings.append({"kind": "sampler", "id": counts["sampler"], "arg": index})
            counts["sampler"] += 1
    constant_ids: dict[int, int] = {}

    def resolve(match: re.Match) -> str:
        bits = int(match.group(2)) & 0xFFFFFFFF
        if bits not in constant_ids:
            constant_ids[bits] = counts["sampler"] + len(constant_ids)
            bindings.append({"kind": "sampler", "id": constant_ids[bits], "sampler_bits": bits})
        return f"{match.group(1)} = add i32 {constant_ids[bits]}, 0"

    text = _CONST_SAMPLER.sub(resolve, text)
    base = max((int(n) for n in re.findall(r"^!(\d+) = ", text, re.M)), default=-1) + 1
    rows = [f"!{base + 1 + i} = !{{!\"{kind}\"{', ' if nodes[kind].strip() else ''}{nodes[kind]}}}"
            for i, kind in enumerate(_ARG_KINDS)]
    kernel_node = ", ".join(f"!{base + 1 + i}" for i in range(len(_ARG_KINDS)))
    text = text.rstrip("\n") + f"\n\n!opencl.kernels = !{{!{base}}}\n!{base} = !{{ptr @{kernel}, {kernel_node}}}\n" + \
        "\n".join(rows) + "\n"
    return text, tuple(bindings)
