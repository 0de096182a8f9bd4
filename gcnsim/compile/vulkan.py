"""GLSL/HLSL compute front end: glslang -> SPIR-V (spirv-val) -> Mesa RADV on a null device -> CompiledKernel.

    compile_vulkan("shaders/starter/copy.comp", "ps4")                    # ACO (RADV's default compiler)
    compile_vulkan("shaders/starter/sampler_lesson.hlsl", "hd7970", entry="SharedSampler", compiler="llvm")

The Vulkan work runs in a child process (radv_worker.py) so a driver crash or hang is a ToolchainError naming RADV
and the chip family, never a dead caller. Figures are RADV's own pipeline statistics, copied verbatim.
On GFX6/7 ACO cannot print its code here (it shells out to CLRX's `clrxdisasm`, which Debian does not ship), so the
ISA text then comes from gcnsim's own GFX6/7 decoder standing in for clrxdisasm when it is available, else from
RADV's LLVM backend for the same SPIR-V; `CompiledKernel.isa_source` says which. See docs/vulkan.md.
"""
from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any, Iterable

from gcnsim.compile import cache
from gcnsim.compile.gcn_decode.listing import clean_assembly as _clean_assembly
from gcnsim.compile.kernel import CompiledKernel
from gcnsim.compile.options import define_flags, parse_defines
from gcnsim.errors import BadInput, ToolchainError
from gcnsim.paths import REPO_ROOT

ICD_JSON = "/usr/share/vulkan/icd.d/radeon_icd.x86_64.json"
WORKER = Path(__file__).with_name("radv_worker.py")
WORKER_TIMEOUT_S = 120          # pipeline creation takes well under a second; longer means RADV hung
TOOL_PACKAGES = {"glslangValidator": "glslang-tools", "spirv-val": "spirv-tools", "spirv-cross": "spirv-cross"}
# HLSL t#, s#, u#, b# registers -> Vulkan bindings #, 16+#, 32+#, 48+# (u# covers images, UAVs and SSBOs)
HLSL_BINDING_SHIFTS = (("--shift-sampler-binding", 16), ("--shift-image-binding", 32), ("--shift-uav-binding", 32),
                       ("--shift-ssbo-binding", 32), ("--shift-cbuffer-binding", 48))
# Descriptor sizes in SGPRs (GCN ISA manuals: image resource 8 dwords, sampler 4, buffer resource 4).
IMAGE_DESCRIPTOR_SGPRS, SAMPLER_DESCRIPTOR_SGPRS, BUFFER_DESCRIPTOR_SGPRS = 8, 4, 4
SKIPPED_STATISTICS = {"Driver pipeline hash", "Hash"}   # identities, not figures
NO_ASSEMBLY = "not supported"   # RADV's "Shader disassembly is not supported in the current configuration."


def compile_vulkan(path: str | Path, target: Any, *, entry: str | None = None, defines=None,
                   include_dirs: Iterable[str] = (), compiler: str = "aco") -> list[CompiledKernel]:
    """Compile a GLSL (.comp/.glsl) or HLSL (.hlsl) compute shader for `target` with RADV's `compiler`
    ("aco" or "llvm"). One CompiledKernel per entry point: GLSL has one; HLSL `entry`, or else every
    [numthreads] function. Cached by content (source, includes, defines, tools, target, compiler)."""
    from gcnsim.compile import resolve_target
    source = Path(path)
    if not source.is_file():
        raise BadInput(f"{path}: no such source file")
    if compiler not in ("aco", "llvm"):
        raise BadInput(f"--compiler {compiler!r}: choose aco or llvm")
    resolved = resolve_target(target)
    family = _radv_family(resolved)
    language = "hlsl" if source.suffix.lower() == ".hlsl" else "glsl"
    parsed = parse_defines(defines)
    dirs = tuple(str(d) for d in include_dirs)
    return [kernel for entry_point in _entry_points(source, language, entry)
            for kernel in _cached_compile(source, resolved, family, language, entry_point, parsed, dirs, compiler)]


