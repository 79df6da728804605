"""ardupilot_node: the ArduPilot bridge (shroudfan_sim/ardupilot) as a ROS participant.  It
answers ArduPilot SITL's servo packets (UDP 9002 + 10 ``instance``) with the vehicle's state,
one SimCore frame per packet, ArduPilot's frame count being the clock, and publishes what
sim_node publishes of the flight, in sim time (the frame time) every ``publish_rate_hz``:
``odom`` (nav_msgs/Odometry), ``wrench`` (the total, geometry_msgs/WrenchStamped),
``rotor_inflow`` (sensor_msgs/JointState, sim_node's fields), ``/clock``, ``/tf`` (odom ->
base_link) and ``/tf_static`` (the sensor mounts), and every sample of the sensors the
bridge feeds ArduPilot: ``imu`` and ``range`` (REP 103, as sim_node's).  ``record_bag`` (a
directory) records them all into a rosbag2 as they are published.  SITL itself and the
MAVLink flight are the user's (docs/ardupilot.md).

    python -m shroudfan_sim.nodes.ardupilot_node --ros-args -p instance:=0 -p record_bag:=bag1

Parameters: ``instance`` (SITL's -I), ``parm`` (the ArduPilot parameter file; '' the packaged
one), ``start`` (ground or deck), ``sea_state``, ``seed``, ``publish_rate_hz`` (at most the
frame rate), ``record_bag``, ``vehicle_config``."""

from __future__ import annotations

import sys

import numpy as np

from ..ardupilot.bridge import BASE_PORT, DEFAULT_RATE, Bridge
from ..ardupilot.parm import default_parm_path, read_parm
from ..model import dynamics, frames
from .common import load_vehicle, odom_matrix, spin_in_background, start_node
from .sim_node import ODOM_VARIANCE, ROTOR_INFLOW_FIELDS, ROTOR_INFLOW_SLOTS, inflow_values
from .sim_sensors import SensorTopics
from .tf_frames import VehicleTf, sensor_frame_ids

DEFAULTS = {
    "instance": 0,
    "parm": "",
    "start": "ground",
    "sea_state": 3,
    "seed": 0,
    "publish_rate_hz": 50.0,
    "record_bag": "",
    "vehicle_config": "",
}
TYPES = {
    "odom": "nav_msgs/msg/Odometry",
    "wrench": "geometry_msgs/msg/WrenchStamped",
    "rotor_inflow": "sensor_msgs/msg/JointState",
    "/clock": "rosgraph_msgs/msg/Clock",
}


