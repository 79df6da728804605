#!/usr/bin/env python3
"""Speed and memory of the flight model.  Prints figures; asserts nothing (machines are noisy).

    python bench/bench_model.py [--quick]

Figures:
  * one full model evaluation (hull + ground + rotor regime solve + EOM), microseconds,
    inside compiled code and through the Python API;
  * one RK4 step of one vehicle, steps/s, and the real-time factor at 400 Hz it allows;
  * batches of N vehicles, vehicle-steps/s, on one core and on all cores;
  * the same steps/s of a minimal pure-Python 6-DOF RK4 (a point of comparison measured on
    this machine, independent of any other simulator);
  * cold compile time of the kernels and the peak resident memory.
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from shroudfan_sim.model import dynamics  # noqa: E402
from shroudfan_sim.model.atmosphere import G0  # noqa: E402
from shroudfan_sim.model.jit import ENABLED, njit  # noqa: E402
from shroudfan_sim.model.vehicle import Vehicle  # noqa: E402


@njit
def _eval_loop(x, U, E, P, n):
    out = np.zeros(dynamics.NOUT)
    xd = np.zeros(dynamics.NSTATE)
    s = 0.0
    for _ in range(n):
        dynamics.derivs(x, U, E, P, out, xd)
        s += xd[5]
    return s


def best_of(fn, repeat=5):
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def minimal_python_6dof_rate(n=20000):
    """Rigid body, constant body force and moment, quaternion RK4 in plain Python floats."""
    m, Ix, Iy, Iz, g = 81.6, 18.0, 18.0, 32.0, G0
    F = (0.0, 0.0, -800.0)
    M = (0.1, -0.2, 0.05)

    def f(s):
        x, y, z, u, v, w, q0, q1, q2, q3, p, q, r = s
        c00 = 1 - 2 * (q2 * q2 + q3 * q3)
        c01 = 2 * (q1 * q2 - q0 * q3)
        c02 = 2 * (q1 * q3 + q0 * q2)
        c10 = 2 * (q1 * q2 + q0 * q3)
        c11 = 1 - 2 * (q1 * q1 + q3 * q3)
        c12 = 2 * (q2 * q3 - q0 * q1)
        c20 = 2 * (q1 * q3 - q0 * q2)
        c21 = 2 * (q2 * q3 + q0 * q1)
        c22 = 1 - 2 * (q1 * q1 + q2 * q2)
        return (
            c00 * u + c01 * v + c02 * w,
            c10 * u + c11 * v + c12 * w,
            c20 * u + c21 * v + c22 * w,
            F[0] / m + g * c20 - q * w + r * v,
            F[1] / m + g * c21 - r * u + p * w,
            F[2] / m + g * c22 - p * v + q * u,
            0.5 * (-q1 * p - q2 * q - q3 * r),
            0.5 * (q0 * p + q2 * r - q3 * q),
            0.5 * (q0 * q + q3 * p - q1 * r),
            0.5 * (q0 * r + q1 * q - q2 * p),
            (M[0] + (Iy - Iz) * q * r) / Ix,
            (M[1] + (Iz - Ix) * p * r) / Iy,
            (M[2] + (Ix - Iy) * p * q) / Iz,
        )

    s = (0.0,) * 6 + (1.0, 0.0, 0.0, 0.0) + (0.0,) * 3
    dt = 0.0025
    t0 = time.perf_counter()
    for _ in range(n):
        k1 = f(s)
        k2 = f(tuple(a + 0.5 * dt * b for a, b in zip(s, k1)))
        k3 = f(tuple(a + 0.5 * dt * b for a, b in zip(s, k2)))
        k4 = f(tuple(a + dt * b for a, b in zip(s, k3)))
        s = tuple(a + dt / 6 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(s, k1, k2, k3, k4))
    return n / (time.perf_counter() - t0)


def cold_compile_seconds():
    code = (
        "import time;t=time.perf_counter();"
        "from shroudfan_sim.model.vehicle import Vehicle,condition;"
        "import numpy as np;v=Vehicle();x,E=v.condition(speed=5.0,h_over_r=1.0);"
        "v.step_batch(x[None].copy(),np.array([[0,0,.2,0]]),E[None].copy(),0.0025,1);"
        "print(time.perf_counter()-t)"
    )
    with tempfile.TemporaryDirectory() as d:
        env = dict(
            os.environ, NUMBA_CACHE_DIR=d, PYTHONPATH=os.path.join(os.path.dirname(__file__), "..")
        )
        cold = float(
            subprocess.run(
                [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
            ).stdout
        )
        warm = float(
            subprocess.run(
                [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
            ).stdout
        )
    return cold, warm


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    a = ap.parse_args(argv)
    n_single = 1000 if a.quick else 2000  # 5 s of flight per run, fresh state each run
    n_batch = 200 if a.quick else 1000
    veh = Vehicle()
    U1 = np.array([[0.0, -0.02, 0.25, 0.0]])
    print(f"numba JIT: {'on' if ENABLED else 'OFF (SHROUDFAN_NO_JIT)'};  cores: {os.cpu_count()}")

    rows = []
    for label, kw in (
        ("out of ground effect, 20 m/s", dict(speed=20.0, alpha=-0.2, pitch=-0.2)),
        (
            "in ground effect h/R = 1, 20 m/s",
            dict(speed=20.0, alpha=-0.2, pitch=-0.2, h_over_r=1.0),
        ),
        ("hover in ground effect h/R = 0.5", dict(h_over_r=0.5)),
    ):
        x, E = veh.condition(**kw)
        _eval_loop(x, U1[0], E, veh.P, 10)
        t = best_of(lambda: _eval_loop(x, U1[0], E, veh.P, n_single))
        us_eval = t / n_single * 1e6
        t_api = best_of(lambda: veh.evaluate(x, U1[0], E), repeat=200)
        X, EE = x[None].copy(), E[None].copy()
        veh.step_batch(X, U1, EE, 0.0025, 1)
        t = best_of(
            lambda: veh.step_batch(x[None].copy(), U1, E[None].copy(), 0.0025, n_single), repeat=10
        )
        sps = n_single / t
        rows.append((label, us_eval, t_api * 1e6, sps))
    print("\nsingle vehicle")
    print(
        f"{'condition':36s} {'eval us':>9s} {'API us':>8s} {'RK4 steps/s':>12s} "
        f"{'x real time @400Hz':>19s}"
    )
    for label, us, api, sps in rows:
        print(f"{label:36s} {us:9.2f} {api:8.1f} {sps:12.0f} {sps / 400:19.0f}")

    x, E = veh.condition(speed=20.0, alpha=-0.2, pitch=-0.2, h_over_r=1.0)
    X0 = np.tile(x, (n_batch, 1))
    UU = np.tile(U1, (n_batch, 1))
    E0 = np.tile(E, (n_batch, 1))
    OUT = np.zeros((n_batch, dynamics.NOUT))
    dynamics.step_batch(X0.copy(), UU, E0.copy(), veh.P, 0.0025, 1, OUT)
    dynamics.step_batch_parallel(X0.copy(), UU, E0.copy(), veh.P, 0.0025, 1, OUT)
    nst = 5 if a.quick else 20
    t1 = best_of(
        lambda: dynamics.step_batch(X0.copy(), UU, E0.copy(), veh.P, 0.0025, nst, OUT), repeat=3
    )
    t2 = best_of(
        lambda: dynamics.step_batch_parallel(X0.copy(), UU, E0.copy(), veh.P, 0.0025, nst, OUT),
        repeat=3,
    )
    print(f"\nbatch of {n_batch} vehicles in ground effect (h/R = 1, 20 m/s)")
    print(f"  one core : {n_batch * nst / t1:12.0f} vehicle-steps/s")
    print(f"  all cores: {n_batch * nst / t2:12.0f} vehicle-steps/s")

    ref = minimal_python_6dof_rate(4000 if a.quick else 20000)
    best_sps = max(r[3] for r in rows[1:2])
    print(f"\nminimal pure-Python 6-DOF RK4 (constant loads): {ref:10.0f} steps/s")
    print(f"full model in ground effect / minimal pure-Python 6-DOF: {best_sps / ref:6.2f}")

    cold, warm = cold_compile_seconds()
    print(f"\nkernel compile, cold cache: {cold:.1f} s; start-up with a warm cache: {warm:.2f} s")
    print(
        "peak resident memory of this process: "
        f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB"
    )


if __name__ == "__main__":
    main()
