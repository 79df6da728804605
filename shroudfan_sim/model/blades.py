"""Blade elements of the coaxial rotors (rotors.py) as a structure-of-arrays table, in
branch-free loops the compiler vectorises across the elements (AVX2: four elements per
instruction).

The table is one flat float64 array of NROWS rows of NE = 2 x 18 elements (upper rotor
first; in each rotor the 3 Gauss-Legendre radii x 6 azimuth steps of rotors.py): the
geometry rows depend on P only (element_table fills them once per batch call), the
polynomial pass writes the blade pitch and the affine U_T, U_P of every element, and the
sums of each pass are formed from per-element rows in the element order of the scalar code
before it, so that the arithmetic is the same operation for operation.  What differs: the
tanh (of the image saturation and of the post-stall lift) is computed here in arithmetic
(``tanh``: libm's tanh is a call, which keeps a loop scalar), within 2 ulp of math.tanh.

Equations (paper and rotors.py module notes): the blade element's U_T, U_P and pitch theta
(blade_polynomial: Eq. regime's blade-element side), the section's lift and in-plane force
with the post-stall law (section: Eqs. 1b before the factor sigma/2), the mirror-image
strength per element (image_strength: Eq. perturbative_parameter's tau series, saturated).
"""

import math

import numpy as np

from .ground import tau_of
from .jit import njit, njit_inline
from .params import PI
from .slots import CONTROLS

CI = CONTROLS.I

# 3-point Gauss-Legendre on [-1, 1]
_GL_X = (-0.7745966692414834, 0.0, 0.7745966692414834)
_GL_W = (0.5555555555555556, 0.8888888888888888, 0.5555555555555556)
NR = 3
NPSI = 6
NEL = NR * NPSI  # elements of one rotor
NE = 2 * NEL  # elements of both rotors, the table's row length
_CPSI = tuple(math.cos(2.0 * math.pi * k / NPSI) for k in range(NPSI))
_SPSI = tuple(math.sin(2.0 * math.pi * k / NPSI) for k in range(NPSI))

# rows of the table (offsets into the flat array): geometry from P (element_table) -- radius,
# quadrature weight, cos/sin psi, position (x, y, z) in R, unit vector of the blade motion,
# the twist term tw (r - r_ref), the rotation sense -- then the pitch and U_T = aT + bT lam,
# U_P = aP + bP lam of the polynomial pass, then the per-element terms each pass sums
_ROWS = (
    "rr wr cp sp x y z etx ety twist sense th aT bT aP bP g ut up al lift tang "
    "t0 t1 t2 t3 t4 t5 t6 aoa"
).split()
(_RR, _WR, _CP, _SP, _X, _Y, _Z, _ETX, _ETY, _TWI, _SEN, _TH, _AT, _BT, _AP, _BP,
 _G, _UT, _UP, _AL, _LIFT, _TANG,
 _T0, _T1, _T2, _T3, _T4, _T5, _T6, _AOA) = (NE * k for k in range(len(_ROWS)))  # fmt: skip
NROWS = len(_ROWS)
TABLE_SIZE = NROWS * NE

# tanh: Cephes' rational form below |x| = 0.625 (tanh.c: x + x^3 P(x^2) / Q(x^2)), above it
# 1 - 2 / (exp(2|x|) + 1) with exp = 2^n exp(r), |r| <= ln2 / 2, exp(r) by its [6/6] Pade form
_TP = (-9.64399179425052238628e-1, -9.92877231001918586564e1, -1.61468768441708447952e3)
_TQ = (1.12811678491632931402e2, 2.23548839060100448583e3, 4.84406305325125486048e3)
_LOG2E = 1.4426950408889634
_LN2_HI = 6.93147180369123816490e-01  # Cody-Waite split of ln 2 (fdlibm): n ln2_hi exact
_LN2_LO = 1.90821492927058770002e-10


