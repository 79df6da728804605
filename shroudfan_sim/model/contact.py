"""Contact of the landing gear and of the hull rim with the ground or deck plane.

Each contact point (body axes) that lies beyond the plane feels a normal force pushing it out
(d: penetration along the plane's normal, d_dot its rate relative to the moving plane) and a
friction force bounded by Coulomb's mu F_n (not in the paper: the landing gear is this
simulator's addition).

A landing-gear foot is the end of a preloaded leg with a pad under it (``normal_law``), d its
stroke: the pad's spring k carries the foot up to the leg's preload F_p (at d_b = F_p / k);
beyond it the leg strokes on its spring k_l, F_n = F_p + k_l (d - d_b) (the force-stroke curve
of a preloaded shock strut with a tyre, Currey 1988, ch. 5: it rises fast and then stays
nearly flat, which takes a drop's energy at a lower peak than a linear spring); its damper
c d_dot acts in full once the pad is compressed (c min(1, d / d_b) d_dot: zero at the instant
of touch, so the load starts from zero, continuous in d and d_dot), r times stronger in
extension (recoil damping against the rebound); beyond the leg's travel ``stroke`` a stiff
stop (bottoming).  A vehicle at rest below the preload sits on the pads at W / (n k).  The
peak load of a touchdown is then the preload and the leg spring's k_l times the stroke used
plus the damper's part; the energy it took the area under F(d).  The hull rim is the linear
F_n = max(0, k d + c d_dot) of the hull structure.

Friction is elasto-plastic (a stiction spring with a Coulomb cap, the "bristle" picture of
Dahl 1968 / Dupont et al. 2002): a point that touches down is anchored where it touched
(E's ``anchor`` slots, an offset from the deck point, so that the anchor moves with the
deck also inside an integration step, and ``held``); while it sticks, a tangential
spring k_t and damper c_t (k_t, c_t = ratio x the normal k, c) pull it back to its anchor,
so a vehicle on a slope within the friction cone (tan(slope) < mu) stays put with a few
millimetres of spring deflection instead of creeping; when the spring force would exceed
mu F_n the point slides and its anchor is dragged along at the Coulomb limit
(``update_anchors``, once per integration step; within a step the anchors are fixed).  A
point with no anchor (the first step of a touchdown, or stiction off) gets the memoryless
regularised Coulomb force -mu F_n v_t / max(|v_t|, v_slip).  The anchors follow the deck's
translation; its rotation about the deck point is neglected over a step.
The gear points are the feet of four legs; the hull rim is sampled at N_RIM points on its
outer edge, stiffer, so that a tipped-over vehicle rests on its hull rather than passing
through the deck.
"""

import math

from .frames import add_wrench
from .jit import njit
from .ground import GP, NGROUND, is_present
from .params import PI, gear_point
from .slots import ENV, N_CONTACT, N_RIM

EI = ENV.I
# the anchor of point j: E[_A0 + _STRIDE * j + (_N | _E | _D)]
_A0 = EI.anchor
_STRIDE = EI.anchor_1_n - EI.anchor_0_n
_N, _E, _D = EI.anchor_0_n - _A0, EI.anchor_0_e - _A0, EI.anchor_0_d - _A0
_CR = tuple(math.cos(2.0 * math.pi * k / N_RIM) for k in range(N_RIM))
_SR = tuple(math.sin(2.0 * math.pi * k / N_RIM) for k in range(N_RIM))


@njit
def _point_position(C, pn, pe, pd, bx, by, bz):
    """Position (NED) of a body point (bx, by, bz)."""
    return (
        pn + C[0] * bx + C[1] * by + C[2] * bz,
        pe + C[3] * bx + C[4] * by + C[5] * bz,
        pd + C[6] * bx + C[7] * by + C[8] * bz,
    )


@njit
def _penetration(G, xn, xe, xd):
    """Depth of a point beyond the plane along its normal (> 0: in contact)."""
    return (
        (xn - G[GP.point_n]) * G[GP.normal_n]
        + (xe - G[GP.point_e]) * G[GP.normal_e]
        + (xd - G[GP.point_d]) * G[GP.normal_d]
    )


