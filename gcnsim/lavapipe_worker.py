"""lavapipe worker: runs one compute dispatch of a SPIR-V shader on Mesa's CPU Vulkan driver and writes the
final buffer contents back. Run as a child process by gcnsim.lavapipe (a driver crash kills this process only).

Environment: VK_ICD_FILENAMES=<lvp_icd.x86_64.json>. Request (stdin, JSON): {"spirv_path", "entry",
"layout": [{"set", "binding", "type", "count"}] (every binding the shader declares), "buffers": [{"name", "set",
"binding", "type", "path" (a .npy file, rewritten in place with the final contents)}], "push_constants_hex",
"push_constant_bytes", "groups": [x, y, z]}. Reply (stdout, JSON): {"device_name", "driver_version"} or
{"error"} with exit 4.
"""
from __future__ import annotations

import json
import os
import sys

# Run as a script, this folder is sys.path[0]; the repository root goes first instead, for the Vulkan setup shared
# with RADV's worker (gcnsim/compile/vk_common.py).
_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [os.path.dirname(_HERE)] + [p for p in sys.path if os.path.abspath(p or os.curdir) != _HERE]

try:
    import numpy as np  # noqa: E402
    import vulkan as vk  # noqa: E402

    from gcnsim.compile import vk_common as vkc  # noqa: E402
except (ImportError, OSError) as _missing:
    print(json.dumps({"error": f"python Vulkan binding unusable ({_missing}): install the PyPI package vulkan and "
                               f"the Debian packages libvulkan1 mesa-vulkan-drivers"}))
    sys.exit(4)

DESCRIPTOR_TYPES = vkc.DESCRIPTOR_TYPES
WorkerError = vkc.WorkerError


def _device():
    instance = vkc.create_instance()
    phys = vkc.pick_device(instance, None, "is lvp_icd.x86_64.json from mesa-vulkan-drivers installed?")
    family = vkc.compute_family(phys)
    return instance, phys, vkc.create_device(phys, family), family


def _memory_type(phys, bits: int) -> int:
    wanted = vk.VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | vk.VK_MEMORY_PROPERTY_HOST_COHERENT_BIT
    props = vk.vkGetPhysicalDeviceMemoryProperties(phys)
    for i in range(props.memoryTypeCount):
        if bits >> i & 1 and props.memoryTypes[i].propertyFlags & wanted == wanted:
            return i
    raise WorkerError("no host-visible coherent memory type")


def _buffer(phys, device, data: bytes, transfer: bool = False):
    size = max(len(data), 16)
    usage = (vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | vk.VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT)
    if transfer:
        usage |= vk.VK_BUFFER_USAGE_TRANSFER_SRC_BIT | vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT
    buf = vk.vkCreateBuffer(device, vk.VkBufferCreateInfo(size=size, usage=usage,
                                                          sharingMode=vk.VK_SHARING_MODE_EXCLUSIVE), None)
    req = vk.vkGetBufferMemoryRequirements(device, buf)
    memory = vk.vkAllocateMemory(device, vk.VkMemoryAllocateInfo(
        allocationSize=req.size, memoryTypeIndex=_memory_type(phys, req.memoryTypeBits)), None)
    vk.vkBindBufferMemory(device, buf, memory, 0)
    mapped = vk.vkMapMemory(device, memory, 0, size, 0)
    mapped[:len(data)] = data
    return buf, memory, mapped


ADDRESS_MODES = {"none": "VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE", "clamp_to_edge": "VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE",
                 "clamp": "VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_BORDER", "repeat": "VK_SAMPLER_ADDRESS_MODE_REPEAT",
                 "mirrored_repeat": "VK_SAMPLER_ADDRESS_MODE_MIRRORED_REPEAT"}


