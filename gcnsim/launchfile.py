"""Launch files (TOML, docs/launch-files.md) -> gcnsim.launch.Launch.

    kernel = "copy"
    global = [1024]          # work-items per dimension, each a multiple of local
    local = [64]
    [[args]]
    name = "src"             # optional; defaults to arg<index>
    type = "buffer"          # buffer | scalar | local | image | sampler
    dtype = "float32"
    count = 1024
    init = "random"          # zeros | ones | ramp | random (seed) | file (path to a .npy, relative to this file)
    seed = 7

Every error names the file, the argument (index and name) and the field, and says what to do."""
from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from gcnsim.errors import BadInput
from gcnsim.isa.image_formats import IMAGE_FORMATS
from gcnsim.launch import (ADDRESSING_MODES, ARG_TYPES, FILTER_MODES, IMAGE_ACCESS, SCALAR_DTYPES, BufferArg,
                           ImageArg, Launch, LocalArg, SamplerArg, ScalarArg)

DTYPES = {name: np.dtype(name) for name in SCALAR_DTYPES}
VECTOR_WIDTHS = (2, 3, 4, 8, 16)
OPENCL_NAMES = {"char": "int8", "uchar": "uint8", "short": "int16", "ushort": "uint16", "int": "int32",
                "uint": "uint32", "long": "int64", "ulong": "uint64", "half": "float16", "float": "float32",
                "double": "float64"}
INITS = ("zeros", "ones", "ramp", "random", "file")


class _Where:
    """Names the place of an error: file, argument index and name, field."""

    def __init__(self, path: Path, index: int | None = None, name: str = ""):
        self.path, self.index, self.name = path, index, name

    def fail(self, field: str, message: str) -> BadInput:
        arg = f" args[{self.index}] ({self.name})" if self.index is not None else ""
        return BadInput(f"{self.path}:{arg} field '{field}': {message}")


def load_launch(path: str | Path) -> Launch:
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise BadInput(f"{path}: no such launch file") from None
    except tomllib.TOMLDecodeError as err:
        raise BadInput(f"{path}: not valid TOML ({err})") from None
    return parse_launch(doc, path)


def launch_defines(path: str | Path) -> dict[str, object]:
    """The optional `defines = { NAME = VALUE }` table of a launch file (preprocessor defines for its kernel)."""
    doc = tomllib.loads(Path(path).read_text())
    defines = doc.get("defines", {})
    if not isinstance(defines, dict) or not all(isinstance(v, (str, int, float, bool)) for v in defines.values()):
        raise _Where(Path(path)).fail("defines", "must be a table of NAME = value, e.g. defines = { READS = 4 }")
    return {str(k): (None if v is True else v) for k, v in defines.items()}


def parse_launch(doc: dict[str, Any], path: Path = Path("<launch>")) -> Launch:
    top = _Where(path)
    kernel = doc.get("kernel")
    if not isinstance(kernel, str) or not kernel:
        raise top.fail("kernel", "missing or not a string; give the kernel's name, e.g. kernel = \"copy\"")
    global_size = _sizes(doc, "global", top)
    local_size = _sizes(doc, "local", top)
    if len(global_size) != len(local_size):
        raise top.fail("local", f"has {len(local_size)} dimensions but global has {len(global_size)}")
    for g, l in zip(global_size, local_size):
        if g % l:
            raise top.fail("global", f"{list(global_size)} is not a multiple of local {list(local_size)} in every "
                                     f"dimension (OpenCL's convention: global counts work-items)")
    unknown = set(doc) - {"kernel", "global", "local", "args", "description", "defines", "source"}
    if unknown:
        raise top.fail(sorted(unknown)[0], "unknown top-level field; expected kernel, global, local, [[args]]")
    raw_args = doc.get("args", [])
    if not isinstance(raw_args, list):
        raise top.fail("args", "must be an array of tables ([[args]])")
    args = tuple(_arg(raw, i, path) for i, raw in enumerate(raw_args))
    return Launch(kernel=kernel, global_size=global_size, local_size=local_size, args=args)


def _sizes(doc, field: str, where: _Where) -> tuple[int, ...]:
    value = doc.get(field)
    if isinstance(value, int):
        value = [value]
    if not isinstance(value, list) or not 1 <= len(value) <= 3 or \
            not all(isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in value):
        raise where.fail(field, "must be 1 to 3 positive integers, e.g. [1024] or [64, 64]")
    return tuple(value)


def _arg(raw: Any, index: int, path: Path):
    if not isinstance(raw, dict):
        raise _Where(path, index, "?").fail("args", "each [[args]] entry must be a table")
    name = raw.get("name", f"arg{index}")
    where = _Where(path, index, name)
    if not isinstance(name, str) or not name:
        raise where.fail("name", "must be a non-empty string")
    kind = raw.get("type")
    if kind not in ARG_TYPES:
        raise where.fail("type", f"{kind!r} is not one of {', '.join(ARG_TYPES)}")
    builder = {BufferArg.kind: _buffer, ScalarArg.kind: _scalar, LocalArg.kind: _local, ImageArg.kind: _image,
               SamplerArg.kind: _sampler}[kind]
    return builder(raw, name, where, path.parent)