@njit
def normal_law(d, dd, law):
    """Normal force (N) of a contact point at depth d > 0 (m) moving into the plane at dd
    (m/s); ``law`` = (k, c, d_b, k_leg, d_ramp, rebound, stroke, k_stop): spring k up to d_b,
    k_leg beyond, damping c (times ``rebound`` in extension) ramped in over d_ramp, a stop
    k_stop beyond ``stroke`` (the module's docstring); 0 when it would pull."""
    k, c, d_b, k_leg, d_ramp, rebound, stroke, k_stop = law
    if d <= d_b:
        f = k * d  # the pad (or the rim's structure)
    else:
        f = k * d_b + k_leg * (d - d_b)  # the preloaded leg stroking (Currey 1988, ch. 5)
    ramp = d / d_ramp if d < d_ramp else 1.0  # the damper acts once the pad is compressed
    f += c * ramp * (rebound if dd < 0.0 else 1.0) * dd  # recoil damping in extension
    if d > stroke:
        f += k_stop * (d - stroke)  # the leg bottomed: its stop (assumed linear)
    return f if f > 0.0 else 0.0


@njit
def _normal(G, C, vn, ve, vd, p, q, r, bx, by, bz, d, law):
    """Normal force of a point at depth d > 0: (F_n, its velocity relative to the deck, the
    normal part of that); ``law``: that of normal_law."""
    wx = q * bz - r * by
    wy = r * bx - p * bz
    wz = p * by - q * bx
    rvn = vn + C[0] * wx + C[1] * wy + C[2] * wz - G[GP.velocity_n]
    rve = ve + C[3] * wx + C[4] * wy + C[5] * wz - G[GP.velocity_e]
    rvd = vd + C[6] * wx + C[7] * wy + C[8] * wz - G[GP.velocity_d]
    dd = rvn * G[GP.normal_n] + rve * G[GP.normal_e] + rvd * G[GP.normal_d]
    fn = normal_law(d, dd, law)
    return fn, rvn, rve, rvd, dd


@njit
def _point(E, j, C, pn, pe, pd, vn, ve, vd, p, q, r, bx, by, bz, G, law, mu, vslip, kt, ct):
    """Force (NED) on contact point j (normal ``law`` as _normal; kt, ct: its stiction spring
    and damper); returns (fn, fe, fd, F_normal)."""
    xn, xe, xd = _point_position(C, pn, pe, pd, bx, by, bz)
    d = _penetration(G, xn, xe, xd)
    if d <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    fnorm, rvn, rve, rvd, dd = _normal(G, C, vn, ve, vd, p, q, r, bx, by, bz, d, law)
    if fnorm <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    nx, ny, nz = G[GP.normal_n], G[GP.normal_e], G[GP.normal_d]
    tn = rvn - dd * nx
    te = rve - dd * ny
    td = rvd - dd * nz
    cap = mu * fnorm
    a = _A0 + _STRIDE * j
    if kt > 0.0 and E[EI.held + j] > 0.5:
        # stuck: tangential spring to the anchor and damper, capped at mu F_n
        sn = xn - G[GP.point_n] - E[a + _N]  # the anchor is held relative to the deck point
        se = xe - G[GP.point_e] - E[a + _E]
        sd = xd - G[GP.point_d] - E[a + _D]
        sdn = sn * nx + se * ny + sd * nz
        ftn = -kt * (sn - sdn * nx) - ct * tn
        fte = -kt * (se - sdn * ny) - ct * te
        ftd = -kt * (sd - sdn * nz) - ct * td
        ft = math.sqrt(ftn * ftn + fte * fte + ftd * ftd)
        if ft > cap:
            ftn *= cap / ft
            fte *= cap / ft
            ftd *= cap / ft
    else:
        # not anchored: Coulomb against the sliding velocity, linear below v_slip
        sl = math.sqrt(tn * tn + te * te + td * td)
        if sl < vslip:
            sl = vslip
        ftn = -cap * tn / sl
        fte = -cap * te / sl
        ftd = -cap * td / sl
    return -fnorm * nx + ftn, -fnorm * ny + fte, -fnorm * nz + ftd, fnorm


