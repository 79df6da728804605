"""SimCore takes the IMU's samples inside its integration call (``fuse_samples``): the same
flight, bit for bit, as one call per sample -- states, loads, environment rows, actuators,
every measurement of every sensor, counters and diagnostics -- through command changes and
actuator travel, command timeouts, a moving deck pose and its decay, Dryden wind, a ship,
sensor rates that do not divide the period, step calls of any length, and a divergence."""

import math

import numpy as np
import pytest

from shroudfan_sim.model.frames import ned_to_enu
from shroudfan_sim.model.params import CONTROL_NAMES
from shroudfan_sim.model.slots import ENV, OUT, STATE
from shroudfan_sim.sim.simcore import InitialCondition, SimCore
from shroudfan_sim.world import sensors as sen
from shroudfan_sim.world.ship import Ship
from shroudfan_sim.world.wind import Wind


def _pair(vehicle, overrides=None, **kw):
    """Two like cores, the first taking the IMU samples in its calls, the second one call per
    sample (as before)."""
    cores = []
    for fuse in (True, False):
        world = {k: (v() if callable(v) else v) for k, v in kw.items()}
        c = SimCore(vehicle, sensors=sen.SensorSuite(seed=11, overrides=overrides), **world)
        c.fuse_samples = fuse
        c.fused_calls = []  # the steps of each call that took samples inside it
        take = c.engine.step_sampled
        c.engine.step_sampled = lambda *a, _take=take, _c=c: (_c.fused_calls.append(a[4]),
                                                              _take(*a))[1]
        cores.append(c)
    return cores


def _accepted(problems):
    assert problems == []


def _same(a, b, got_a, got_b):
    for name in ("X", "U", "U_cmd", "E", "OUT"):
        assert np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True), name
    assert (a.steps, a.t, a.diverged, a.diverged_reason) == (b.steps, b.t, b.diverged,
                                                            b.diverged_reason)
    assert (a.in_failsafe, a.beyond_envelope) == (b.in_failsafe, b.beyond_envelope)
    assert a.counters == b.counters
    for k in set(got_a) | set(got_b):
        ma, mb = got_a.get(k, []), got_b.get(k, [])
        assert len(ma) == len(mb), k
        for x, y in zip(ma, mb):
            assert x[0] == y[0], k
            for u, v in zip(x[1:], y[1:]):
                assert np.array_equal(np.asarray(u), np.asarray(v), equal_nan=True), k


def _fly(cores, plan):
    """Both cores through the same plan of (step count, action before it)."""
    seen = [{}, {}]
    for n, act in plan:
        for c, got in zip(cores, seen):
            if act is not None:
                act(c)
            c.step(n)
            for k, v in c.pop_sensors().items():
                got.setdefault(k, []).extend(v)
    _same(*cores, *seen)
    a, b = cores
    assert a.fused_calls and not b.fused_calls  # (the path under test was taken)
    return seen


def test_the_fused_samples_are_the_samples_of_one_call_each(vehicle):
    a, b = _pair(vehicle, command_timeout=0.3)
    def command(u):
        return lambda c: _accepted(c.set_controls(CONTROL_NAMES, list(c.u_trim + u)))

    plan = [(4, None)] * 30
    plan += [(4, command(np.array([0.02, -0.01, 0.03, 0.0])))]  # the actuators travel
    plan += [(n, None) for n in (1, 3, 7, 2, 5, 11, 4, 4, 9)]
    plan += [(4, None)] * 60  # past the command timeout: the failsafe's trim
    plan += [(4, command(np.zeros(4)))] + [(13, None)] * 10
    seen = _fly((a, b), plan)
    assert a.counters.timeouts == 2  # (after each command)
    assert len(seen[0]["imu"]) > 100 and len(seen[0]["range"]) > 20 and seen[0]["fix"]


@pytest.mark.parametrize("imu_rate", [150.0, 400.0])
def test_odd_sensor_rates_a_wind_and_a_ship(vehicle, imu_rate):
    """Dryden wind in a hover; a ship's moving deck under the feet (contact); commands with a
    timeout; the IMU at 150 Hz (no divisor of the period) or at every step (every piece
    ends at one of its samples)."""
    overrides = {"imu.rate": imu_rate, "range.rate": 40.0, "deck_relative.rate": 30.0}
    command = (lambda c: _accepted(c.set_controls(CONTROL_NAMES, list(c.u_trim + 0.01))))
    plan = [(n, command if n == 17 else None) for n in (4, 4, 1, 6, 17, 3, 40, 4, 4, 8) * 6]
    a, b = _pair(
        vehicle, overrides, command_timeout=0.1,
        wind=lambda: Wind(speed=8.0, direction_from=1.0, turbulence="dryden", seed=5),
        initial=InitialCondition(h_over_r=2.0),
    )
    _fly((a, b), plan)
    assert a.counters.timeouts >= 1 and not a.diverged
    ship = Ship(sea_state=4, speed=5.0, heading=0.0, seed=3)
    x, y, z = ned_to_enu(ship.spot(0.0).position)
    ic = InitialCondition(mode="deck", x=x, y=y, heading=math.pi / 2, deck_height=z)
    a, b = _pair(vehicle, overrides, command_timeout=0.0, ship=ship, initial=ic)
    _fly((a, b), plan)
    assert a.OUT[0, OUT.I.contact_points] >= 4 and not a.diverged


def test_a_deck_pose_stream_that_stops(vehicle):
    """Deck poses at 20 Hz, then none: the held deck rates decay (DeckTracker.schedule) in
    the middle of runs of IMU samples."""
    a, b = _pair(vehicle, command_timeout=0.0, initial=InitialCondition(h_over_r=2.0))

    def pose(k):
        def act(c):
            z = 0.05 * math.sin(0.7 * k)
            c.set_deck(c.t, (0.0, 0.0, z), (1.0, 0.0, 0.0, 0.0), now=c.t)
        return act

    plan = [(20, pose(k)) for k in range(20)] + [(4, None)] * 200
    _fly((a, b), plan)
    assert a.counters.deck_stale == 1


@pytest.mark.parametrize("what", ["absurd_rate", "nonfinite"])
def test_a_divergence_in_the_middle_of_a_run(vehicle, what):
    a, b = _pair(vehicle, command_timeout=0.0)

    def spin(c):
        if what == "absurd_rate":
            c.X[0, STATE.I.rates_p] = 400.0  # far beyond the absurd body rate
        else:
            c.E[0, ENV.slice("wind")] = math.nan  # the environment row goes non-finite
    _fly((a, b), [(4, None)] * 5 + [(1, None), (16, spin)])
    assert a.diverged and b.diverged


def test_beyond_the_envelope_and_back(vehicle):
    """A body rate beyond envelope.rate_max (not absurd) in the middle of a run, then inside
    again, then beyond again: the envelope diagnostic and its count as one call per sample
    sets them."""
    a, b = _pair(vehicle, command_timeout=0.0)

    def rate(p):
        def act(c):
            c.X[0, STATE.I.rates_p] = p
        return act
    plan = [(4, None)] * 5 + [(1, None), (8, rate(8.0)), (8, None), (3, rate(0.0)), (12, None),
                              (5, rate(7.5)), (12, None)]
    _fly((a, b), plan)
    assert a.counters.envelope_exceeded == 2 and not a.diverged
