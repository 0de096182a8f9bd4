"""gcnsim's GFX6/GFX7 (Southern/Sea Islands) machine-code decoder.

RADV's ACO compiler prints GFX6/7 code only through CLRX's external `clrxdisasm`, which Debian does not ship,
and LLVM 16 cannot disassemble GFX6/7. `bin/clrxdisasm` is a stand-in with the same command line that ACO calls
(`clrxdisasm --gpuType=<chip> -r <file>`); gcnsim.compile.vulkan puts it on the RADV worker's PATH.
Tables: generate.py (LLVM's assembler is the judge); decoding: decoder.py; CLRX-style output: clrx.py.
"""
from gcnsim.compile.gcn_decode.decoder import DecodeError, Decoded, ImageHints, decode

__all__ = ["DecodeError", "Decoded", "ImageHints", "decode"]
