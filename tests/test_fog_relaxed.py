"""The fog built as a console HLSL compiler builds it (shaders/common/console_math.h): on the compiled bonaire ISA
the relaxed build has no IEEE divide, uses GCN's v_exp_f32, and addresses buffers through 32-bit offsets; the ieee
variant is the same source with OpenCL's math; the ALU noise needs no table; the noise texture approximates it."""
from __future__ import annotations

import re

import numpy as np
import pytest

from effects import fog
from effects.runner import build_settings, run_effect, source_path
from gcnsim.compile import compile_source

_REG = re.compile(r"v\[(\d+):(\d+)\]|v(\d+)\b")


def _instructions(isa_text: str) -> list[tuple[str, list[str]]]:
    out = []
    for line in isa_text.splitlines():
        line = line.split(";")[0].strip()
        if not line or line.endswith(":") or line.startswith("."):
            continue
        opcode, _, rest = line.partition(" ")
        out.append((opcode, [o.strip() for o in rest.split(",")] if rest else []))
    return out


def _vgprs(operand: str) -> set[int]:
    m = _REG.fullmatch(operand.split()[0]) if operand else None
    if not m:
        return set()
    if m.group(3) is not None:
        return {int(m.group(3))}
    return set(range(int(m.group(1)), int(m.group(2)) + 1))


def address_pairs(isa_text: str) -> list[str]:
    """Memory instructions whose 64-bit address has a computed high dword (anything but `v_mov_b32 vN, 0`):
    the 64-bit pointer arithmetic (v_addc_u32 / v_lshl_b64 / v_ashrrev sign extension) HLSL buffers never have.
    The writer is the last instruction before the use, in listing order, that writes the high VGPR."""
    found = []
    instructions = _instructions(isa_text)
    for i, (opcode, operands) in enumerate(instructions):
        addr64 = opcode.startswith(("buffer_", "tbuffer_")) and any("addr64" in o for o in operands)
        if not (addr64 or opcode.startswith(("flat_", "global_"))):
            continue
        address = operands[0 if opcode.startswith(("flat_", "global_")) and "load" in opcode else 1]
        if opcode.startswith(("flat_", "global_")) and "load" in opcode:
            address = operands[1]
        regs = sorted(_vgprs(address))
        if len(regs) != 2:
            continue
        high, j = regs[1], i
        while True:                  # the writer of the high dword; a VGPR copy (v_mov_b32 vA, vB) is followed
            writer = _writer(instructions, j, high)
            if writer is None:
                break
            j, prev_op, prev_operands = writer
            copied = _vgprs(prev_operands[-1]) if prev_op.startswith("v_mov_b32") else set()
            if len(copied) == 1:
                high = copied.pop()
                continue
            if not (prev_op.startswith("v_mov_b32") and prev_operands[-1] == "0"):
                found.append(f"{opcode} {', '.join(operands)} (high dword from {prev_op})")
            break
    return found


def _writer(instructions, before: int, vgpr: int):
    """(index, opcode, operands) of the last instruction before `before` that writes `vgpr`, or None."""
    for j in range(before - 1, -1, -1):
        prev_op, prev_operands = instructions[j]
        if prev_operands and vgpr in _vgprs(prev_operands[0]) and not prev_op.startswith(("buffer_store", "s_",
                                                                                          "flat_store")):
            return j, prev_op, prev_operands
    return None


def _compiled(variant: str) -> dict[str, object]:
    kernels = {}
    for spec in fog.EFFECT.plan(variant, "small").passes:
        kernels[spec.name] = compile_source(source_path(spec), "ps4", kernel=spec.kernel, **build_settings(spec))[0]
    return kernels


def _count(kernel, opcode: str) -> int:
    return sum(1 for op, _ in _instructions(kernel.isa_text) if op.startswith(opcode))


