#!/usr/bin/env python3
"""Speed of the batch kernels (dynamics.step_batch / step_batch_parallel) in a deck landing.
Prints figures; asserts nothing (machines are noisy).

    python bench/bench_batch.py [--quick]

Scenario (one environment row per vehicle, one parameter array P): a moving, inclined deck
(surge 6 m/s, heave, roll and pitch rates, so the plane's point and normal move inside each
step), a mean wind of 8 m/s over the deck plus turbulence (a first-order Gauss-Markov gust per
vehicle, sigma 1.5 m/s, refreshed every 10 steps = 25 ms), and the vehicles spread over a
landing: a quarter high above the deck (h = 25 m, tau ~ 0.01), half in ground effect
(h/R = 0.6 .. 3, sinking), a quarter with the gear on the deck (contact and friction).

Figures:
  1. vehicle-steps/s (one RK4 step = 4 evaluations) for N = 1, 16, 64, 256 on one core
     (step_batch) and on all cores (step_batch_parallel), and the mean regime iterations;
  2. the profile: the compiled sub-kernels timed in isolation on the inputs they see in
     the scenario (ground geometry, hull, its ground-effect increments, the rotor's five
     steps - the blade polynomial with and without the ground images, the regime solve with
     its mean iteration count - contact, the whole evaluation and the RK4 step);
  3. the ratio to a minimal rigid-body RK4 batch (13-state quaternion 6-DOF, constant force
     and moment, compiled with the same njit options, same array layout).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from shroudfan_sim.model import blades, dynamics  # noqa: E402
from shroudfan_sim.model import ground as gnd  # noqa: E402
from shroudfan_sim.model import rotors as rot  # noqa: E402
from shroudfan_sim.model.atmosphere import G0, density  # noqa: E402
from shroudfan_sim.model.contact import contact_loads, update_anchors  # noqa: E402
from shroudfan_sim.model.frames import dcm_from_quat  # noqa: E402
from shroudfan_sim.model.hull import hull_loads  # noqa: E402
from shroudfan_sim.model.jit import ENABLED, njit, njit_parallel, prange  # noqa: E402
from shroudfan_sim.model.params import PI, gear_point  # noqa: E402
from shroudfan_sim.model.slots import ENV, OUT, STATE, Layout, scalar  # noqa: E402
from shroudfan_sim.model.vehicle import Vehicle, make_env, make_state  # noqa: E402

EI, OI, SI, RO = ENV.I, OUT.I, STATE.I, rot.RO
DT = 0.0025
CHUNK = 10  # steps between turbulence updates
WIND = ENV.slice("wind")
# the profile's own rows: the arguments of the sub-kernels per sampled state, and the
# regime-solve inputs and result
ARGS = Layout(
    "profile arguments",
    [scalar(n, "") for n in ("ua va wa p q r lx ly lz h hdot tau rho w_i".split())],
)
SOLVE = Layout("profile solve", [scalar(n, "") for n in "b0 b1 b2 mu2 gz dyn vz lam it".split()])
AI, BI = ARGS.I, SOLVE.I


# --- scenario ------------------------------------------------------------------------------
def scenario(veh, n, seed=3):
    """(X, U, E) of n vehicles over a moving deck in wind (module notes)."""
    R = veh.params.R
    rng = np.random.default_rng(seed)
    X, U, E = [], [], []
    for i in range(n):
        kind = i % 4
        roll, pitch = rng.uniform(-0.05, 0.05, 2)
        normal = (-math.sin(pitch), math.sin(roll), math.cos(roll) * math.cos(pitch))
        rates = rng.uniform(-0.06, 0.06, 3)  # deck roll/pitch rates -> normal rate
        nrate = np.cross(rates, normal)
        heave = rng.uniform(-0.6, 0.6)
        G = gnd.deck((0.0, 0.0, 0.0), normal, (6.0, 0.0, heave), nrate)
        if kind == 0:
            h, sink = 25.0, 0.0
        elif kind == 3:
            h, sink = 0.0, 0.0
        else:
            h, sink = rng.uniform(0.6, 3.0) * R, rng.uniform(0.0, 0.8)
        # body velocity: with the deck (6 m/s north) plus a small relative motion, sinking
        vb = (6.0 + rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), sink)
        pd = -h if kind != 3 else 0.002 - gear_point(veh.P, 0)[2]  # gear feet just in contact
        X.append(
            make_state(
                position_ned=(0.0, 0.0, pd),
                velocity_body=vb,
                euler=(roll, pitch, rng.uniform(-0.2, 0.2)),
                rates=rng.uniform(-0.05, 0.05, 3),
            )
        )
        U.append((rng.uniform(-0.02, 0.02), rng.uniform(-0.03, 0.0), 0.2, 0.0))
        E.append(make_env(G, wind_ned=(-8.0, 0.0, 0.0)))
    return np.array(X), np.array(U), np.array(E)


def gusts(n, nchunks, seed=5, sigma=1.5, tau=1.0):
    """Turbulence samples (nchunks, n, 3): first-order Gauss-Markov, time constant tau."""
    rng = np.random.default_rng(seed)
    a = math.exp(-CHUNK * DT / tau)
    g = np.zeros((nchunks, n, 3))
    s = rng.normal(0.0, sigma, (n, 3))
    for k in range(nchunks):
        s = a * s + math.sqrt(1 - a * a) * rng.normal(0.0, sigma, (n, 3))
        g[k] = s
    return g


def run(kernel, P, X0, U, E0, nsteps, gust, mean_wind, clock=time.perf_counter):
    """Fresh copies of the scenario, nsteps steps in chunks of CHUNK with the wind updated;
    returns (seconds of ``clock``, mean regime iterations of the first stage of each step,
    final X)."""
    X, E = X0.copy(), E0.copy()
    OUT_ = np.zeros((X.shape[0], dynamics.NOUT))
    its = 0.0
    t0 = clock()
    for k in range(nsteps // CHUNK):
        E[:, WIND] = mean_wind + gust[k]
        kernel(X, U, E, P, DT, CHUNK, OUT_)
        its += OUT_[:, OI.rot_iterations].mean()
    t = clock() - t0
    return t, its / max(nsteps // CHUNK, 1), X


def throughput(veh, ns, quick):
    P = veh.P
    mean_wind = np.array([-8.0, 0.0, 0.0])
    rows = []
    for n in ns:
        X0, U, E0 = scenario(veh, n)
        work = 10000 if quick else 20000  # vehicle-steps per timing
        nsteps = max(CHUNK, (work // n) // CHUNK * CHUNK)
        gust = gusts(n, nsteps // CHUNK)
        res = []
        for kernel in (dynamics.step_batch, dynamics.step_batch_parallel):
            run(kernel, P, X0, U, E0, CHUNK, gust, mean_wind)  # compile / warm up
            best, its = math.inf, 0.0
            for _ in range(4 if quick else 5):  # best of: other load on the machine
                t, its, Xf = run(kernel, P, X0, U, E0, nsteps, gust, mean_wind)
                best = min(best, t)
            res.append((n * nsteps / best, its, np.isfinite(Xf).all()))
        rows.append((n, res))
    return rows


# --- profile: sub-kernels in isolation -----------------------------------------------------
@njit
def _inputs(X, U, E, P, A):
    """The arguments of the sub-kernels for each state, as _loads computes them:
    A[i] = (ua, va, wa, p, q, r, lx, ly, lz, h, hdot, tau, rho, w_i)."""
    out = np.zeros(dynamics.NOUT)
    xd = np.zeros(dynamics.NSTATE)
    for i in range(X.shape[0]):
        x = X[i]
        C = dcm_from_quat(x[SI.quat_w], x[SI.quat_x], x[SI.quat_y], x[SI.quat_z])
        u, v, w = x[SI.velocity_u], x[SI.velocity_v], x[SI.velocity_w]
        wn, we, wd = E[i, EI.wind_n], E[i, EI.wind_e], E[i, EI.wind_d]
        A[i, AI.ua] = u - (C[0] * wn + C[3] * we + C[6] * wd)
        A[i, AI.va] = v - (C[1] * wn + C[4] * we + C[7] * wd)
        A[i, AI.wa] = w - (C[2] * wn + C[5] * we + C[8] * wd)
        A[i, AI.p] = x[SI.rates_p]
        A[i, AI.q] = x[SI.rates_q]
        A[i, AI.r] = x[SI.rates_r]
        dynamics.derivs(x, U[i], E[i], P, out, xd)
        A[i, AI.lx] = out[OI.lambda_x]
        A[i, AI.ly] = out[OI.lambda_y]
        A[i, AI.lz] = out[OI.lambda_z]
        A[i, AI.h] = out[OI.height]
        A[i, AI.hdot] = out[OI.hdot]
        A[i, AI.tau] = out[OI.tau]
        A[i, AI.rho] = out[OI.density]
        A[i, AI.w_i] = out[OI.rot_w_i]


@njit
def _t_geometry(X, E, P, reps):
    s = 0.0
    for _ in range(reps):
        for i in range(X.shape[0]):
            x = X[i]
            C = dcm_from_quat(x[SI.quat_w], x[SI.quat_x], x[SI.quat_y], x[SI.quat_z])
            u, v, w = x[SI.velocity_u], x[SI.velocity_v], x[SI.velocity_w]
            vn = C[0] * u + C[1] * v + C[2] * w
            ve = C[3] * u + C[4] * v + C[5] * w
            vd = C[6] * u + C[7] * v + C[8] * w
            G = E[i, EI.ground : EI.ground + gnd.NGROUND]
            h, hdot = gnd.plane_geometry(
                G, x[SI.position_n], x[SI.position_e], x[SI.position_d], vn, ve, vd
            )
            s += gnd.tau_of(h / P[PI.R]) + hdot + density(E[i, EI.altitude] - x[SI.position_d])
    return s


@njit
def _t_hull(A, P, reps, ground):
    s = 0.0
    for _ in range(reps):
        for i in range(A.shape[0]):
            a = A[i]
            tau = a[AI.tau] if ground else 0.0
            hl = hull_loads(
                a[AI.ua],
                a[AI.va],
                a[AI.wa],
                a[AI.p],
                a[AI.q],
                a[AI.r],
                a[AI.w_i],
                a[AI.lx],
                a[AI.ly],
                a[AI.lz],
                tau,
                a[AI.hdot],
                a[AI.rho],
                P,
            )
            s += hl.X + hl.Z + hl.M
    return s


@njit
def _inflow(P, a):
    """rotors.inflow_environment on one row of the profile's arguments."""
    return rot.inflow_environment(
        P, a[AI.ua], a[AI.va], a[AI.wa], a[AI.p], a[AI.q], a[AI.r], a[AI.lx], a[AI.ly], a[AI.lz],
        a[AI.h], a[AI.hdot],
    )  # fmt: skip


