"""The deck-landing scenario on the model alone: its report's mechanics against independent
calculations, and whole landings that pass and fail their limits for the right reasons."""

import copy
import math

import numpy as np
import pytest
import yaml

from shroudfan_sim.control.deck_autopilot import Phase
from shroudfan_sim.scenarios import landing
from shroudfan_sim.scenarios.landing_report import TouchdownMonitor, gear_limit_load
from shroudfan_sim.model.frames import euler_to_dcm
from shroudfan_sim.model.params import ParameterError, config_file
from shroudfan_sim.model.vehicle import Vehicle, make_state


@pytest.fixture(scope="module")
def vehicle():
    return Vehicle()


def test_gear_limit_load_is_the_peak_of_the_legs_stroke(vehicle):
    """The 27.725 drop of the gear (landing_report.gear_limit_load): a slow contact stays on
    the pads, its peak the pads' spring k n s at the end of the compression (the damper, ramped
    in over the pad, small at that speed), s from the energy balance; the limit drop is within
    the gear's limit load factor."""
    v = vehicle.params.values
    n = len(v["contact.gear_points"])
    k, W = n * v["contact.gear_stiffness"], v["mass.weight"]
    m = W / 9.80665
    v0 = 0.05
    s = math.sqrt(m * v0 * v0 / k)  # 1/2 m v0^2 = 1/2 k s^2, lift = weight
    assert gear_limit_load(vehicle, v0, lift=1.0) == pytest.approx(k * s, rel=0.05)
    lim = v["contact.gear_limit_load_factor"]
    assert gear_limit_load(vehicle, 1.98) / W <= lim


def test_config_leaves_are_checked():
    with open(config_file("landing.yaml"), encoding="utf-8") as f:
        tree = yaml.safe_load(f)
    cfg = landing.load_config()
    assert cfg["limits.sink_rate"] == pytest.approx(1.98)
    bad = copy.deepcopy(tree)
    bad["limits"]["sink_rate"]["unit"] = "ft/s"
    with pytest.raises(ParameterError, match="limits.sink_rate"):
        landing.load_config_tree(bad)
    bad = copy.deepcopy(tree)
    del bad["touchdown"]["sink_rate"]["source"]
    with pytest.raises(ParameterError, match="touchdown.sink_rate"):
        landing.load_config_tree(bad)


def test_relative_pose_on_a_rolled_pitched_deck(vehicle):
    """The monitor's deck-frame position, relative velocity, tilt and foot heights against a
    direct construction: a vehicle 1 m above a deck rolled 5 deg, pitched -3 deg, yawed 20 deg,
    itself tilted with the deck (so level on it) and moving with the deck point under it."""
    mon = TouchdownMonitor(vehicle, 1, landing.load_config())
    e = (math.radians(5), math.radians(-3), math.radians(20))
    Cd = euler_to_dcm(*e)
    spot = np.array([10.0, -4.0, -6.0])
    r_deck = np.array([0.3, -0.2, -1.0])  # deck frame (z down): 1 m above
    p = spot + Cd @ r_deck
    omega = np.array([0.05, -0.02, 0.01])
    v_spot = np.array([5.0, 0.2, -0.4])
    v_here = v_spot + np.cross(omega, p - spot)
    x = make_state(position_ned=p, euler=e, velocity_body=Cd.T @ (v_here + Cd @ [0, 0, 0.7]))
    r_d, v_d, Crel, gear_h, rim_h = mon.relative(
        x[None], spot[None], v_spot[None], omega[None], Cd[None]
    )
    np.testing.assert_allclose(r_d[0], r_deck, atol=1e-12)
    np.testing.assert_allclose(v_d[0], [0, 0, 0.7], atol=1e-12)  # sinking 0.7 m/s onto it
    np.testing.assert_allclose(Crel[0], np.eye(3), atol=1e-12)
    feet = 1.0 - np.max(np.asarray(vehicle.params.values["contact.gear_points"])[:, 2])
    assert gear_h[0] == pytest.approx(feet)
    assert rim_h[0] == pytest.approx(1.0 - vehicle.params.values["geometry.rim_offset_z"])


@pytest.mark.parametrize("count", [1, 4, 12])
def test_reset_rows_restores_only_the_rows_reset(vehicle, count):
    """TouchdownMonitor.reset_rows of several rows at once (rl/'s batched autoreset): those
    rows as a new monitor's, the others untouched, and the geometry (4 feet, 12 rim points:
    arrays whose length can equal the number of rows reset) left alone."""
    n = 16
    mon = TouchdownMonitor(vehicle, n, landing.load_config())
    fresh = TouchdownMonitor(vehicle, n, landing.load_config())
    gear, rim = mon.gear.copy(), mon.rim.copy()
    mon.figures[:] = 7.0
    mon.flags[:] = True
    mon.bounces[:] = 3
    mon.settle_pos[:] = 1.5
    rows = np.arange(n - count, n)  # the last rows: beyond the length of the geometry arrays
    mon.reset_rows(rows)
    others = np.setdiff1d(np.arange(n), rows)
    np.testing.assert_array_equal(mon.figures[:, rows], fresh.figures[:, rows])
    np.testing.assert_array_equal(mon.flags[:, rows], fresh.flags[:, rows])
    np.testing.assert_array_equal(mon.bounces[rows], fresh.bounces[rows])
    np.testing.assert_array_equal(mon.settle_pos[rows], fresh.settle_pos[rows])
    assert np.all(mon.figures[:, others] == 7.0) and mon.flags[:, others].all()
    assert np.all(mon.bounces[others] == 3) and np.all(mon.settle_pos[others] == 1.5)
    np.testing.assert_array_equal(mon.gear, gear)
    np.testing.assert_array_equal(mon.rim, rim)


