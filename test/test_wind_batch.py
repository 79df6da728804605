"""world/wind_batch.py: the winds of a batch sampled in one compiled call equal Wind.velocity of
each vehicle, bit for bit (same arithmetic: module docstring), over a flight of mixed winds --
calm and 5-25 m/s over the deck, wake live and faded (90 deg), gusts of both shapes, a von
Karman wind (its own velocity call) -- with vehicles dropping out of the batch midway."""

import math

import numpy as np
import pytest

from shroudfan_sim.model.frames import quat_to_dcm_batch
from shroudfan_sim.model.slots import STATE
from shroudfan_sim.world import ship as shipmod
from shroudfan_sim.world import wind as windmod
from shroudfan_sim.world import wind_batch as wb

POS, VEL, QUAT = (STATE.slice(g) for g in ("position", "velocity", "quat"))
N = 10


def winds():
    out = []
    for i in range(N):
        ship = shipmod.Ship(sea_state=3 + i % 3, seed=i)
        gusts = ()
        if i % 3 == 1:
            gusts = (windmod.Gust((0.0, -2.0, 0.5), 1.0 + 0.1 * i, 1.5, "full"),)
        elif i % 3 == 2:
            gusts = (windmod.Gust((1.0, 0.0, 0.0), 0.5, 1.0, "rise"),)
        out.append(
            windmod.wind_for_wod(
                ship,
                (0.0, 5.0, 15.0, 25.0)[i % 4],
                math.radians((-90.0, -45.0, 30.0, 60.0, 0.0)[i % 5]),
                seed=i,
                gusts=gusts,
                turbulence="von_karman" if i == 7 else "dryden",
                airwake=None if i == 8 else "builtin",
            )
        )
    return out


def flight(steps=400, dt=0.01, seed=0):
    """(t, rows, X of those rows) of a wandering flight astern of the ships."""
    rng = np.random.default_rng(seed)
    X = np.zeros((N, STATE.N))
    X[:, POS] = rng.standard_normal((N, 3)) * 5.0 + np.array([-60.0, 0.0, -10.0])
    X[:, VEL] = rng.standard_normal((N, 3))
    X[:, QUAT.start] = 1.0
    for k in range(steps):
        X[:, POS] += rng.standard_normal((N, 3)) * 0.05 + np.array([0.05, 0.0, 0.01])
        q = X[:, QUAT] + rng.standard_normal((N, 4)) * 0.01
        X[:, QUAT] = q / np.linalg.norm(q, axis=1)[:, None]
        rows = np.arange(N) if k < steps // 2 else np.arange(0, N, 2)
        yield k * dt, rows, X[rows].copy()


def test_the_batch_is_each_wind_bit_for_bit():
    alone, batch = winds(), wb.WindBatch(winds())
    assert list(batch.kernel) == [i != 7 for i in range(N)]  # von Karman: its own call
    exact = wb.blas_order_matches()
    worst = 0.0
    for t, rows, Xa in flight():
        Cb = quat_to_dcm_batch(Xa[:, QUAT])
        ref = np.array(
            [alone[i].velocity(t, Xa[j, POS], Cb[j] @ Xa[j, VEL]) for j, i in enumerate(rows)]
        )
        got = batch.velocity(t, rows, Xa[:, POS], Xa[:, VEL], Cb)
        if exact:
            assert np.array_equal(ref, got), (t, np.argwhere(ref != got)[:3])
        worst = max(worst, float(np.max(np.abs(ref - got))))
    # elsewhere (another BLAS's order of the 3x3 products): to rounding
    assert worst <= 1e-9


def test_time_backwards_is_refused():
    batch = wb.WindBatch(winds()[:2])
    X = np.zeros((2, STATE.N))
    X[:, QUAT.start] = 1.0
    C = quat_to_dcm_batch(X[:, QUAT])
    batch.velocity(1.0, np.arange(2), X[:, POS], X[:, VEL], C)
    with pytest.raises(ValueError, match="backwards"):
        batch.velocity(0.5, np.arange(2), X[:, POS], X[:, VEL], C)


def test_rows_on_their_own_clocks_and_replaced_rows():
    """rl/'s sub-environments: each row at its own time (one array of times) and a row given
    a new episode's wind (set_row) from its start; each equal to its own Wind.velocity."""
    alone, batch = winds(), wb.WindBatch(winds())
    exact = wb.blas_order_matches()
    offset = np.arange(N) * 0.37  # every row's clock its own
    # the winds of new episodes (other seeds, gusts, models), one copy each side: the batch
    # draws from its wind's own Generator
    fresh, fresh_batch = winds()[::-1], winds()[::-1]
    for k, (t, rows, Xa) in enumerate(flight(steps=200)):
        if k == 120:  # rows 0, 2 and 3 start new episodes: their clocks from 0 again
            for i in (0, 2, 3):
                alone[i] = fresh[i]
                batch.set_row(i, fresh_batch[i])
                offset[i] = -t
        ts = t + offset[rows]
        Cb = quat_to_dcm_batch(Xa[:, QUAT])
        ref = np.array(
            [alone[i].velocity(ts[j], Xa[j, POS], Cb[j] @ Xa[j, VEL]) for j, i in enumerate(rows)]
        )
        got = batch.velocity(ts, rows, Xa[:, POS], Xa[:, VEL], Cb)
        if exact:
            assert np.array_equal(ref, got), (k, np.argwhere(ref != got)[:3])
        else:
            assert np.allclose(ref, got, rtol=0.0, atol=1e-9)
    # row 2's new wind is the von Karman one (winds()[7]): its own velocity call from then on
    assert list(batch.kernel) == [i not in (2, 7) for i in range(N)]
