"""Run a Launch (gcnsim.launch) functionally on PoCL, the CPU OpenCL device, through pyopencl.

One context and queue per process; built programs are cached in memory by (source text, build options).
`run_launch` returns the contents of every buffer and every written image after the kernel ran; its inputs are
never modified (they are copied to the device). Results are deterministic: PoCL's CPU device runs the same code
in the same order for the same inputs (kernels using atomics excepted).
"""
from __future__ import annotations

import functools
import re
from pathlib import Path
from typing import Iterable, Mapping

import numpy as np

from .errors import BadInput, ToolchainError
from .isa.image_formats import IMAGE_FORMATS, from_pocl, to_pocl
from .launch import BufferArg, ImageArg, Launch, LocalArg, SamplerArg, ScalarArg


def _cl():
    try:
        import pyopencl as cl
    except ImportError as err:  # pragma: no cover - the venv has it after make setup
        raise ToolchainError("PoCL", f"pyopencl is not importable ({err}); run `make setup`") from err
    return cl


@functools.lru_cache(maxsize=1)
def _context():
    """The PoCL CPU device's context and an in-order queue (one per process)."""
    cl = _cl()
    try:
        platforms = cl.get_platforms()
    except cl.Error as err:
        raise ToolchainError("PoCL", f"no OpenCL platform ({err}); install pocl-opencl-icd (`make setup`)") from err
    for platform in platforms:
        if "portable computing language" in platform.name.lower():
            devices = platform.get_devices()
            if devices:
                ctx = cl.Context(devices=devices[:1])
                return ctx, cl.CommandQueue(ctx)
    names = ", ".join(p.name for p in platforms) or "none"
    raise ToolchainError("PoCL", f"the 'Portable Computing Language' platform is missing (found: {names}); "
                                 "install pocl-opencl-icd (`make setup`)")


def device_name() -> str:
    ctx, _ = _context()
    return ctx.devices[0].name


# A relaxed build: fast math, and f32 denormals flushed as the GCN build flushes them.
FAST_MATH_OPTIONS = ("-cl-fast-relaxed-math", "-cl-denorms-are-zero")


def build_options(defines: Mapping[str, object] | None, include_dirs: Iterable[Path | str],
                  fast_math: bool = False) -> tuple[str, ...]:
    """OpenCL build options: -cl-std=CL1.2 (+ FAST_MATH_OPTIONS), then -I DIR and -D NAME[=VALUE] in a stable
    order."""
    options = ["-cl-std=CL1.2", *(FAST_MATH_OPTIONS if fast_math else ())]
    for directory in include_dirs:
        options.append(f"-I{Path(directory).resolve()}")
    for name, value in sorted((defines or {}).items()):
        options.append(f"-D{name}" if value is None or value is True else f"-D{name}={value}")
    return tuple(options)


_PROGRAMS: dict[tuple[str, tuple[str, ...]], object] = {}


def build_program(source_path: Path | str, options: tuple[str, ...]):
    """Build (or fetch the cached build of) the program in `source_path` with `options`. The source's own folder
    is searched for `#include "..."` files last, as a C compiler searches the including file's folder."""
    cl = _cl()
    path = Path(source_path)
    options = tuple(options) + (f"-I{path.parent.resolve()}",)
    try:
        text = path.read_text()
    except OSError as err:
        raise BadInput(f"{path}: cannot read the kernel source ({err.strerror})") from err
    key = (text + _included_text(text, options), options)
    if key in _PROGRAMS:
        return _PROGRAMS[key]
    ctx, _ = _context()
    try:
        program = cl.Program(ctx, text).build(options=list(options))
    except cl.RuntimeError as err:
        raise BadInput(f"{path}: OpenCL build failed on PoCL with options {' '.join(options)}:\n"
                       f"{_name_file(str(err), path)}\nfix the source (the log above gives the line)") from err
    except cl.Error as err:
        raise ToolchainError("PoCL", f"building {path}: {err}") from err
    _PROGRAMS[key] = program
    return program


def _included_text(text: str, options: tuple[str, ...]) -> str:
    """Contents of the files `#include "..."`d from the include directories, so editing a header rebuilds."""
    dirs = [Path(o[2:]) for o in options if o.startswith("-I")]
    found = []
    for name in re.findall(r'#\s*include\s*"([^"]+)"', text):
        for directory in dirs:
            candidate = directory / name
            if candidate.is_file():
                found.append(candidate.read_text())
                break
    return "\n".join(found)


def _name_file(log: str, path: Path) -> str:
    """PoCL names the main file '<source>' or 'input.cl' in its log; name the real file instead."""
    return re.sub(r"(<source>|input\.cl|\S*tempfile_\w+\.cl|/tmp/\S+?\.cl)(?=:\d+)", str(path), log)


def run_launch(source_path: Path | str, launch: Launch, *, defines: Mapping[str, object] | None = None,
               include_dirs: Iterable[Path | str] = (), fast_math: bool = False) -> dict[str, np.ndarray]:
    """Run `launch` on PoCL; return {arg name: contents after the run} for every buffer (1-D, its dtype) and every
    written image (shape (depth, height, width, channels))."""
    cl = _cl()
    program = build_program(source_path, build_options(defines, include_dirs, fast_math))
    ctx, queue = _context()
    kernel = _kernel(program, launch.kernel, source_path)
    _check_sizes(launch, source_path)
    device_args, readbacks = [], []
    for arg in launch.args:
        device_arg = _device_arg(cl, ctx, arg, launch.kernel)
        device_args.append(device_arg)
        if isinstance(arg, BufferArg) or (isinstance(arg, ImageArg) and arg.access != "read_only"):
            readbacks.append((arg, device_arg))
    try:
        kernel.set_args(*device_args)
        cl.enqueue_nd_range_kernel(queue, kernel, launch.global_size, launch.local_size)
        results = {arg.name: _read_back(cl, queue, arg, mem) for arg, mem in readbacks}
        queue.finish()
    except cl.LogicError as err:
        raise BadInput(f"{source_path}: kernel {launch.kernel}: the launch does not match the kernel ({err}); "
                       "check the argument list and sizes") from err
    except cl.Error as err:
        raise ToolchainError("PoCL", f"running {launch.kernel} from {source_path}: {err}") from err
    return results