def _dtype(raw, where: _Where) -> np.dtype:
    name = raw.get("dtype")
    if name not in DTYPES:
        raise where.fail("dtype", f"{name!r} is not one of {', '.join(DTYPES)}")
    return DTYPES[name]


def _count(raw, where: _Where) -> int:
    count = raw.get("count")
    if not isinstance(count, int) or isinstance(count, bool) or count <= 0:
        raise where.fail("count", "must be a positive integer (elements of dtype)")
    return count


def _buffer(raw, name, where, base_dir) -> BufferArg:
    fields = _fields(raw, where)
    if fields:
        data = np.zeros(0, np.uint32)                     # packed against the shader's block before anything runs
    else:
        dtype = _dtype(raw, where)
        count = _count(raw, where)
        data = init_data(raw, where, base_dir, dtype, count)
    placement = raw.get("placement", "main")
    if not isinstance(placement, str):
        raise where.fail("placement", "must be a string such as \"main\" or \"esram\"")
    return BufferArg(name=name, data=data, placement=placement, read_only=bool(raw.get("read_only", False)),
                     fields=fields, **_binding(raw, where))


def _flatten(value) -> list:
    return [v for item in value for v in _flatten(item)] if isinstance(value, list) else [value]


def _fields(raw, where: _Where) -> tuple:
    """`fields = { inv_size = [0.03125, 0.03125], width = 32 }`: a GLSL/HLSL block by member name (numbers, or
    lists of them, nested lists flattened: vectors, matrices column by column, arrays element by element)."""
    table = raw.get("fields")
    if table is None:
        return ()
    if not isinstance(table, dict) or not table:
        raise where.fail("fields", "must be a table of member = value, e.g. fields = { scale = 2.0, size = [4, 4] }")
    clash = [k for k in ("dtype", "count", "init") if k in raw]
    if clash:
        raise where.fail(clash[0], "a buffer given by fields takes its layout from the shader's block: drop "
                                   "dtype, count and init")
    out = []
    for member, value in table.items():
        flat = _flatten(value)
        if not flat or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in flat):
            raise where.fail(f"fields.{member}", "must be a number or a list of numbers")
        out.append((str(member), tuple(flat)))
    return tuple(out)


def _binding(raw, where: _Where) -> dict:
    """GLSL/HLSL resources: `set` (default 0), `binding` (layout(set = S, binding = B)) and `index` (the element of
    a descriptor array, default 0)."""
    values = {}
    for field, name, default in (("set", "descriptor_set", 0), ("binding", "binding", None),
                                 ("index", "array_index", 0)):
        value = raw.get(field, default)
        if value is not None and (not isinstance(value, int) or isinstance(value, bool) or value < 0):
            raise where.fail(field, "must be a non-negative integer (the shader's layout(set = S, binding = B), "
                                    "index: the element of a descriptor array)")
        values[name] = value
    return values


def init_data(raw, where: _Where, base_dir: Path, dtype: np.dtype, count: int) -> np.ndarray:
    init = raw.get("init", "zeros")
    if init not in INITS:
        raise where.fail("init", f"{init!r} is not one of {', '.join(INITS)}")
    if init == "zeros":
        return np.zeros(count, dtype=dtype)
    if init == "ones":
        return np.ones(count, dtype=dtype)
    if init == "ramp":
        return np.arange(count, dtype=np.int64).astype(dtype)
    if init == "random":
        seed = raw.get("seed")
        if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
            raise where.fail("seed", "init = \"random\" needs a non-negative integer seed")
        return random_data(seed, dtype, count)
    return _file_data(raw, where, base_dir, dtype, count)


def random_data(seed: int, dtype: np.dtype, count: int) -> np.ndarray:
    """PCG64(seed) raw 64-bit words: floats are the top 24 bits x 2^-24, integers the low bits of the width."""
    words = np.random.PCG64(seed).random_raw(count).astype(np.uint64)
    if dtype.kind == "f":
        return ((words >> np.uint64(40)).astype(np.float64) * 2.0 ** -24).astype(dtype)
    bits = dtype.itemsize * 8
    low = words & np.uint64((1 << bits) - 1)
    return low.astype(np.dtype(f"u{dtype.itemsize}")).view(dtype)


def _file_data(raw, where, base_dir, dtype, count) -> np.ndarray:
    rel = raw.get("path")
    if not isinstance(rel, str):
        raise where.fail("path", "init = \"file\" needs path = \"data.npy\" (relative to the launch file)")
    file = (base_dir / rel) if not Path(rel).is_absolute() else Path(rel)
    try:
        data = np.load(file, allow_pickle=False)
    except (OSError, ValueError) as err:
        raise where.fail("path", f"cannot read {file} as a .npy array ({err})") from None
    data = np.asarray(data).reshape(-1)
    if data.size != count:
        raise where.fail("count", f"is {count} but {file} holds {data.size} elements")
    return data.astype(dtype)


