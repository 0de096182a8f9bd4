"""Golden: for every kernel in shaders/ on every GCN target, the occupancy row carries the compiler's own figures,
and the hardware rule agrees with the compiler's occupancy unless occupancy_note names a documented compiler model.

Each source is compiled once per distinct ISA (targets sharing mcpu and RADV family get identical code) through the
compile cache, so a warm run takes seconds; a cold one compiles about 300 kernels (a few minutes on 2 cores)."""
from __future__ import annotations

from collections import OrderedDict
from functools import lru_cache

import pytest

from gcnsim.commands.occupancy import Row, row_fields
from gcnsim.errors import BadInput
from gcnsim.occupancy import kernel_occupancy
from gcnsim.paths import SHADERS_DIR
from gcnsim.targets import list_targets, load_target

pytestmark = pytest.mark.toolchain

DOCUMENTED_MODELS = {"llvm16-sgpr-table", "llvm16-gfx6-lds-32k", "llvm16-no-lds-granule",
                     "llvm16-assumed-group-size", "llvm16-wave-slots", "radv-lds-per-simd", "radv-no-workgroup-limit"}
SOURCES = sorted(p.relative_to(SHADERS_DIR).as_posix() for suffix in ("cl", "comp", "glsl", "hlsl")
                 for p in SHADERS_DIR.rglob(f"*.{suffix}"))
RSRC1, RSRC2 = 0xB848, 0xB84C   # COMPUTE_PGM_RSRC1 / RSRC2 in the .AMDGPU.config section


def _isa_groups():
    groups: OrderedDict = OrderedDict()
    for name in list_targets():
        target = load_target(name)
        if target.is_gcn:
            groups.setdefault((target.mcpu, target.radv_family), []).append(target)
    return list(groups.values())


@lru_cache(maxsize=None)
def _compile(source: str, target_name: str):
    from gcnsim.compile import compile_source
    return compile_source(SHADERS_DIR / source, target_name, include_dirs=[str(SHADERS_DIR)])


def test_there_are_shaders_to_check():
    assert len(SOURCES) >= 20 and any(s.endswith(".cl") for s in SOURCES) and any(s.endswith(".comp")
                                                                                  for s in SOURCES)


@pytest.mark.parametrize("source", SOURCES)
def test_occupancy_agrees_with_the_compiler(source):
    checked = 0
    for targets in _isa_groups():
        try:
            kernels = _compile(source, targets[0].name)
        except BadInput as err:   # a kernel over a target limit is refused by the front end, by name
            assert "limit" in str(err) or "over" in str(err), str(err)
            continue
        for target in targets:
            for kernel in kernels:
                _check(source, target, kernel)
                checked += 1
    assert checked, f"{source}: no kernel compiled for any GCN target"


def _check(source, target, kernel):
    where = f"{source}:{kernel.name} on {target.name}"
    result = kernel_occupancy(kernel, target)
    row = row_fields(Row(target=target, result=result, kernel=kernel, source=source))
    assert (row["vgprs"], row["sgprs"], row["lds_bytes"]) == (kernel.vgprs, kernel.sgprs, kernel.lds_bytes), where
    assert row["compiler_waves_per_simd"] is not None, f"{where}: the compiler printed no occupancy"
    assert row["compiler_waves_per_simd"] == kernel.compiler_waves_per_simd, where
    assert row["compiler_model_waves_per_simd"] == row["compiler_waves_per_simd"], \
        f"{where}: {row['occupancy_note']}"
    if row["waves_per_simd"] != row["compiler_waves_per_simd"]:
        assert row["compiler_models"] and set(row["compiler_models"]) <= DOCUMENTED_MODELS, where
        assert row["occupancy_note"].startswith("the compiler prints"), where
    else:
        assert row["occupancy_note"] == "", where
    if kernel.language == "opencl":
        _check_config_registers(where, target, kernel, row)
    else:
        stats = kernel.statistics
        assert (stats["VGPRs"], stats["SGPRs"], stats["LDS size"]) == (row["vgprs"], row["sgprs"], row["lds_bytes"])


