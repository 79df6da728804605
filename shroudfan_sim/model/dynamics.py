"""Vehicle assembly, 6-DOF equations of motion (Eqs. motion equations, after Etkin) and a
fixed-step RK4 integrator, as compiled kernels over a batch of N vehicles.

State of the integrator (13): NED position (x, y, z), body velocity (u, v, w), attitude
quaternion body->NED (q0..q3), body rates (p, q, r).  The quaternion never meets the
theta = +-90 deg singularity; the paper's Euler-angle form (12 states in its order
u, v, w, phi, theta, psi, p, q, r, x, y, z) is kept for trim and linearisation and shares
every load and acceleration with the quaternion form.

Environment (slots.ENV): wind in NED, the ground plane (slots.GROUND), the altitude of the
NED origin above sea level (for the ISA density), and an external disturbance force and
moment in body axes (a payload release, a tether, a test torque).  Every slot of the state,
the environment and the output row is named in slots.py.
"""

import math

import numpy as np

from .atmosphere import G0, density
from .contact import contact_loads, update_anchors
from .frames import dcm_from_quat, quat_from_euler
from .ground import NGROUND, plane_geometry, tau_of
from .hull import hull_loads
from .jit import get_num_threads, njit, njit_parallel, prange
from .params import PI
from .blades import element_table
from .rotors import NROT_OUT, rotor_system_into
from .slots import ENV, EULER_STATE, EULER_STATE_NAMES, FLAG, GROUND, OUT, STATE, STATE_NAMES  # noqa: F401

NSTATE = STATE.N
NCTRL = 4
NENV = ENV.N
NOUT = OUT.N
NWORK = max(NOUT, NENV, NSTATE)  # scratch row of rk4_step
EI = ENV.I  # environment slots: E[EI.wind_n], E[EI.ground], E[EI.altitude], ...
OI = OUT.I  # output slots: out[OI.rot_thrust], out[OI.hull_force_X], ...
SI = STATE.I  # state slots: x[SI.position_n], x[SI.quat_w], ...
XI = EULER_STATE.I
GP = GROUND.I
_G = EI.ground  # first slot of the ground plane inside E
_ROT = OI.rot  # first slot of the rotor block inside OUT
# the wrench sums below run over force then moment components of each group
for _g in ("total", "hull", "rot", "contact"):
    assert OUT.spans[_g + "_force"][1] == OUT.spans[_g + "_moment"][0], _g


