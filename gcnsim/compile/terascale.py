"""OpenCL C -> TeraScale VLIW clause code: clang-16 (`-target r600--`, libclc linked) emits LLVM IR once, then each
kernel alone goes through `llvm-extract-16 --func=K --recursive` and `llc-16 -march=r600 -mcpu=<mcpu>`, so a kernel
LLVM cannot build (an unresolved libclc builtin, a `Cannot select` crash) does not take its file's other kernels
with it: it is a `FailedKernel` with its reason, and `PartialCompile` carries both (docs/older-targets.md).

This is not GCN: the output is control-flow (CF) instructions pointing at ALU clauses (bundles of up to 5 slots
x/y/z/w/t) and fetch (TEX/VTX) clauses; gcnsim.isa does not parse it. What r600 reports per kernel is its
`.AMDGPU.config` pairs (docs/compile.md):
  0x288D4 SQ_PGM_RESOURCES_LS: NUM_GPRS bits [7:0] (128-bit GPRs per thread), STACK_SIZE bits [15:8]
  0x288E8 SQ_LDS_ALLOC: LDS in dwords;  0x2880C DB_SHADER_CONTROL (0 for compute)
NUM_GPRS is `statistics["gprs_128bit"]`; the GCN fields `vgprs`/`sgprs` stay 0 in the record and are never shown
for VLIW code (`vliw_fields`). Clause counts and slots per bundle come from the listing (vliw_listing.py), the code
size from the symbol sizes of the object llc assembles (llvm-nm-16).
"""
from __future__ import annotations

import re
import shlex
from dataclasses import dataclass
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Any

from gcnsim.compile import cache, r600_images
from gcnsim.compile.kernel import CompiledKernel
from gcnsim.compile.opencl import (FRONTEND_VERSION, MESA_KERNARG_OFFSET_BYTES, clang_version, find_clang,
                                   link_flags, parse_amdgpu_config_asm, parse_hsa_metadata, run_clang,
                                   source_flags)
from gcnsim.compile.vliw_listing import listing_statistics
from gcnsim.errors import BadInput, ToolchainError

LIBCLC_DIR = Path("/usr/lib/clc")
LLVM_NM = "llvm-nm-16"
LLVM_EXTRACT = "llvm-extract-16"
LLC = "llc-16"
OPT = "opt-16"
PER_KERNEL_VERSION = "r600-per-kernel-2"   # in the cache key: the per-kernel pipeline's output format
FAILED_SOURCE = "gcnsim: this r600 kernel did not compile"   # marks a failure stored in the compile cache
# CompiledKernel fields that are GCN figures: absent from every VLIW view (TeraScale has no SGPRs, no VGPRs as GCN
# counts them, and llc reports no spills or occupancy for r600)
GCN_ONLY_FIELDS = ("vgprs", "sgprs", "vgpr_spills", "sgpr_spills", "scratch_bytes", "compiler_waves_per_simd",
                   "radv_abi")
VLIW_STATISTICS = ("gprs_128bit", "stack_size", "alu_clauses", "fetch_clauses", "bundles", "alu_slots_filled",
                   "slots_per_bundle")
SQ_PGM_RESOURCES_LS = 0x288D4
SQ_LDS_ALLOC = 0x288E8
ISA_SOURCE = "clang-16 -target r600-- -S: TeraScale VLIW clause code (not GCN)"
_EXTERNAL_GLOBAL = re.compile(r"^@([\w.$]+) = external (?:[a-z_]+ )*(?:addrspace\(\d+\) )?(?:global|constant) ", re.M)
_FUNCTION_PREFIX = re.compile(r"^in function \S+ .*?\): ")   # LLVM's "in function K void (ptr, ...): "
_NODE_ADDRESS = re.compile(r"0x[0-9a-f]{6,}: ")                   # SelectionDAG node addresses differ per run
_ERROR_LINE = re.compile(r"(?:^|\n)(?:error: [^:\n]*:\d+:\d+: |LLVM ERROR: )(.+)")


