"""Coaxial counter-rotating rigid rotors: blade-element loads and the inflow regime.

Coefficients are referred to rho pi R^2 (Omega R)^2 (forces) and rho pi R^3 (Omega R)^2
(moments), Eq. (1b); they are given in body axes with their own sign (C_ZT < 0 is upward
thrust) and C_T = -(C_ZT,u + C_ZT,l) is the system thrust coefficient.

Blade element (per rotor, rigid blades, steady aerodynamics, no tip loss and no mutual
rotor interference as in the paper): at radius r (in R) and body-fixed azimuth psi
(from x_B toward y_B) the blade pitch is
    theta = delta_C -/+ delta_P + theta_tw (r - r_ref) + delta_B cos psi - delta_A sin psi,
so that delta_B > 0 (aft) raises the lift ahead of the c.g. (nose up) and delta_A > 0
raises it on the left (right roll), identically for both rotors (each swash-plate phases
its own rotor), and delta_P > 0 adds pitch to the rotor whose reaction yaws the vehicle
to the right.  With U_T, U_P the tangential and through-disk velocities (in Omega R):
    lift     dL ~ a (theta U_T^2 - U_P U_T)
    in-plane dH ~ cd0 U_T^2 + cd2 (theta U_T - U_P)^2 + a (theta U_T U_P - U_P^2),
both polynomials in r (degree <= 5 in the torque) and trig polynomials in psi (degree <= 5
in the in-plane forces and hub moments), integrated *exactly* by 3-point Gauss-Legendre in
r on [e, 1] (exact to degree 5) and 6 equal azimuth steps (exact to trig degree 5) - the
analytical integration of the paper done by an exact quadrature.  Only the ground-image
term, which varies with the local height, makes the quadrature approximate (it is smooth
over the disk).

Regime (Eq. regime): C_T(blade element) = 2 lambda_i sqrt(gx^2 + gy^2 + (lambda_i - gz)^2),
which is the paper's 2 lambda_i sqrt(gamma^2 + lambda_i^2 - 2 gamma lambda_i sin alpha)
written with the components of gamma = (v + v_s) / (Omega R), gamma sin(alpha) = gz.

The computation is split into named steps, each a compiled function citing its equation:
inflow_environment (velocities at the disk: flight, shroud, ground images, wake skew,
dynamic ground effect), blades.blade_polynomial (the blade-element side of Eq. regime as
a polynomial in lambda_i), solve_regime (Eq. regime), blades.loads (Eqs. 1b, the
blade-element loads at the converged inflow) and write_outputs (dimensional loads, regime
flags); the output slots are named in slots.ROTOR_OUT.  The blade elements live in
blades.py as a structure-of-arrays table whose loops the compiler vectorises.

Ground effect: the mirror image induces g(h) w_D along lambda at every blade element
(g from the local height, so a tilted disk sees an inflow gradient), and the blade
elements see it through (u_s, v_s, w_s) as the paper says.  The momentum side keeps the
rotor's own induced velocity, as in Cheeseman & Bennett's image model: putting the image
inside the momentum balance as well makes lambda_i grow without bound as g -> 1 and the
thrust non-monotone in h below h/R ~ 0.6.  The duct reduces the flight velocity's in-plane
components at the disk by (1 + k_xy) (the paper's u_s, v_s) and passes only the fraction
shroud.image_inplane_factor of the image's in-plane velocity and of its non-uniformity
across the disk.
For a uniform inflow the blade-element thrust is a quadratic polynomial in lambda_i, so
the equation is solved by a bracketed Illinois iteration on a scalar function that is
cheap to evaluate; a bracket always exists (f -> +inf for lambda -> -inf and f -> -inf for
lambda -> +inf), so the solver never fails; it reports when the solution lies outside
the normal working state.
"""

import math

from .blades import blade_polynomial, element_table, image_strength, loads, n_stalled
from .blades import stalled_thrust
from .ground import tau_of
from .hull import duct_lift
from .jit import njit, njit_inline
from .params import PI
from .slots import CONTROLS, FLAG, ONE_ROTOR, ROTOR_OUT

