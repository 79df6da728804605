"""Record the graph's topics into a rosbag2 (serialised messages as they arrive, stamped with
the wall time of their arrival), under their fully qualified names (`/odom`, `/uav1/odom`,
`/clock`), through the bag-writer process of io/recorder.py: a killed recorder loses at
most the last 50 ms, a full disk ends the recording with one line and a readable bag.

The topics: ``"all"`` (the default) is every topic in the graph, found again every 0.5 s
(a node started later is recorded from its first messages on), but ROS's own /rosout and
/parameter_events; under a namespace, the topics in it and the global ones the nodes publish
(GLOBAL).  Else a list of names, relative ones under the namespace.  Each subscription takes
the publishers' QoS (transient local for /tf_static and landing/phase, best effort when a
publisher is), as `ros2 bag record` does.  A recorder that hears nothing for SILENCE s
while its topics have publishers says so, once per silence.  SIGINT/SIGTERM end it
cleanly."""

from __future__ import annotations

import time

GLOBAL = ("/clock", "/diagnostics", "/tf", "/tf_static")
INFRASTRUCTURE = ("/rosout", "/parameter_events")
SILENCE = 5.0  # s
DISCOVERY_PERIOD = 0.5  # s


def _msg_class(msgtype):
    import importlib

    pkg, _, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def qualified(topic, namespace=""):
    """The fully qualified name of a topic under ``namespace``."""
    if topic.startswith("/"):
        return topic
    ns = "/" + namespace.strip("/") if namespace.strip("/") else ""
    return f"{ns}/{topic}"


def selected(name, namespace="", topics="all"):
    """Whether the topic ``name`` (fully qualified) is recorded."""
    if topics != "all":
        return name in {qualified(t, namespace) for t in topics}
    if name in INFRASTRUCTURE:
        return False
    ns = qualified("", namespace).rstrip("/")
    return not ns or name.startswith(ns + "/") or name in GLOBAL


def subscription_qos(infos):
    """The QoS that hears every publisher of a topic (their TopicEndpointInfo list)."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    qos = [i.qos_profile for i in infos]
    reliable = qos and all(q.reliability == ReliabilityPolicy.RELIABLE for q in qos)
    latched = any(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in qos)
    return QoSProfile(
        depth=max([50] + [q.depth for q in qos if latched]),
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


class _Topics:
    """The subscriptions of a recording, kept up to date with the graph."""

    def __init__(self, node, bag, namespace, topics, log):
        self.node, self.bag, self.ns, self.topics, self.log = node, bag, namespace, topics, log
        self.subs = {}
        self.skipped = set()
        self.last_heard = time.monotonic()
        self.silent = False

    def discover(self):
        from ..io.bag_file import known_type

        for name, types in self.node.get_topic_names_and_types():
            if (
                name in self.subs
                or name in self.skipped
                or not selected(name, self.ns, self.topics)
            ):
                continue
            msgtype = types[0]
            try:
                cls = _msg_class(msgtype)
                ok = known_type(msgtype)
            except (ImportError, AttributeError, ValueError):
                ok = False
            if not ok:
                self.skipped.add(name)
                self.log(f"record: {name} is not recorded (type {msgtype} is not known here)")
                continue
            infos = self.node.get_publishers_info_by_topic(name)
            if not infos:
                # the name is known (a subscriber's, or a publisher's not yet matched in
                # full): subscribe once its publishers are seen, with their QoS -- else a
                # latched topic (/tf_static) is subscribed volatile and its message missed
                continue
            qos = subscription_qos(infos)

            def cb(data, topic=name, msgtype=msgtype):
                self.bag.write_raw(topic, msgtype, data, time.time_ns())
                self.last_heard = time.monotonic()
                self.silent = False

            self.subs[name] = self.node.create_subscription(cls, name, cb, qos, raw=True)

    def check_silence(self):
        quiet = time.monotonic() - self.last_heard
        if quiet < SILENCE or self.silent:
            return
        live = {n: self.node.count_publishers(n) for n in self.subs}
        live = {n: k for n, k in live.items() if k}
        if live:
            self.silent = True
            self.log(
                f"record: nothing heard for {quiet:.0f} s although {len(live)} of the recorded "
                f"topics have publishers ({', '.join(sorted(live)[:4])}"
                + (", ..." if len(live) > 4 else "")
                + ")"
            )

    def close(self):
        for s in self.subs.values():
            self.node.destroy_subscription(s)


def record(
    path,
    duration,
    storage="sqlite3",
    namespace="",
    topics="all",
    node=None,
    should_stop=None,
    log=None,
):
    """Record for ``duration`` s of wall time (or until SIGINT/SIGTERM or should_stop());
    returns (messages written, the line that stopped the recording or None).  ValueError if
    the bag cannot be created."""
    import sys

    import rclpy

    from ..io.recorder import BagRecorder
    from .common import StopEvent, install_stop_handlers

    log = log or (lambda line: print(line, file=sys.stderr, flush=True))
    bag = BagRecorder(path, storage=storage, on_stop=log)  # first: a bad path fails here
    stop = StopEvent()
    install_stop_handlers(stop)
    own = node is None
    if own:
        rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
        node = rclpy.create_node("shroudfan_recorder")
    from rclpy.executors import SingleThreadedExecutor

    ex = SingleThreadedExecutor(context=node.context)
    ex.add_node(node)
    subs = _Topics(node, bag, namespace, topics, log)
    try:
        t0 = time.monotonic()
        next_discovery = t0
        while (
            time.monotonic() - t0 < duration
            and not stop.is_set()
            and not (should_stop and should_stop())
            and bag.stopped is None
        ):
            if time.monotonic() >= next_discovery:
                subs.discover()
                next_discovery = time.monotonic() + DISCOVERY_PERIOD
                subs.check_silence()
            ex.spin_once(timeout_sec=0.05)
    except KeyboardInterrupt:
        pass
    finally:
        bag.close()
        subs.close()
        ex.remove_node(node)
        ex.shutdown()
        if own:
            node.destroy_node()
            rclpy.try_shutdown()
    return bag.count, bag.stopped
