"""The reference models against their closed forms and textbook values."""

import math

import numpy as np
import pytest

from shroudfan_sim.analysis import reference as ref


def test_cheeseman_bennett_and_hayden():
    assert float(ref.cheeseman_bennett(1.0)) == pytest.approx(1.0667, abs=1e-4)  # z/R = 1: 1.067
    assert float(ref.cheeseman_bennett(0.5)) == pytest.approx(4 / 3)
    assert float(ref.cheeseman_bennett_power_ratio(1.0)) == pytest.approx(1 - 1 / 16)
    assert float(ref.hayden_power_ratio(1.0)) == pytest.approx(1 / (0.9926 + 0.03794 * 4))
    assert float(ref.cheeseman_bennett(100.0)) == pytest.approx(1.0, abs=1e-5)


def test_ducted_fan_momentum_theory():
    assert float(ref.ducted_fan_thrust_ratio(0.5)) == pytest.approx(1.0)  # the open rotor's wake
    assert float(ref.ducted_fan_thrust_ratio(1.0)) == pytest.approx(2 ** (1 / 3))
    assert float(ref.ducted_fan_rotor_share(1.0)) == pytest.approx(0.5)
    assert ref.hover_induced_velocity(800, 1.225, math.pi * 0.55**2) == pytest.approx(
        18.54, abs=0.01
    )


def test_biot_savart_on_the_axis_of_a_ring():
    a, gam, n = 0.75, 3.0, 720
    phi = (np.arange(n) + 0.5) * 2 * math.pi / n
    nodes = np.stack([a * np.cos(phi), a * np.sin(phi), 0 * phi], 1)
    dl = a * 2 * math.pi / n * np.stack([-np.sin(phi), np.cos(phi), 0 * phi], 1)
    z = np.array([0.0, 0.3, 1.0, 2.5])
    pts = np.stack([0 * z, 0 * z, z], 1)
    v = ref._biot_savart(pts, nodes, dl, gam, core=0.0)
    assert np.allclose(v[:, 2], ref.ring_axis_velocity(a, gam, z), rtol=1e-5)
    assert np.allclose(v[:, :2], 0.0, atol=1e-12)
    assert v[0, 2] == pytest.approx(gam / (2 * a), rel=1e-5)


def test_vortex_ring_near_a_wall_symmetries_and_limits():
    for hr in (1.0, 2.0):
        a = ref.vortex_ring_ground_increments(hr, math.radians(12))
        b = ref.vortex_ring_ground_increments(hr, math.radians(-12))
        assert b[1] == pytest.approx(a[1], rel=1e-9)  # dCz even in pitch
        assert b[0] == pytest.approx(-a[0], rel=1e-9)  # dCx odd
        assert b[2] == pytest.approx(-a[2], rel=1e-9)  # dCm odd
    near, far = (
        ref.vortex_ring_ground_increments(1.0, 0.0),
        ref.vortex_ring_ground_increments(20.0, 0.0),
    )
    assert near[1] > 0.1 and abs(far[1]) < 1e-3  # a lift loss that vanishes far away
    assert abs(near[0]) < 1e-12 and abs(near[2]) < 1e-12  # level: no in-plane force, no moment
    # the increment depends on w_i only through the reference pressure: scale-free
    assert ref.vortex_ring_ground_increments(1.5, 0.1, w_i=10.0) == pytest.approx(
        ref.vortex_ring_ground_increments(1.5, 0.1, w_i=20.0), rel=1e-9
    )


def test_suckdown_correlation_form():
    a = float(ref.jet_suckdown(0.5, 2.0, 1.0))
    b = float(ref.jet_suckdown(1.0, 2.0, 1.0))
    assert a < b < 0 and a / b == pytest.approx(4.0)


def test_dynamic_ground_effect_disk_tends_to_the_point_source():
    """The distributed actuator disk and its image: far from the ground the thrust increment
    of a sink rate tends to rho pi R^2 (R^2 / 8 h^2) w_D V_sink (the image point source)."""
    R, w, vs = 0.55, 15.0, 1.0
    for hr, tol in ((8.0, 0.01), (16.0, 0.003)):
        far = 1.225 * math.pi * R * R * (1 / (8 * hr * hr)) * w * vs
        assert ref.dynamic_ground_effect_thrust(hr, vs, w, R=R) == pytest.approx(far, rel=tol)
    near = ref.dynamic_ground_effect_thrust(1.0, vs, w, R=R)
    assert 0 < near < 1.225 * math.pi * R * R / 8 * w * vs  # spread-out disk: less than the point
    assert ref.dynamic_ground_effect_thrust(1.0, -vs, w, R=R) == pytest.approx(
        -near
    )  # climbing: a loss
