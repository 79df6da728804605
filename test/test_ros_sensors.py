"""The sensor topics of sim_node: real processes, real
messages, each test on its own ROS domain.  imu at its rate with the specific force up in
FLU, range over the deck, fix about the configured origin, deck_relative against a deck_pose
publisher, each sensor off by its parameter, and the sensor topics in a recorded bag."""

import math
import signal

import numpy as np
import pytest

from rosutil import Listener, domain_id, node_and_listener, start_node, stamp, stop

pytest.importorskip("rclpy")
pytestmark = pytest.mark.ros

from geometry_msgs.msg import PoseStamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from sensor_msgs.msg import Imu, NavSatFix, Range  # noqa: E402

from shroudfan_sim.model import frames  # noqa: E402
from shroudfan_sim.world import sensors as sen  # noqa: E402
from shroudfan_sim.sim.simcore import deck_quaternion_enu  # noqa: E402

CFG = sen.load_config()
SENSORS = {"imu": Imu, "range": Range, "fix": NavSatFix, "deck_relative": PoseStamped}


def _yaw(o):
    return frames.euler_from_quat(o.w, o.x, o.y, o.z)[2]


def _at(odom, t):
    """The odom message nearest to sim time t."""
    return min(odom, key=lambda m: abs(stamp(m) - t))


@pytest.mark.serial  # wall-clock timing
def test_sensor_topics_at_their_rates_in_rep_103():
    spot, yaw = (1.0, 2.0, 0.0), math.radians(30.0)  # a deck pose: ENU, yawed 30 deg
    params = [
        ("real_time_factor", 2.0),
        ("command_timeout", 0.0),
        ("sensors.origin_latitude", 45),  # integer literals, as ros2 param / -p give them
        ("sensors.origin_longitude", 7),
        ("sensors.origin_altitude", 100),
    ]
    with node_and_listener("sim_node", domain_id(1310), params) as (proc, lis):
        for name, kind in SENSORS.items():
            lis.listen(kind, name, qos=200)
        lis.listen(Odometry, "odom", qos=200)
        deck = lis.publisher(PoseStamped, "deck_pose")
        assert lis.spin_until(lambda: len(lis.msgs["imu"]) > 0, 60), stop(proc)[-3000:]
        m = PoseStamped()
        m.header.frame_id = "odom"
        m.pose.position.x, m.pose.position.y, m.pose.position.z = spot
        q = deck_quaternion_enu(0.0, 0.0, yaw)
        o = m.pose.orientation
        o.w, o.x, o.y, o.z = (float(v) for v in q)
        for k in range(1, 25):  # 1.2 s of wall time (2.4 s of sim time)
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(k * 100_000_000, 1_000_000_000)
            deck.publish(m)
            lis.spin(0.05)
        assert proc.poll() is None
    got, odom = lis.msgs, lis.msgs["odom"]

    # imu: 200 Hz in sim time (two per 10 ms publish period, each with its own stamp); the
    # specific force is +g up in base_link (FLU) in the hover, the rates near zero
    imu = got["imu"]
    t = np.array([stamp(i) for i in imu])
    assert len(imu) > 300
    assert np.median(np.diff(t)) == pytest.approx(1.0 / CFG["imu.rate"], abs=1e-9)
    assert (len(t) - 1) / (t[-1] - t[0]) == pytest.approx(CFG["imu.rate"], rel=0.05)
    f = np.array(
        [[i.linear_acceleration.x, i.linear_acceleration.y, i.linear_acceleration.z] for i in imu]
    )
    assert f.mean(0) == pytest.approx([0.0, 0.0, 9.80665], abs=0.1)
    assert imu[-1].header.frame_id == "imu_link"  # base_link -> imu_link on /tf_static
    assert imu[-1].orientation_covariance[0] == -1.0  # no orientation
    sd = CFG["imu.accel_noise_density"] * math.sqrt(CFG["imu.rate"])
    assert imu[-1].linear_acceleration_covariance[8] == pytest.approx(sd * sd)

    # range: the height of the mount point over the flat deck (3 m hover, 0.1 m mount)
    rng = got["range"]
    assert len(rng) > 50 and rng[-1].radiation_type == Range.INFRARED
    assert (stamp(rng[-1]) - stamp(rng[0])) / (len(rng) - 1) == pytest.approx(
        1.0 / CFG["range.rate"], rel=1e-6
    )
    for r in rng[-10:]:
        z = _at(odom, stamp(r)).pose.pose.position.z
        assert r.range == pytest.approx(z - CFG["range.mount"][2], abs=0.1)
    assert rng[-1].max_range == pytest.approx(CFG["range.range_max"])
    # its variance the range model's: white noise, turn-on bias, resolution (it was 0)
    var = (
        CFG["range.noise"] ** 2
        + CFG["range.turn_on_bias"] ** 2
        + CFG["range.resolution"] ** 2 / 12
    )
    assert rng[-1].variance == pytest.approx(var, rel=1e-6)
    # odom, the true state: a diagonal floor of 1e-9 in both covariances (they were 0)
    for cov in (odom[-1].pose.covariance, odom[-1].twist.covariance):
        c = np.array(cov).reshape(6, 6)
        assert np.array_equal(c, np.eye(6) * 1e-9), c

    # fix: about the configured origin, the vehicle 3 m above it
    fix = got["fix"]
    assert len(fix) >= 5
    last = fix[-1]
    assert last.status.status == 0 and last.position_covariance_type == 2
    enu = sen.geodetic_to_enu(last.latitude, last.longitude, last.altitude, (45.0, 7.0, 100.0))
    assert abs(enu[0]) < 10.0 and abs(enu[1]) < 10.0 and abs(enu[2] - 3.0) < 15.0
    h2 = CFG["fix.horizontal_error"] ** 2 + CFG["fix.horizontal_noise"] ** 2
    assert last.position_covariance[0] == pytest.approx(h2) and last.header.frame_id == "gps_link"

    # deck_relative: in the deck frame (x along the deck's 30 deg yaw, y to port, z up)
    dr = [d for d in got["deck_relative"] if stamp(d) > stamp(got["deck_relative"][-1]) - 0.5]
    assert len(dr) >= 8 and dr[-1].header.frame_id == "deck"
    c, s = math.cos(yaw), math.sin(yaw)
    for d in dr:
        p = _at(odom, stamp(d)).pose.pose
        e = np.array([p.position.x, p.position.y, p.position.z]) - spot
        expect = [c * e[0] + s * e[1], -s * e[0] + c * e[1], e[2]]
        got_p = d.pose.position
        assert [got_p.x, got_p.y, got_p.z] == pytest.approx(expect, abs=0.15)
        assert _yaw(d.pose.orientation) == pytest.approx(_yaw(p.orientation) - yaw, abs=0.05)
    assert expect[2] == pytest.approx(3.0, abs=0.2)  # above the deck: z up


