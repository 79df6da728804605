"""The trim's fast path (issue 23, item 4): Newton's method from each start before
least_squares, its equilibrium taken only when it is an attainable trim; the residuals and
the hover collective computed with fewer Python calls but the same numbers.

Results: an attainable trim is the same equilibrium least_squares finds from the same start,
to the solver tolerance (1e-12 rad here; least_squares ends with xtol 1e-14, Newton at a
residual norm of 1e-13).  Where the trim equations have two roots (h/R 0.5 at 11-12 m/s:
one with a gear foot on the ground), Newton from the start can end at the other one: that
root is not attainable, so least_squares solves as it always did and the result is the
same."""

import numpy as np
import pytest

from shroudfan_sim.model import trim as trim_mod
from shroudfan_sim.model.trim import TrimCondition, trim
from shroudfan_sim.model.vehicle import Vehicle

CASES = [
    dict(speed=12.0, h_over_r=1.0),
    dict(speed=10.0, h_over_r=1.0, gamma=0.05),
    dict(speed=14.0, h_over_r=1.0, heading=0.7),
    dict(speed=8.0, h_over_r=1.0, epsilon=0.05),
    dict(speed=5.0, h_over_r=2.0),
    dict(speed=15.0, h_over_r=None),
    dict(speed=0.0, h_over_r=0.5),
    dict(speed=11.0, h_over_r=0.5),  # two roots: Newton alone ends at a gear contact
    dict(speed=12.0, h_over_r=0.5),
    dict(speed=19.0, h_over_r=1.0),  # beyond the envelope (control limit)
]


@pytest.fixture(scope="module")
def veh():
    return Vehicle()


def _least_squares_only(monkeypatch, veh, cond):
    with monkeypatch.context() as m:
        m.setattr(trim_mod, "_newton", lambda *a: None)
        return trim(veh, cond)


@pytest.mark.parametrize("case", CASES, ids=lambda c: ",".join(f"{k}={v}" for k, v in c.items()))
def test_trim_equals_the_least_squares_solution(monkeypatch, veh, case):
    cond = TrimCondition(**case)
    ref = _least_squares_only(monkeypatch, veh, cond)
    got = trim(veh, cond)
    assert got.converged == ref.converged
    assert got.infeasible == ref.infeasible
    if ref.converged:
        np.testing.assert_allclose(got.euler, ref.euler, rtol=0, atol=1e-12)
        np.testing.assert_allclose(got.controls, ref.controls, rtol=0, atol=1e-12)
        assert got.residual < trim_mod.RESIDUAL_TOL
        assert abs(got.power_W - ref.power_W) < 1e-6


def test_newton_alone_would_pick_the_other_root(veh):
    """The finding the acceptance rule answers: at h/R 0.5, 11 m/s Newton from the start
    ends at an equilibrium with a gear foot on the ground, least_squares at the attainable
    one 2.9 deg higher in pitch; the trim reports the attainable one."""
    cond = TrimCondition(speed=11.0, h_over_r=0.5)
    prob = trim_mod._Problem(veh, cond)
    lim = veh.params.control_limits
    lo = np.array([-1.4, -1.4, *lim[:, 0]])
    hi = np.array([1.4, 1.4, *lim[:, 1]])
    z0 = np.clip(trim_mod._guess(veh, cond), lo + 1e-9, hi - 1e-9)
    z, res = trim_mod._newton(prob, z0, lo, hi)
    other = trim_mod._result(veh, prob, cond, z, res, lo, hi)
    assert other.equilibrium_found and trim_mod.GEAR_CONTACT in other.infeasible
    got = trim(veh, cond)
    assert got.converged
    assert got.euler[1] - z[1] > np.radians(2.0)


def test_residuals_are_the_rows_evaluated_one_by_one(veh):
    """_Problem.evaluate makes each attitude's state once: the same numbers as
    trim_state and Vehicle.evaluate_euler_batch row by row."""
    cond = TrimCondition(speed=11.3, h_over_r=0.8, gamma=0.03, heading=0.4, epsilon=0.02)
    prob = trim_mod._Problem(veh, cond)
    z = np.array([0.01, -0.1, 0.01, -0.05, 0.2, 0.01])
    h = trim_mod._JAC_STEPS
    Z = np.vstack([z, z + np.diag(h), z - np.diag(h)])
    OUT, XD = prob.evaluate(Z)
    X = np.array([trim_mod.trim_state(cond, r[0], r[1]) for r in Z])
    OUT1, XD1 = veh.evaluate_euler_batch(X, Z[:, 2:6], prob.env)
    assert np.array_equal(XD, XD1) and np.array_equal(OUT, OUT1)
    r, J = prob.fun_jac(z)
    assert np.array_equal(r, prob.fun(z)) and np.array_equal(J, prob.jac(z))


@pytest.mark.parametrize("h_over_r", [0.5, 1.0, None])
def test_vertical_force_is_vehicle_evaluate(veh, h_over_r):
    x, E = veh.condition(h_over_r=h_over_r)
    for c in (0.05, 0.21, 0.3):
        out, _ = veh.evaluate(x, [0.0, 0.0, c, 0.0], E)
        f, out2 = trim_mod.vertical_force(veh, c, h_over_r)
        assert f == -out[trim_mod.OI.total_force_Z] and np.array_equal(out, out2)
