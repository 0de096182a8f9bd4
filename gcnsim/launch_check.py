"""A Launch checked against the compiled kernel before anything runs: the group size against
reqd_work_group_size (OpenCL's attribute, a GLSL/HLSL shader's local_size/numthreads), and the arguments against
the kernel's metadata (OpenCL C: count, kind, scalar types, buffer element sizes; GLSL/HLSL: descriptors and
push constants, gcnsim.shader_launch). Every error names the argument and exits 2."""
from __future__ import annotations

import numpy as np

from gcnsim.errors import BadInput
from gcnsim.launch import IMAGE_ACCESS, BufferArg, ImageArg, Launch, LocalArg, SamplerArg, ScalarArg
from gcnsim.launchfile import OPENCL_NAMES, VECTOR_WIDTHS

# clang's value_kind -> the launch argument record (its `kind` is the launch file's `type`)
KINDS = {"global_buffer": BufferArg, "dynamic_shared_pointer": LocalArg, "by_value": ScalarArg, "image": ImageArg,
         "sampler": SamplerArg}


def check_launch(kernel, launch: Launch, where: str) -> None:
    _check_group_size(kernel, launch, where)
    from gcnsim.shader_fields import resolve_fields
    launch = resolve_fields(kernel, launch, where)          # blocks given by member: packed and checked
    if kernel.radv_abi:
        from gcnsim.shader_launch import bind_buffers, push_constant_block
        bind_buffers(kernel, launch, where)
        push_constant_block(kernel, launch, where)
        return
    meta = list(kernel.kernel_args)
    if not meta:
        return
    if len(meta) != len(launch.args):
        names = ", ".join(f"{m.get('type', '?')} {m.get('name', '?')}" for m in meta)
        raise BadInput(f"{where}: kernel {kernel.name} takes {len(meta)} arguments ({names}); the launch gives "
                       f"{len(launch.args)}")
    for index, (m, arg) in enumerate(zip(meta, launch.args)):
        _check_arg(kernel, index, m, arg, where)


def _check_group_size(kernel, launch: Launch, where: str) -> None:
    required = kernel.reqd_work_group_size
    local = tuple(launch.local_size) + (1,) * (3 - len(launch.local_size))
    if required and tuple(required) != local:
        what = "layout(local_size_*)/[numthreads]" if kernel.language != "opencl" else "reqd_work_group_size"
        raise BadInput(f"{where}: field 'local': {list(launch.local_size)} but kernel {kernel.name} requires a group "
                       f"of {'x'.join(str(v) for v in required)} ({what}); set local = {list(required)}")


def _label(index: int, m, arg) -> str:
    return f"args[{index}] ({arg.name}, the kernel's {m.get('type', '?')} {m.get('name', '?')})"


def _check_arg(kernel, index: int, m, arg, where: str) -> None:
    record = KINDS.get(str(m.get("value_kind", "")))
    if record is None:
        return
    if not isinstance(arg, record):
        raise BadInput(f"{where}: {_label(index, m, arg)}: the launch gives a {_kind_of(arg)}; this argument needs "
                       f"type = \"{record.kind}\"")
    if isinstance(arg, ScalarArg):
        _check_scalar(index, m, arg, where)
    elif isinstance(arg, BufferArg):
        element = _element_bytes(str(m.get("type", "")))
        if element and arg.data.nbytes % element:
            raise BadInput(f"{where}: {_label(index, m, arg)}: {arg.data.nbytes} bytes is not a whole number of "
                           f"{element}-byte elements")
    elif isinstance(arg, ImageArg):
        dims = 3 if "3d" in str(m.get("type", "")) else 2
        if arg.dims != dims:
            raise BadInput(f"{where}: {_label(index, m, arg)}: a {arg.dims}-D image for a {dims}-D image argument "
                           f"(give depth > 1 for image3d_t, none for image2d_t)")
        access = str(m.get("access", ImageArg.access))
        if access in IMAGE_ACCESS and arg.access != access:
            raise BadInput(f"{where}: {_label(index, m, arg)} field 'access': {arg.access}, the kernel declares it "
                           f"{access}")


def _kind_of(arg) -> str:
    return getattr(arg, "kind", type(arg).__name__)


def _opencl_type(name: str) -> tuple[np.dtype, int] | None:
    """"float4" -> (float32, 4), "uint" -> (uint32, 1); None for types this does not spell (structs ...)."""
    name = name.replace("unsigned ", "u").strip()
    base = name.rstrip("0123456789")
    width = int(name[len(base):] or 1)
    dtype = OPENCL_NAMES.get(base)
    if dtype is None or (width != 1 and width not in VECTOR_WIDTHS):
        return None
    return np.dtype(dtype), width


def _element_bytes(pointer_type: str) -> int:
    spelled = _opencl_type(pointer_type.rstrip("*").strip())
    if spelled is None:
        return 0
    dtype, width = spelled
    return dtype.itemsize * (4 if width == 3 else width)


def _check_scalar(index: int, m, arg: ScalarArg, where: str) -> None:
    spelled = _opencl_type(str(m.get("type", "")))
    if spelled is None:
        return
    dtype, width = spelled
    value = np.asarray(arg.value)
    if value.dtype != dtype or value.size != width:
        given = value.dtype.name + (f"x{value.size}" if value.size > 1 else "")
        wanted = dtype.name + (f"x{width}" if width > 1 else "")
        raise BadInput(f"{where}: {_label(index, m, arg)} field 'dtype': the launch gives {given}, the kernel "
                       f"takes {m.get('type')}: use dtype = \"{m.get('type')}\" ({wanted})")