class Image:
    """A launch image: a VkImage (linear data uploaded from a staging buffer), its view, and the readback."""

    def __init__(self, phys, device, spec: dict, data):
        self.spec, self.data = spec, np.ascontiguousarray(data)
        depth, height, width, _ = self.data.shape
        self.extent = vk.VkExtent3D(width=width, height=height, depth=depth)
        three_d = int(spec.get("dims", 2)) == 3
        fmt = getattr(vk, spec["vk_format"])
        usage = (vk.VK_IMAGE_USAGE_SAMPLED_BIT | vk.VK_IMAGE_USAGE_STORAGE_BIT | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT
                 | vk.VK_IMAGE_USAGE_TRANSFER_DST_BIT)
        self.image = vk.vkCreateImage(device, vk.VkImageCreateInfo(
            imageType=vk.VK_IMAGE_TYPE_3D if three_d else vk.VK_IMAGE_TYPE_2D, format=fmt, extent=self.extent,
            mipLevels=1, arrayLayers=1, samples=vk.VK_SAMPLE_COUNT_1_BIT, tiling=vk.VK_IMAGE_TILING_OPTIMAL,
            usage=usage, sharingMode=vk.VK_SHARING_MODE_EXCLUSIVE, initialLayout=vk.VK_IMAGE_LAYOUT_UNDEFINED), None)
        req = vk.vkGetImageMemoryRequirements(device, self.image)
        memory = vk.vkAllocateMemory(device, vk.VkMemoryAllocateInfo(
            allocationSize=req.size, memoryTypeIndex=_memory_type(phys, req.memoryTypeBits)), None)
        vk.vkBindImageMemory(device, self.image, memory, 0)
        self.range = vk.VkImageSubresourceRange(aspectMask=vk.VK_IMAGE_ASPECT_COLOR_BIT, baseMipLevel=0, levelCount=1,
                                                baseArrayLayer=0, layerCount=1)
        self.view = vk.vkCreateImageView(device, vk.VkImageViewCreateInfo(
            image=self.image, viewType=vk.VK_IMAGE_VIEW_TYPE_3D if three_d else vk.VK_IMAGE_VIEW_TYPE_2D,
            format=fmt, subresourceRange=self.range), None)
        self.staging = _buffer(phys, device, self.data.tobytes(), transfer=True)

    def _barrier(self, cmd, old, new, src_access, dst_access) -> None:
        barrier = vk.VkImageMemoryBarrier(srcAccessMask=src_access, dstAccessMask=dst_access, oldLayout=old,
                                          newLayout=new, srcQueueFamilyIndex=vk.VK_QUEUE_FAMILY_IGNORED,
                                          dstQueueFamilyIndex=vk.VK_QUEUE_FAMILY_IGNORED, image=self.image,
                                          subresourceRange=self.range)
        vk.vkCmdPipelineBarrier(cmd, vk.VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, vk.VK_PIPELINE_STAGE_ALL_COMMANDS_BIT,
                                0, 0, None, 0, None, 1, [barrier])

    def _region(self):
        layers = vk.VkImageSubresourceLayers(aspectMask=vk.VK_IMAGE_ASPECT_COLOR_BIT, mipLevel=0, baseArrayLayer=0,
                                             layerCount=1)
        return vk.VkBufferImageCopy(bufferOffset=0, bufferRowLength=0, bufferImageHeight=0, imageSubresource=layers,
                                    imageOffset=vk.VkOffset3D(x=0, y=0, z=0), imageExtent=self.extent)

    def upload(self, cmd) -> None:
        self._barrier(cmd, vk.VK_IMAGE_LAYOUT_UNDEFINED, vk.VK_IMAGE_LAYOUT_GENERAL, 0,
                      vk.VK_ACCESS_TRANSFER_WRITE_BIT)
        vk.vkCmdCopyBufferToImage(cmd, self.staging[0], self.image, vk.VK_IMAGE_LAYOUT_GENERAL, 1, [self._region()])
        self._barrier(cmd, vk.VK_IMAGE_LAYOUT_GENERAL, vk.VK_IMAGE_LAYOUT_GENERAL, vk.VK_ACCESS_TRANSFER_WRITE_BIT,
                      vk.VK_ACCESS_SHADER_READ_BIT | vk.VK_ACCESS_SHADER_WRITE_BIT)

    def download(self, cmd) -> None:
        self._barrier(cmd, vk.VK_IMAGE_LAYOUT_GENERAL, vk.VK_IMAGE_LAYOUT_GENERAL, vk.VK_ACCESS_SHADER_WRITE_BIT,
                      vk.VK_ACCESS_TRANSFER_READ_BIT)
        vk.vkCmdCopyImageToBuffer(cmd, self.image, vk.VK_IMAGE_LAYOUT_GENERAL, self.staging[0], 1, [self._region()])

    def result(self):
        mapped = self.staging[2]
        return np.frombuffer(bytes(mapped[:self.data.nbytes]), dtype=self.data.dtype).reshape(self.data.shape)