def _kernel(program, name: str, source_path):
    cl = _cl()
    try:
        return cl.Kernel(program, name)
    except cl.Error as err:
        names = ", ".join(k.function_name for k in program.all_kernels())
        raise BadInput(f"{source_path}: no kernel '{name}' (kernels: {names})") from err


def _check_sizes(launch: Launch, source_path) -> None:
    launch.check_grid(str(source_path))


def _device_arg(cl, ctx, arg, kernel_name: str):
    mf = cl.mem_flags
    if isinstance(arg, BufferArg):
        data = np.ascontiguousarray(arg.data).copy()
        if data.nbytes == 0:
            raise BadInput(f"kernel {kernel_name}: buffer '{arg.name}' is empty")
        flags = (mf.READ_ONLY if arg.read_only else mf.READ_WRITE) | mf.COPY_HOST_PTR
        return cl.Buffer(ctx, flags, hostbuf=data)
    if isinstance(arg, ScalarArg):
        value = np.asarray(arg.value)
        if value.ndim == 1 and value.shape[0] == 3:  # a 3-vector occupies 4 slots in OpenCL
            value = np.concatenate([value, np.zeros(1, value.dtype)])
        return value if value.ndim else value.dtype.type(value)
    if isinstance(arg, LocalArg):
        return cl.LocalMemory(int(arg.bytes))
    if isinstance(arg, ImageArg):
        return _image(cl, ctx, arg, kernel_name)
    if isinstance(arg, SamplerArg):
        return cl.Sampler(ctx, bool(arg.normalized_coords),
                          getattr(cl.addressing_mode, arg.addressing.upper()),   # launch.ADDRESSING_MODES are
                          getattr(cl.filter_mode, arg.filtering.upper()))        # OpenCL's names in lower case
    raise BadInput(f"kernel {kernel_name}: argument {arg!r} is not a launch argument record")


def _image(cl, ctx, arg: ImageArg, kernel_name: str):
    if arg.format not in IMAGE_FORMATS:
        raise BadInput(f"kernel {kernel_name}: image '{arg.name}' has format '{arg.format}'; PoCL supports "
                       f"{', '.join(IMAGE_FORMATS)}")
    real = IMAGE_FORMATS[arg.format]
    data = np.asarray(arg.data)
    if data.ndim != 4 or data.shape[3] != real.channels or (arg.dims == 2 and data.shape[0] != 1):
        raise BadInput(f"kernel {kernel_name}: image '{arg.name}' ({arg.format}, {arg.dims}-D) needs data of shape "
                       f"(depth, height, width, {real.channels}), got {data.shape}")
    spec, data = to_pocl(real, data)      # a format PoCL cannot create binds its nearest exact one (image_formats)
    data = np.ascontiguousarray(data, dtype=spec.dtype)
    order, ctype = spec.cl_channel_order, spec.cl_channel_type
    fmt = cl.ImageFormat(getattr(cl.channel_order, order), getattr(cl.channel_type, ctype))
    depth, height, width = data.shape[:3]
    shape = (width, height) if arg.dims == 2 else (width, height, depth)
    mf = cl.mem_flags
    access = {"read_only": mf.READ_ONLY, "write_only": mf.WRITE_ONLY}.get(arg.access, mf.READ_WRITE)
    kind = cl.mem_object_type.IMAGE2D if arg.dims == 2 else cl.mem_object_type.IMAGE3D
    supported = {(f.channel_order, f.channel_data_type) for f in cl.get_supported_image_formats(ctx, access, kind)}
    if (fmt.channel_order, fmt.channel_data_type) not in supported:
        usable = [name for name, f in IMAGE_FORMATS.items() if f.pocl_format is None
                  and (getattr(cl.channel_order, f.cl_channel_order), getattr(cl.channel_type, f.cl_channel_type))
                  in supported]
        bound = f"bound as {spec.name}: " if spec is not real else ""
        raise BadInput(f"kernel {kernel_name}: image '{arg.name}' is {arg.format} ({bound}CL_{order}, CL_{ctype}), "
                       f"which this PoCL device cannot create ({arg.dims}-D, {arg.access}); it supports "
                       f"{', '.join(usable)} of gcnsim's formats. The emulator runs {arg.format}: simulate without "
                       f"--check")
    return cl.create_image(ctx, access | mf.COPY_HOST_PTR, fmt, shape=shape, hostbuf=data.copy())


def _read_back(cl, queue, arg, mem) -> np.ndarray:
    if isinstance(arg, BufferArg):
        out = np.empty(arg.data.size, dtype=arg.data.dtype)
        cl.enqueue_copy(queue, out, mem)
        return out
    real = IMAGE_FORMATS[arg.format]
    bound = IMAGE_FORMATS[real.pocl_format] if real.pocl_format else real
    out = np.empty(arg.data.shape[:3] + (bound.channels,), dtype=bound.dtype)
    depth, height, width = out.shape[:3]
    region = (width, height, depth) if arg.dims == 3 else (width, height)
    origin = (0, 0, 0) if arg.dims == 3 else (0, 0)
    cl.enqueue_copy(queue, out, mem, origin=origin, region=region)
    return from_pocl(real, out)           # rounded as the real format's store rounds
