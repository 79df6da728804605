"""TF over real subscriptions (no tf2_ros: /tf and /tf_static decoded and composed here).

sim_node: /tf_static base_link -> imu_link, range_link, gps_link at the mounts of
config/sensors.yaml, heard by a subscriber that joins late (transient local, as tf2_ros's
static broadcaster); /tf odom -> base_link equal to odom, stamp for stamp; odom -> range_link
composed from the two predicts the range the altimeter measures; the sensor messages name
their frames.  Two namespaced vehicles in one graph: distinct prefixed frames, one tree.
ship_node: odom -> ship and odom -> deck equal to ship/odom and deck_pose."""

import numpy as np
import pytest

from rosutil import Listener, domain_id, start_node, stop

pytest.importorskip("rclpy")
pytestmark = pytest.mark.ros

from geometry_msgs.msg import PoseStamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from sensor_msgs.msg import Imu, NavSatFix, Range  # noqa: E402
from tf2_msgs.msg import TFMessage  # noqa: E402

from shroudfan_sim.nodes.tf_frames import tf_qos, tf_static_qos  # noqa: E402
from shroudfan_sim.world import sensors as sen  # noqa: E402

MOUNT_FRD = np.asarray(sen.load_config()["range.mount"], dtype=float)
SIM = [("sensors.noise", False), ("command_timeout", 0.0), ("real_time_factor", 1.0)]


def rot(q):
    """Rotation matrix of a quaternion message (x, y, z, w): child axes in the parent."""
    x, y, z, w = q.x, q.y, q.z, q.w
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def vec(v):
    return np.array([v.x, v.y, v.z])


def key(header):
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def transforms(msgs):
    """{(parent, child): [TransformStamped, ...]} of TFMessages."""
    out = {}
    for m in msgs:
        for t in m.transforms:
            out.setdefault((t.header.frame_id, t.child_frame_id), []).append(t)
    return out


def _listen_tf(lis):
    lis.msgs["/tf"] = []
    lis.node.create_subscription(TFMessage, "/tf", lis.msgs["/tf"].append, tf_qos())


def _listen_static(lis):
    """/tf_static as tf2_ros's TransformListener hears it (StaticListenerQoS: transient local,
    depth 100): a depth of 1, the broadcaster's, keeps one of two vehicles' latched messages
    when both arrive before the listener takes the first (seen beside CPU hogs)."""
    lis.msgs["/tf_static"] = []
    listener_qos = tf_static_qos()
    listener_qos.depth = 100
    lis.node.create_subscription(
        TFMessage, "/tf_static", lis.msgs["/tf_static"].append, listener_qos
    )


def test_sim_node_tf_composes_to_the_range_geometry():
    dom = domain_id(621)
    proc = start_node("sim_node", dom, SIM)
    lis = Listener(dom)
    try:
        lis.listen(Odometry, "odom", qos=500)
        for name, kind in (("imu", Imu), ("range", Range), ("fix", NavSatFix)):
            lis.listen(kind, name, qos=500)
        _listen_tf(lis)
        assert lis.spin_until(lambda: len(lis.msgs["odom"]) > 5, 90), stop(proc)[-3000:]
        _listen_static(lis)  # late: the static frames were published at the start
        lis.spin_until(lambda: len(lis.msgs["range"]) > 40 and lis.msgs["/tf_static"], 30)
    finally:
        lis.close()
        out = stop(proc)
    assert "Traceback" not in out, out
    static = transforms(lis.msgs["/tf_static"])
    assert set(static) == {("base_link", f) for f in ("imu_link", "range_link", "gps_link")}
    mount = static[("base_link", "range_link")][-1].transform
    assert vec(mount.translation) == pytest.approx(MOUNT_FRD * [1, -1, -1])  # FRD -> FLU
    # range_link's x axis is the beam: base_link -z
    assert rot(mount.rotation)[:, 0] == pytest.approx([0.0, 0.0, -1.0], abs=1e-12)
    for name in ("imu_link", "gps_link"):  # the IMU and GNSS models sit at the c.g.
        t = static[("base_link", name)][-1].transform
        assert vec(t.translation) == pytest.approx([0, 0, 0]) and t.rotation.w == 1.0
    assert lis.msgs["imu"][-1].header.frame_id == "imu_link"
    assert lis.msgs["range"][-1].header.frame_id == "range_link"
    assert lis.msgs["fix"][-1].header.frame_id == "gps_link"

    dyn = transforms(lis.msgs["/tf"])
    assert set(dyn) == {("odom", "base_link")}
    tf_at = {key(t.header): t.transform for t in dyn[("odom", "base_link")]}
    odom_at = {key(m.header): m.pose.pose for m in lis.msgs["odom"]}
    common = sorted(set(tf_at) & set(odom_at))
    assert len(common) > 5
    for k in common:  # /tf is odom's pose, stamp for stamp
        t, p = tf_at[k], odom_at[k]
        assert vec(t.translation) == pytest.approx(vec(p.position), abs=1e-12)
        assert rot(t.rotation) == pytest.approx(rot(p.orientation), abs=1e-12)
    # odom -> range_link = (odom -> base_link) o (base_link -> range_link): the beam from its
    # origin along its x axis meets the ground (z = 0) at the measured range
    checked = 0
    for r in lis.msgs["range"]:
        t = tf_at.get(key(r.header))
        if t is None or not np.isfinite(r.range):
            continue
        R = rot(t.rotation)
        origin = vec(t.translation) + R @ vec(mount.translation)
        beam = R @ rot(mount.rotation)[:, 0]
        expected = -origin[2] / beam[2]
        assert r.range == pytest.approx(expected, abs=0.006)  # 1 cm resolution
        # the mount counts: the c.g.'s height is 0.1 m off
        assert abs(r.range - (-t.translation.z / beam[2])) > 0.08
        checked += 1
    assert checked > 20


