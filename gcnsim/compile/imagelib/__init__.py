"""OpenCL image builtins for amdgcn, and the GCN descriptors they read.

libclc ships no image builtins for amdgcn, so `imagelib.ll` implements read_imagef / write_imagef /
get_image_width|height|depth|dim and `__translate_sampler_initializer` over `llvm.amdgcn.image.*` intrinsics.
This module renders it (the constant-sampler table is computed here from the OpenCL sampler bits), assembles it
with llvm-as-16 and keeps the bitcode in the cache. The T# and S# layouts it relies on are gcnsim/isa/descriptors.py,
which the emulator uses too, so both agree on one layout (docs/images.md).
"""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from gcnsim.errors import ToolchainError
from gcnsim.isa.descriptors import IMAGE_SIZE_FIELDS, SamplerState, sampler_descriptor
from gcnsim.paths import cache_dir

LIBRARY_SOURCE = Path(__file__).with_name("imagelib.ll")
LLVM_AS = "llvm-as-16"


def render_library() -> str:
    """imagelib.ll with the constant-sampler table and the size functions filled in."""
    rows = []
    for bits in range(64):
        words = sampler_descriptor(SamplerState.from_bits(bits))
        rows.append("<4 x i32> <" + ", ".join(f"i32 {w}" for w in words) + ">")
    text = LIBRARY_SOURCE.read_text()
    return text.replace("@SAMPLER_TABLE@", ", ".join(rows)).replace("@SIZE_FUNCTIONS@", _size_functions())


def _size_functions() -> str:
    fields = IMAGE_SIZE_FIELDS
    out = []
    for image in ("image2d", "image3d"):
        names = ["width", "height"] + (["depth"] if image == "image3d" else [])
        for access in ("ro", "wo"):
            mangled = f"14ocl_{image}_{access}"
            for name in names:
                word, shift, mask = fields[name]
                out.append(f"define linkonce_odr i32 @_Z{len('get_image_' + name)}get_image_{name}{mangled}(ptr addrspace(4) %i)"
                           f" alwaysinline {{\n  %r = call i32 @__gcnsim_field(ptr addrspace(4) %i, i32 {word}, "
                           f"i32 {shift}, i32 {mask})\n  ret i32 %r\n}}\n")
            out.append(_dim_function(mangled, names, fields))
    return "\n".join(out)


def _dim_function(mangled: str, names: list[str], fields: dict) -> str:
    lanes = 2 if len(names) == 2 else 4
    body = [f"define linkonce_odr <{lanes} x i32> @_Z13get_image_dim{mangled}(ptr addrspace(4) %i) alwaysinline {{"]
    previous = "zeroinitializer"
    for lane, name in enumerate(names):
        word, shift, mask = fields[name]
        body.append(f"  %{name} = call i32 @__gcnsim_field(ptr addrspace(4) %i, i32 {word}, i32 {shift}, i32 {mask})")
        body.append(f"  %v{lane} = insertelement <{lanes} x i32> {previous}, i32 %{name}, i32 {lane}")
        previous = f"%v{lane}"
    body.append(f"  ret <{lanes} x i32> {previous}\n}}\n")
    return "\n".join(body)


def library_bitcode() -> Path:
    """The assembled library (.bc), built once per library text and kept under cache_dir()/imagelib."""
    return assemble_library(render_library(), "imagelib", "the image library")


def assemble_library(text: str, stem: str, what: str) -> Path:
    """Assemble LLVM IR text with llvm-as once per text, kept as cache_dir()/imagelib/STEM-DIGEST.bc."""
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    target = cache_dir() / "imagelib" / f"{stem}-{digest}.bc"
    if target.is_file():
        return target
    if shutil.which(LLVM_AS) is None:
        raise ToolchainError("llvm-as-16", "not found; install it with: apt-get install llvm-16 (or run make setup)")
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=".tmp-", suffix=".bc")
    os.close(fd)
    proc = subprocess.run([LLVM_AS, "-o", tmp, "-"], input=text, capture_output=True, text=True)
    if proc.returncode != 0:
        os.unlink(tmp)
        raise ToolchainError("llvm-as-16", f"could not assemble {what}: {proc.stderr.strip()}")
    os.replace(tmp, target)
    return target
    if shutil.which(LLVM_AS) is None:
        raise ToolchainError("llvm-as-16", "not found; install it with: apt-get install llvm-16 (or run make setup)")
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=".tmp-", suffix=".bc")
    os.close(fd)
    proc = subprocess.run([LLVM_AS, "-o", tmp, "-"], input=text, capture_output=True, text=True)
    if proc.returncode != 0:
        os.unlink(tmp)
        raise ToolchainError("llvm-as-16", f"could not assemble the image library: {proc.stderr.strip()}")
    os.replace(tmp, target)
    return target