@njit
def _prep_rotor(A, U, P, B, tables):
    """Everything solve_regime and the load pass need, per state (B) and its element table."""
    for i in range(A.shape[0]):
        a = A[i]
        vel, rr, gam, duct, skew, gc, dy, h_eff, on_g, fl = _inflow(P, a)
        vz = vel[2]
        blades.fill_geometry(P, tables[i])
        c0, c1, c2 = blades.blade_polynomial(
            P, U[i], rr, gam, duct, skew, gc, vz, a[AI.lx], a[AI.ly], a[AI.lz], h_eff, on_g,
            tables[i],
        )  # fmt: skip
        B[i, BI.b0] = c0 - dy * vz
        B[i, BI.b1] = c1 + dy
        B[i, BI.b2] = c2
        B[i, BI.mu2] = gam[0] * gam[0] + gam[1] * gam[1]
        B[i, BI.gz] = gam[2]
        B[i, BI.dyn] = dy
        B[i, BI.vz] = vz
        lam, it, ok = rot.solve_regime(
            B[i, BI.b0], B[i, BI.b1], B[i, BI.b2], B[i, BI.mu2], B[i, BI.gz]
        )
        B[i, BI.lam] = lam
        B[i, BI.it] = it


@njit
def _t_inflow(A, P, reps):
    s = 0.0
    for _ in range(reps):
        for i in range(A.shape[0]):
            a = A[i]
            r = _inflow(P, a)
            s += r[5] + r[6] + r[4][0]
    return s


