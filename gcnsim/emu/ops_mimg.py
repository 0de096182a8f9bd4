"""MIMG semantics: image_load, image_store and image_sample* over the T# (8-dword image resource) and S# (4-dword
sampler) layouts of gcnsim/isa/descriptors.py (the image library's too, docs/images.md): linear untiled images,
every format of gcnsim/isa/image_formats.py (32/16-bit float, 8/16-bit unorm, packed R11G11B10F), 2-D and 3-D, point and (bi/tri)linear filtering, wrap / mirror /
clamp-to-edge / clamp-to-border, mip level 0 (the library's images have BASE_LEVEL = LAST_LEVEL = 0). Filter
weights are full float (the hardware uses 8-bit fractions: docs/emulator.md gives the tolerance)."""
from __future__ import annotations

import numpy as np

from gcnsim.isa.descriptors import (SQ_TEX_CLAMP_BORDER, SQ_TEX_MIRROR, SQ_TEX_MIRROR_ONCE, SQ_TEX_WRAP,
                                    ImageResource, SamplerFields)
from gcnsim.isa.image_formats import IMAGE_FORMATS, quantise, texels_to_memory, unpack_words

from .compiled import Compiled
from .state import WaveState

U32, F32, I64, U64 = np.uint32, np.float32, np.int64, np.uint64


def _address(index: np.ndarray, size: int, mode: int):
    """Integer texel index -> (in-range index, valid) under an addressing mode; invalid = border texel."""
    if mode == SQ_TEX_WRAP:
        return np.mod(index, size), np.ones(index.shape, dtype=bool)
    if mode in (SQ_TEX_MIRROR, SQ_TEX_MIRROR_ONCE):
        period = np.mod(index, 2 * size)
        return np.where(period >= size, 2 * size - 1 - period, period), np.ones(index.shape, dtype=bool)
    if mode == SQ_TEX_CLAMP_BORDER:
        valid = (index >= 0) & (index < size)
        return np.clip(index, 0, size - 1), valid
    return np.clip(index, 0, size - 1), np.ones(index.shape, dtype=bool)


def _fetch(env, res: ImageResource, x, y, z, valid) -> np.ndarray:
    """(n, 4) float texels after the format conversion and DST_SEL; invalid (border) texels are 0."""
    offset = ((z.astype(I64) * res.height + y) * res.pitch + x) * res.texel_bytes + (res.base - env.mem_base)
    channels = _decode(env, res, offset)
    channels = np.where(valid[:, None], channels, F32(0))
    out = np.zeros((channels.shape[0], 4), dtype=F32)
    for i, sel in enumerate(res.dst_sel):
        if sel == 1:
            out[:, i] = 1.0
        elif 4 <= sel < 4 + res.channels:
            out[:, i] = channels[:, sel - 4]
    return out