@njit
def _loads(pn, pe, pd, C, u, v, w, p, q, r, U, E, P, out, T, lam_prev, aoa_prev):
    """Hull + rotors + contact loads for one vehicle; fills ``out``, returns the inertial
    velocity.  T, lam_prev, aoa_prev: the rotors' scratch and hints (rotor_system_into)."""
    # inertial velocity (the position equations of Eqs. motion equations)
    vn = C[0] * u + C[1] * v + C[2] * w
    ve = C[3] * u + C[4] * v + C[5] * w
    vd = C[6] * u + C[7] * v + C[8] * w
    # air-relative velocity in body axes: v - C^T wind
    wn, we, wdn = E[EI.wind_n], E[EI.wind_e], E[EI.wind_d]
    ua = u - (C[0] * wn + C[3] * we + C[6] * wdn)
    va = v - (C[1] * wn + C[4] * we + C[7] * wdn)
    wa = w - (C[2] * wn + C[5] * we + C[8] * wdn)
    rho = density(E[EI.altitude] - pd)
    # ground: height of the c.g., its rate, and lambda = C^T n
    G = E[_G : _G + NGROUND]
    h, hdot = plane_geometry(G, pn, pe, pd, vn, ve, vd)
    nx, ny, nz = G[GP.normal_n], G[GP.normal_e], G[GP.normal_d]
    lx = C[0] * nx + C[3] * ny + C[6] * nz
    ly = C[1] * nx + C[4] * ny + C[7] * nz
    lz = C[2] * nx + C[5] * ny + C[8] * nz
    hr = h / P[PI.R] if math.isfinite(h) else math.inf
    tau = tau_of(hr)

    rot = out[_ROT : _ROT + NROT_OUT]
    rotor_system_into(
        (ua, va, wa), (p, q, r), U, (lx, ly, lz, h, hdot), rho, P, rot, T, lam_prev, aoa_prev
    )
    w_i = out[OI.rot_w_i]
    if P[PI.shrouded] > 0.5:
        hl = hull_loads(ua, va, wa, p, q, r, w_i, lx, ly, lz, tau, hdot, rho, P)
        X, Y, Z, L, M, N = hl.X, hl.Y, hl.Z, hl.L, hl.M, hl.N
        Vf, k, CX, CY, CZ, Cl, Cm, Cn = hl.Vf, hl.k, hl.CX, hl.CY, hl.CZ, hl.Cl, hl.Cm, hl.Cn
    else:
        X = Y = Z = L = M = N = CX = CY = CZ = Cl = Cm = Cn = 0.0
        Vf = math.sqrt(ua * ua + va * va + (wa - w_i) ** 2)
        k = math.sqrt(ua * ua + va * va + wa * wa) / max(w_i - wa, 1e-9)
    out[OI.hull_force_X] = X
    out[OI.hull_force_Y] = Y
    out[OI.hull_force_Z] = Z
    out[OI.hull_moment_L] = L
    out[OI.hull_moment_M] = M
    out[OI.hull_moment_N] = N
    cX, cY, cZ, cL, cM, cN, ncon, fsum = contact_loads(C, pn, pe, pd, vn, ve, vd, p, q, r, E, P)
    out[OI.contact_force_X] = cX
    out[OI.contact_force_Y] = cY
    out[OI.contact_force_Z] = cZ
    out[OI.contact_moment_L] = cL
    out[OI.contact_moment_M] = cM
    out[OI.contact_moment_N] = cN
    out[OI.contact_points] = ncon
    out[OI.contact_normal_force] = fsum
    for i in range(6):  # the six wrench components of each group, in the same order
        out[OI.total_force + i] = (
            out[OI.hull_force + i] + out[OI.rot_force + i] + out[OI.contact_force + i]
        )
    out[OI.V_f] = Vf
    out[OI.k] = k
    out[OI.hull_coef_CX] = CX
    out[OI.hull_coef_CY] = CY
    out[OI.hull_coef_CZ] = CZ
    out[OI.hull_coef_Cl] = Cl
    out[OI.hull_coef_Cm] = Cm
    out[OI.hull_coef_Cn] = Cn
    V = math.sqrt(ua * ua + va * va + wa * wa)
    alpha = math.atan2(wa, math.sqrt(ua * ua + va * va))  # sin a = w / V
    out[OI.airspeed] = V
    out[OI.alpha] = alpha
    out[OI.beta_x] = math.atan2(va, ua)
    out[OI.w_D] = w_i - wa
    out[OI.height] = h
    out[OI.h_over_r] = hr
    out[OI.tau] = tau
    out[OI.hdot] = hdot
    out[OI.lambda_x] = lx
    out[OI.lambda_y] = ly
    out[OI.lambda_z] = lz
    out[OI.density] = rho
    flags = int(out[OI.rot_flags])
    if V > P[PI.v_max] or math.sqrt(p * p + q * q + r * r) > P[PI.rate_max]:
        flags |= FLAG.outside_flight_envelope
    if V > 1.0 and (k > P[PI.id_k_max] or alpha < P[PI.id_alpha_0] or alpha > P[PI.id_alpha_1]):
        flags |= FLAG.outside_identified_envelope
    out[OI.flags] = flags
    return vn, ve, vd


@njit
def _accelerations(out, E, C, u, v, w, p, q, r, P):
    """Body accelerations of Eqs. (motion equations): loads from ``out``, the external
    disturbance of ``E`` and gravity."""
    m = P[PI.mass]
    Ix, Iy, Iz, Ixz = P[PI.Ix], P[PI.Iy], P[PI.Iz], P[PI.Ixz]
    X = out[OI.total_force_X] + E[EI.ext_force_X]
    Y = out[OI.total_force_Y] + E[EI.ext_force_Y]
    Z = out[OI.total_force_Z] + E[EI.ext_force_Z]
    L = out[OI.total_moment_L] + E[EI.ext_moment_L]
    M = out[OI.total_moment_M] + E[EI.ext_moment_M]
    N = out[OI.total_moment_N] + E[EI.ext_moment_N]
    # gravity in body axes: C^T (0, 0, g) = g (-sin th, cos th sin ph, cos th cos ph)
    gx = G0 * C[6]
    gy = G0 * C[7]
    gz = G0 * C[8]
    ud = X / m + gx - q * w + r * v
    vd = Y / m + gy - r * u + p * w
    wd = Z / m + gz - p * v + q * u
    det = Ix * Iz - Ixz * Ixz
    a1 = Ixz * p * q + (Iy - Iz) * q * r + L
    a3 = -Ixz * q * r + (Ix - Iy) * p * q + N
    pd = (a1 * Iz + a3 * Ixz) / det
    qd = (Ixz * (r * r - p * p) + (Iz - Ix) * p * r + M) / Iy
    rd = (a3 * Ix + a1 * Ixz) / det
    return ud, vd, wd, pd, qd, rd


