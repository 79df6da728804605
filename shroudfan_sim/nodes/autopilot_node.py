"""autopilot_node: an example autopilot over the topics, with a status line.

scenario:=default (the reference LQR of shroudfan_sim.control.autopilot flying the demo scenario):
  sub odom (nav_msgs/Odometry), rotor_inflow (sensor_msgs/JointState);
  pub controls (sensor_msgs/JointState).
scenario:=deck-landing (landing.DeckLandingAutopilot of the case landing.sea_state,
landing.wod_speed, landing.wod_direction, landing.seed: approach, station over the spot,
low hover tracking the deck, touchdown on a quiescent deck):
  sub odom, rotor_inflow, deck_relative (geometry_msgs/PoseStamped, deck frame), deck_pose
  (geometry_msgs/PoseStamped: the deck's attitude and, from successive poses, its velocity),
  wrench/contact (geometry_msgs/WrenchStamped: weight on wheels);
  pub controls (one per odom message: sim_node runs in lockstep; none until deck_pose,
  deck_relative and wrench/contact have publishers, so that a lockstep simulation does not
  run ahead of a late-discovered input; then the trim until the first deck_pose and a
  deck_relative that agrees with it, at full speed for deck_landing.TRIM_HOLD s of sim
  time, then only for the states sim_node repeats while it waits: deck_landing.StartGate),
  landing/phase (std_msgs/String: the procedure's phase, "(forced)" when the touchdown was
  forced without a quiescent deck).
Its clock is the simulator's /clock (use_sim_time is set).
"""

from __future__ import annotations

import math
import sys

import numpy as np

from ..scenarios import scenario
from ..control.autopilot import HoverLQR
from ..model.frames import euler_from_quat
from ..model.params import CONTROL_NAMES
from ..model.slots import STATE
from .common import load_vehicle, odom_to_state, spin_until_shutdown, stamp_seconds, start_node

SCENARIOS = ("default", "deck-landing")


def main(args=None):
    from nav_msgs.msg import Odometry
    from rclpy.parameter import Parameter
    from sensor_msgs.msg import JointState

    def sim_time(node):
        node.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, True)])

    def make(node):
        node.declare_parameter("vehicle_config", "")
        node.declare_parameter("rate_hz", 100.0)
        node.declare_parameter("status_period_s", 1.0)
        node.declare_parameter("scenario", "default")
        which = node.get_parameter("scenario").value
        if which not in SCENARIOS:
            raise ValueError(
                f"parameter 'scenario' must be one of {', '.join(SCENARIOS)}, got {which!r}"
            )
        return which, load_vehicle(node.get_parameter("vehicle_config").value)

    started = start_node("autopilot_node", make, args, before=sim_time)
    if isinstance(started, int):
        return started
    node, (which, veh) = started
    pub = node.create_publisher(JointState, "controls", 10)
    state = {"x": None, "t0": None, "hr": None, "last_status": -1e9, "stamp": 0.0}

    def on_odom(m):
        state["x"] = odom_to_state(m)
        state["stamp"] = stamp_seconds(m)
        if state["t0"] is None:
            state["t0"] = state["stamp"]
        if state.get("on_odom") is not None:
            state["on_odom"]()

    def on_inflow(m):
        d = dict(zip(m.name, m.position))
        state["hr"] = d.get("h_over_r")

    node.create_subscription(Odometry, "odom", on_odom, 10)
    node.create_subscription(JointState, "rotor_inflow", on_inflow, 10)

    def publish(u):
        js = JointState()
        js.header.stamp = node.get_clock().now().to_msg()
        js.name = list(CONTROL_NAMES)
        js.position = [float(v) for v in u]
        pub.publish(js)

    if which == "deck-landing":
        # one command per odom: with sim_node in lockstep the simulation waits for it
        state["on_odom"] = _deck_landing(node, veh, state, publish)
    else:
        ap = HoverLQR(veh)
        start = scenario.Start.from_defaults(veh.params.R)  # sim_node's default start

        def tick():
            x = state["x"]
            if x is None:
                return
            t = state["stamp"] - state["t0"]
            tgt, yaw = scenario.setpoint(t, start)
            publish(ap.command(x, tgt, yaw, state["hr"]))
            _status(node, state, t, x)

        node.create_timer(1.0 / node.get_parameter("rate_hz").value, tick)
    return spin_until_shutdown(node)


def _status(node, state, t, x, extra=""):
    if t - state["last_status"] < node.get_parameter("status_period_s").value:
        return
    state["last_status"] = t
    phi, th, psi = euler_from_quat(*x[STATE.slice("quat")])
    hr = state["hr"] if state["hr"] is not None else math.nan
    print(
        f"[autopilot] t {t:5.1f} s  north {x[STATE.I.position_n]:6.2f} m  "
        f"height {-x[STATE.I.position_d]:6.2f} m  h/R {hr:6.2f}  "
        f"roll {math.degrees(phi):+5.1f} pitch {math.degrees(th):+5.1f} "
        f"yaw {math.degrees(psi):+6.1f} deg  "
        f"speed {np.linalg.norm(x[STATE.slice('velocity')]):5.2f} m/s{extra}",
        flush=True,
    )


def _deck_landing(node, veh, state, publish):
    from geometry_msgs.msg import PoseStamped, WrenchStamped
    from std_msgs.msg import String

    from ..scenarios import landing
    from . import deck_landing as dl

    sc = dl.scenario(dl.declare_case(node), veh)
    pilot = dl.TopicAutopilot(veh, sc)
    pub_phase = node.create_publisher(String, "landing/phase", 10)
    # a landing referee (it listens to landing/phase once it hears the simulator) is waited
    # for too, so that it judges the run from its first state
    node.declare_parameter("landing.wait_for_referee", False)
    listened = (
        {"landing/phase": pub_phase}
        if node.get_parameter("landing.wait_for_referee").value
        else {}
    )

    def on_contact(m):
        if state["x"] is not None:
            pilot.on_contact(m, state["x"])

    inputs = {
        "deck_pose": node.create_subscription(PoseStamped, "deck_pose", pilot.on_deck, 10),
        "deck_relative": node.create_subscription(
            PoseStamped, "deck_relative", lambda m: pilot.on_relative(m, state["x"]), 10
        ),
        "wrench/contact": node.create_subscription(
            WrenchStamped, "wrench/contact", on_contact, 10
        ),
    }
    gate = dl.StartGate(node.get_logger(), inputs, listened)

    def tick():
        x = state["x"]
        if not pilot.ready():  # no deck yet (the start: deck_landing.StartGate)
            if gate.trim_now(state["stamp"], state["t0"]):
                publish(pilot.ap.gains.u_trim[0])
            return
        pilot.h_over_r = state["hr"] if state["hr"] is not None else math.nan
        u, phase = pilot.command(state["stamp"], x)
        publish(u)
        name = landing.Phase(phase).name + (" (forced)" if pilot.ap.forced[0] else "")
        pub_phase.publish(String(data=name))
        _status(node, state, state["stamp"] - state["t0"], x, f"  {name}")

    return tick


if __name__ == "__main__":
    sys.exit(main())
