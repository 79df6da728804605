"""Coaxial rotors: momentum theory, blade-element closed forms, ground effect, symmetries."""

import math

import numpy as np
import pytest

from shroudfan_sim.model import params as prm
from shroudfan_sim.analysis import reference as ref
from shroudfan_sim.model import trim
from shroudfan_sim.model.atmosphere import RHO0 as RHO
from shroudfan_sim.model.rotors import NROT_OUT, rotor_system
from shroudfan_sim.model.slots import FLAG, OUT, ROTOR_OUT
from shroudfan_sim.model.vehicle import Vehicle

RO = ROTOR_OUT.I
FORCE, MOMENT = ROTOR_OUT.slice("force"), ROTOR_OUT.slice("moment")
WRENCH = slice(FORCE.start, MOMENT.stop)
_P = prm.load()
R = _P.R  # rotor radius, m
OMEGA = _P.omega  # rotor speed, rad/s
OR = OMEGA * R  # tip speed, m/s


def rot(
    P,
    u=0.0,
    v=0.0,
    w=0.0,
    p=0.0,
    q=0.0,
    r=0.0,
    dA=0.0,
    dB=0.0,
    dC=0.2,
    dP=0.0,
    theta=0.0,
    phi=0.0,
    hr=None,
    hdot=0.0,
):
    out = np.zeros(NROT_OUT)
    lam = (-math.sin(theta), math.sin(phi) * math.cos(theta), math.cos(phi) * math.cos(theta))
    h = math.inf if hr is None else hr * R
    rotor_system((u, v, w), (p, q, r), np.array([dA, dB, dC, dP]), (*lam, h, hdot), RHO, P, out)
    return out


def test_hover_momentum_theory(vehicle, free_vehicle):
    for P in (vehicle.P, free_vehicle.P):
        for c in (0.1, 0.2, 0.3):
            o = rot(P, dC=c)
            lam = o[RO.lambda_i]
            assert o[RO.CT] == pytest.approx(2 * lam * lam, rel=1e-12)  # C_T = 2 lambda_i^2
            T = o[RO.thrust]
            assert o[RO.w_i] == pytest.approx(
                ref.hover_induced_velocity(T, RHO, math.pi * R**2), rel=1e-10
            )


def test_climb_and_edgewise_momentum(free_vehicle):
    P = free_vehicle.P
    o = rot(P, w=-5.0, dC=0.25)  # axial climb at 5 m/s (w < 0)
    lam, lc = o[RO.lambda_i], 5.0 / OR
    assert o[RO.CT] == pytest.approx(2 * lam * (lam + lc), rel=1e-12)
    o = rot(P, u=20.0, dC=0.25)  # edgewise at 20 m/s (Glauert)
    lam, mu = o[RO.lambda_i], 20.0 / OR
    assert o[RO.CT] == pytest.approx(2 * lam * math.sqrt(mu * mu + lam * lam), rel=1e-12)


def test_blade_element_closed_form(params):
    """Untwisted blades in hover: C_T and C_Q per rotor equal the analytical integrals."""
    p0 = params.with_overrides({"rotor.twist": 0.0})
    veh = Vehicle(p0, shrouded=False)
    th = 0.18
    o = rot(veh.P, dC=th)
    lam = o[RO.lambda_i]
    e = p0.values["geometry.hub_diameter"] / p0.values["geometry.rotor_diameter"]
    sig = p0.values["rotor.blades_per_rotor"] * p0.values["rotor.chord"] / (math.pi * R)
    a, cd0, cd2 = (p0.values["rotor." + k] for k in ("lift_slope", "cd0", "cd2"))
    ct = sig * a / 2 * (th * (1 - e**3) / 3 - lam * (1 - e**2) / 2)
    # C_Q = sigma/2 int r [cd0 r^2 + cd2 (th r - lam)^2 + a (th r lam - lam^2)] dr
    poly = np.polynomial.Polynomial(
        [0, -a * lam**2 + cd2 * lam**2, a * th * lam - 2 * cd2 * th * lam, cd0 + cd2 * th**2]
    )
    cq = sig / 2 * (poly.integ()(1.0) - poly.integ()(e))
    assert o[RO.upper_CT] == pytest.approx(ct, rel=1e-12) and o[RO.lower_CT] == pytest.approx(
        ct, rel=1e-12
    )
    assert o[RO.upper_CQ] == pytest.approx(cq, rel=1e-12)
    assert o[RO.power] == pytest.approx(o[RO.CQ] * RHO * math.pi * R**2 * OR**3, rel=1e-12)


