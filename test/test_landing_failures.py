"""The landing report names what happened (issue 22, item 5): a capsize (inverted, or tilted
beyond the vehicle's static rollover angle while on the deck), a rim strike, a ditching and
an early contact are each a named failure whenever they happen, touchdown or not, in the
one report both the model-only and the ROS landing use (TouchdownMonitor.report)."""

import math

import numpy as np
import pytest

from shroudfan_sim.control.deck_autopilot import Phase
from shroudfan_sim.model.vehicle import Vehicle, make_state
from shroudfan_sim.scenarios import landing
from shroudfan_sim.scenarios.landing_report import TouchdownMonitor, rollover_angle

# the case that turns over in the approach (model-only and over ROS alike): sea state 5,
# 30 m/s over the bow; in the hangar's wake the vehicle rolls past 90 deg at 6.7 s, rights
# itself 2 m above the deck and slams onto it at 7.5 s (rim strike, 12 W)
FLIP = landing.LandingCase(sea_state=5, wod_speed=30.0, wod_direction=0.0, seed=0)


def _deck_monitor():
    v = Vehicle()
    return v, TouchdownMonitor(v, 1, landing.load_config())


def _feed(mon, t, x, phase, contact=0.0):
    """One sample of a flat deck at rest through the origin (NED: normal down)."""
    z3 = np.zeros((1, 3))
    mon.update(
        t, x[None], z3, z3, z3, np.eye(3)[None], np.array([contact]), np.ones(1, dtype=bool),
        np.array([int(phase)]), np.ones(1, dtype=bool),
    )


def _lowest(mon, x):
    z3 = np.zeros((1, 3))
    _, _, _, gear_h, rim_h = mon.relative(x[None], z3, z3, z3, np.eye(3)[None])
    return float(gear_h[0]), float(rim_h[0])


def test_the_rollover_angle_is_the_gear_geometry():
    """The stated capsize limit: the tilt at which the c.g. is over the edge of the feet's
    polygon (contact.gear_points: feet at +-0.46 m, 0.22 m below the c.g.: 64.4 deg)."""
    v = Vehicle()
    assert math.degrees(rollover_angle(v.params.values)) == pytest.approx(
        math.degrees(math.atan2(0.46, 0.22)), abs=1e-9
    )


def test_an_inverted_vehicle_on_the_deck_capsized_without_touchdown():
    """What the ROS landing of issue 22 reported as only 'no touchdown': the vehicle comes
    down inverted on its hull rim in the approach; its feet never touch."""
    v, mon = _deck_monitor()
    t = 0.0
    for h in np.arange(2.0, -0.5, -0.01):
        x = make_state(position_ned=(0.0, 0.0, -h), euler=(math.pi, 0.0, 0.0))
        gear_h, rim_h = _lowest(mon, x)
        _feed(mon, t, x, Phase.approach, contact=500.0 if rim_h <= 0 else 0.0)
        t += 0.01
        if rim_h < -0.01:
            break
    assert gear_h > 0.2  # the feet up in the air
    rep = mon.report(0)
    assert not rep["passed"]
    assert {"capsized", "rim_strike", "early_contact"} <= set(rep["failed"]), rep["failures"]
    assert len(rep["failed"]) == len(rep["failures"])
    assert rep["figures"]["capsized"] and rep["figures"]["rim_strike"]
    text = landing.report_text({**rep, "inputs": FLIP.inputs()})
    assert "capsized" in text and "rim" in text
    assert mon.done[0]  # the landing is over: judged at once


@pytest.mark.parametrize("roll_deg, capsized", [(60.0, False), (70.0, True)])
def test_a_vehicle_tipped_on_the_deck_capsizes_beyond_the_rollover_angle(roll_deg, capsized):
    """A level touchdown in the touchdown phase, then rolled about a foot on the deck: 60 deg
    is a tip beyond limits.tip (20 deg) but not a capsize, 70 deg is beyond the 64.4 deg
    rollover angle."""
    v, mon = _deck_monitor()
    feet = 0.22
    t = 0.0
    for h in np.arange(feet + 0.3, feet - 0.01, -0.005):
        _feed(mon, t, make_state(position_ned=(0.0, 0.0, -h)), Phase.touchdown, 800.0)
        t += 0.01
    phi = math.radians(roll_deg)
    # rolled (right side down) about the right feet's line (body y = +0.46, z = 0.22 m),
    # which rests on the deck
    y0, z0 = 0.46, 0.22
    east = -(y0 * math.cos(phi) - z0 * math.sin(phi))
    down = -(y0 * math.sin(phi) + z0 * math.cos(phi))
    x = make_state(position_ned=(0.0, east, down + 0.001), euler=(phi, 0.0, 0.0))
    assert min(_lowest(mon, x)) <= 0.0
    _feed(mon, t, x, Phase.on_deck, 400.0)
    rep = mon.report(0)
    assert ("capsized" in rep["failed"]) == capsized, rep["failures"]
    assert "tip" in rep["failed"]
    assert not rep["passed"]


def test_a_ditching_is_named():
    v, mon = _deck_monitor()
    z3 = np.zeros((1, 3))
    x = make_state(position_ned=(-30.0, 0.0, -0.3))
    mon.update(
        1.0, x[None], z3, z3, z3, np.eye(3)[None], np.zeros(1), np.ones(1, dtype=bool),
        np.array([int(Phase.approach)]), np.zeros(1, dtype=bool),
    )
    rep = mon.report(0)
    assert rep["failed"] == ["ditched"], rep["failures"]


