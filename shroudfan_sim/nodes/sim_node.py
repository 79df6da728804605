"""sim_node: the virtual aircraft as a ROS 2 node (thin adapter over simcore.SimCore).

Topics (relative names, so a namespace or remapping applies):
  sub controls      sensor_msgs/JointState  lateral_cyclic, longitudinal_cyclic, collective,
                                            differential_collective (rad; a subset is fine)
  sub deck_pose     geometry_msgs/PoseStamped  the deck plane in odom (ENU); z axis = normal
  sub wind          geometry_msgs/TwistStamped  linear = a wind (m/s, odom ENU) that replaces
                                            the wind model at the vehicle for 1 s of sim time
  pub wind/applied  geometry_msgs/TwistStamped  the wind applied at the vehicle (m/s, odom ENU)
  pub odom          nav_msgs/Odometry       pose in odom (ENU), twist in base_link (FLU)
  pub wrench, wrench/hull, wrench/rotors, wrench/contact  geometry_msgs/WrenchStamped (base_link)
  pub rotor_inflow  sensor_msgs/JointState  name[] = quantity names, position[] = values (SI):
                    w_i, lambda_i, w_D, k, tau, h_over_r, height, hdot, CT, CQ, thrust, torque,
                    power,
                    upper.CT, upper.thrust, upper.torque, upper.power, lower.CT, lower.thrust,
                    lower.torque, lower.power, image_strength, dynamic_dCT, flags
  pub imu           sensor_msgs/Imu         base_link (FLU): specific force (m/s^2, +9.81 up at
                                            rest) and body rates of the IMU model; no orientation
                                            (orientation_covariance[0] = -1)
  pub range         sensor_msgs/Range       base_link: the downward laser altimeter's slant range
                                            from its mount point along base_link -z (REP 117:
                                            +inf no return, -inf too close)
  pub fix           sensor_msgs/NavSatFix   base_link: WGS-84 position of the GNSS model about the
                                            sensors.origin_* of odom; covariance ENU, diagonal
  pub deck_relative geometry_msgs/PoseStamped  frame "deck" (the landing spot, x forward, y port,
                                            z up): the pose of base_link relative to the deck
  (each sensor at its own rate in sim time, stamped at its sample time and published its
   latency later: model/sensors.py, config/sensors.yaml)
  pub /clock        rosgraph_msgs/Clock     when publish_clock is true (the node owns sim time)
  pub /diagnostics  diagnostic_msgs/DiagnosticArray
Services: ~/reset (std_srvs/Trigger; keeps the pause state), ~/pause (std_srvs/SetBool).
Parameters: PARAMETERS below (defaults: config/sim.yaml); `live` ones apply at run time.
"""

from __future__ import annotations

import math
import sys
import threading
import time

import numpy as np

from ..model import dynamics as dyn
from ..model import frames
from ..scenarios.scenario import sim_defaults
from .parameters import Spec, declare, spec_problem
from .common import (
    load_vehicle,
    odom_matrix,
    seconds_to_stamp,
    spin_in_background,
    stamp_seconds,
    start_node,
)

# a controls message longer than this is refused before it is deserialised (four joints take
# about 150 bytes; this allows 64 long names with all three arrays)
MAX_CONTROLS_BYTES = 65536

# rotor_inflow field -> slot of the model's output row
ROTOR_INFLOW_SLOTS = (
    ("w_i", "rot_w_i"),
    ("lambda_i", "rot_lambda_i"),
    ("w_D", "w_D"),
    ("k", "k"),
    ("tau", "tau"),
    ("h_over_r", "h_over_r"),
    ("height", "height"),
    ("hdot", "hdot"),
    ("CT", "rot_CT"),
    ("CQ", "rot_CQ"),
    ("thrust", "rot_thrust"),
    ("torque", "rot_torque"),
    ("power", "rot_power"),
    ("upper.CT", "rot_upper_CT"),
    ("upper.thrust", "rot_upper_thrust"),
    ("upper.torque", "rot_upper_torque"),
    ("upper.power", "rot_upper_power"),
    ("lower.CT", "rot_lower_CT"),
    ("lower.thrust", "rot_lower_thrust"),
    ("lower.torque", "rot_lower_torque"),
    ("lower.power", "rot_lower_power"),
    ("image_strength", "rot_image_strength"),
    ("dynamic_dCT", "rot_dCT_dynamic"),
    ("flags", "flags"),
)
ROTOR_INFLOW_FIELDS = tuple(f for f, _ in ROTOR_INFLOW_SLOTS)
WRENCH_TOPICS = (
    ("total", "wrench", "total"),
    ("hull", "wrench/hull", "hull"),
    ("rotors", "wrench/rotors", "rot"),
    ("contact", "wrench/contact", "contact"),
)