@pytest.mark.parametrize("hr", [0.5, 0.75, 1.0, 1.5, 2.0, 3.0])
def test_free_rotor_ground_effect_matches_cheeseman_bennett(free_vehicle, hr):
    ratio = trim.thrust_ratio_equal_power(free_vehicle, hr)
    assert ratio == pytest.approx(float(ref.cheeseman_bennett(hr)), rel=0.01)


def test_thrust_rises_as_height_falls(vehicle, free_vehicle):
    for veh in (vehicle, free_vehicle):
        t = [rot(veh.P, dC=0.2, hr=h)[RO.thrust] for h in (4.0, 2.0, 1.0, 0.5, 0.3)]
        assert np.all(np.diff(t) > 0)
        assert rot(veh.P, dC=0.2)[RO.thrust] < t[0]


@pytest.mark.parametrize("c", [0.12, 0.2, 0.28])
def test_static_thrust_gain_of_shroud(params, free_vehicle, c):
    """About 25 % static thrust gain at each collective (paper, Fig. 8).  In the paper's form
    (the duct lift unpaid, hull.duct_lift_power = 0) at equal power too: the ideal ducted fan
    with exit area = disk area gives 2^(1/3) = 1.26 (momentum theory).  With the duct lift's
    power paid (the default) the forces are the same and the power is higher."""
    paper = Vehicle(params.with_overrides({"hull.duct_lift_power": 0.0}))
    t_sh, out_sh = trim.vertical_force(paper, c)
    t_fr, out_fr = trim.vertical_force(free_vehicle, c)
    assert t_sh / t_fr == pytest.approx(1.25, abs=0.005)
    assert out_sh[OUT.I.rot_power] == pytest.approx(
        out_fr[OUT.I.rot_power], rel=1e-9
    )  # same power
    assert t_sh / t_fr == pytest.approx(float(ref.ducted_fan_thrust_ratio(1.0)), rel=0.01)
    assert params.values["hull.duct_lift_power"] == 1.0  # the default pays it
    t_paid, out_paid = trim.vertical_force(Vehicle(params), c)
    assert t_paid == pytest.approx(t_sh, rel=1e-12)
    assert out_paid[OUT.I.rot_power] > 1.1 * out_sh[OUT.I.rot_power]


def test_shroud_gain_fades_in_axial_climb(vehicle, free_vehicle):
    g = []
    for vc in (0.0, 5.0, 10.0, 15.0):
        g.append(
            trim.vertical_force(vehicle, 0.3, speed_axial=vc)[RO.force_X]
            / trim.vertical_force(free_vehicle, 0.3, speed_axial=vc)[RO.force_X]
        )
    assert np.all(np.diff(g) < 0)


@pytest.mark.parametrize("hr", [0.5, 1.0, 2.0])
def test_parities_in_pitch_at_hover(vehicle, free_vehicle, hr):
    """C_ZT even, C_XT and C_mT odd in pitch at V = 0 (paper, Fig. 10a-c)."""
    for P in (vehicle.P, free_vehicle.P):
        for th in (0.1, 0.3):
            a = rot(P, theta=th, hr=hr)
            b = rot(P, theta=-th, hr=hr)
            assert b[RO.force_Z] == pytest.approx(a[RO.force_Z], rel=1e-9)
            assert b[RO.force_X] == pytest.approx(-a[RO.force_X], rel=1e-9)
            assert b[RO.moment_M] == pytest.approx(-a[RO.moment_M], rel=1e-9)
            assert abs(a[RO.force_X]) > 1e-3 and abs(a[RO.moment_M]) > 1e-3


def _slopes(P, i):
    return [
        (rot(P, theta=0.05, hr=h)[i] - rot(P, theta=-0.05, hr=h)[i]) / 0.1
        for h in (3.0, 2.0, 1.0, 0.5)
    ]


def test_rotor_pitch_moment_slope_negative_growing(vehicle, free_vehicle):
    for P in (vehicle.P, free_vehicle.P):
        s = _slopes(P, 4)
        assert all(x < 0 for x in s)
        assert np.all(np.diff(np.abs(s)) > 0)


