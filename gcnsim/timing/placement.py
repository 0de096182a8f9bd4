"""The workgroup dispatcher (SPI), compiled: places workgroups, in dispatch order, on the CUs whose wave slots,
VGPRs, SGPRs, LDS and workgroup/barrier slots allow, walking the CUs round-robin across shader engines; a group's
waves all go to one CU, spread over its SIMDs (the SIMD with the most free wave slots first). Each shader engine
launches one wave every wave_launch_cycles. A wave's slot, VGPRs and SGPRs return when it ends (GCN frees them per
wave), the group's LDS, workgroup and barrier slots when its last wave ends; placement is retried at every wave end. (The static form of the same rule, for occupancy, is dispatcher.static_waves_per_simd.)"""
from __future__ import annotations

from .jit import njit
from .layout import (C_BARRIERS, C_GROUPS, C_LDS_AVAIL, C_WAVES, D_SGPRS, D_SLOTS, D_VGPRS, ERR_EMPTY_STREAM, EV_WAVE_START,
                     G_CU, G_LIVE, G_NARR, G_SIZE, P_BARRIER_SLOTS, P_CUS, P_ENGINES, P_GROUP_LIMIT, P_LOG, P_MAX_WAVES,
                     P_PERIOD, P_RES_LDS, P_RES_SGPRS, P_RES_VGPRS, P_SIMDS, P_WAVE_LAUNCH, P_WPG, S_NW, W_ACCT,
                     W_ALU_PC, W_GROUP, W_KIND, W_LINE, W_PC, W_PLACED, W_POS,
                     W_READY, W_REASON, W_REC, W_SIDX, W_SIMD, W_STATE, W_UID, WAVE_RESIDENT,
                     X_CURSOR, X_ERROR, X_ERROR_WAVE, X_NEXT_GROUP, X_UID)
from .result import LAUNCH
from .schedule import log_event, schedule


@njit
def _fits(st, c):
    """Choose the SIMD of each wave of one group on CU c into st.choice; False when it does not fit there now."""
    P = st.P
    wpg = P[P_WPG]
    if st.cu[c, C_GROUPS] >= P[P_GROUP_LIMIT] or st.cu[c, C_LDS_AVAIL] < P[P_RES_LDS]:
        return False
    if st.cu[c, C_WAVES] + wpg > P[P_MAX_WAVES]:
        return False
    if wpg > 1 and st.cu[c, C_BARRIERS] >= P[P_BARRIER_SLOTS]:
        return False
    simds = P[P_SIMDS]
    free = st.dfree
    for s in range(simds):
        for f in range(3):
            free[s, f] = st.dsl[c, s, f]
    for j in range(wpg):
        best = -1
        for s in range(simds):
            if free[s, D_SLOTS] > 0 and free[s, D_VGPRS] >= P[P_RES_VGPRS] and free[s, D_SGPRS] >= P[P_RES_SGPRS]:
                if best < 0 or free[s, D_SLOTS] > free[best, D_SLOTS]:
                    best = s
        if best < 0:
            return False
        free[best, D_SLOTS] -= 1
        free[best, D_VGPRS] -= P[P_RES_VGPRS]
        free[best, D_SGPRS] -= P[P_RES_SGPRS]
        st.choice[j] = best
    return True


@njit
def _commit(st, c, g, sign):
    """Take (sign 1) or return (sign -1) group g's resources on CU c."""
    P = st.P
    for j in range(P[P_WPG]):
        s = st.gs[g, j]
        st.dsl[c, s, D_SLOTS] -= sign
        st.dsl[c, s, D_VGPRS] -= sign * P[P_RES_VGPRS]
        st.dsl[c, s, D_SGPRS] -= sign * P[P_RES_SGPRS]
    st.cu[c, C_LDS_AVAIL] -= sign * P[P_RES_LDS]
    st.cu[c, C_GROUPS] += sign
    st.cu[c, C_WAVES] += sign * P[P_WPG]
    if P[P_WPG] > 1:
        st.cu[c, C_BARRIERS] += sign


