"""Errors of the ISA parser. Both are BadInput (exit 2): the message names the kernel, the line and what to do."""
from __future__ import annotations

from gcnsim.errors import BadInput


class IsaParseError(BadInput):
    """A line of GCN assembly that cannot be read (malformed operand, modifier or line)."""

    def __init__(self, message: str, *, kernel: str = "", line: int = 0, text: str = "", opcode: str = ""):
        where = f"kernel {kernel!r}, " if kernel else ""
        super().__init__(f"ISA {where}line {line}: {message}: {text.strip()!r}")
        self.kernel, self.line, self.text, self.opcode = kernel, line, text, opcode


class UnknownOpcode(IsaParseError):
    """An opcode that gcnsim/isa/opcodes.toml does not list for the program's generation."""
