"""The same scenario, seed and parameters give the same messages, quiet or beside CPU hogs:
the main job and the deck landing over ROS (real processes in lockstep), compared in full --
every recorded message of every topic byte for byte with its stamp, the landing history line
for line and the report.  /diagnostics alone is about the machine (the real-time factor
measured, how long a participant was waited for) and is left out of the comparison."""

import contextlib
import json
import subprocess
import sys

import pytest

from rosutil import cli_cmd, domain_id, run

pytest.importorskip("rclpy")
pytestmark = [pytest.mark.ros, pytest.mark.serial]  # CPU hogs: the machine loaded on purpose

MACHINE_TOPICS = {"/diagnostics"}  # what the machine's load may change: not the flight


@contextlib.contextmanager
def cpu_hogs(n):
    """``n`` processes spinning a core each (``python -c "while 1: pass"``), ended by PID."""
    hogs = [subprocess.Popen([sys.executable, "-c", "while 1: pass"]) for _ in range(n)]
    try:
        yield
    finally:
        for h in hogs:
            h.kill()
            h.wait()


def bag_messages(bag):
    """[(topic, type, stamp ns, message bytes)] of a bag in recorded order, read by rosbags
    (an independent reader), /diagnostics left out: each message deserialised and serialised
    again by rosbags, so the bytes are its values alone (the CDR alignment padding a writer
    leaves is whatever was in its buffer: the same Range differed there, only there)."""
    from rosbags.highlevel import AnyReader

    out = []
    with AnyReader([bag]) as rd:
        for c, t, raw in rd.messages():
            m = rd.deserialize(raw, c.msgtype)
            if c.topic not in MACHINE_TOPICS:
                data = bytes(rd.typestore.serialize_cdr(m, c.msgtype))
                out.append((c.topic, c.msgtype, t, data))
    return out


def _twice(tmp_path, args, salt, timeout):
    """The command line run quiet, then beside three CPU hogs: [(CompletedProcess, dir)]."""
    runs = []
    for name, hogs in (("quiet", 0), ("loaded", 3)):
        d = tmp_path / name
        d.mkdir()
        with cpu_hogs(hogs):
            r = run(cli_cmd(*args(d)), domain_id(salt), timeout)
        runs.append((r, d))
    return runs


def _same_bags(a, b):
    """The same messages, topic by topic in order, stamp by stamp: between topics the order
    of one stamp's messages is that of their arrival (sim_node records the inputs of
    different participants, controls from the autopilot and wind from ship_node, as they
    come)."""
    ma, mb = (sorted(bag_messages(x), key=lambda m: (m[2], m[0])) for x in (a, b))
    assert len(ma) == len(mb), (len(ma), len(mb))
    for x, y in zip(ma, mb):
        assert x == y, (x[:3], y[:3])
    return ma


def test_the_deck_landing_is_the_same_quiet_and_beside_cpu_hogs(tmp_path):
    """Before the lockstep protocol ship_node's wind followed /clock and the latest odom and
    the autopilot paired odom with whatever deck_relative had arrived: the sink rate of the
    same seed spread 0.50-0.54 m/s over runs, and a loaded run failed."""

    def args(d):
        return [
            "ros", "--scenario", "deck-landing", "--sea-state", "4", "--wind-over-deck", "15,30",
            "--real-time-factor", "0", "--duration", "3", "--out", str(d / "out"),
            "--record-bag", str(d / "bag"),
        ]

    (ra, a), (rb, b) = _twice(tmp_path, args, 731, 600)
    for r in (ra, rb):
        assert r.returncode == 1, r.stdout[-3000:] + r.stderr[-3000:]  # no touchdown in 3 s
    ha = (a / "out" / "landing_ros.csv").read_bytes()
    assert ha == (b / "out" / "landing_ros.csv").read_bytes()
    assert ha.count(b"\n") > 290  # 3 s at 100 Hz, from the first state
    rep = json.loads((a / "out" / "landing_report.json").read_text())
    assert rep == json.loads((b / "out" / "landing_report.json").read_text())
    msgs = _same_bags(a / "bag", b / "bag")
    topics = {m[0] for m in msgs}
    assert {"/odom", "/imu", "/deck_relative", "/wind/applied", "/clock"} <= topics, topics


def test_the_main_job_is_the_same_quiet_and_beside_cpu_hogs(tmp_path):
    """Before, at real time a CPU-starved autopilot sent its commands late and the simulation
    did not wait: beside three hogs the vehicle was lost in the transition to forward
    flight (pitch +70 deg at 11.2 s, inverted on the ground at 17 s)."""

    def args(d):
        return ["ros", "--duration", "4", "--real-time-factor", "0", "--record-bag",
                str(d / "bag")]

    (ra, a), (rb, b) = _twice(tmp_path, args, 732, 400)
    for r in (ra, rb):
        assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
        assert "lockstep" in r.stdout
    msgs = _same_bags(a / "bag", b / "bag")
    odom = [m for m in msgs if m[0] == "/odom"]
    assert len(odom) == 401  # 4 s at 100 Hz from t = 0 to end_time, each state once
