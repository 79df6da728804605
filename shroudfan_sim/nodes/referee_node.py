"""landing_referee: the landing report of a deck landing over ROS, judged from the topics
(odom, wrench/contact, landing/phase) by deck_landing.Referee against the ship model of the
same case; printed, written to ``out_dir`` (landing_report.json, landing_ros.csv,
landing_ros.png) and given as the exit code: 0 passed, 1 failed (what
launch/deck_landing.launch.py waits for).

Each state is judged from the messages stamped with it: odom and wrench/contact of t and the
autopilot's landing/phase answering t (its phase and collective), paired by stamp
(sim.lockstep.Answerer; ``lockstep:=false``: the newest of each).  The start of the run: the
referee subscribes to landing/phase only once it has received sim_node's first state and its
contact force; the autopilot (landing.wait_for_referee) answers no state, so a lockstep
sim_node does not move, before landing/phase has a subscriber.  So the report begins with the
run's first state however the nodes are started.  The vehicle is that of ``vehicle_config``
(sim_node's parameter: empty, the packaged config/vehicle.yaml)."""

from __future__ import annotations

import math
import sys

from ..scenarios import landing
from ..sim.lockstep import NS, Answerer, same_stamp
from .deck_landing import (
    HISTORY_DEPTH,
    Referee,
    Scenario,
    declare_case,
    declare_vehicle,
    phase_of_message,
    phase_qos,
    scenario,
)


class RefereeNode:
    """The referee on a node: its subscriptions (odom, wrench/contact, landing/phase) feed a
    Referee, one state at a time in the order of the states; ``finished(duration)`` once the
    landing is judged (settled on the deck, or ditched) or ``duration`` s of sim time have
    gone by."""

    def __init__(self, node, sc: Scenario, vehicle, lockstep=True):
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
        self.pairing = Answerer(
            {"wrench/contact": same_stamp, "landing/phase": same_stamp},
            self._judge,
            lambda _: None,
            lockstep=lockstep,
            depth=HISTORY_DEPTH,  # a referee behind the run keeps every state it has not judged
        )
        # the simulator's topics first; the autopilot's only once they are heard (see the
        # module's text)
        # deep queues: a referee that falls behind the run loses none of its states
        depth = HISTORY_DEPTH
        node.create_subscription(Odometry, "odom", lambda m: self._put("odom", m), depth)
        node.create_subscription(
            WrenchStamped, "wrench/contact", lambda m: self._put("wrench/contact", m), depth
        )
        self.listening = False

    def _put(self, topic, m):
        from .common import header_ns

        self.pairing.put(topic, header_ns(m), m)
        if not self.listening and self.hears_the_simulator():
            from diagnostic_msgs.msg import DiagnosticArray

            self.listening = True
            self.node.create_subscription(
                DiagnosticArray,
                "landing/phase",
                lambda m: self._put("landing/phase", m),
                phase_qos(),
            )

    def hears_the_simulator(self):
        """A state and its contact force received (sim_node repeats its state every 0.5 s
        while it waits), not only a publisher seen: a subscription can see the publisher
        before the publisher sends to it (the first CI run of this mechanism lost the first
        25 ms so)."""
        p = self.pairing.pending()
        return p is not None and "wrench/contact" not in p[1]

    def _judge(self, t_ns, odom, got):
        from .common import odom_to_state

        self.x, self.t = odom_to_state(odom), t_ns / NS
        if got["wrench/contact"] is not None:
            self.ref.on_contact(got["wrench/contact"], self.x)
        # the state of t is judged with the phase flown into it, the autopilot's answer to the
        # state before (as the model-only landing's monitor, which judges a control step's
        # states with the phase commanded at its start): the answer to t has already seen
        # t's contact (an early contact was judged as in the touchdown phase so)
        self.done = self.ref.update(self.t, self.x) or self.done
        if got["landing/phase"] is not None:
            phase, name, forced, collective = phase_of_message(got["landing/phase"])
            self.forced = self.forced or forced
            self.phase = name
            self.ref.phase[0] = phase
            self.ref.collective = collective
        return None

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
        case = declare_case(node)
        vehicle = declare_vehicle(node)
        node.declare_parameter("out_dir", "")
        node.declare_parameter("duration", 0.0)
        node.declare_parameter("lockstep", True)
        lockstep = bool(node.get_parameter("lockstep").value)
        return RefereeNode(node, scenario(case, vehicle), vehicle, lockstep)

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
