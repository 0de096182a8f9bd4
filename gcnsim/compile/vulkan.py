"""GLSL/HLSL compute front end: glslang -> SPIR-V (spirv-val) -> Mesa RADV on a null device -> CompiledKernel.

    compile_vulkan("shaders/starter/copy.comp", "ps4")                    # ACO (RADV's default compiler)
    compile_vulkan("shaders/starter/sampler_lesson.hlsl", "hd7970", entry="SharedSampler", compiler="llvm")
    compile_vulkan("post.fx", "ps4", shifts=BindingShifts.parse([("u", 1000, 1)]))   # the techniques' entries

The Vulkan work runs in a child process (gcnsim/compile/radv.py) so a driver crash or hang is a ToolchainError
naming RADV and the chip family, never a dead caller. Figures are RADV's own pipeline statistics, copied verbatim.
On GFX6/7 ACO cannot print its code here (it shells out to CLRX's `clrxdisasm`, which Debian does not ship), so the
ISA text then comes from gcnsim's own GFX6/7 decoder standing in for clrxdisasm, else (with a warning) from
RADV's LLVM backend for the same SPIR-V; `CompiledKernel.isa_source` says which. See docs/vulkan.md.
HLSL specifics (entry points, stages, .fx blocks, unsupported constructs) are in hlsl.py, register shifts in
bindings.py, reflection in reflection.py, RADV's compute ABI (for the emulator) in radv_abi.py.
"""
from __future__ import annotations

import functools
import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Iterable

from gcnsim.compile import cache, hlsl, radv, radv_abi, reflection, resolve_target
from gcnsim.compile.bindings import BindingShifts
from gcnsim.compile.gcn_decode.listing import clean_assembly as _clean_assembly
from gcnsim.compile.kernel import CompiledKernel
from gcnsim.compile.options import define_flags, parse_defines
from gcnsim.compile.sgpr_breakdown import sgpr_breakdown
from gcnsim.errors import BadInput, ToolchainError

TOOL_PACKAGES = {"glslangValidator": "glslang-tools", "spirv-val": "spirv-tools", "spirv-cross": "spirv-cross"}
LANGUAGE_OF_SUFFIX = {".comp": "glsl", ".glsl": "glsl", ".hlsl": "hlsl", ".fx": "hlsl"}
SKIPPED_STATISTICS = {"Driver pipeline hash", "Hash"}   # identities, not figures
NO_ASSEMBLY = "not supported"   # RADV's "Shader disassembly is not supported in the current configuration."


@dataclass(frozen=True)
class ShaderJob:
    """One entry point of one source, and every option that changes its code (the cache key's fields)."""
    source: Path
    language: str                    # "glsl" | "hlsl"
    entry: str
    defines: tuple = ()
    include_dirs: tuple[str, ...] = ()
    compiler: str = "aco"
    strict: bool = False
    shifts: BindingShifts = BindingShifts()
    effect: hlsl.EffectFile | None = field(default=None, compare=False)   # the source made plain HLSL


def compile_vulkan(path: str | Path, target: Any, *, entry: str | None = None, defines=None,
                   include_dirs: Iterable[str] = (), compiler: str = "aco", language: str | None = None,
                   strict: bool = False, shifts: BindingShifts | None = None) -> list[CompiledKernel]:
    """Compile a GLSL (.comp/.glsl) or HLSL (.hlsl/.fx) compute shader for `target` with RADV's `compiler`
    ("aco" or "llvm"). `language` overrides the suffix. One CompiledKernel per entry point: GLSL has one; HLSL
    `entry`, or else the compute shaders an .fx file's techniques name, or else every [numthreads] function.
    spirv-val's complaints become `warnings` unless `strict`. Cached by content."""
    source = Path(path)
    if not source.is_file():
        raise BadInput(f"{path}: no such source file")
    if compiler not in ("aco", "llvm"):
        raise BadInput(f"--compiler {compiler!r}: choose aco or llvm")
    language = language or LANGUAGE_OF_SUFFIX.get(source.suffix.lower())
    if language not in ("glsl", "hlsl"):
        raise BadInput(f"{source}: --lang {language!r} is not a Vulkan shading language here (glsl or hlsl)")
    resolved = resolve_target(target)
    family = _radv_family(resolved)
    effect = hlsl.EffectFile.strip(source.read_text(errors="replace"), str(source)) if language == "hlsl" else None
    base = ShaderJob(source=source, language=language, entry="main", defines=parse_defines(defines),
                     include_dirs=tuple(str(d) for d in include_dirs), compiler=compiler, strict=strict,
                     shifts=shifts or BindingShifts(), effect=effect)
    name = getattr(resolved, "name", str(resolved))
    return [_as_given(kernel, str(path), name) for entry_point in _entry_points(base, entry)
            for kernel in _cached_compile(replace(base, entry=entry_point), resolved, family)]


