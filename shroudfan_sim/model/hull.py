"""Hull (toroidal shroud) aerodynamics, in and out of ground effect.

The paper's coefficients are referred to (1/2) rho V_f^2 S (forces) and (1/2) rho V_f^2 S D
(moments), with V_f^2 = V^2 cos^2 alpha + w_D^2.  Because V_f^2 F_0 = w_D^2,
V_f^2 F_1 = V w_D and V_f^2 F_2 = V^2 (Eq. F123), the loads are computed in the
dimensional form  (1/2) rho S sum_m w_D^(2-m) V^m (...), which is the same algebra without
a division by V, and the coefficients are reported as load / ((1/2) rho V_f^2 S).

The unit vector of the velocity (u_hat, v_hat, w_hat) = (cos a cos bx, cos a sin bx, sin a)
enters every term multiplied by a V_f^2 F_m = w_D^(2-m) V^m; each product is written in the
exact dimensional form where it is regular at V = 0 (V_f^2 F_1 w_hat = w_D w, V_f^2 F_2 u_hat
= V u, V_f^2 F_2 u_hat w_hat = u w, V_f^2 F_1 sin(gamma) = w_D hdot, ...), and with
V -> V_r = sqrt(V^2 + V_reg^2) only where the paper's form is singular or not differentiable
at hover (w_D^2 u_hat, w_D u_hat w_hat = w_D u w / V, w_D^2 sin(gamma), ...): the heave
damping F_1 Z_1 sin(alpha) -> w_D w is then exact at hover, continuous with forward flight.
"""

import math
from collections import namedtuple

from .jit import njit, njit_inline
from .params import PI, hull_ge as _ge

# the slots of the ground-effect tables of Eqs. (cforce_lagr)-(cmoment_lagr), one per letter
_A, _B, _C, _D, _E, _G, _H, _L = (
    PI.ge_A,
    PI.ge_B,
    PI.ge_C,
    PI.ge_D,
    PI.ge_E,
    PI.ge_G,
    PI.ge_H,
    PI.ge_L,
)
_N, _P, _Q, _R, _S, _T, _U, _V = (
    PI.ge_N,
    PI.ge_P,
    PI.ge_Q,
    PI.ge_R,
    PI.ge_S,
    PI.ge_T,
    PI.ge_U,
    PI.ge_V,
)

# the result of hull_loads: force (N) and moment (N m) in body axes, V_f (m/s), k and the
# coefficients of Eq. (aero_coeff) plus the ground-effect increments
HullLoads = namedtuple(
    "HullLoads", ("X", "Y", "Z", "L", "M", "N", "Vf", "k", "CX", "CY", "CZ", "Cl", "Cm", "Cn")
)


@njit
def duct_lift(w_D, w, rho, P):
    """Upward axial lift of the duct (N, > 0 up): the through-flow terms F_0 Z_0 + F_1 Z_1
    sin(alpha) of Eq. (aero_coeff) in dimensional form, -(1/2) rho S (Z_0 w_D^2 + Z_1 w_D w)
    (the inlet-lip suction the through-flow w_D induces; the edgewise Z_21, Z_22 terms are
    the hull's wing-like lift, not the duct's).  Charged in power by rotors.write_outputs."""
    return -0.5 * rho * P[PI.S] * w_D * (P[PI.Z0] * w_D + P[PI.Z1] * w)


@njit_inline
def _out_of_ground_effect(u, v, w, w_D, a1_2, a2_1, q0, rho, P):
    """Step 1: (X, Y, Z, L, M) out of ground effect, Eq. (aero_coeff) projected with beta_x,
    plus the through-flow's momentum drag (hull.momentum_drag)."""
    # C_X = Cbar_X cos(bx), C_Y = Cbar_X sin(bx); sin(2a) cos(bx) = 2 w_hat u_hat.
    X = q0 * (P[PI.X1] * a2_1 * 2.0 * w * u + P[PI.X2] * a1_2 * u)
    Y = q0 * (P[PI.X1] * a2_1 * 2.0 * w * v + P[PI.X2] * a1_2 * v)
    Z = q0 * (P[PI.Z21] * (u * u + v * v) + P[PI.Z22] * w * w) - duct_lift(w_D, w, rho, P)
    # momentum (ram) drag of the through-flow, not in the paper (factor hull.momentum_drag,
    # 0 = the paper's form): the air swallowed at mdot = rho pi R^2 |w_D| leaves along the
    # duct axis, so its in-plane momentum mdot (u, v) is removed, D_m = mdot V_perp, acting
    # at the c.g. here (ram drag of a ducted fan in edgewise flow: Ko, Ohanian & Gelhausen,
    # "Ducted fan UAV modeling and simulation in preliminary design", AIAA 2007-6375;
    # momentum drag of the propeller/fan in edgewise flow, McCormick, Aerodynamics of V/STOL
    # Flight, 1967).  Odd in (u, v), no side force at v = 0.
    if P[PI.k_mdrag] != 0.0:
        R = P[PI.R]
        mdot = P[PI.k_mdrag] * rho * math.pi * R * R * abs(w_D)
        X -= mdot * u
        Y -= mdot * v
    # C_l = -Cbar_m sin(bx), C_m = Cbar_m cos(bx), C_n = 0
    D = P[PI.D]
    Mbar_u = q0 * D * (P[PI.M1] * a2_1 * 2.0 * w * u + P[PI.M2] * a1_2 * u)
    Mbar_v = q0 * D * (P[PI.M1] * a2_1 * 2.0 * w * v + P[PI.M2] * a1_2 * v)
    return X, Y, Z, -Mbar_v, Mbar_u