def test_two_namespaced_vehicles_have_their_own_frames():
    dom = domain_id(622)
    procs = [
        start_node("sim_node", dom, SIM, ros_args=["-r", "__ns:=/uav1"]),
        start_node(
            "sim_node", dom, [*SIM, ("publish_clock", False), ("initial.x", 5.0)],
            ros_args=["-r", "__ns:=/uav2"],
        ),
    ]
    lis = Listener(dom)
    try:
        for ns in ("uav1", "uav2"):
            lis.listen(Odometry, f"/{ns}/odom", qos=200)
            lis.listen(Range, f"/{ns}/range", qos=200)
        _listen_tf(lis)
        _listen_static(lis)
        ok = lis.spin_until(
            lambda: all(len(lis.msgs[f"/{n}/odom"]) > 5 for n in ("uav1", "uav2"))
            and len(lis.msgs["/tf_static"]) >= 2,
            120,
        )
        lis.spin(1.0)
    finally:
        lis.close()
        outs = [stop(p) for p in procs]
    heard = {k: len(lis.msgs[k]) for k in ("/uav1/odom", "/uav2/odom", "/tf_static")}
    assert ok, (heard, [text[-1500:] for text in outs])
    static = transforms(lis.msgs["/tf_static"])
    for ns in ("uav1", "uav2"):
        for f in ("imu_link", "range_link", "gps_link"):
            assert (f"{ns}/base_link", f"{ns}/{f}") in static, sorted(static)
        assert lis.msgs[f"/{ns}/odom"][-1].child_frame_id == f"{ns}/base_link"
        assert lis.msgs[f"/{ns}/odom"][-1].header.frame_id == "odom"  # the shared world
        assert lis.msgs[f"/{ns}/range"][-1].header.frame_id == f"{ns}/range_link"
    dyn = transforms(lis.msgs["/tf"])
    assert {("odom", "uav1/base_link"), ("odom", "uav2/base_link")} <= set(dyn)
    # each /tf is its own vehicle's odom (uav2 started 5 m further east)
    x1 = dyn[("odom", "uav1/base_link")][-1].transform.translation.x
    x2 = dyn[("odom", "uav2/base_link")][-1].transform.translation.x
    assert x2 - x1 == pytest.approx(5.0, abs=0.5)


def test_ship_node_tf_is_its_ship_odom_and_deck_pose():
    dom = domain_id(623)
    params = [("lockstep", False), ("use_sim_time", False), ("sea_state", 4), ("speed", 5.0)]
    proc = start_node("ship_node", dom, params)
    lis = Listener(dom)
    try:
        lis.listen(PoseStamped, "deck_pose", qos=200)
        lis.listen(Odometry, "ship/odom", qos=200)
        _listen_tf(lis)
        ok = lis.spin_until(lambda: len(lis.msgs["deck_pose"]) > 20 and lis.msgs["/tf"], 60)
    finally:
        lis.close()
        text = stop(proc)
    assert ok, text[-3000:]
    dyn = transforms(lis.msgs["/tf"])
    assert set(dyn) == {("odom", "ship"), ("odom", "deck")}
    for child, msgs, pose in (
        ("ship", lis.msgs["ship/odom"], lambda m: m.pose.pose),
        ("deck", lis.msgs["deck_pose"], lambda m: m.pose),
    ):
        tf_at = {key(t.header): t.transform for t in dyn[("odom", child)]}
        n = 0
        for m in msgs:
            t = tf_at.get(key(m.header))
            if t is None:
                continue
            p = pose(m)
            assert vec(t.translation) == pytest.approx(vec(p.position), abs=1e-12)
            assert rot(t.rotation) == pytest.approx(rot(p.orientation), abs=1e-12)
            n += 1
        assert n > 10, child


def test_frame_prefix_rules():
    from shroudfan_sim.nodes.tf_frames import prefixed, resolve_prefix

    assert resolve_prefix("auto", "/uav1") == "uav1/"
    assert resolve_prefix("auto", "/fleet/uav1") == "fleet/uav1/"
    assert resolve_prefix("auto", "/") == ""
    assert resolve_prefix("", "/uav1") == ""  # plain names under a namespace
    assert resolve_prefix("red/", "/") == "red/"
    assert prefixed("uav1/", "base_link") == "uav1/base_link"
    assert prefixed("uav1/", "uav1/base_link") == "uav1/base_link"  # given in full: kept
