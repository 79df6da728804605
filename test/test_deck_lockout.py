"""Issue 21, "No lock-out, ever" and "Timing rules" (no ROS): deck-pose stamps far in the
future or from a restarted clock are refused as stamp jumps and the deck is re-acquired;
1 kHz deck poses stamped as a ROS publisher does are all accepted; lockstep at a real-time
factor does not catch up an idle wait; every documented rate_hz starts a deck start at rest
with both packaged vehicles."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from shroudfan_sim.model import params as prm
from shroudfan_sim.model.slots import STATE
from shroudfan_sim.model.vehicle import Vehicle
from shroudfan_sim.nodes.common import header_ns, stamp_seconds
from shroudfan_sim.nodes.sim_parameters import PARAMETERS
from shroudfan_sim.sim import deck
from shroudfan_sim.sim.lockstep import NS
from shroudfan_sim.sim.pacing import Pacer
from shroudfan_sim.sim.simcore import InitialCondition, SimCore, deck_quaternion_enu

FLAT = deck_quaternion_enu()
POS, VEL, RATES = (STATE.slice(g) for g in ("position", "velocity", "rates"))


def landed(vehicle, rate=400.0):
    return SimCore(vehicle, rate=rate, initial=InitialCondition(mode="deck"), command_timeout=0)


def ros_stamp(ns):
    """A header.stamp of ``ns`` integer nanoseconds as sim_node hands it to SimCore.set_deck:
    its seconds (nodes.common.stamp_seconds) and its integer nanoseconds (header_ns), the
    stamp the rules compare."""
    msg = SimpleNamespace(header=SimpleNamespace(stamp=SimpleNamespace()))
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(ns), NS)
    return {"stamp": stamp_seconds(msg), "ns": header_ns(msg)}


def deck_pose(c, stamp, z=0.0):
    """c.set_deck of the flat deck at height z, stamped ``stamp`` (s, or a ros_stamp)."""
    kw = stamp if isinstance(stamp, dict) else {"stamp": stamp}
    return c.set_deck(position_enu=(0.0, 0.0, z), quat_enu=FLAT, frame_id="odom", **kw)


def poses(c, stamps, z=0.0, steps=4):
    """Feed deck poses at the stamps (s, or ros_stamp), ``steps`` integration steps after
    each; returns the number that set the deck (accepted, or refused and re-acquiring the
    deck there)."""
    accepted = 0
    for s in stamps:
        probs = deck_pose(c, s, z)
        accepted += not probs or any("re-acquired" in p for p in probs)
        c.step(steps)
    return accepted


# -- (a) no lock-out by stamps ---------------------------------------------------------------
def test_a_pose_stamped_far_in_the_future_is_refused_and_locks_nothing_out(vehicle):
    c = landed(vehicle)
    assert poses(c, [1.0 + 0.01 * k for k in range(10)]) == 10
    probs = c.set_deck(2e9, (0.0, 0.0, 0.0), FLAT, "odom")  # (sec = 2e9, as a message has it)
    assert probs and "stamp" in probs[0], probs
    assert c.counters.deck_stamp_jump == 1
    # the poses after it, on the publisher's clock, are all accepted (before: 100 of 100
    # refused as reversed until ~/reset)
    assert poses(c, [1.1 + 0.01 * k for k in range(100)]) == 100
    assert c.counters.deck_stamp_jump == 1 and not c.deck_stale


def test_a_first_pose_far_in_the_future_is_left_behind_after_consistent_poses(vehicle):
    c = landed(vehicle)
    assert c.set_deck(2e9, (0.0, 0.0, 0.0), FLAT, "odom") == []  # the first: nothing to judge by
    n = poses(c, [1.0 + 0.01 * k for k in range(100)])
    # the first DECK_REACQUIRE are refused as stamp jumps, the last of them re-acquires
    assert n == 100 - (deck.DECK_REACQUIRE - 1), n  # before: 0 of 100
    assert c.counters.deck_reacquired == 1
    assert c.counters.deck_stamp_jump == deck.DECK_REACQUIRE


def test_a_publisher_restarting_its_clock_is_re_acquired(vehicle):
    c = landed(vehicle)
    assert poses(c, [0.01 * k for k in range(1, 501)]) == 500  # 5 s of poses
    t0 = c.t
    # restarted: stamps from 0 again (0 itself is no stamp), the deck 3 cm lower meanwhile
    n = poses(c, [0.01 * k for k in range(1, 101)], z=-0.03)
    assert n == 100 - (deck.DECK_REACQUIRE - 1), n  # before: 0 of 100
    assert c.counters.deck_stamp_jump == deck.DECK_REACQUIRE
    assert c.counters.deck_reacquired == 1
    assert c.deck_pose_enu()[0][2] == pytest.approx(-0.03, abs=1e-9)
    assert c.t > t0 and not c.deck_stale and np.all(np.isfinite(c.X))


def test_a_single_stray_old_stamp_is_a_plain_refusal():
    """A pose a few ms out of order is refused (deck_stamp) and re-acquires nothing; one
    stamped more than DECK_STAMP_LEAD behind or ahead is a stamp jump."""
    from shroudfan_sim.sim.simcore import Counters

    cn = Counters()
    tr = deck.DeckTracker(0.01, cn, lambda p, n: -1.0, lambda v: None)
    tr.reset(_env())
    assert tr.set_pose(0.0, 10.0, (0, 0, 0), FLAT) == []
    assert tr.set_pose(0.01, 10.01, (0, 0, 0), FLAT) == []
    assert "reversed" in tr.set_pose(0.02, 10.005, (0, 0, 0), FLAT)[0]
    assert cn.deck_stamp == 1 and cn.deck_stamp_jump == 0
    assert tr.set_pose(0.02, 10.02, (0, 0, 0), FLAT) == []
    lead = deck.DECK_STAMP_LEAD
    assert "stamp jump" in tr.set_pose(0.03, 10.03 + lead + 0.01, (0, 0, 0), FLAT)[0]
    assert "stamp jump" in tr.set_pose(0.04, 10.02 - lead - 0.01, (0, 0, 0), FLAT)[0]
    assert cn.deck_stamp_jump == 2 and cn.deck_reacquired == 0
    # a stamp up to DECK_STAMP_LEAD ahead of the receiver's elapsed time is no jump (a late
    # pose followed by a punctual one)
    assert tr.set_pose(0.05, 10.03 + lead - 0.05, (0, 0, 0), FLAT) == []


def test_the_stamp_lead_is_measured_on_the_receivers_clock():
    """After a divergence sim time holds but sim_node's clock (``now``, /clock) runs on, and a
    /clock follower stamps with it: slow poses 3 s apart are no stamp jumps."""
    from shroudfan_sim.sim.simcore import Counters

    cn = Counters()
    tr = deck.DeckTracker(0.01, cn, lambda p, n: -1.0, lambda v: None)
    tr.reset(_env())
    for k in range(5):
        assert tr.set_pose(5.0, 5.0 + 3.0 * k, (0, 0, 0), FLAT, now=5.0 + 3.0 * k) == [], k
    assert cn.total_rejected() == 0


def _env():
    from shroudfan_sim.model import ground as gnd
    from shroudfan_sim.model.vehicle import make_env

    return make_env(gnd.flat(0.0))[None].copy()


# -- (b) 1 kHz deck poses, stamped as a ROS publisher does -----------------------------------
@pytest.mark.parametrize("base_ns", [1 * NS, 1_766_451_200 * NS + 123_456_789])
def test_deck_poses_at_exactly_1_khz_are_all_accepted(vehicle, base_ns):
    """ship_node's highest rate: stamps 1 ms apart (sim time from 1 s, and ROS wall time),
    read as sim_node reads them; before: 27 % refused as "too close"."""
    c = landed(vehicle, rate=1000.0)
    stamps = [ros_stamp(base_ns + k * 1_000_000) for k in range(1000)]
    assert poses(c, stamps, steps=1) == 1000
    assert c.counters.deck_stamp == 0 and c.counters.total_rejected() == 0
    # and a pair 2 us apart is still too close
    assert "too close" in deck_pose(c, ros_stamp(base_ns + 999_002_000))[0]


@pytest.mark.parametrize("sec", [1, 1_766_000_000])
def test_deck_pose_stamps_are_compared_in_exact_integer_nanoseconds(vehicle, sec):
    """sim_node hands SimCore the header's integer nanoseconds: at a wall-clock stamp (sec
    = 1_766_000_000, where float seconds resolve 0.24 us) poses exactly 1 ms apart are all
    accepted, and one 999_999 ns after the last is refused as too close (before: the stamps
    went over in float seconds with a 1 us tolerance, and 999_999 ns was taken)."""
    c = landed(vehicle, rate=1000.0)
    base_ns = sec * NS
    stamps = [ros_stamp(base_ns + k * deck.DECK_MIN_INTERVAL_NS) for k in range(200)]
    assert poses(c, stamps, steps=1) == 200
    assert c.counters.total_rejected() == 0
    last = base_ns + 199 * deck.DECK_MIN_INTERVAL_NS
    probs = deck_pose(c, ros_stamp(last + deck.DECK_MIN_INTERVAL_NS - 1))
    assert probs and "too close" in probs[0] and "+0.999999 ms" in probs[0], probs
    assert c.counters.deck_stamp == 1 and c.counters.total_rejected() == 1
    # and the next pose exactly 1 ms after the last accepted one is taken
    assert deck_pose(c, ros_stamp(last + deck.DECK_MIN_INTERVAL_NS)) == []


# -- (c) lockstep at real_time_factor 1 does not catch up an idle wait -------------------------
class FakeClock:
    def __init__(self, t=1000.0):
        self.t = t

    def __call__(self):
        return self.t

    def sleep(self, dt):
        self.t += dt


def test_lockstep_after_an_idle_pause_runs_no_faster_than_the_factor(vehicle):
    """sim_node's lockstep loop (nodes.sim_node: a period is integrated once its answers are
    held and Pacer.time_left is <= 0) on a fake wall clock, with SimCore's lockstep gate: the
    participant answers at once, except for a 20 s pause in commands; after it the next 10 s
    of wall time run at most 10 s (+ one period) of sim time (the finding: 28.4 s)."""
    c = SimCore(
        vehicle, initial=InitialCondition(mode="deck"), command_timeout=0, lockstep=True,
        lockstep_steps=4,
    )
    clk = FakeClock()
    pacer = Pacer(1.0, c.t, clock=clk, sleep=clk.sleep)
    period = c.lockstep_steps * c.dt
    u = c.u_trim

    def run_until(wall_end, answering=True):
        while clk.t < wall_end:
            if answering and not c.gate.ready():
                assert c.set_controls(list(c._index), u, stamp=c.t) == []
            left = pacer.time_left(c.t, period) if c.gate.ready() else 0.0
            if c.gate.ready() and left <= 0.0:
                assert c.step_lockstep() == c.lockstep_steps
            else:
                clk.sleep(max(left, 1e-3))  # (the node sleeps until due or woken by an input)

    run_until(clk.t + 5.0)
    assert c.t == pytest.approx(5.0, abs=2 * period)
    run_until(clk.t + 20.0, answering=False)  # no commands: the gate waits, sim time holds
    t_pause = c.t
    run_until(clk.t + 10.0)
    ran = c.t - t_pause
    assert ran <= 10.0 + period + 1e-9, ran
    assert ran >= 10.0 - 2 * period, ran  # (and it does run at the factor)


# -- (d) every documented rate_hz starts, with both packaged vehicles ---------------------------
@pytest.fixture(scope="module", params=["vehicle.yaml", "vehicle_measured.yaml"])
def packaged(request):
    return Vehicle(prm.load(_config(request.param)))


def _config(name):
    import os

    return os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "config", name)


@pytest.mark.parametrize("which", ["lo", "hi"])
def test_every_documented_rate_starts_a_deck_start_at_rest(packaged, which):
    """The documented rate_hz range (sim_parameters, docs/ros.md) starts a deck start that
    rests, and one pushed into its gear (0.1 m/s down, 0.2 rad/s of roll) settles back: the
    contact is integrated stably at every documented rate (before: rate_hz 10 refused)."""
    rate = getattr(PARAMETERS["rate_hz"], which)
    c = landed(packaged, rate=rate)
    z0 = c.X[0, POS][2]
    c.step(int(round(1.0 * rate)))  # 1 s on the deck, idle rotors: at rest
    assert float(np.linalg.norm(c.X[0, VEL])) < 1e-6 and abs(c.X[0, POS][2] - z0) < 1e-6
    c.X[0, STATE.I.velocity_w] += 0.1  # down into the gear
    c.X[0, RATES.start] += 0.2  # roll rate p
    c.step(int(round(3.0 * rate)))
    assert not c.diverged, c.diverged_reason
    v = float(np.linalg.norm(c.X[0, VEL]))
    w = float(np.linalg.norm(c.X[0, RATES]))
    assert v < 1e-3 and w < 1e-3, (rate, c.substeps, v, w)  # (10 Hz in one RK4 step: 0.16 m/s)
    assert abs(c.X[0, POS][2] - z0) < 2e-3, (rate, c.X[0, POS][2] - z0)
    assert math.isfinite(c.slip_velocity) and c.slip_velocity < 0.05
