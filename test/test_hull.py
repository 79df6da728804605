"""Hull aerodynamics: symmetries and limits the paper states."""

import math

import numpy as np
import pytest

from shroudfan_sim.model import hull
from shroudfan_sim.model.atmosphere import RHO0 as RHO
from shroudfan_sim.model.ground import tau_of
from shroudfan_sim.model.params import PI

# positions of the HullLoads fields in the arrays loads() returns
X, Y, Z, L, M, N, VF = (
    hull.HullLoads._fields.index(f) for f in ("X", "Y", "Z", "L", "M", "N", "Vf")
)
FORCE, MOMENT, WRENCH = slice(X, Z + 1), slice(L, N + 1), slice(X, N + 1)


def loads(P, u, v, w, p=0.0, q=0.0, r=0.0, wi=15.0, lam=(0.0, 0.0, 1.0), hr=None, hdot=0.0):
    tau = 0.0 if hr is None else tau_of(hr)
    return np.array(hull.hull_loads(u, v, w, p, q, r, wi, *lam, tau, hdot, RHO, P))


def rotz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


@pytest.mark.parametrize("hr", [None, 0.8, 2.0])
@pytest.mark.parametrize("psi", [0.4, 1.7, -2.5])
def test_axial_symmetry(params, hr, psi):
    """Rotating velocity, rates and ground normal about z_B rotates force and moment alike."""
    P = params.P
    v = np.array([12.0, -3.0, -2.5])
    w = np.array([0.2, -0.1, 0.3])
    lam = np.array([-0.2, 0.1, 0.0])
    lam[2] = math.sqrt(1 - lam[0] ** 2 - lam[1] ** 2)
    a = loads(P, *v, *w, lam=lam, hr=hr, hdot=-0.7)
    Rz = rotz(psi)
    b = loads(P, *(Rz @ v), *(Rz @ w), lam=Rz @ lam, hr=hr, hdot=-0.7)
    assert np.allclose(b[FORCE], Rz @ a[FORCE], rtol=1e-12, atol=1e-9)
    assert np.allclose(b[MOMENT], Rz @ a[MOMENT], rtol=1e-12, atol=1e-9)
    assert a[N] == 0.0  # C_n = 0 (and Delta C_n = 0)


def test_sideslip_does_not_change_the_plane_loads(params):
    a = loads(params.P, 15.0, 0.0, -3.0)
    b = loads(params.P, 15.0 * math.cos(0.6), 15.0 * math.sin(0.6), -3.0)
    assert math.hypot(a[X], a[Y]) == pytest.approx(math.hypot(b[X], b[Y]))
    assert a[Z] == pytest.approx(b[Z])
    assert math.hypot(a[L], a[M]) == pytest.approx(math.hypot(b[L], b[M]))


def _ground_increment(P, theta, hr, phi=0.0):
    lam = (-math.sin(theta), math.sin(phi) * math.cos(theta), math.cos(phi) * math.cos(theta))
    g = loads(P, 0.0, 0.0, 0.0, lam=lam, hr=hr)
    o = loads(P, 0.0, 0.0, 0.0, lam=lam, hr=None)
    return g - o


@pytest.mark.parametrize("hr", [0.5, 1.0, 2.0])
def test_parities_in_pitch_at_hover(params, hr):
    """Delta C_z even, Delta C_x and Delta C_m odd in pitch (paper, Fig. 7)."""
    for th in (0.1, 0.3, 0.5):
        a = _ground_increment(params.P, th, hr)
        b = _ground_increment(params.P, -th, hr)
        assert b[Z] == pytest.approx(a[Z], rel=1e-12)  # Delta Z even
        assert b[X] == pytest.approx(-a[X], rel=1e-12)  # Delta X odd
        assert b[M] == pytest.approx(-a[M], rel=1e-12)  # Delta M odd


def test_pitch_to_roll_exchange(params):
    """Changing theta into phi turns C_x, C_m into C_y, -C_l (paper, lateral coefficients)."""
    a = _ground_increment(params.P, 0.3, 1.0)
    b = _ground_increment(params.P, 0.0, 1.0, phi=0.3)
    # lambda(theta) = (-sin th, 0, cos th); lambda(phi) = (0, sin phi, cos phi): the lateral
    # ground normal is the longitudinal one rotated by -90 deg about z_B
    assert b[Y] == pytest.approx(-a[X], rel=1e-12)
    assert b[L] == pytest.approx(a[M], rel=1e-12)
    assert b[Z] == pytest.approx(a[Z], rel=1e-12)