def _cached_compile(source: Path, target: Any, family: str, language: str, entry: str, defines, dirs,
                    compiler: str) -> list[CompiledKernel]:
    key = cache.make_key(source_path=source, include_dirs=dirs, defines=defines, flags=(language, entry),
                         mcpu=family, compiler=f"radv-{compiler}", compiler_version=_toolchain_stamp(),
                         extra=(getattr(target, "name", str(target)), cache.file_digest(__file__),
                                cache.file_digest(WORKER), _decoder_stamp()))
    build = lambda: [_compile(source, target, family, language, entry, defines, dirs, compiler)]  # noqa: E731
    return cache.cached(key, build)


def _compile(source: Path, target: Any, family: str, language: str, entry: str, defines, dirs,
             compiler: str) -> CompiledKernel:
    with tempfile.TemporaryDirectory(prefix="gcnsim-vk-") as tmp:
        spv = Path(tmp) / "shader.spv"
        commands = [_glslang(source, language, entry, defines, dirs, spv)]
        commands.append(_run_tool(["spirv-val", "--target-env", "vulkan1.1", str(spv)], "spirv-val", source))
        reflection = _reflect(spv, source)
        commands.append(("spirv-cross", "--reflect", str(spv)))
        bindings = reflected_bindings(reflection)
        check_bindings(bindings, source)
        request = {"spirv_path": str(spv), "entry": "main" if language == "glsl" else entry,
                   "bindings": bindings, "push_constant_bytes": push_constant_bytes(reflection),
                   "mimg_coords": mimg_coords(reflection)}
        exe = run_worker(request, family, compiler, tmp)["executables"][0]
        commands.append(tuple(_worker_env_line(family, compiler)) + (sys.executable, str(WORKER)))
        isa_text, isa_source = _assembly(exe, compiler, family, str(getattr(target, "generation", "")))
        if not isa_text:   # ACO printed nothing on GFX6/7: the same SPIR-V through RADV's LLVM backend
            llvm_exe = run_worker(request, family, "llvm", tmp)["executables"][0]
            isa_text = _clean_assembly(llvm_exe["representations"].get("Assembly", ""))
            commands.append(tuple(_worker_env_line(family, "llvm")) + (sys.executable, str(WORKER)))
    stats = {k: float(v) for k, v in exe["statistics"].items() if k not in SKIPPED_STATISTICS}
    stats.update(sgpr_breakdown(reflection, isa_text, int(stats.get("SGPRs", 0))))
    wave = int(exe.get("subgroup_size") or 64)
    return CompiledKernel(
        name=source.stem if language == "glsl" else entry, source_path=str(source), language=language,
        compiler=compiler, target=getattr(target, "name", str(target)), mcpu=family, isa_text=isa_text,
        vgprs=int(stats.get("VGPRs", 0)), sgprs=int(stats.get("SGPRs", 0)), lds_bytes=int(stats.get("LDS size", 0)),
        scratch_bytes=int(stats.get("Scratch size", 0)) // wave, code_bytes=int(stats.get("Code size", 0)),
        vgpr_spills=int(stats.get("Spilled VGPRs", 0)), sgpr_spills=int(stats.get("Spilled SGPRs", 0)),
        compiler_waves_per_simd=int(stats["Subgroups per SIMD"]) if "Subgroups per SIMD" in stats else None,
        reqd_work_group_size=_workgroup_size(reflection), statistics=stats,
        command=tuple(" ".join(c).replace(tmp, "$TMP") for c in commands), isa_source=isa_source)


# ---------------------------------------------------------------- target and entry point

def _radv_family(target: Any) -> str:
    family = getattr(target, "radv_family", None)
    if not family:
        raise BadInput(f"target {getattr(target, 'name', target)}: no RADV family (it is not a GCN part); "
                       f"GLSL/HLSL compute needs a GCN target such as ps4, hd7970 or r9-nano")
    return str(family)


