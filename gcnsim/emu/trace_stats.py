"""Summary figures of a DispatchTrace that need no timing model: the dynamic instruction mix per unit class and
the VALU lane utilisation (mean EXEC popcount / 64 over executed VALU instructions: the cost of divergence)."""
from __future__ import annotations

import numpy as np

from gcnsim.isa.instruction import Program

from .trace import DispatchTrace


def dynamic_mix(trace: DispatchTrace, program: Program) -> dict:
    if not trace.waves:
        return {"instructions_by_unit": {}, "valu_lane_utilisation": None}
    units = np.array([ins.unit for ins in program.instructions])
    pcs = np.concatenate([w.pcs for w in trace.waves])
    counts = np.concatenate([w.exec_counts for w in trace.waves]).astype(np.int64)
    executed_units = units[pcs]
    names, per_unit = np.unique(executed_units, return_counts=True)
    valu = np.char.startswith(executed_units.astype(str), "valu")
    utilisation = float(counts[valu].sum() / (64.0 * valu.sum())) if valu.any() else None
    return {"instructions_by_unit": {str(n): int(c) for n, c in zip(names, per_unit)},
            "valu_lane_utilisation": round(utilisation, 4) if utilisation is not None else None}
