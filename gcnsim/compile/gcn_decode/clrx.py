"""`clrxdisasm` stand-in: the part of CLRX's command line that Mesa's ACO uses, printing LLVM-syntax text.

    clrxdisasm --version                      exit 0 (ACO's availability probe; prints to stderr only, because
                                              the probe's stdout is the RADV worker's JSON channel)
    clrxdisasm --gpuType=bonaire -r FILE      FILE holds raw little-endian code dwords; one line per
                                              instruction: /*<byte offset, hex>*/ <instruction>
MIMG address widths are not in the GFX6/7 encoding; GCNSIM_MIMG_COORDS (see hints_from_env) supplies them.
Branch targets are written `.L<byte offset>_0`, which ACO replaces by its own block labels (BB3 ...).
If any dword cannot be decoded nothing is printed and the exit code is 1: ACO then reports "clrxdisasm not
found" and gcnsim falls back to RADV's LLVM backend for ISA text, rather than showing a wrong listing.
"""
from __future__ import annotations

import sys
from pathlib import Path

import os

from gcnsim.compile.gcn_decode.decoder import DecodeError, ImageHints, decode

GFX6_CHIPS = {"tahiti", "pitcairn", "capeverde", "verde", "oland", "hainan", "gfx600", "gfx601", "gfx602"}
GFX7_CHIPS = {"bonaire", "hawaii", "kaveri", "kabini", "mullins", "gfx700", "gfx701", "gfx702", "gfx703", "gfx704"}


def hints_from_env(env=os.environ) -> ImageHints:
    """GCNSIM_MIMG_COORDS="sample=3,load=2" (set by gcnsim.compile.vulkan from SPIR-V reflection)."""
    parts = dict(p.split("=", 1) for p in env.get("GCNSIM_MIMG_COORDS", "").split(",") if "=" in p)
    try:
        return ImageHints(sample_coords=int(parts.get("sample", 2)), load_coords=int(parts.get("load", 2)))
    except ValueError:
        return ImageHints()


def listing(code: bytes, gpu: str, hints: ImageHints = ImageHints()) -> str:
    generation = "gfx6" if gpu.lower() in GFX6_CHIPS else "gfx7" if gpu.lower() in GFX7_CHIPS else None
    if generation is None:
        raise DecodeError(f"--gpuType={gpu}: only GFX6/GFX7 chips are decoded here")
    words = [int.from_bytes(code[i:i + 4], "little") for i in range(0, len(code) - len(code) % 4, 4)]
    return "".join(f"/*{ins.offset_bytes:08x}*/ {ins.text}\n" for ins in decode(words, generation, hints))


def main(argv: list[str]) -> int:
    if "--version" in argv:
        print("gcnsim clrxdisasm stand-in (GFX6/GFX7 decoder)", file=sys.stderr)
        return 0
    gpu = next((a.split("=", 1)[1] for a in argv if a.startswith("--gpuType=")), "bonaire")
    files = [a for a in argv if not a.startswith("-")]
    if not files:
        print("usage: clrxdisasm --gpuType=CHIP -r FILE", file=sys.stderr)
        return 2
    try:
        text = listing(Path(files[0]).read_bytes(), gpu, hints_from_env())
    except (DecodeError, OSError, ValueError) as exc:
        print(f"clrxdisasm (gcnsim): {exc}", file=sys.stderr)
        return 1
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
