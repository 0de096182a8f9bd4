"""Vulkan setup shared by the two driver workers, each run as a child process with its own ICD: RADV's null device
(gcnsim/compile/radv_worker.py: compile, statistics, ISA) and lavapipe (gcnsim/lavapipe_worker.py: the functional
reference). One place for the descriptor types of the reflection, instance and device creation, descriptor-set
layouts, the pipeline layout with its push-constant range, the compute pipeline and the workers' JSON protocol.

Only the workers import this module (it imports the PyPI `vulkan` binding, which loads libvulkan): a worker is
started as `python <worker>.py` and puts the repository root on sys.path itself (`worker_path_setup`)."""
from __future__ import annotations

import json
import os
import sys

import vulkan as vk

# reflection type (gcnsim.compile.reflection) -> Vulkan descriptor type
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
API_VERSION = vk.VK_MAKE_VERSION(1, 1, 0)


class WorkerError(Exception):
    """Vulkan refused a step; the message names the step."""


def text(value) -> str:
    """A C string of a Vulkan struct (device name, statistic name ...) as Python text."""
    return vk.ffi.string(value).decode("utf-8", "replace") if isinstance(value, vk.ffi.CData) else str(value)


def create_instance():
    app = vk.VkApplicationInfo(pApplicationName="gcnsim", applicationVersion=1, pEngineName="gcnsim",
                               engineVersion=1, apiVersion=API_VERSION)
    info = vk.VkInstanceCreateInfo(pApplicationInfo=app, enabledExtensionCount=0, ppEnabledExtensionNames=None,
                                   enabledLayerCount=0, ppEnabledLayerNames=None)
    return vk.vkCreateInstance(info, None)


def pick_device(instance, extension: str | None, missing: str):
    """The first physical device (offering `extension`, when given); `missing` says what to install if none."""
    devices = vk.vkEnumeratePhysicalDevices(instance)
    if not devices:
        raise WorkerError(f"no Vulkan physical device ({missing})")
    for phys in devices:
        names = {text(e.extensionName) for e in vk.vkEnumerateDeviceExtensionProperties(phys, None)}
        if extension is None or extension in names:
            return phys
    raise WorkerError(f"no device offers {extension}")


def compute_family(phys) -> int:
    families = vk.vkGetPhysicalDeviceQueueFamilyProperties(phys)
    return next((i for i, f in enumerate(families) if f.queueFlags & vk.VK_QUEUE_COMPUTE_BIT), 0)


def create_device(phys, family: int, extensions: tuple[str, ...] = (), features=None):
    """A logical device with one queue of `family`; `features`: a feature struct chained as pNext."""
    queue = vk.VkDeviceQueueCreateInfo(queueFamilyIndex=family, queueCount=1, pQueuePriorities=[1.0])
    info = vk.VkDeviceCreateInfo(pNext=features, queueCreateInfoCount=1,
                                 pQueueCreateInfos=[queue], enabledExtensionCount=len(extensions),
                                 ppEnabledExtensionNames=list(extensions) or None, enabledLayerCount=0,
                                 ppEnabledLayerNames=None, pEnabledFeatures=None)
    return vk.vkCreateDevice(phys, info, None)


def set_layouts(device, bindings: list[dict], driver: str) -> list:
    """One descriptor set layout per set index 0..max (empty sets in between), matching the shader's reflected
    bindings [{"set", "binding", "type", "count"}]."""
    by_set: dict[int, list] = {}
    for b in bindings:
        if b["type"] not in DESCRIPTOR_TYPES:
            raise WorkerError(f"descriptor type {b['type']!r} is not supported by gcnsim's {driver} worker")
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


def pipeline_layout(device, layouts: list, push_constant_bytes: int):
    ranges = [vk.VkPushConstantRange(stageFlags=vk.VK_SHADER_STAGE_COMPUTE_BIT, offset=0, size=push_constant_bytes)]
    return vk.vkCreatePipelineLayout(device, vk.VkPipelineLayoutCreateInfo(
        setLayoutCount=len(layouts), pSetLayouts=layouts or None,
        pushConstantRangeCount=1 if push_constant_bytes else 0,
        pPushConstantRanges=ranges if push_constant_bytes else None), None)


def compute_pipeline(device, code: bytes, entry: str, layout, flags: int = 0):
    module = vk.vkCreateShaderModule(device, vk.VkShaderModuleCreateInfo(codeSize=len(code), pCode=code), None)
    stage = vk.VkPipelineShaderStageCreateInfo(stage=vk.VK_SHADER_STAGE_COMPUTE_BIT, module=module, pName=entry,
                                               pSpecializationInfo=None)
    info = vk.VkComputePipelineCreateInfo(flags=flags, stage=stage, layout=layout, basePipelineHandle=None,
                                          basePipelineIndex=-1)
    return vk.vkCreateComputePipelines(device, None, 1, [info], None)[0]


def serve(run) -> int:
    """The workers' protocol: a JSON request on stdin, `run(request)`'s JSON reply on stdout (exit 0), or one
    {"error"} line naming the refused step (exit 4; GCNSIM_DEBUG=1 adds the traceback on stderr)."""
    try:
        reply = run(json.load(sys.stdin))
    except Exception as exc:  # noqa: BLE001 - everything becomes one JSON error line for the parent
        if os.environ.get("GCNSIM_DEBUG"):
            import traceback
            traceback.print_exc()
        print(json.dumps({"error": f"{type(exc).__name__}: {exc}"}))
        return 4
    print(json.dumps(reply))
    return 0