def _check_config_registers(where, target, kernel, row):
    """The allocation granules against what clang wrote into COMPUTE_PGM_RSRC1/2 (GCN register reference)."""
    rsrc1 = kernel.config_registers.get(RSRC1)
    rsrc2 = kernel.config_registers.get(RSRC2)
    assert rsrc1 is not None and rsrc2 is not None, where
    assert row["vgprs_allocated"] == ((rsrc1 & 0x3F) + 1) * target.vgpr.granule, where
    if target.generation in ("gfx6", "gfx7"):   # GFX8+ encode SGPRs in 8s but allocate in 16s
        assert row["sgprs_allocated"] == (((rsrc1 >> 6) & 0xF) + 1) * target.sgpr.granule, where
    assert row["lds_allocated_bytes"] == ((rsrc2 >> 15) & 0x1FF) * target.lds.granule_bytes, where


# ----------------------------------------------------- each documented compiler model, witnessed by the compiler
LDS_CL = """__attribute__((reqd_work_group_size(64, 1, 1)))
__kernel void lds_k(__global float *out) {
    __local float tmp[N];
    int i = get_local_id(0);
    tmp[i] = out[i];
    barrier(CLK_LOCAL_MEM_FENCE);
    out[i] = tmp[N - 1 - i];
}
"""
SGPR_CL = """__attribute__((reqd_work_group_size(64, 1, 1)))
__kernel void sgpr_k(__global float *out) {
    out[get_global_id(0)] = 1.0f;
    __asm__ volatile("" ::: "s97");   /* s0..s97 in use: 100-102 SGPRs with VCC (and FLAT_SCRATCH) */
}
"""
PLAIN_CL = "__kernel void plain_k(__global float *out) { out[get_global_id(0)] = 2.0f; }\n"
LDS_COMP = """#version 450
layout(local_size_x = 64) in;
layout(std430, binding = 0) buffer B { float d[]; };
shared float s[1250];
void main() {
    uint i = gl_LocalInvocationID.x;
    for (uint k = i; k < 1250u; k += 64u) s[k] = d[k];
    barrier();
    d[gl_GlobalInvocationID.x] = s[1249u - i];
}
"""


@pytest.mark.parametrize("name, text, defines, target, group, compiler, hardware, key", [
    ("lds.cl", LDS_CL, {"N": 1024}, "hd7970", None, 2, 4, "llvm16-gfx6-lds-32k"),     # 4096 B
    ("lds.cl", LDS_CL, {"N": 1250}, "ps4", None, 4, 3, "llvm16-no-lds-granule"),      # 5000 B
    ("sgpr.cl", SGPR_CL, {}, "ps4", None, 5, 4, "llvm16-sgpr-table"),                 # 97..104 SGPRs
    ("plain.cl", PLAIN_CL, {}, "ps4", 128, 10, 8, "llvm16-assumed-group-size"),
    ("plain.cl", PLAIN_CL, {}, "ps4-pro", None, 10, 8, "llvm16-wave-slots"),
    ("lds.comp", LDS_COMP, {}, "ps4", None, 4, 3, "radv-lds-per-simd"),               # 5120 B
])
def test_compiler_model_witness(tmp_path, name, text, defines, target, group, compiler, hardware, key):
    from gcnsim.compile import compile_source
    path = tmp_path / name
    path.write_text(text)
    (kernel,) = compile_source(path, target, defines=defines)
    result = kernel_occupancy(kernel, load_target(target), group)
    assert (kernel.compiler_waves_per_simd, result.occupancy.waves_per_simd) == (compiler, hardware)
    assert result.model.waves_per_simd == compiler and key in result.model.models
    assert result.occupancy_note.startswith(f"the compiler prints {compiler}, the hardware rule gives {hardware}")
