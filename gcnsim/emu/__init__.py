"""Functional emulator of GCN machine code (GFX6-GFX9) as clang-16 emits it for the `amdgcn--` triple, and as
RADV (ACO or LLVM) compiles GLSL/HLSL compute shaders (radv_setup.py sets RADV's ABI up).

    result = emulate(compiled_kernel, launch)           # Program parsed from compiled_kernel.isa_text
    result.outputs["dst"]                               # final contents of every buffer argument
    result.trace                                        # gcnsim.emu.trace.DispatchTrace for the timing model

Faults (out-of-bounds accesses, runaway waves) raise KernelFailure with a report; opcodes the emulator does
not implement raise UnsupportedInstruction naming the opcode, the kernel and the line."""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from gcnsim.compile.kernel import CompiledKernel
from gcnsim.errors import BadInput
from gcnsim.isa import program_from_kernel
from gcnsim.isa.descriptors import SamplerState, image_descriptor, sampler_descriptor
from gcnsim.isa.image_formats import IMAGE_FORMATS, texels_from_memory, texels_to_memory
from gcnsim.isa.instruction import Program
from gcnsim.launch import BufferArg, ImageArg, Launch, SamplerArg
from gcnsim.shader_fields import resolve_fields

from . import abi, radv_setup, rodata
from .executor import CODE_BASE, BatchEnv, EmulatorFault, RunawayWave, run_batch
from .memory import FlatMemory
from .prepare import UnsupportedInstruction
from .state import WaveState
from .trace import DispatchTrace

DEFAULT_MAX_INSTRUCTIONS = 1_000_000     # per wave
BATCH_WAVES = 2048                       # waves stepped together (memory: VGPRs x 64 lanes x 4 bytes each)

__all__ = ["emulate", "EmulationResult", "EmulatorFault", "RunawayWave", "UnsupportedInstruction",
           "DEFAULT_MAX_INSTRUCTIONS"]


@dataclass(frozen=True)
class EmulationResult:
    outputs: dict                  # argument name -> final numpy array (buffers)
    trace: DispatchTrace | None
    wave_instructions: int         # executed instructions summed over waves
    waves: int
    seconds: float
    steps: int = 0                 # executor steps (numpy operations over a batch): the cost of divergence


class _Run:
    """Dispatch-wide state shared by the batches."""

    def __init__(self, kernel: CompiledKernel, program: Program, launch: Launch, record: bool):
        self.kernel, self.program, self.launch, self.record = kernel, program, launch, record
        self.linear_sampled = False       # an image_sample ran with a linear sampler (DispatchTrace.linear_sampling)
        self.compiled = [None] * len(program.instructions)
        self.memory = FlatMemory(radv_setup.RADV_BASE_ADDRESS) if kernel.radv_abi else FlatMemory()
        self.symbols: dict[str, int] = {}
        self.got: dict[str, int] = {}
        self.local_offsets, self.lds_bytes = abi.local_offsets(kernel, launch)

    def relocate(self, ins, symbol: str, kind: str, half: str, addend: int) -> int:
        if symbol == radv_setup.LDS_SYMBOL and kind == "abs32":   # RADV-LLVM's LDS base: LDS offset 0
            return (addend & 0xFFFFFFFF) if half == "lo" else 0
        if symbol not in self.symbols:
            raise BadInput(f"kernel {self.program.kernel}, line {ins.line}: symbol {symbol} has no data in the "
                           f"compiled module")
        target = self.got[symbol] if kind.startswith("got") else self.symbols[symbol]
        literal_address = CODE_BASE + ins.address + 4
        value = (target + addend - literal_address) & 0xFFFFFFFFFFFFFFFF
        return value & 0xFFFFFFFF if half == "lo" else value >> 32


