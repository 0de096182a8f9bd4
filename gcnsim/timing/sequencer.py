"""The CU sequencer: wave state, the per-SIMD issue opportunity, and what issuing each kind of instruction does.

One SIMD of a CU gets an issue opportunity per cycle, round-robin, so SIMD s issues on cycles t with
t % issue_period == s. In an opportunity the resident waves are scanned oldest first; each may issue its next
instruction (in order, at most one per opportunity) if no older wave took that instruction kind in this
opportunity, its unit is free, its s_waitcnt is satisfied and no in-flight ALU result it reads is pending.
The hardware does not interlock on memory results: the compiler's s_waitcnt does, so a memory result is modelled
only through the counters (vmcnt in order, lgkmcnt/expcnt by count, SMEM possibly out of order).

Every wave-cycle is charged to exactly one category (result.STALL_CATEGORIES) and to the instruction it was spent
on (issued cycles to the instruction issued, waiting cycles to the instruction waited for).
Hot loop: attribute lookups are hoisted into locals on purpose."""
from __future__ import annotations

from collections import deque

from .costs import (EXPORT, LDS, OP_BARRIER, OP_ENDPGM, OP_EXPORT, OP_GDS, OP_LDS, OP_MESSAGE, OP_NOP, OP_SALU,
                    OP_SLEEP, OP_SMEM, OP_VALU, OP_VATOMIC, OP_VSTORE, OP_WAITCNT, VMEM)
from .result import (BARRIER, CONFLICT, DEPENDENCY, EXPCNT, FETCH, ISSUED, LAUNCH, LGKMCNT, SLEEP, VMCNT,
                     WAVE_CATEGORIES)

INF = float("inf")


class Wave:
    __slots__ = ("uid", "group", "cu", "simd", "pcs", "execs", "mem", "pos", "ready", "reason", "acct", "vmq",
                 "lgkm", "exp", "alu_done", "alu_defs", "line", "placed", "end", "pc", "kind")

    def __init__(self, uid, group, cu, simd, pcs, execs, mem, placed, launch):
        self.uid, self.group, self.cu, self.simd = uid, group, cu, simd
        self.pcs, self.execs, self.mem = pcs, execs, mem
        self.pos = 0
        self.ready = launch
        self.reason = LAUNCH
        self.acct = placed          # cycles before `acct` are already charged
        self.vmq = deque()          # completion cycles of outstanding VMEM ops (non-decreasing: in-order return)
        self.lgkm = []              # completion cycles of outstanding LDS/SMEM/GDS/message ops (any order)
        self.exp = []               # completion cycles of outstanding exports
        self.alu_done = 0           # when the last ALU op's result is written
        self.alu_defs = frozenset()
        self.line = -1              # instruction-cache line of the last issued instruction
        self.placed = placed
        self.end = 0
        self.pc = pcs[0] if pcs else 0   # the next instruction and its issue kind (cached: the hot loop reads them)
        self.kind = 0


class Group:
    __slots__ = ("index", "cu", "simds", "live", "arrived", "size")

    def __init__(self, index, cu, simds):
        self.index, self.cu, self.simds = index, cu, simds
        self.size = len(simds)
        self.live = len(simds)
        self.arrived = []


class Simd:
    __slots__ = ("uid", "cu", "index", "waves", "valu_free", "valu_owner", "valu_busy", "scheduled")

    def __init__(self, uid, cu, index):
        self.uid, self.cu, self.index = uid, cu, index
        self.waves = []             # resident waves, oldest first
        self.valu_free = 0
        self.valu_owner = None
        self.valu_busy = 0
        self.scheduled = INF


def _pending(times: list, t: int) -> list:
    return [x for x in times if x > t] if times else times