def _as_given(kernel: CompiledKernel, path: str, target: str) -> CompiledKernel:
    """A cache hit may come from the same file reached by another path, or from another target with the same
    RADV family (the key holds the family, not the target): name both as this caller did."""
    if kernel.source_path == path and kernel.target == target:
        return kernel
    return replace(kernel, source_path=path, target=target,
                   warnings=tuple(w.replace(kernel.source_path, path) for w in kernel.warnings))


def _cached_compile(job: ShaderJob, target: Any, family: str) -> list[CompiledKernel]:
    flags = (job.language, job.entry, f"strict={job.strict}", *job.shifts.glslang_flags(_spaces(job)))
    key = cache.make_key(source_path=job.source, include_dirs=job.include_dirs, defines=job.defines, flags=flags,
                         mcpu=family, compiler=f"radv-{job.compiler}", compiler_version=radv.toolchain_stamp(),
                         extra=(str(getattr(target, "generation", "")), *_code_stamps()))
    return cache.cached(key, lambda: [_compile(job, target, family)])


@functools.lru_cache(maxsize=None)
def _code_stamps() -> tuple[str, ...]:
    """This front end's own code: a change to it may change what a compile returns."""
    here = Path(__file__).parent
    files = ("vulkan.py", "hlsl.py", "bindings.py", "reflection.py", "sgpr_breakdown.py", "radv.py", "radv_worker.py",
             "vk_common.py", "radv_abi.py")
    return tuple(cache.file_digest(here / name) for name in files) + (radv.decoder_stamp(),)


def _compile(job: ShaderJob, target: Any, family: str) -> CompiledKernel:
    with tempfile.TemporaryDirectory(prefix="gcnsim-vk-") as tmp:
        spv = Path(tmp) / "shader.spv"
        commands = [_glslang(job, spv, tmp)]
        warnings = list(job.effect.warnings if job.effect else ())
        commands.append(_validate(job, spv, warnings))
        reflected = reflection.reflect(spv, job.source)
        commands.append(("spirv-cross", "--reflect", str(spv)))
        bindings = reflection.reflected_bindings(reflected)
        _check_bindings(job, bindings)
        request = {"spirv_path": str(spv), "entry": "main" if job.language == "glsl" else job.entry,
                   "bindings": bindings, "push_constant_bytes": reflection.push_constant_bytes(reflected),
                   "mimg_coords": reflection.mimg_coords(reflected)}
        exe, isa_text, isa_source, code = _radv(job, request, family, target, tmp, commands, warnings)
        group = reflection.workgroup_size(spv)
        abi = radv_abi.abi_record(code[0]["representations"], bindings, code[1], reflected, spv.read_bytes())
    stats = {k: float(v) for k, v in exe["statistics"].items() if k not in SKIPPED_STATISTICS}
    stats.update(sgpr_breakdown(reflected, isa_text, int(stats.get("SGPRs", 0))))
    wave = int(exe.get("subgroup_size") or 64)
    return CompiledKernel(
        name=job.source.stem if job.language == "glsl" else job.entry, source_path=str(job.source),
        language=job.language, compiler=job.compiler, target=getattr(target, "name", str(target)), mcpu=family,
        isa_text=isa_text, vgprs=int(stats.get("VGPRs", 0)), sgprs=int(stats.get("SGPRs", 0)),
        lds_bytes=int(stats.get("LDS size", 0)), scratch_bytes=int(stats.get("Scratch size", 0)) // wave,
        code_bytes=int(stats.get("Code size", 0)), vgpr_spills=int(stats.get("Spilled VGPRs", 0)),
        sgpr_spills=int(stats.get("Spilled SGPRs", 0)),
        compiler_waves_per_simd=int(stats["Subgroups per SIMD"]) if "Subgroups per SIMD" in stats else None,
        reqd_work_group_size=group, statistics=stats, radv_abi=abi,
        command=tuple(" ".join(c).replace(tmp, "$TMP") for c in commands), isa_source=isa_source,
        warnings=tuple(w.replace(tmp, "$TMP") for w in warnings), resources=_resources(job, bindings))


