"""Run a Launch of a GLSL/HLSL compute shader functionally on Mesa's lavapipe (the CPU Vulkan driver from
mesa-vulkan-drivers): the role PoCL plays for OpenCL C. The same SPIR-V RADV compiles runs with the launch's
buffers, images and samplers bound at their (set, binding) and its scalar arguments as push constants
(gcnsim.shader_launch): the module RADV compiled, kept in the CompiledKernel, so custom HLSL register shifts,
defines and includes are the kernel's own.

The Vulkan work happens in a child process (lavapipe_worker.py, run with this Python and
VK_ICD_FILENAMES=<lvp ICD>) so a driver crash is a ToolchainError naming lavapipe, never a dead caller.
`run_launch` returns the final contents of every buffer; the inputs are not modified."""
from __future__ import annotations

import base64
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from . import lavapipe_sets
from .errors import BadInput, ToolchainError
from .isa.image_formats import IMAGE_FORMATS, texels_from_memory, texels_to_memory
from .launch import Launch
from .shader_fields import resolve_fields
from .shader_launch import bind_buffers, push_constant_block

LVP_ICD_JSON = "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json"
WORKER = Path(__file__).with_name("lavapipe_worker.py")
WORKER_TIMEOUT_S = 600
# launch-file image formats (gcnsim.isa.image_formats) -> the Vulkan format with the same texel bytes in memory
# (r11g11b10f: R in bits 0-10, G 11-21, B 22-31, as B10G11R11_UFLOAT_PACK32)
VK_FORMATS = {"r32f": "VK_FORMAT_R32_SFLOAT", "rg32f": "VK_FORMAT_R32G32_SFLOAT",
              "rgba32f": "VK_FORMAT_R32G32B32A32_SFLOAT", "r16f": "VK_FORMAT_R16_SFLOAT",
              "rgba16f": "VK_FORMAT_R16G16B16A16_SFLOAT", "rgba8": "VK_FORMAT_R8G8B8A8_UNORM",
              "r8": "VK_FORMAT_R8_UNORM", "rg8": "VK_FORMAT_R8G8_UNORM", "r16": "VK_FORMAT_R16_UNORM",
              "r11g11b10f": "VK_FORMAT_B10G11R11_UFLOAT_PACK32"}


def run_launch(kernel, launch: Launch) -> dict[str, np.ndarray]:
    """`kernel`: the CompiledKernel of the shader: its reflection decides the bindings and push constants, and its
    SPIR-V (the module RADV compiled, kept in radv_abi) is what runs."""
    bound, push, spirv = check_reference(kernel, launch)
    entry = "main" if kernel.language == "glsl" else kernel.name
    layout = [dict(b) for b in kernel.radv_abi.get("bindings", [])]
    with tempfile.TemporaryDirectory(prefix="gcnsim-lvp-") as tmp:
        resources = [_resource(b, Path(tmp) / f"arg{i}.npy") for i, b in enumerate(bound)]
        if lavapipe_sets.needs_folding(layout):       # more sets than lavapipe binds: all in set 0
            folded = lavapipe_sets.folded_bindings(layout)
            spirv = lavapipe_sets.fold_spirv(spirv, folded)
            for item in layout + resources:
                item["set"], item["binding"] = 0, folded[(int(item["set"]), int(item["binding"]))]
        spv = Path(tmp) / "shader.spv"
        spv.write_bytes(spirv)
        groups = list(launch.num_groups) + [1] * (3 - len(launch.num_groups))
        request = {"spirv_path": str(spv), "entry": entry, "layout": layout, "resources": resources,
                   "push_constants_hex": push.hex(), "push_constant_bytes": len(push), "groups": groups}
        _run_worker(request, tmp)
        args = {b.arg.name: b.arg for b in bound}
        out = {}
        for r in resources:
            if r["kind"] == "buffer":
                out[r["name"]] = np.load(r["path"], allow_pickle=False)
            elif r["kind"] == "image" and r["access"] != "read_only":   # the texels' bytes -> the launch's values
                arg = args[r["name"]]
                out[r["name"]] = texels_from_memory(IMAGE_FORMATS[arg.format], np.load(r["path"]), arg.data.shape)
        return out


# SPIR-V capabilities of subgroup operations (GroupNonUniform*, and the KHR ballot/vote extensions)
SUBGROUP_CAPABILITIES = {61: "GroupNonUniform", 62: "GroupNonUniformVote", 63: "GroupNonUniformArithmetic",
                         64: "GroupNonUniformBallot", 65: "GroupNonUniformShuffle",
                         66: "GroupNonUniformShuffleRelative", 67: "GroupNonUniformClustered",
                         68: "GroupNonUniformQuad", 4423: "SubgroupBallotKHR", 4431: "SubgroupVoteKHR"}
_OP_CAPABILITY = 17


