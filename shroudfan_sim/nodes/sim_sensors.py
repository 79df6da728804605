"""sim_node's sensor topics: the sensor suite of the sensors.* parameters (world.sensors),
one publisher and one reused message per enabled sensor, and the measurements SimCore
delivers converted to REP 103 (through model.frames) and published, each with its own
sample-time stamp."""

from __future__ import annotations

import numpy as np

from ..model import frames
from .common import seconds_to_stamp
from .sim_parameters import SENSOR_TOPICS
from .wire import record_message


def range_variance(r):
    """sensor_msgs/Range.variance (m^2) of the range model (world.sensors.RangeSensor): the
    white noise's and the turn-on bias's variances (the bias is unknown to a user: an error of
    the run) when noisy, and the resolution's quantisation, res^2 / 12, always."""
    noisy = r.sigma**2 + r.b0**2 if r.noisy else 0.0
    return float(noisy + r.resolution**2 / 12.0)


class SensorTopics:
    """The publishers of a suite's enabled sensors ({} for None), their messages filled once
    (covariances, frames, limits); ``publish`` sets each measurement's stamp and values.
    ``frame_ids``: {sensor: its header.frame_id} (tf_frames.sensor_frame_ids: imu_link,
    range_link, gps_link, deck)."""

    def __init__(self, node, suite, frame_ids, qos):
        from geometry_msgs.msg import PoseStamped
        from sensor_msgs.msg import Imu, NavSatFix, Range

        self.pub, self.msg, self.latency = {}, {}, {}
        if suite is None:
            return
        kinds = {"imu": Imu, "range": Range, "fix": NavSatFix, "deck_relative": PoseStamped}
        for name in SENSOR_TOPICS:
            if suite[name].enabled:
                self.pub[name] = node.create_publisher(kinds[name], name, qos)
                m = kinds[name]()
                m.header.frame_id = frame_ids[name]
                self.msg[name] = m
        self.latency = {name: float(suite[name].latency) for name in self.pub}
        self._fill_constants(suite)

    def _fill_constants(self, suite):
        from sensor_msgs.msg import NavSatFix, NavSatStatus, Range

        m = self.msg.get("imu")
        if m is not None:
            imu = suite["imu"]
            m.orientation.w = 1.0
            m.orientation_covariance[0] = -1.0  # no orientation (sensor_msgs/Imu)
            for cov, sd in (
                (m.angular_velocity_covariance, imu.gyro_sigma if imu.noisy else 0.0),
                (m.linear_acceleration_covariance, imu.accel_sigma if imu.noisy else 0.0),
            ):
                cov[0] = cov[4] = cov[8] = sd * sd
        m = self.msg.get("range")
        if m is not None:
            r = suite["range"]
            m.radiation_type = Range.INFRARED
            m.field_of_view = r.field_of_view
            m.min_range, m.max_range = r.range_min, r.range_max
            m.variance = range_variance(r)
        m = self.msg.get("fix")
        if m is not None:
            m.status.status = NavSatStatus.STATUS_FIX
            m.status.service = NavSatStatus.SERVICE_GPS | NavSatStatus.SERVICE_GLONASS
            m.position_covariance_type = NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN

    def fill(self, name, meas):
        """The reused message of a sensor with this measurement (model axes -> REP 103), or
        None when it is not finite (deck_relative without a deck)."""
        m = self.msg[name]
        m.header.stamp.sec, m.header.stamp.nanosec = seconds_to_stamp(meas[0])
        if name == "imu":
            f, w = frames.frd_to_flu(meas[1][0]), frames.frd_to_flu(meas[2][0])
            a = m.linear_acceleration
            a.x, a.y, a.z = float(f[0]), float(f[1]), float(f[2])
            a = m.angular_velocity
            a.x, a.y, a.z = float(w[0]), float(w[1]), float(w[2])
        elif name == "range":
            m.range = float(meas[1][0])
        elif name == "fix":
            m.latitude, m.longitude, m.altitude = (float(v[0]) for v in meas[1:4])
            var = meas[4][0]
            cov = m.position_covariance
            cov[0], cov[4], cov[8] = float(var[0]), float(var[1]), float(var[2])
        else:  # the pose relative to the deck, both frames FRD -> FLU (REP 103)
            p, qd = meas[1][0], meas[2][0]
            if not (np.all(np.isfinite(p)) and np.all(np.isfinite(qd))):
                return None
            p, qd = frames.frd_to_flu(p), frames.quat_frd_to_flu(qd)
            pos, o = m.pose.position, m.pose.orientation
            pos.x, pos.y, pos.z = float(p[0]), float(p[1]), float(p[2])
            o.w, o.x, o.y, o.z = float(qd[0]), float(qd[1]), float(qd[2]), float(qd[3])
        return m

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
                    record_message(recorder, topics[name], m, t_ns)