@njit
def _clearance(G, C, pn, pe, pd):
    """A cheap bound that lets a point clear of the plane skip the exact test: the plane
    normal in body axes lambda = C^T n, the c.g. height h and a rounding margin.  Body point
    b lies at depth b . lambda - h (what _penetration computes, up to rounding, which the
    margin covers by orders of magnitude), so b . lambda < h - margin means no contact."""
    nx, ny, nz = G[GP.normal_n], G[GP.normal_e], G[GP.normal_d]
    gx, gy, gz = G[GP.point_n], G[GP.point_e], G[GP.point_d]
    h = (gx - pn) * nx + (gy - pe) * ny + (gz - pd) * nz
    margin = 1e-9 * (1.0 + abs(pn) + abs(pe) + abs(pd) + abs(gx) + abs(gy) + abs(gz))
    return (
        C[0] * nx + C[3] * ny + C[6] * nz,
        C[1] * nx + C[4] * ny + C[7] * nz,
        C[2] * nx + C[5] * ny + C[8] * nz,
        h - margin,
    )


@njit
def _all_clear(P, lx, ly, lz, h_clear):
    """No contact point can pass the plane's clear test of _clearance: the farthest of them
    from the c.g. (the bounding sphere of the feet and the rim, |b . lambda| <= |b| |lambda|,
    the factor covering the rounding of either side) lies within h_clear.  Then each
    point's own test would skip it, so the loops are skipped with the same result."""
    r2 = P[PI.rim_r] * P[PI.rim_r] + P[PI.rim_z] * P[PI.rim_z]
    for i in range(int(P[PI.n_gear])):
        bx, by, bz = gear_point(P, i)
        r2 = max(r2, bx * bx + by * by + bz * bz)
    return math.sqrt(r2 * (lx * lx + ly * ly + lz * lz)) * (1.0 + 1e-12) < h_clear


@njit
def gear_law(P):
    """The normal_law of a landing-gear leg and its damping (for the stiction damper)."""
    d_b = P[PI.gear_breakout]
    law = (
        P[PI.gear_k],
        P[PI.gear_c],
        d_b,
        P[PI.gear_k_leg],
        d_b,
        P[PI.gear_rebound],
        P[PI.gear_stroke],
        P[PI.gear_k_stop],
    )
    return law, P[PI.gear_c]


@njit
def _contact_point(P, i):
    """Body position, normal_law and damping of contact point i (feet, then rim)."""
    ng = int(P[PI.n_gear])
    if i < ng:
        bx, by, bz = gear_point(P, i)
        law, c = gear_law(P)
        return bx, by, bz, law, c
    j = i - ng
    k, c = P[PI.rim_k], P[PI.rim_c]
    law = (k, c, math.inf, k, 0.0, 1.0, math.inf, 0.0)  # linear, damped from the touch
    return P[PI.rim_r] * _CR[j], P[PI.rim_r] * _SR[j], P[PI.rim_z], law, P[PI.rim_c]


