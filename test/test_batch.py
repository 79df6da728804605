"""Batched evaluation equals one-at-a-time evaluation; compiled equals interpreted."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from shroudfan_sim.model import dynamics
from shroudfan_sim.model import ground as gnd
from shroudfan_sim.model.vehicle import make_env, make_state

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")


def _cases(n, seed=7):
    rng = np.random.default_rng(seed)
    X, U, E = [], [], []
    for i in range(n):
        X.append(
            make_state(
                position_ned=(0, 0, -rng.uniform(0.3, 4.0)),
                velocity_body=rng.uniform(-10, 20, 3),
                euler=rng.uniform([-0.4, -0.5, -3], [0.4, 0.5, 3]),
                rates=rng.uniform(-0.4, 0.4, 3),
            )
        )
        U.append(rng.uniform([-0.1, -0.1, 0.0, -0.05], [0.1, 0.1, 0.4, 0.05]))
        ground = (
            gnd.none()
            if i % 3 == 0
            else gnd.deck(
                (0, 0, 0), (0, rng.uniform(-0.3, 0.3), 1), velocity_ned=(0, 0, rng.uniform(-1, 1))
            )
        )
        E.append(make_env(ground, wind_ned=rng.uniform(-3, 3, 3)))
    return np.array(X), np.array(U), np.array(E)


@pytest.mark.slow  # compiles the parallel driver
def test_batched_equals_looped(vehicle):
    X, U, E = _cases(40)
    OUT, XD = vehicle.evaluate_batch(X, U, E)
    for i in range(len(X)):
        o, xd = vehicle.evaluate(X[i], U[i], E[i])
        assert np.array_equal(o, OUT[i]) and np.array_equal(xd, XD[i])
    # stepping: batch, looped and parallel agree bit for bit
    Xa, Ea = X.copy(), E.copy()
    vehicle.step_batch(Xa, U, Ea, 0.0025, 20)
    # the parallel driver with one block a row, the engine's blocks and blocks of unequal
    # rows (7 for 40: the rows of a block share its scratch, as step_batch's rows do)
    for blocks in (0, dynamics.parallel_blocks(len(X)), 7, 1):
        Xp, Ep = X.copy(), E.copy()
        OUTp = np.zeros((len(X), dynamics.NOUT))
        dynamics.step_batch_parallel(Xp, U, Ep, vehicle.P, 0.0025, 20, OUTp, blocks)
        assert np.array_equal(Xa, Xp), blocks
    for i in range(len(X)):
        xi, ei = X[i : i + 1].copy(), E[i : i + 1].copy()
        vehicle.step_batch(xi, U[i : i + 1], ei, 0.0025, 20)
        assert np.array_equal(xi[0], Xa[i])


@pytest.mark.slow  # a subprocess running the kernels as plain Python
def test_compiled_equals_interpreted(vehicle):
    """The same functions run as plain Python (SHROUDFAN_NO_JIT=1) give the same numbers."""
    X, U, E = _cases(4, seed=11)
    OUT, XD = vehicle.evaluate_batch(X, U, E)
    code = (
        "import json,sys,numpy as np\n"
        "from shroudfan_sim.model import jit\n"
        "assert not jit.ENABLED\n"
        "from shroudfan_sim.model.vehicle import Vehicle\n"
        "d=json.load(sys.stdin)\n"
        "o,xd=Vehicle().evaluate_batch(np.array(d['X']),np.array(d['U']),np.array(d['E']))\n"
        "print(json.dumps({'OUT':o.tolist(),'XD':xd.tolist()}))\n"
    )
    env = dict(os.environ, SHROUDFAN_NO_JIT="1", PYTHONPATH=ROOT)
    r = subprocess.run(
        [sys.executable, "-c", code],
        input=json.dumps({"X": X.tolist(), "U": U.tolist(), "E": E.tolist()}),
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
        check=True,
    )
    res = json.loads(r.stdout)
    assert np.allclose(np.array(res["OUT"]), OUT, rtol=1e-10, atol=1e-9)
    assert np.allclose(np.array(res["XD"]), XD, rtol=1e-10, atol=1e-9)
