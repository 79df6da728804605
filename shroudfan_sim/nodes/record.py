"""Record sim_node's topics into a rosbag2 (serialised messages as they arrive), under their
fully qualified names (`/odom`, `/uav1/odom`, `/clock`), flushed every 0.5 s so that a killed
recorder loses at most that (see shroudfan_sim.io.recorder).  SIGINT/SIGTERM end it cleanly."""

from __future__ import annotations

import time

TOPICS = {
    "odom": "nav_msgs/msg/Odometry",
    "wrench": "geometry_msgs/msg/WrenchStamped",
    "wrench/hull": "geometry_msgs/msg/WrenchStamped",
    "wrench/rotors": "geometry_msgs/msg/WrenchStamped",
    "wrench/contact": "geometry_msgs/msg/WrenchStamped",
    "rotor_inflow": "sensor_msgs/msg/JointState",
    "controls": "sensor_msgs/msg/JointState",
    "deck_pose": "geometry_msgs/msg/PoseStamped",
    "/clock": "rosgraph_msgs/msg/Clock",
    "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
}


def _msg_class(msgtype):
    import importlib

    pkg, _, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def qualified(topic, namespace=""):
    """The fully qualified name of one of sim_node's topics under ``namespace``."""
    if topic.startswith("/"):
        return topic
    ns = "/" + namespace.strip("/") if namespace.strip("/") else ""
    return f"{ns}/{topic}"


def record(path, duration, storage="sqlite3", namespace="", node=None, should_stop=None):
    """Record for ``duration`` s of wall time (or until SIGINT/SIGTERM or should_stop());
    returns the number of messages written.  ValueError if the bag cannot be created."""
    import rclpy

    from ..io.recorder import BagRecorder
    from .common import StopEvent, install_stop_handlers

    bag = BagRecorder(path, storage=storage)  # before anything starts: a bad path fails here
    stop = StopEvent()
    install_stop_handlers(stop)
    own = node is None
    if own:
        rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
        node = rclpy.create_node("shroudfan_recorder")
    count = [0]
    subs = []
    try:
        for topic, msgtype in TOPICS.items():
            full = qualified(topic, namespace)

            def cb(data, topic=full, msgtype=msgtype):
                bag.write_raw(topic, msgtype, data, time.time_ns())
                count[0] += 1

            subs.append(node.create_subscription(_msg_class(msgtype), full, cb, 50, raw=True))
        t0 = time.monotonic()
        while (
            time.monotonic() - t0 < duration
            and not stop.is_set()
            and not (should_stop and should_stop())
        ):
            rclpy.spin_once(node, timeout_sec=0.05)
            if time.monotonic() - bag._last_flush >= bag.flush_period:
                bag.flush()  # also when nothing arrives
    except KeyboardInterrupt:
        pass
    finally:
        bag.close()
        for s in subs:
            node.destroy_subscription(s)
        if own:
            node.destroy_node()
            rclpy.try_shutdown()
    return count[0]