_NUMTHREADS_ENTRY = re.compile(r"\[\s*numthreads\s*\([^)]*\)\s*\]\s*(?:\[[^\]]*\]\s*)*\w+\s+(\w+)\s*\(")
_COMMENTS = re.compile(r"//[^\n]*|/\*.*?\*/", re.DOTALL)


def _entry_points(source: Path, language: str, entry: str | None) -> list[str]:
    """GLSL: main. HLSL: `entry`, else every function marked [numthreads(...)] in the file (else main)."""
    if language == "glsl":
        if entry not in (None, "main", source.stem):
            raise BadInput(f"{source}: a GLSL compute shader has one entry point, main(); --kernel {entry!r} does "
                           f"not apply (it selects the entry point of an HLSL file)")
        return ["main"]
    found = _NUMTHREADS_ENTRY.findall(_COMMENTS.sub("", source.read_text(errors="replace")))
    if entry is None:
        return found or ["main"]
    if found and entry not in found:
        raise BadInput(f"{source}: no entry point named {entry!r}; [numthreads] entry points in this file: "
                       f"{', '.join(found)}")
    return [entry]


# ---------------------------------------------------------------- glslang, spirv-val, spirv-cross

def _tool(name: str) -> str:
    found = shutil.which(name)
    if not found:
        raise ToolchainError(name, f"not found on PATH; install the Debian package {TOOL_PACKAGES[name]} "
                                   f"(apt-get install {TOOL_PACKAGES[name]}, or run `make setup`)")
    return found


def _glslang_flags(language: str, source: Path, entry: str) -> list[str]:
    flags = ["-V", "--target-env", "vulkan1.1"]
    if language == "hlsl":
        flags += ["-D", "-e", entry, "-S", "comp"]
        for flag, shift in HLSL_BINDING_SHIFTS:
            flags += [flag, str(shift)]
    elif source.suffix.lower() == ".glsl":
        flags += ["-S", "comp"]
    return flags


def _glslang(source: Path, language: str, entry: str, defines, dirs, spv: Path) -> tuple[str, ...]:
    argv = [_tool("glslangValidator"), *_glslang_flags(language, source, entry)]
    argv += define_flags(defines) + [f"-I{d}" for d in dirs] + ["-o", str(spv), str(source)]
    proc = subprocess.run(argv, capture_output=True, text=True)
    if proc.returncode != 0:
        raise BadInput(_glslang_message(source, proc.stdout + proc.stderr))
    return tuple(["glslangValidator", *argv[1:]])


def _glslang_message(source: Path, output: str) -> str:
    errors = [line.strip() for line in output.splitlines() if line.startswith("ERROR:") and "compilation errors" not in line]
    detail = "\n".join(errors) if errors else output.strip()
    return f"{source}: glslang rejected the shader:\n{detail}"


def _run_tool(argv: list[str], name: str, source: Path) -> tuple[str, ...]:
    proc = subprocess.run([_tool(name), *argv[1:]], capture_output=True, text=True)
    if proc.returncode != 0:
        raise ToolchainError(name, f"{source}: glslang produced invalid SPIR-V:\n{(proc.stdout + proc.stderr).strip()}")
    return tuple(argv)


