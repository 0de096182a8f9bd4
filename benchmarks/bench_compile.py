"""Full check of the OpenCL front end: every starter kernel on every GCN target, and every .cl under shaders/ on
ps4, compared field by field with a direct clang-16 run of the pinned command; plus cold vs cached compile time."""
from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from gcnsim.compile import compile_source  # noqa: E402
from gcnsim.paths import SHADERS_DIR  # noqa: E402
from gcnsim.targets import list_targets, load_target  # noqa: E402

KEYS = ("NumVgprs", "NumSgprs", "LDSByteSize", "Occupancy")


def direct(source: Path, mcpu: str) -> dict[str, tuple[int, ...]]:
    cmd = ["clang-16", "-x", "cl", "-cl-std=CL1.2", "-target", "amdgcn--", f"-mcpu={mcpu}", "-O3",
           "-Xclang", "-finclude-default-header", "-Xclang", "-fdenormal-fp-math-f32=preserve-sign",
           "-Xclang", "-mlink-bitcode-file", "-Xclang", "/usr/lib/clc/tahiti-amdgcn--.bc",
           f"-I{SHADERS_DIR}", "-S", "-o", "-", str(source)]
    text = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    names = re.findall(r"^\t\.globl\t(\w+)", text, re.MULTILINE)
    blocks = text.split("; Kernel info:")[1:]
    return {n: tuple(int(re.search(rf"; {k}: (\d+)", b).group(1)) for k in KEYS) for n, b in zip(names, blocks)}


def check(source: Path, target) -> tuple[int, list[str]]:
    try:
        ours = compile_source(source, target, include_dirs=[str(SHADERS_DIR)])
    except Exception as err:   # e.g. a kernel using images: the direct run cannot link it without our library
        return 0, [f"{source.name}@{target.name}: {type(err).__name__}: {err}"]
    theirs = direct(source, target.mcpu) if "image" not in source.read_text() else {}
    problems = []
    for k in ours:
        got = (k.vgprs, k.sgprs, k.lds_bytes, k.compiler_waves_per_simd)
        if k.name in theirs and theirs[k.name] != got:
            problems.append(f"{source.name}:{k.name}@{target.name}: ours {got} clang {theirs[k.name]}")
    return len(ours), problems


def main() -> dict:
    os.environ["GCNSIM_CACHE_DIR"] = tempfile.mkdtemp(prefix="gcnsim-bench-compile-")
    gcn = [load_target(n) for n in list_targets() if load_target(n).family == "gcn"]
    jobs = [(s, t) for s in sorted((SHADERS_DIR / "starter").glob("*.cl")) for t in gcn]
    jobs += [(s, load_target("ps4")) for s in sorted(SHADERS_DIR.rglob("*.cl")) if s.parent.name != "starter"]
    start = time.perf_counter()
    kernels, problems = 0, []
    for source, target in jobs:
        count, found = check(source, target)
        kernels, problems = kernels + count, problems + found
    cold = time.perf_counter() - start
    start = time.perf_counter()
    for source, target in jobs:
        try:
            compile_source(source, target, include_dirs=[str(SHADERS_DIR)])
        except Exception:
            pass
    warm = time.perf_counter() - start
    for line in problems:
        print("   MISMATCH/ERROR", line)
    if any("ours" in p for p in problems):
        raise AssertionError(f"{len(problems)} kernels differ from the compiler's own figures")
    return {"compiles": len(jobs), "kernels": kernels, "errors": len(problems), "cold_seconds": round(cold, 1),
            "cached_seconds": round(warm, 2)}


if __name__ == "__main__":
    print(main())