RO = ROTOR_OUT.I  # rotor output slots
R1 = ONE_ROTOR.I  # slots of one rotor inside it (RO.upper + R1.CT, ...)
CI = CONTROLS.I
NROT_OUT = ROTOR_OUT.N

@njit
def _regime_residual(lam, b0, b1, b2, mu2, gz):
    """Eq. (regime) as f(lam) = C_T,BE(lam) - 2 lam sqrt(gx^2 + gy^2 + (lam - gz)^2), the
    blade-element side an exact quadratic b0 + b1 lam + b2 lam^2."""
    return b0 + b1 * lam + b2 * lam * lam - 2.0 * lam * math.sqrt(mu2 + (lam - gz) ** 2)


@njit
def _rotor_frame(P, j, dC, dP):
    """Rotation sense, hub height (in R) and collective of rotor j (0 upper, 1 lower)."""
    s = P[PI.sense_upper] if j == 0 else -P[PI.sense_upper]
    zj = (P[PI.z_upper] if j == 0 else P[PI.z_lower]) / P[PI.R]
    return s, zj, dC - s * dP


@njit_inline
def inflow_environment(P, u, v, w, p, q, r, lx, ly, lz, h, hdot):
    """Step 1: the velocities the disk sees, in Omega R (Eqs. regime, shroud and image terms).

    Returns (vel, rates, gam, duct, skew, gc, dyn, h_eff, ground, flags): the flight velocity
    (vx, vy, vz) and rates (ph, qh, rh) made dimensionless; gam = gamma = (v + v_s)/(Omega R)
    plus the hull image's velocity term; the duct's in-plane factor; the Coleman skew
    (kappa/mu) (gam_x, gam_y); the mirror-image strength at the disk centre; the dynamic
    ground-effect coefficient; the height used by the image (m) and the flags so far.
    """
    R = P[PI.R]
    Om = P[PI.omega]
    OR = Om * R
    sh = P[PI.shrouded]
    flags = 0
    vx, vy, vz = u / OR, v / OR, w / OR
    ground = math.isfinite(h)
    # below the validated envelope the image keeps following the height (its strength is
    # bounded by the saturation), as the hull's increments do; the state is flagged
    h_eff = max(h, 0.0) if ground else h
    if ground and h < P[PI.hr_min] * R:
        flags |= FLAG.below_ground_effect_envelope
    hr_c = h_eff / R if ground else math.inf
    # shroud-induced velocity at the disk centre, (u_s, v_s, w_s) = dv/dv . v; the duct's
    # influence matrix at the axis is diagonal by axial symmetry.
    sx = sh * P[PI.ks_xy] * vx
    sy = sh * P[PI.ks_xy] * vy
    sz = sh * P[PI.ks_z] * vz
    # the fraction of the ground image's in-plane velocity and of its non-uniformity across
    # the disk that passes the duct (1 for the free rotor): the duct turns the image flow into
    # its axis and evens out the ground's back-pressure over its exit (paper, Fig. 10: the
    # shroud-induced velocity reduces the C_XT and C_mT slopes)
    duct = 1.0 - sh * (1.0 - P[PI.ks_img])
    # ground influence on the flight-velocity term, d2v/(dlambda dv) lambda v: the image
    # doublet of the hull, which moves with the ground, induces along lambda a velocity
    # proportional to the approach speed lambda . v = -hdot (shrouded only)
    tc = tau_of(hr_c) if ground else 0.0
    gv = sh * tc * (P[PI.g_vel_0] + tc * (P[PI.g_vel_1] + tc * P[PI.g_vel_2]))
    ldv = -hdot / OR
    gx = vx + sx + gv * ldv * lx
    gy = vy + sy + gv * ldv * ly
    gz = vz + sz + gv * ldv * lz
    # wake skew (Coleman): first-harmonic inflow lambda_i (1 - kappa r cos(psi - psi_w)), psi_w
    # the direction of the in-plane flight velocity, kappa = tan(chi/2), tan(chi) = mu/lambda;
    # kappa/mu = 1/(lam_ref + sqrt(lam_ref^2 + mu^2)) is smooth at mu = 0 (lam_ref: hover inflow
    # ratio at the design weight, so that the regime stays a polynomial solve)
    lref = P[PI.lam_ref]
    kmu = P[PI.skew] / (lref + math.sqrt(lref * lref + gx * gx + gy * gy))
    # mirror-image induced velocity at the disk centre: g w_D lambda, w_D/OR = lambda_i - vz
    gc = image_strength(P, hr_c) if ground else 0.0
    # dynamic ground effect, Delta p = -rho dphi/dh V sin(gamma): the image of the rotor's
    # through-flow (a uniform source disk) at 2h, dphi/dh averaged over the disk = w_D s(tau)
    # with s = 2 tau^2 + c3 tau^3 + c4 tau^4 + c5 tau^5: 2 tau^2 -> R^2/(8 h^2) is the exact
    # far field (an image point source), c3..c5 fit the distributed disk (reference.py);
    # on the disk area Delta C_T = -g_dyn s(tau) (lambda_i - vz) hdot/OR (affine in lambda_i).
    dyn = 0.0
    if ground:
        td = tau_of(h_eff / R)
        sd = (
            td
            * td
            * (2.0 + td * (P[PI.g_dyn_s_0] + td * (P[PI.g_dyn_s_1] + td * P[PI.g_dyn_s_2])))
        )
        dyn = -P[PI.g_dyn] * sd * hdot / OR
    return (
        (vx, vy, vz),
        (p / Om, q / Om, r / Om),
        (gx, gy, gz),
        duct,
        (kmu * gx, kmu * gy),
        gc,
        dyn,
        h_eff,
        ground,
        flags,
    )