def _reflect(spv: Path, source: Path) -> dict:
    proc = subprocess.run([_tool("spirv-cross"), str(spv), "--reflect", "--output", "/dev/stdout"],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        raise ToolchainError("spirv-cross", f"{source}: reflection failed: {proc.stderr.strip()}")
    try:
        return json.loads(proc.stdout)
    except ValueError as exc:
        raise ToolchainError("spirv-cross", f"{source}: reflection is not JSON ({exc})") from None


# reflection section -> descriptor type, by the GLSL type spirv-cross prints
def _descriptor_type(section: str, type_name: str) -> str:
    buffer = "Buffer" in type_name
    if section == "textures":
        return "uniform_texel_buffer" if buffer else "combined_image_sampler"
    if section == "separate_images":
        return "uniform_texel_buffer" if buffer else "sampled_image"
    if section == "images":
        return "storage_texel_buffer" if buffer else "storage_image"
    return {"separate_samplers": "sampler", "ubos": "uniform_buffer", "ssbos": "storage_buffer"}[section]


REFLECTED_SECTIONS = ("textures", "separate_images", "separate_samplers", "images", "ubos", "ssbos")


def reflected_bindings(reflection: dict) -> list[dict]:
    """Every descriptor binding of the shader: set, binding, Vulkan descriptor type, array count."""
    bindings = []
    for section in REFLECTED_SECTIONS:
        for res in reflection.get(section, []):
            count = 1
            for dim in res.get("array", []):
                count *= max(int(dim), 1)   # a runtime-sized array (0) gets one descriptor here
            bindings.append({"set": int(res.get("set", 0)), "binding": int(res.get("binding", 0)),
                             "type": _descriptor_type(section, str(res.get("type", ""))), "count": count,
                             "name": res.get("name", "")})
    return sorted(bindings, key=lambda b: (b["set"], b["binding"]))


def check_bindings(bindings: list[dict], source: Path) -> None:
    """Two resources on one (set, binding) would make the descriptor set layout, and so the code, wrong."""
    seen: dict[tuple[int, int], str] = {}
    for b in bindings:
        key = (b["set"], b["binding"])
        if key in seen:
            raise BadInput(f"{source}: '{seen[key]}' and '{b['name']}' share descriptor set {key[0]} binding "
                           f"{key[1]}; give them distinct bindings (HLSL: registers t#, s#, u#, b# map to "
                           f"bindings #, 16+#, 32+#, 48+#)")
        seen[key] = b["name"]


_SCALAR_BYTES = {"float": 4, "int": 4, "uint": 4, "bool": 4, "double": 8, "int64_t": 8, "uint64_t": 8,
                 "half": 2, "float16_t": 2}
_VECTOR = re.compile(r"^(|i|u|b|d)vec([234])$")
_MATRIX = re.compile(r"^(|d)mat([234])(?:x([234]))?$")


def _type_bytes(type_name: str, types: dict, member: dict | None = None) -> int:
    if type_name in types:
        return _struct_bytes(types[type_name], types)
    if type_name in _SCALAR_BYTES:
        return _SCALAR_BYTES[type_name]
    vec = _VECTOR.match(type_name)
    if vec:
        return int(vec.group(2)) * (8 if vec.group(1) == "d" else 4)
    mat = _MATRIX.match(type_name)
    if mat:
        columns = int(mat.group(2))
        stride = int((member or {}).get("matrix_stride", 16))
        return columns * stride
    return 16   # an unknown type: a conservative vec4


def _struct_bytes(struct: dict, types: dict) -> int:
    end = 0
    for m in struct.get("members", []):
        size = _type_bytes(str(m.get("type", "")), types, m)
        for dim in m.get("array", []):
            size = max(int(dim), 1) * int(m.get("array_stride", size))
        end = max(end, int(m.get("offset", 0)) + size)
    return end


def push_constant_bytes(reflection: dict) -> int:
    """Size of the push-constant block (what the pipeline layout's range must cover), rounded to dwords."""
    types = reflection.get("types", {})
    total = 0
    for block in reflection.get("push_constants", []):
        total = max(total, _type_bytes(str(block.get("type", "")), types))
    return (total + 3) // 4 * 4


_DIMENSION = re.compile(r"(1D|2D|3D|Cube|Rect)(MS)?")
_COORDS = {"1D": 1, "2D": 2, "Rect": 2, "3D": 3, "Cube": 2}   # a cube's face (and any array layer) comes with DA


def mimg_coords(reflection: dict) -> str:
    """Image coordinate counts for the GFX6/7 decoder, e.g. "sample=3,load=2", from the image types: sampled
    images (textures, separate images) and all images for loads/stores. A kind whose images disagree is left out
    (the decoder then assumes 2D)."""
    def coords(sections):
        found = set()
        for section in sections:
            for res in reflection.get(section, []):
                dim = _DIMENSION.search(str(res.get("type", "")))
                if dim and "Buffer" not in str(res.get("type", "")):
                    found.add(_COORDS[dim.group(1)] + (1 if dim.group(2) else 0))
        return found.pop() if len(found) == 1 else None
    parts = {"sample": coords(("textures", "separate_images")), "load": coords(("images",))}
    if parts["load"] is None:
        parts["load"] = coords(("textures", "separate_images", "images"))
    return ",".join(f"{k}={v}" for k, v in parts.items() if v is not None)


def _workgroup_size(reflection: dict) -> tuple[int, int, int] | None:
    for ep in reflection.get("entryPoints", []):
        if any(ep.get("workgroup_size_is_spec_constant_id", [])):
            return None
        size = ep.get("workgroup_size")
        if size and len(size) == 3:
            return (int(size[0]), int(size[1]), int(size[2]))
    return None


# ---------------------------------------------------------------- the RADV worker process

def _worker_env_line(family: str, compiler: str) -> list[str]:
    line = [f"RADV_FORCE_FAMILY={family}", f"VK_ICD_FILENAMES={ICD_JSON}"]
    return line + (["RADV_DEBUG=llvm"] if compiler == "llvm" else [])


def worker_env(family: str, compiler: str, runtime_dir: str) -> dict[str, str]:
    env = dict(os.environ)
    env.pop("RADV_DEBUG", None)
    env.update(RADV_FORCE_FAMILY=family, VK_ICD_FILENAMES=ICD_JSON, XDG_RUNTIME_DIR=runtime_dir,
               MESA_SHADER_CACHE_DISABLE="true")   # always compile: captured statistics must be fresh
    if compiler == "llvm":
        env["RADV_DEBUG"] = "llvm"
    stand_in = _clrxdisasm_dir()
    if stand_in:   # ACO's GFX6/7 disassembly calls `clrxdisasm`: ours, run by this very python
        env["PATH"] = stand_in + os.pathsep + env.get("PATH", "")
        env["GCNSIM_PYTHON"] = sys.executable
        env["PYTHONPATH"] = os.pathsep.join(p for p in (str(REPO_ROOT), env.get("PYTHONPATH")) if p)
    return env


def _decoder_stamp() -> str:
    """The GFX6/7 decoder's identity (its code and tables), or 'none': it changes the ISA text of GFX6/7 ACO."""
    folder = _clrxdisasm_dir()
    if not folder:
        return "none"
    package = Path(folder).parent
    return ";".join(cache.file_digest(p) for p in sorted(package.glob("*.py")) + sorted(package.glob("*.json")))


def _clrxdisasm_dir() -> str | None:
    """Folder holding gcnsim's `clrxdisasm` stand-in (the GFX6/7 decoder), if it is installed in this tree."""
    folder = Path(__file__).with_name("gcn_decode") / "bin"
    return str(folder) if (folder / "clrxdisasm").is_file() else None


def run_worker(request: dict, family: str, compiler: str, tmp: str) -> dict:
    """Run radv_worker.py for one pipeline; any failure of the child is a ToolchainError naming RADV."""
    if not Path(ICD_JSON).is_file():
        raise ToolchainError("RADV", f"{ICD_JSON} missing; install the Debian package mesa-vulkan-drivers")
    runtime_dir = Path(tmp) / "xdg"
    runtime_dir.mkdir(mode=0o700, exist_ok=True)
    what = f"RADV ({'LLVM backend' if compiler == 'llvm' else 'ACO'}, family {family})"
    try:
        env = worker_env(family, compiler, str(runtime_dir))
        env["GCNSIM_MIMG_COORDS"] = request.get("mimg_coords", "")   # for the GFX6/7 decoder (clrx.py)
        proc = subprocess.run([sys.executable, str(WORKER)], input=json.dumps(request), capture_output=True,
                              text=True, timeout=WORKER_TIMEOUT_S, env=env)
    except subprocess.TimeoutExpired:
        raise ToolchainError(what, f"pipeline creation hung for more than {WORKER_TIMEOUT_S} s; killed") from None
    if proc.returncode != 0:
        raise ToolchainError(what, _worker_failure(proc))
    try:
        reply = json.loads(proc.stdout)
    except ValueError:
        raise ToolchainError(what, f"worker printed no JSON: {proc.stdout[-300:]!r}") from None
    if not reply.get("executables"):
        raise ToolchainError(what, "the pipeline has no executable to report")
    return reply


def _worker_failure(proc: subprocess.CompletedProcess) -> str:
    if proc.returncode < 0:
        try:
            name = signal.Signals(-proc.returncode).name
        except ValueError:
            name = f"signal {-proc.returncode}"
        how = f"the driver crashed ({name})"
    else:
        how = f"the worker failed (exit {proc.returncode})"
    detail = ""
    try:
        detail = json.loads(proc.stdout).get("error", "")
    except ValueError:
        pass
    noise = ("WARNING: radv is not a conformant", "clrxdisasm: not found")
    tail = [line for line in proc.stderr.splitlines() if line.strip() and not line.startswith(noise)]
    detail = detail or " | ".join(tail[-3:]) or "no message"
    return f"{how}: {detail}"


def _toolchain_stamp() -> str:
    """Identity of glslang + Mesa RADV for the cache key (versions and library stamps)."""
    parts = []
    for name in ("glslangValidator", "spirv-cross"):
        found = shutil.which(name)
        parts.append(cache.library_stamp(found) if found else f"{name}:missing")
    try:
        library = json.loads(Path(ICD_JSON).read_text())["ICD"]["library_path"]
        parts.append(cache.library_stamp(library))
    except (OSError, ValueError, KeyError):
        parts.append("radv:missing")
    return ";".join(parts)


# ---------------------------------------------------------------- ISA text

def _assembly(exe: dict, compiler: str, family: str, generation: str) -> tuple[str, str]:
    """(ISA text, where it came from). Empty ACO text on GFX6/7 means: take the LLVM backend's text instead."""
    text = exe["representations"].get("Assembly", "")
    backend = "RADV LLVM backend" if compiler == "llvm" else "RADV ACO"
    if text.strip() and NO_ASSEMBLY not in text and "clrxdisasm not found" not in text:
        decoded = compiler == "aco" and generation in ("gfx6", "gfx7")
        note = "; GFX6/7 code decoded by gcnsim's clrxdisasm stand-in" if decoded else ""
        return _clean_assembly(text), f"{backend} disassembly ({family}{note})"
    if compiler == "llvm":
        raise ToolchainError(f"RADV (LLVM backend, family {family})", "printed no disassembly")
    return "", (f"RADV LLVM backend disassembly ({family}): ACO prints no GFX6/7 disassembly here, so the ISA "
                f"text is RADV's LLVM backend's code for the same SPIR-V; the statistics are ACO's")


# ---------------------------------------------------------------- SGPR breakdown

_SRANGE = r"s\[(\d+):(\d+)\]"
_LOAD = re.compile(r"^\s*s_load_dwordx(4|8|16)\s+" + _SRANGE)
_MIMG = re.compile(r"^\s*image_\w+\s+[^;]*?" + _SRANGE + r"(?:\s*,\s*" + _SRANGE + ")?")
_BUFFER_USE = re.compile(r"^\s*(?:t?buffer_\w+|s_buffer_\w+)\s+[^,;]+,[^;]*?" + _SRANGE)   # skips operand 0


def sgpr_breakdown(reflection: dict, isa_text: str, sgprs: int) -> dict[str, float]:
    """SGPRs that descriptors take: declared (reflection x descriptor size) and loaded (the ISA's s_load_dwordx8 /
    x4 descriptor loads, classified by the instruction that uses the registers)."""
    declared = {"image_descriptors": 0, "sampler_descriptors": 0, "buffer_descriptors": 0}
    for b in reflected_bindings(reflection):
        kind, n = b["type"], b["count"]
        if kind in ("sampled_image", "storage_image", "combined_image_sampler"):
            declared["image_descriptors"] += IMAGE_DESCRIPTOR_SGPRS * n
        if kind in ("sampler", "combined_image_sampler"):
            declared["sampler_descriptors"] += SAMPLER_DESCRIPTOR_SGPRS * n
        if kind in ("uniform_buffer", "storage_buffer", "uniform_texel_buffer", "storage_texel_buffer"):
            declared["buffer_descriptors"] += BUFFER_DESCRIPTOR_SGPRS * n
    loaded = _loaded_descriptors(isa_text)
    out = {f"sgpr_breakdown.declared.{k}": float(v) for k, v in declared.items()}
    out.update({f"sgpr_breakdown.{k}": float(v) for k, v in loaded.items()})
    out["sgpr_breakdown.push_constant_dwords"] = float(push_constant_bytes(reflection) // 4)
    # Summed over the whole program: registers are reused, so this may exceed the kernel's SGPR count.
    out["sgpr_breakdown.descriptor_total"] = float(sum(loaded.values()) - loaded["other_loads"])
    out["sgpr_breakdown.sgprs"] = float(sgprs)
    return out


def _loaded_descriptors(isa_text: str) -> dict[str, int]:
    """Walk the ISA once, per SGPR: each register an s_load_dwordx4/x8/x16 writes counts once, for the kind of the
    first instruction reading it (or a copy of it: ACO moves descriptors with s_mov_b64) as a descriptor. An x8 load
    may fetch two adjacent 4-dword buffer descriptors; registers never read that way are `other_loads`."""
    origin: dict[int, tuple[int, int]] = {}     # SGPR -> (load number, dword in that load) it currently holds
    counted: set[tuple[int, int]] = set()
    loaded = 0
    counts = {"image_descriptors": 0, "sampler_descriptors": 0, "buffer_descriptors": 0, "other_loads": 0}
    for line in isa_text.splitlines():
        copy = _COPY.match(line)
        if copy:
            for d, r in zip(_sgprs(copy.group(1)), _sgprs(copy.group(2))):
                origin.pop(d, None)
                if r in origin:
                    origin[d] = origin[r]
            continue
        for (lo, hi), kind in _uses(line):
            for reg in range(lo, hi + 1):
                if reg in origin and origin[reg] not in counted:
                    counted.add(origin[reg])
                    counts[kind] += 1
        load = _LOAD.match(line)
        if load:
            for i, reg in enumerate(range(int(load.group(2)), int(load.group(3)) + 1)):
                origin[reg] = (loaded, i)
            loaded += 1
    total = sum(len(range(int(m.group(2)), int(m.group(3)) + 1)) for m in map(_LOAD.match, isa_text.splitlines()) if m)
    counts["other_loads"] = total - len(counted)
    return counts


_SREG = r"(s\d+|s\[\d+:\d+\])"
_COPY = re.compile(r"^\s*s_mov_b(?:32|64)\s+" + _SREG + r"\s*,\s*" + _SREG + r"\s*(?:;|$)")


def _sgprs(text: str) -> list[int]:
    if text.startswith("s["):
        lo, hi = text[2:-1].split(":")
        return list(range(int(lo), int(hi) + 1))
    return [int(text[1:])]


def _uses(line: str) -> list[tuple[tuple[int, int], str]]:
    mimg = _MIMG.match(line)
    if mimg:
        uses = [((int(mimg.group(1)), int(mimg.group(2))), "image_descriptors")]
        if mimg.group(3):
            uses.append(((int(mimg.group(3)), int(mimg.group(4))), "sampler_descriptors"))
        return uses
    buf = _BUFFER_USE.match(line)
    if buf:
        return [((int(buf.group(1)), int(buf.group(2))), "buffer_descriptors")]
    return []