@njit_inline
def _rotary(u, v, w, p, q, r, W0, w_D, Vf, Vf2, Vr, rho, P):
    """Step 2: the increments (X, Y, Z, L, M) of the rotary derivatives, Eqs. (rotary),
    (rotary1); rates made dimensionless by D/(2 V_f) (V_f > 0)."""
    S = P[PI.S]
    D = P[PI.D]
    # each M_ij, K_ij times one unit-vector component, Eq. (rotary1):
    # F_1 x_hat = w_D x / V_f^2 exactly, F_0 x_hat with V -> V_r (singular at hover)
    b0 = W0 / (Vf2 * Vr)
    b1 = w_D / Vf2
    M11 = P[PI.M11_0] * b0 + P[PI.M11_1] * b1
    M33 = P[PI.M33_0] * b0 + P[PI.M33_1] * b1
    K11 = P[PI.K11_0] * b0 + P[PI.K11_1] * b1
    K12 = P[PI.K12_0] * b0 + P[PI.K12_1] * b1
    K33 = P[PI.K33_0] * b0 + P[PI.K33_1] * b1
    qf = 0.25 * rho * Vf * S * D  # (1/2) rho Vf^2 S * D/(2 Vf)
    return (
        qf * (M33 * w * q - M11 * v * r),
        qf * (-M33 * w * p + M11 * u * r),
        qf * (M11 * v * p - M11 * u * q),
        qf * D * (K12 * w * p + (K33 - K11) * w * q + ((K33 - K11) * v - K12 * u) * r),
        qf * D * ((K11 - K33) * w * p + K12 * w * q + ((K11 - K33) * u - K12 * v) * r),
    )


@njit_inline
def _ground_sums(u, v, w, lx, ly, lz, tau, hdot, W0, W1, W2, a1_0, a1_1, a1_2, a2_0, a2_1, Vr, P):
    """Step 3: the sums (cx, cy, cz, cl, cm) over m = 0..2, n = 1..3 of the ground-effect
    increments, Eqs. (cforce_lagr), (cmoment_lagr), before the factor (1/2) rho S (D)."""
    # sin(gamma) = hdot / V is one more unit-vector factor: W_m times k of them is
    # w_D^(2-m) V^(m-k) times the components, V -> V_r where m < k (module notes)
    cx = 0.0
    cy = 0.0
    cz = 0.0
    cl = 0.0
    cm = 0.0
    for m in range(3):
        Wm = W0 if m == 0 else (W1 if m == 1 else W2)
        c1 = a1_0 if m == 0 else (a1_1 if m == 1 else a1_2)  # W_m / V
        c2 = a2_0 if m == 0 else (a2_1 if m == 1 else 1.0)  # W_m / V^2
        c3 = c2 / Vr if m < 2 else 1.0 / Vr  # W_m / V^3
        tn = 1.0
        for n in range(1, 4):
            tn *= tau
            f = Wm * tn
            A = _ge(P, _A, m, n)
            B = _ge(P, _B, m, n)
            C = _ge(P, _C, m, n)
            Dd = _ge(P, _D, m, n)
            E = _ge(P, _E, m, n)
            G = _ge(P, _G, m, n)
            H = _ge(P, _H, m, n)
            Ll = _ge(P, _L, m, n)
            Nn = _ge(P, _N, m, n)
            Pp = _ge(P, _P, m, n)
            Qq = _ge(P, _Q, m, n)
            Rr = _ge(P, _R, m, n)
            Ss = _ge(P, _S, m, n)
            T = _ge(P, _T, m, n)
            U = _ge(P, _U, m, n)
            Vv = _ge(P, _V, m, n)
            # f x_hat = tn c1 x, f x_hat y_hat = tn c2 x y, f x_hat sg = tn c2 x hdot, ...
            g1 = tn * c1
            g2 = tn * c2
            g3 = tn * c3
            cx += (A * g1 * u + f * B * lx) + (C * g2 * u + Dd * g1 * lx) * hdot
            cy += (A * g1 * v + f * B * ly) + (C * g2 * v + Dd * g1 * ly) * hdot
            cz += (E * g1 * w + f * G * lz) + (H * g2 * w + Ll * g1 * lz) * hdot
            cl += (Nn * g1 * v + Pp * g2 * v * w + Qq * lz * g1 * v + f * Rr * ly) + (
                Ss * g2 * v + T * g3 * v * w + U * lz * g2 * v + Vv * g1 * ly
            ) * hdot
            cm -= (Nn * g1 * u + Pp * g2 * u * w + Qq * lz * g1 * u + f * Rr * lx) + (
                Ss * g2 * u + T * g3 * u * w + U * lz * g2 * u + Vv * g1 * lx
            ) * hdot
    return cx, cy, cz, cl, cm