def test_shroud_reduces_rotor_slopes(params):
    """The shroud-induced velocity reduces the C_XT and C_mT slopes (paper, Fig. 10).  Compared
    at equal ground-image strength so that only the shroud-induced velocity differs."""
    p1 = params.with_overrides(
        {"rotor_ground.shroud_image_factor": 1.0, "rotor_ground.velocity_image": [0, 0, 0]}
    )
    sh, fr = Vehicle(p1, True), Vehicle(p1, False)
    for i in (0, 4):
        assert np.all(np.abs(_slopes(sh.P, i)) < np.abs(_slopes(fr.P, i)))


def test_control_and_damping_signs(vehicle):
    P = vehicle.P
    o = rot(P)
    assert abs(o[RO.moment_N]) < 1e-9 * abs(o[RO.torque])  # counter-rotation balances the torque
    assert rot(P, dB=0.05)[RO.moment_M] > 0.0  # aft cyclic: nose up
    assert rot(P, dA=0.05)[RO.moment_L] > 0.0  # right cyclic: roll right
    assert rot(P, dP=0.02)[RO.moment_N] > 0.0  # right pedal: yaw right
    assert rot(P, q=0.5)[RO.moment_M] < 0.0  # pitch damping
    assert rot(P, p=0.5)[RO.moment_L] < 0.0  # roll damping
    assert rot(P, w=3.0)[RO.thrust] > o[RO.thrust]  # descent raises thrust (less inflow)


def test_counter_rotating_rolling_moments_cancel(free_vehicle):
    o = rot(free_vehicle.P, u=20.0)
    Lu, Ll = o[RO.upper_moment_L], o[RO.lower_moment_L]
    assert Lu * Ll < 0
    assert abs(Lu + Ll) < 0.2 * abs(Lu)


def test_regime_solver_everywhere(vehicle):
    """The bracketed solve converges over the whole grid and reports, never crashes."""
    P = vehicle.P
    bad = 0
    for c in np.linspace(-0.1, 0.5, 7):
        for w in np.linspace(-15, 15, 7):
            for u in (0.0, 10.0, 40.0):
                for hr in (None, 0.3, 1.0):
                    o = rot(P, u=u, w=w, dC=c, hr=hr, theta=0.2)
                    assert np.all(np.isfinite(o))
                    assert int(o[RO.flags]) & FLAG.regime_not_converged == 0  # converged
                    bad += int(o[RO.flags]) & FLAG.outside_normal_working_state != 0
    assert bad > 0  # negative collectives are flagged
    assert int(rot(P, dC=-0.05)[RO.flags]) & FLAG.outside_normal_working_state
    vh = rot(P)[RO.w_i]
    assert int(rot(P, w=0.6 * vh)[RO.flags]) & FLAG.vortex_ring_state
    assert not int(rot(P)[RO.flags]) & FLAG.vortex_ring_state


def test_axial_descent_working_states_flagged(vehicle):
    """Past the vortex-ring band of axial descent (Leishman 2006 ch. 2:
    turbulent wake from 1.8 v_h, windmill brake beyond 2 v_h) the state is flagged, not left on
    the normal-state branch unmarked; the bands are exclusive and need little edgewise speed."""
    P = vehicle.P
    for k in np.linspace(0.0, 3.0, 31):
        vh0 = math.sqrt(rot(P)[RO.thrust] / (2 * RHO * math.pi * R**2))
        o = rot(P, w=k * vh0)
        vh = math.sqrt(o[RO.thrust] / (2 * RHO * math.pi * R**2))  # of this thrust
        f = int(o[RO.flags])
        assert bool(f & FLAG.windmill_brake_state) == (k * vh0 >= 1.8 * vh)
        assert not (f & FLAG.windmill_brake_state and f & FLAG.vortex_ring_state)
    vh0 = math.sqrt(rot(P)[RO.thrust] / (2 * RHO * math.pi * R**2))
    assert int(rot(P, w=2.5 * vh0)[RO.flags]) & FLAG.windmill_brake_state
    assert not int(rot(P, w=2.5 * vh0, u=vh0)[RO.flags]) & FLAG.windmill_brake_state