@njit_inline
def tanh(x):
    """tanh(x) without a libm call, branch-free (a loop over elements vectorises): within 2
    ulp of math.tanh (test_rotors); exactly +-1 beyond |x| = 20, nan for nan."""
    z = abs(x)
    z = 20.0 if z > 20.0 else z
    z2 = z * z
    pn = z * z2 * ((_TP[0] * z2 + _TP[1]) * z2 + _TP[2])
    qd = ((z2 + _TQ[0]) * z2 + _TQ[1]) * z2 + _TQ[2]
    y = 2.0 * z
    n = np.floor(y * _LOG2E + 0.5)  # 1 <= n <= 58 (np.floor: a float, math.floor an int)
    r = (y - n * _LN2_HI) - n * _LN2_LO
    r2 = r * r
    ev = ((r2 * (1.0 / 665280.0) + 1.0 / 792.0) * r2 + 5.0 / 44.0) * r2 + 1.0
    od = r * ((r2 * (1.0 / 15840.0) + 1.0 / 66.0) * r2 + 0.5)
    # 2^n exactly: its bits, the biased exponent n + 1023 (int32 converts in one vector op)
    s = np.int64(np.int64(np.int32(n)) + 1023 << 52).view(np.float64)
    small = z < 0.625
    base = z if small else 1.0
    num = pn if small else -2.0 * (ev - od)  # exp(r) = (ev + od) / (ev - od)
    den = qd if small else s * (ev + od) + (ev - od)
    return math.copysign(base + num / den, x)


@njit
def image_constants(P):
    """The constants of image_strength, read from P once before an element loop (a load
    from P inside it could alias the table's stores and keep the loop scalar)."""
    k = P[PI.shroud_img] if P[PI.shrouded] > 0.5 else 1.0
    gk = P[PI.g_sat_0]
    return P[PI.g_img_0], P[PI.g_img_1], P[PI.g_img_2], k, gk, P[PI.g_sat_1] - gk


@njit_inline
def _image_series(c, h_over_r):
    """The image strength before its saturation: the tau series (times the shroud factor)."""
    g0, g1, g2, k, _, _ = c
    t = tau_of(h_over_r)
    return t * (g0 + t * (g1 + t * g2)) * k


@njit_inline
def _saturated(c, g):
    """g saturated smoothly above the knee g_k (image_strength), unchanged below it."""
    gk, span = c[4], c[5]
    a = abs(g)
    sat = gk + span * tanh((a - gk) / span)
    return (sat if g > 0.0 else -sat) if ((a > gk) & (span > 0.0)) else g


@njit
def image_strength(P, h_over_r):
    """Strength g of the rotors' mirror image: the image induces g w_D along lambda.

    g = sum_m g_m tau^m (the tau series of Eq. perturbative_parameter), times the shroud
    image factor when the hull is present, saturated smoothly above the knee g_k toward the
    bound g_max (rotor_ground.image_saturation): g_k + (g_max - g_k) tanh((g - g_k) /
    (g_max - g_k)), identical below the knee, C2 there (tanh'' (0) = 0), so that thrust and
    moments keep continuous height derivatives down to touchdown; g_max < 1 keeps the
    through-flow 1 - g positive.  Symmetric for g < 0.  Branch-free (selects).
    """
    c = image_constants(P)
    return _saturated(c, _image_series(c, h_over_r))


@njit
def fill_geometry(P, T):
    """The geometry rows of table T from P: per element its radius, quadrature weight, cos/sin
    psi, position (in R), the unit vector of the blade motion, the twist term and the sense."""
    e = P[PI.e_hub]
    half = 0.5 * (1.0 - e)
    tw = P[PI.twist]
    rref = P[PI.r_ref]
    for j in range(2):
        s = P[PI.sense_upper] if j == 0 else -P[PI.sense_upper]
        zj = (P[PI.z_upper] if j == 0 else P[PI.z_lower]) / P[PI.R]
        for kr in range(NR):
            rr = e + half * (_GL_X[kr] + 1.0)
            for kp in range(NPSI):
                i = j * NEL + kr * NPSI + kp
                cp = _CPSI[kp]
                sp = _SPSI[kp]
                T[_RR + i] = rr
                T[_WR + i] = half * _GL_W[kr] / NPSI
                T[_CP + i] = cp
                T[_SP + i] = sp
                T[_X + i] = rr * cp
                T[_Y + i] = rr * sp
                T[_Z + i] = zj
                T[_ETX + i] = -s * sp
                T[_ETY + i] = s * cp
                T[_TWI + i] = tw * (rr - rref)
                T[_SEN + i] = s