@njit
def _t_polynomial(A, U, P, reps, ground):
    s = 0.0
    T = blades.element_table(P)
    for _ in range(reps):
        for i in range(A.shape[0]):
            a = A[i]
            vel, rr, gam, duct, skew, gc, dy, h_eff, on_g, fl = _inflow(P, a)
            c = blades.blade_polynomial(
                P, U[i], rr, gam, duct, skew, gc, vel[2], a[AI.lx], a[AI.ly], a[AI.lz], h_eff,
                on_g and ground, T,
            )  # fmt: skip
            s += c[0] + c[1] + c[2]
    return s


@njit
def _t_solve(B, reps):
    s = 0.0
    for _ in range(reps):
        for i in range(B.shape[0]):
            lam, it, ok = rot.solve_regime(
                B[i, BI.b0], B[i, BI.b1], B[i, BI.b2], B[i, BI.mu2], B[i, BI.gz]
            )
            s += lam
    return s


@njit
def _t_loads(B, tables, P, reps):
    """One load pass (both rotors) per state; each state's table is reused reps times (in
    step_batch the one table stays in the L1 cache)."""
    s = 0.0
    for i in range(B.shape[0]):
        for _ in range(reps):
            up, lo = blades.loads(P, B[i, BI.lam], tables[i])
            s += up[2] + lo[2] + up[7]
    return s