def out_slot(name):
    return dyn.OUT.index[name]


def rotor_inflow_values(out):
    return [float(out[out_slot(s)]) for _, s in ROTOR_INFLOW_SLOTS]


# --- parameters -------------------------------------------------------------------------------
PARAMETERS = {
    "vehicle_config": Spec(str, "vehicle YAML file (empty: the packaged config/vehicle.yaml)"),
    "rate_hz": Spec(
        float,
        "fixed integration rate (RK4), Hz; a whole multiple of publish_rate_hz",
        10.0,
        4000.0,
    ),
    "publish_rate_hz": Spec(
        float,
        "rate of odom, wrench*, rotor_inflow and /clock in sim time, Hz; divides rate_hz",
        1.0,
        1000.0,
        live=True,
    ),
    "real_time_factor": Spec(
        float,
        "sim seconds per wall second (1: real time, 0: as fast as possible)",
        0.0,
        100.0,
        live=True,
    ),
    "lockstep": Spec(bool, "advance one publish period per accepted controls message", live=True),
    "publish_clock": Spec(bool, "publish /clock (the node owns sim time)"),
    "command_timeout": Spec(
        float, "s without a command before the failsafe (0: never)", 0.0, 1e6, live=True
    ),
    "failsafe": Spec(
        str,
        "on command timeout: hold_trim (the initial trim; open-loop unstable in hover) or "
        "hold_last",
        live=True,
        choices=("hold_trim", "hold_last"),
    ),
    "initial.mode": Spec(
        str,
        "start trimmed in the air at initial.h_over_r, or resting on the deck",
        choices=("air", "deck"),
    ),
    "initial.x": Spec(float, "initial position, m east (ENU)", -1e6, 1e6),
    "initial.y": Spec(float, "initial position, m north (ENU)", -1e6, 1e6),
    "initial.heading": Spec(
        float, "initial ENU yaw, rad (0: facing east, pi/2: north)", -2 * math.pi, 2 * math.pi
    ),
    "initial.speed": Spec(float, "initial airspeed along the heading, m/s (air mode)", 0.0, 60.0),
    "initial.h_over_r": Spec(
        float,
        "initial c.g. height over the deck / rotor radius (R = 0.55 m), air mode",
        0.1,
        1000.0,
    ),
    "initial.deck_height": Spec(float, "ENU z of the initially flat deck, m", -1e4, 1e4),
    "deck.aft_length": Spec(
        float,
        "m from the deck_pose point aft to the deck's edge (0: no edge, the plane on)",
        0.0,
        1e4,
    ),
    "deck.fore_length": Spec(
        float, "m from the deck_pose point forward to the deck's edge (0: no edge)", 0.0, 1e4
    ),
    "deck.half_width": Spec(
        float, "m from the deck_pose point to each side edge of the deck (0: no edges)", 0.0, 1e4
    ),
    "deck.beyond_height": Spec(
        float, "ENU z of the flat surface beyond the deck's edges (the sea), m", -1e4, 1e4
    ),
    "odom_frame": Spec(str, "frame id of odom's pose (ENU)"),
    "base_frame": Spec(str, "frame id of the body (FLU): odom's child frame, the wrenches"),
    "record_bag": Spec(
        str,
        "directory of a rosbag2 to record every published topic into (must not exist; "
        "empty: no recording)",
    ),
    "record_storage": Spec(str, "storage of record_bag", choices=("sqlite3", "mcap")),
    "warn_throttle_s": Spec(
        float, "s between repeated warnings of one kind", 0.0, 3600.0, live=True
    ),
    "wind.speed": Spec(
        float, "mean wind speed at 10 m above the sea (log profile below), m/s; 0: calm", 0.0, 60.0
    ),
    "wind.direction_from": Spec(
        float,
        "direction the wind blows from, rad, ENU yaw (0: from the east, pi/2: from the north)",
        -2.0 * math.pi,
        2.0 * math.pi,
    ),
    "wind.turbulence": Spec(
        str,
        "turbulence of MIL-F-8785C at the vehicle's height",
        choices=("none", "dryden", "von_karman"),
    ),
    "wind.seed": Spec(float, "seed of the turbulence (a whole number)", 0.0, 1e9),
    "sensors.enabled": Spec(bool, "the sensor topics imu, range, fix, deck_relative (all off)"),
    "sensors.imu": Spec(bool, "publish imu (sensor_msgs/Imu, base_link FLU)"),
    "sensors.range": Spec(bool, "publish range (sensor_msgs/Range, the downward laser)"),
    "sensors.fix": Spec(bool, "publish fix (sensor_msgs/NavSatFix, WGS-84)"),
    "sensors.deck_relative": Spec(bool, "publish deck_relative (PoseStamped in the deck frame)"),
    "sensors.noise": Spec(bool, "sensor noise and biases (false: perfect sensors)"),
    "sensors.seed": Spec(int, "seed of the sensor noise", 0, 2**31 - 1),
    "sensors.config": Spec(str, "sensors YAML file (empty: the packaged config/sensors.yaml)"),
    "sensors.origin_latitude": Spec(float, "WGS-84 latitude of the odom origin, deg", -90.0, 90.0),
    "sensors.origin_longitude": Spec(
        float, "WGS-84 longitude of the odom origin, deg", -180.0, 180.0
    ),
    "sensors.origin_altitude": Spec(float, "ellipsoidal height of the odom origin, m", -1e4, 1e5),
}
SENSOR_TOPICS = ("imu", "range", "fix", "deck_relative")  # = model.sensors.SENSOR_NAMES