@dataclass(frozen=True)
class FailedKernel:
    """A kernel of the file that LLVM's r600 back end could not build, and why (the other kernels still compile)."""
    name: str
    reason: str          # LLVM's own message, with what it means
    exit_code: int = 2   # bad input for this target (an unsupported construct), a selection crash included


class PartialCompile(BadInput):
    """Some kernels of a file compiled for a TeraScale target and some did not: `kernels` and `failures`."""

    def __init__(self, source: str, target: str, kernels: list, failures: list):
        names = "; ".join(f"{f.name}: {f.reason}" for f in failures)
        ok = ", ".join(k.name for k in kernels) or "none"
        super().__init__(f"{source}: {len(failures)} of {len(failures) + len(kernels)} kernels do not compile for "
                         f"{target}: {names}. These compile: {ok} (pick one with --kernel, or give several sources "
                         f"or --csv for one row per kernel)")
        self.source, self.target, self.kernels, self.failures = source, target, kernels, failures

    def __reduce__(self):
        return (PartialCompile, (self.source, self.target, self.kernels, self.failures))


def libclc_for(mcpu: str) -> Path:
    return LIBCLC_DIR / f"{mcpu}-r600--.bc"


def is_r600_mcpu(mcpu: str | None) -> bool:
    """An r600-back-end GPU name (anything with a `<name>-r600--.bc`, plus the R600/R700 names it also knows)."""
    return bool(mcpu) and (libclc_for(mcpu).exists() or mcpu in ("r600", "rv610", "rv620", "rv630", "rv635",
                                                                 "rs780", "rs880", "rv670", "rv710", "rv730",
                                                                 "rv740", "rv770"))


def compile_terascale(source: Path, target: Any, *, defines=(), include_dirs=(), denormals: str = "flush",
                      debug_info: bool = False, fast_math: bool = False) -> list[CompiledKernel]:
    """Every kernel in `source` for a TeraScale target; `PartialCompile` (exit 2) when some of them fail."""
    kernels, failures = compile_terascale_kernels(source, target, defines=defines, include_dirs=include_dirs,
                                                  debug_info=debug_info, fast_math=fast_math)
    if failures:
        raise PartialCompile(str(source), target.name, kernels, failures)
    return kernels


def compile_terascale_kernels(source: Path, target: Any, *, defines=(), include_dirs=(), debug_info: bool = False,
                              fast_math: bool = False) -> tuple[list[CompiledKernel], list[FailedKernel]]:
    """The kernels that compile and those that do not, each failure with its reason; both cached by content."""
    clang = find_clang()
    library = libclc_for(target.mcpu)
    if not library.exists():
        raise BadInput(f"target {target.name} (mcpu {target.mcpu}): no OpenCL C compiler applies here: libclc has "
                       f"no {library.name} for this GPU and LLVM's r600 back end cannot build OpenCL kernels for it "
                       f"without one; use an Evergreen/Northern Islands target such as hd5870 (cypress) for VLIW "
                       f"code, or model {target.name} from its published figures")
    flags = ["-x", "cl", "-cl-std=CL1.2", "-target", "r600--", f"-mcpu={target.mcpu}", "-O3",
             "-Xclang", "-finclude-default-header"] + (["-g"] if debug_info else []) + \
        (["-cl-fast-relaxed-math"] if fast_math else []) + link_flags([library, r600_images.library_bitcode()])
    extra = source_flags(defines, include_dirs)
    key = cache.make_key(source_path=source, include_dirs=include_dirs, defines=defines, flags=flags + extra,
                         mcpu=target.mcpu, compiler="clang-r600", compiler_version=clang_version(),
                         extra=[FRONTEND_VERSION, PER_KERNEL_VERSION, cache.library_stamp(library), target.name,
                                r600_images.render_library(), _pipeline_stamp()])
    failed_key = cache.make_key(source_path=source, mcpu=target.mcpu, compiler="clang-r600",
                                compiler_version=clang_version(), extra=[key, "failures"])
    found, failed = cache.get(key), cache.get(failed_key)
    if found is not None and failed is not None:
        cache.stats["hits"] += 1
        return found, [FailedKernel(k.name, k.isa_text) for k in failed]
    cache.stats["misses"] += 1
    kernels, failures = _build(clang, source, target, flags, extra)
    cache.put(key, kernels)
    cache.put(failed_key, [_failure_record(f, source, target) for f in failures])
    return kernels, failures


