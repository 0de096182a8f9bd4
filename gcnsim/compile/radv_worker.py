"""RADV worker: builds one compute pipeline on Mesa's null RADV device and prints its statistics as JSON.

Run as a separate process (`python radv_worker.py < request.json`) by gcnsim.compile.vulkan, so that a driver
crash or hang kills this process and not the caller. The environment selects the chip and backend:
RADV_FORCE_FAMILY=<family>, VK_ICD_FILENAMES=<radeon ICD>, RADV_DEBUG=llvm for RADV's LLVM backend.

Request (stdin, JSON): {"spirv_path", "entry", "bindings": [{"set", "binding", "type", "count"}],
"push_constant_bytes"}. Reply (stdout, JSON): {"device_name", "driver", "api_version", "executables":
[{"name", "description", "subgroup_size", "statistics": {name: number}, "representations": {name: text}}]}.
Exit 0 on success; 4 with {"error": ...} on stdout when Vulkan refuses something.
"""
from __future__ import annotations

import json
import os
import sys

# Run as a script, this folder is sys.path[0], where gcnsim's own vulkan.py would shadow the Vulkan binding; the
# repository root goes first instead, for the shared Vulkan setup (vk_common.py).
_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [os.path.dirname(os.path.dirname(_HERE))] + [p for p in sys.path
                                                            if os.path.abspath(p or os.curdir) != _HERE]

try:
    import vulkan as vk  # noqa: E402
    from vulkan import _vulkan as _vkapi  # noqa: E402

    from gcnsim.compile import vk_common as vkc  # noqa: E402
except (ImportError, OSError) as _missing:   # OSError: the binding found no libvulkan.so.1
    print(json.dumps({"error": f"python Vulkan binding unusable ({_missing}): install the PyPI package vulkan "
                               f"into the venv and the Debian packages libvulkan1 mesa-vulkan-drivers"}))
    sys.exit(4)

EXT_EXEC_PROPS = "VK_KHR_pipeline_executable_properties"
WorkerError = vkc.WorkerError


def _create_device(phys):
    feature = vk.VkPhysicalDevicePipelineExecutablePropertiesFeaturesKHR(pipelineExecutableInfo=vk.VK_TRUE)
    return vkc.create_device(phys, vkc.compute_family(phys), (EXT_EXEC_PROPS,), feature)


def _pipeline(device, code: bytes, request: dict):
    layouts = vkc.set_layouts(device, request.get("bindings", []), "RADV")
    layout = vkc.pipeline_layout(device, layouts, int(request.get("push_constant_bytes", 0)))
    flags = (vk.VK_PIPELINE_CREATE_CAPTURE_STATISTICS_BIT_KHR
             | vk.VK_PIPELINE_CREATE_CAPTURE_INTERNAL_REPRESENTATIONS_BIT_KHR)
    return vkc.compute_pipeline(device, code, request.get("entry", "main"), layout, flags)


def _stat_value(stat):
    fmt, value = stat.format, stat.value
    if fmt == vk.VK_PIPELINE_EXECUTABLE_STATISTIC_FORMAT_BOOL32_KHR:
        return int(value.b32)
    if fmt == vk.VK_PIPELINE_EXECUTABLE_STATISTIC_FORMAT_INT64_KHR:
        return int(value.i64)
    if fmt == vk.VK_PIPELINE_EXECUTABLE_STATISTIC_FORMAT_UINT64_KHR:
        return int(value.u64)
    return float(value.f64)


def _representations(device, raw_fn, exec_info) -> dict[str, str]:
    """vkGetPipelineExecutableInternalRepresentationsKHR with the full two-call idiom (the binding's wrapper
    never fills pData): count, then sizes, then the data itself."""
    ffi = vk.ffi
    count = ffi.new("uint32_t*")
    _check(_vkapi._callApi(raw_fn, device, exec_info, count, ffi.NULL), "internal representation count")
    reps = ffi.new("VkPipelineExecutableInternalRepresentationKHR[]", count[0])
    for i in range(count[0]):
        reps[i].sType = vk.VK_STRUCTURE_TYPE_PIPELINE_EXECUTABLE_INTERNAL_REPRESENTATION_KHR
    _check(_vkapi._callApi(raw_fn, device, exec_info, count, reps), "internal representation sizes")
    buffers = []
    for i in range(count[0]):
        buf = ffi.new("char[]", max(int(reps[i].dataSize), 1))
        buffers.append(buf)
        reps[i].pData = buf
    _check(_vkapi._callApi(raw_fn, device, exec_info, count, reps), "internal representation data")
    out = {}
    for i in range(count[0]):
        size = int(reps[i].dataSize)
        data = ffi.buffer(buffers[i], size)[:] if size else b""
        out[ffi.string(reps[i].name).decode()] = data.rstrip(b"\0").decode("utf-8", "replace")
    return out


def _check(result: int, step: str) -> None:
    if result not in (vk.VK_SUCCESS, vk.VK_INCOMPLETE):
        raise WorkerError(f"{step} failed with VkResult {result}")


def _executables(device, pipeline) -> list[dict]:
    props_fn = vk.vkGetDeviceProcAddr(device, "vkGetPipelineExecutablePropertiesKHR")
    stats_fn = vk.vkGetDeviceProcAddr(device, "vkGetPipelineExecutableStatisticsKHR")
    raw = vk.lib.vkGetDeviceProcAddr(device, b"vkGetPipelineExecutableInternalRepresentationsKHR")
    if raw == vk.ffi.NULL:
        raise WorkerError("vkGetPipelineExecutableInternalRepresentationsKHR not exported")
    reps_fn = vk.ffi.cast("PFN_vkGetPipelineExecutableInternalRepresentationsKHR", raw)
    info = vk.VkPipelineInfoKHR(pipeline=pipeline)
    result = []
    for index, prop in enumerate(props_fn(device, info)):
        exec_info = vk.VkPipelineExecutableInfoKHR(pipeline=pipeline, executableIndex=index)
        stats = {vkc.text(s.name): _stat_value(s) for s in stats_fn(device, exec_info)}
        result.append({"name": vkc.text(prop.name), "description": vkc.text(prop.description),
                       "subgroup_size": int(prop.subgroupSize), "statistics": stats,
                       "representations": _representations(device, reps_fn, exec_info)})
    return result


def run(request: dict) -> dict:
    with open(request["spirv_path"], "rb") as f:
        code = f.read()
    instance = vkc.create_instance()
    phys = vkc.pick_device(instance, EXT_EXEC_PROPS, "is the RADV ICD installed and RADV_FORCE_FAMILY valid?")
    props = vk.vkGetPhysicalDeviceProperties(phys)
    device = _create_device(phys)
    pipeline = _pipeline(device, code, request)
    return {"device_name": vkc.text(props.deviceName),
            "api_version": props.apiVersion,
            "driver_version": props.driverVersion,
            "executables": _executables(device, pipeline)}


if __name__ == "__main__":
    sys.exit(vkc.serve(run))