def _decode(env, res: ImageResource, offset: np.ndarray) -> np.ndarray:
    """(n, channels) float32 values of the texels at byte `offset`s (the format conversion of a read)."""
    if res.packed:                  # one dword per texel (R11G11B10F)
        return unpack_words(IMAGE_FORMATS[res.format], env.mem.data.view("<u4")[offset // 4])
    size = res.channel_bytes        # T# bases are 256-byte aligned and memory is whole dwords: gather channels
    raw = env.mem.data.view(f"<u{size}")[(offset // size)[:, None] + np.arange(res.channels, dtype=I64)[None, :]]
    if not res.unorm:                                       # 16- or 32-bit float channels
        return raw.view(f"<f{size}").astype(F32)
    return raw.astype(F32) / F32(255.0 if size == 1 else 65535.0)


def sample(env, res: ImageResource, smp: SamplerFields, coords: list[np.ndarray]) -> np.ndarray:
    sizes = (res.width, res.height, res.depth)
    dims = res.dims
    scaled = [c.astype(np.float64) * (1.0 if smp.unnormalized else sizes[d]) for d, c in enumerate(coords[:dims])]
    n = scaled[0].shape[0]
    if dims == 2:
        scaled.append(np.zeros(n))
    linear = [smp.linear_xy, smp.linear_xy, smp.linear_z and dims == 3]
    taps = []
    for d in range(3):
        if linear[d]:
            base = np.floor(scaled[d] - 0.5)
            frac = (scaled[d] - 0.5 - base)
            taps.append([(base.astype(I64), 1.0 - frac), (base.astype(I64) + 1, frac)])
        else:
            taps.append([(np.floor(scaled[d]).astype(I64), np.ones(n))])
    result = np.zeros((n, 4), dtype=np.float64)
    for ix, wx in taps[0]:
        x, vx = _address(ix, res.width, smp.clamp[0])
        for iy, wy in taps[1]:
            y, vy = _address(iy, res.height, smp.clamp[1])
            for iz, wz in taps[2]:
                z, vz = _address(iz, res.depth, smp.clamp[2]) if dims == 3 else (np.zeros(n, I64), np.ones(n, bool))
                texel = _fetch(env, res, x, y, z, vx & vy & vz)
                result += texel * (wx * wy * wz)[:, None]
    return result.astype(F32)


def _descriptors(st: WaveState, first: int, count: int, waves: np.ndarray) -> np.ndarray:
    return np.stack([st.sgpr[first + k][waves] for k in range(count)], axis=1)


def _per_descriptor(st: WaveState, ci: Compiled, rsrc_i: int, sampler_i: int | None):
    """Yield (resource, sampler, lanes) for each distinct descriptor among the executing waves."""
    mask = st.lane_mask()
    waves = np.flatnonzero(mask.any(axis=1))
    if not waves.size:
        return
    words = _descriptors(st, ci.srcs[rsrc_i].index, 8, waves)
    if sampler_i is not None:
        words = np.concatenate([words, _descriptors(st, ci.srcs[sampler_i].index, 4, waves)], axis=1)
    if (words == words[:1]).all():                         # the common case: one descriptor for every wave
        unique, inverse = words[:1], np.zeros(len(waves), dtype=np.int64)
    else:
        unique, inverse = np.unique(words, axis=0, return_inverse=True)
    for u, row in enumerate(unique):
        try:
            res = ImageResource.decode(row[:8])
        except ValueError as err:
            raise ci.env.unsupported(ci, str(err)) from None
        smp = SamplerFields.decode(row[8:12]) if sampler_i is not None else None
        ci.env.check_image(ci, res, waves[inverse.reshape(-1) == u][0])
        sel = np.zeros(st.waves, dtype=bool)
        sel[waves[inverse.reshape(-1) == u]] = True
        lanes = np.flatnonzero(mask & sel[:, None])
        yield res, smp, lanes


def _write_components(st: WaveState, ci: Compiled, lanes: np.ndarray, values: np.ndarray) -> None:
    dmask = int(ci.ins.modifiers.get("dmask", 0xF) or 0)
    reg = ci.dsts[0].index if ci.dsts else ci.srcs[0].index
    k = 0
    for comp in range(4):
        if dmask >> comp & 1:
            st.vgpr[reg + k].reshape(-1)[lanes] = values[:, comp].astype(F32).view(U32)
            k += 1


def _coords(st: WaveState, ci: Compiled, lanes: np.ndarray, as_float: bool, res=None, src: int = 0):
    """The address VGPRs: as many as printed, at least the image's dimensions (GFX8+ disassembly prints vaddr as one
    VGPR, e.g. RADV-ACO's `image_load v[4:7], v2, s[8:15]` for a 2-D load: the encoding has no address count)."""
    addr = ci.srcs[src]
    count = max(addr.count, res.dims if res is not None else 0)
    regs = [st.vgpr[addr.index + k].reshape(-1)[lanes] for k in range(count)]
    return [r.view(F32) if as_float else r.view(np.int32).astype(I64) for r in regs]


def image_sample(st: WaveState, ci: Compiled):
    """image_sample / _lz / _l (level 0): vdata, vaddr (u, v[, w]), T#, S# dmask."""
    for res, smp, lanes in _per_descriptor(st, ci, 1, 2):
        if smp is not None and (smp.linear_xy or smp.linear_z):
            ci.env.run.linear_sampled = True          # the timing model's filter rate (DispatchTrace)
        coords = _coords(st, ci, lanes, True, res)
        values = sample(ci.env, res, smp, coords)
        _write_components(st, ci, lanes, values)
        ci.env.record_image(ci, st, lanes, res, coords)


def image_load(st: WaveState, ci: Compiled):
    """image_load vdata, vaddr (x, y[, z]), T# dmask unorm: unfiltered texel; out-of-range coordinates read 0."""
    for res, _, lanes in _per_descriptor(st, ci, 1, None):
        coords = _coords(st, ci, lanes, False, res)
        x, y = coords[0], coords[1]
        z = coords[2] if res.dims == 3 and len(coords) > 2 else np.zeros_like(x)
        valid = (x >= 0) & (x < res.width) & (y >= 0) & (y < res.height) & (z >= 0) & (z < res.depth)
        values = _fetch(ci.env, res, np.clip(x, 0, res.width - 1), np.clip(y, 0, res.height - 1),
                        np.clip(z, 0, res.depth - 1), valid)
        _write_components(st, ci, lanes, values)
        ci.env.record_image(ci, st, lanes, res, coords)


def image_store(st: WaveState, ci: Compiled):
    """image_store vdata, vaddr, T# dmask: converts to the format; out-of-range stores are dropped."""
    dmask = int(ci.ins.modifiers.get("dmask", 0xF) or 0)
    for res, _, lanes in _per_descriptor(st, ci, 2, None):
        coords = _coords(st, ci, lanes, False, res, src=1)
        x, y = coords[0], coords[1]
        z = coords[2] if res.dims == 3 and len(coords) > 2 else np.zeros_like(x)
        keep = (x >= 0) & (x < res.width) & (y >= 0) & (y < res.height) & (z >= 0) & (z < res.depth)
        comps, k = np.zeros((lanes.size, 4), dtype=F32), 0
        for comp in range(4):
            if dmask >> comp & 1:
                comps[:, comp] = st.vgpr[ci.srcs[0].index + k].reshape(-1)[lanes].view(F32)
                k += 1
        _store_texels(ci.env, res, x[keep], y[keep], z[keep], comps[keep])
        ci.env.record_image(ci, st, lanes, res, coords)


def _store_texels(env, res: ImageResource, x, y, z, comps) -> None:
    channels = np.zeros((x.size, res.channels), dtype=F32)
    for i, sel in enumerate(res.dst_sel):
        if 4 <= sel < 4 + res.channels:
            channels[:, sel - 4] = comps[:, i]
    if res.packed:                                      # small floats rounded to nearest even, one dword
        fmt = IMAGE_FORMATS[res.format]
        raw = texels_to_memory(fmt, quantise(fmt, channels)).reshape(x.size, -1)
    elif not res.unorm:                                 # f32, or f16 rounded to nearest even
        raw = channels.astype(f"<f{res.channel_bytes}").view(np.uint8).reshape(x.size, -1)
    else:
        top = 255 if res.channel_bytes == 1 else 65535
        raw = np.rint(np.clip(channels, 0, 1) * top).astype(f"<u{res.channel_bytes}").view(np.uint8).reshape(x.size, -1)
    offset = ((z * res.height + y) * res.pitch + x) * res.texel_bytes + (res.base - env.mem_base)
    idx = offset[:, None] + np.arange(res.texel_bytes, dtype=I64)[None, :]
    env.mem.data[idx.reshape(-1)] = raw.reshape(-1)