@njit_inline
def solve_regime(b0, b1, b2, mu2, gz):
    """Step 3: Eq. (regime), b0 + b1 lam + b2 lam^2 = 2 lam sqrt(mu2 + (lam - gz)^2), by a
    bracketed Illinois iteration.  f(0) = b0 and f -> -/+inf for lam -> +/-inf, so a bracket
    on the side of 0 given by the sign of b0 always exists.  Returns (lam, iterations,
    converged)."""
    if b0 == 0.0:
        return 0.0, 0, True
    if b0 > 0.0:
        lo, flo, hi = 0.0, b0, 0.02
        for _ in range(80):
            fhi = _regime_residual(hi, b0, b1, b2, mu2, gz)
            if fhi < 0.0:
                break
            lo, flo = hi, fhi
            hi *= 2.0
    else:
        hi, fhi, lo = 0.0, b0, -0.02
        for _ in range(80):
            flo = _regime_residual(lo, b0, b1, b2, mu2, gz)
            if flo > 0.0:
                break
            hi, fhi = lo, flo
            lo *= 2.0
    if flo == 0.0:
        return lo, 0, True
    if fhi == 0.0:
        return hi, 0, True
    side = 0
    lam = lo
    for it in range(1, 101):
        lam = (lo * fhi - hi * flo) / (fhi - flo)
        fl = _regime_residual(lam, b0, b1, b2, mu2, gz)
        if fl == 0.0 or (hi - lo) < 1e-13 * (1.0 + abs(lam)) or abs(fl) < 1e-15:
            return lam, it, True
        if (fl > 0.0) == (flo > 0.0):
            lo, flo = lam, fl
            if side == -1:
                fhi *= 0.5
            side = -1
        else:
            hi, fhi = lam, fl
            if side == 1:
                flo *= 0.5
            side = 1
    return lam, 100, False


@njit
def _stalled_residual(P, T, lam, dyn, vz, mu2, gz):
    """Eq. (regime) with the post-stall blade sections: C_T,BE(lam) summed element by element
    (blades.stalled_thrust, no longer a polynomial) + the dynamic ground effect, minus the
    momentum side (the residual of _stalled_residual_slope, for solve_regime_stalled)."""
    return _stalled_residual_slope(P, T, lam, dyn, vz, mu2, gz)[0]