@njit_inline
def _centre_shift(dX, dY, dZ, dL, dM, Z_inf, tau, P):
    """Step 4: (dL, dM) with the moment of the aerodynamic-centre shift r_AG / R =
    zeta (dX, dY, 0) / Z_inf, Eq. (chi); its moment r_AG x dF has no z component, as
    Eq. (force_moment) requires."""
    R = P[PI.R]
    zeta = P[PI.chi_0] + tau * (P[PI.chi_1] + tau * (P[PI.chi_2] + tau * P[PI.chi_3]))
    if zeta != 0.0 and abs(Z_inf) > 1e-6:
        xa = R * zeta * dX / Z_inf
        ya = R * zeta * dY / Z_inf
        ra = math.sqrt(xa * xa + ya * ya)
        if ra > R:  # keep the a.c. within the rotor radius
            xa *= R / ra
            ya *= R / ra
        dL += ya * dZ
        dM -= xa * dZ
    return dL, dM


@njit
def hull_loads(u, v, w, p, q, r, w_i, lx, ly, lz, tau, hdot, rho, P):
    """Hull force (X, Y, Z) and moment (L, M, N) in body axes, N and N m.

    u, v, w: air-relative velocity of the c.g. in body axes; p, q, r: body rates;
    w_i: induced velocity of the equivalent actuator disk; (lx, ly, lz): ground normal in
    body axes (lambda); tau: ground-effect parameter (0 out of ground effect);
    hdot: rate of change of height above the ground (V sin gamma of the paper, m/s).

    Returns a HullLoads (X, Y, Z, L, M, N, Vf, k, CX, CY, CZ, Cl, Cm, Cn).
    """
    S = P[PI.S]
    D = P[PI.D]
    V = math.sqrt(u * u + v * v + w * w)
    w_D = w_i - w  # nomenclature: w_D = w_i - V sin(alpha)
    Vf2 = u * u + v * v + w_D * w_D  # V_f^2 = u^2 + v^2 + (w - w_i)^2
    Vf = math.sqrt(Vf2)
    Vr = math.sqrt(V * V + P[PI.v_reg] * P[PI.v_reg])
    # V_f^2 F_m(k, alpha) = w_D^(2-m) V^m  (Eq. F123)
    W0 = w_D * w_D
    W1 = V * w_D
    W2 = V * V
    # W_m times one unit-vector component is a1_m times the velocity component, times two
    # components a2_m times their product: exact (W_m / V, W_m / V^2) where regular at V = 0,
    # V -> V_r where the paper's form is singular (module notes)
    a1_0, a1_1, a1_2 = W0 / Vr, w_D, V
    a2_0, a2_1 = W0 / (Vr * Vr), w_D / Vr
    q0 = 0.5 * rho * S

    X, Y, Z, L, M = _out_of_ground_effect(u, v, w, w_D, a1_2, a2_1, q0, rho, P)
    Z_inf = Z
    if Vf > 1e-9:
        rX, rY, rZ, rL, rM = _rotary(u, v, w, p, q, r, W0, w_D, Vf, Vf2, Vr, rho, P)
        X += rX
        Y += rY
        Z += rZ
        L += rL
        M += rM

    # --- ground-effect increments, Eqs. (cforce_lagr), (cmoment_lagr) ----------------------
    dX = 0.0
    dY = 0.0
    dZ = 0.0
    dL = 0.0
    dM = 0.0
    if tau > 0.0:
        cx, cy, cz, cl, cm = _ground_sums(
            u, v, w, lx, ly, lz, tau, hdot, W0, W1, W2, a1_0, a1_1, a1_2, a2_0, a2_1, Vr, P
        )
        dX = q0 * cx
        dY = q0 * cy
        dZ = q0 * cz
        dL, dM = _centre_shift(dX, dY, dZ, q0 * D * cl, q0 * D * cm, Z_inf, tau, P)
    X += dX
    Y += dY
    Z += dZ
    L += dL
    M += dM
    N = 0.0  # C_n = 0 and Delta C_n = 0 (axial symmetry)

    if Vf > 1e-9:
        qd = 0.5 * rho * Vf2 * S
        CX, CY, CZ = X / qd, Y / qd, Z / qd
        Cl, Cm, Cn = L / (qd * D), M / (qd * D), 0.0
    else:
        CX = CY = CZ = Cl = Cm = Cn = 0.0
    k = V / w_D if w_D > 1e-9 else math.inf
    return HullLoads(X, Y, Z, L, M, N, Vf, k, CX, CY, CZ, Cl, Cm, Cn)