@njit
def derivs(x, U, E, P, out, xd):
    """Time derivative of the 13-state (quaternion) form; fills ``out`` with the loads."""
    _derivs(x, U, E, P, out, xd, element_table(P), math.nan, 0.0)


@njit
def _derivs(x, U, E, P, out, xd, T, lam_prev, aoa_prev):
    """derivs with the rotors' scratch and hints of rotor_system_into."""
    q0, q1, q2, q3 = x[SI.quat_w], x[SI.quat_x], x[SI.quat_y], x[SI.quat_z]
    nq = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    q0 /= nq
    q1 /= nq
    q2 /= nq
    q3 /= nq
    C = dcm_from_quat(q0, q1, q2, q3)
    u, v, w = x[SI.velocity_u], x[SI.velocity_v], x[SI.velocity_w]
    p, q, r = x[SI.rates_p], x[SI.rates_q], x[SI.rates_r]
    vn, ve, vd = _loads(
        x[SI.position_n],
        x[SI.position_e],
        x[SI.position_d],
        C,
        u,
        v,
        w,
        p,
        q,
        r,
        U,
        E,
        P,
        out,
        T,
        lam_prev,
        aoa_prev,
    )
    ud, vdd, wd, pd, qd, rd = _accelerations(out, E, C, u, v, w, p, q, r, P)
    xd[SI.position_n] = vn
    xd[SI.position_e] = ve
    xd[SI.position_d] = vd
    xd[SI.velocity_u] = ud
    xd[SI.velocity_v] = vdd
    xd[SI.velocity_w] = wd
    xd[SI.quat_w] = 0.5 * (-q1 * p - q2 * q - q3 * r)
    xd[SI.quat_x] = 0.5 * (q0 * p + q2 * r - q3 * q)
    xd[SI.quat_y] = 0.5 * (q0 * q + q3 * p - q1 * r)
    xd[SI.quat_z] = 0.5 * (q0 * r + q1 * q - q2 * p)
    xd[SI.rates_p] = pd
    xd[SI.rates_q] = qd
    xd[SI.rates_r] = rd


@njit
def derivs_euler(x, U, E, P, out, xd):
    """Time derivative of the paper's 12-state Euler-angle form, Eqs. (motion equations)."""
    u, v, w = x[XI.velocity_u], x[XI.velocity_v], x[XI.velocity_w]
    ph, th, ps = x[XI.euler_phi], x[XI.euler_theta], x[XI.euler_psi]
    p, q, r = x[XI.rates_p], x[XI.rates_q], x[XI.rates_r]
    q0, q1, q2, q3 = quat_from_euler(ph, th, ps)
    C = dcm_from_quat(q0, q1, q2, q3)
    vn, ve, vd = _loads(
        x[XI.position_x],
        x[XI.position_y],
        x[XI.position_z],
        C,
        u,
        v,
        w,
        p,
        q,
        r,
        U,
        E,
        P,
        out,
        element_table(P),
        math.nan,
        0.0,
    )
    ud, vdd, wd, pd, qd, rd = _accelerations(out, E, C, u, v, w, p, q, r, P)
    sph, cph = math.sin(ph), math.cos(ph)
    cth = math.cos(th)
    tth = math.tan(th)
    xd[XI.velocity_u] = ud
    xd[XI.velocity_v] = vdd
    xd[XI.velocity_w] = wd
    xd[XI.euler_phi] = p + sph * tth * q + cph * tth * r
    xd[XI.euler_theta] = cph * q - sph * r
    xd[XI.euler_psi] = (sph * q + cph * r) / cth
    xd[XI.rates_p] = pd
    xd[XI.rates_q] = qd
    xd[XI.rates_r] = rd
    xd[XI.position_x] = vn
    xd[XI.position_y] = ve
    xd[XI.position_z] = vd