@njit
def solve_regime_stalled(P, T, lam0, dyn, vz, mu2, gz, b1, b2):
    """Eq. (regime) when blade elements stall, on the element-by-element residual f, from the
    linear-lift solution lam0 (f -> -/+inf for lam -> +/-inf because the post-stall lift is
    bounded, so a root exists).  Returns (lam, residual evaluations after f(lam0), converged).

    1. First step: Newton from lam0 with the slope of the linear-lift residual there (b1 + 2 b2
       lam0 minus the momentum side's derivative; b1, b2 the blade polynomial's linear and
       quadratic coefficients with the dynamic ground effect), which the stalled slope is
       close to; then secant steps (at most 4x the last one) until f changes sign, doubling
       the step where the secant is unusable.
    2. In the bracket: secant steps on the last two iterates (superlinear, Press et al. 2007,
       Numerical Recipes 3rd ed. ch. 9.2), replaced by bisection when the secant point falls
       outside the bracket or |f| has not halved (the safeguard of Brent-Dekker, ch. 9.3).
    3. Stop on the tolerance of solve_regime: f = 0, a bracket narrower than 1e-13 (1 + |lam|)
       or |f| < 1e-15.
    """
    f0 = _stalled_residual(P, T, lam0, dyn, vz, mu2, gz)
    if abs(f0) < 1e-15:  # the linear solution already meets the tolerance (marginal stall)
        return lam0, 0, True
    q = math.sqrt(mu2 + (lam0 - gz) ** 2)
    s_lin = b1 + 2.0 * b2 * lam0 - 2.0 * q - 2.0 * lam0 * (lam0 - gz) / q
    sgn = 1.0 if f0 > 0.0 else -1.0  # f > 0: the root lies above lam0 (f decreasing)
    step = abs(f0 / s_lin) if s_lin < 0.0 else 0.0
    if not (step > 0.0 and step < 1.0):
        step = 0.02 + 0.25 * abs(lam0)
    xa, fa = lam0, f0  # previous iterate
    xb = lam0 + sgn * step
    fb = _stalled_residual(P, T, xb, dyn, vz, mu2, gz)
    n = 1
    while (fb > 0.0) == (f0 > 0.0) and abs(fb) >= 1e-15:
        if n >= 60:
            return xb, n, False
        d = xb - xa
        nxt = 2.0 * d
        if fb != fa:
            sec = -fb * d / (fb - fa)
            if sec * d > 0.0:  # the secant continues in the same direction
                nxt = min(sec, 4.0 * d) if d > 0.0 else max(sec, 4.0 * d)
        xa, fa = xb, fb
        xb = xb + nxt
        fb = _stalled_residual(P, T, xb, dyn, vz, mu2, gz)
        n += 1
    if abs(fb) < 1e-15:  # converged from one side (the secant steps of the search)
        return xb, n, True
    # bracket: f(lo) > 0 > f(hi)
    lo, hi = (xb, xa) if fb > 0.0 else (xa, xb)
    for it in range(100):
        x = xb - fb * (xb - xa) / (fb - fa) if fb != fa else 0.5 * (lo + hi)
        if not (min(lo, hi) < x < max(lo, hi)) or abs(fb) > 0.5 * abs(fa):
            x = 0.5 * (lo + hi)
        fx = _stalled_residual(P, T, x, dyn, vz, mu2, gz)
        n += 1
        if fx > 0.0:
            lo = x
        else:
            hi = x
        xa, fa, xb, fb = xb, fb, x, fx
        if fx == 0.0 or abs(hi - lo) < 1e-13 * (1.0 + abs(x)) or abs(fx) < 1e-15:
            return x, n, True
    return xb, n, False