def _pipeline_stamp() -> str:
    """The per-kernel pipeline's own code (this file and the image step) in the cache key: a change recompiles."""
    import hashlib
    text = Path(__file__).read_text() + Path(r600_images.__file__).read_text()
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _failure_record(failure: FailedKernel, source: Path, target: Any) -> CompiledKernel:
    """A failure as the cache stores it (read back only by compile_terascale_kernels)."""
    return CompiledKernel(name=failure.name, source_path=str(source), language="opencl", compiler="llvm",
                          target=target.name, mcpu=target.mcpu, isa_text=failure.reason, vgprs=0, sgprs=0,
                          lds_bytes=0, scratch_bytes=0, code_bytes=0, isa_source=FAILED_SOURCE)


def _build(clang: str, source: Path, target: Any, flags: list[str], extra: list[str]):
    with tempfile.TemporaryDirectory(prefix="gcnsim-r600-") as tmp:
        module = Path(tmp) / f"{source.stem}.bc"
        ir_cmd = [clang, *flags, *extra, "-emit-llvm", "-c", "-o", str(module), str(source)]
        run_clang(ir_cmd, source, target)
        meta_cmd = [clang, "-x", "cl", "-cl-std=CL1.2", "-target", "amdgcn-amd-amdhsa", "-nogpulib",
                    "-mcpu=bonaire", "-O0", "-Xclang", "-finclude-default-header", "-cl-kernel-arg-info", *extra,
                    "-S", "-o", "-", str(source)]
        meta = parse_hsa_metadata(run_clang(meta_cmd, source, target), MESA_KERNARG_OFFSET_BYTES)
        kernels, failures = [], []
        for name in meta:
            try:
                asm_text, code_bytes, commands, extras = _one_kernel(module, name, Path(tmp), target)
            except _KernelError as err:
                failures.append(FailedKernel(name, err.reason))
                continue
            asm = parse_amdgpu_config_asm(asm_text, [name]).get(name)
            if asm is None:
                failures.append(FailedKernel(name, "llc-16 printed no code for it"))
                continue
            all_commands = tuple(shlex.join(c) for c in (ir_cmd, *commands, meta_cmd))
            kernels.append(_record(asm, meta[name], code_bytes, source, target, all_commands, **extras))
    return kernels, failures


class _KernelError(Exception):
    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


def _one_kernel(module: Path, name: str, tmp: Path, target: Any):
    """llvm-extract (as text), the image metadata step (r600_images), then llc (listing and object) for one kernel:
    its .s text, code bytes, the commands and the kernel's image/sampler bindings."""
    extracted, asm_path, obj_path = tmp / f"{name}.ll", tmp / f"{name}.s", tmp / f"{name}.o"
    extract = [_tool(LLVM_EXTRACT), f"--func={name}", "--recursive", "-S", str(module), "-o", str(extracted)]
    llc = [_tool(LLC), "-march=r600", f"-mcpu={target.mcpu}", "-O3", str(extracted)]
    asm_cmd, obj_cmd = [*llc, "-o", str(asm_path)], [*llc, "-filetype=obj", "-o", str(obj_path)]
    _run_tool("llvm-extract-16", extract, name, target)
    # llvm-extract leaves the constant tables libclc's functions read (log2's LOG_INV_TBL ...) as declarations:
    # extract them too, so the object carries them after the code, where LLVM puts r600 constants
    for _ in range(4):
        missing = _EXTERNAL_GLOBAL.findall(extracted.read_text())
        if not missing:
            break
        extract[3:3] = [f"--glob={g}" for g in missing if f"--glob={g}" not in extract]
        _run_tool("llvm-extract-16", extract, name, target)
    text, bindings = r600_images.with_image_metadata(extracted.read_text(), name)
    samplers = sum(1 for b in bindings if b["kind"] == "sampler")
    if samplers > r600_images.MAX_SAMPLERS:
        raise _KernelError(f"kernel {name} uses {samplers} samplers; an Evergreen shader stage has "
                           f"{r600_images.MAX_SAMPLERS} sampler slots")
    extracted.write_text(text)
    commands = [extract, asm_cmd, obj_cmd]
    applied = _llc_with_remedies(asm_cmd, extracted, name, target, commands)
    _run_tool("llc-16", obj_cmd, name, target)
    data = _constant_data(obj_path, tmp)
    return (asm_path.read_text(), _symbol_sizes(obj_path).get(name, 0), tuple(commands),
            {"bindings": bindings + data, "warnings": tuple(applied)})


