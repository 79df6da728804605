"""The cases of test_rotors' comparison with the kernels before the vectorised blade elements
(test/data/rotors_before_vectorised.json, recorded from commit c014286 by running
``compute`` there): rotor_system over collectives, heights, speeds and disk tilts (linear
lift, blade stall, the image saturated near the deck), both vehicles, and 40 RK4 steps of 8
vehicles of bench_batch's deck landing."""

import math

import numpy as np

from shroudfan_sim.model import dynamics, rotors
from shroudfan_sim.model import ground as gnd
from shroudfan_sim.model.vehicle import Vehicle, make_env, make_state

COLLECTIVES = (0.2, 0.3, 0.45)
HEIGHTS = (None, 0.3, 1.0, 2.0)  # h/R, None: out of ground effect
SPEEDS = (0.0, 10.0)  # u, m/s
TILTS = (0.0, 0.1)  # disk tilt to the ground, rad


def rotor_rows(P, R):
    """(inputs, outputs) of rotor_system over the grid: inputs (dC, h/R or inf, u, tilt)."""
    ins, outs = [], []
    for c in COLLECTIVES:
        for hr in HEIGHTS:
            for u in SPEEDS:
                for th in TILTS:
                    out = np.zeros(rotors.NROT_OUT)
                    lam = (-math.sin(th), 0.0, math.cos(th))
                    h = math.inf if hr is None else hr * R
                    U = np.array([0.01, -0.02, c, 0.01])
                    air, rates = (u, 1.0, 0.5), (0.1, -0.2, 0.05)
                    rotors.rotor_system(air, rates, U, (*lam, h, -0.3), 1.2, P, out)
                    ins.append((c, math.inf if hr is None else hr, u, th))
                    outs.append(out)
    return np.array(ins), np.array(outs)


def landing(veh, n=8, steps=40):
    """n vehicles over a moving, tilted deck at h/R 0.3-3 sinking, or on it (gear in
    contact), in wind, stepped ``steps`` RK4 steps of 2.5 ms: (X, OUT) after them."""
    rng = np.random.default_rng(23)
    R = veh.params.R
    X, U, E = [], [], []
    for i in range(n):
        normal = (rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), 1.0)
        G = gnd.deck((0.0, 0.0, 0.0), normal, (6.0, 0.0, rng.uniform(-0.6, 0.6)))
        h = 0.55 if i % 4 == 3 else rng.uniform(0.3, 3.0) * R
        X.append(
            make_state(
                position_ned=(0.0, 0.0, -h),
                velocity_body=(6.0, rng.uniform(-0.5, 0.5), rng.uniform(0.0, 0.8)),
                euler=(rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), 0.1),
                rates=rng.uniform(-0.05, 0.05, 3),
            )
        )
        U.append((rng.uniform(-0.02, 0.02), rng.uniform(-0.03, 0.0), rng.uniform(0.2, 0.3), 0.0))
        E.append(make_env(G, wind_ned=(-8.0, rng.uniform(-1, 1), 0.0)))
    X, U, E = np.array(X), np.array(U), np.array(E)
    OUT = np.zeros((n, dynamics.NOUT))
    dynamics.step_batch(X, U, E, veh.P, 0.0025, steps, OUT)
    return X, OUT


def compute():
    veh, free = Vehicle(), Vehicle(shrouded=False)
    ins, shrouded = rotor_rows(veh.P, veh.params.R)
    _, freed = rotor_rows(free.P, free.params.R)
    X, OUT = landing(veh)
    return {"inputs": ins, "shrouded": shrouded, "free": freed, "X": X, "OUT": OUT}