@njit
def _stalled_residual_slope(P, T, lam, dyn, vz, mu2, gz):
    """Eq. (regime) with the post-stall blade sections (+ the dynamic ground effect, minus the
    momentum side): the residual f and its exact derivative d f / d lam (blades.stalled_thrust
    gives the blade side and its slope), for the Newton steps of solve_regime_newton."""
    ct, dct = stalled_thrust(P, T, lam)
    k = 0.5 * P[PI.sigma]
    q = math.sqrt(mu2 + (lam - gz) ** 2)
    f = ct * k + dyn * (lam - vz) - 2.0 * lam * q
    return f, dct * k + dyn - 2.0 * q - 2.0 * lam * (lam - gz) / q


@njit
def solve_regime_newton(P, T, lam0, lam_prev, dyn, vz, mu2, gz, b1, b2):
    """Eq. (regime) with the post-stall sections by a safeguarded Newton iteration on the
    exact slope (_stalled_residual_slope), started from the previous evaluation's inflow
    lam_prev when it is close to the linear-lift solution lam0 (a warm start: 2-3
    residuals instead of 5), else from lam0.  Every residual narrows a bracket
    f(lo) > 0 > f(hi); a Newton point outside it is replaced by bisection.  Stops on the
    tolerance of solve_regime: f = 0 or |f| < 1e-15, a bisection step below 1e-13 (1 + |lam|),
    or a Newton step below 1e-9 (1 + |lam|), whose point is then off the root by about
    (f''/2f') step^2 < 1e-15 (quadratic convergence; |f''/2f'| is O(10) here).
    If Newton finds no bracket in 12 residuals it hands over to solve_regime_stalled
    (from lam0).  Returns (lam, residual evaluations, converged)."""
    x = lam0
    if math.isfinite(lam_prev) and abs(lam_prev - lam0) <= 0.25 * abs(lam0) + 0.01:
        x = lam_prev
    lo, hi = -math.inf, math.inf
    for n in range(1, 13):
        f, d = _stalled_residual_slope(P, T, x, dyn, vz, mu2, gz)
        if f == 0.0 or abs(f) < 1e-15:
            return x, n, True
        if f > 0.0:
            lo = x
        else:
            hi = x
        xn = x - f / d if d < 0.0 else math.nan
        tol = 1e-9  # a Newton step: the error left after it is ~ (f''/2f') step^2
        if not (lo < xn < hi):  # no slope, or outside the bracket (nan fails too)
            if not (math.isfinite(lo) and math.isfinite(hi)):
                break
            xn = 0.5 * (lo + hi)
            tol = 1e-13  # a bisection: the bracket is the error
        if abs(xn - x) < tol * (1.0 + abs(xn)):
            return xn, n, True
        x = xn
    lam, n2, ok = solve_regime_stalled(P, T, lam0, dyn, vz, mu2, gz, b1, b2)
    return lam, n + n2, ok


@njit_inline
def _write_rotor(out, base, loads, k_rot, fscale, mscale, Om):
    """One rotor's slots (RO.upper or RO.lower) from its coefficient-form loads."""
    Fx, Fy, Fz, Mx, My, Mz, Qs = loads
    out[base + R1.force_X] = Fx * k_rot * fscale
    out[base + R1.force_Y] = Fy * k_rot * fscale
    out[base + R1.force_Z] = Fz * k_rot * fscale
    out[base + R1.moment_L] = Mx * k_rot * mscale
    out[base + R1.moment_M] = My * k_rot * mscale
    out[base + R1.moment_N] = Mz * k_rot * mscale
    ct = -Fz * k_rot
    cq = Qs * k_rot
    out[base + R1.CT] = ct
    out[base + R1.CQ] = cq
    out[base + R1.thrust] = ct * fscale
    out[base + R1.torque] = cq * mscale
    out[base + R1.power] = cq * mscale * Om


