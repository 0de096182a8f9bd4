"""Emulate one launch of a TeraScale kernel: lay out the ABI, run the work-groups in blocks of lock-stepped lanes,
return the buffers and written images (as PoCL returns them), the executed counts and the per-wave streams."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gcnsim.errors import BadInput, KernelFailure
from gcnsim.isa.descriptors import CLAMP_FOR_ADDRESSING, ImageResource, SamplerFields, SamplerState
from gcnsim.isa.image_formats import IMAGE_FORMATS, quantise, texels_from_memory, texels_to_memory
from gcnsim.launch import BufferArg, ImageArg, Launch, SamplerArg

from .abi import Dispatch, lay_out
from .machine import BlockState, run_block
from .program import VliwProgram, parse_program
from .streams import WaveStreams, assemble, clause_table

WAVE_LANES = 64                  # the r600 back end's wavefront (+wavefrontsize64); TeraScale waves are 64 wide
BLOCK_LANES = 8192               # emulator batching, not hardware: lanes run together (whole work-groups)
DEFAULT_MAX_BUNDLES = 2_000_000  # per block: a runaway loop stops here


class VliwFault(KernelFailure):
    def __init__(self, message: str, report: dict):
        super().__init__(message)
        self.report = report


class VliwRunaway(KernelFailure):
    pass


@dataclass(frozen=True)
class VliwRun:
    outputs: dict                 # argument name -> array after the run (buffers 1-D; images (d, h, w, c))
    streams: WaveStreams
    counts: dict                  # executed CF instructions, clauses, bundles, slots, fetches, exports


@dataclass
class _Image:
    raw: np.ndarray               # bytes of the surface (d, h, w, c) in its channel type
    resource: ImageResource
    arg: ImageArg


class Context:
    """What clause code needs beyond the lanes: constants, memory, images, samplers, faults, counts, streams."""

    def __init__(self, kernel, program: VliwProgram, dispatch: Dispatch, launch: Launch, max_bundles: int):
        self.kernel, self.program, self.dispatch, self.launch = kernel, program, dispatch, launch
        self.max_bundles = max_bundles
        self.clauses, self.clause_index = clause_table(program)
        self.records: list = []
        self.counts = {"cf_instructions": 0, "alu_clauses": 0, "fetch_clauses": 0, "exports": 0, "bundles": 0,
                       "slots_filled": 0, "fetched_lanes": 0, "stored_lanes": 0}
        self.images, self.rats, self.samplers = _bind_images(kernel, launch)
        self.wave_base = 0
        self.block_bundles = 0
        self.loop_pc = None

    # --- errors -----------------------------------------------------------------------------------------
    def unsupported(self, what: str) -> BadInput:
        return BadInput(f"kernel {self.kernel.name} ({self.kernel.source_path}): the Evergreen emulator does not "
                        f"run {what}")

    def fault(self, cf, what: str, lane: int) -> VliwFault:
        wave = self.wave_base + lane // WAVE_LANES
        return VliwFault(f"kernel {self.kernel.name}: fault at CF instruction {self.program.cf.index(cf)} "
                         f"({cf.text}), wave {wave} lane {lane % WAVE_LANES}: {what}",
                         {"cf": cf.text, "wave": wave, "lane": lane % WAVE_LANES, "what": what})

    # --- memory -----------------------------------------------------------------------------------------
    def constant(self, buffer: int, dword: int) -> int:
        if buffer != 0:
            raise self.unsupported(f"constant buffer {buffer} (the ABI uses CB0 only)")
        cb0 = self.dispatch.cb0
        return int(cb0[dword]) if dword < cb0.size else 0

    def symbol(self, name: str) -> int:
        if name not in self.dispatch.symbols:
            raise self.unsupported(f"a literal naming symbol {name}, which the code object does not define")
        return self.dispatch.symbols[name]

    def check_pool(self, cf, text: str, addresses: np.ndarray, size: int, lanes: np.ndarray) -> None:
        if not addresses.size:
            return
        ok = np.zeros(addresses.shape, dtype=bool)
        for alloc in self.dispatch.allocations.values():
            ok |= (addresses >= alloc.offset_bytes) & (addresses + size <= alloc.offset_bytes + alloc.size_bytes)
        if not ok.all():
            k = int(np.argmin(ok))
            raise self.fault(cf, f"{text}: {size}-byte access at pool byte {int(addresses[k])} is outside every "
                                 f"buffer of the launch", int(lanes[k]))

    def texture(self, cf, op) -> _Image:
        if op.buffer_id not in self.images:
            raise self.fault(cf, f"{op.text}: no image is bound to TEX resource {op.buffer_id}", 0)
        return self.images[op.buffer_id]

    def sampler(self, cf, op) -> SamplerFields:
        if op.sampler_id not in self.samplers:
            raise self.fault(cf, f"{op.text}: no sampler is bound to sampler id {op.sampler_id}", 0)
        return self.samplers[op.sampler_id]

    def image_store(self, cf, rat_id: int, index: list, data: np.ndarray) -> None:
        if rat_id not in self.rats:
            raise self.fault(cf, f"{cf.text}: no image is bound to RAT {rat_id}", 0)
        image = self.rats[rat_id]
        res = image.resource
        x, y, z = (c.astype(np.int64) for c in index)
        z = z if res.dims == 3 else np.zeros_like(z)
        keep = (x >= 0) & (x < res.width) & (y >= 0) & (y < res.height) & (z >= 0) & (z < res.depth)
        fmt = IMAGE_FORMATS[image.arg.format]
        values = np.ascontiguousarray(data[keep][:, :fmt.channels]).view(np.float32)
        if fmt.unorm:
            top = 255.0 if fmt.channel_bytes == 1 else 65535.0
            stored = np.rint(np.clip(values, 0, 1) * top).astype(fmt.dtype)
        else:
            stored = quantise(fmt, values)
        raw = texels_to_memory(fmt, stored).reshape(values.shape[0], -1)
        texel = ((z[keep] * res.height + y[keep]) * res.width + x[keep]) * raw.shape[1]
        image.raw[(texel[:, None] + np.arange(raw.shape[1])[None, :]).reshape(-1)] = raw.reshape(-1)

    # --- counting ---------------------------------------------------------------------------------------
    def step(self, pc: int, st) -> None:
        self.counts["cf_instructions"] += 1
        if self.program.cf[pc].opcode == "LOOP_START_DX10":
            self.loop_pc = pc

    def record_clause(self, pc: int, st: BlockState) -> None:
        waves = np.unique(st.wave_of_lane[st.active])
        if not waves.size:
            return
        info = self.clauses[self.clause_index[pc]]
        self.records.append((self.clause_index[pc], waves + self.wave_base))
        n = int(waves.size)
        key = {"alu": "alu_clauses", "fetch": "fetch_clauses", "export": "exports"}[info.kind]
        self.counts[key] += n
        self.counts["bundles"] += info.bundles * n
        self.counts["slots_filled"] += info.slots_filled * n
        self.block_bundles += info.bundles + info.fetches + 1
        if self.block_bundles > self.max_bundles:
            where = f" in the loop at CF instruction {self.loop_pc} ({self.program.cf[self.loop_pc].text})" \
                if self.loop_pc is not None else ""
            raise VliwRunaway(f"kernel {self.kernel.name}: a block of work-groups ran more than {self.max_bundles} "
                              f"bundles and fetches{where}: a runaway loop? (--max-instructions raises the limit)")

    def record_fetch(self, lanes: int) -> None:
        self.counts["fetched_lanes"] += lanes

    def record_store(self, lanes: int) -> None:
        self.counts["stored_lanes"] += lanes


def _bind_images(kernel, launch: Launch):
    images, rats, samplers = {}, {}, {}
    for b in kernel.resources:
        if b["kind"] in ("tex", "rat"):
            arg = launch.args[b["arg"]]
            if not isinstance(arg, ImageArg):
                raise BadInput(f"kernel {kernel.name}: argument {b['arg']} is an image; the launch gives "
                               f"{type(arg).__name__} {arg.name}")
            (images if b["kind"] == "tex" else rats)[b["id"]] = _surface(arg)
        elif b["kind"] == "sampler":
            if "sampler_bits" in b:
                state = SamplerState.from_bits(b["sampler_bits"])
            else:
                arg = launch.args[b["arg"]]
                if not isinstance(arg, SamplerArg):
                    raise BadInput(f"kernel {kernel.name}: argument {b['arg']} is a sampler; the launch gives "
                                   f"{type(arg).__name__} {arg.name}")
                state = SamplerState(arg.normalized_coords, arg.addressing, arg.filtering)
            clamp = CLAMP_FOR_ADDRESSING[state.addressing]
            linear = state.filtering == "linear"
            samplers[b["id"]] = SamplerFields(clamp=(clamp,) * 3, unnormalized=True, linear_xy=linear,
                                              linear_z=linear)
    return images, rats, samplers


def _surface(arg: ImageArg) -> _Image:
    fmt = IMAGE_FORMATS[arg.format]
    depth, height, width, _ = arg.data.shape
    raw = texels_to_memory(fmt, arg.data).copy()
    res = ImageResource(base=0, width=width, height=height, depth=depth, pitch=width, channels=fmt.channels,
                        channel_bytes=fmt.channel_bytes, unorm=fmt.unorm, dst_sel=fmt.dst_sel,
                        dims=3 if arg.dims == 3 else 2, format=fmt.name)
    return _Image(raw=raw, resource=res, arg=arg)


def emulate(kernel, launch: Launch, *, max_bundles: int | None = None, progress=None) -> VliwRun:
    """Run `launch` of the TeraScale `kernel` (a CompiledKernel from gcnsim.compile.terascale); `progress`, a
    callback(done, total) over work-groups."""
    launch.check_grid(f"kernel {kernel.name} (Evergreen emulator)")
    from gcnsim.targets import load_target
    limit = load_target(kernel.target).cu.max_workgroup_size
    if int(np.prod(launch.local_size)) > limit:
        raise BadInput(f"kernel {kernel.name}: a work-group of {int(np.prod(launch.local_size))} work-items; "
                       f"{kernel.target} runs at most {limit} (cu.max_workgroup_size; use a smaller local size)")
    program = parse_program(kernel.isa_text, kernel.name)
    dispatch = lay_out(kernel.name, kernel.lds_bytes, kernel.kernel_args, launch,
                       tuple(b for b in kernel.resources if b["kind"] == "constant_data"))
    ctx = Context(kernel, program, dispatch, launch, max_bundles or DEFAULT_MAX_BUNDLES)
    local = tuple(launch.local_size) + (1,) * (3 - len(launch.local_size))
    groups = tuple(launch.num_groups) + (1,) * (3 - len(launch.num_groups))
    group_size = int(np.prod(local))
    waves_per_group = -(-group_size // WAVE_LANES)
    total_groups = int(np.prod(groups))
    per_block = max(1, BLOCK_LANES // (waves_per_group * WAVE_LANES))
    registers = _registers(kernel, program)
    for first in range(0, total_groups, per_block):
        ids = np.arange(first, min(first + per_block, total_groups))
        st = _block(ids, groups, local, waves_per_group, registers, dispatch.lds_bytes)
        ctx.wave_base, ctx.block_bundles, ctx.loop_pc = first * waves_per_group, 0, None
        run_block(st, ctx, program)
        if progress is not None:
            progress(int(ids[-1]) + 1, total_groups)
    waves = total_groups * waves_per_group
    wave_groups = np.repeat(np.arange(total_groups), waves_per_group)
    streams = assemble(ctx.clauses, ctx.records, waves, wave_groups)
    return VliwRun(outputs=_outputs(launch, dispatch, ctx), streams=streams, counts=dict(ctx.counts))


def _registers(kernel, program: VliwProgram) -> int:
    used = int(kernel.statistics.get("gprs_128bit", 0))
    for bundles in program.alu_clauses.values():
        for b in bundles:
            for op in b.ops:
                for o in (op.dest, *op.sources):
                    if o is not None and o.kind in ("gpr", "rel"):
                        used = max(used, o.index + 1)
    for fetches in program.fetch_clauses.values():
        for f in fetches:
            used = max(used, f.dest + 1, f.src + 1)
    for op in program.cf:
        used = max(used, op.data_gpr + 1, op.index_gpr + 1)
    return max(used, 2)


def _block(ids: np.ndarray, groups, local, waves_per_group: int, registers: int, lds_bytes: int) -> BlockState:
    lanes_per_group = waves_per_group * WAVE_LANES
    n = ids.size * lanes_per_group
    group_of_lane = np.repeat(np.arange(ids.size), lanes_per_group)
    linear = np.tile(np.arange(lanes_per_group), ids.size)
    gpr = np.zeros((registers, 4, n), dtype=np.uint32)
    lx, ly, _ = local
    gpr[0, 0], gpr[0, 1], gpr[0, 2] = linear % lx, (linear // lx) % ly, linear // (lx * ly)
    gid = ids[group_of_lane]
    gx, gy, _ = groups
    gpr[1, 0], gpr[1, 1], gpr[1, 2] = gid % gx, (gid // gx) % gy, gid // (gx * gy)
    active = linear < int(np.prod(local))
    lds = np.zeros((ids.size, max(1, -(-lds_bytes // 4))), dtype=np.uint32)
    return BlockState(lanes=n, gpr=gpr, active=active, group_of_lane=group_of_lane,
                      wave_of_lane=group_of_lane * waves_per_group + linear // WAVE_LANES, lds=lds)


def _outputs(launch: Launch, dispatch: Dispatch, ctx: Context) -> dict:
    out = {}
    for arg in launch.args:
        if isinstance(arg, BufferArg):
            alloc = dispatch.allocations[arg.name]
            raw = dispatch.pool[alloc.offset_bytes:alloc.offset_bytes + alloc.size_bytes]
            out[arg.name] = raw.view(arg.data.dtype).reshape(arg.data.shape).copy()
    for image in ctx.rats.values():
        fmt = IMAGE_FORMATS[image.arg.format]
        out[image.arg.name] = texels_from_memory(fmt, image.raw, image.arg.data.shape)
    return out
