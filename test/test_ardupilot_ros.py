"""ardupilot_node: the ArduPilot bridge as a ROS participant.  The real arducopter-heli
(../shared/ardupilot or $SHROUDFAN_ARDUPILOT_SITL) flies a short hop over MAVLink (arm, take
off to 2 m, LAND) against the node, which records sim_node's topics of the flight
into a bag; the bag is read back with rosbags: odom in sim time follows the hop, the
wrench, rotor_inflow, /clock, /tf, /tf_static, imu and range are there."""

import os
import signal
import time

import numpy as np
import pytest

from rosutil import domain_id, start_node, stop
from shroudfan_sim.ardupilot.flight import INTERLOCK_ON, Mission
from shroudfan_sim.ardupilot.parm import default_parm_path
from shroudfan_sim.ardupilot.sitl import ENV_BINARY, Sitl, sitl_binary


def _instance():
    worker = os.environ.get("PYTEST_XDIST_WORKER", "gw0")
    return 80 + int("".join(c for c in worker if c.isdigit()) or 0)


def _read_bag(path):
    from pathlib import Path

    from rosbags.highlevel import AnyReader

    got = {}
    with AnyReader([Path(path)]) as r:
        for c, _, raw in r.messages():
            got.setdefault(c.topic, []).append(r.deserialize(raw, c.msgtype))
    return got


@pytest.mark.slow
# serial: this driver is outside the lockstep (the bridge runs in ardupilot_node's process,
# not beside the driver as in flight.Session): its MAVLink commands come in wall time while
# ArduPilot flies at a speedup, so beside the parallel suite the hop could miss its commands
@pytest.mark.serial
def test_ardupilot_flight_is_recorded_from_the_topics(tmp_path):
    binary = sitl_binary()
    if not os.access(binary, os.X_OK):
        pytest.skip(f"no ArduPilot SITL binary at {binary} (set {ENV_BINARY})")
    inst = _instance()
    bag = tmp_path / "hop"
    node = start_node("ardupilot_node", domain_id(810),
                      [("instance", inst), ("record_bag", str(bag))])
    sitl = Sitl(default_parm_path(), instance=inst, speedup=50.0)
    ms = None
    try:
        sitl.start()
        ms = Mission(sitl.mavlink_port).connect()
        mav = ms.mavutil.mavlink
        ms.m.mav.request_data_stream_send(ms.m.target_system, ms.m.target_component,
                                          mav.MAV_DATA_STREAM_ALL, 10, 1)
        ms.arm(120.0)
        ms.rc8 = INTERLOCK_ON
        pos = lambda: ms.m.messages.get("GLOBAL_POSITION_INT")  # noqa: E731
        asked = [0.0]

        def up():  # take-off asked again each second until the rotors are run up
            alt = pos().relative_alt / 1000.0 if pos() is not None else 0.0
            if alt < 0.3 and time.monotonic() - asked[0] > 1.0:
                ms.takeoff(2.0)
                asked[0] = time.monotonic()
            return alt > 1.8

        ms.wait(up, 120.0, "2 m")
        ms.mode("LAND")
        ms.wait(lambda: not ms.armed(), 120.0, "the landing")
    finally:
        if ms is not None:
            ms.close()
        sitl.stop()
        if node.poll() is None:
            node.send_signal(signal.SIGINT)  # the bag is closed on the way out
            try:
                node.wait(30)
            except Exception:  # noqa: BLE001 - then it is killed below
                pass
        text = stop(node)
    assert node.returncode == 0, text
    got = _read_bag(bag)
    for topic in ("/odom", "/wrench", "/rotor_inflow", "/clock", "/tf", "/tf_static", "/imu",
                  "/range"):
        assert got.get(topic), (topic, sorted(got), text[-2000:])
    odom = got["/odom"]
    t = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in odom])
    z = np.array([m.pose.pose.position.z for m in odom])  # ENU up (REP 103)
    assert np.all(np.diff(t) > 0) and t[-1] > 40.0, t[-3:]
    assert z.max() - z[0] > 1.5 and abs(z[-1] - z[0]) < 0.05, (z[0], z.max(), z[-1])
    assert len(got["/imu"]) > 0.9 * len(odom) * 4  # every frame's sample (200 Hz vs 50 Hz)
