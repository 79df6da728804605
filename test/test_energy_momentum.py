"""Energy and momentum of the through-flow: the momentum (ram) drag
hull.momentum_drag and the duct lift's induced power hull.duct_lift_power, each a factor
(0 = the paper's literal form, 1 = as derived; docs/conformance.md)."""

import math

import numpy as np
import pytest

from shroudfan_sim.model import hull, stability, trim
from shroudfan_sim.model.atmosphere import RHO0 as RHO
from shroudfan_sim.model.params import PI
from shroudfan_sim.model.slots import EULER_STATE_NAMES, OUT
from shroudfan_sim.model.vehicle import Vehicle

OI = OUT.I
X, Y, Z = (hull.HullLoads._fields.index(f) for f in ("X", "Y", "Z"))
IU = EULER_STATE_NAMES.index("u")
W_I = 15.0  # induced velocity of the hull calls (m/s), about the hover value


def _with(params, km, kp):
    return params.with_overrides({"hull.momentum_drag": km, "hull.duct_lift_power": kp})


@pytest.fixture(scope="module")
def on(params):
    return _with(params, 1.0, 1.0)


@pytest.fixture(scope="module")
def off(params):
    return _with(params, 0.0, 0.0)


def _hull(P, u, v=0.0, w=0.0):
    return np.array(hull.hull_loads(u, v, w, 0.0, 0.0, 0.0, W_I, 0, 0, 1, 0.0, 0.0, RHO, P))


def _mdot(P, w=0.0):
    return RHO * math.pi * P[PI.R] ** 2 * (W_I - w)


def test_momentum_drag_is_mdot_u(on, off):
    """Term on: the hull's X gains exactly -mdot u (mdot = rho pi R^2 w_D), and at small
    speed that is nearly all of its drag; off: the paper's form, a small fraction of it."""
    for u, w in ((0.5, 0.0), (2.0, 1.5), (-1.0, -2.0)):
        d = _hull(on.P, u, 0.0, w)[X] - _hull(off.P, u, 0.0, w)[X]
        assert d == pytest.approx(-_mdot(on.P, w) * u, rel=1e-12)
    u = 0.5
    assert _hull(on.P, u)[X] == pytest.approx(-_mdot(on.P) * u, rel=0.05)
    assert abs(_hull(off.P, u)[X]) < 0.05 * _mdot(off.P) * u


def test_momentum_drag_symmetry(on):
    """Drag odd in u and in v, no side force at v = 0; the axial force is untouched."""
    for u in (0.3, 4.0):
        a, b = _hull(on.P, u, 0.0, 0.5), _hull(on.P, -u, 0.0, 0.5)
        assert a[X] == pytest.approx(-b[X], rel=1e-12)
        assert a[Y] == 0.0 and b[Y] == 0.0
        assert a[Z] == pytest.approx(b[Z], rel=1e-12)
    c, d = _hull(on.P, 2.0, 3.0), _hull(on.P, 2.0, -3.0)
    assert c[Y] == pytest.approx(-d[Y], rel=1e-12)
    assert c[X] == pytest.approx(d[X], rel=1e-12)


def test_hover_speed_damping(on, off):
    """X_u at the hover trim: -mdot/m within 20 % with the term on, two orders below off."""
    for prm, near in ((on, True), (off, False)):
        veh = Vehicle(prm)
        t = trim.trim(veh, trim.TrimCondition(0.0))
        xu = stability.linearise(veh, t).A[IU, IU]
        (row,), _ = veh.evaluate_euler_batch(t.state[None], t.controls[None], t.env[None])
        ref = -RHO * math.pi * prm.R**2 * row[OI.w_D] / prm.mass
        if near:
            assert xu == pytest.approx(ref, rel=0.2)
        else:
            assert abs(xu) < 0.1 * abs(ref)


def _fm(prm):
    hv = trim.hover(Vehicle(prm))
    T = hv.rotor_thrust_N + hv.hull_lift_N
    sigma = T / (2 * hv.rotor_thrust_N)  # exit area ratio of the model's thrust split
    return T**1.5 / math.sqrt(4 * sigma * RHO * math.pi * prm.R**2) / hv.power_W, hv


def test_figure_of_merit_below_one(on, off):
    """Against the ideal ducted fan T^1.5 / sqrt(4 rho A sigma_d) the FM is below 1 with the
    duct lift paid for (above 1 in the paper's form, where the hull lift is free)."""
    fm_on, hv_on = _fm(on)
    fm_off, hv_off = _fm(off)
    assert fm_on < 1.0 < fm_off
    # the hover trim itself is the same (the term costs power, not thrust)
    assert hv_on.collective == pytest.approx(hv_off.collective, abs=1e-9)


def _rotor_row(prm, speed=0.0, beta_x=0.0, shrouded=True):
    """Output row at the hover collective, edgewise speed along beta_x (level, no rates)."""
    veh = Vehicle(prm, shrouded=shrouded)
    c = trim.hover(Vehicle(prm)).collective
    x, E = veh.condition(speed=speed, beta_x=beta_x)
    o, _ = veh.evaluate(x, [0.0, 0.0, c, 0.0], E)
    return o


def test_duct_power_is_duct_lift_times_through_flow(on, off):
    """At hover the power increment is the hull's lift times w_D, carried by the rotors'
    torque in proportion to their thrusts with the torque's yaw reaction; forces unchanged,
    the free rotors unchanged."""
    a, b = _rotor_row(on), _rotor_row(off)
    dP = a[OI.rot_power] - b[OI.rot_power]
    assert dP == pytest.approx(-a[OI.hull_force_Z] * a[OI.w_D], rel=1e-9)
    assert dP > 0.0
    assert a[OI.rot_power] == pytest.approx(a[OI.rot_torque] * on.omega, rel=1e-12)
    for s in ("rot_force_X", "rot_force_Y", "rot_force_Z", "rot_thrust", "hull_force_Z"):
        assert a[OI[s]] == pytest.approx(b[OI[s]], rel=1e-12, abs=1e-12)
    dQu = a[OI.rot_upper_torque] - b[OI.rot_upper_torque]
    dQl = a[OI.rot_lower_torque] - b[OI.rot_lower_torque]
    share = a[OI.rot_upper_thrust] / a[OI.rot_thrust]
    assert dQu / (dQu + dQl) == pytest.approx(share, rel=1e-9)
    s_up = on.P[PI.sense_upper]
    dN = a[OI.rot_moment_N] - b[OI.rot_moment_N]
    assert dN == pytest.approx(-s_up * (dQu - dQl), rel=1e-9, abs=1e-9)
    fa, fb = _rotor_row(on, shrouded=False), _rotor_row(off, shrouded=False)
    assert fa[OI.rot_power] == fb[OI.rot_power]


def test_duct_power_even_in_edgewise_speed(on, off):
    """The duct power increment is even in u and v (it depends on the axial flow only)."""

    def inc(beta_x):
        a, b = _rotor_row(on, 3.0, beta_x), _rotor_row(off, 3.0, beta_x)
        return a[OI.rot_power] - b[OI.rot_power]

    assert inc(0.0) > 0.0
    assert inc(0.0) == pytest.approx(inc(math.pi), rel=1e-9)  # +-u
    assert inc(0.5 * math.pi) == pytest.approx(inc(-0.5 * math.pi), rel=1e-9)  # +-v