def test_tau_zero_recovers_out_of_ground_exactly(params):
    for v in ([0, 0, 0], [10, 2, -3], [25, -4, 5]):
        o = loads(params.P, *v, p=0.1, q=-0.2, r=0.3, hr=None)
        far = loads(params.P, *v, p=0.1, q=-0.2, r=0.3, hr=math.inf, lam=(-0.3, 0.2, 0.93))
        assert np.array_equal(o, far)
    # and converges continuously
    near = [loads(params.P, 10, 0, -2, hr=h)[Z] for h in (10.0, 100.0, 1e4)]
    oge = loads(params.P, 10, 0, -2)[Z]
    assert abs(near[2] - oge) < abs(near[1] - oge) < abs(near[0] - oge)


def test_hull_lift_loss_grows_near_ground(params):
    """Hover: the hull loses lift as h/R falls (Wyatt; Levin-Wardwell)."""
    lifts = [-loads(params.P, 0, 0, 0, hr=h)[Z] for h in (4.0, 2.0, 1.0, 0.5)]
    assert np.all(np.diff(lifts) < 0)
    oge = -loads(params.P, 0, 0, 0)[Z]
    assert lifts[0] < oge and lifts[2] < 0.9 * oge


def test_pitch_moment_slope_negative_and_growing(params):
    """C_m slope with pitch negative, its magnitude growing as h/R -> 0 (paper, Fig. 7)."""
    slopes = []
    for hr in (3.0, 2.0, 1.0, 0.5):
        dm = _ground_increment(params.P, 0.05, hr)[M] - _ground_increment(params.P, -0.05, hr)[M]
        slopes.append(dm / 0.1)
    assert all(s < 0 for s in slopes)
    assert np.all(np.diff(np.abs(slopes)) > 0)


def test_sink_rate_adds_lift_with_peak_near_k1(params):
    """Positive sink rate gives a negative Delta C_z (more lift), dC_z/dgamma peaks near
    k = 1 at alpha = 90 deg (paper, Fig. 7e)."""
    wi = 15.0
    out = []
    for k in np.linspace(0.1, 3.0, 30):
        # axial flight, alpha = 90 deg: w = V > 0; k = V / (w_i - w) -> w = k wi / (1 + k)
        w = k * wi / (1 + k)
        d = 1e-3
        up = loads(params.P, 0, 0, w, wi=wi, hr=1.0, hdot=+d * w)
        dn = loads(params.P, 0, 0, w, wi=wi, hr=1.0, hdot=-d * w)
        qd = 0.5 * RHO * up[VF] ** 2 * params.P[PI.S]
        out.append((up[Z] - dn[Z]) / qd / (2 * d))  # dC_z / dgamma at gamma = 0
    out = np.array(out)
    assert np.all(out > 0)
    ks = np.linspace(0.1, 3.0, 30)
    assert 0.6 < ks[np.argmax(out)] < 1.6


def test_static_hull_lift_and_continuity_at_hover(params):
    """At V = 0 the hull lift is the inlet-lip suction, continuous as V -> 0 from any side."""
    o = loads(params.P, 0, 0, 0)
    S = params.P[PI.S]
    assert -o[Z] == pytest.approx(-0.5 * RHO * 15.0**2 * S * params.values["hull.Z0"])
    for d in ([1e-6, 0, 0], [0, 1e-6, 0], [0, 0, 1e-6], [-1e-6, 0, -1e-6]):
        assert np.allclose(loads(params.P, *d)[WRENCH], o[WRENCH], atol=1e-4)


def test_hover_heave_damping_continuous_with_forward_flight(vehicle):
    """The paper's F_1 Z_1 sin(alpha) is w_D w in dimensional form and needs no
    regularisation; Z_w at V = 0 equals Z_w at 0.5 and 1 m/s and does not depend on the
    difference step."""
    from shroudfan_sim.model import stability, trim
    from shroudfan_sim.model.slots import EULER_STATE_NAMES

    iw = EULER_STATE_NAMES.index("w")
    zw = []
    for V in (0.0, 0.5, 1.0):
        t = trim.trim(vehicle, trim.TrimCondition(speed=V))
        zw.append(stability.linearise(vehicle, t).A[iw, iw])
    assert zw[0] == pytest.approx(zw[1], rel=0.02) and zw[0] == pytest.approx(zw[2], rel=0.05)
    t = trim.trim(vehicle, trim.TrimCondition(speed=0.0))
    steps = []
    for d in (0.01, 0.3):
        X = np.tile(t.state, (2, 1))
        X[0, iw] += d
        X[1, iw] -= d
        _, XD = vehicle.evaluate_euler_batch(X, np.tile(t.controls, (2, 1)), t.env)
        steps.append((XD[0, iw] - XD[1, iw]) / (2 * d))
    assert steps[0] == pytest.approx(steps[1], rel=0.01)
    assert steps[0] == pytest.approx(zw[0], rel=0.01)