def check_reference(kernel, launch: Launch) -> tuple[list, bytes, bytes]:
    """What lavapipe cannot run the same way as the GPU, refused before any work (exit 2): image formats it is not
    given, subgroup operations; returns the bound arguments, the push-constant bytes and the SPIR-V."""
    if not Path(LVP_ICD_JSON).is_file():
        raise ToolchainError("lavapipe", f"{LVP_ICD_JSON} missing; install the Debian package mesa-vulkan-drivers")
    where = f"kernel {kernel.name} (lavapipe)"
    launch = resolve_fields(kernel, launch, where)
    launch.check_grid(where)
    bound = bind_buffers(kernel, launch, where)
    _check_formats(bound, where)
    push = push_constant_block(kernel, launch, where)
    spirv = base64.b64decode(str(kernel.radv_abi.get("spirv_base64", "")))
    if not spirv:
        raise ToolchainError("lavapipe", f"kernel {kernel.name}: the compiled kernel carries no SPIR-V (a cache "
                                         f"entry from an older gcnsim?); run with GCNSIM_NO_CACHE=1")
    _refuse_subgroups(spirv, where)
    return bound, push, spirv


def _refuse_subgroups(spirv: bytes, where: str) -> None:
    """lavapipe's subgroups are 8 lanes (llvmpipe's 256-bit vectors), GCN's waves 64: a shader that reduces, votes or
    shuffles across its subgroup computes another function there, so the check would compare the wrong thing."""
    words = [int.from_bytes(spirv[i:i + 4], sys.byteorder) for i in range(20, len(spirv) - len(spirv) % 4, 4)]
    used, pos = [], 0
    while pos < len(words) and words[pos] >> 16:
        if words[pos] & 0xFFFF == _OP_CAPABILITY and words[pos + 1] in SUBGROUP_CAPABILITIES:
            used.append(SUBGROUP_CAPABILITIES[words[pos + 1]])
        pos += words[pos] >> 16
    if used:
        raise BadInput(f"{where}: the shader uses subgroup operations (SPIR-V {', '.join(used)}); lavapipe's "
                       f"subgroups are 8 invocations wide and GCN's waves 64, so --check cannot compare their "
                       f"results: run without --check (the emulator runs them with 64-lane waves)")


def _check_formats(bound, where: str) -> None:
    for b in bound:
        if b.arg.kind == "image" and b.arg.format not in VK_FORMATS:
            raise BadInput(f"{where}: image {b.arg.name}: the lavapipe reference takes {', '.join(VK_FORMATS)} "
                           f"images, not {b.arg.format}; run without --check, or give another format")


def _resource(bound, path: Path) -> dict:
    """One argument as the worker takes it: its descriptor, and its data in a .npy file (rewritten with the final
    contents for buffers and written images)."""
    arg = bound.arg
    spec = {"name": arg.name, "kind": arg.kind, "set": bound.descriptor_set, "binding": bound.binding,
            "index": bound.array_index, "type": bound.type}
    if arg.kind == "buffer":
        np.save(path, np.ascontiguousarray(arg.data), allow_pickle=False)
        spec["path"] = str(path)
    if arg.kind == "image":             # the texels as they lie in memory (r11g11b10f packed), (d, h, w, bytes)
        depth, height, width, _ = arg.data.shape
        raw = texels_to_memory(IMAGE_FORMATS[arg.format], arg.data).reshape(depth, height, width, -1)
        np.save(path, raw, allow_pickle=False)
        spec["path"] = str(path)
    if arg.kind == "image":
        spec.update(format=arg.format, vk_format=VK_FORMATS[arg.format], dims=arg.dims, access=arg.access)
    if arg.kind == "sampler":
        spec.update(normalized=arg.normalized_coords, addressing=arg.addressing, filtering=arg.filtering)
    return spec


def _run_worker(request: dict, tmp: str) -> dict:
    env = dict(os.environ)
    env.update(VK_ICD_FILENAMES=LVP_ICD_JSON, XDG_RUNTIME_DIR=tmp, LP_NUM_THREADS="1")
    env.pop("RADV_DEBUG", None)
    try:
        proc = subprocess.run([sys.executable, str(WORKER)], input=json.dumps(request), capture_output=True,
                              text=True, timeout=WORKER_TIMEOUT_S, env=env)
    except subprocess.TimeoutExpired:
        raise ToolchainError("lavapipe", f"the dispatch ran for more than {WORKER_TIMEOUT_S} s; killed") from None
    try:
        reply = json.loads(proc.stdout.strip().splitlines()[-1]) if proc.stdout.strip() else {}
    except ValueError:
        reply = {}
    if proc.returncode != 0 or "error" in reply:
        if os.environ.get("GCNSIM_DEBUG"):
            print(proc.stderr, file=sys.stderr)
        detail = reply.get("error") or (proc.stderr.strip()[-400:] or f"exit status {proc.returncode}")
        raise ToolchainError("lavapipe", f"the reference dispatch failed: {detail}")
    return reply