class ArduPilotNode:
    def __init__(self, node):
        import rclpy.qos as qos
        from geometry_msgs.msg import WrenchStamped
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState

        from . import wire

        self.node = node
        g = {k: node.declare_parameter(k, v).value for k, v in DEFAULTS.items()}
        if g["start"] not in ("ground", "deck"):
            raise ValueError(f"'start' must be ground or deck, got {g['start']!r}")
        self.cfg = g
        parm = read_parm(g["parm"] or default_parm_path())
        rate = parm.get("SIM_RATE_HZ", DEFAULT_RATE)
        if not 0.0 < float(g["publish_rate_hz"]) <= rate:
            raise ValueError(f"'publish_rate_hz' must be in (0, {rate:g}] (SIM_RATE_HZ)")
        self.every = max(1, int(round(rate / float(g["publish_rate_hz"]))))
        veh = load_vehicle(g["vehicle_config"])
        if g["start"] == "ground":
            from ..ardupilot.flight import flat_ground_core

            make = flat_ground_core(veh)
        else:
            from ..ardupilot.deck import DeckFlight

            make = DeckFlight(veh, sea_state=g["sea_state"], seed=g["seed"]).make_core
        self.bridge = Bridge(make, parm=parm, rate=rate, sensor_seed=int(g["seed"]),
                             on_frame=self._on_frame)
        self.recorder = None
        if g["record_bag"]:
            from ..io.recorder import BagRecorder

            self.recorder = BagRecorder(g["record_bag"])
        q = qos.QoSProfile(depth=10)
        self.pub = {
            "odom": node.create_publisher(Odometry, "odom", q),
            "wrench": node.create_publisher(WrenchStamped, "wrench", q),
            "rotor_inflow": node.create_publisher(JointState, "rotor_inflow", q),
            "/clock": node.create_publisher(Clock, "/clock", q),
        }
        self.wire = {
            "odom": wire.odometry("odom", "base_link", ODOM_VARIANCE),
            "wrench": wire.wrench_stamped("base_link"),
            "rotor_inflow": wire.joint_state("base_link", ROTOR_INFLOW_FIELDS),
            "/clock": wire.clock(),
        }
        self.topic = {k: node.resolve_topic_name(k) for k in self.pub}
        self._A = odom_matrix()
        o = dynamics.OUT
        self._force = np.r_[np.arange(*o.spans["total_force"]),
                            np.arange(*o.spans["total_moment"])]
        self._inflow = np.array([o.index[s] for _, s in ROTOR_INFLOW_SLOTS])
        self._q = q
        self._core = None  # the flight the topics were set up for (the bridge restarts it)

    def _setup_flight(self, core):
        """The sensor topics and TF of a (re)started flight's sensor suite."""
        suite = core.sensors
        frames_ = sensor_frame_ids("", suite)
        if not hasattr(self, "sensors"):
            self.sensors = SensorTopics(self.node, suite, frames_, self._q)
            self.topic.update({k: self.node.resolve_topic_name(k) for k in self.sensors.pub})
            self.tf = VehicleTf(self.node, "odom", "base_link", frames_, suite, 0, 0,
                                self.recorder)
        self._core = core

    def _send(self, key, data, t_ns):
        self.pub[key].publish(data)
        if self.recorder is not None:
            self.recorder.write_raw(self.topic[key], TYPES[key], data, t_ns)

    def _on_frame(self, bridge):
        core = bridge.core
        if core is not self._core:
            self._setup_flight(core)
        got = bridge.measurements
        t_ns = int(round(core.t * 1e9))
        if got:
            self.sensors.publish(got, {}, self.recorder, self.topic, t_ns)
        if core.steps % self.every:
            return
        sec, nsec = divmod(t_ns, 1_000_000_000)
        y = (self._A @ core.X[0]).tolist()
        if y[6] < 0.0:  # the quaternion (x, y, z, w) with w >= 0, as sim_node's
            y[3:7] = [-v for v in y[3:7]]
        out = core.OUT[0]
        w = out[self._force].copy()
        w[0:3], w[3:6] = frames.frd_to_flu(w[0:3]), frames.frd_to_flu(w[3:6])
        self._send("odom", self.wire["odom"].pack(sec, nsec, y[0:7], y[7:13]), t_ns)
        self._send("wrench", self.wire["wrench"].pack(sec, nsec, w.tolist()), t_ns)
        inflow = inflow_values(out[self._inflow])
        self._send("rotor_inflow", self.wire["rotor_inflow"].pack(sec, nsec, inflow), t_ns)
        self._send("/clock", self.wire["/clock"].pack(sec, nsec), t_ns)
        self.tf.publish(sec, nsec, y, {}, self.recorder)

    def finish(self, executor, spinner):
        """The end: the spinning stopped, the bag closed (what was recorded kept), the node
        and rclpy shut down."""
        import rclpy

        executor.shutdown()
        spinner.join(timeout=2.0)
        if self.recorder is not None:
            self.recorder.close()
        self.node.destroy_node()
        rclpy.try_shutdown()


def main(args=None):
    started = start_node("ardupilot_node", ArduPilotNode, args)
    if isinstance(started, int):
        return started
    node, ap = started
    port = BASE_PORT + 10 * int(ap.cfg["instance"])
    node.get_logger().info(f"ardupilot_node: answering ArduPilot's servo packets on UDP {port}")
    executor, spinner, stop = spin_in_background(node)
    try:
        ap.bridge.serve(port, stop=stop.is_set)
    finally:
        ap.finish(executor, spinner)
    print(" ".join(f"{k}={v}" for k, v in vars(ap.bridge.lock.counters).items()), flush=True)
    return 1 if stop.error is not None else 0


if __name__ == "__main__":
    sys.exit(main())