@pytest.mark.toolchain
def test_relaxed_fog_isa_on_bonaire():
    kernels = _compiled("default")
    assert all(spec.math == "relaxed" for spec in fog.EFFECT.plan("default", "small").passes)
    for name, kernel in kernels.items():
        assert _count(kernel, "v_div_scale") == 0 and _count(kernel, "v_div_fmas") == 0, name
        assert not address_pairs(kernel.isa_text), (name, address_pairs(kernel.isa_text))
        assert _count(kernel, "v_mad_u64_u32") == 0, name   # 32-bit work-item ids (GLOBAL_ID)
    for name in ("esm_downsample", "density_lighting", "accumulate"):
        assert _count(kernels[name], "v_exp_f32") >= 1, name
    # the ESM downsample issues its 16 loads before the first exp
    listing = [op for op, _ in _instructions(kernels["esm_downsample"].isa_text)]
    assert listing.index("v_exp_f32_e32") > max(i for i, op in enumerate(listing) if op.startswith("image_load"))


@pytest.mark.toolchain
def test_half4_buffers_move_as_one_8_byte_access():
    """libclc's vload_half4/vstore_half4 alone are four buffer_load_ushort/buffer_store_short on bonaire; the
    console header's LOAD_HALF4/STORE_HALF4 move a texel's 8 bytes as one dwordx2 (same converted values)."""
    kernels = _compiled("default")
    for name in ("accumulate", "apply"):
        kernel = kernels[name]
        assert _count(kernel, "buffer_load_ushort") == 0 and _count(kernel, "buffer_store_short") == 0, name
        assert _count(kernel, "buffer_load_dwordx2") >= 1 and _count(kernel, "buffer_store_dwordx2") == 1, name
        assert _count(kernel, "v_cvt_f32_f16") == 4, name
        assert _count(kernel, "v_cvt_f16_f32") == 4, name


@pytest.mark.toolchain
def test_ieee_build_is_the_same_source_with_ieee_math():
    relaxed, ieee = fog.EFFECT.plan("default", "small"), fog.EFFECT.plan("ieee", "small")
    assert [(p.source, p.kernel, dict(p.defines)) for p in relaxed.passes] == \
        [(p.source, p.kernel, dict(p.defines)) for p in ieee.passes]
    assert all(p.math == "ieee" and not p.fast_math for p in ieee.passes)
    kernel = _compiled("ieee")["density_lighting"]
    assert _count(kernel, "v_div_scale") > 0 and _count(kernel, "v_exp_f32") == 0   # libclc's software exp
    assert not address_pairs(kernel.isa_text)                # the addressing is the source's, not the math's


def test_address_pair_detector_finds_64_bit_pointer_arithmetic():
    isa = """
        v_add_i32_e32 v3, vcc, s4, v1
        v_addc_u32_e32 v4, vcc, 0, v2, vcc
        buffer_load_dword v5, v[3:4], s[0:3], 0 addr64
        v_lshlrev_b32_e32 v6, 2, v0
        v_mov_b32_e32 v7, 0
        buffer_store_dword v5, v[6:7], s[0:3], 0 addr64
    """
    found = address_pairs(isa)
    assert len(found) == 1 and "v_addc_u32" in found[0]


@pytest.mark.pocl
def test_relaxed_matches_ieee_and_the_noise_texture_approximates_alu_noise():
    relaxed, ieee = run_effect("fog", "default", "small"), run_effect("fog", "ieee", "small")
    texture = run_effect("fog", "noise-texture", "small")
    for run in (relaxed, ieee, texture):
        assert run.reference_check == "pass", [(p.name, p.max_abs_err) for p in run.passes]
    np.testing.assert_allclose(relaxed.resources["fogged"].astype(np.float32), ieee.resources["fogged"].astype(
        np.float32), rtol=2e-3, atol=1e-5)        # RGBA16F output: within two half roundings
    assert "perm" not in relaxed.resources          # ALU noise: no permutation table bound
    alu, tex = (run.resources["froxels"][..., 3].astype(np.float32) for run in (relaxed, texture))
    # trilinear between texels 1/4 of a lattice cell apart: close to the quintic-faded noise, not equal
    assert 0 < np.abs(alu - tex).mean() < 0.1 * alu.mean()
    assert np.corrcoef(alu.ravel(), tex.ravel())[0, 1] > 0.95