def test_dynamic_ground_effect(params):
    """Delta p = -rho dphi/dh V sin(gamma): sinking adds thrust, climbing removes it, in the
    amount of the distributed actuator disk and its image (within 2 %); nothing out of
    ground effect."""
    on = Vehicle(params)
    off = Vehicle(params.with_overrides({"rotor_ground.dynamic_gain": 0.0}))
    for hr in (0.5, 1.0, 3.0):
        for sink in (0.5, 1.0):
            d_sink = (
                rot(on.P, hr=hr, hdot=-sink)[RO.thrust] - rot(off.P, hr=hr, hdot=-sink)[RO.thrust]
            )
            d_climb = (
                rot(on.P, hr=hr, hdot=+sink)[RO.thrust] - rot(off.P, hr=hr, hdot=+sink)[RO.thrust]
            )
            assert d_sink > 0 > d_climb
            o = rot(on.P, hr=hr, hdot=-sink)
            dT = o[RO.dCT_dynamic] * RHO * math.pi * R**2 * OR**2
            assert dT == pytest.approx(
                ref.dynamic_ground_effect_thrust(hr, sink, o[RO.w_i], R=R, rho=RHO), rel=0.02
            )
    assert rot(on.P, hdot=-1.0)[RO.dCT_dynamic] == 0.0


def _dense_blade_element(params, lam, u, v, w, p, q, r, dA, dB, dC, dP, n=400):
    """Independent oracle: the blade-element integrals on a dense midpoint grid, free rotor,
    no ground (uniform inflow lam), in numpy."""
    v_ = params.values
    R = 0.5 * v_["geometry.rotor_diameter"]
    Om = v_["propulsion.rotor_speed"] * math.pi / 30
    OR = Om * R
    e = v_["geometry.hub_diameter"] / v_["geometry.rotor_diameter"]
    sig = v_["rotor.blades_per_rotor"] * v_["rotor.chord"] / (math.pi * R)
    a, cd0, cd2, tw, rref = (
        v_["rotor." + k]
        for k in ("lift_slope", "cd0", "cd2", "twist", "collective_reference_station")
    )
    sense_u = v_["rotor.upper_rotor_sense"]
    sep, zd = v_["geometry.rotor_separation"], v_["geometry.disk_offset_z"]
    rr = e + (np.arange(n) + 0.5) / n * (1 - e)
    ps = (np.arange(n) + 0.5) / n * 2 * math.pi
    Rg, Pg = np.meshgrid(rr, ps, indexing="ij")
    dA_ = (1 - e) / n / n  # dr * dpsi / (2 pi)
    tot = np.zeros(6)
    for s, z in ((sense_u, zd - sep / 2), (-sense_u, zd + sep / 2)):
        Z = z / R
        x, y = Rg * np.cos(Pg), Rg * np.sin(Pg)
        om = np.array([p, q, r]) / Om
        oxr = np.stack([om[1] * Z - om[2] * y, om[2] * x - om[0] * Z, om[0] * y - om[1] * x])
        et = np.stack([-s * np.sin(Pg), s * np.cos(Pg), 0 * Pg])
        vel = np.array([u, v, w])[:, None, None] / OR + oxr
        UT = Rg + vel[0] * et[0] + vel[1] * et[1]
        # Coleman wake skew with the design-weight hover inflow ratio
        lref = math.sqrt(v_["mass.weight"] / (2 * RHO * math.pi * R * R)) / OR
        kmu = v_["rotor.inflow_skew_gain"] / (lref + math.hypot(lref, math.hypot(u, v) / OR))
        UP = lam * (1 - kmu * (x * u + y * v) / OR) - vel[2]
        th = dC - s * dP + tw * (Rg - rref) + dB * np.cos(Pg) - dA * np.sin(Pg)
        lift = a * (th * UT**2 - UP * UT)
        tang = cd0 * UT**2 + cd2 * (th * UT - UP) ** 2 + a * (th * UT * UP - UP**2)
        F = np.stack([-tang * et[0], -tang * et[1], -lift]) * dA_
        M = np.stack([y * F[2] - Z * F[1], Z * F[0] - x * F[2], x * F[1] - y * F[0]])
        tot[:3] += F.sum(axis=(1, 2)) * sig / 2
        tot[3:] += M.sum(axis=(1, 2)) * sig / 2
    fs = RHO * math.pi * R**2 * OR**2
    return tot * np.array([fs] * 3 + [fs * R] * 3)