def emulate(kernel: CompiledKernel, launch: Launch, program: Program | None = None, *,
            max_instructions: int = DEFAULT_MAX_INSTRUCTIONS, record: bool = True,
            batch_waves: int = BATCH_WAVES, progress=None) -> EmulationResult:
    if program is None:
        program = program_from_kernel(kernel)
    started = time.perf_counter()
    radv = bool(kernel.radv_abi)           # GLSL/HLSL through RADV: its compute ABI (radv_setup.py)
    launch = resolve_fields(kernel, launch, f"kernel {kernel.name}")   # blocks given by member, packed
    if radv:
        radv_setup.check_supported(kernel)
        res = radv_setup.resources(kernel)
        launch.check_grid(f"kernel {kernel.name} (emulator)")
    else:
        res = abi.ProgramResources.from_kernel(kernel)
        _check_supported(kernel, res, launch)
    run = _Run(kernel, program, launch, record)
    addresses = radv_setup.lay_out_memory(run, kernel, launch) if radv else _lay_out_memory(run, kernel, launch)
    local = _padded(launch.local_size)
    groups = _padded(launch.num_groups)
    group_size = int(np.prod(local))
    waves_per_group = -(-group_size // 64)
    total_groups = int(np.prod(groups))
    per_batch = max(1, batch_waves // waves_per_group)
    traces, executed, steps = [], 0, 0
    for first in range(0, total_groups, per_batch):
        linear = np.arange(first, min(first + per_batch, total_groups))
        ids = np.stack([linear % groups[0], (linear // groups[0]) % groups[1], linear // (groups[0] * groups[1])],
                       axis=1)
        wave_ids = np.repeat(ids, waves_per_group, axis=0)
        st = WaveState(len(wave_ids), res.vgprs)
        st.generation = program.generation or "gfx7"
        st.float_flush_f32 = not res.f32_denormals
        if radv:
            radv_setup.initial_registers(st, kernel, addresses, wave_ids, waves_per_group, local)
        else:
            abi.initial_registers(st, res, addresses["kernarg"], wave_ids, waves_per_group, local,
                                  kernel.scratch_bytes)
        env = BatchEnv(run, st, wave_ids, waves_per_group, kernel.scratch_bytes)
        with np.errstate(all="ignore"):
            executed += run_batch(run, st, env, max_instructions)
        steps += env.steps
        if env.recorder is not None:
            traces.extend(env.recorder.wave_traces(wave_ids, waves_per_group))
        if progress is not None:
            progress(min(first + per_batch, total_groups), total_groups)
    outputs = _outputs(run, launch)
    trace = None
    if record:
        trace = DispatchTrace(kernel=kernel.name, global_size=tuple(launch.global_size),
                              local_size=tuple(launch.local_size), waves_per_group=waves_per_group,
                              waves=tuple(traces),
                              buffer_placement={a.name: a.placement for a in launch.args
                                                if isinstance(a, (BufferArg, ImageArg))},
                              buffer_ranges={n: (a.base, a.size_bytes) for n, a in run.buffer_allocs.items()},
                              image_info=_image_info(launch),
                              linear_sampling=run.linear_sampled)
    return EmulationResult(outputs=outputs, trace=trace, wave_instructions=executed,
                           waves=total_groups * waves_per_group, seconds=time.perf_counter() - started, steps=steps)


def _image_info(launch: Launch) -> dict[str, tuple[int, int]]:
    """Texel bits and dimensions of every image argument (the texture path's filter rate depends on them)."""
    return {a.name: (int(IMAGE_FORMATS[a.format].texel_bytes * 8), int(a.dims))
            for a in launch.args if isinstance(a, ImageArg)}


def _outputs(run: _Run, launch: Launch) -> dict:
    """Final contents of every buffer and every written image."""
    outputs = {}
    for arg in launch.args:
        if isinstance(arg, BufferArg):
            raw = run.memory.read_back(run.buffer_allocs[arg.name])
            outputs[arg.name] = raw.view(arg.data.dtype).reshape(arg.data.shape).copy()
        elif isinstance(arg, ImageArg) and arg.access != "read_only":
            raw = run.memory.read_back(run.buffer_allocs[arg.name])
            outputs[arg.name] = texels_from_memory(IMAGE_FORMATS[arg.format], raw, arg.data.shape)
    return outputs


def _padded(values) -> tuple[int, int, int]:
    values = tuple(int(v) for v in values)
    return values + (1,) * (3 - len(values))


def _check_supported(kernel: CompiledKernel, res: abi.ProgramResources, launch: Launch) -> None:
    if res.user_sgprs != 2:
        raise UnsupportedInstruction(f"kernel {kernel.name}: {res.user_sgprs} user SGPRs; the emulator knows the "
                                     f"amdgcn-- layout with 2 (the kernel-argument pointer)")
    launch.check_grid(f"kernel {kernel.name} (emulator)")


def _lay_out_memory(run: _Run, kernel: CompiledKernel, launch: Launch) -> dict[str, int]:
    mem = run.memory
    run.buffer_allocs = {}
    addresses: dict[str, int] = {}
    for arg in launch.args:
        if isinstance(arg, BufferArg):
            alloc = mem.allocate(arg.name, arg.data, "global")
            run.buffer_allocs[arg.name] = alloc
            addresses[arg.name] = alloc.base
        elif isinstance(arg, ImageArg):
            depth, height, width, _ = arg.data.shape
            alloc = mem.allocate(arg.name, texels_to_memory(IMAGE_FORMATS[arg.format], arg.data), "image")
            run.buffer_allocs[arg.name] = alloc
            words = image_descriptor(address=alloc.base, width=width, height=height, depth=depth, format=arg.format,
                                     dims=arg.dims)
            addresses[arg.name] = mem.allocate(f"{arg.name} (T#)", np.array(words, "<u4"), "constant").base
        elif isinstance(arg, SamplerArg):
            words = sampler_descriptor(SamplerState(normalized_coords=arg.normalized_coords,
                                                    addressing=arg.addressing, filtering=arg.filtering))
            addresses[arg.name] = mem.allocate(f"{arg.name} (S#)", np.array(words, "<u4"), "constant").base
    for name, data in rodata.module_data(kernel).items():
        run.symbols[name] = mem.allocate(name, data, "constant").base
    if run.symbols:
        names = sorted(run.symbols)
        table = np.array([run.symbols[n] for n in names], dtype="<u8")
        got = mem.allocate("got", table.tobytes(), "constant").base
        run.got = {n: got + 8 * i for i, n in enumerate(names)}
    kernarg = abi.build_kernarg(kernel, launch, addresses, run.local_offsets)
    addresses["kernarg"] = mem.allocate("kernarg", kernarg, "constant").base
    mem.finalize()
    return addresses
