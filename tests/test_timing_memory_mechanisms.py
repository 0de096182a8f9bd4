"""The calibrated memory system's mechanisms in the cycle loop (issue 10): no DRAM stream above its sustained rate, a
copy slower per byte than a read, ESRAM's concurrent reads and writes within Microsoft's figures and its 32 MiB."""
from __future__ import annotations

import numpy as np
import pytest

from gcnsim.api import compile_kernel, parse
from gcnsim.emu import emulate
from gcnsim.launch import BufferArg, Launch, ScalarArg
from gcnsim.paths import SHADERS_DIR
from gcnsim.targets import load_target
from gcnsim.timing import simulate_dispatch
from gcnsim.timing.spec import spec_from_target

pytestmark = pytest.mark.toolchain
MB = SHADERS_DIR / "microbench"


def _emulated(name: str, target: str, items: int, args, **defines):
    compiled = compile_kernel(MB / f"{name}.cl", target, defines={k: str(v) for k, v in defines.items()})
    program = parse(compiled, target)
    launch = Launch(kernel=name, global_size=(items,), local_size=(64,), args=tuple(args))
    return compiled, program, emulate(compiled, launch, program).trace


def _stream(name: str, target: str, items: int, placement: str = "main"):
    if name == "stream_read":
        args = [BufferArg("src", np.zeros(items * 16, np.float32), placement=placement, read_only=True),
                BufferArg("dst", np.zeros(items, np.float32))]
    elif name == "stream_write":
        args = [BufferArg("dst", np.zeros(items * 4, np.float32), placement=placement),
                ScalarArg("v", np.array(1.0, np.float32))]
    else:
        args = [BufferArg("src", np.zeros(items * 4, np.float32), placement=placement, read_only=True),
                BufferArg("dst", np.zeros(items * 4, np.float32), placement=placement)]
    compiled, program, trace = _emulated(name, target, items, args)
    result = simulate_dispatch(trace, program, target, kernel=compiled)
    spec = spec_from_target(load_target(target))
    fixed = spec.dispatch_overhead_cycles + spec.drain_overhead_cycles
    seconds = (result.cycles - fixed) / (result.clock_mhz * 1e6)     # without the fixed dispatch + drain overheads
    pool = "esram" if placement == "esram" else "dram"
    return result, result.bytes[pool] / seconds / 1e9, seconds


@pytest.mark.parametrize("target", ["ps4", "hd7970", "xb1"])
def test_no_dram_stream_above_its_sustained_rate_and_a_copy_is_slower_per_byte(target):
    from gcnsim.timing.dram_model import direction_gbps, sustained_gbps
    tgt = load_target(target)
    items = tgt.cus * 40 * 64 * 3
    _, read, _ = _stream("stream_read", target, items)
    result, copy, seconds = _stream("stream_copy", target, items)
    assert read <= sustained_gbps(tgt) * 1.001           # (its 4 bytes written per 64 read: below it anyway)
    # the copy's reads and the writes it got to memory (the rest stays dirty in the L2) at their own rates
    read_rate, write_rate = direction_gbps(tgt)
    reads = items * 16
    writes = result.bytes["dram"] - reads
    assert writes > 0
    assert seconds * 1.001 >= (reads / read_rate + writes / write_rate) / 1e9
    assert copy < read                                   # per byte moved: the read/write turnaround
    assert read > 0.8 * sustained_gbps(tgt)              # and the stream does reach the memory


def test_esram_reads_and_writes_concurrently_within_microsofts_figures():
    tgt = load_target("xb1")
    items = tgt.cus * 40 * 64 * 3
    _, read, _ = _stream("stream_read", "xb1", items, "esram")
    _, write, _ = _stream("stream_write", "xb1", items * 4, "esram")
    _, mixed, _ = _stream("stream_copy", "xb1", items * 6, "esram")     # long: the launch ramp amortised
    assert read <= 109.0 * 1.001 and write <= 109.0 * 1.001
    assert 133.0 <= mixed <= 150.0 < 204.0
    assert mixed > max(read, write)                      # both directions at once