class IssueLogic:
    """Mixed into engine.Simulation, which provides the tables, units, stats arrays and scheduling."""

    def _charge(self, w: Wave, t: int, reason: int) -> None:
        """Charge the wave's cycles [acct, t) to its current reason (and the instruction it waits for); switch."""
        d = t - w.acct
        if d > 0:
            self.inst_cycles[w.pc * WAVE_CATEGORIES + w.reason] += d
            if w.reason != ISSUED:      # the timeline derives "issued" from residency minus the waits
                self.timeline.add(w.acct, t, w.reason)
            w.acct = t
        w.reason = reason

    def _wait(self, w: Wave, t: int, reason: int, until) -> float:
        """Block the wave from cycle t until `until` (rounded up to its SIMD's next issue opportunity)."""
        self._charge(w, t, reason)
        w.ready = self._align(until, w.simd.index) if until != INF else INF
        return w.ready

    def _opportunity(self, simd: Simd, t: int) -> float:
        """One issue opportunity of `simd` at cycle t; returns the next cycle it has something to try."""
        cu = simd.cu
        valu_free = simd.valu_free
        used = 0
        nxt = INF
        retry = False           # some ready wave lost its slot: try again next opportunity
        finished = None
        for w in simd.waves:
            r = w.ready
            if r > t:
                if r < nxt:
                    nxt = r
                continue
            k = w.kind
            if k & used:
                if w.reason != CONFLICT:
                    self._charge(w, t, CONFLICT)
                retry = True
                continue
            if k == 1:
                if valu_free > t:
                    reason = ISSUED if simd.valu_owner is w else CONFLICT
                    if w.reason != reason:
                        self._charge(w, t, reason)
                    if valu_free < nxt:
                        nxt = valu_free
                    continue
                op = 0
            else:
                op = self.c_op[w.pc]
                blocked = self._blocked(w, simd, cu, w.pc, k, op, t)
                if blocked:
                    if blocked < nxt:
                        nxt = blocked
                    continue
            if w.alu_done > t and w.alu_defs and (self.c_uses[w.pc] & w.alu_defs):
                r = self._wait(w, t, DEPENDENCY, w.alu_done)
                if r < nxt:
                    nxt = r
                continue
            used |= k
            self._issue(w, simd, cu, w.pc, op, t)
            valu_free = simd.valu_free
            if op == OP_ENDPGM:
                finished = [w] if finished is None else finished + [w]
            elif w.ready < nxt:
                nxt = w.ready
        if finished:
            for w in finished:
                simd.waves.remove(w)
                self._wave_done(w)
        elif used and not used & ~35 and not self.listeners:     # only VALU / SALU / branch issued
            return self._valu_run(simd, t + self.period)
        if retry or nxt <= t:
            return t + self.period
        return nxt

    def _valu_run(self, simd: Simd, tau: int) -> float:
        """Batch the SIMD's next opportunities while every due wave wants the VALU, the SALU or a branch: the
        same arbitration as _opportunity (oldest first, one per kind, VALU busy, ALU dependencies) without the
        event heap and the general issue path. Returns the cycle the general path must resume (a wave whose next
        instruction is another kind is due) or the SIMD's next wake-up."""
        period = self.period
        waves = simd.waves
        runnable = self.c_runnable
        cut = INF
        others = 0              # runnable waves whose next instruction is SALU or a branch
        for w in waves:
            if not runnable[w.pc]:
                if w.ready <= tau:
                    return tau
                if w.ready < cut:
                    cut = w.ready
            elif w.kind != 1:
                others += 1
        uses_of = self.c_uses
        while tau < cut:
            if not others and simd.valu_free > tau:     # only VALU work and the VALU is busy: skip ahead
                tau = simd.valu_free
                tau += (simd.index - tau) % period
                continue
            used = 0
            soonest = INF
            valu_free = simd.valu_free
            for w in waves:
                r = w.ready
                if r > tau:
                    if r < soonest:
                        soonest = r
                    continue
                k = w.kind
                if k & used:
                    continue
                if k == 1 and valu_free > tau:
                    if valu_free < soonest:
                        soonest = valu_free
                    continue
                if k != 1 and w.alu_done > tau and w.alu_defs and (uses_of[w.pc] & w.alu_defs):
                    r = self._wait(w, tau, DEPENDENCY, w.alu_done)
                    if r < soonest:
                        soonest = r
                    continue
                used |= k
                self._light_issue(w, simd, tau, k)
                valu_free = simd.valu_free
                if k != 1:
                    others -= 1
                if not runnable[w.pc]:
                    if w.ready < cut:
                        cut = w.ready
                elif w.kind != 1:
                    others += 1
                if not others and k == 1:
                    break           # every other wave wants the VALU this wave just took
            if used:
                tau += period
            else:
                if soonest >= cut:
                    return cut
                tau = soonest if soonest.__class__ is int else int(soonest)
                tau += (simd.index - tau) % period
        return cut

    def _light_issue(self, w: Wave, simd: Simd, tau: int, k: int) -> None:
        pc = w.pc
        period = self.period
        if w.acct < tau:
            self._charge_ready_wait(w, tau, k)
        if k == 1:
            busy = self.c_busy[pc]
            simd.valu_free = tau + busy
            simd.valu_owner = w
            simd.valu_busy += busy
            flops = self.c_flops[pc]
            if flops:
                self.flops += flops * w.execs[w.pos]
            w.alu_done = tau + busy
            w.alu_defs = self.c_defs[pc]
        elif k == 2:
            simd.cu.salu_issued += 1
            w.alu_done = tau + period
            w.alu_defs = self.c_defs[pc]
        self.issues[pc] += 1
        base = pc * WAVE_CATEGORIES
        cells = self.inst_cycles
        cells[base] += period
        ready = tau + period
        penalty = self.c_fetch[pc]
        line = self.c_line[pc]
        if line != w.line:
            delay = simd.cu.icache.fetch_delay(line)
            if line != w.line + 1 and delay:
                penalty += delay
                self.timeline.add(ready, ready + delay, FETCH)
            w.line = line
        if penalty:
            end = ready + penalty
            end += (simd.index - end) % period
            cells[base + FETCH] += end - ready
            ready = end
        w.acct = ready
        w.reason = CONFLICT
        w.ready = ready
        pos = w.pos + 1
        w.pos = pos
        w.pc = w.pcs[pos]
        w.kind = self.c_kind[w.pc]

    def _charge_ready_wait(self, w: Wave, tau: int, k: int) -> None:
        """Before a batched issue at tau: charge the wave's wait as the general path would have, i.e. a VALU
        wave's wait for its own multi-cycle op as issued, a wait that ended at w.ready to its reason, the rest
        as issue conflict."""
        if w.acct >= tau:
            return
        if k == 1 and w.reason == CONFLICT and w.alu_done > w.acct:
            w.reason = ISSUED
            self._charge(w, min(w.alu_done, tau), CONFLICT)
        elif w.reason != CONFLICT and w.ready > w.acct:
            self._charge(w, min(w.ready, tau), CONFLICT)
        self._charge(w, tau, ISSUED)

    def _blocked(self, w, simd, cu, pc, k, op, t):
        """0 if a non-VALU wave may issue now, else the cycle to look again (having charged the reason)."""
        if k == VMEM:
            if cu.vmem.free_at > t:
                self._charge(w, t, CONFLICT)
                return cu.vmem.free_at
            q = w.vmq
            while q and q[0] <= t:
                q.popleft()
            if len(q) >= self.spec.vmcnt_max:
                return self._wait(w, t, VMCNT, q[0])
            return 0
        if k == LDS or op == OP_SMEM:
            if k == LDS and cu.lds.free_at > t:
                self._charge(w, t, CONFLICT)
                return cu.lds.free_at
            w.lgkm = _pending(w.lgkm, t)
            if len(w.lgkm) >= self.spec.lgkmcnt_max:
                return self._wait(w, t, LGKMCNT, min(w.lgkm))
            return 0
        if k == EXPORT and cu.export_free > t:
            self._charge(w, t, CONFLICT)
            return cu.export_free
        if op == OP_WAITCNT:
            return self._waitcnt(w, pc, t)
        return 0

    def _waitcnt(self, w: Wave, pc: int, t: int):
        costs = self.costs
        q = w.vmq
        while q and q[0] <= t:
            q.popleft()
        n = costs.vmcnt[pc]
        if len(q) > n:
            return self._wait(w, t, VMCNT, q[len(q) - n - 1])
        w.lgkm = _pending(w.lgkm, t)
        n = costs.lgkmcnt[pc]
        if len(w.lgkm) > n:
            return self._wait(w, t, LGKMCNT, sorted(w.lgkm)[len(w.lgkm) - n - 1])
        w.exp = _pending(w.exp, t)
        n = costs.expcnt[pc]
        if len(w.exp) > n:
            return self._wait(w, t, EXPCNT, sorted(w.exp)[len(w.exp) - n - 1])
        return 0

    def _issue(self, w: Wave, simd: Simd, cu, pc: int, op: int, t: int) -> None:
        """Issue the wave's next instruction at t: drive its unit, charge its cycles, advance the wave."""
        d = t - w.acct
        cells = self.inst_cycles
        base = pc * WAVE_CATEGORIES
        if d > 0:                                   # the wait that ends now, charged to this instruction
            cells[base + w.reason] += d
            if w.reason != ISSUED:
                self.timeline.add(w.acct, t, w.reason)
        self.issues[pc] += 1
        period = self.period
        cadence = period
        if op == 0:                                 # VALU: the common case first
            busy = self.c_busy[pc]
            simd.valu_free = t + busy
            simd.valu_owner = w
            simd.valu_busy += busy
            flops = self.c_flops[pc]
            if flops:
                self.flops += flops * w.execs[w.pos]
            w.alu_done = t + busy
            w.alu_defs = self.c_defs[pc]
        else:
            cadence = self._issue_other(w, cu, pc, op, t)
        cells[base] += period
        ready = t + cadence
        if cadence > period:
            cells[base + SLEEP] += cadence - period
            self.timeline.add(t + period, ready, SLEEP)
        penalty = self.c_fetch[pc]
        line = self.c_line[pc]
        if line != w.line:
            # sequential prefetch: only a jump to a line no wave of the CU group fetched yet waits for the L2
            delay = cu.icache.fetch_delay(line)
            if line != w.line + 1 and delay:
                penalty += delay
                self.timeline.add(ready, ready + delay, FETCH)
            w.line = line
        if penalty:                 # (the timeline shows the frequent 64-bit penalty as issued time)
            end = ready + penalty
            end += (simd.index - end) % period
            cells[base + FETCH] += end - ready
            ready = end
        w.acct = ready
        w.reason = CONFLICT       # if it does not issue as soon as it is ready, something else took the slot
        w.ready = ready
        pos = w.pos + 1
        w.pos = pos
        if pos < len(w.pcs):
            w.pc = w.pcs[pos]
            w.kind = self.c_kind[w.pc]
        if self.listeners:
            for listener in self.listeners:
                listener.on_issue(t, w.uid, pc, cu.index, simd.index)
        if op == OP_ENDPGM:
            w.end = ready
        elif op == OP_BARRIER and w.group.size > 1:
            self._barrier(w, ready)

    def _issue_other(self, w: Wave, cu, pc: int, op: int, t: int) -> int:
        """Everything but VALU; returns the wave's cadence (cycles until it may issue again)."""
        pos = w.pos
        if op == OP_SALU:
            cu.salu_issued += 1
            w.alu_done = t + self.period
            w.alu_defs = self.c_defs[pc]
        elif op <= OP_VATOMIC:          # SMEM and vector memory
            self._memory(w, cu, pc, op, t, pos)
        elif op == OP_LDS:
            access = w.mem.get(pos)
            w.lgkm.append(cu.lds.issue(t, access, w.execs[pos]))
            self.lds_bytes += w.execs[pos] * self._bytes_per_lane(access)
        elif op == OP_GDS or op == OP_MESSAGE:
            w.lgkm.append(t + self.spec.lds_latency_cycles)
        elif op == OP_EXPORT:
            cu.export_free = t + self.period
            w.exp.append(t + self.spec.export_cycles)
        elif op == OP_NOP or op == OP_SLEEP:
            return max(self.period, self.costs.wait_cycles[pc])
        return self.period

    def _barrier(self, w: Wave, ready: int) -> None:
        group = w.group
        w.reason = BARRIER
        w.ready = INF
        group.arrived.append(w)
        if len(group.arrived) >= group.live:
            self._release_barrier(group, ready)

    def _release_barrier(self, group: Group, t: int) -> None:
        release = t + self.spec.barrier_cycles
        for v in group.arrived:
            v.ready = self._align(max(release, v.acct), v.simd.index)
            self._schedule(v.simd, v.ready)
        group.arrived = []

    def _memory(self, w: Wave, cu, pc: int, op: int, t: int, pos: int) -> None:
        access = w.mem.get(pos)
        lanes = w.execs[pos]
        if op == OP_SMEM:
            cu.salu_issued += 1
            lines = self._lines(access) if access is not None else [-(pc + 1)]
            w.lgkm.append(t + cu.scalar.load_latency(lines))
            return
        if access is None:
            lines = self._fresh_lines(lanes)
            bytes_per_lane, pool = 4, self.pools["main"]
        else:
            lines = self._lines(access)
            bytes_per_lane = access.bytes_per_lane
            pool = self.pools.get(self.placement.get(access.buffer, "main"), self.pools["main"])
        done = cu.vmem.issue(t, lines, lanes, bytes_per_lane, op >= OP_VSTORE, pool)
        q = w.vmq
        if q and q[-1] > done:
            done = q[-1]          # vector memory returns in order
        q.append(done)