@njit
def element_table(P):
    """A new element table with its geometry rows filled (the scratch of rotor_system_into)."""
    T = np.empty(TABLE_SIZE)
    fill_geometry(P, T)
    return T


@njit_inline
def _element(T, i):
    """Element i's position (x, y, z, in R) and the unit vector of its blade motion."""
    return T[_X + i], T[_Y + i], T[_Z + i], T[_ETX + i], T[_ETY + i]


@njit
def _image_rows(P, h_eff, lx, ly, lz, T):
    """Row g: the image strength at every element's own height (image_strength), the tanh of
    the saturation in a second loop only when an element is past the knee."""
    R = P[PI.R]
    c = image_constants(P)
    n = 0
    for i in range(NE):
        g = _image_series(c, (h_eff - R * (lx * T[_X + i] + ly * T[_Y + i] + lz * T[_Z + i])) / R)
        T[_G + i] = g
        n += 1 if abs(g) > c[4] else 0
    if n > 0:
        for i in range(NE):
            T[_G + i] = _saturated(c, T[_G + i])


@njit
def blade_polynomial(P, U, rates, gam, duct, skew, gc, vz, lx, ly, lz, h_eff, ground, T):
    """The blade-element side of Eq. (regime), C_T,BE = c0 + c1 lam + c2 lam^2 (rotors.py).

    Each element sees gamma_p = gam + omega x r + g_p (duct lx, duct ly, lz) (lam - vz), with
    the image strength g_p from the element's own height (a tilted disk sees an inflow
    gradient), so U_T = aT + bT lam and U_P = aP + bP lam are affine in lam and the lift
    dL ~ a (theta U_T^2 - U_P U_T) is quadratic.  The table keeps theta, aT, bT, aP, bP of
    every element for the load pass.
    """
    a = P[PI.a]
    ph, qh, rh = rates
    gx, gy, gz = gam
    skx, sky = skew
    dA, dB = U[CI.lateral_cyclic], U[CI.longitudinal_cyclic]
    dC, dP = U[CI.collective], U[CI.differential_collective]
    if ground:
        _image_rows(P, h_eff, lx, ly, lz, T)
    for i in range(NE):
        x, y, zj, etx, ety = _element(T, i)
        rr = T[_RR + i]
        ox = qh * zj - rh * y
        oy = rh * x - ph * zj
        oz = ph * y - qh * x
        gp = gc + duct * (T[_G + i] - gc) if ground else gc
        let = duct * (lx * etx + ly * ety)
        aT = rr + (gx + ox) * etx + (gy + oy) * ety - gp * vz * let
        bT = gp * let
        aP = -(gz + oz) + gp * lz * vz
        bP = 1.0 - gp * lz - (skx * x + sky * y)
        th = dC - T[_SEN + i] * dP + T[_TWI + i] + dB * T[_CP + i] - dA * T[_SP + i]
        T[_TH + i] = th
        T[_AT + i] = aT
        T[_BT + i] = bT
        T[_AP + i] = aP
        T[_BP + i] = bP
        wa = T[_WR + i] * a
        T[_T0 + i] = wa * (th * aT * aT - aP * aT)
        T[_T1 + i] = wa * (2.0 * th * aT * bT - (aP * bT + bP * aT))
        T[_T2 + i] = wa * (th * bT * bT - bP * bT)
    c0 = 0.0
    c1 = 0.0
    c2 = 0.0
    for i in range(NE):  # in the element order (the sums of the scalar code, bit for bit)
        c0 += T[_T0 + i]
        c1 += T[_T1 + i]
        c2 += T[_T2 + i]
    k = 0.5 * P[PI.sigma]
    return c0 * k, c1 * k, c2 * k


