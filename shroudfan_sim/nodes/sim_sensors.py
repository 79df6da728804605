"""sim_node's sensor topics: the sensor suite of the sensors.* parameters (world.sensors),
one publisher and one prebuilt serialised message per enabled sensor (wire.py's CDR
templates: the constants -- frame, covariances, limits -- written once, the stamp and the
measured values packed in place per sample, several times cheaper than filling a message
object for rclpy to convert and serialise; the bag gets the same bytes), and the
measurements SimCore delivers converted to REP 103 (model axes FRD/NED to FLU: y and z
negated, as model.frames.frd_to_flu and quat_frd_to_flu) and published, each with its own
sample-time stamp."""

from __future__ import annotations

import math

from .common import seconds_to_stamp
from .sim_parameters import SENSOR_TOPICS
from .wire import imu_message, nav_sat_fix, pose_stamped, range_message

TYPES = {
    "imu": "sensor_msgs/msg/Imu",
    "range": "sensor_msgs/msg/Range",
    "fix": "sensor_msgs/msg/NavSatFix",
    "deck_relative": "geometry_msgs/msg/PoseStamped",
}


def range_variance(r):
    """sensor_msgs/Range.variance (m^2) of the range model (world.sensors.RangeSensor): the
    white noise's and the turn-on bias's variances (the bias is unknown to a user: an error of
    the run) when noisy, and the resolution's quantisation, res^2 / 12, always."""
    noisy = r.sigma**2 + r.b0**2 if r.noisy else 0.0
    return float(noisy + r.resolution**2 / 12.0)


class SensorTopics:
    """The publishers of a suite's enabled sensors ({} for None), their serialised messages
    built once (covariances, frames, limits); ``publish`` packs each measurement's stamp and
    values.  ``frame_ids``: {sensor: its header.frame_id} (tf_frames.sensor_frame_ids:
    imu_link, range_link, gps_link, deck)."""

    def __init__(self, node, suite, frame_ids, qos):
        from geometry_msgs.msg import PoseStamped
        from sensor_msgs.msg import Imu, NavSatFix, Range

        self.pub, self.wire, self.latency = {}, {}, {}
        if suite is None:
            return
        kinds = {"imu": Imu, "range": Range, "fix": NavSatFix, "deck_relative": PoseStamped}
        for name in SENSOR_TOPICS:
            if suite[name].enabled:
                self.pub[name] = node.create_publisher(kinds[name], name, qos)
                self.wire[name] = self._template(name, suite[name], frame_ids[name])
        self.latency = {name: float(suite[name].latency) for name in self.pub}

    @staticmethod
    def _template(name, sensor, frame_id):
        from sensor_msgs.msg import NavSatFix, NavSatStatus, Range

        if name == "imu":
            g, a = (sd * sd if sensor.noisy else 0.0 for sd in (sensor.gyro_sigma,
                                                                 sensor.accel_sigma))
            return imu_message(frame_id, g, a)
        if name == "range":
            return range_message(frame_id, Range.INFRARED, sensor.field_of_view,
                                  sensor.range_min, sensor.range_max, range_variance(sensor))
        if name == "fix":
            return nav_sat_fix(
                frame_id, NavSatStatus.STATUS_FIX,
                NavSatStatus.SERVICE_GPS | NavSatStatus.SERVICE_GLONASS,
                NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN,
            )
        return pose_stamped(frame_id)

    def fill(self, name, meas):
        """The serialised message of a sensor with this measurement (model axes -> REP 103),
        or None when it is not finite (deck_relative without a deck)."""
        sec, nsec = seconds_to_stamp(meas[0])
        t = self.wire[name]
        if name == "imu":
            f, w = meas[1][0].tolist(), meas[2][0].tolist()
            return t.pack(sec, nsec, (w[0], -w[1], -w[2]), (f[0], -f[1], -f[2]))
        if name == "range":
            return t.pack(sec, nsec, (float(meas[1][0]),))
        if name == "fix":
            e, n, u = meas[4][0].tolist()
            llh = (float(meas[1][0]), float(meas[2][0]), float(meas[3][0]))
            return t.pack(sec, nsec, llh, (e, 0.0, 0.0, 0.0, n, 0.0, 0.0, 0.0, u))
        # the pose relative to the deck, both frames FRD -> FLU (REP 103)
        p, q = meas[1][0].tolist(), meas[2][0].tolist()
        if not all(math.isfinite(v) for v in p + q):
            return None
        return t.pack(sec, nsec, (p[0], -p[1], -p[2], q[1], -q[2], -q[3], q[0]))

    def publish(self, measurements, matched, recorder, topics, t_ns, at=None):
        """The measurements ({sensor: [measurement]}) to the subscribed topics (``matched``:
        {publisher: has subscribers}) and to the recorder (None: none), as ``topics`` name
        them, recorded at ``t_ns``; ``at(t)`` (nodes.outbox.Outbox.at) is told each
        sample's delivery time, its sample time plus the sensor's latency, before it goes."""
        for name, msgs in measurements.items():
            pub = self.pub[name]
            live = matched.get(pub, True)
            if not (live or recorder is not None):
                continue
            for meas in msgs:
                m = self.fill(name, meas)
                if m is None:
                    continue
                if live:
                    if at is not None:
                        at(float(meas[0]) + self.latency[name])
                    pub.publish(m)
                if recorder is not None:
                    recorder.write_raw(topics[name], TYPES[name], m, t_ns)