# LLVM 16 r600 failures an IR rewrite of the extracted kernel avoids (docs/older-targets.md), tried in turn:
# an image or sampler that reaches a helper function LLVM did not inline (the image pass resolves only the kernel's
# own arguments): inline everything into the kernel; a float2 widened into a float4 (no insert_subvector pattern
# in the r600 selector): the scalarizer rewrites those shuffles into element inserts.
_REMEDIES = (
    ("unsupported call to function llvm.OpenCL", ("internalize,inline,globaldce",
                                                  ("-internalize-public-api-list={kernel}", "-inline-threshold=100000"))),
    ("insert_subvector", ("scalarizer", ())),
)


def _llc_with_remedies(asm_cmd: list[str], extracted: Path, name: str, target: Any, commands: list) -> list[str]:
    """llc on the kernel's IR; on a failure _REMEDIES knows, rewrite the IR with opt-16 and try again (each remedy
    once). The opt commands join `commands`; the returned warnings say which remedy was needed."""
    remedies, applied = dict(_REMEDIES), []
    while True:
        try:
            _run_tool("llc-16", asm_cmd, name, target)
            return applied
        except _KernelError as err:
            symptom = next((s for s in remedies if s in err.reason), None)
            if symptom is None:
                raise
            passes, options = remedies.pop(symptom)
            rewrite = [_tool(OPT), f"-passes={passes}", *[o.format(kernel=name) for o in options], "-S",
                       str(extracted), "-o", str(extracted)]
            _run_tool("opt-16", rewrite, name, target)
            commands.insert(len(commands) - 2, rewrite)
            applied.append(f"LLVM 16's r600 back end failed on this kernel ({symptom}); compiled after "
                           f"`opt-16 -passes={passes}` on its IR (docs/older-targets.md)")


def _run_tool(step: str, cmd: list[str], name: str, target: Any) -> None:
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    except subprocess.TimeoutExpired:
        raise _KernelError(f"{step} took more than 300 s on kernel {name}") from None
    if proc.returncode == 0:
        return
    messages = list(dict.fromkeys(_FUNCTION_PREFIX.sub("", _NODE_ADDRESS.sub("", m)).strip()
                                  for m in _ERROR_LINE.findall(proc.stderr)))
    what = "; ".join(messages[:2]) or (proc.stderr.strip().splitlines() or ["(no message)"])[0]
    if proc.returncode < 0 or "LLVM ERROR" in proc.stderr or "Stack dump" in proc.stderr:
        raise _KernelError(f"LLVM's r600 back end ({step}, -mcpu={target.mcpu}) crashed on kernel {name} "
                           f"(exit {proc.returncode}): {what}")
    unresolved = re.search(r"unsupported call to function (\S+)", what)
    if unresolved:
        raise _KernelError(f"kernel {name} calls {unresolved.group(1)}, which libclc's {target.mcpu} library does "
                           f"not provide (no image builtins and no double on r600); {step}: {what}")
    raise _KernelError(f"{step} rejected kernel {name} for -mcpu={target.mcpu}: {what}")