def _radv(job: ShaderJob, request: dict, family: str, target: Any, tmp: str, commands: list, warnings: list):
    """RADV's executable, its ISA text and where that came from; ACO's GFX6/7 code that the decoder cannot spell
    is taken from RADV's LLVM backend, with a warning saying why. Also (executable, backend) of the code the ISA
    text shows: its ABI is the one the emulator sets up."""
    exe = _worker(job, request, family, job.compiler, tmp, warnings)
    code = (exe, job.compiler)
    commands.append(tuple(radv.worker_env_line(family, job.compiler)) + (sys.executable, str(radv.WORKER)))
    isa_text, isa_source = _assembly(exe, job.compiler, family, str(getattr(target, "generation", "")))
    if not isa_text:   # ACO printed nothing on GFX6/7: the same SPIR-V through RADV's LLVM backend
        reason = [line.split(":", 1)[1].strip() for line in exe.get("stderr", "").splitlines()
                  if line.startswith("clrxdisasm (gcnsim):")]
        why = "; ".join(reason) or ("it is not installed" if radv.clrxdisasm_dir() is None else "no reason printed")
        warnings.append(f"{job.source}: {job.entry}: gcnsim's GFX6/7 decoder could not spell ACO's code ({why}): "
                        f"the ISA text is RADV's LLVM backend's code for the same SPIR-V, the statistics are ACO's")
        llvm_exe = _worker(job, request, family, "llvm", tmp, warnings)
        isa_text = _clean_assembly(llvm_exe["representations"].get("Assembly", ""))
        commands.append(tuple(radv.worker_env_line(family, "llvm")) + (sys.executable, str(radv.WORKER)))
        code = (llvm_exe, "llvm")
    return exe, isa_text, isa_source, code


def _worker(job: ShaderJob, request: dict, family: str, compiler: str, tmp: str, warnings: list) -> dict:
    try:
        return radv.run_worker(request, family, compiler, tmp)["executables"][0]
    except ToolchainError as err:
        invalid = [w for w in warnings if "spirv-val" in w]
        if invalid:   # RADV fell over SPIR-V that spirv-val had refused: say so next to the crash
            raise ToolchainError(err.component, f"{str(err).split(': ', 1)[-1]} (after {invalid[0]})") from None
        raise


# ---------------------------------------------------------------- target and entry point

def _radv_family(target: Any) -> str:
    family = getattr(target, "radv_family", None)
    if not family:
        raise BadInput(f"target {getattr(target, 'name', target)}: no RADV family (it is not a GCN part); "
                       f"GLSL/HLSL compute needs a GCN target such as ps4, hd7970 or r9-nano")
    return str(family)


def _entry_points(job: ShaderJob, entry: str | None) -> list[str]:
    """GLSL: main. HLSL: `entry` if it is a compute shader; else the compute shaders the .fx techniques name,
    else every function marked [numthreads(...)], else main."""
    if job.language == "glsl":
        if entry not in (None, "main", job.source.stem):
            raise BadInput(f"{job.source}: a GLSL compute shader has one entry point, main(); --kernel {entry!r} "
                           f"does not apply (it selects the entry point of an HLSL file)")
        return ["main"]
    found = hlsl.entry_points(job.effect.text)
    if entry is None:
        return job.effect.compute_entries or found or ["main"]
    if entry in found:
        return [entry]
    stage = job.effect.stages.get(entry) or hlsl.function_stage(job.effect.text, entry)
    listed = f"compute entry points in this file: {', '.join(found) or '(none)'}"
    if stage is None:
        if not found:
            return [entry]   # no [numthreads] seen (macros, includes): let glslang look for it
        raise BadInput(f"{job.source}: no entry point named {entry!r}; {listed}")
    if stage == "compute":
        return [entry]
    what = "has no [numthreads(...)] attribute" if stage == "unknown" else f"is a {stage} shader"
    raise BadInput(f"{job.source}: entry point {entry!r} {what}, not a compute shader; gcnsim compiles compute "
                   f"shaders only ({listed})")


def _spaces(job: ShaderJob) -> tuple[int, ...]:
    text = job.effect.text if job.effect else ""
    return tuple(sorted({0, *(int(n) for n in re.findall(r"\bspace\s*(\d+)", text))}))


