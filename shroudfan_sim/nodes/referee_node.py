"""landing_referee: the landing report of a deck landing over ROS, judged from the topics
(odom, wrench/contact, landing/phase, controls) by deck_landing.Referee against the ship model
of the same case; printed, written to ``out_dir`` (landing_report.json, landing_ros.csv,
landing_ros.png) and given as the exit code: 0 passed, 1 failed (what
launch/deck_landing.launch.py waits for).

The start of the run: the referee subscribes to the autopilot's landing/phase (and controls)
only once it has received sim_node's first state; the autopilot (landing.wait_for_referee)
sends no command, so a lockstep sim_node does not move, before landing/phase has a
subscriber.  So the report begins with the run's first state however the nodes are started."""

from __future__ import annotations

import math
import sys

from ..scenarios import landing
from .deck_landing import Referee, Scenario, declare_case, scenario


class RefereeNode:
    """The referee on a node: its subscriptions (odom, wrench/contact, landing/phase,
    controls) feed a Referee; ``finished(duration)`` once the landing is judged (settled on
    the deck, or ditched) or ``duration`` s of sim time have gone by."""

    def __init__(self, node, sc: Scenario, vehicle):
        from geometry_msgs.msg import WrenchStamped
        from nav_msgs.msg import Odometry

        from ..model.vehicle import make_state

        self.sc, self.node = sc, node
        # one judged sample on a throwaway referee first: what it calls is compiled (or
        # loaded from the cache) before the run starts, so no early odom is dropped
        x0 = make_state(position_ned=sc.start.position_ned)
        Referee(vehicle, sc, record=True).update(0.0, x0)
        self.ref = Referee(vehicle, sc, record=True)
        self.x, self.t, self.done, self.forced, self.phase = None, None, False, False, "-"
        # the simulator's topics the judgement needs; the autopilot's only once these are
        # heard: the autopilot (with landing.wait_for_referee) sends its first command, which
        # starts the lockstep run, only once landing/phase has a subscriber, so the referee
        # hears the run from its first state however the nodes are started (ros2 launch
        # starts them all at once)
        node.create_subscription(Odometry, "odom", self._on_odom, 50)
        self._contact = node.create_subscription(
            WrenchStamped, "wrench/contact", self._on_contact, 50
        )
        self._listen = node.create_timer(0.02, self._listen_to_the_autopilot)

    def hears_the_simulator(self):
        """An odom received (sim_node repeats its state every 0.5 s while it waits), not only
        a publisher seen: a subscription can see the publisher before the publisher sends
        to it (the first CI run of this mechanism lost the first 25 ms so), and the contact
        force's publisher seen."""
        return self.t is not None and self._contact.get_publisher_count() > 0

    def _listen_to_the_autopilot(self):
        from sensor_msgs.msg import JointState
        from std_msgs.msg import String

        if self._listen is None or not self.hears_the_simulator():
            return
        self._listen.cancel()
        self._listen = None
        self.node.create_subscription(String, "landing/phase", self._on_phase, 50)
        self.node.create_subscription(JointState, "controls", self._on_controls, 50)

    def _on_odom(self, m):
        from .common import odom_to_state, stamp_seconds

        t = stamp_seconds(m)
        if self.t is not None and t <= self.t:
            return  # a repeated state (sim_node waiting in lockstep)
        self.x, self.t = odom_to_state(m), t
        self.done = self.ref.update(t, self.x) or self.done

    def _on_contact(self, m):
        if self.x is not None:
            self.ref.on_contact(m, self.x)

    def _on_phase(self, m):
        self.forced = self.forced or "forced" in m.data
        self.phase = m.data
        self.ref.phase[0] = int(landing.Phase[m.data.split(" ")[0]])

    def _on_controls(self, m):
        d = dict(zip(m.name, m.position))
        self.ref.collective = d.get("collective", self.ref.collective)

    def finished(self, duration):
        return self.done or (self.t is not None and self.t >= duration)

    def status(self):
        h = self.ref.hist["height_m"]
        hd = h[-1][0] if h else math.nan
        return f"t {self.t:6.1f} s | {self.phase:<20s} | height over the deck {hd:6.2f} m"

    def result(self):
        """(landing report, time histories)."""
        return self.ref.report(forced=self.forced), self.ref.history()


def write_outputs(out_dir, case, rep, hist, name="landing_ros", title="deck landing over ROS"):
    """landing_report.json, <name>.csv (the histories) and <name>.png in out_dir."""
    import json
    import os

    from ..analysis import plots
    from ..io.jsonable import jsonable

    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "landing_report.json"), "w", encoding="utf-8") as f:
        json.dump(jsonable(rep), f, indent=1)
    if hist is not None and len(hist["t"]):
        landing.write_history_csv(os.path.join(out_dir, f"{name}.csv"), hist)
        plots.landing_figure(
            hist,
            rep,
            os.path.join(out_dir, f"{name}.png"),
            f"{title}, sea state {case.sea_state}, wind over deck {case.wod_speed:g} m/s from "
            f"{case.wod_direction:g} deg, seed {case.seed}",
        )



def main(args=None):
    """Judge a deck landing from the topics, print its report, write it to ``out_dir`` (if
    set) and exit: 0 passed, 1 failed."""
    from .common import start_node

    def make(node):
        from ..model.vehicle import Vehicle

        case = declare_case(node)
        node.declare_parameter("out_dir", "")
        node.declare_parameter("duration", 0.0)
        vehicle = Vehicle()
        return RefereeNode(node, scenario(case, vehicle), vehicle)

    started = start_node("landing_referee", make, args)
    if isinstance(started, int):
        return started
    node, ref = started
    import rclpy

    duration = float(node.get_parameter("duration").value) or float(
        ref.sc.cfg["scenario.duration"]
    )
    try:
        while rclpy.ok() and not ref.finished(duration):
            rclpy.spin_once(node, timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    rep, hist = ref.result()
    print(landing.report_text(rep), flush=True)
    out_dir = node.get_parameter("out_dir").value
    if out_dir:
        write_outputs(out_dir, ref.sc.case, rep, hist)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0 if rep["passed"] else 1


if __name__ == "__main__":
    sys.exit(main())