def test_the_autopilot_tracks_a_deck_moving_with_the_ship(vehicle):
    """TrimLQR about the station-keeping trim (ship speed, wind over deck) holds a target moving
    at the ship's velocity with no steady error (the velocity reference is in its state)."""
    from shroudfan_sim.control.autopilot import TrimLQR
    from shroudfan_sim.model import dynamics
    from shroudfan_sim.model import trim
    from shroudfan_sim.model.vehicle import make_env

    vs = np.array([5.144, 0.0, 0.0])
    cond = trim.TrimCondition(speed=5.144, heading=0.0, wind=(-5.0, -3.0, 0.0))
    reg = TrimLQR(vehicle, cond)
    th = reg.euler_trim
    x = make_state(
        position_ned=(0, 0, -20.0),
        velocity_body=euler_to_dcm(th[0], th[1], 0.0).T @ vs,
        euler=(th[0], th[1], 0.0),
    )[None].copy()
    E = make_env(wind_ned=(-5.0, -3.0, 0.0))[None].copy()
    out = np.zeros((1, dynamics.NOUT))
    dt = 1 / 400
    for k in range(4000):  # 10 s
        t = k * dt
        if k % 4 == 0:
            u = reg.track(x[0], np.array([1.0, 0.5, -20.0]) + vs * t, vs, 0.0)
        dynamics.step_batch(x, u[None], E, vehicle.P, dt, 1, out)
    t = 4000 * dt
    err = x[0, 0:3] - (np.array([1.0, 0.5, -20.0]) + vs * t)
    assert np.linalg.norm(err) < 0.1


@pytest.fixture(scope="module")
def sea_state_4(vehicle):
    return landing.fly(landing.LandingCase(sea_state=4, wod_speed=15, wod_direction=30, seed=0))


def test_a_sea_state_4_landing_passes_its_limits(sea_state_4):
    rep = sea_state_4.report
    f, lim = rep["figures"], rep["limits"]
    assert rep["passed"], rep["failures"]
    assert f["touchdown"] and not f["forced"] and not f["early_contact"]
    assert 0.3 < f["sink_rate_mps"] < lim["sink_rate"]
    assert f["position_error_m"] < lim["position_error"]
    assert f["peak_load_factor"] < lim["peak_load_factor"]
    assert not f["rim_strike"] and f["slide_m"] < lim["slide"]
    # the history is consistent with the report: on the deck at the end (the c.g. at the
    # feet's depth), and the touchdown between the approach and the end
    h = sea_state_4.history
    feet = np.asarray(h["feet_height_m"])
    # the lowest foot at the legs' deflection under the contact load (deck load, flat pitch)
    k = Vehicle().params.values["contact.gear_stiffness"]
    assert feet[-1] == pytest.approx(-np.asarray(h["contact_force_N"])[-1] / (4 * k), abs=0.02)
    t = np.asarray(h["t"])
    assert t[0] < f["touchdown_time_s"] < t[-1]
    assert set(np.unique(h["phase"])) == {int(p) for p in Phase}


def test_a_sea_state_6_landing_fails_for_the_deck_motion():
    """In sea state 6 (5 m waves) the spot heaves several metres: seed 2's deck rises into the
    vehicle while it keeps station 3 m above the mean deck."""
    rep = landing.fly(
        landing.LandingCase(sea_state=6, wod_speed=15, wod_direction=30, seed=2), record=False
    ).report
    assert not rep["passed"]
    assert rep["figures"]["early_contact"]
    assert any("before the final descent" in x for x in rep["failures"])


def test_the_same_case_alone_or_in_a_batch_lands_the_same():
    cfg = dict(landing.load_config())
    cfg["scenario.duration"] = 6.0
    a = landing.LandingCase(sea_state=5, wod_speed=10, wod_direction=-45, seed=7)
    b = landing.LandingCase(sea_state=3, wod_speed=20, wod_direction=60, seed=1)
    alone = landing.fly_batch([a], config=cfg, record=True)[0].history
    both = landing.fly_batch([b, a], config=cfg, record=True)[1].history
    for key in ("height_m", "x_deck_m", "y_deck_m", "tilt_deg"):
        np.testing.assert_array_equal(alone[key], both[key])
    assert len(alone["t"]) == 600


def test_a_referee_that_heard_nothing_reports_without_histories(vehicle):
    """A ROS landing whose nodes did not start (sim_node exited early): the referee never
    heard odom; its report and histories are still given (the launcher crashed here with an
    IndexError, hiding the node's own error)."""
    from shroudfan_sim.nodes import deck_landing as dl

    ref = dl.Referee(vehicle, dl.scenario(landing.LandingCase(), vehicle))
    assert ref.history() is None
    assert "no touchdown within the scenario time" in ref.report()["failures"]
