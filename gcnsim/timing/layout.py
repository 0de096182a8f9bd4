"""Column numbers of the core's state arrays (one row per wave, SIMD, CU, workgroup; one slot per figure). The
compiled loop indexes them as constants; engine.py allocates them and reads them back. A new mechanism adds its
columns here (and its per-instruction costs to streams.py / costs.py): see docs/timing-model.md."""
from __future__ import annotations

INF = 1 << 62                 # "never" for cycle values (an int: the loop never mixes types)
QUEUE = 64                    # outstanding vmcnt / lgkmcnt / expcnt entries a wave can hold
TIMELINE_BUCKETS = 256        # the timeline's buckets (their width doubles as the dispatch grows)
TIMELINE_WIDTH = 16           # cycles per bucket at the start

# wave state: int64[waves, W_FIELDS]
(W_POS, W_READY, W_REASON, W_ACCT, W_ALU_DONE, W_ALU_PC, W_LINE, W_PLACED, W_END, W_PC, W_KIND, W_GROUP, W_SIMD,
 W_SIDX, W_REC, W_VMH, W_VMN, W_LGN, W_EXN, W_STATE, W_UID, W_VCC_READY, W_FIELDS) = range(23)
WAVE_UNPLACED, WAVE_RESIDENT, WAVE_DONE = 0, 1, 2

# SIMD state: int64[cus * simds, S_FIELDS]
(S_VALU_FREE, S_VALU_OWNER, S_VALU_BUSY, S_SCHED, S_NW, S_INDEX, S_CU, S_FIELDS) = range(8)

# CU state (per dispatch): int64[cus, C_FIELDS]; dispatcher free resources: int64[cus, simds, D_FIELDS]
(C_LDS_FREE, C_LDS_BUSY, C_EXPORT_FREE, C_SALU, C_GROUPS, C_BARRIERS, C_LDS_AVAIL, C_WAVES, C_FIELDS) = range(9)
(D_SLOTS, D_VGPRS, D_SGPRS, D_FIELDS) = range(4)

# vector memory unit of a CU (outlives a dispatch: free_at carries over in a sequence): int64[cus, V_FIELDS]
(V_FREE, V_BUSY, V_REQUESTED_BYTES, V_L1_BYTES, V_INSTRUCTIONS, V_FIELDS) = range(6)

# workgroup state: int64[groups, G_FIELDS]
(G_LIVE, G_SIZE, G_CU, G_NARR, G_FIELDS) = range(5)

# dispatch-wide counters: int64[X_FIELDS]
(X_FLOPS, X_LDS_BYTES, X_FRESH, X_END, X_WAVES_DONE, X_NEXT_GROUP, X_CURSOR, X_HEAP_LEN, X_EV_LEN, X_UID,
 X_ERROR, X_ERROR_WAVE, X_FIELDS) = range(13)
ERR_NONE, ERR_STREAM_END, ERR_QUEUE, ERR_EMPTY_STREAM = 0, 1, 2, 3

# integer figures of the spec: int64[P_FIELDS]
(P_PERIOD, P_VMCNT_MAX, P_LGKMCNT_MAX, P_LDS_LATENCY, P_EXPORT_CYCLES, P_BARRIER_CYCLES, P_LINE_BYTES,
 P_L1_LATENCY, P_L2_LATENCY, P_L2_SLICES, P_SMEM_HIT, P_SMEM_MISS, P_ICACHE_MISS, P_WAVE_LAUNCH, P_ENGINES,
 P_SIMDS, P_SLOTS, P_BARRIER_SLOTS, P_GROUP_LIMIT, P_RES_VGPRS, P_RES_SGPRS, P_RES_LDS, P_WPG, P_CUS,
 P_SCALAR_CUS, P_ICACHE_CUS, P_L2_ID, P_SCALAR_ID, P_ICACHE_ID, P_LOG, P_LDS_BANKS, P_MARGIN, P_TA_LANES,
 P_TD_BYTES, P_L1_SETS, P_L2_SETS, P_SCALAR_SETS, P_VCC_DELAY, P_BRANCH_REFILL, P_MAX_WAVES, P_FIELDS) = range(41)
# float figures: float64[F_FIELDS]
(F_L1_CYCLES_PER_LINE, F_L2_CYCLES_PER_LINE, F_FIELDS) = range(3)

# memory pools (main, esram): float64 / int64 [pools, ...]
POOL_MAIN, POOL_ESRAM = 0, 1
# PF_BYTES_PER_CLOCK: reads; PF_WRITE_BYTES_PER_CLOCK: writes (DRAM: with the turnaround amortised);
# PF_MIX_BYTES_PER_CLOCK > 0: a full-duplex pool (ESRAM) whose reads and writes also share that combined rate
(PF_FREE, PF_BYTES_PER_CLOCK, PF_BUSY, PF_WRITE_BYTES_PER_CLOCK, PF_MIX_BYTES_PER_CLOCK, PF_FIELDS) = range(6)
(PI_LATENCY, PI_READ_BYTES, PI_WRITE_BYTES, PI_CHANNELS, PI_FIELDS) = range(5)
# per pool and channel (lines interleaved over channels): float64[pools, channels, CH_FIELDS]
(CH_READ_FREE, CH_WRITE_FREE, CH_MIX_FREE, CH_FIELDS) = range(4)

# listener events: int64[capacity, 6] = (kind, cycle, wave uid, pc, cu, simd)
EV_WAVE_START, EV_ISSUE, EV_WAVE_END = 0, 1, 2

# run() status
RUN_DONE, RUN_BUDGET, RUN_HEAP_FULL, RUN_EVENTS_FULL, RUN_ERROR = range(5)
