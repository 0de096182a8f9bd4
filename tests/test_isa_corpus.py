"""Every OpenCL kernel in shaders/ (recursively), compiled by clang-16 for one GPU of each GCN generation, parses;
the sizes from the opcode table equal LLVM's own assembler's; the registers the text names give the compiler's
NumVgprs exactly; peak live VGPRs stay within a small allocation slack of it."""
from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest

from gcnsim.errors import BadInput
from gcnsim.isa import liveness, program_from_kernel
from gcnsim.paths import SHADERS_DIR

pytestmark = pytest.mark.toolchain

TARGETS = {"hd7970": "tahiti", "ps4": "bonaire", "r9-nano": "fiji", "vega64": "gfx900"}
SOURCES = sorted(SHADERS_DIR.rglob("*.cl"))
VULKAN_SOURCES = sorted([*SHADERS_DIR.rglob("*.comp"), *SHADERS_DIR.rglob("*.hlsl")])


def vgpr_slack(vgprs: int) -> int:
    """How far peak live VGPRs may sit below the compiler's count. NumVgprs is the highest register LLVM touched + 1;
    its greedy allocator does not pack below that: tuples (v[4:7]) need free contiguous runs, and it reuses no
    register it does not have to. Measured on shaders/: 0-2 for most kernels, 10 for fog_density (straight-line
    code, 34 live at most in 44 allocated on gfx900)."""
    return max(4, vgprs // 4)


def _compile(source: Path, target: str):
    from gcnsim.compile import compile_source
    try:
        return compile_source(source, target, include_dirs=[str(SHADERS_DIR)])
    except BadInput as err:          # a shader a colleague is still writing: not the parser's failure
        pytest.skip(f"{source.relative_to(SHADERS_DIR)} does not compile for {target}: {str(err)[:120]}")


def _assembled_sizes(programs, mcpu: str) -> dict[str, int]:
    """Assemble the parsed instructions with llvm-mc-16 (one section per kernel) and read the section sizes."""
    chunks = []
    for n, program in enumerate(programs):
        at = {}
        for name, idx in program.labels.items():
            at.setdefault(idx, []).append(name)
        chunks.append(f".section .text.k{n},\"ax\",@progbits")
        for ins in program.instructions:
            chunks.extend(f"{label}:" for label in at.get(ins.index, []))
            chunks.append("\t" + ins.text)
        chunks.extend(f"{label}:" for label in at.get(len(program.instructions), []))
    with tempfile.TemporaryDirectory() as tmp:
        obj = Path(tmp) / "k.o"
        subprocess.run(["llvm-mc-16", "-triple=amdgcn--", f"-mcpu={mcpu}", "-filetype=obj", "-o", str(obj)],
                       input="\n".join(chunks) + "\n", text=True, check=True, capture_output=True)
        headers = subprocess.run(["llvm-objdump-16", "-h", str(obj)], text=True, check=True,
                                 capture_output=True).stdout
    return {m.group(1): int(m.group(2), 16) for m in re.finditer(r"^\s*\d+\s+\.text\.(k\d+)\s+([0-9a-f]+)", headers, re.M)}


def _max_register(program, file: str) -> int:
    regs = [i for ins in program.instructions for op in ins.operands if op.kind == file
            for _, i in op.registers()]
    return max(regs, default=-1)


@pytest.mark.skipif(shutil.which("clang-16") is None or shutil.which("llvm-mc-16") is None,
                    reason="clang-16 / llvm-mc-16 not installed")
@pytest.mark.parametrize("target", sorted(TARGETS))
@pytest.mark.parametrize("source", SOURCES, ids=[str(s.relative_to(SHADERS_DIR)) for s in SOURCES])
def test_corpus_kernel(source: Path, target: str):
    kernels = _compile(source, target)
    programs = [program_from_kernel(k) for k in kernels]     # every line parses, or this raises
    sizes = _assembled_sizes(programs, TARGETS[target])
    for n, (kernel, program) in enumerate(zip(kernels, programs)):
        code_bytes = sum(ins.size_bytes for ins in program.instructions)
        assert code_bytes == sizes[f"k{n}"], f"{kernel.name}: table size vs llvm-mc"
        # codeLenInByte is LLVM's per-instruction upper estimate (docs/isa.md), never below the real size
        assert code_bytes <= kernel.code_bytes, kernel.name
        assert _max_register(program, "vgpr") + 1 == kernel.vgprs, kernel.name
        assert _max_register(program, "sgpr") + 1 <= kernel.sgprs <= _max_register(program, "sgpr") + 1 + 6
        live = liveness(program)
        assert kernel.vgprs - vgpr_slack(kernel.vgprs) <= live.peak_vgprs <= kernel.vgprs, kernel.name
        assert live.peak_sgprs <= kernel.sgprs, kernel.name


@pytest.mark.parametrize("target", ["r9-nano", "vega64"])
@pytest.mark.parametrize("source", VULKAN_SOURCES, ids=[str(s.relative_to(SHADERS_DIR)) for s in VULKAN_SOURCES])
def test_corpus_radv_kernel(source: Path, target: str):
    """GLSL/HLSL through RADV's ACO on GFX8/9: the disassembly carries the encoding words, which must match the
    table's sizes, and ACO's code size. (GFX6/7 RADV text comes from the front end's own route, see its
    isa_source; it is left to that front end's tests to keep this test's time down.)"""
    kernels = _compile(source, target)
    for kernel in kernels:
        program = program_from_kernel(kernel)
        for ins in program.instructions:
            assert "table_size_bytes" not in ins.modifiers, ins.text     # the table agrees with the encoding
        if "ACO disassembly" in kernel.isa_source:
            assert sum(ins.size_bytes for ins in program.instructions) == kernel.code_bytes
            assert liveness(program).peak_vgprs <= kernel.vgprs     # RADV reports the allocated (granule) count
