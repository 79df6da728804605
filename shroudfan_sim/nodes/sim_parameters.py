"""sim_node's parameters: one Spec each (type, description with the unit, range, live or
read-only; defaults from config/sim.yaml) and the checks beyond a Spec's (frame ids not empty,
rate_hz a whole multiple of publish_rate_hz)."""

from __future__ import annotations

import math

from ..sim.lockstep import parse_inputs
from .parameters import Spec, spec_problem

PARAMETERS = {
    "vehicle_config": Spec(
        str,
        "vehicle YAML file (empty: the packaged config/vehicle.yaml; a bare name such as "
        "vehicle_measured.yaml is looked up in config/)",
    ),
    "rate_hz": Spec(
        float,
        "fixed integration rate (RK4), Hz; a whole multiple of publish_rate_hz; a step the "
        "RK4 cannot carry the contact in is split into equal substeps; at least every "
        "enabled sensor's rate (the default IMU: 200 Hz)",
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
    "lockstep": Spec(
        bool,
        "integrate one publish period from t only once every lockstep input stamped t is held "
        "(the real-time factor then a ceiling)",
        live=True,
    ),
    "lockstep_inputs": Spec(
        str,
        "the input topics that take part in lockstep, comma-separated: controls, deck_pose, "
        "wind (each answers the odom of t with a message stamped t)",
        live=True,
    ),
    "end_time": Spec(
        float,
        "s of sim time at which the integration ends and the state holds (0: never)",
        0.0,
        1e9,
        live=True,
    ),
    "lockstep_timeout": Spec(
        float,
        "wall s without a lockstep input before the node ends with exit code 3 (0: waits on, "
        "saying so on /diagnostics)",
        0.0,
        1e6,
        live=True,
    ),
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
    "frame_prefix": Spec(
        str,
        "put before base_frame and the sensor frames (not odom_frame); auto: the namespace, "
        "'uav1/' under /uav1, '' at the root (tf_frames.py)",
    ),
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
    "wind.seed": Spec(int, "seed of the turbulence (a whole number)", 0, 10**9),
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
SENSOR_TOPICS = ("imu", "range", "fix", "deck_relative")  # = world.sensors.SENSOR_NAMES


def check_value(name, value, cfg):
    """A reason why ``value`` is not acceptable for ``name`` (cfg: the other values), or None."""
    reason = spec_problem(name, PARAMETERS[name], value)
    if reason:
        return reason
    if name in ("odom_frame", "base_frame") and not value:
        return f"{name} must not be empty"
    if name == "lockstep_inputs":
        try:
            parse_inputs(value)
        except ValueError as exc:
            return str(exc)
    if name in ("rate_hz", "publish_rate_hz"):
        rate = float(value if name == "rate_hz" else cfg["rate_hz"])
        pub = float(value if name == "publish_rate_hz" else cfg["publish_rate_hz"])
        if pub > rate:
            return f"publish_rate_hz ({pub:g}) must not exceed rate_hz ({rate:g})"
        if abs(rate / pub - round(rate / pub)) > 1e-9:
            return f"rate_hz ({rate:g}) must be a whole multiple of publish_rate_hz ({pub:g})"
    return None
