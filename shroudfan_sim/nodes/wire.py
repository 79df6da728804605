"""sim_node's periodic messages as prebuilt CDR byte strings.

Odometry, WrenchStamped, JointState (rotor_inflow), Clock and the sensor messages (Imu,
Range, NavSatFix, PoseStamped) have a layout fixed at start
(frame ids and field names do not change), so each one is serialised once into a template
and only its stamp and its float64 fields are packed in place for each publication
(``struct.pack_into``); the bytes go to ``Publisher.publish`` (rclpy publishes bytes as a
serialised message) and, unchanged, into a recorded bag.  This is several times cheaper than
filling message objects for rclpy to convert and serialise, and it gives the bag exactly the
bytes on the wire: ``rclpy.serialization.serialize_message`` of a JointState with empty
velocity/effort sequences returns 8 stray bytes after the message (its buffer is sized by an
estimate that aligns the empty float64 sequences), which rosbags refuses to decode.

Encoding: XCDR1 little endian (encapsulation 00 01 00 00), alignment counted from the byte
after the encapsulation header, as rmw_fastrtps and rosbags do.
"""

from __future__ import annotations

import struct

_ENCAPSULATION = b"\x00\x01\x00\x00"


def message_type(msg):
    """The rosbag2 type name of a message object ('nav_msgs/msg/Odometry')."""
    mod = type(msg).__module__.split(".")[0]  # e.g. nav_msgs
    return f"{mod}/msg/{type(msg).__name__}"


def record_message(recorder, topic, msg, stamp_ns):
    """Write a message object into a bag (io.recorder.BagRecorder), serialised by rclpy: fine
    for types without trailing empty float64 sequences (the periodic messages go in as the
    prebuilt bytes of this module)."""
    from rclpy.serialization import serialize_message

    recorder.write_raw(topic, message_type(msg), serialize_message(msg), stamp_ns)


class _Cdr:
    def __init__(self):
        self.b = bytearray()

    @property
    def offset(self):  # absolute offset in the serialised message
        return 4 + len(self.b)

    def align(self, n):
        while len(self.b) % n:
            self.b.append(0)

    def u32(self, v):
        self.align(4)
        self.b += struct.pack("<I", v)

    def i32(self, v):
        self.align(4)
        self.b += struct.pack("<i", v)

    def string(self, s):
        data = s.encode("utf-8") + b"\x00"
        self.u32(len(data))
        self.b += data

    def doubles(self, n):
        """n zero float64s; returns their absolute offset."""
        self.align(8)
        off = self.offset
        self.b += bytes(8 * n)
        return off

    def header(self, frame_id):
        self.i32(0)  # stamp.sec (absolute offset 4)
        self.u32(0)  # stamp.nanosec (8)
        self.string(frame_id)

    def bytes(self):
        return bytearray(_ENCAPSULATION) + self.b


_STAMP = struct.Struct("<iI")  # at absolute offset 4 of every message with a header


class _Packed:
    """A template and the offsets of its float64 blocks."""

    def __init__(self, cdr, blocks):
        self.buf = cdr.bytes()
        self.blocks = [(off, struct.Struct(f"<{n}d")) for off, n in blocks]

    def pack(self, sec, nanosec, *values):
        """The serialised message with this stamp and these float64 blocks (in order)."""
        buf = self.buf
        _STAMP.pack_into(buf, 4, sec, nanosec)
        for (off, st), vals in zip(self.blocks, values):
            st.pack_into(buf, off, *vals)
        return bytes(buf)


def odometry(frame_id, child_frame_id, variance=0.0):
    """nav_msgs/Odometry:
    pack(sec, nsec, (px, py, pz, qx, qy, qz, qw), (vx, vy, vz, wx, wy, wz)); both
    covariances the constant diagonal ``variance`` (row-major 6x6)."""
    c = _Cdr()
    c.header(frame_id)
    c.string(child_frame_id)
    pose = c.doubles(7)  # position, orientation (x, y, z, w)
    pose_cov = c.doubles(36)
    twist = c.doubles(6)  # linear, angular
    twist_cov = c.doubles(36)
    packed = _Packed(c, [(pose, 7), (twist, 6)])
    for off in (pose_cov, twist_cov):
        for i in range(6):
            struct.pack_into("<d", packed.buf, off + 8 * 7 * i, float(variance))
    return packed