def _tool(name: str) -> str:
    path = shutil.which(name)
    if path is None:
        raise ToolchainError(name, "not found; install it with: apt-get install llvm-16")
    return path


def is_vliw(kernel: CompiledKernel) -> bool:
    return kernel.isa_source == ISA_SOURCE


def vliw_fields(kernel: CompiledKernel) -> dict:
    """A VLIW kernel's record for views: the CompiledKernel fields without the GCN-only ones, plus its GPRs
    (`gprs_128bit`), stack entries, clause counts and slot use as fields of their own."""
    from dataclasses import fields
    out = {f.name: getattr(kernel, f.name) for f in fields(kernel) if f.name not in GCN_ONLY_FIELDS}
    for name in VLIW_STATISTICS:
        value = kernel.statistics.get(name, 0.0)
        out[name] = value if name == "slots_per_bundle" else int(value)
    return out


def _record(asm, meta: dict, code_bytes: int, source: Path, target: Any, commands, bindings=(),
            warnings=()) -> CompiledKernel:
    resources = asm.config_registers.get(SQ_PGM_RESOURCES_LS, 0)
    gprs, stack = resources & 0xFF, (resources >> 8) & 0xFF
    lds_bytes = asm.config_registers.get(SQ_LDS_ALLOC, 0) * 4
    # r600 pointers are 32-bit and its arguments sit in constant buffer 0: GCN offsets and sizes do not apply.
    args = tuple({k: v for k, v in a.items() if k not in ("offset_bytes", "size_bytes")} for a in meta["args"])
    stats = {"gprs_128bit": float(gprs), "stack_size": float(stack), **listing_statistics(asm.isa_text)}
    return CompiledKernel(
        name=asm.name, source_path=str(source), language="opencl", compiler="llvm", target=target.name,
        mcpu=target.mcpu, isa_text=asm.isa_text, vgprs=0, sgprs=0, lds_bytes=lds_bytes, scratch_bytes=0,
        code_bytes=code_bytes, compiler_waves_per_simd=None, reqd_work_group_size=meta.get("reqd_work_group_size"),
        config_registers=asm.config_registers, statistics=stats, command=commands, isa_source=ISA_SOURCE,
        kernel_args=args, resources=tuple(bindings), warnings=tuple(warnings))


def _constant_data(obj_path: Path, tmp: Path) -> tuple[dict, ...]:
    """The constant tables LLVM placed in .text after the kernel (VTX buffer 2 reads them; the literal `@NAME`
    is their address): name, byte offset in .text and contents, for the emulator to load."""
    nm = subprocess.run([_tool(LLVM_NM), "-S", "--defined-only", str(obj_path)], capture_output=True, text=True)
    symbols = [line.split() for line in nm.stdout.splitlines()]
    symbols = [(p[3], int(p[0], 16), int(p[1], 16)) for p in symbols if len(p) == 4 and p[2] in "VvDdRr"]
    if not symbols:
        return ()
    dump = tmp / f"{obj_path.stem}.text.bin"
    subprocess.run([_tool("llvm-objcopy-16"), f"--dump-section=.text={dump}", str(obj_path), str(tmp / "x.o")],
                   capture_output=True, check=False)
    text = dump.read_bytes() if dump.is_file() else b""
    return tuple({"kind": "constant_data", "symbol": sym, "offset_bytes": off, "hex": text[off:off + size].hex()}
                 for sym, off, size in sorted(symbols, key=lambda s: s[1]) if off + size <= len(text))


def _symbol_sizes(obj_path: Path) -> dict[str, int]:
    nm = shutil.which(LLVM_NM)
    if nm is None:
        raise ToolchainError(LLVM_NM, "not found; install it with: apt-get install llvm-16")
    proc = subprocess.run([nm, "-S", "--defined-only", str(obj_path)], capture_output=True, text=True)
    sizes: dict[str, int] = {}
    for line in proc.stdout.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[2] in ("T", "t"):
            sizes.setdefault(parts[3], int(parts[1], 16))
    return sizes