@njit
def section_constants(P):
    """The constants of section(), read from P once before an element loop."""
    return P[PI.a], P[PI.cd0], P[PI.cd2], P[PI.a_lin], P[PI.a_sat], P[PI.cd_ps]


@njit_inline
def _linear_section(c, th, UT, UP):
    """The linear-lift part of section(): (lift, in-plane force, alpha, |alpha| (0 where
    U_T ~ 0), past alpha_lin)."""
    a, cd0, cd2, a_lin, _, _ = c
    lift = a * (th * UT * UT - UP * UT)
    tang = cd0 * UT * UT + cd2 * (th * UT - UP) ** 2 + a * (th * UT * UP - UP * UP)
    al = th - UP / UT
    aoa = abs(al)
    return lift, tang, al, (aoa if UT > 1e-3 else 0.0), (UT > 1e-3) & (aoa - a_lin > 0.0)


@njit_inline
def _post_stall(c, UT, UP, al):
    """The post-stall part of section() at angle of attack al past alpha_lin: (lift, in-plane
    force, Cl, the tanh of Cl)."""
    a, cd0, cd2, a_lin, w, cd_ps = c
    ex = abs(al) - a_lin
    t = tanh(ex / w)
    cl = a * (a_lin + w * t)
    cl = -cl if al < 0.0 else cl
    cd = cd0 + cd2 * al * al + cd_ps * ex * ex
    return cl * UT * UT, cd * UT * UT + cl * UT * UP, cl, t


@njit
def section(c, th, UT, UP):
    """Lift and in-plane force of a blade section (coefficient form, before sigma/2):
    linear lift dL ~ a (theta U_T^2 - U_P U_T) = a alpha U_T^2 up to |alpha| = alpha_lin, then
    Cl = sgn(alpha) a (alpha_lin + w tanh((|alpha| - alpha_lin)/w)) (saturating at Cl_max,
    continuous in value and slope; rotor.lift_saturation_width w) with the drag rise
    k_ps (|alpha| - alpha_lin)^2 (sources in config/vehicle.yaml); in-plane dH ~ Cd U_T^2 +
    Cl U_T U_P (the lift tilted by the inflow angle), which below alpha_lin is exactly the
    polynomial form of the module notes of rotors.py.  c: section_constants(P).  Returns
    (lift, in-plane force, |alpha|) (|alpha| = 0 where U_T ~ 0).  The element loops run its
    two parts (_linear_section, _post_stall) in two passes, the second only when a section
    is past alpha_lin."""
    lift, tang, al, aoa, past = _linear_section(c, th, UT, UP)
    if past:
        lift, tang, _, _ = _post_stall(c, UT, UP, al)
    return lift, tang, aoa


@njit
def loads(P, lam, T):
    """Force, moment (about the c.g.) and shaft torque of each rotor at the inflow lam, in the
    coefficient scaling of Eq. (1b) before the factor sigma/2, and its largest blade-section
    angle of attack: ((Fx, Fy, Fz, Mx, My, Mz, Q, max_aoa) upper, (...) lower).

    Per element (section()): lift along -z_B, in-plane force against the blade motion, at
    the element's position (x, y, z); summed in the element order of the scalar code."""
    c = section_constants(P)
    n = 0
    for i in range(NE):
        UT = T[_AT + i] + T[_BT + i] * lam
        UP = T[_AP + i] + T[_BP + i] * lam
        lift, tang, al, aoa, past = _linear_section(c, T[_TH + i], UT, UP)
        T[_UT + i] = UT
        T[_UP + i] = UP
        T[_AL + i] = al
        T[_AOA + i] = aoa
        T[_LIFT + i] = lift
        T[_TANG + i] = tang
        n += 1 if past else 0
    if n > 0:  # the post-stall law where a section is past alpha_lin
        a_lin = c[3]
        for i in range(NE):
            UT = T[_UT + i]
            al = T[_AL + i]
            lift, tang, _, _ = _post_stall(c, UT, T[_UP + i], al)
            past = (UT > 1e-3) & (abs(al) - a_lin > 0.0)
            T[_LIFT + i] = lift if past else T[_LIFT + i]
            T[_TANG + i] = tang if past else T[_TANG + i]
    for i in range(NE):
        wr = T[_WR + i]
        x, y, zj, etx, ety = _element(T, i)
        tang = T[_TANG + i]
        fx = -tang * etx * wr
        fy = -tang * ety * wr
        fz = -T[_LIFT + i] * wr
        T[_T0 + i] = fx
        T[_T1 + i] = fy
        T[_T2 + i] = fz
        T[_T3 + i] = y * fz - zj * fy  # r x f (frames.add_wrench)
        T[_T4 + i] = zj * fx - x * fz
        T[_T5 + i] = x * fy - y * fx
        T[_T6 + i] = T[_RR + i] * tang * wr
    return _rotor_sums(T, 0), _rotor_sums(T, NEL)