def test_the_model_only_flip_case_is_named_and_fails():
    r = landing.fly(FLIP)
    rep = r.report
    assert {"inverted", "rim_strike", "early_contact"} <= set(rep["failed"]), rep["failures"]
    assert "capsized" not in rep["failed"]  # it came down on its feet
    assert rep["figures"]["inverted"] and rep["figures"]["max_tilt_deg"] > 120.0


# the spread of the two paths' sampling: the ROS referee judges sim_node's odom at 100 Hz,
# the model-only monitor every 400 Hz step near the deck, so an event (first contact, the
# turn past 90 deg) is seen up to one odom period (10 ms) apart; the motion itself is the
# same model (the histories within 0.1 m before the slam)
EVENT_SPREAD = 0.011  # s


# issue 22's case: sea state 5, 25 m/s over the bow; over ROS it flipped onto the deck at
# 7 s there (an earlier tree); on this one neither path turns over (the approach dips to
# 1.95 m over the deck at 5.9 s)
ISSUE = landing.LandingCase(sea_state=5, wod_speed=25.0, wod_direction=0.0, seed=0)
UPTO = 8.0  # s of sim time flown on both paths: the approach, and FLIP's slam on the deck


@pytest.mark.ros
# (ISSUE, where neither path turns over, is flown by bench/bench_landing_paths.py's default
# cases, 5:25:0 among them: a second ROS landing here took 27 s of the suite's time)
@pytest.mark.parametrize("case", [FLIP], ids=["30 m/s flip"])
def test_the_ros_and_model_only_landings_agree(case, tmp_path):
    """`shroudfan-sim ros --scenario deck-landing` against landing.fly, both for UPTO s: the
    launcher exits 1 (FLIP fails, ISSUE has no touchdown yet) and the referee names the same
    failures as the model-only landing, both turned over or neither (before: the ROS report
    of FLIP had no early contact, its referee judging each state with the phase that had
    already seen its contact), the touchdown and the turn-over at the same times within
    EVENT_SPREAD, the histories within 0.1 m on one time base (the model-only history was
    labelled one control step early: the state of t + 10 ms at t)."""
    import csv
    import json

    from rosutil import cli_cmd, domain_id, run

    out = tmp_path / "ros"
    cmd = cli_cmd("ros", "--scenario", "deck-landing", "--sea-state", case.sea_state)
    cmd += ["--wind-over-deck", f"{case.wod_speed:g},{case.wod_direction:g}"]
    cmd += ["--real-time-factor", "0", "--duration", str(UPTO), "--out", str(out)]
    r = run(cmd, domain_id(731 + (case is ISSUE)), 300)
    assert r.returncode == 1, r.stdout + r.stderr
    ros = json.loads((out / "landing_report.json").read_text())
    cfg = {**landing.load_config(), "scenario.duration": UPTO}
    flown = landing.fly(case, config=cfg, record=True)
    model = flown.report
    assert ros["failed"] == model["failed"], (ros["failures"], model["failures"])
    fr, fm = ros["figures"], model["figures"]
    assert fr["inverted"] == fm["inverted"] == (case is FLIP)
    assert not fr["capsized"] and not fm["capsized"]
    if case is FLIP:
        assert {"inverted", "rim_strike", "early_contact"} <= set(ros["failed"])
        assert "the vehicle turned over in flight" in r.stdout
        for key in ("touchdown_time_s", "inverted_time_s"):
            assert fr[key] == pytest.approx(fm[key], abs=EVENT_SPREAD), key
        assert fr["position_error_m"] == pytest.approx(fm["position_error_m"], abs=0.1)
        assert fr["tilt_deg"] == pytest.approx(fm["tilt_deg"], abs=2.0)
    else:
        assert ros["failed"] == ["no_touchdown"]
    with open(out / "landing_ros.csv", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(x["t"]) for x in rows])
    h = np.array([float(x["height_m"]) for x in rows])
    hm = flown.history
    before = t < min(fm["touchdown_time_s"] if fm["touchdown"] else UPTO, hm["t"][-1]) - 0.05
    assert np.count_nonzero(before) > 500
    np.testing.assert_allclose(h[before], np.interp(t[before], hm["t"], hm["height_m"]), atol=0.1)


def test_a_failed_landing_makes_ros2_launch_exit_non_zero():
    """deck_landing.launch.py's handler of the referee's exit: launch 3.4 (jazzy) returns
    non-zero from LaunchService.run only for an exception raised while it runs, so a
    failed landing (the referee's exit code 1) raises; a passed one (0) shuts the launch
    down.  (Needs the launch and launch_ros packages; the whole `ros2 launch` was run
    with the jazzy sources: exit code 1 after the referee's FAIL.)"""
    import importlib.util
    import os

    pytest.importorskip("launch.actions")
    pytest.importorskip("launch_ros.actions")
    from launch.actions import EmitEvent
    from launch.events.process import ProcessExited

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    spec = importlib.util.spec_from_file_location(
        "deck_landing_launch", os.path.join(root, "launch", "deck_landing.launch.py")
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)

    def exited(code):
        return ProcessExited(
            action=None, name="landing_referee", cmd=["landing_referee"], cwd=None, env=None,
            pid=1, returncode=code,
        )

    with pytest.raises(RuntimeError, match="exited with code 1: the landing failed"):
        mod._judged(exited(1), None)
    (shutdown,) = mod._judged(exited(0), None)
    assert isinstance(shutdown, EmitEvent)