@njit
def _env_at(E, dt, Es):
    """Environment dt seconds later: the ground point and normal moved by their rates."""
    for i in range(NENV):
        Es[i] = E[i]
    for i in range(3):  # NED components of each vector
        Es[EI.ground_point + i] = E[EI.ground_point + i] + E[EI.ground_velocity + i] * dt
        Es[EI.ground_normal + i] = E[EI.ground_normal + i] + E[EI.ground_normal_rate + i] * dt
    n = math.sqrt(
        Es[EI.ground_normal_n] ** 2 + Es[EI.ground_normal_e] ** 2 + Es[EI.ground_normal_d] ** 2
    )
    if n > 0.0:
        for i in range(3):
            Es[EI.ground_normal + i] /= n


def env_at(E, dt):
    """One environment row ``dt`` s later, moved as the integrator moves it within a step
    (_env_at: the ground point and normal on by their rates, the normal renormalised)."""
    Es = np.empty(NENV)
    _env_at(np.asarray(E, dtype=float), float(dt), Es)
    return Es


@njit
def rk4_step(x, U, E, P, dt, out, work):
    """One classical RK4 step of the quaternion form, in place; ``out`` gets the loads at the
    start of the step.  ``work``: scratch of shape (7, NWORK)."""
    _rk4(x, U, E, P, dt, out, work, element_table(P))


@njit
def _rk4(x, U, E, P, dt, out, work, T):
    """rk4_step with the rotors' scratch ``T``.  Each evaluation hands the rotors the
    inflow and largest blade angle of the one before it (the first: ``out``, the previous
    step's), so the post-stall solve starts warm; the hints live in the output rows only,
    so a vehicle's result does not depend on the order or grouping of the batch."""
    k1 = work[0, :NSTATE]
    k2 = work[1, :NSTATE]
    k3 = work[2, :NSTATE]
    k4 = work[3, :NSTATE]
    xs = work[4, :NSTATE]
    Es = work[5, :NENV]
    tmp = work[6]
    _derivs(x, U, E, P, out, k1, T, out[OI.rot_lambda_i], out[OI.rot_max_aoa])
    for i in range(NSTATE):
        xs[i] = x[i] + 0.5 * dt * k1[i]
    _env_at(E, 0.5 * dt, Es)
    _derivs(xs, U, Es, P, tmp, k2, T, out[OI.rot_lambda_i], out[OI.rot_max_aoa])
    for i in range(NSTATE):
        xs[i] = x[i] + 0.5 * dt * k2[i]
    _derivs(xs, U, Es, P, tmp, k3, T, tmp[OI.rot_lambda_i], tmp[OI.rot_max_aoa])
    for i in range(NSTATE):
        xs[i] = x[i] + dt * k3[i]
    _env_at(E, dt, Es)
    _derivs(xs, U, Es, P, tmp, k4, T, tmp[OI.rot_lambda_i], tmp[OI.rot_max_aoa])
    for i in range(NSTATE):
        x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    nq = math.sqrt(x[SI.quat_w] ** 2 + x[SI.quat_x] ** 2 + x[SI.quat_y] ** 2 + x[SI.quat_z] ** 2)
    for i in range(SI.quat_w, SI.quat_z + 1):
        x[i] /= nq
    # the plane itself moves on with its rates (Es already holds E one step later), and the
    # friction anchors of the contact points follow (contact.update_anchors)
    for i in range(NENV):
        E[i] = Es[i]
    C = dcm_from_quat(x[SI.quat_w], x[SI.quat_x], x[SI.quat_y], x[SI.quat_z])
    u, v, w = x[SI.velocity_u], x[SI.velocity_v], x[SI.velocity_w]
    update_anchors(
        C,
        x[SI.position_n],
        x[SI.position_e],
        x[SI.position_d],
        C[0] * u + C[1] * v + C[2] * w,
        C[3] * u + C[4] * v + C[5] * w,
        C[6] * u + C[7] * v + C[8] * w,
        x[SI.rates_p],
        x[SI.rates_q],
        x[SI.rates_r],
        E,
        P,
        dt,
    )


