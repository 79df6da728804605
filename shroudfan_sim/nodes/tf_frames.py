"""TF of the nodes (tf2_msgs/TFMessage on /tf and /tf_static, tf2_ros's QoS).

sim_node: /tf odom -> base_link at the odom rate, stamped as odom (the same pose); /tf_static
base_link -> each enabled sensor's frame at its mount (config/sensors.yaml):

  imu_link    the IMU, at the c.g. (the IMU model has no lever arm), axes of base_link
  range_link  the laser altimeter at range.mount, its x axis along the beam (base_link -z:
              the sensor_msgs/Range convention of a ranger measuring along its frame's x)
  gps_link    the GNSS antenna, at the c.g. (the fix model has no lever arm)

and the sensor messages carry these frame ids (deck_relative: the deck frame).  ship_node:
/tf odom -> ship (its ship/odom pose) and odom -> deck (its deck_pose), stamped as those.

Frames under a namespace: ``frame_prefix`` (sim_node; default ``auto``: the node's namespace
without the leading slash and with a trailing one, "uav1/" under /uav1, "" at the root) is put
before base_frame and the sensor frames, never before odom_frame: odom is the one world
frame in which deck_pose, the wind and the ship are given, so two vehicles and a ship make
one tree (odom -> uav1/base_link, odom -> uav2/base_link, odom -> ship, odom -> deck).
"""

from __future__ import annotations

import math

import numpy as np

from ..model import frames
from .wire import record_message

SENSOR_FRAMES = {"imu": "imu_link", "range": "range_link", "fix": "gps_link"}
DECK_FRAME = "deck"
# base_link -> range_link: +90 deg about base_link's y (left) takes x forward to -z (down)
_BEAM_DOWN_XYZW = (0.0, math.sin(math.pi / 4), 0.0, math.cos(math.pi / 4))
_IDENTITY_XYZW = (0.0, 0.0, 0.0, 1.0)


def resolve_prefix(value, namespace):
    """The frame prefix of a ``frame_prefix`` parameter value: "auto" -> from the namespace
    ("/uav1" -> "uav1/", "/" -> ""), anything else as it is."""
    if value != "auto":
        return value
    ns = namespace.strip("/")
    return f"{ns}/" if ns else ""


def sensor_frame_ids(prefix, suite):
    """{sensor: frame id} of the suite's enabled sensors (deck_relative: the deck frame)."""
    if suite is None:
        return {}
    out = {}
    for name in ("imu", "range", "fix", "deck_relative"):
        if suite[name].enabled:
            out[name] = DECK_FRAME if name == "deck_relative" else prefix + SENSOR_FRAMES[name]
    return out


def mounts(suite):
    """{sensor: (translation in base_link FLU, m; rotation base_link -> sensor frame, ROS
    quaternion order x, y, z, w)} of the suite's enabled sensors that have a frame."""
    out = {}
    if suite is None:
        return out
    for name in SENSOR_FRAMES:
        if not suite[name].enabled:
            continue
        if name == "range":
            t = frames.frd_to_flu(np.asarray(suite["range"].mount, dtype=float))
            out[name] = (tuple(float(v) for v in t), _BEAM_DOWN_XYZW)
        else:
            out[name] = ((0.0, 0.0, 0.0), _IDENTITY_XYZW)
    return out


def tf_qos():
    """tf2_ros's TransformBroadcaster QoS: reliable, volatile, depth 100."""
    import rclpy.qos as qos

    return qos.QoSProfile(
        depth=100,
        reliability=qos.ReliabilityPolicy.RELIABLE,
        durability=qos.DurabilityPolicy.VOLATILE,
    )


def tf_static_qos():
    """tf2_ros's StaticTransformBroadcaster QoS: reliable, transient local, depth 1."""
    import rclpy.qos as qos

    return qos.QoSProfile(
        depth=1,
        reliability=qos.ReliabilityPolicy.RELIABLE,
        durability=qos.DurabilityPolicy.TRANSIENT_LOCAL,
    )


def tf_publisher(node):
    """A /tf publisher (tf2_msgs/TFMessage, tf_qos)."""
    from tf2_msgs.msg import TFMessage

    return node.create_publisher(TFMessage, "/tf", tf_qos())


def prefixed(prefix, frame):
    """``frame`` with the prefix (kept as it is when it has it already: base_frame set to
    "uav1/base_link" under /uav1 stays so)."""
    return frame if frame.startswith(prefix) else prefix + frame


def transform(sec, nsec, parent, child, t, q_xyzw):
    """geometry_msgs/TransformStamped parent -> child (translation t, rotation x, y, z, w)."""
    from geometry_msgs.msg import TransformStamped

    m = TransformStamped()
    m.header.stamp.sec, m.header.stamp.nanosec = int(sec), int(nsec)
    m.header.frame_id, m.child_frame_id = parent, child
    tr, r = m.transform.translation, m.transform.rotation
    tr.x, tr.y, tr.z = (float(v) for v in t)
    r.x, r.y, r.z, r.w = (float(v) for v in q_xyzw)
    return m


def from_poses(header, children):
    """A TFMessage of header.frame_id -> each (child frame, geometry_msgs/Pose), stamped as
    ``header`` (ship_node: its ship/odom and deck_pose)."""
    from tf2_msgs.msg import TFMessage

    out = TFMessage()
    s = header.stamp
    for child, pose in children:
        p, o = pose.position, pose.orientation
        out.transforms.append(
            transform(s.sec, s.nanosec, header.frame_id, child, (p.x, p.y, p.z),
                      (o.x, o.y, o.z, o.w))
        )
    return out


class VehicleTf:
    """sim_node's TF: /tf_static of the sensor mounts at once, ``publish`` odom -> base_link;
    both into ``recorder`` too (io.recorder.BagRecorder of record_bag; None: no bag)."""

    def __init__(
        self, node, odom_frame, base_frame, sensor_frames, suite, sec=0, nsec=0, recorder=None
    ):
        from tf2_msgs.msg import TFMessage

        self.TFMessage = TFMessage
        self.pub = tf_publisher(node)
        self.pub_static = node.create_publisher(TFMessage, "/tf_static", tf_static_qos())
        self.odom_frame, self.base_frame = odom_frame, base_frame
        self._msg = transform(0, 0, odom_frame, base_frame, (0, 0, 0), _IDENTITY_XYZW)
        static = TFMessage()
        for name, (t, q) in mounts(suite).items():
            static.transforms.append(transform(sec, nsec, base_frame, sensor_frames[name], t, q))
        self.static = static
        if static.transforms:
            self.pub_static.publish(static)
            if recorder is not None:
                record_message(recorder, "/tf_static", static, sec * 1_000_000_000 + nsec)

    def publish(self, sec, nsec, y, matched, recorder=None):
        """odom -> base_link of the odom vector ``y`` (position ENU, quaternion x, y, z, w)
        stamped (sec, nsec), when /tf has subscribers (``matched``: {publisher: has them})
        and into ``recorder`` (None: none)."""
        live = matched.get(self.pub, True)
        if not (live or recorder is not None):
            return
        m = self._msg
        m.header.stamp.sec, m.header.stamp.nanosec = sec, nsec
        tr, r = m.transform.translation, m.transform.rotation
        tr.x, tr.y, tr.z = y[0], y[1], y[2]
        r.x, r.y, r.z, r.w = y[3], y[4], y[5], y[6]
        msg = self.TFMessage(transforms=[m])
        if live:
            self.pub.publish(msg)
        if recorder is not None:
            record_message(recorder, "/tf", msg, sec * 1_000_000_000 + nsec)