def check_value(name, value, cfg):
    """A reason why ``value`` is not acceptable for ``name`` (cfg: the other values), or None."""
    reason = spec_problem(name, PARAMETERS[name], value)
    if reason:
        return reason
    if name in ("odom_frame", "base_frame") and not value:
        return f"{name} must not be empty"
    if name in ("rate_hz", "publish_rate_hz"):
        rate = float(value if name == "rate_hz" else cfg["rate_hz"])
        pub = float(value if name == "publish_rate_hz" else cfg["publish_rate_hz"])
        if pub > rate:
            return f"publish_rate_hz ({pub:g}) must not exceed rate_hz ({rate:g})"
        if abs(rate / pub - round(rate / pub)) > 1e-9:
            return f"rate_hz ({rate:g}) must be a whole multiple of publish_rate_hz ({pub:g})"
    return None


class SimNode:
    """Holds the rclpy node; construction raises ValueError with a message naming a bad
    parameter, vehicle key or file."""

    def __init__(self, node):
        import rclpy.qos as qos
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PoseStamped, WrenchStamped
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        from std_srvs.srv import SetBool, Trigger

        from . import wire

        self.node = node
        g = declare(node, PARAMETERS, sim_defaults(), check_value)
        self.cfg = g
        for k in (
            "rate_hz",
            "publish_rate_hz",
            "real_time_factor",
            "command_timeout",
            "warn_throttle_s",
        ):
            g[k] = float(g[k])
        self.recorder = None
        if g["record_bag"]:
            from ..io.recorder import BagRecorder

            self.recorder = BagRecorder(
                g["record_bag"], storage=g["record_storage"]
            )  # ValueError naming it
        try:
            self._make_core(g)
        except BaseException:
            self.close()
            raise
        self.sub_steps = int(round(g["rate_hz"] / g["publish_rate_hz"]))
        self.lock = threading.Lock()
        self._last_warn = {}

        q = qos.QoSProfile(depth=10)
        self.pub_odom = node.create_publisher(Odometry, "odom", q)
        self.pub_wrench = {
            k: node.create_publisher(WrenchStamped, t, q) for k, t, _ in WRENCH_TOPICS
        }
        self.pub_inflow = node.create_publisher(JointState, "rotor_inflow", q)
        self.pub_diag = node.create_publisher(DiagnosticArray, "/diagnostics", q)
        self.pub_clock = node.create_publisher(Clock, "/clock", q) if g["publish_clock"] else None
        # taken serialised: a message is measured before rclpy builds Python lists from it,
        # so a huge one costs nothing (see _on_controls_raw)
        node.create_subscription(JointState, "controls", self._on_controls_raw, q, raw=True)
        self._JointState = JointState
        node.create_subscription(PoseStamped, "deck_pose", self._on_deck, q)
        # wind: an external override at the vehicle (TwistStamped, linear = m/s in odom, ENU),
        # and the wind applied, published at the publish rate
        from geometry_msgs.msg import TwistStamped

        node.create_subscription(TwistStamped, "wind", self._on_wind, q)
        self.pub_wind = node.create_publisher(TwistStamped, "wind/applied", q)
        self._wind_msg = TwistStamped()
        self._wind_msg.header.frame_id = g["odom_frame"]
        self._make_sensor_publishers(g, q)
        node.create_service(Trigger, "~/reset", self._on_reset)
        node.create_service(SetBool, "~/pause", self._on_pause)
        node.add_on_set_parameters_callback(self._on_set_parameters)
        node.add_post_set_parameters_callback(self._after_set_parameters)

        # the periodic messages, serialised once and packed in place (see wire.py)
        self.wire_odom = wire.odometry(g["odom_frame"], g["base_frame"])
        self.wire_wrench = {k: wire.wrench_stamped(g["base_frame"]) for k, _, _ in WRENCH_TOPICS}
        self.wire_inflow = wire.joint_state(g["base_frame"], ROTOR_INFLOW_FIELDS)
        self.wire_clock = wire.clock()
        self.topic = {
            "odom": self._qualified("odom"),
            "rotor_inflow": self._qualified("rotor_inflow"),
            "wind/applied": self._qualified("wind/applied"),
        }
        for k in self.pub_sensor:
            self.topic[k] = self._qualified(k)
        for k, t, _ in WRENCH_TOPICS:
            self.topic[k] = self._qualified(t)
        self.types = {
            "odom": "nav_msgs/msg/Odometry",
            "rotor_inflow": "sensor_msgs/msg/JointState",
            "clock": "rosgraph_msgs/msg/Clock",
            "wrench": "geometry_msgs/msg/WrenchStamped",
        }
        self._A = odom_matrix()
        o = dyn.OUT
        n = len(WRENCH_TOPICS)
        self._wrench_idx = np.array(
            [
                np.r_[np.arange(*o.spans[s + "_force"]), np.arange(*o.spans[s + "_moment"])]
                for _, _, s in WRENCH_TOPICS
            ]
        ).ravel()
        self._wrench_sign = np.tile(
            np.r_[np.diag(frames.FRD_TO_FLU), np.diag(frames.FRD_TO_FLU)], n
        )
        self._inflow_idx = np.array([out_slot(s) for _, s in ROTOR_INFLOW_SLOTS])
        self.wall_start = time.perf_counter()
        self.sim_start = 0.0
        self.rtf_measured = 0.0
        self._last_diag_wall = 0.0
        self._overruns_seen = 0
        self._last_idle_pub = 0.0
        self._matched, self._matched_at = {}, -1e9
        self.clock_offset = (
            0.0  # sim time that /clock runs ahead of the frozen state after a divergence
        )
        self._diverged_wall = None

    def _make_core(self, g):
        from ..sim.simcore import InitialCondition, SimCore

        vehicle = load_vehicle(g["vehicle_config"])
        ic = InitialCondition(
            mode=g["initial.mode"],
            x=g["initial.x"],
            y=g["initial.y"],
            heading=g["initial.heading"],
            speed=g["initial.speed"],
            h_over_r=g["initial.h_over_r"],
            deck_height=g["initial.deck_height"],
        )
        # lockstep credit lives in SimCore (earned by accepted commands, capped at one period);
        # it is only spent while the lockstep parameter is true
        wind = None
        if g["wind.speed"] > 0.0 or g["wind.turbulence"] != "none":
            from ..model.frames import ned_heading_from_enu_yaw
            from ..world.wind import Wind

            wind = Wind(
                speed=float(g["wind.speed"]),
                direction_from=ned_heading_from_enu_yaw(float(g["wind.direction_from"]))
                % (2.0 * math.pi),
                turbulence=None if g["wind.turbulence"] == "none" else g["wind.turbulence"],
                seed=int(g["wind.seed"]),
            )
        self.core = SimCore(
            vehicle,
            rate=float(g["rate_hz"]),
            initial=ic,
            command_timeout=float(g["command_timeout"]),
            failsafe=g["failsafe"],
            odom_frame=g["odom_frame"],
            lockstep=True,
            deck_extent=(g["deck.aft_length"], g["deck.fore_length"], g["deck.half_width"]),
            beyond_height=float(g["deck.beyond_height"]),
            wind=wind,
            sensors=self._make_sensors(g),
        )

    @staticmethod
    def _make_sensors(g):
        """The sensor suite of the sensors.* parameters (None when every sensor is off)."""
        from ..model import params as prm
        from ..world import sensors as sen

        on = {k: bool(g["sensors.enabled"] and g[f"sensors.{k}"]) for k in SENSOR_TOPICS}
        if not any(on.values()):
            return None
        path = g["sensors.config"] or None
        try:
            values = sen.load_config(path)
        except prm.ParameterError as exc:
            raise ValueError(f"sensors configuration: {exc}") from None
        origin = tuple(
            float(g[f"sensors.origin_{k}"]) for k in ("latitude", "longitude", "altitude")
        )
        return sen.SensorSuite(
            values,
            seed=int(g["sensors.seed"]),
            enabled=on,
            noise=g["sensors.noise"],
            origin=origin,
        )

    def _qualified(self, topic):
        return self.node.resolve_topic_name(topic)

    # -- sensors -----------------------------------------------------------------------------
    def _make_sensor_publishers(self, g, q):
        """A publisher and one reused message per enabled sensor (covariances, frames and
        limits filled once; each measurement sets its stamp and values)."""
        from geometry_msgs.msg import PoseStamped
        from sensor_msgs.msg import Imu, NavSatFix, NavSatStatus, Range

        self.pub_sensor, self._sensor_msg = {}, {}
        suite = self.core.sensors
        if suite is None:
            return
        kinds = {"imu": Imu, "range": Range, "fix": NavSatFix, "deck_relative": PoseStamped}
        for name in SENSOR_TOPICS:
            if suite[name].enabled:
                self.pub_sensor[name] = self.node.create_publisher(kinds[name], name, q)
                m = kinds[name]()
                m.header.frame_id = "deck" if name == "deck_relative" else g["base_frame"]
                self._sensor_msg[name] = m
        m = self._sensor_msg.get("imu")
        if m is not None:
            imu = suite["imu"]
            m.orientation.w = 1.0
            m.orientation_covariance[0] = -1.0  # no orientation (sensor_msgs/Imu)
            for cov, sd in (
                (m.angular_velocity_covariance, imu.gyro_sigma if imu.noisy else 0.0),
                (m.linear_acceleration_covariance, imu.accel_sigma if imu.noisy else 0.0),
            ):
                cov[0] = cov[4] = cov[8] = sd * sd
        m = self._sensor_msg.get("range")
        if m is not None:
            r = suite["range"]
            m.radiation_type = Range.INFRARED
            m.field_of_view = r.field_of_view
            m.min_range, m.max_range = r.range_min, r.range_max
        m = self._sensor_msg.get("fix")
        if m is not None:
            m.status.status = NavSatStatus.STATUS_FIX
            m.status.service = NavSatStatus.SERVICE_GPS | NavSatStatus.SERVICE_GLONASS
            m.position_covariance_type = NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN

    def _fill_sensor(self, name, meas):
        """The reused message of a sensor with this measurement (model axes -> REP 103), or
        None when it is not finite (deck_relative without a deck)."""
        m = self._sensor_msg[name]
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
            m.position_covariance[0], m.position_covariance[4], m.position_covariance[8] = (
                float(var[0]),
                float(var[1]),
                float(var[2]),
            )
        else:  # the deck frame FRD -> FLU (REP 103): (x, -y, -z); quaternion (w, x, -y, -z)
            p, qd = meas[1][0], meas[2][0]
            if not (np.all(np.isfinite(p)) and np.all(np.isfinite(qd))):
                return None
            pos, o = m.pose.position, m.pose.orientation
            pos.x, pos.y, pos.z = float(p[0]), -float(p[1]), -float(p[2])
            o.w, o.x, o.y, o.z = float(qd[0]), float(qd[1]), -float(qd[2]), -float(qd[3])
        return m

    def publish_sensors(self):
        """The sensor measurements delivered by now, each with its own sample-time stamp (the
        queues are drained whether or not anybody listens)."""
        rec = self.recorder is not None
        t_ns = int(round(self.core.t * 1e9))
        for name, msgs in self.core.pop_sensors().items():
            pub = self.pub_sensor[name]
            live = self._matched.get(pub, True)
            if not (live or rec):
                continue
            for meas in msgs:
                m = self._fill_sensor(name, meas)
                if m is None:
                    continue
                if live:
                    pub.publish(m)
                if rec:
                    self.recorder.write(self.topic[name], m, t_ns)

    # -- parameters at run time ------------------------------------------------------------
    def _on_set_parameters(self, params):
        from rcl_interfaces.msg import SetParametersResult

        cfg = dict(self.cfg)
        for p in params:
            if p.name not in PARAMETERS:
                continue  # use_sim_time etc.: rclpy's own
            if not PARAMETERS[p.name].live:
                return SetParametersResult(
                    successful=False, reason=f"{p.name} is read-only (start-up only)"
                )
            cfg[p.name] = p.value
        for p in params:
            if p.name in PARAMETERS:
                reason = check_value(p.name, cfg[p.name], cfg)
                if reason:
                    return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _after_set_parameters(self, params):
        with self.lock:
            for p in params:
                if p.name not in PARAMETERS:
                    continue
                v = float(p.value) if PARAMETERS[p.name].kind is float else p.value
                self.cfg[p.name] = v
                if p.name == "real_time_factor":
                    self.wall_start = time.perf_counter()  # pace from here on
                    self.sim_start = self.core.t
                elif p.name == "publish_rate_hz":
                    self.sub_steps = int(round(self.cfg["rate_hz"] / v))
                elif p.name == "command_timeout":
                    self.core.command_timeout = v
                elif p.name == "failsafe":
                    self.core.failsafe = v
                elif p.name == "lockstep":
                    self.core.lockstep_credit = 0
                    self.wall_start = time.perf_counter()
                    self.sim_start = self.core.t

    # -- callbacks -------------------------------------------------------------------------
    def _warn(self, key, text):
        now = time.monotonic()
        if now - self._last_warn.get(key, -1e9) >= self.cfg["warn_throttle_s"]:
            self._last_warn[key] = now
            self.node.get_logger().warning(text)

    def _on_controls_raw(self, data):
        """A serialised controls message: refused unread beyond MAX_CONTROLS_BYTES (far more
        than the four joints need), else deserialised and applied."""
        from rclpy.serialization import deserialize_message

        if len(data) > MAX_CONTROLS_BYTES:
            with self.lock:
                self.core.counters.oversized_command += 1
            self._warn(
                "controls",
                f"controls: a {len(data)}-byte message (more than {MAX_CONTROLS_BYTES}): "
                "refused unread",
            )
            return
        try:
            msg = deserialize_message(bytes(data), self._JointState)
        except Exception:  # noqa: BLE001 - a malformed serialisation is an input error
            with self.lock:
                self.core.counters.length_mismatch += 1
            self._warn("controls", "controls: a message that does not deserialise: refused")
            return
        self._on_controls(msg)

    def _on_wind(self, msg):
        v = msg.twist.linear
        if msg.header.frame_id not in ("", self.cfg["odom_frame"]):
            with self.lock:
                self.core.counters.bad_wind += 1
            self._warn("wind", f"wind: frame '{msg.header.frame_id[:40]}' is not odom: refused")
            return
        with self.lock:
            problems = self.core.set_wind_override((v.x, v.y, v.z))
        if problems:
            self._warn("wind", "wind: " + "; ".join(problems))

    def publish_wind(self, sec, nsec, t_ns):
        """wind/applied: the wind at the vehicle (odom ENU, m/s)."""
        rec = self.recorder is not None
        if not rec and not self._matched.get(self.pub_wind, False):
            return
        m = self._wind_msg
        m.header.stamp.sec, m.header.stamp.nanosec = sec, nsec
        w = self.core.wind_enu()
        m.twist.linear.x, m.twist.linear.y, m.twist.linear.z = (
            float(w[0]),
            float(w[1]),
            float(w[2]),
        )
        if self._matched.get(self.pub_wind, False):
            self.pub_wind.publish(m)
        if rec:
            self.recorder.write(self.topic["wind/applied"], m, t_ns)

    def _on_controls(self, msg):
        with self.lock:
            problems = self.core.set_controls(msg.name, msg.position)  # bounded work, short texts
        if problems:  # text built outside the lock
            self._warn("controls", "controls: " + "; ".join(problems))

    def _on_deck(self, msg):
        p = msg.pose.position
        o = msg.pose.orientation
        stamp = stamp_seconds(msg)
        with self.lock:
            # now on the clock sim_node stamps with (a /clock follower's poses are on it)
            now = self.core.t + self.clock_offset
            problems = self.core.set_deck(
                stamp, (p.x, p.y, p.z), (o.w, o.x, o.y, o.z), msg.header.frame_id, now=now
            )
        if problems:
            self._warn("deck", "deck_pose: " + "; ".join(problems))

    def _on_reset(self, request, response):
        with self.lock:
            paused = self.core.paused
            self.core.reset()
            self.core.paused = paused  # reset keeps the pause state
            self.wall_start = time.perf_counter()
            self.sim_start = 0.0
            self.clock_offset = 0.0
            self._diverged_wall = None
            self._publish_now = True
        response.success = True
        response.message = "reset to the initial condition" + (" (still paused)" if paused else "")
        return response

    def _on_pause(self, request, response):
        with self.lock:
            self.core.paused = bool(request.data)
            if not request.data:
                self.wall_start = time.perf_counter()
                self.sim_start = self.core.t
        response.success = True
        response.message = "paused" if request.data else "running"
        return response

    # -- publishing ---------------------------------------------------------------------------
    def _stamp(self):
        return seconds_to_stamp(self.core.t + self.clock_offset)

    def refresh_matched(self, force=False):
        """Which publishers have subscribers (checked every 0.2 s of wall time): messages
        nobody receives are neither packed for the wire nor published (a bag gets them all)."""
        now = time.perf_counter()
        if force or now - self._matched_at >= 0.2:
            self._matched_at = now
            pubs = [self.pub_odom, self.pub_inflow, self.pub_wind, *self.pub_wrench.values()]
            pubs += self.pub_sensor.values()
            if self.pub_clock is not None:
                pubs.append(self.pub_clock)
            self._matched = {p: p.get_subscription_count() > 0 for p in pubs}

    def publish(self):
        """odom, the four wrenches, rotor_inflow and /clock of the current state."""
        # a waiting node repeats the state 0.5 s after the last publish, not after the last
        # repeat (that put a copy of a fresh state on the wire every 0.5 s of a lockstep run)
        self._last_idle_pub = time.perf_counter()
        self.refresh_matched()
        if self.recorder is None and not any(self._matched.values()):
            return
        sec, nsec = self._stamp()
        c = self.core
        y = (self._A @ c.X[0]).tolist()
        if y[6] < 0.0:  # quaternion with w >= 0
            y[3:7] = [-v for v in y[3:7]]
        out = c.OUT[0]
        t_ns = sec * 1000000000 + nsec
        emit = self._emit
        rec = self.recorder is not None
        m = self._matched
        if rec or m.get(self.pub_odom, True):
            emit(
                self.pub_odom,
                self.topic["odom"],
                "odom",
                self.wire_odom.pack(sec, nsec, y[0:7], y[7:13]),
                t_ns,
            )
        if rec or any(m.get(p, True) for p in self.pub_wrench.values()):
            w = (out[self._wrench_idx] * self._wrench_sign).tolist()
            for i, (key, _, _) in enumerate(WRENCH_TOPICS):
                if rec or m.get(self.pub_wrench[key], True):
                    emit(
                        self.pub_wrench[key],
                        self.topic[key],
                        "wrench",
                        self.wire_wrench[key].pack(sec, nsec, w[6 * i : 6 * i + 6]),
                        t_ns,
                    )
        if rec or m.get(self.pub_inflow, True):
            emit(
                self.pub_inflow,
                self.topic["rotor_inflow"],
                "rotor_inflow",
                self.wire_inflow.pack(sec, nsec, out[self._inflow_idx].tolist()),
                t_ns,
            )
        self.publish_wind(sec, nsec, t_ns)
        self.publish_clock()

    def publish_clock(self):
        if self.pub_clock is not None and (
            self.recorder is not None or self._matched.get(self.pub_clock, True)
        ):
            sec, nsec = self._stamp()
            self._emit(
                self.pub_clock,
                "/clock",
                "clock",
                self.wire_clock.pack(sec, nsec),
                sec * 1000000000 + nsec,
            )

    def _emit(self, pub, topic, kind, data, t_ns):
        if self._matched.get(pub, True):
            pub.publish(data)
        if self.recorder is not None:
            self.recorder.write_raw(topic, self.types.get(kind, self.types["wrench"]), data, t_ns)

    def publish_diagnostics(self, force=False):
        now = time.perf_counter()
        if not force and now - self._last_diag_wall < 1.0:
            return
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        from ..model.vehicle import flag_names

        self._last_diag_wall = now
        c = self.core
        arr = DiagnosticArray()
        sec, nsec = self._stamp()
        arr.header.stamp.sec, arr.header.stamp.nanosec = sec, nsec
        cn = c.counters
        out = c.OUT[0]
        flags = flag_names(int(out[out_slot("flags")]))

        def status(name, level, message, values):
            s = DiagnosticStatus(
                name=f"shroudfan_sim: {name}",
                hardware_id="shroudfan_sim",
                level=level,
                message=message,
            )
            s.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
            return s

        if c.diverged:
            lvl, msg = (
                DiagnosticStatus.ERROR,
                (f"diverged: {c.diverged_reason}; state frozen, /clock runs on; call ~/reset"),
            )
        elif c.paused:
            lvl, msg = DiagnosticStatus.OK, "paused"
        elif cn.overruns > self._overruns_seen:
            lvl, msg = DiagnosticStatus.WARN, "running, with step overruns in the last second"
        else:
            lvl, msg = DiagnosticStatus.OK, "running"
        arr.status.append(
            status(
                "integrator",
                lvl,
                msg,
                {
                    "sim_time": f"{c.t:.4f}",
                    "steps": c.steps,
                    "rate_hz": self.cfg["rate_hz"],
                    "real_time_factor_target": self.cfg["real_time_factor"],
                    "real_time_factor_measured": f"{self.rtf_measured:.3f}",
                    "overruns": cn.overruns,
                    "lockstep": self.cfg["lockstep"],
                    "lockstep_credit": c.lockstep_credit,
                    "diverged": c.diverged,
                    "beyond_envelope": c.beyond_envelope,
                    "deck_stale": c.deck_stale,
                },
            )
        )
        rej = cn.total_rejected()
        counters = {
            k: v for k, v in vars(cn).items() if isinstance(v, int) and k not in ("overruns",)
        }
        counters.update(
            {
                "rejected_total": rej,
                "command_timeouts": cn.timeouts,
                "in_failsafe": c.in_failsafe,
                "command": ", ".join(f"{v:.4f}" for v in c.U),
            }
        )
        arr.status.append(
            status(
                "inputs",
                DiagnosticStatus.WARN
                if (rej or cn.clamped or c.in_failsafe)
                else DiagnosticStatus.OK,
                "failsafe: " + self.cfg["failsafe"]
                if c.in_failsafe
                else ("rejected or clamped inputs" if (rej or cn.clamped) else "ok"),
                counters,
            )
        )
        arr.status.append(
            status(
                "model",
                DiagnosticStatus.WARN if flags else DiagnosticStatus.OK,
                ", ".join(flags) or "normal working state",
                {
                    "contact_points": int(out[out_slot("contact_points")]),
                    "contact_normal_force_N": f"{out[out_slot('contact_normal_force')]:.1f}",
                    "h_over_r": f"{out[out_slot('h_over_r')]:.3f}",
                    "flags": ",".join(flags),
                },
            )
        )
        self._overruns_seen = cn.overruns
        self.pub_diag.publish(arr)
        if self.recorder is not None:
            self.recorder.write("/diagnostics", arr, sec * 1000000000 + nsec)

    # -- the loop -------------------------------------------------------------------------------
    def run(self, should_stop):
        """Integrate until should_stop() (called from the main thread).  Pacing sleeps at most
        50 ms at a time, so a stop request is served within that."""
        self._publish_now = False
        with self.lock:
            self.publish()
            self.publish_diagnostics(force=True)
        while not should_stop():
            with self.lock:
                c = self.core
                rtf = self.cfg["real_time_factor"]
                period = self.sub_steps * c.dt
                if self.cfg["lockstep"]:
                    c.lockstep_steps = self.sub_steps
                    go = c.lockstep_credit > 0 and not (c.paused or c.diverged)
                elif c.paused or c.diverged:
                    go = False
                else:
                    go = True
                if go:
                    was = c.diverged
                    if self.cfg["lockstep"]:
                        c.step_lockstep()  # spends the one period of credit
                    else:
                        c.step(self.sub_steps)
                    self.publish()
                    self.publish_sensors()
                    if c.diverged and not was:
                        self.node.get_logger().error(
                            f"state diverged at t = {c.t:.3f} s: {c.diverged_reason}; "
                            "integration stopped (state frozen, /clock runs on), "
                            "call ~/reset"
                        )
                        self._diverged_wall = time.perf_counter()
                        self.publish_diagnostics(force=True)
                elif self._publish_now:
                    self._publish_now = False
                    self.publish()
                wall = time.perf_counter() - self.wall_start
                if wall > 0 and go:
                    self.rtf_measured = (c.t - self.sim_start) / wall
                self.publish_diagnostics()
            if not go:
                self._idle()
                continue
            if rtf > 0:
                target = self.wall_start + (self.core.t - self.sim_start) / rtf
                while not should_stop():
                    lag = target - time.perf_counter()
                    if lag <= 0:
                        break
                    time.sleep(min(lag, 0.05))
                if lag < -period / rtf:
                    with self.lock:
                        self.core.counters.overruns += 1

    def _idle(self):
        """Waiting (lockstep, paused) the current state is repeated 0.5 s after it was last
        published, and every 0.5 s on, for late subscribers (an autopilot waiting for its
        first odom).  Diverged: the frozen state is
        not repeated as if it were news; /clock keeps advancing (at the real-time factor, 1 if
        it is 0) so that clients waiting for sim time are not stranded, with the ERROR
        diagnostic every second."""
        now = time.perf_counter()
        with self.lock:
            c = self.core
            if c.diverged:
                rtf = self.cfg["real_time_factor"] or 1.0
                if self._diverged_wall is None:
                    self._diverged_wall = now
                if now - self._last_idle_pub >= 0.1:
                    self._last_idle_pub = now
                    self.clock_offset = (now - self._diverged_wall) * rtf
                    self.publish_clock()
            elif now - self._last_idle_pub >= 0.5:
                self._last_idle_pub = now
                self.publish()
        time.sleep(0.002)

    def close(self):
        if self.recorder is not None:
            self.recorder.close()
            self.recorder = None


def main(args=None):
    import rclpy

    started = start_node("sim_node", SimNode, args)
    if isinstance(started, int):
        return started
    node, sim = started
    from ..model import jit

    if not jit.ENABLED:
        node.get_logger().warning(
            "numba is not available (or SHROUDFAN_NO_JIT is set): the model runs as plain "
            "Python, about a thousand times slower than real time at 400 Hz; pip install numba"
        )
    ex, spin_thread, stop = spin_in_background(node)
    node.get_logger().info(
        f"sim_node running at {sim.cfg['rate_hz']:g} Hz, publishing at "
        f"{sim.cfg['publish_rate_hz']:g} Hz, real-time factor {sim.cfg['real_time_factor']:g}"
        + (", lockstep" if sim.cfg["lockstep"] else "")
    )
    try:
        sim.run(lambda: stop.is_set() or not rclpy.ok())
    finally:
        sim.close()
        ex.shutdown()
        spin_thread.join(timeout=2.0)
        node.destroy_node()
        rclpy.try_shutdown()
    return 1 if stop.error is not None else 0


if __name__ == "__main__":
    sys.exit(main())