@njit
def state_check(x, out):
    """(all finite, speed |v| m/s, body rate |omega| rad/s) of one state and its output row:
    the divergence test of a simulator, in one compiled call."""
    ok = True
    for i in range(NSTATE):
        if not math.isfinite(x[i]):
            ok = False
    for i in range(6):  # total force then moment
        if not math.isfinite(out[OI.total_force + i]):
            ok = False
    u, v, w = x[SI.velocity_u], x[SI.velocity_v], x[SI.velocity_w]
    p, q, r = x[SI.rates_p], x[SI.rates_q], x[SI.rates_r]
    return ok, math.sqrt(u * u + v * v + w * w), math.sqrt(p * p + q * q + r * r)


@njit
def check_batch(X, OUT, finite, speed, rate):
    """state_check of every row into finite (bool), speed and rate (N,): the divergence
    test of a batch in one compiled call (the arithmetic of state_check, row by row)."""
    for i in range(X.shape[0]):
        ok, sp, rt = state_check(X[i], OUT[i])
        finite[i], speed[i], rate[i] = ok, sp, rt


# --------------------------------------------------------------------------------------
# batch drivers: leading dimension N, one set of equations with the scalar kernels above
@njit
def evaluate_batch(X, U, E, P, OUT, XD):
    for i in range(X.shape[0]):
        derivs(X[i], U[i], E[i], P, OUT[i], XD[i])


@njit
def evaluate_euler_batch(X, U, E, P, OUT, XD):
    for i in range(X.shape[0]):
        derivs_euler(X[i], U[i], E[i], P, OUT[i], XD[i])


@njit
def step_batch(X, U, E, P, dt, nsteps, OUT):
    """Advance every vehicle ``nsteps`` RK4 steps in place; OUT gets the last step's loads."""
    work = np.zeros((7, NWORK))
    T = element_table(P)
    for i in range(X.shape[0]):
        for _ in range(nsteps):
            _rk4(X[i], U[i], E[i], P, dt, OUT[i], work, T)


@njit
def step_sampled(X, U, E, P, dt, sub, nsteps, OUT, at, n_at, XS, OS, HS):
    """step_batch of row 0 for ``nsteps`` steps of ``sub`` RK4 steps of ``dt`` each, with a
    sensor sample after each step number at[j], j < n_at (ascending, 1..nsteps): XS[j] the
    state, OS[j] its loads (``derivs``, as SimCore's sample evaluates them), HS[j] the
    state_check figures there (finite 1/0, speed, rate); HS[n_at] those of the end.  The
    steps are step_batch's (the hints ride in OUT: where a call is cut leaves the result
    unchanged)."""
    work = np.zeros((7, NWORK))
    T = element_table(P)
    xd = np.empty(NSTATE)
    x, u, e, out = X[0], U[0], E[0], OUT[0]
    j = 0
    for s in range(1, nsteps + 1):
        for _ in range(sub):
            _rk4(x, u, e, P, dt, out, work, T)
        if j < n_at and at[j] == s:
            ok, sp, rt = state_check(x, out)
            HS[j, 0], HS[j, 1], HS[j, 2] = 1.0 if ok else 0.0, sp, rt
            for i in range(NSTATE):
                XS[j, i] = x[i]
            derivs(x, u, e, P, OS[j], xd)
            j += 1
    ok, sp, rt = state_check(x, out)
    HS[n_at, 0], HS[n_at, 1], HS[n_at, 2] = 1.0 if ok else 0.0, sp, rt


PARALLEL_BLOCKS = 8  # blocks of rows per thread (each block's scratch allocated once)


def parallel_blocks(n):
    """The blocks of step_batch_parallel for n rows: PARALLEL_BLOCKS per thread of numba's
    pool (its thread count read here: inside the kernel it would keep it from the cache)."""
    return max(1, min(int(n), PARALLEL_BLOCKS * get_num_threads()))


@njit_parallel
def step_batch_parallel(X, U, E, P, dt, nsteps, OUT, blocks=0):
    """step_batch with the vehicles spread over the cores (same kernels, same results): the
    rows in ``blocks`` blocks (parallel_blocks; 0: one a row), each with its own scratch and
    element table as step_batch reuses its one for every row (a vehicle writes every scratch
    slot before it reads it), so that a call of one step does not allocate and fill them per
    row."""
    n = X.shape[0]
    nb = n if blocks <= 0 else min(n, blocks)
    for b in prange(nb):
        work = np.zeros((7, NWORK))
        T = element_table(P)
        for i in range(b * n // nb, (b + 1) * n // nb):
            for _ in range(nsteps):
                _rk4(X[i], U[i], E[i], P, dt, OUT[i], work, T)