@njit
def _t_stall_test(B, tables, P, reps):
    s = 0
    for i in range(B.shape[0]):
        for _ in range(reps):
            s += blades.n_stalled(P, tables[i], B[i, BI.lam])
    return s


@njit
def _t_newton(B, tables, P, lam_prev, idx, reps):
    """The post-stall re-solve (solve_regime_newton, warm) of the stalled states idx;
    returns the residual evaluations per solve."""
    n = 0
    for i in idx:
        for _ in range(reps):
            lam, k, ok = rot.solve_regime_newton(
                P, tables[i], B[i, BI.lam], lam_prev[i], B[i, BI.dyn], B[i, BI.vz],
                B[i, BI.mu2], B[i, BI.gz], B[i, BI.b1], B[i, BI.b2],
            )  # fmt: skip
            n += k
    return n / max(len(idx) * reps, 1)


@njit
def _t_rotor_system(A, U, P, hints, reps):
    """rotor_system_into with the hints step_batch hands it (the state's previous inflow
    and largest blade angle: hints[i] = (lambda_i, max_aoa))."""
    out = np.zeros(rot.NROT_OUT)
    T = blades.element_table(P)
    s = 0.0
    for _ in range(reps):
        for i in range(A.shape[0]):
            a = A[i]
            air = (a[AI.ua], a[AI.va], a[AI.wa])
            rates = (a[AI.p], a[AI.q], a[AI.r])
            ground = (a[AI.lx], a[AI.ly], a[AI.lz], a[AI.h], a[AI.hdot])
            rot.rotor_system_into(
                air, rates, U[i], ground, a[AI.rho], P, out, T, hints[i, 0], hints[i, 1]
            )
            s += out[RO.thrust]
    return s


@njit
def _t_contact(X, E, P, reps):
    s = 0.0
    for _ in range(reps):
        for i in range(X.shape[0]):
            x = X[i]
            C = dcm_from_quat(x[SI.quat_w], x[SI.quat_x], x[SI.quat_y], x[SI.quat_z])
            u, v, w = x[SI.velocity_u], x[SI.velocity_v], x[SI.velocity_w]
            r = contact_loads(
                C, x[SI.position_n], x[SI.position_e], x[SI.position_d],
                C[0] * u + C[1] * v + C[2] * w, C[3] * u + C[4] * v + C[5] * w,
                C[6] * u + C[7] * v + C[8] * w, x[SI.rates_p], x[SI.rates_q], x[SI.rates_r],
                E[i], P,
            )  # fmt: skip
            s += r[2] + r[7]
    return s


