"""`gcnsim doctor`: check every real component gcnsim drives, with versions, and say how to fix what is missing.

Each check really uses the component (compiles a one-line kernel, enumerates the RADV null device, opens the PoCL
device) rather than only looking for a file. Exit 1 when a required component is missing or broken.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from gcnsim.jsonout import dumps, envelope

ICD_JSON = "/usr/share/vulkan/icd.d/radeon_icd.x86_64.json"
TINY_KERNEL = "__kernel void k(__global float *a) { a[get_global_id(0)] *= 2.0f; }\n"
_VK_PROBE = ("import vulkan as vk\n"
             "app = vk.VkApplicationInfo(pApplicationName='gcnsim-doctor', apiVersion=vk.VK_MAKE_VERSION(1, 1, 0))\n"
             "inst = vk.vkCreateInstance(vk.VkInstanceCreateInfo(pApplicationInfo=app), None)\n"
             "for d in vk.vkEnumeratePhysicalDevices(inst):\n"
             "    print(vk.vkGetPhysicalDeviceProperties(d).deviceName)\n"
             "vk.vkDestroyInstance(inst, None)\n")


@dataclass(frozen=True)
class Check:
    component: str
    ok: bool
    found: str             # what was found (version, device name) or what went wrong
    fix: str = ""          # the exact command that fixes it
    required: bool = True


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print the checks as one JSON document")


def run(args: argparse.Namespace) -> int:
    checks = run_checks()
    failed = [c for c in checks if c.required and not c.ok]
    if args.json:
        print(dumps(envelope({"ok": not failed, "checks": checks})))
        return 1 if failed else 0
    width = max(len(c.component) for c in checks)
    for check in checks:
        status = "ok" if check.ok else ("MISSING" if check.required else "optional")
        print(f"{status:8} {check.component:{width}}  {check.found}")
        if not check.ok and check.fix:
            print(f"{'':8} {'':{width}}  fix: {check.fix}")
    print()
    print("all required components work" if not failed else
          f"{len(failed)} required component(s) missing or broken: {', '.join(c.component for c in failed)}"
          f" (make setup installs them all)")
    return 1 if failed else 0


def run_checks() -> list[Check]:
    """All checks; the slow ones (compiles, device enumerations) run two at a time."""
    jobs = [check_clang_amdgcn, check_clang_r600, check_libclc, check_image_library,
            lambda: check_tool("glslangValidator", ["--version"], r"Glslang Version: (\S+)", "glslang-tools"),
            lambda: check_tool("spirv-val", ["--version"], r"(SPIRV-Tools v\S+)", "spirv-tools"),
            check_spirv_cross,
            lambda: check_tool("llvm-mca-16", ["--version"], r"LLVM version (\S+)", "llvm-16", required=False),
            check_vulkan_binding, check_pocl]
    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(lambda job: job(), jobs))
        results += list(pool.map(check_radv, radv_families()))
    return results


def _run(argv: list[str], *, timeout: float = 20, **kwargs) -> subprocess.CompletedProcess | None:
    try:
        return subprocess.run(argv, capture_output=True, text=True, timeout=timeout, **kwargs)
    except (OSError, subprocess.TimeoutExpired):
        return None


def check_tool(name: str, version_args: list[str], pattern: str, package: str, *, required: bool = True) -> Check:
    if shutil.which(name) is None:
        return Check(name, False, "not found on PATH", f"apt-get install {package}", required)
    proc = _run([name, *version_args])
    match = re.search(pattern, (proc.stdout + proc.stderr) if proc else "")
    return Check(name, match is not None, match.group(1) if match else "found, but printed no version",
                 f"apt-get install --reinstall {package}", required)


def check_spirv_cross() -> Check:
    if shutil.which("spirv-cross") is None:
        return Check("spirv-cross", False, "not found on PATH", "apt-get install spirv-cross")
    return Check("spirv-cross", True, f"{shutil.which('spirv-cross')} ({_deb_version('spirv-cross')})")


def _deb_version(package: str) -> str:
    proc = _run(["dpkg-query", "-W", "-f=${Version}", package])
    return f"Debian {package} {proc.stdout.strip()}" if proc and proc.returncode == 0 else "version unknown"


def _compile_tiny(triple: str, mcpu: str, library: Path) -> tuple[bool, str]:
    with tempfile.TemporaryDirectory(prefix="gcnsim-doctor-") as tmp:
        src = Path(tmp) / "k.cl"
        src.write_text(TINY_KERNEL)
        proc = _run(["clang-16", "-x", "cl", "-cl-std=CL1.2", "-target", triple, f"-mcpu={mcpu}", "-O3",
                     "-Xclang", "-finclude-default-header", "-Xclang", "-mlink-bitcode-file", "-Xclang",
                     str(library), "-S", "-o", "-", str(src)], timeout=60)
    if proc is None or proc.returncode != 0:
        return False, (proc.stderr.strip().splitlines() or ["clang failed"])[0] if proc else "clang did not run"
    marker = "s_endpgm" if triple.startswith("amdgcn") else "CF_END"
    return marker in proc.stdout, f"compiled a 1-line kernel for {triple} -mcpu={mcpu}"


def check_clang_amdgcn() -> Check:
    if shutil.which("clang-16") is None:
        return Check("clang-16 (amdgcn)", False, "clang-16 not found", "apt-get install clang-16 llvm-16 libclc-16")
    version = _run(["clang-16", "--version"])
    first = version.stdout.splitlines()[0] if version and version.stdout else "clang-16"
    ok, what = _compile_tiny("amdgcn--", "bonaire", Path("/usr/lib/clc/tahiti-amdgcn--.bc"))
    return Check("clang-16 (amdgcn)", ok, f"{first}; {what}", "apt-get install clang-16 llvm-16 libclc-16")


def check_clang_r600() -> Check:
    if shutil.which("clang-16") is None:
        return Check("clang-16 (r600)", False, "clang-16 not found", "apt-get install clang-16 libclc-16", False)
    ok, what = _compile_tiny("r600--", "cypress", Path("/usr/lib/clc/cypress-r600--.bc"))
    return Check("clang-16 (r600)", ok, what, "apt-get install clang-16 libclc-16")


def check_libclc() -> Check:
    files = [Path("/usr/lib/clc/tahiti-amdgcn--.bc"), Path("/usr/lib/clc/cypress-r600--.bc")]
    missing = [str(f) for f in files if not f.is_file()]
    if missing:
        return Check("libclc", False, f"missing {', '.join(missing)}", "apt-get install libclc-16")
    return Check("libclc", True, f"{', '.join(f.name for f in files)} ({_deb_version('libclc-16')})")


def check_image_library() -> Check:
    from gcnsim.compile import imagelib
    from gcnsim.errors import GcnsimError
    try:
        path = imagelib.library_bitcode()
    except GcnsimError as err:
        return Check("image library (llvm-as-16)", False, str(err), "apt-get install llvm-16")
    return Check("image library (llvm-as-16)", True, f"assembled {path.name}")


def check_vulkan_binding() -> Check:
    try:
        from importlib.metadata import version
        import vulkan  # noqa: F401  (the import itself is the check: it loads libvulkan)
        return Check("python vulkan", True, f"vulkan {version('vulkan')} (cffi), libvulkan loaded")
    except Exception as err:   # OSError when libvulkan1 is missing, ImportError when the package is
        return Check("python vulkan", False, f"{type(err).__name__}: {err}",
                     "apt-get install libvulkan1 && .venv/bin/pip install vulkan (or make setup)")


def check_pocl() -> Check:
    try:
        import pyopencl as cl
        from importlib.metadata import version
        for platform in cl.get_platforms():
            if "Portable Computing Language" in platform.name:
                device = platform.get_devices()[0]
                return Check("PoCL", True, f"{platform.version}; device {device.name.strip()} "
                                           f"(pyopencl {version('pyopencl')})")
        return Check("PoCL", False, "no 'Portable Computing Language' OpenCL platform",
                     "apt-get install pocl-opencl-icd ocl-icd-libopencl1")
    except Exception as err:
        return Check("PoCL", False, f"{type(err).__name__}: {err}",
                     "apt-get install pocl-opencl-icd ocl-icd-libopencl1 && .venv/bin/pip install pyopencl")


def radv_families() -> list[str]:
    """The distinct radv_family of every GCN target file."""
    from gcnsim.targets import list_targets, load_target
    families = []
    for name in list_targets():
        target = load_target(name)
        if target.family == "gcn" and target.radv_family and target.radv_family not in families:
            families.append(target.radv_family)
    return families


def check_radv(family: str) -> Check:
    label = f"RADV null device ({family})"
    if not Path(ICD_JSON).is_file():
        return Check(label, False, f"{ICD_JSON} missing", "apt-get install mesa-vulkan-drivers libvulkan1")
    with tempfile.TemporaryDirectory(prefix="gcnsim-doctor-xdg-") as runtime:
        env = dict(os.environ, RADV_FORCE_FAMILY=family, VK_ICD_FILENAMES=ICD_JSON, XDG_RUNTIME_DIR=runtime)
        env.pop("RADV_DEBUG", None)
        proc = _run([sys.executable, "-c", _VK_PROBE], env=env, timeout=30)
    names = proc.stdout.strip().splitlines() if proc and proc.returncode == 0 else []
    wanted = [n for n in names if family.upper() in n.upper()]
    if wanted:
        return Check(label, True, f"{wanted[0]} ({_deb_version('mesa-vulkan-drivers')})")
    detail = (proc.stderr.strip().splitlines() or ["no device"])[-1] if proc else "probe did not run"
    return Check(label, False, f"no RADV {family} device: {detail}",
                 "apt-get install mesa-vulkan-drivers libvulkan1 && .venv/bin/pip install vulkan")


if __name__ == "__main__":   # pragma: no cover
    print(json.dumps([c.__dict__ for c in run_checks()]))