def test_each_sensor_off_by_its_parameter_and_the_rest_in_the_bag(tmp_path):
    from rosbags.highlevel import AnyReader

    bag = tmp_path / "bag"
    dom_a, dom_b = domain_id(1320), domain_id(1321)
    rec = start_node(
        "sim_node",
        dom_a,
        [
            ("real_time_factor", 2.0),
            ("command_timeout", 0.0),
            ("sensors.imu", "false"),
            ("sensors.fix", "false"),
            ("sensors.noise", "false"),
            ("sensors.seed", 3),
            ("record_bag", str(bag)),
        ],
    )
    off = start_node("sim_node", dom_b, [("real_time_factor", 2.0), ("sensors.enabled", "false")])
    try:
        lis_a = Listener(dom_a, "listener_a")
        lis_b = Listener(dom_b, "listener_b")
        try:
            for lis in (lis_a, lis_b):
                for name, kind in SENSORS.items():
                    lis.listen(kind, name)
                lis.listen(Odometry, "odom")
            assert lis_a.spin_until(lambda: len(lis_a.msgs["range"]) > 40, 60)
            assert lis_b.spin_until(lambda: len(lis_b.msgs["odom"]) > 100, 60)
            lis_a.spin(0.5)
            lis_b.spin(0.5)
            assert lis_a.msgs["imu"] == [] and lis_a.msgs["fix"] == []
            assert len(lis_a.msgs["deck_relative"]) > 10
            # no noise: the range is exactly the mount point's height, in whole centimetres
            r = lis_a.msgs["range"][-1]
            z = _at(lis_a.msgs["odom"], stamp(r)).pose.pose.position.z
            assert r.range == pytest.approx(round(z - CFG["range.mount"][2], 2), abs=0.006)
            assert all(lis_b.msgs[n] == [] for n in SENSORS)
            assert all(lis_b.node.count_publishers(n) == 0 for n in SENSORS)
            assert lis_a.node.count_publishers("imu") == 0
        finally:
            lis_a.close()
            lis_b.close()
    finally:
        stop(off)
        rec.send_signal(signal.SIGINT)
        out = rec.communicate(timeout=30)[0]
    assert rec.returncode == 0 and "Traceback" not in out, out
    counts = {}
    with AnyReader([bag]) as rd:
        for c, _, raw in rd.messages():
            counts[c.topic] = counts.get(c.topic, 0) + 1
            if c.topic == "/deck_relative":
                last = rd.deserialize(raw, c.msgtype)
    assert counts.get("/range", 0) > 40 and counts.get("/deck_relative", 0) > 10
    assert "/imu" not in counts and "/fix" not in counts
    assert last.header.frame_id == "deck" and last.pose.position.z == pytest.approx(3.0, abs=0.2)


@pytest.mark.serial  # wall-clock timing
def test_imu_samples_arrive_at_their_own_times_not_in_pairs():
    """At real time each message goes when the wall clock reaches its time (nodes/outbox.py):
    the state of t at t, an IMU sample at its sample time plus its 2.5 ms latency.  Before,
    a publish period's messages all went at its start: 36 % of the 200 Hz IMU's arrivals
    came under 1 ms after the previous one (pairs at the 100 Hz tick), and an IMU sample
    arrived 7.9 ms after the odom of its stamp instead of 2.5 ms."""
    import time

    params = [("command_timeout", 0.0), ("initial.h_over_r", 4.0)]
    with node_and_listener("sim_node", domain_id(1330), params) as (proc, lis):
        got = {"imu": [], "odom": []}
        for name, kind in (("imu", Imu), ("odom", Odometry)):
            lis.node.create_subscription(
                kind,
                name,
                lambda m, n=name: got[n].append((time.monotonic(), stamp(m))),
                200,
            )
        assert lis.spin_until(lambda: len(got["imu"]) > 50, 60), stop(proc)
        for v in got.values():
            v.clear()
        lis.spin(4.0)
    imu, odom = np.array(got["imu"]), np.array(got["odom"])
    assert len(imu) > 600, len(imu)
    pairs = np.mean(np.diff(imu[:, 0]) < 0.001)
    lag = np.median(imu[:, 0] - imu[:, 1]) - np.median(odom[:, 0] - odom[:, 1])
    assert pairs < 0.15, pairs
    assert lag == pytest.approx(CFG["imu.latency"], abs=0.002), lag
