"""Static lower bounds on a dispatch's cycles, from the trace alone (no timing simulation): what the simulated
cycles can never beat. Used by the property tests and as a sanity line in reports."""
from __future__ import annotations

from ..emu.trace import DispatchTrace
from ..isa.instruction import Program
from .costs import OP_VALU, build_cost_table
from .spec import TimingSpec


def static_bound_cycles(trace: DispatchTrace, program: Program, spec: TimingSpec) -> int:
    """max(longest wave's issue count x issue period, total VALU busy / SIMDs) + dispatch and drain overheads.
    A wave issues at most one instruction per issue opportunity, and a SIMD's VALU runs one op at a time."""
    costs = build_cost_table(program, spec)
    valu_busy = [costs.busy_cycles[pc] if costs.op[pc] == OP_VALU else 0 for pc in range(len(costs.op))]
    longest = 0
    total_valu = 0
    for wave in trace.waves:
        own_valu = sum(valu_busy[pc] for pc in wave.pcs.tolist())
        longest = max(longest, wave.instructions * spec.issue_period_cycles, own_valu)
        total_valu += own_valu
    simds = spec.cus * spec.simds
    return max(longest, -(-total_valu // simds)) + spec.dispatch_overhead_cycles + spec.drain_overhead_cycles