def wrench_stamped(frame_id):
    """geometry_msgs/WrenchStamped: pack(sec, nsec, (fx, fy, fz, mx, my, mz))."""
    c = _Cdr()
    c.header(frame_id)
    w = c.doubles(6)
    return _Packed(c, [(w, 6)])


def joint_state(frame_id, names):
    """sensor_msgs/JointState with these names, position[] packed, velocity/effort empty:
    pack(sec, nsec, positions)."""
    c = _Cdr()
    c.header(frame_id)
    c.u32(len(names))
    for n in names:
        c.string(n)
    c.u32(len(names))
    pos = c.doubles(len(names)) if names else c.offset
    c.u32(0)  # velocity[]
    c.u32(0)  # effort[]
    return _Packed(c, [(pos, len(names))])


def clock():
    """rosgraph_msgs/Clock: pack(sec, nsec)."""
    c = _Cdr()
    c.i32(0)
    c.u32(0)
    return _Packed(c, [])


# --- the sensor topics (nodes.sim_sensors) ------------------------------------------------
def _field(c, fmt, value=0):
    """A scalar field of ``fmt`` (struct code) at its alignment; returns its offset."""
    st = struct.Struct("<" + fmt)
    c.align(st.size)
    off = c.offset
    c.b += st.pack(value)
    return off


def _template(c, blocks):
    """The serialised message of ``c`` with its per-sample ``blocks`` [(offset, fmt)]."""
    t = _Packed(c, [])
    t.blocks = [(off, struct.Struct("<" + fmt)) for off, fmt in blocks]
    return t


def _put(t, off, fmt, *values):
    struct.pack_into("<" + fmt, t.buf, off, *values)


def imu_message(frame_id, gyro_variance, accel_variance):
    """sensor_msgs/Imu: no orientation (orientation w = 1, orientation_covariance[0] = -1),
    diagonal rate and acceleration covariances; pack(sec, nsec, rates (3), accel (3)) FLU."""
    c = _Cdr()
    c.header(frame_id)
    orientation, orientation_cov = c.doubles(4), c.doubles(9)
    rates, rates_cov = c.doubles(3), c.doubles(9)
    accel, accel_cov = c.doubles(3), c.doubles(9)
    t = _template(c, [(rates, "3d"), (accel, "3d")])
    _put(t, orientation + 24, "d", 1.0)  # (x, y, z, w)
    _put(t, orientation_cov, "d", -1.0)
    for off, var in ((rates_cov, gyro_variance), (accel_cov, accel_variance)):
        for i in (0, 4, 8):
            _put(t, off + 8 * i, "d", var)
    return t


def range_message(frame_id, radiation_type, field_of_view, range_min, range_max, variance):
    """sensor_msgs/Range (float32 fields): pack(sec, nsec, (range,))."""
    c = _Cdr()
    c.header(frame_id)
    _field(c, "B", radiation_type)
    for v in (field_of_view, range_min, range_max):
        _field(c, "f", v)
    r = _field(c, "f")
    _field(c, "f", variance)
    return _template(c, [(r, "f")])


def nav_sat_fix(frame_id, status, service, covariance_type):
    """sensor_msgs/NavSatFix: pack(sec, nsec, (lat, lon, alt), (var_e, 0, 0, 0, var_n, 0, 0,
    0, var_u)) with the status and covariance type given."""
    c = _Cdr()
    c.header(frame_id)
    _field(c, "b", status)
    _field(c, "H", service)
    position, cov = c.doubles(3), c.doubles(9)
    _field(c, "B", covariance_type)
    return _template(c, [(position, "3d"), (cov, "9d")])


def pose_stamped(frame_id):
    """geometry_msgs/PoseStamped: pack(sec, nsec, (x, y, z, qx, qy, qz, qw))."""
    c = _Cdr()
    c.header(frame_id)
    return _template(c, [(c.doubles(7), "7d")])