@njit
def update_anchors(C, pn, pe, pd, vn, ve, vd, p, q, r, E, P, dt):
    """After an integration step: anchor a point that has just touched where it is (kept as
    an offset from the deck point, so the anchor rides with the deck), drag the anchor of a
    sliding point to the Coulomb limit |k_t s_t| = mu F_n, and free a point that has left
    the deck.  (``dt``: the step, kept in the signature of the stepper.)"""
    G = E[EI.ground : EI.ground + NGROUND]
    kt_ratio = P[PI.kt_ratio]
    if not is_present(G):
        for j in range(N_CONTACT):
            E[EI.held + j] = 0.0
        return
    nx, ny, nz = G[GP.normal_n], G[GP.normal_e], G[GP.normal_d]
    lx, ly, lz, h_clear = _clearance(G, C, pn, pe, pd)
    ng = int(P[PI.n_gear])
    if _all_clear(P, lx, ly, lz, h_clear):  # every point clear: freed, as the loop frees it
        for i in range(ng + N_RIM):
            E[EI.held + i] = 0.0
        return
    for i in range(ng + N_RIM):
        bx, by, bz, law, c = _contact_point(P, i)
        if bx * lx + by * ly + bz * lz < h_clear:  # clear of the plane (_clearance)
            E[EI.held + i] = 0.0
            continue
        xn, xe, xd = _point_position(C, pn, pe, pd, bx, by, bz)
        d = _penetration(G, xn, xe, xd)
        fnorm = 0.0
        if d > 0.0:
            fnorm = _normal(G, C, vn, ve, vd, p, q, r, bx, by, bz, d, law)[0]
        a = _A0 + _STRIDE * i
        if fnorm <= 0.0 or kt_ratio <= 0.0:
            E[EI.held + i] = 0.0
            continue
        if E[EI.held + i] < 0.5:
            E[a + _N] = xn - G[GP.point_n]
            E[a + _E] = xe - G[GP.point_e]
            E[a + _D] = xd - G[GP.point_d]
            E[EI.held + i] = 1.0
            continue
        # the anchor rides with the deck point (it is kept as an offset from it)
        sn = xn - G[GP.point_n] - E[a + _N]
        se = xe - G[GP.point_e] - E[a + _E]
        sd = xd - G[GP.point_d] - E[a + _D]
        sdn = sn * nx + se * ny + sd * nz
        sn -= sdn * nx
        se -= sdn * ny
        sd -= sdn * nz
        st = math.sqrt(sn * sn + se * se + sd * sd)
        smax = P[PI.mu] * fnorm / (kt_ratio * law[0])
        if st > smax:
            f = 1.0 - smax / st
            E[a + _N] += f * sn
            E[a + _E] += f * se
            E[a + _D] += f * sd


@njit
def contact_loads(C, pn, pe, pd, vn, ve, vd, p, q, r, E, P):
    """Total contact force and moment about the c.g. in body axes, and the number of
    points in contact: (X, Y, Z, L, M, N, n_contact, normal force sum)."""
    X = Y = Z = L = M = N = 0.0
    ncon = 0
    fsum = 0.0
    G = E[EI.ground : EI.ground + NGROUND]
    if not is_present(G):
        return X, Y, Z, L, M, N, ncon, fsum
    ng = int(P[PI.n_gear])
    kt_ratio = P[PI.kt_ratio]
    lx, ly, lz, h_clear = _clearance(G, C, pn, pe, pd)
    if _all_clear(P, lx, ly, lz, h_clear):
        return X, Y, Z, L, M, N, ncon, fsum
    for i in range(ng + N_RIM):
        bx, by, bz, law, c = _contact_point(P, i)
        if bx * lx + by * ly + bz * lz < h_clear:  # clear of the plane (_clearance)
            continue
        xn, xe, xd = _point_position(C, pn, pe, pd, bx, by, bz)
        if _penetration(G, xn, xe, xd) <= 0.0:
            continue  # the common case, decided before the call
        fn_, fe_, fd_, nf = _point(
            E,
            i,
            C,
            pn,
            pe,
            pd,
            vn,
            ve,
            vd,
            p,
            q,
            r,
            bx,
            by,
            bz,
            G,
            law,
            P[PI.mu],
            P[PI.v_slip],
            kt_ratio * law[0],
            kt_ratio * c,
        )
        if nf > 0.0:
            ncon += 1
            fsum += nf
            # to body axes: C^T f
            fx = C[0] * fn_ + C[3] * fe_ + C[6] * fd_
            fy = C[1] * fn_ + C[4] * fe_ + C[7] * fd_
            fz = C[2] * fn_ + C[5] * fe_ + C[8] * fd_
            X, Y, Z, L, M, N = add_wrench(X, Y, Z, L, M, N, fx, fy, fz, bx, by, bz)
    return X, Y, Z, L, M, N, ncon, fsum


def contact_points(values):
    """(gear (n, 3), rim (N_RIM, 3)): the body-axis (FRD, from the c.g.) contact points of the
    kernels above, from the vehicle's validated values (contact.gear_points, the hull rim at
    geometry.rim_radius / rim_offset_z sampled where _CR/_SR put it)."""
    import numpy as np

    gear = np.asarray(values["contact.gear_points"], dtype=float)
    rim = np.stack(
        [
            values["geometry.rim_radius"] * np.array(_CR),
            values["geometry.rim_radius"] * np.array(_SR),
            np.full(N_RIM, values["geometry.rim_offset_z"]),
        ],
        axis=1,
    )
    return gear, rim