@njit
def _t_anchors(X, E, P, reps):
    s = 0.0
    Ec = E.copy()
    for _ in range(reps):
        for i in range(X.shape[0]):
            x = X[i]
            C = dcm_from_quat(x[SI.quat_w], x[SI.quat_x], x[SI.quat_y], x[SI.quat_z])
            u, v, w = x[SI.velocity_u], x[SI.velocity_v], x[SI.velocity_w]
            update_anchors(
                C, x[SI.position_n], x[SI.position_e], x[SI.position_d],
                C[0] * u + C[1] * v + C[2] * w, C[3] * u + C[4] * v + C[5] * w,
                C[6] * u + C[7] * v + C[8] * w, x[SI.rates_p], x[SI.rates_q], x[SI.rates_r],
                Ec[i], P, DT,
            )  # fmt: skip
            s += Ec[i, EI.held]
    return s


@njit
def _t_derivs(X, U, E, P, OUT_, reps):
    """One whole evaluation (dynamics._derivs) with step_batch's hints from OUT_."""
    out = np.zeros(dynamics.NOUT)
    xd = np.zeros(dynamics.NSTATE)
    T = blades.element_table(P)
    s = 0.0
    for _ in range(reps):
        for i in range(X.shape[0]):
            o = OUT_[i]
            dynamics._derivs(
                X[i], U[i], E[i], P, out, xd, T, o[OI.rot_lambda_i], o[OI.rot_max_aoa]
            )
            s += xd[SI.velocity_w]
    return s


def _best(fn, *args, repeat=3):
    """Best CPU time of fn(*args) (the process's own time: other jobs on the machine stretch
    the wall time, not this)."""
    fn(*args[:-1], 1)  # compile
    best = math.inf
    for _ in range(repeat):
        t0 = time.process_time()
        fn(*args)
        best = min(best, time.process_time() - t0)
    return best


