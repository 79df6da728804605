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
  pub /tf, /tf_static  tf2_msgs/TFMessage   odom -> base_link (stamped as odom); base_link ->
                                            imu_link, range_link, gps_link at the mounts
                                            (tf_frames.py; frame_prefix under a namespace)
  pub /clock        rosgraph_msgs/Clock     when publish_clock is true (the node owns sim time)
  pub /diagnostics  diagnostic_msgs/DiagnosticArray
Services: ~/reset (std_srvs/Trigger; keeps the pause state), ~/pause (std_srvs/SetBool).
Parameters: sim_parameters.PARAMETERS (defaults: config/sim.yaml); `live` ones apply at run time.

Lockstep (``lockstep: true``, sim.lockstep): the state of t is published, then the node waits
until every topic of ``lockstep_inputs`` (controls, deck_pose, wind) has given an accepted
message stamped t, integrates one publish period and publishes the next state; the real-time
factor is then a ceiling.  While it waits it repeats the state (and the latest sensor
samples) every 0.5 s of wall time, unrecorded; /diagnostics names the inputs it waits for,
for how long and whether they have a publisher at all; ``lockstep_timeout`` > 0 ends the node
(exit code 3) after that long without them.
"""

from __future__ import annotations

import collections
import struct
import sys
import threading
import time

import numpy as np

from ..model import dynamics
from ..model import frames
from ..scenarios.scenario import sim_defaults
from ..sim.lockstep import parse_inputs
from ..sim.pacing import Pacer, steps_per_period
from .common import (
    load_vehicle,
    odom_matrix,
    seconds_to_stamp,
    spin_in_background,
    stamp_seconds,
    start_node,
)
from .parameters import declare
from .sim_diagnostics import diagnostic_array
from .sim_parameters import PARAMETERS, check_value
from .sim_sensors import SensorTopics
from .outbox import Outbox
from .tf_frames import VehicleTf, prefixed, resolve_prefix, sensor_frame_ids
from .wire import record_message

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
# rotor_inflow's k (the advance ratio V / w_D of the hull model) is published at most K_MAX:
# the model's k is +inf without a downwash (w_D <= 0: rotors at idle, a vehicle resting on
# the deck: w_D is -8.6 m/s on a deck start), where the hull loads are those of the free
# stream alone; beyond k = 1000 the downwash is a thousandth of the free stream's speed and
# the loads are the same
K_MAX = 1000.0
_K = ROTOR_INFLOW_FIELDS.index("k")


def inflow_values(row):
    """The position[] of a rotor_inflow message of the model's rotor_inflow slots ``row``
    (a float per field): k at most K_MAX, so that every value is finite."""
    values = [float(v) for v in row]
    values[_K] = min(values[_K], K_MAX)
    return values


# odom is the true state: its covariances' diagonal is a floor, (3.2e-5)^2 (m^2, rad^2, (m/s)^2,
# (rad/s)^2), far below any sensor's error, not 0 (which estimators take for a singular input)
ODOM_VARIANCE = 1e-9
RECORDED_STAMPS = 64  # input stamps remembered per topic, so a repeat is not recorded again
_HEADER_STAMP = struct.Struct("<iI")  # a header stamp: offset 4 of its CDR (after encapsulation)
POSE = "geometry_msgs/msg/PoseStamped"
TWIST = "geometry_msgs/msg/TwistStamped"
WRENCH_TOPICS = (
    ("total", "wrench", "total"),
    ("hull", "wrench/hull", "hull"),
    ("rotors", "wrench/rotors", "rot"),
    ("contact", "wrench/contact", "contact"),
)
WRENCH_ORDER = tuple((i, key) for i, (key, _, _) in enumerate(WRENCH_TOPICS))


class SimNode:
    """Holds the rclpy node; construction raises ValueError with a message naming a bad
    parameter, vehicle key or file."""

    def __init__(self, node):
        import rclpy.qos as qos
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        from std_srvs.srv import SetBool, Trigger

        self.node = node
        g = declare(node, PARAMETERS, sim_defaults(), check_value)
        self.cfg = g
        prefix = resolve_prefix(g["frame_prefix"], node.get_namespace())  # tf_frames.py
        g["base_frame"] = prefixed(prefix, g["base_frame"])
        floats = ("rate_hz", "publish_rate_hz", "real_time_factor", "command_timeout")
        for k in (*floats, "warn_throttle_s"):
            g[k] = float(g[k])
        self.sub_steps = steps_per_period(g["rate_hz"], g["publish_rate_hz"])
        self.recorder = None
        if g["record_bag"]:
            from ..io.recorder import BagRecorder

            self.recorder = BagRecorder(  # a bag that cannot be made: ValueError naming it
                g["record_bag"],
                storage=g["record_storage"],
                on_stop=lambda line: node.get_logger().error(line + "; the simulation goes on"),
            )
        try:
            self._make_core(g)
        except BaseException:
            self.close()
            raise
        self.lock = threading.Lock()
        self._wake = threading.Event()  # an input came (the waiting loop looks again at once)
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
        # the inputs are recorded as they arrive, stamped with the sim time of their arrival
        rec = self._recorded
        self.subs = {
            "controls": node.create_subscription(
                JointState, "controls", rec("controls", self._on_controls_raw), q, raw=True
            ),
            "deck_pose": node.create_subscription(
                PoseStamped, "deck_pose", rec("deck_pose", self._on_deck), q
            ),
            # wind: an external override at the vehicle (TwistStamped, linear = m/s in odom,
            # ENU), and the wind applied, published at the publish rate
            "wind": node.create_subscription(TwistStamped, "wind", rec("wind", self._on_wind), q),
        }
        self._JointState = JointState
        self.pub_wind = node.create_publisher(TwistStamped, "wind/applied", q)
        self._wind_msg = TwistStamped()
        self._wind_msg.header.frame_id = g["odom_frame"]
        sensor_frames = sensor_frame_ids(prefix, self.core.sensors)
        self.sensors = SensorTopics(node, self.core.sensors, sensor_frames, q)
        self.tf = VehicleTf(node, g["odom_frame"], g["base_frame"], sensor_frames,
                            self.core.sensors, *seconds_to_stamp(self.core.t), self.recorder)
        node.create_service(Trigger, "~/reset", self._on_reset)
        node.create_service(SetBool, "~/pause", self._on_pause)
        node.add_on_set_parameters_callback(self._on_set_parameters)
        node.add_post_set_parameters_callback(self._after_set_parameters)
        self._make_wire(g)
        self.pacer = Pacer(g["real_time_factor"], self.core.t)
        self.outbox = Outbox(self.pacer, self._wake)
        self._hold_publishers()
        self._last_diag_wall = 0.0
        self._overruns_seen = 0
        self._last_idle_pub = 0.0
        self._latest_sensors = {}  # {sensor: [its latest measurement]}: repeated while waiting
        self.exit_code = 0
        self._matched_at = -1e9
        self.set_matched({})  # none known yet: the first publish() looks
        # sim time that /clock runs ahead of the frozen state after a divergence
        self.clock_offset = 0.0
        self._diverged_wall = None

    def _hold_publishers(self):
        """The periodic publications through the Outbox (each at its own sim time)."""
        hold = self.outbox.wrap
        self.pub_odom = hold(self.pub_odom)
        self.pub_wrench = {k: hold(p) for k, p in self.pub_wrench.items()}
        self.pub_inflow = hold(self.pub_inflow)
        self.pub_wind = hold(self.pub_wind)
        if self.pub_clock is not None:
            self.pub_clock = hold(self.pub_clock)
        self.sensors.pub = {k: hold(p) for k, p in self.sensors.pub.items()}
        self.tf.pub = hold(self.tf.pub)

    def _make_wire(self, g):
        """The periodic messages, serialised once and packed in place (see wire.py), the
        topics' qualified names and the index maps from the model's output row."""
        from . import wire

        self.wire_odom = wire.odometry(g["odom_frame"], g["base_frame"], ODOM_VARIANCE)
        self.wire_wrench = {k: wire.wrench_stamped(g["base_frame"]) for k, _, _ in WRENCH_TOPICS}
        self.wire_inflow = wire.joint_state(g["base_frame"], ROTOR_INFLOW_FIELDS)
        self.wire_clock = wire.clock()
        resolve = self.node.resolve_topic_name
        self.topic = {k: resolve(k) for k in ("odom", "rotor_inflow", "wind/applied")}
        self.topic.update({k: resolve(k) for k in self.sensors.pub})
        self.topic.update({k: resolve(t) for k, t, _ in WRENCH_TOPICS})
        self.types = {
            "odom": "nav_msgs/msg/Odometry",
            "rotor_inflow": "sensor_msgs/msg/JointState",
            "clock": "rosgraph_msgs/msg/Clock",
            "wrench": "geometry_msgs/msg/WrenchStamped",
        }
        self._A = odom_matrix()
        o = dynamics.OUT
        self._wrench_idx = np.array(
            [
                np.r_[np.arange(*o.spans[s + "_force"]), np.arange(*o.spans[s + "_moment"])]
                for _, _, s in WRENCH_TOPICS
            ]
        ).ravel()
        flu = np.diag(frames.FRD_TO_FLU)
        self._wrench_sign = np.tile(np.r_[flu, flu], len(WRENCH_TOPICS))
        self._inflow_idx = np.array([o.index[s] for _, s in ROTOR_INFLOW_SLOTS])

    def _make_core(self, g):
        from ..scenarios.sim_setup import sim_core

        self.core = sim_core(load_vehicle(g["vehicle_config"]), g)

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
            c = self.core
            for p in params:
                if p.name not in PARAMETERS:
                    continue
                v = float(p.value) if PARAMETERS[p.name].kind is float else p.value
                self.cfg[p.name] = v
                if p.name == "real_time_factor":
                    self.pacer.set_real_time_factor(v, c.t)  # paced from here on
                elif p.name == "publish_rate_hz":
                    self.sub_steps = steps_per_period(self.cfg["rate_hz"], v)
                    c.set_lockstep(steps=self.sub_steps)
                elif p.name == "command_timeout":
                    c.set_command_policy(command_timeout=v)
                elif p.name == "failsafe":
                    c.set_command_policy(failsafe=v)
                elif p.name == "lockstep":
                    c.set_lockstep(flag=v)
                    self.pacer.restart(c.t)
                    self._publish_now = True  # the state a participant answers
                elif p.name == "end_time":
                    c.set_end_time(v)
                elif p.name == "lockstep_inputs":
                    c.set_lockstep(inputs=parse_inputs(v))

    # -- callbacks -------------------------------------------------------------------------
    def _warn(self, key, text):
        now = time.monotonic()
        if now - self._last_warn.get(key, -1e9) >= self.cfg["warn_throttle_s"]:
            self._last_warn[key] = now
            self.node.get_logger().warning(text)

    def _refuse(self, counter, key, text):
        """An input refused here, before SimCore: counted there, warned about (throttled)."""
        with self.lock:
            self.core.count(counter)
        self._warn(key, text)

    def _recorded(self, topic, callback):
        """An input subscription's callback that writes the input into the bag first (raw
        controls no larger than MAX_CONTROLS_BYTES: the refused ones are counted, not kept)."""
        if self.recorder is None:
            return callback
        from rclpy.serialization import serialize_message

        name = self.node.resolve_topic_name(topic)
        msgtype = {"controls": "sensor_msgs/msg/JointState", "deck_pose": POSE, "wind": TWIST}
        # a stamp recorded once: the copies a participant sends again (answers to a repeated
        # state) come as often as the wall clock makes sim_node wait, so keeping them made the
        # bag depend on the machine's load; the last RECORDED_STAMPS stamps are remembered
        seen, order = set(), collections.deque()

        def cb(msg):
            data = msg if isinstance(msg, bytes) else serialize_message(msg)
            stamp = _HEADER_STAMP.unpack_from(data, 4) if len(data) >= 12 else None
            if stamp not in seen and (len(data) <= MAX_CONTROLS_BYTES or topic != "controls"):
                seen.add(stamp)
                order.append(stamp)
                if len(order) > RECORDED_STAMPS:
                    seen.discard(order.popleft())
                sec, nsec = self._stamp()
                self.recorder.write_raw(name, msgtype[topic], data, sec * 1000000000 + nsec)
            callback(msg)

        return cb

    def _on_controls_raw(self, data):
        """A serialised controls message: refused unread beyond MAX_CONTROLS_BYTES (far more
        than the four joints need), else deserialised and applied."""
        from rclpy.serialization import deserialize_message

        if len(data) > MAX_CONTROLS_BYTES:
            self._refuse(
                "oversized_command",
                "controls",
                f"controls: a {len(data)}-byte message (more than {MAX_CONTROLS_BYTES}): "
                "refused unread",
            )
            return
        try:
            msg = deserialize_message(bytes(data), self._JointState)
        except Exception:  # noqa: BLE001 - a malformed serialisation is an input error
            self._refuse(
                "length_mismatch",
                "controls",
                "controls: a message that does not deserialise: refused",
            )
            return
        with self.lock:  # bounded work, texts
            problems = self.core.set_controls(msg.name, msg.position, stamp_seconds(msg))
        self._input_arrived()
        if problems:  # text built outside the lock
            self._warn("controls", "controls: " + "; ".join(problems))

    def _on_wind(self, msg):
        v = msg.twist.linear
        if msg.header.frame_id not in ("", self.cfg["odom_frame"]):
            frame = msg.header.frame_id[:40]
            self._refuse("bad_wind", "wind", f"wind: frame '{frame}' is not odom: refused")
            return
        with self.lock:
            problems = self.core.set_wind_override((v.x, v.y, v.z), stamp_seconds(msg))
        self._input_arrived()
        if problems:
            self._warn("wind", "wind: " + "; ".join(problems))

    def _on_deck(self, msg):
        from .common import header_ns

        p = msg.pose.position
        o = msg.pose.orientation
        stamp, ns = stamp_seconds(msg), header_ns(msg)  # ns: what the stamp rules compare
        with self.lock:
            # now on the clock sim_node stamps with (a /clock follower's poses are on it)
            now = self.core.t + self.clock_offset
            problems = self.core.set_deck(
                stamp, (p.x, p.y, p.z), (o.w, o.x, o.y, o.z), msg.header.frame_id, now=now, ns=ns
            )
        self._input_arrived()
        if problems:
            self._warn("deck", "deck_pose: " + "; ".join(problems))

    def _input_arrived(self):
        """After an input: in lockstep the input that completes the answers to the state steps
        the simulation at once, here in the callback's thread, when the pace allows (a hand-over
        to the main loop cost a thread switch per period: 2 ms of 10); else the main loop is
        woken to look (recording too: io.recorder.BagRecorder takes messages from any thread)."""
        if self.cfg["lockstep"]:
            with self.lock:
                if self.core.gate.ready() and self._due() <= 0.0:
                    self._advance()
                    return
        self._wake.set()

    def _due(self):
        """Wall s until the state of now may be integrated on (the real-time factor a
        ceiling in lockstep: sim.pacing.Pacer.time_left)."""
        return self.pacer.time_left(self.core.t, self.sub_steps * self.core.dt)

    def _on_reset(self, request, response):
        with self.lock:
            paused = self.core.paused
            self.core.reset()
            self.core.pause(paused)  # reset keeps the pause state
            self.pacer.restart(self.core.t)
            self.clock_offset = 0.0
            self._diverged_wall = None
            self.outbox.clear()  # the held messages of the run before
            self._publish_now = True
        response.success = True
        response.message = "reset to the initial condition" + (" (still paused)" if paused else "")
        return response

    def _on_pause(self, request, response):
        with self.lock:
            self.core.pause(request.data)
            if not request.data:
                self.pacer.restart(self.core.t)  # a pause is not caught up
        response.success = True
        response.message = "paused" if request.data else "running"
        return response

    # -- publishing ---------------------------------------------------------------------------
    def _stamp(self):
        return seconds_to_stamp(self.core.t + self.clock_offset)

    def refresh_matched(self, force=False, now=None):
        """Which publishers have subscribers (checked every 0.2 s of wall time, ``now``: the
        time.perf_counter() of the caller): messages nobody receives are neither packed for
        the wire nor published (a bag gets them all)."""
        now = time.perf_counter() if now is None else now
        if force or now - self._matched_at >= 0.2:
            self._matched_at = now
            pubs = [self.pub_odom, self.pub_inflow, self.pub_wind, *self.pub_wrench.values()]
            pubs += [*self.sensors.pub.values(), self.tf.pub]
            if self.pub_clock is not None:
                pubs.append(self.pub_clock)
            self.set_matched({p: p.get_subscription_count() > 0 for p in pubs})

    def set_matched(self, matched):
        """``matched`` ({publisher: has subscribers}, refresh_matched's) and what it leaves
        each period to publish, looked up once here rather than per message (a publisher
        not in it counts as matched, the wind's as not)."""
        self._matched = matched
        live = matched.get
        self._live_odom = live(self.pub_odom, True)
        self._live_tf = live(self.tf.pub, True)
        self._live_wrench = tuple(w for w in WRENCH_ORDER if live(self.pub_wrench[w[1]], True))
        self._live_inflow = live(self.pub_inflow, True)
        self._live_wind = live(self.pub_wind, False)
        self._live_clock = self.pub_clock is not None and live(self.pub_clock, True)
        self._live_sensors = any(live(p, True) for p in self.sensors.pub.values())
        self._live_any = any(matched.values())

    def publish(self, record=True):
        """odom, the four wrenches, rotor_inflow, wind/applied and /clock of the current
        state (recorded too unless ``record`` is false: a repeat of a state is not news)."""
        # a waiting node repeats the state 0.5 s after the last publish, not after the last
        # repeat (that put a copy of a fresh state on the wire every 0.5 s of a lockstep run)
        now = time.perf_counter()
        self._last_idle_pub = now
        self.refresh_matched(now=now)
        recorder = self.recorder if record else None
        rec = recorder is not None
        if not (rec or self._live_any):
            return
        sec, nsec = self._stamp()
        c = self.core
        y = self._A.dot(c.X[0]).tolist()  # (gemv as A @ x: the same bits, a call less)
        if y[6] < 0.0:  # the quaternion (ROS order x, y, z, w) with w >= 0
            y[3:7] = -y[3], -y[4], -y[5], -y[6]
        out = c.OUT[0]
        t_ns = sec * 1000000000 + nsec
        emit = self._emit if record else self._send
        if rec or self._live_odom:
            data = self.wire_odom.pack(sec, nsec, y[0:7], y[7:13])
            emit(self.pub_odom, self.topic["odom"], "odom", data, t_ns)
        if rec or self._live_tf:  # odom -> base_link, stamped as odom
            self.tf.publish(sec, nsec, y, self._matched, recorder)
        wrenches = WRENCH_ORDER if rec else self._live_wrench
        if wrenches:
            w = (out[self._wrench_idx] * self._wrench_sign).tolist()
            for i, key in wrenches:
                data = self.wire_wrench[key].pack(sec, nsec, w[6 * i : 6 * i + 6])
                emit(self.pub_wrench[key], self.topic[key], "wrench", data, t_ns)
        if rec or self._live_inflow:
            data = self.wire_inflow.pack(sec, nsec, inflow_values(out[self._inflow_idx]))
            emit(self.pub_inflow, self.topic["rotor_inflow"], "rotor_inflow", data, t_ns)
        if rec or self._live_wind:
            self.publish_wind(sec, nsec, t_ns, recorder)
        if self._live_clock or (rec and self.pub_clock is not None):
            self.publish_clock(record)

    def publish_clock(self, record=True):
        if self.pub_clock is not None and (
            (record and self.recorder is not None) or self._live_clock
        ):
            sec, nsec = self._stamp()
            data = self.wire_clock.pack(sec, nsec)
            emit = self._emit if record else self._send
            emit(self.pub_clock, "/clock", "clock", data, sec * 1000000000 + nsec)

    def _send(self, pub, topic, kind, data, t_ns):
        if self._matched.get(pub, True):
            pub.publish(data)

    def _emit(self, pub, topic, kind, data, t_ns):
        self._send(pub, topic, kind, data, t_ns)
        if self.recorder is not None:
            self.recorder.write_raw(topic, self.types.get(kind, self.types["wrench"]), data, t_ns)

    def publish_wind(self, sec, nsec, t_ns, recorder):
        """wind/applied: the wind at the vehicle (odom ENU, m/s), to ``recorder`` too."""
        rec = recorder is not None
        if not (rec or self._live_wind):
            return
        m = self._wind_msg
        m.header.stamp.sec, m.header.stamp.nanosec = sec, nsec
        w = self.core.wind_enu()
        m.twist.linear.x, m.twist.linear.y, m.twist.linear.z = (float(v) for v in w[:3])
        if self._live_wind:
            self.pub_wind.publish(m)
        if rec:
            record_message(recorder, self.topic["wind/applied"], m, t_ns)

    def publish_sensors(self):
        """The sensor measurements delivered by now, each with its own sample-time stamp (the
        queues are drained whether or not anybody listens)."""
        measurements = self.core.pop_sensors()
        if not measurements:  # no sensors
            return
        self._latest_sensors.update({k: v[-1:] for k, v in measurements.items() if v})
        if self.recorder is not None or self._live_sensors:
            t_ns = int(round(self.core.t * 1e9))
            self.sensors.publish(
                measurements, self._matched, self.recorder, self.topic, t_ns, at=self.outbox.at
            )

    def repeat(self):
        """The state again, with each sensor's latest sample delivered (unrecorded): what a
        lockstep participant that missed a message needs to answer."""
        self.publish(record=False)
        self.sensors.publish(self._latest_sensors, self._matched, None, self.topic, 0)

    def publish_diagnostics(self, force=False):
        now = time.perf_counter()
        if not force and now - self._last_diag_wall < 1.0:
            return
        self._last_diag_wall = now
        sec, nsec = self._stamp()
        overruns = self.pacer.overruns
        arr = diagnostic_array(
            self.core, self.cfg, self.pacer, overruns > self._overruns_seen, sec, nsec,
            self.lockstep_wait(),
        )
        self._overruns_seen = overruns
        self.pub_diag.publish(arr)
        if self.recorder is not None:
            record_message(self.recorder, "/diagnostics", arr, sec * 1000000000 + nsec)

    # -- the loop -------------------------------------------------------------------------------
    def lockstep_wait(self):
        """None when not waiting in lockstep, else {"missing": [input topics not held for the
        state of now], "waited_s": wall s, "no_publisher": [those of them nobody publishes]}."""
        c = self.core
        if not self.cfg["lockstep"] or c.paused or c.diverged or c.ended:
            return None
        missing, waited = c.lockstep_waiting()
        if not missing:
            return None
        gone = [k for k in missing if self.subs[k].get_publisher_count() == 0]
        return {"missing": missing, "waited_s": waited, "no_publisher": gone}

    def run(self, should_stop):
        """Integrate until should_stop() (called from the main thread) or, in lockstep, until
        an input has been missing for lockstep_timeout s (exit_code 3).  Pacing sleeps at most
        50 ms at a time (sim.pacing.Pacer), so a stop request is served within that."""
        self._publish_now = False
        with self.lock:
            self.publish()
            self.publish_diagnostics(force=True)
        while not should_stop():
            self.outbox.flush()
            with self.lock:
                lockstep = self.cfg["lockstep"]
                # in lockstep the real-time factor is a ceiling (a wait is not caught up),
                # checked before a step, since an input callback may step too
                left = self._due() if lockstep and self.core.gate.ready() else 0.0
                moved = left <= 0.0 and self._advance()
                period = self.sub_steps * self.core.dt
                t = self.core.t
                self.publish_diagnostics()
            # (as fast as possible there is nothing to wait for: nothing is held)
            if moved and not lockstep and self.pacer.real_time_factor > 0.0:
                if self._deliver_until(t, should_stop):
                    self.pacer.wait(t, period, should_stop)
            elif not moved and self._idle(left):
                self.exit_code = 3
                break
        self.outbox.flush(everything=True)

    def _deliver_until(self, sim_time, should_stop):
        """Publish the held messages as they fall due until ``sim_time`` is due; True when
        the pacer's wait is to follow (its accounting), False when the pace was restarted
        meanwhile (a reset, a pause, a new real-time factor from another thread: waiting for
        the old ``sim_time`` on the new pace would stall the run for that long)."""
        start = self.pacer.wall_start
        target = self.pacer.due(sim_time)
        while target is not None and not should_stop():
            if self.pacer.wall_start != start:
                return False
            now = self.pacer.clock()
            wait = min(target - now, self.outbox.due_in())
            if target - now <= 0.0:
                break
            if wait > 0.0:
                time.sleep(min(wait, 0.05))
            self.outbox.flush()
        return self.pacer.wall_start == start

    def _advance(self):
        """One publish period of integration (in lockstep only once its inputs are held),
        then its messages; False when nothing moved (waiting, paused or diverged)."""
        c = self.core
        was = c.diverged
        if self._wake.is_set():  # (before looking: an input from now on wakes the wait)
            self._wake.clear()
        steps = c.step_lockstep() if self.cfg["lockstep"] else c.step(self.sub_steps)
        if not steps:
            if self._publish_now:
                self._publish_now = False
                self.publish()
            return False
        # each sample at its delivery time, the state of t at t (Outbox; at once when running
        # as fast as possible)
        self.publish_sensors()
        paced = self.pacer.real_time_factor > 0.0  # (else every message goes at once)
        if paced:
            self.outbox.at(c.t + self.clock_offset)
        self.publish()
        if paced:
            self.outbox.at(None)
        if c.diverged and not was:
            self.node.get_logger().error(
                f"state diverged at t = {c.t:.3f} s: {c.diverged_reason}; "
                "integration stopped (state frozen, /clock runs on), call ~/reset"
            )
            self._diverged_wall = time.perf_counter()
            self.publish_diagnostics(force=True)
        self.pacer.measure(c.t)
        return True

    def _idle(self, due_in=0.0):
        """Waiting (lockstep, paused) the current state is repeated 0.5 s after it was last
        published, and every 0.5 s on, for late subscribers and participants that missed it
        (not recorded).  Diverged: the frozen state is not repeated as if it were news; /clock
        keeps advancing (at the real-time factor, 1 if it is 0) so that clients waiting for
        sim time are not stranded, with the ERROR diagnostic every second.  Returns True when
        a lockstep input has been missing for longer than lockstep_timeout (the node ends)."""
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
                self.repeat()
            wait = self.lockstep_wait()
            limit = float(self.cfg["lockstep_timeout"])
            if wait is not None and limit > 0.0 and wait["waited_s"] > limit:
                self.publish_diagnostics(force=True)
                self.node.get_logger().error(
                    f"lockstep: no {', '.join(wait['missing'])} stamped {c.t:.6f} s for "
                    f"{wait['waited_s']:.1f} s of wall time"
                    + (
                        f" ({', '.join(wait['no_publisher'])}: no publisher, its participant is "
                        "gone)"
                        if wait["no_publisher"]
                        else ""
                    )
                    + f" (lockstep_timeout {limit:g} s): the simulation stops"
                )
                return True
        # an input, the pace's next period, or a held message due
        self._wake.wait(min(0.02, max(min(due_in, self.outbox.due_in()), 0.0005)))
        return False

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
        + (
            f", lockstep on {sim.cfg['lockstep_inputs']} (the real-time factor a ceiling)"
            if sim.cfg["lockstep"]
            else ""
        )
    )
    try:
        sim.run(stop.is_set)  # set on a signal, a raising callback, the context's shutdown
    finally:
        sim.close()
        ex.shutdown()
        spin_thread.join(timeout=2.0)
        node.destroy_node()
        rclpy.try_shutdown()
    return 1 if stop.error is not None else sim.exit_code


if __name__ == "__main__":
    sys.exit(main())
