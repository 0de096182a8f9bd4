"""Static cross-check against LLVM's own estimator: llvm-mca-16 on a straight-line block of the kernel.
llvm-mca's cycles are issue slots of one wave (x issue_period for wave64 clocks) and it does not model the SIMD
occupancy of quarter-rate ops, nor memory latency beyond its scheduling model (docs/timing-model.md)."""
from __future__ import annotations

import re
import shutil
import subprocess

from ..errors import ToolchainError
from ..isa.instruction import Program

LLVM_MCA = "llvm-mca-16"


def block_text(program: Program) -> str:
    """The program's instructions as assembly text llvm-mca accepts (labels and branches dropped)."""
    keep = [inst.text.strip() for inst in program.instructions if inst.unit not in ("branch",)]
    return "\n".join(keep) + "\n"


def llvm_mca_block(program: Program, mcpu: str) -> dict[str, float]:
    """llvm-mca's figures for the block: block_rthroughput (issue slots per iteration) and total_cycles (1 iteration)."""
    exe = shutil.which(LLVM_MCA)
    if exe is None:
        raise ToolchainError("llvm-mca", f"{LLVM_MCA} not found; install llvm-16 (apt-get install llvm-16)")
    proc = subprocess.run([exe, "-mtriple=amdgcn", f"-mcpu={mcpu}", "-iterations=1"], input=block_text(program),
                          capture_output=True, text=True, timeout=60)
    if proc.returncode != 0:
        raise ToolchainError("llvm-mca", proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else "failed")
    found = {}
    for key, pattern in (("total_cycles", r"Total Cycles:\s+(\d+)"),
                         ("block_rthroughput", r"Block RThroughput:\s+([\d.]+)"),
                         ("instructions", r"Instructions:\s+(\d+)")):
        match = re.search(pattern, proc.stdout)
        if not match:
            raise ToolchainError("llvm-mca", f"no {key!r} in its report")
        found[key] = float(match.group(1))
    return found