def profile(veh, quick):
    """Per-evaluation CPU time (ns) of each sub-kernel on states sampled from the scenario,
    with the hints step_batch hands the rotors (each state's previous inflow and largest
    blade angle)."""
    P = veh.P
    n = 64
    X0, U, E0 = scenario(veh, n)
    # sample states along a short landing run (turbulent wind, moving deck)
    gust = gusts(n, 4)
    samples_X, samples_E, samples_U, samples_O = [], [], [], []
    X, E = X0.copy(), E0.copy()
    OUT_ = np.zeros((n, dynamics.NOUT))
    for k in range(4):
        E[:, WIND] = np.array([-8.0, 0.0, 0.0]) + gust[k]
        dynamics.step_batch(X, U, E, P, DT, CHUNK, OUT_)
        samples_O.append(OUT_.copy())  # the hints step_batch hands the state's next step
        samples_X.append(X.copy())
        samples_E.append(E.copy())
        samples_U.append(U.copy())
    X = np.concatenate(samples_X)
    E = np.concatenate(samples_E)
    U = np.concatenate(samples_U)
    OH = np.concatenate(samples_O)
    hints = np.ascontiguousarray(OH[:, [OI.rot_lambda_i, OI.rot_max_aoa]])
    m = X.shape[0]
    A = np.zeros((m, ARGS.N))
    _inputs(X, U, E, P, A)
    B = np.zeros((m, SOLVE.N))
    tables = np.zeros((m, blades.TABLE_SIZE))
    _prep_rotor(A, U, P, B, tables)
    in_ge = A[:, AI.tau] > 0.0
    a_lin = P[PI.a_lin]
    stalled = np.array([blades.n_stalled(P, tables[i], B[i, BI.lam]) > 0 for i in range(m)])
    idx = np.flatnonzero(stalled)
    reps = 20 if quick else 40
    ne = m * reps
    ns = lambda t: t / ne * 1e9  # noqa: E731
    f = {}
    f["geometry"] = ns(_best(_t_geometry, X, E, P, reps))
    f["hull (tau = 0)"] = ns(_best(_t_hull, A, P, reps, False))
    f["hull"] = ns(_best(_t_hull, A, P, reps, True))
    f["inflow_environment"] = ns(_best(_t_inflow, A, P, reps))
    f["blade_polynomial (no image)"] = ns(_best(_t_polynomial, A, U, P, reps, False))
    f["blade_polynomial"] = ns(_best(_t_polynomial, A, U, P, reps, True))
    f["solve_regime"] = ns(_best(_t_solve, B, reps))
    f["load pass"] = ns(_best(_t_loads, B, tables, P, reps))
    f["stall test"] = ns(_best(_t_stall_test, B, tables, P, reps))
    lam_prev = np.ascontiguousarray(hints[:, 0])
    t_nw = _best(_t_newton, B, tables, P, lam_prev, idx, reps)
    f["re-solve per stalled"] = t_nw / max(len(idx) * reps, 1) * 1e9
    residuals = _t_newton(B, tables, P, lam_prev, idx, 1)
    f["rotor_system"] = ns(_best(_t_rotor_system, A, U, P, hints, reps))
    f["contact_loads"] = ns(_best(_t_contact, X, E, P, reps))
    f["update_anchors (per step)"] = ns(_best(_t_anchors, X, E, P, reps))
    f["derivs"] = ns(_best(_t_derivs, X, U, E, P, OH, reps))
    _, its, _ = run(dynamics.step_batch, P, X0, U, E0, 40, gusts(n, 4), np.array([-8.0, 0.0, 0.0]))
    nstep = 100 if quick else 300
    g = gusts(n, nstep // CHUNK)
    t = min(
        run(dynamics.step_batch, P, X0, U, E0, nstep, g, [-8.0, 0, 0], time.process_time)[0]
        for _ in range(3)
    )
    f["rk4 step / 4"] = t / (n * nstep) / 4 * 1e9
    stats = {
        "it_cold": float(B[:, BI.it].mean()),
        "it_batch": its,
        "frac_ge": float(in_ge.mean()),
        "frac_stalled": float(stalled.mean()),
        "frac_hint": float((hints[:, 1] > a_lin).mean()),
        "residuals": residuals,
    }
    return f, stats


# --- reference: minimal rigid-body RK4 batch -----------------------------------------------
@njit
def _rb_derivs(x, F, M, P, xd):
    m = P[PI.mass]
    Ix, Iy, Iz, Ixz = P[PI.Ix], P[PI.Iy], P[PI.Iz], P[PI.Ixz]
    q0, q1, q2, q3 = x[SI.quat_w], x[SI.quat_x], x[SI.quat_y], x[SI.quat_z]
    nq = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    q0, q1, q2, q3 = q0 / nq, q1 / nq, q2 / nq, q3 / nq
    C = dcm_from_quat(q0, q1, q2, q3)
    u, v, w = x[SI.velocity_u], x[SI.velocity_v], x[SI.velocity_w]
    p, q, r = x[SI.rates_p], x[SI.rates_q], x[SI.rates_r]
    xd[SI.position_n] = C[0] * u + C[1] * v + C[2] * w
    xd[SI.position_e] = C[3] * u + C[4] * v + C[5] * w
    xd[SI.position_d] = C[6] * u + C[7] * v + C[8] * w
    xd[SI.velocity_u] = F[0] / m + G0 * C[6] - q * w + r * v
    xd[SI.velocity_v] = F[1] / m + G0 * C[7] - r * u + p * w
    xd[SI.velocity_w] = F[2] / m + G0 * C[8] - p * v + q * u
    xd[SI.quat_w] = 0.5 * (-q1 * p - q2 * q - q3 * r)
    xd[SI.quat_x] = 0.5 * (q0 * p + q2 * r - q3 * q)
    xd[SI.quat_y] = 0.5 * (q0 * q + q3 * p - q1 * r)
    xd[SI.quat_z] = 0.5 * (q0 * r + q1 * q - q2 * p)
    det = Ix * Iz - Ixz * Ixz
    a1 = Ixz * p * q + (Iy - Iz) * q * r + M[0]
    a3 = -Ixz * q * r + (Ix - Iy) * p * q + M[2]
    xd[SI.rates_p] = (a1 * Iz + a3 * Ixz) / det
    xd[SI.rates_q] = (Ixz * (r * r - p * p) + (Iz - Ix) * p * r + M[1]) / Iy
    xd[SI.rates_r] = (a3 * Ix + a1 * Ixz) / det


@njit
def _rb_step(x, F, M, P, dt, work):
    k1, k2, k3, k4, xs = work[0], work[1], work[2], work[3], work[4]
    _rb_derivs(x, F, M, P, k1)
    for i in range(dynamics.NSTATE):
        xs[i] = x[i] + 0.5 * dt * k1[i]
    _rb_derivs(xs, F, M, P, k2)
    for i in range(dynamics.NSTATE):
        xs[i] = x[i] + 0.5 * dt * k2[i]
    _rb_derivs(xs, F, M, P, k3)
    for i in range(dynamics.NSTATE):
        xs[i] = x[i] + dt * k3[i]
    _rb_derivs(xs, F, M, P, k4)
    for i in range(dynamics.NSTATE):
        x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit
def rigid_batch(X, F, M, P, dt, nsteps):
    work = np.zeros((5, dynamics.NSTATE))
    for i in range(X.shape[0]):
        for _ in range(nsteps):
            _rb_step(X[i], F[i], M[i], P, dt, work)


@njit_parallel
def rigid_batch_parallel(X, F, M, P, dt, nsteps):
    for i in prange(X.shape[0]):
        work = np.zeros((5, dynamics.NSTATE))
        for _ in range(nsteps):
            _rb_step(X[i], F[i], M[i], P, dt, work)


def rigid_rate(veh, n, nsteps, parallel):
    X0, _, _ = scenario(veh, n)
    F = np.tile([0.0, 0.0, -veh.P[PI.mass] * G0], (n, 1))
    M = np.tile([0.1, -0.2, 0.05], (n, 1))
    k = rigid_batch_parallel if parallel else rigid_batch
    k(X0.copy(), F, M, veh.P, DT, 1)
    best = math.inf
    for _ in range(3):
        X = X0.copy()
        t0 = time.perf_counter()
        k(X, F, M, veh.P, DT, nsteps)
        best = min(best, time.perf_counter() - t0)
    return n * nsteps / best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer steps and repetitions")
    ap.add_argument(
        "--only", choices=("throughput", "profile", "rigid"), help="one part of the figures"
    )
    ap.add_argument("--json", action="store_true", help="end with the figures as one JSON line")
    a = ap.parse_args(argv)
    t_start = time.perf_counter()
    veh = Vehicle()
    print(f"numba JIT: {'on' if ENABLED else 'OFF (SHROUDFAN_NO_JIT)'};  cores: {os.cpu_count()}")
    print("scenario: moving inclined deck, 8 m/s wind + turbulence, 1/4 high, 1/2 in ground")
    print("effect, 1/4 on the deck; dt = 2.5 ms, wind refreshed every 10 steps\n")

    if a.only in (None, "throughput", "rigid"):
        rows = throughput(veh, (1, 16, 64, 256), a.quick)
    if a.only in (None, "throughput"):
        report_throughput(rows)
    if a.only in (None, "profile"):
        report_profile(veh, a.quick)
    rigid = None
    if a.only in (None, "rigid"):
        rigid = report_rigid(veh, rows, a.quick)
    print(f"\n(bench took {time.perf_counter() - t_start:.0f} s)")
    if a.json and a.only != "profile":  # (one line, the last: bench/bench_all.py reads it)
        d = {"throughput": [{"n": n, "one_core": r[0][0], "all_cores": r[1][0]} for n, r in rows],
             "rigid": None if rigid is None else dict(zip(("n", "one_core", "all_cores"), rigid)),
             "cores": os.cpu_count(), "load_average": list(os.getloadavg())}
        print(json.dumps(d))


def report_throughput(rows):
    print("1. throughput, vehicle-steps/s (RK4 step = 4 evaluations)")
    print(f"{'N':>5s} {'one core':>12s} {'all cores':>12s} {'speed-up':>9s} {'iter/solve':>11s}")
    for n, ((s1, it1, ok1), (s2, _, ok2)) in rows:
        bad = "" if ok1 and ok2 else "  (non-finite state!)"
        print(f"{n:5d} {s1:12.0f} {s2:12.0f} {s2 / s1:9.2f} {it1:11.2f}{bad}")


def report_profile(veh, quick):
    f, st = profile(veh, quick)
    print("\n2. profile: compiled sub-kernels in isolation, CPU ns per evaluation")
    print(f"   ({st['frac_ge']:.0%} of the sampled states have tau > 0: the deck is present;")
    print(f"   {st['frac_stalled']:.0%} have blade sections past alpha_lin at the linear-lift")
    print(f"   inflow, {st['frac_hint']:.0%} had them at the evaluation before)")
    geo = f["geometry"]
    hull = f["hull"]
    hull_ge = f["hull"] - f["hull (tau = 0)"]
    poly_img = f["blade_polynomial"] - f["blade_polynomial (no image)"]
    poly = f["blade_polynomial (no image)"] - f["inflow_environment"]
    fs, fh = st["frac_stalled"], st["frac_hint"]
    # load passes per evaluation: one, and a second after a re-solve that the stall test
    # (hinted states) did not replace
    passes = 1.0 + max(fs - fh, 0.0)
    rotor = f["rotor_system"]
    contact = f["contact_loads"]
    anchors = f["update_anchors (per step)"] / 4.0
    total = f["rk4 step / 4"]
    eom = total - (geo + hull + rotor + contact + anchors)
    resolve = f["re-solve per stalled"]
    table = [
        ("ground geometry (h, hdot, tau, rho)", geo),
        ("hull, Eqs. (aero_coeff), (rotary)", hull - hull_ge),
        ("hull ground-effect increments", hull_ge),
        ("rotor: inflow_environment", f["inflow_environment"]),
        ("rotor: blade_polynomial w/o images", poly),
        ("rotor: ground images per element", poly_img),
        (f"rotor: solve_regime ({st['it_cold']:.1f} it. cold)", f["solve_regime"]),
        (f"rotor: load pass x {passes:.2f}", f["load pass"] * passes),
        (f"rotor: stall test x {fh:.2f}", f["stall test"] * fh),
        (f"rotor: post-stall re-solve x {fs:.2f}", resolve * fs),
        ("rotor_system (all, with the hints)", rotor),
        ("contact_loads", contact),
        ("update_anchors (per step / 4)", anchors),
        ("derivs (one whole evaluation)", f["derivs"]),
        ("rk4 step / 4 (in step_batch)", total),
        ("EOM + RK4 + call overhead (rest)", eom),
    ]  # fmt: skip
    for name, v in table:
        print(f"   {name:40s} {v:8.0f}  {v / total:6.1%}")
    print(f"   post-stall re-solve: {resolve:.0f} ns per stalled evaluation, ")
    print(f"   {st['residuals']:.2f} residuals (one load pass {f['load pass']:.0f} ns)")
    print(f"   regime iterations per solve in step_batch (first stage): {st['it_batch']:.2f}")


def report_rigid(veh, rows, quick):
    print("\n3. minimal rigid-body RK4 batch (13-state 6-DOF, constant loads, same njit)")
    nrb = 256
    rb1 = rigid_rate(veh, nrb, 200 if quick else 1000, False)
    rb2 = rigid_rate(veh, nrb, 200 if quick else 1000, True)
    s1, s2 = rows[-1][1][0][0], rows[-1][1][1][0]
    print(f"   N = {nrb}: one core {rb1:12.0f}, all cores {rb2:12.0f} vehicle-steps/s")
    print(f"   full model / rigid body: one core 1/{rb1 / s1:.0f}, all cores 1/{rb2 / s2:.0f}")
    return nrb, rb1, rb2


if __name__ == "__main__":
    main()