@pytest.mark.parametrize(
    "case",
    [
        dict(u=20.0, v=-4.0, w=-2.0, p=0.3, q=-0.4, r=0.2, dA=0.03, dB=-0.04, dC=0.22, dP=0.01),
        dict(u=-8.0, v=12.0, w=3.0, p=-0.5, q=0.1, r=-0.3, dA=-0.05, dB=0.06, dC=0.15, dP=-0.02),
    ],
)
def test_quadrature_is_exact_against_dense_integration(params, case):
    # the quadrature is exact for the linear-lift polynomial integrands: these hostile cases
    # put some sections past the linear range, so the post-stall law is moved out of reach
    # here (its own tests follow); with it, the same cases differ from linear lift
    lin = Vehicle(params.with_overrides({"rotor.lift_linear_limit": 0.59}), shrouded=False)
    o = rot(lin.P, **case)
    ref_loads = _dense_blade_element(params, o[RO.lambda_i], **case)
    assert np.allclose(o[WRENCH], ref_loads, rtol=2e-4, atol=2e-3 * abs(ref_loads[2]) * 1e-3)


def test_post_stall_lift_saturates_and_drag_rises(params):
    """Past the linear range the section lift saturates (Cl_max = a (alpha_lin + w)) and the
    drag rises, continuously: thrust vs collective is smooth and falls below linear lift."""
    fr = Vehicle(params, shrouded=False)
    lin = Vehicle(params.with_overrides({"rotor.lift_linear_limit": 0.59}), shrouded=False)
    cs = np.linspace(0.30, 0.45, 61)
    t = np.array([rot(fr.P, dC=c)[RO.thrust] for c in cs])
    t_lin = np.array([rot(lin.P, dC=c)[RO.thrust] for c in cs])
    q = np.array([rot(fr.P, dC=c)[RO.torque] for c in cs])
    q_lin = np.array([rot(lin.P, dC=c)[RO.torque] for c in cs])
    assert t[-1] < 0.97 * t_lin[-1]  # lift saturated
    assert q[-1] / t[-1] > q_lin[-1] / t_lin[-1]  # drag risen: more torque per unit thrust
    s = np.diff(t) / np.diff(cs)
    assert np.max(np.abs(np.diff(s))) < 0.05 * np.max(np.abs(s))  # no slope jump
    o = rot(fr.P, dC=0.45)
    f = int(o[RO.flags])
    assert f & FLAG.blade_stall and not f & FLAG.regime_not_converged


def test_thrust_smooth_through_the_old_image_cap(vehicle, free_vehicle):
    """The hard cap of the image strength (0.9) put slope jumps in thrust vs height
    at h/R 0.418 (shrouded), 0.600 (lower rotor), 0.341 (free); the smooth saturation has
    none: fine sampling every 0.002 through them."""
    hs = np.arange(0.30, 0.70, 0.002)
    for veh in (vehicle, free_vehicle):
        for slot in (RO.thrust, RO.upper_thrust, RO.lower_thrust, RO.moment_M):
            rows = []
            for h in hs:
                o = rot(veh.P, dC=0.2, hr=h, theta=0.05)
                rows.append(o[slot])
            s = np.diff(rows) / np.diff(hs)
            assert np.max(np.abs(np.diff(s))) < 0.05 * np.max(np.abs(s)), slot


@pytest.mark.parametrize("psi", [0.37, 1.9, -2.6])
def test_vehicle_axial_symmetry_out_of_ground_effect(vehicle, psi):
    """Hull + both rotors: rotating the velocity and rates about z_B rotates the total force
    and moment the same way (the exact quadrature keeps the rotors' azimuth symmetry)."""
    c, s = math.cos(psi), math.sin(psi)
    Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    v = np.array([14.0, -3.0, -2.0])
    w = np.array([0.3, -0.2, 0.1])
    a = rot(vehicle.P, *v, *w, dC=0.22)
    b = rot(vehicle.P, *(Rz @ v), *(Rz @ w), dC=0.22)
    assert np.allclose(b[FORCE], Rz @ a[FORCE], rtol=1e-9, atol=1e-7)
    assert np.allclose(b[MOMENT], Rz @ a[MOMENT], rtol=1e-9, atol=1e-7)
    assert b[RO.thrust] == pytest.approx(a[RO.thrust], rel=1e-12) and b[RO.power] == pytest.approx(
        a[RO.power], rel=1e-12
    )