def _sampler(device, spec: dict):
    linear = vk.VK_FILTER_LINEAR if spec["filtering"] == "linear" else vk.VK_FILTER_NEAREST
    mode = getattr(vk, ADDRESS_MODES[spec["addressing"]])
    return vk.vkCreateSampler(device, vk.VkSamplerCreateInfo(
        magFilter=linear, minFilter=linear, mipmapMode=vk.VK_SAMPLER_MIPMAP_MODE_NEAREST, addressModeU=mode,
        addressModeV=mode, addressModeW=mode, mipLodBias=0.0, anisotropyEnable=vk.VK_FALSE, maxAnisotropy=1.0,
        compareEnable=vk.VK_FALSE, compareOp=vk.VK_COMPARE_OP_ALWAYS, minLod=0.0, maxLod=0.0,
        borderColor=vk.VK_BORDER_COLOR_FLOAT_TRANSPARENT_BLACK,
        unnormalizedCoordinates=vk.VK_FALSE if spec["normalized"] else vk.VK_TRUE), None)


def _descriptor_sets(device, layouts, writes_by_resource: list[tuple[dict, dict]]):
    """writes_by_resource: (spec, {"buffer": VkDescriptorBufferInfo} or {"image": VkDescriptorImageInfo})."""
    if not layouts:
        return []
    sizes = [vk.VkDescriptorPoolSize(type=t, descriptorCount=64) for t in DESCRIPTOR_TYPES.values()]
    pool = vk.vkCreateDescriptorPool(device, vk.VkDescriptorPoolCreateInfo(
        maxSets=len(layouts), poolSizeCount=len(sizes), pPoolSizes=sizes), None)
    sets = vk.vkAllocateDescriptorSets(device, vk.VkDescriptorSetAllocateInfo(
        descriptorPool=pool, descriptorSetCount=len(layouts), pSetLayouts=layouts))
    merged: dict[tuple[int, int], dict] = {}
    for spec, info in writes_by_resource:        # a combined image sampler: the image's view + the sampler
        key = (int(spec["set"]), int(spec["binding"]), int(spec.get("index", 0)))
        merged.setdefault(key, {"type": spec["type"]}).update(info)
    writes = []
    for (set_index, binding, element), info in sorted(merged.items()):
        kind = DESCRIPTOR_TYPES[info["type"]]
        common = dict(dstSet=sets[set_index], dstBinding=binding, dstArrayElement=element, descriptorCount=1,
                      descriptorType=kind)
        if "buffer" in info:
            writes.append(vk.VkWriteDescriptorSet(**common, pBufferInfo=[info["buffer"]]))
        else:
            image = vk.VkDescriptorImageInfo(sampler=info.get("sampler"), imageView=info.get("view"),
                                             imageLayout=vk.VK_IMAGE_LAYOUT_GENERAL)
            writes.append(vk.VkWriteDescriptorSet(**common, pImageInfo=[image]))
    if writes:
        vk.vkUpdateDescriptorSets(device, len(writes), writes, 0, None)
    return sets