@njit
def _rotor_sums(T, i0):
    """The load pass's sums of one rotor (elements i0 .. i0 + NEL - 1), in element order."""
    Fx = Fy = Fz = Mx = My = Mz = Qs = 0.0
    m = 0.0
    for i in range(i0, i0 + NEL):
        Fx += T[_T0 + i]
        Fy += T[_T1 + i]
        Fz += T[_T2 + i]
        Mx += T[_T3 + i]
        My += T[_T4 + i]
        Mz += T[_T5 + i]
        Qs += T[_T6 + i]
        if T[_AOA + i] > m:
            m = T[_AOA + i]
    return Fx, Fy, Fz, Mx, My, Mz, Qs, m


@njit
def n_stalled(P, T, lam):
    """How many blade sections are past alpha_lin at inflow lam, as section() decides it (the
    stall test of rotors.rotor_system without the load pass)."""
    c = section_constants(P)
    n = 0
    for i in range(NE):
        UT = T[_AT + i] + T[_BT + i] * lam
        UP = T[_AP + i] + T[_BP + i] * lam
        n += 1 if _linear_section(c, T[_TH + i], UT, UP)[4] else 0
    return n


@njit
def stalled_thrust(P, T, lam):
    """The blade-element thrust with the post-stall sections, summed element by element
    (C_T,BE before the factor sigma/2, no longer a polynomial in lam), and its exact
    derivative: U_T, U_P are affine in lam (dU_T = bT, dU_P = bP); past alpha_lin
    d Cl = a (1 - tanh^2) d alpha, d alpha U_T^2 = U_P bT - bP U_T (U_P / U_T = th - alpha)."""
    c = section_constants(P)
    a, a_lin = c[0], c[3]
    n = 0
    for i in range(NE):
        th = T[_TH + i]
        bT = T[_BT + i]
        bP = T[_BP + i]
        UT = T[_AT + i] + bT * lam
        UP = T[_AP + i] + bP * lam
        lift, _, al, _, past = _linear_section(c, th, UT, UP)
        T[_UT + i] = UT
        T[_UP + i] = UP
        T[_AL + i] = al
        T[_T0 + i] = lift
        T[_T1 + i] = a * (2.0 * th * UT * bT - bP * UT - UP * bT)
        n += 1 if past else 0
    if n > 0:  # the post-stall law and its slope where a section is past alpha_lin
        for i in range(NE):
            UT = T[_UT + i]
            al = T[_AL + i]
            lift, _, cl, t = _post_stall(c, UT, T[_UP + i], al)
            dst = (a * (1.0 - t * t) * ((T[_TH + i] - al) * T[_BT + i] - T[_BP + i])
                   + 2.0 * cl * T[_BT + i]) * UT  # fmt: skip
            past = (UT > 1e-3) & (abs(al) - a_lin > 0.0)
            T[_T0 + i] = lift if past else T[_T0 + i]
            T[_T1 + i] = dst if past else T[_T1 + i]
    ct = 0.0
    dct = 0.0
    for i in range(NE):
        wr = T[_WR + i]
        ct += wr * T[_T0 + i]
        dct += wr * T[_T1 + i]
    return ct, dct