@njit_inline
def _duct_lift_power(P, u, w, w_i, rho, mscale, Om, out):
    """The duct (hull) lift paid for in shaft power (factor hull.duct_lift_power; 0 = the
    paper's form, where the hull's lift is free).  Momentum theory of the ideal ducted fan
    (Pereira, Hover and wind-tunnel testing of shrouded rotors, PhD thesis, U. Maryland 2008,
    ch. 1): P = T^(3/2) / sqrt(4 rho A sigma_d) with T_rotor / T = 1 / (2 sigma_d), i.e.
    P = (T_rotor + T_duct) w_D with w_D the free-rotor through-flow at T_rotor, which is
    what the regime equation gives; the rotors' momentum power is T_rotor w_D, so the duct's
    lift T_duct (hull.duct_lift) costs T_duct w_D more.  Charged as induced torque, shared
    in proportion to the rotors' thrusts (P_i,j = T_j dw), with its yaw reaction."""
    w_D = w_i - w
    T_d = duct_lift(w_D, w, rho, P)
    if T_d <= 0.0 or w_D <= 0.0:
        return
    dP = P[PI.k_dpow] * T_d * w_D
    tu = max(out[RO.upper + R1.thrust], 0.0)
    tl = max(out[RO.lower + R1.thrust], 0.0)
    fu = tu / (tu + tl) if tu + tl > 0.0 else 0.5
    for j in range(2):
        base = RO.upper if j == 0 else RO.lower
        s, _, _ = _rotor_frame(P, j, 0.0, 0.0)
        dQ = dP * (fu if j == 0 else 1.0 - fu) / Om
        out[base + R1.torque] += dQ
        out[base + R1.power] += dQ * Om
        out[base + R1.CQ] += dQ / mscale
        out[base + R1.moment_N] -= s * dQ  # the blade torque's reaction, M_z = -s Q


@njit_inline
def write_outputs(P, u, v, w, vz, lam, dyn, rho, upper, lower, max_aoa, gc, it, flags, out):
    """Step 5: dimensional loads (Eq. 1b scaling rho pi R^2 (Omega R)^2, times R for moments),
    system totals and the regime flags of Fig. 2 (normal working state, vortex ring, stall)."""
    R = P[PI.R]
    Om = P[PI.omega]
    OR = Om * R
    k_rot = 0.5 * P[PI.sigma]
    fscale = rho * math.pi * R * R * OR * OR
    mscale = fscale * R
    _write_rotor(out, RO.upper, upper, k_rot, fscale, mscale, Om)
    _write_rotor(out, RO.lower, lower, k_rot, fscale, mscale, Om)
    if P[PI.k_dpow] > 0.0 and P[PI.shrouded] > 0.5:
        _duct_lift_power(P, u, w, lam * OR, rho, mscale, Om, out)
    for i in range(6):  # force X, Y, Z then moment L, M, N of each rotor, summed
        out[RO.force + i] = out[RO.upper + R1.force_X + i] + out[RO.lower + R1.force_X + i]
    out[RO.CT] = out[RO.upper_CT] + out[RO.lower_CT]
    out[RO.CQ] = out[RO.upper_CQ] + out[RO.lower_CQ]
    out[RO.lambda_i] = lam
    out[RO.w_i] = lam * OR
    out[RO.thrust] = out[RO.CT] * fscale
    out[RO.torque] = out[RO.CQ] * mscale
    out[RO.power] = out[RO.torque] * Om
    out[RO.dCT_dynamic] = dyn * (lam - vz)
    if max_aoa > P[PI.stall]:
        flags |= FLAG.blade_stall
    w_D = (lam - vz) * OR
    if w_D <= 0.0 or lam <= 0.0:
        flags |= FLAG.outside_normal_working_state
    T = out[RO.thrust]
    if T > 0.0:
        vh = math.sqrt(T / (2.0 * rho * math.pi * R * R))
        # working states of axial descent (Leishman 2006 ch. 2), with little edgewise speed:
        # the vortex-ring band 0.25 < w/vh < 1.8, then the turbulent wake state (1.8 - 2)
        # and the windmill brake state (w/vh > 2), where the flow through the disk reverses
        # and the normal-state momentum solution used here is not valid (one flag)
        if math.sqrt(u * u + v * v) < 0.7 * vh:
            if 0.25 * vh < w < 1.8 * vh:
                flags |= FLAG.vortex_ring_state
            elif w >= 1.8 * vh:
                flags |= FLAG.windmill_brake_state
    out[RO.flags] = flags
    out[RO.max_aoa] = max_aoa
    out[RO.image_strength] = gc
    out[RO.iterations] = it