def _pipeline(device, request: dict, layouts):
    with open(request["spirv_path"], "rb") as f:
        code = f.read()
    layout = vkc.pipeline_layout(device, layouts, int(request.get("push_constant_bytes", 0)))
    return vkc.compute_pipeline(device, code, request.get("entry", "main"), layout), layout


def _dispatch(device, family: int, pipeline, layout, sets, request: dict, images: list) -> None:
    pool = vk.vkCreateCommandPool(device, vk.VkCommandPoolCreateInfo(queueFamilyIndex=family), None)
    cmd = vk.vkAllocateCommandBuffers(device, vk.VkCommandBufferAllocateInfo(
        commandPool=pool, level=vk.VK_COMMAND_BUFFER_LEVEL_PRIMARY, commandBufferCount=1))[0]
    vk.vkBeginCommandBuffer(cmd, vk.VkCommandBufferBeginInfo(
        flags=vk.VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT))
    for image in images:
        image.upload(cmd)
    vk.vkCmdBindPipeline(cmd, vk.VK_PIPELINE_BIND_POINT_COMPUTE, pipeline)
    if sets:
        vk.vkCmdBindDescriptorSets(cmd, vk.VK_PIPELINE_BIND_POINT_COMPUTE, layout, 0, len(sets), sets, 0, None)
    push = bytes.fromhex(request.get("push_constants_hex", ""))
    if push:
        data = vk.ffi.new("char[]", push)
        vk.vkCmdPushConstants(cmd, layout, vk.VK_SHADER_STAGE_COMPUTE_BIT, 0, len(push), data)
    x, y, z = (int(v) for v in request["groups"])
    vk.vkCmdDispatch(cmd, x, y, z)
    for image in images:
        image.download(cmd)
    vk.vkEndCommandBuffer(cmd)
    queue = vk.vkGetDeviceQueue(device, family, 0)
    fence = vk.vkCreateFence(device, vk.VkFenceCreateInfo(), None)
    vk.vkQueueSubmit(queue, 1, [vk.VkSubmitInfo(commandBufferCount=1, pCommandBuffers=[cmd])], fence)
    vk.vkWaitForFences(device, 1, [fence], vk.VK_TRUE, 600_000_000_000)


def run(request: dict) -> dict:
    _, phys, device, family = _device()
    props = vk.vkGetPhysicalDeviceProperties(phys)
    resources = request["resources"]
    buffers, images, writes = [], [], []
    for spec in resources:
        if spec["kind"] == "buffer":
            array = np.load(spec["path"], allow_pickle=False)
            handle = _buffer(phys, device, np.ascontiguousarray(array).tobytes())
            buffers.append((spec, array, handle))
            writes.append((spec, {"buffer": vk.VkDescriptorBufferInfo(buffer=handle[0], offset=0,
                                                                        range=len(handle[2]))}))
        elif spec["kind"] == "image":
            image = Image(phys, device, spec, np.load(spec["path"], allow_pickle=False))
            images.append(image)
            writes.append((spec, {"view": image.view}))
        else:
            writes.append((spec, {"sampler": _sampler(device, spec)}))
    layouts = vkc.set_layouts(device, request.get("layout", []), "lavapipe")
    sets = _descriptor_sets(device, layouts, writes)
    pipeline, layout = _pipeline(device, request, layouts)
    _dispatch(device, family, pipeline, layout, sets, request, images)
    for spec, array, (_, _, mapped) in buffers:
        final = np.frombuffer(bytes(mapped[:array.nbytes]), dtype=array.dtype).reshape(array.shape)
        np.save(spec["path"], final, allow_pickle=False)
    for image in images:
        np.save(image.spec["path"], image.result(), allow_pickle=False)
    return {"device_name": vkc.text(props.deviceName), "driver_version": int(props.driverVersion)}


if __name__ == "__main__":
    sys.exit(vkc.serve(run))