@pytest.mark.parametrize(
    "c, hr, w, u", [(0.25, 0.5, 0.0, 0.0), (0.35, 0.5, 2.0, 0.0), (0.45, None, 0.0, 10.0)]
)
def test_stalled_regime_solve_is_fast_and_exact(vehicle, c, hr, w, u):
    """The element-by-element solve (blade stall) starts with a Newton step on the linear-lift
    slope and continues by safeguarded secant steps: at most 7 residual evaluations (9 with
    the former Illinois bracket), root equal to an independent brentq to 1e-12."""
    from scipy.optimize import brentq

    from shroudfan_sim.model import blades as B
    from shroudfan_sim.model import rotors as M

    P = vehicle.P
    h = math.inf if hr is None else hr * R
    env = M.inflow_environment(P, u, 0.0, w, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, h, 0.0)
    vel, rr, gam, duct, skew, gc, dyn, h_eff, on_ground, _ = env
    T = B.element_table(P)
    U = np.array([0.0, 0.0, c, 0.0])
    c0, c1, c2 = B.blade_polynomial(
        P, U, rr, gam, duct, skew, gc, vel[2], 0.0, 0.0, 1.0, h_eff, on_ground, T
    )
    mu2 = gam[0] ** 2 + gam[1] ** 2
    lam0, _, _ = M.solve_regime(c0 - dyn * vel[2], c1 + dyn, c2, mu2, gam[2])
    assert max(ld[7] for ld in B.loads(P, lam0, T)) > P[M.PI.a_lin]
    lam, n, ok = M.solve_regime_stalled(P, T, lam0, dyn, vel[2], mu2, gam[2], c1 + dyn, c2)

    def f(x):
        return M._stalled_residual(P, T, x, dyn, vel[2], mu2, gam[2])

    ref = brentq(f, 0.5 * lam0, 1.5 * lam0, xtol=1e-16, rtol=4 * np.finfo(float).eps)
    assert ok and n <= 6 and abs(lam - ref) < 1e-12


def test_the_kernels_tanh_is_libm_tanh_within_two_ulp():
    """blades.tanh (arithmetic only, so that the element loops vectorise) against math.tanh:
    at most 2 ulp apart over the range (most points equal), +-1 beyond |x| = 20, nan kept."""
    from shroudfan_sim.model import blades

    x = np.concatenate([np.linspace(-25.0, 25.0, 100001), np.geomspace(1e-300, 30.0, 20001)])
    ours = np.array([blades.tanh(v) for v in x])
    libm = np.array([math.tanh(v) for v in x])
    ulp = np.abs(ours - libm) / np.spacing(np.abs(libm))
    assert ulp.max() <= 2.0 and (ours == libm).mean() > 0.8
    assert blades.tanh(21.0) == 1.0 and blades.tanh(-21.0) == -1.0
    assert math.isnan(blades.tanh(math.nan)) and blades.tanh(0.0) == 0.0


def test_the_vectorised_kernels_equal_the_scalar_kernels_before_them():
    """rotor_system over a grid (linear lift, stalled blades, the image saturated near the
    deck) and 40 RK4 steps of a deck landing (test/rotor_cases.py) against the scalar kernels
    before the structure-of-arrays table (test/data/rotors_before_vectorised.json): bit for
    bit where no tanh enters (linear lift, the image below its knee: the same operations in
    the same order); elsewhere within 1e-13 of each output's largest magnitude over the
    cases (the kernels' tanh is within 2 ulp of libm's; measured 1.4e-15)."""
    import json
    import os

    import rotor_cases

    with open(
        os.path.join(os.path.dirname(__file__), "data", "rotors_before_vectorised.json")
    ) as f:
        before = {k: np.array(v) for k, v in json.load(f).items()}
    now = rotor_cases.compute()
    assert np.array_equal(now["inputs"], before["inputs"])
    for key in ("shrouded", "free", "X", "OUT"):
        a, b = before[key], now[key]
        assert np.array_equal(np.isnan(a), np.isnan(b)), key
        a, b = np.nan_to_num(a, posinf=0.0, neginf=0.0), np.nan_to_num(b, posinf=0.0, neginf=0.0)
        scale = np.abs(a).max(axis=0)
        assert np.all(np.abs(b - a) <= 1e-13 * scale), key
    ins = before["inputs"]
    for key, P in (("shrouded", Vehicle().P), ("free", Vehicle(shrouded=False).P)):
        a, b = before[key], now[key]
        linear = (a[:, RO.max_aoa] <= P[prm.PI.a_lin]) & (ins[:, 1] >= 2.0)
        assert linear.sum() >= 8
        same = (a == b) | (np.isnan(a) & np.isnan(b))
        assert same[linear].all(), key