def parse_vector_dtype(name: Any, where: _Where) -> tuple[np.dtype, int]:
    """"float4" -> (float32, 4); "float32" -> (float32, 1); OpenCL names (int, uint2 ...) accepted; "float16" is
    the half-precision dtype, so 16-wide vectors are written "float32x16" (any dtype x 2/3/4/8/16)."""
    if isinstance(name, str):
        if name in DTYPES:
            return DTYPES[name], 1
        base, _, count = name.partition("x")           # "float32x16": OpenCL float16 (16 floats), unambiguous
        if base in DTYPES and count.isdigit() and int(count) in VECTOR_WIDTHS:
            return DTYPES[base], int(count)
        base = name.rstrip("0123456789")
        width = name[len(base):]
        base_dtype = DTYPES.get(base) or DTYPES.get(OPENCL_NAMES.get(base, ""))
        if base_dtype is not None and (not width or int(width) in VECTOR_WIDTHS):
            return base_dtype, int(width) if width else 1
    raise where.fail("dtype", f"{name!r} is not a scalar type ({', '.join(DTYPES)}) or a vector of one "
                              f"(e.g. float4, int2)")


def _scalar(raw, name, where, base_dir) -> ScalarArg:
    dtype, width = parse_vector_dtype(raw.get("dtype"), where)
    value = raw.get("value")
    if value is None:
        raise where.fail("value", "missing; give a number, or a list for vector types")
    items = value if isinstance(value, list) else [value]
    if len(items) != width:
        raise where.fail("value", f"dtype {raw.get('dtype')} needs {width} value(s), got {len(items)}")
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in items):
        raise where.fail("value", "must be numbers")
    if dtype.kind in "iu" and not all(isinstance(v, int) for v in items):
        raise where.fail("value", f"dtype {raw.get('dtype')} needs integers")
    if dtype.kind in "iu":
        info = np.iinfo(dtype)
        if not all(info.min <= v <= info.max for v in items):
            raise where.fail("value", f"out of range for {dtype.name} [{info.min}, {info.max}]")
    array = np.array(items, dtype=dtype)
    offset = raw.get("offset")
    if offset is not None and (not isinstance(offset, int) or isinstance(offset, bool) or offset < 0 or offset % 4):
        raise where.fail("offset", "must be a byte offset in the push-constant block, a multiple of 4")
    return ScalarArg(name=name, value=array if width > 1 else array.reshape(()), offset_bytes=offset)


def _local(raw, name, where, base_dir) -> LocalArg:
    size = raw.get("bytes")
    if not isinstance(size, int) or isinstance(size, bool) or size <= 0:
        raise where.fail("bytes", "a __local argument needs bytes = N (per workgroup), N > 0")
    return LocalArg(name=name, bytes=size)


def _image(raw, name, where, base_dir) -> ImageArg:
    fmt = raw.get("format")
    if fmt not in IMAGE_FORMATS:
        raise where.fail("format", f"{fmt!r} is not one of {', '.join(IMAGE_FORMATS)}")
    channels, dtype = IMAGE_FORMATS[fmt].channels, IMAGE_FORMATS[fmt].dtype
    dims = []
    for field in ("width", "height", "depth"):
        value = raw.get(field, 1)
        if not isinstance(value, int) or isinstance(value, bool) or value <= 0:
            raise where.fail(field, "must be a positive integer")
        dims.append(value)
    width, height, depth = dims
    count = width * height * depth * channels
    data = init_data(raw, where, base_dir, dtype, count).reshape(depth, height, width, channels)
    access = raw.get("access", ImageArg.access)
    if access not in IMAGE_ACCESS:
        raise where.fail("access", f"must be {' or '.join(IMAGE_ACCESS)}")
    placement = raw.get("placement", "main")
    if not isinstance(placement, str):
        raise where.fail("placement", "must be a string such as \"main\" or \"esram\"")
    return ImageArg(name=name, data=data, format=fmt, dims=3 if "depth" in raw and depth > 1 else 2, access=access,
                    placement=placement, **_binding(raw, where))


def _sampler(raw, name, where, base_dir) -> SamplerArg:
    addressing = raw.get("addressing", SamplerArg.addressing)
    filtering = raw.get("filtering", SamplerArg.filtering)
    if addressing not in ADDRESSING_MODES:
        raise where.fail("addressing", f"must be {', '.join(ADDRESSING_MODES[:-1])} or {ADDRESSING_MODES[-1]}")
    if filtering not in FILTER_MODES:
        raise where.fail("filtering", f"must be {' or '.join(FILTER_MODES)}")
    return SamplerArg(name=name, normalized_coords=bool(raw.get("normalized_coords", SamplerArg.normalized_coords)),
                      addressing=addressing, filtering=filtering, **_binding(raw, where))