@njit
def release_wave(st, g, j):
    """A wave's own resources (its wave slot, VGPRs and SGPRs) return when it ends: GCN frees them per wave."""
    P = st.P
    c = st.gr[g, G_CU]
    s = st.gs[g, j]
    st.dsl[c, s, D_SLOTS] += 1
    st.dsl[c, s, D_VGPRS] += P[P_RES_VGPRS]
    st.dsl[c, s, D_SGPRS] += P[P_RES_SGPRS]
    st.cu[c, C_WAVES] -= 1


@njit
def dispatcher_release(st, g):
    """The group's resources (LDS, its workgroup slot, a barrier slot) return when its last wave ends."""
    P = st.P
    c = st.gr[g, G_CU]
    st.cu[c, C_LDS_AVAIL] += P[P_RES_LDS]
    st.cu[c, C_GROUPS] -= 1
    if P[P_WPG] > 1:
        st.cu[c, C_BARRIERS] -= 1


@njit
def _start_wave(st, w, g, c, sidx, t, launch):
    P = st.P
    s = c * P[P_SIMDS] + sidx
    wv = st.wv
    for f in range(wv.shape[1]):
        wv[w, f] = 0
    if st.w_start[w + 1] == st.w_start[w]:
        st.x[X_ERROR] = ERR_EMPTY_STREAM
        st.x[X_ERROR_WAVE] = w
        return
    pc = st.pcs[st.w_start[w]]
    period = P[P_PERIOD]
    wv[w, W_POS] = 0
    wv[w, W_READY] = launch + (sidx - launch) % period
    wv[w, W_REASON] = LAUNCH
    wv[w, W_ACCT] = t
    wv[w, W_ALU_PC] = -1
    wv[w, W_LINE] = -1
    wv[w, W_PLACED] = t
    wv[w, W_PC] = pc
    wv[w, W_KIND] = st.c_kind[pc]
    wv[w, W_GROUP] = g
    wv[w, W_SIMD] = s
    wv[w, W_SIDX] = sidx
    wv[w, W_REC] = st.rec_start[w]
    wv[w, W_STATE] = WAVE_RESIDENT
    wv[w, W_UID] = st.x[X_UID]
    st.x[X_UID] += 1
    st.sw[s, st.sm[s, S_NW]] = w
    st.sm[s, S_NW] += 1
    schedule(st, s, wv[w, W_READY])
    if P[P_LOG]:
        log_event(st, EV_WAVE_START, launch, wv[w, W_UID], 0, c, sidx)


@njit
def place_groups(st, t):
    """Place as many next groups as fit now, and start their waves."""
    P = st.P
    ncu, wpg = P[P_CUS], P[P_WPG]
    ngroups = st.gr.shape[0]
    while st.x[X_NEXT_GROUP] < ngroups:
        c = -1
        for step in range(ncu):
            cand = (st.x[X_CURSOR] + step) % ncu
            if _fits(st, cand):
                c = cand
                break
        if c < 0:
            return
        g = st.x[X_NEXT_GROUP]
        for j in range(wpg):
            st.gs[g, j] = st.choice[j]
        _commit(st, c, g, 1)
        st.x[X_CURSOR] = (c + 1) % ncu
        st.gr[g, G_CU] = c
        st.gr[g, G_LIVE] = wpg
        st.gr[g, G_SIZE] = wpg
        st.gr[g, G_NARR] = 0
        se = c % P[P_ENGINES]
        first = st.g_first[g]
        for j in range(wpg):
            launch = max(t, st.se_next[se])
            st.se_next[se] = launch + P[P_WAVE_LAUNCH]
            if j < st.g_first[g + 1] - first:
                _start_wave(st, first + j, g, c, st.gs[g, j], t, launch)
        st.x[X_NEXT_GROUP] = g + 1