# ---------------------------------------------------------------- glslang, spirv-val

def _tool(name: str) -> str:
    found = shutil.which(name)
    if not found:
        raise ToolchainError(name, f"not found on PATH; install the Debian package {TOOL_PACKAGES[name]} "
                                   f"(apt-get install {TOOL_PACKAGES[name]}, or run `make setup`)")
    return found


def glslang_flags(job: ShaderJob) -> list[str]:
    flags = ["-V", "--target-env", "vulkan1.1"]
    if job.language == "hlsl":
        return flags + ["-D", "-e", job.entry, "-S", "comp", *job.shifts.glslang_flags(_spaces(job))]
    return flags + ([] if job.source.suffix.lower() == ".comp" else ["-S", "comp"])


def _glslang(job: ShaderJob, spv: Path, tmp: str) -> tuple[str, ...]:
    """glslang on the source (an .fx file: on its plain-HLSL text, written next to nothing but with the
    source's folder first on the include path, line numbers kept)."""
    given, dirs = job.source, list(job.include_dirs)
    if job.effect is not None and job.effect.text != job.source.read_text(errors="replace"):
        given = Path(tmp) / (job.source.stem + ".hlsl")
        given.write_text(job.effect.text)
        dirs.insert(0, str(job.source.parent))
    argv = [_tool("glslangValidator"), *glslang_flags(job), *define_flags(job.defines), *[f"-I{d}" for d in dirs],
            "-o", str(spv), str(given)]
    proc = subprocess.run(argv, capture_output=True, text=True)
    if proc.returncode != 0:
        output = (proc.stdout + proc.stderr).replace(str(given), str(job.source))
        raise BadInput(_glslang_message(job, output))
    return tuple(["glslangValidator", *argv[1:]])


def _glslang_message(job: ShaderJob, output: str) -> str:
    errors = [line.strip() for line in output.splitlines() if line.startswith("ERROR:") and "compilation errors" not in line]
    detail = "\n".join(errors) if errors else output.strip()
    construct = hlsl.unsupported_construct(output) if job.language == "hlsl" else None
    lead = f"{job.source}: {construct}" if construct else f"{job.source}: glslang rejected the shader"
    return f"{lead}:\n{detail}"


def _validate(job: ShaderJob, spv: Path, warnings: list[str]) -> tuple[str, ...]:
    """spirv-val; what it objects to is a warning (RADV often compiles it all the same) unless --strict."""
    argv = ["spirv-val", "--target-env", "vulkan1.1", str(spv)]
    proc = subprocess.run([_tool("spirv-val"), *argv[1:]], capture_output=True, text=True)
    if proc.returncode != 0:
        lines = [line.strip() for line in (proc.stdout + proc.stderr).splitlines() if line.strip()]
        complaint = next((line for line in lines if line.startswith("error")), lines[0] if lines else "no message")
        if job.strict:
            raise BadInput(f"{job.source}: {job.entry}: spirv-val refuses the SPIR-V glslang made of it (--strict):"
                           f"\n" + "\n".join(lines[:6]))
        warnings.append(f"{job.source}: {job.entry}: spirv-val: {complaint} (RADV compiled it anyway; --strict "
                        f"refuses it)")
    return tuple(argv)


def _check_bindings(job: ShaderJob, bindings: list[dict]) -> None:
    clashes = reflection.binding_collisions(bindings)
    if not clashes:
        return
    first, second = clashes[0]
    registers = ""
    if job.language == "hlsl":
        names = [job.shifts.register_of(b) for b in (first, second)]
        registers = (f" (registers {names[0] or '?'} and {names[1] or '?'} with the shifts {job.shifts.as_text()}; "
                     f"change them with --shift-t/-s/-u/-b N [SPACE])")
    raise BadInput(f"{job.source}: '{first['name']}' and '{second['name']}' share descriptor set {first['set']} "
                   f"binding {first['binding']}{registers}; give them distinct bindings")


def _resources(job: ShaderJob, bindings: list[dict]) -> tuple[dict, ...]:
    out = []
    for b in bindings:
        entry = {"name": b["name"], "type": b["type"], "set": b["set"], "binding": b["binding"], "count": b["count"]}
        if job.language == "hlsl":
            entry["register"] = job.shifts.register_of(b)
        out.append(entry)
    return tuple(out)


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
