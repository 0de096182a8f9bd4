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

# Run as a script, this folder is sys.path[0], where gcnsim's own vulkan.py would shadow the Vulkan binding.
_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _HERE]

try:
    import vulkan as vk  # noqa: E402
    from vulkan import _vulkan as _vkapi  # noqa: E402
except (ImportError, OSError) as _missing:   # OSError: the binding found no libvulkan.so.1
    print(json.dumps({"error": f"python Vulkan binding unusable ({_missing}): install the PyPI package vulkan "
                               f"into the venv and the Debian packages libvulkan1 mesa-vulkan-drivers"}))
    sys.exit(4)

EXT_EXEC_PROPS = "VK_KHR_pipeline_executable_properties"

# reflection type (vulkan.py) -> Vulkan descriptor type
DESCRIPTOR_TYPES = {
    "uniform_buffer": vk.VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER,
    "storage_buffer": vk.VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
    "sampled_image": vk.VK_DESCRIPTOR_TYPE_SAMPLED_IMAGE,
    "sampler": vk.VK_DESCRIPTOR_TYPE_SAMPLER,
    "combined_image_sampler": vk.VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER,
    "storage_image": vk.VK_DESCRIPTOR_TYPE_STORAGE_IMAGE,
    "uniform_texel_buffer": vk.VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER,
    "storage_texel_buffer": vk.VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER,
}


class WorkerError(Exception):
    """Vulkan refused a step; the message names the step."""


def _text(value) -> str:
    return vk.ffi.string(value).decode("utf-8", "replace") if isinstance(value, vk.ffi.CData) else str(value)


def _create_instance():
    app = vk.VkApplicationInfo(pApplicationName="gcnsim", applicationVersion=1, pEngineName="gcnsim",
                               engineVersion=1, apiVersion=vk.VK_MAKE_VERSION(1, 1, 0))
    info = vk.VkInstanceCreateInfo(pApplicationInfo=app, enabledExtensionCount=0, ppEnabledExtensionNames=None,
                                   enabledLayerCount=0, ppEnabledLayerNames=None)
    return vk.vkCreateInstance(info, None)


def _pick_device(instance):
    devices = vk.vkEnumeratePhysicalDevices(instance)
    if not devices:
        raise WorkerError("no Vulkan physical device (is the RADV ICD installed and RADV_FORCE_FAMILY valid?)")
    for phys in devices:
        names = {_text(e.extensionName) for e in vk.vkEnumerateDeviceExtensionProperties(phys, None)}
        if EXT_EXEC_PROPS in names:
            return phys
    raise WorkerError(f"no device offers {EXT_EXEC_PROPS}")


def _create_device(phys):
    families = vk.vkGetPhysicalDeviceQueueFamilyProperties(phys)
    index = next((i for i, f in enumerate(families) if f.queueFlags & vk.VK_QUEUE_COMPUTE_BIT), 0)
    queue = vk.VkDeviceQueueCreateInfo(queueFamilyIndex=index, queueCount=1, pQueuePriorities=[1.0])
    feature = vk.VkPhysicalDevicePipelineExecutablePropertiesFeaturesKHR(pipelineExecutableInfo=vk.VK_TRUE)
    info = vk.VkDeviceCreateInfo(pNext=feature, queueCreateInfoCount=1, pQueueCreateInfos=[queue],
                                 enabledExtensionCount=1, ppEnabledExtensionNames=[EXT_EXEC_PROPS],
                                 enabledLayerCount=0, ppEnabledLayerNames=None, pEnabledFeatures=None)
    return vk.vkCreateDevice(phys, info, None)


def _set_layouts(device, bindings: list[dict]):
    """One descriptor set layout per set index 0..max, matching the shader's reflected bindings."""
    by_set: dict[int, list] = {}
    for b in bindings:
        if b["type"] not in DESCRIPTOR_TYPES:
            raise WorkerError(f"unsupported descriptor type {b['type']!r}")
        by_set.setdefault(int(b["set"]), []).append(vk.VkDescriptorSetLayoutBinding(
            binding=int(b["binding"]), descriptorType=DESCRIPTOR_TYPES[b["type"]],
            descriptorCount=int(b.get("count", 1)), stageFlags=vk.VK_SHADER_STAGE_COMPUTE_BIT,
            pImmutableSamplers=None))
    layouts = []
    for set_index in range(max(by_set) + 1 if by_set else 0):
        entries = by_set.get(set_index, [])
        info = vk.VkDescriptorSetLayoutCreateInfo(bindingCount=len(entries), pBindings=entries or None)
        layouts.append(vk.vkCreateDescriptorSetLayout(device, info, None))
    return layouts


def _pipeline(device, code: bytes, request: dict):
    module = vk.vkCreateShaderModule(device, vk.VkShaderModuleCreateInfo(codeSize=len(code), pCode=code), None)
    layouts = _set_layouts(device, request.get("bindings", []))
    push_bytes = int(request.get("push_constant_bytes", 0))
    ranges = [vk.VkPushConstantRange(stageFlags=vk.VK_SHADER_STAGE_COMPUTE_BIT, offset=0, size=push_bytes)]
    layout = vk.vkCreatePipelineLayout(device, vk.VkPipelineLayoutCreateInfo(
        setLayoutCount=len(layouts), pSetLayouts=layouts or None,
        pushConstantRangeCount=1 if push_bytes else 0, pPushConstantRanges=ranges if push_bytes else None), None)
    stage = vk.VkPipelineShaderStageCreateInfo(stage=vk.VK_SHADER_STAGE_COMPUTE_BIT, module=module,
                                               pName=request.get("entry", "main"), pSpecializationInfo=None)
    flags = (vk.VK_PIPELINE_CREATE_CAPTURE_STATISTICS_BIT_KHR
             | vk.VK_PIPELINE_CREATE_CAPTURE_INTERNAL_REPRESENTATIONS_BIT_KHR)
    info = vk.VkComputePipelineCreateInfo(flags=flags, stage=stage, layout=layout,
                                          basePipelineHandle=None, basePipelineIndex=-1)
    return vk.vkCreateComputePipelines(device, None, 1, [info], None)[0]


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
        stats = {_text(s.name): _stat_value(s) for s in stats_fn(device, exec_info)}
        result.append({"name": _text(prop.name), "description": _text(prop.description),
                       "subgroup_size": int(prop.subgroupSize), "statistics": stats,
                       "representations": _representations(device, reps_fn, exec_info)})
    return result


def run(request: dict) -> dict:
    with open(request["spirv_path"], "rb") as f:
        code = f.read()
    instance = _create_instance()
    phys = _pick_device(instance)
    props = vk.vkGetPhysicalDeviceProperties(phys)
    device = _create_device(phys)
    pipeline = _pipeline(device, code, request)
    return {"device_name": _text(props.deviceName),
            "api_version": props.apiVersion,
            "driver_version": props.driverVersion,
            "executables": _executables(device, pipeline)}


def main() -> int:
    try:
        reply = run(json.load(sys.stdin))
    except Exception as exc:  # noqa: BLE001 - everything becomes one JSON error line for the parent
        print(json.dumps({"error": f"{type(exc).__name__}: {exc}"}))
        return 4
    print(json.dumps(reply))
    return 0


if __name__ == "__main__":
    sys.exit(main())