_NO_LOADS = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@njit
def rotor_system(air, rates, U, ground, rho, P, out):
    """Loads of the two rotors into ``out`` (slots.ROTOR_OUT, SI units, body axes).

    air = (u, v, w): air-relative velocity of the c.g. (body axes, m/s); rates = (p, q, r)
    (rad/s); U: the four controls (slots.CONTROLS, rad); ground = (lx, ly, lz, h, hdot): the
    ground normal in body axes, the height of the c.g. above the ground along it (m, inf out
    of ground effect) and its rate (m/s).
    """
    T = element_table(P)
    rotor_system_into(air, rates, U, ground, rho, P, out, T, math.nan, 0.0)


@njit
def rotor_system_into(air, rates, U, ground, rho, P, out, T, lam_prev, aoa_prev):
    """rotor_system with the caller's element table ``T`` (blades.element_table(P): its
    geometry rows filled from this P; no allocation) and the previous evaluation of the same
    vehicle as a hint: its inflow lam_prev (the warm start of the post-stall solve) and its
    largest blade angle aoa_prev (nan and 0: none).  The hints change the work, not the
    equations."""
    u, v, w = air
    lx, ly, lz, h, hdot = ground
    vel, rr, gam, duct, skew, gc, dyn, h_eff, on_ground, flags = inflow_environment(
        P, u, v, w, rates[0], rates[1], rates[2], lx, ly, lz, h, hdot
    )
    vz = vel[2]
    c0, c1, c2 = blade_polynomial(
        P, U, rr, gam, duct, skew, gc, vz, lx, ly, lz, h_eff, on_ground, T
    )
    # the dynamic ground effect's pressure on the disk adds dyn (lam - vz) to C_T (affine);
    # the momentum side keeps flight and shroud-induced velocity only (the image is external
    # to the rotor's momentum balance, see the module notes)
    mu2 = gam[0] * gam[0] + gam[1] * gam[1]
    lam, it, converged = solve_regime(c0 - dyn * vz, c1 + dyn, c2, mu2, gam[2])
    a_lin = P[PI.a_lin]
    up = lo = _NO_LOADS
    if aoa_prev > a_lin:
        # stalled at the previous evaluation: test the blade angles first (the numbers
        # section() computes, so the same decision) rather than integrate the loads twice
        stalled = n_stalled(P, T, lam) > 0
    else:
        up, lo = loads(P, lam, T)
        stalled = max(up[7], lo[7]) > a_lin
    if stalled:
        # past the linear lift range the blade thrust is no longer the polynomial: re-solve
        # element by element (the exact polynomial solve stays where no element stalls) and
        # integrate the loads again at that inflow
        lam, it2, converged = solve_regime_newton(
            P, T, lam, lam_prev, dyn, vz, mu2, gam[2], c1 + dyn, c2
        )
        it += it2
    if stalled or aoa_prev > a_lin:
        up, lo = loads(P, lam, T)
    if not converged:
        flags |= FLAG.regime_not_converged
    k_rot = 0.5 * P[PI.sigma]
    # the dynamic ground effect acts as a pressure on the disk, half on each rotor
    dz = 0.5 * dyn * (lam - vz) / k_rot
    upper = (up[0], up[1], up[2] - dz, up[3], up[4], up[5], up[6])
    lower = (lo[0], lo[1], lo[2] - dz, lo[3], lo[4], lo[5], lo[6])
    write_outputs(
        P, u, v, w, vz, lam, dyn, rho, upper, lower, max(up[7], lo[7]), gc, it, flags, out
    )
