"""The deck-landing scenario over ROS topics: ship_node (the ship, its deck_pose and the wind
at the vehicle with the air-wake), sim_node (the vehicle, its sensors) and autopilot_node in
its deck-landing mode (landing.DeckLandingAutopilot reading odom, deck_relative, deck_pose,
wrench/contact and rotor_inflow).  This module holds what the nodes share: the scenario of a
landing case (the same ship, wind and start as the model-only landing.fly), each node's
parameters (what the launcher and launch/deck_landing.launch.py start), the autopilot's
inputs from the topics, what it waits for before its first command, and the judgement of
the landing from the topics (landing.TouchdownMonitor on the true motion: odom, the ship
model of the same seed, wrench/contact), which the landing referee (referee_node) runs.

The run is one lockstep (sim.lockstep): sim_node integrates from t once it holds the
autopilot's controls, ship_node's deck_pose and wind, all stamped t; each answers the odom of
t from its inputs stamped t (ship_node's wind from the vehicle's odom of t; the autopilot's
command from odom, rotor_inflow, wrench/contact and deck_pose of t and the deck_relative
sample due at t).  The referee pairs odom and wrench/contact of t with the autopilot's
landing/phase of t.  The start: the autopilot answers nothing before landing/phase has a
subscriber, and the referee subscribes to it once it has heard sim_node (which repeats its
waiting state every 0.5 s), so the report begins with the run's first state however the
nodes are started."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..scenarios import landing
from ..scenarios.scenario import sim_defaults
from ..model import frames
from ..model.slots import STATE
from ..sim.engine import FlightDeck

_POS, _VEL, _QUAT = (STATE.slice(g) for g in ("position", "velocity", "quat"))
# m: a deck_relative whose spot (own position minus the relative one) is further than this
# from the deck_pose spot is not of this deck (sim_node measures against its initial deck
# until the first deck_pose reaches it) and is ignored
DECK_AGREEMENT = 2.0


@dataclass
class Scenario:
    case: landing.LandingCase
    cfg: dict
    ship: object  # world.ship.Ship (heading north: ship heading 0 NED)
    wind: object  # world.wind.Wind of the case (mean, turbulence, air-wake)
    start: landing.Start


def scenario(case: landing.LandingCase, vehicle, cfg=None) -> Scenario:
    """The ship, wind and start of a case (the model-only landing's) for this vehicle."""
    cfg = landing.load_config(cfg)
    ev = landing.environment(case, cfg, np.zeros(1))
    return Scenario(case, cfg, ev.ship, ev.wind, landing.start_of(case, ev, cfg, vehicle.params.R))


def node_parameter_values(
    sc: Scenario, real_time_factor=1.0, lockstep=True, vehicle_config=""
) -> dict:
    """{node: {parameter: value}} of the scenario: the ship's motion and wind for ship_node;
    the start (moving with the ship, trimmed in the mean wind at the start) and the mean wind
    for sim_node, in lockstep with the autopilot's controls, ship_node's deck_pose and (with a
    wind) ship_node's wind, which overrides sim_node's wind at the vehicle with turbulence and
    the air-wake; the case for autopilot_node and landing_referee (they rebuild the same
    scenario).  ``lockstep=False``: every node free-running (hardware in the loop; the
    outcome then depends on the machine's load).  ``vehicle_config`` (the file the scenario's
    vehicle was loaded from; empty: config/vehicle.yaml) goes to every node that builds a
    Vehicle: sim_node, autopilot_node and landing_referee."""
    c, wind = sc.case, sc.wind
    wind_from = frames.enu_yaw_from_ned_heading(wind.mean.direction_from)
    wind_from = float((wind_from + math.pi) % (2 * math.pi) - math.pi)
    # ship_node publishes the wind at the vehicle (and takes part with it) when it has one
    wind_on = float(wind.mean.speed_ref) > 0.0 or c.turbulence != "none"
    rate = float(sim_defaults()["rate_hz"])  # sim_node's integration rate (its samples' grid)
    case = {
        "landing.sea_state": int(c.sea_state),
        "landing.wod_speed": float(c.wod_speed),
        "landing.wod_direction": float(c.wod_direction),
        "landing.seed": int(c.seed),
    }
    if c.start_offset is not None:  # (else each node's: approach.start_offset)
        case.update(
            {f"landing.start_{k}": float(v) for k, v in zip(START_KEYS, c.start_offset)}
        )
    # (none when empty: each node's default is the packaged file)
    vehicle = {"vehicle_config": str(vehicle_config)} if vehicle_config else {}
    return {
        "ship_node": {
            **ship_parameters(sc, lockstep),
            "wind.speed": float(wind.mean.speed_ref),
            "wind.direction_from": wind_from,
            "wind.turbulence": c.turbulence,
            "wind.airwake": c.airwake == "builtin",
            "wind.seed": int(c.seed),
        },
        "sim_node": {
            "real_time_factor": float(real_time_factor),
            **start_parameters(sc),
            "wind.speed": float(wind.mean.speed_ref),
            "wind.direction_from": wind_from,
            "wind.turbulence": "none",
            "sensors.seed": int(c.seed),
            # the state answered at the model-only landing's autopilot rate (landing.yaml)
            "publish_rate_hz": float(sc.cfg["scenario.control_rate"]),
            "lockstep": bool(lockstep),
            "lockstep_inputs": "controls,deck_pose" + (",wind" if wind_on else ""),
            "command_timeout": 0.0,
            **vehicle,
        },
        "autopilot_node": {
            "scenario": "deck-landing",
            "landing.wait_for_referee": True,
            "lockstep": bool(lockstep),
            "rate_hz": rate,
            **case,
            **vehicle,
        },
        "landing_referee": {**case, "lockstep": bool(lockstep), **vehicle},
    }


START_KEYS = ("aft", "right", "up")  # landing.start_*: LandingCase.start_offset's (m)


def start_argument_specs(defaults=None):
    """The launch files' start arguments, (name, default, description) each: start_aft,
    start_right, start_up, the start in m from the landing spot (LandingCase.start_offset);
    empty: approach.start_offset of config/landing.yaml (``defaults``: {aft, right, up:
    default string}, each empty when not given)."""
    what = {"aft": "aft of", "right": "to starboard of", "up": "above"}
    defaults = defaults or {}
    return [
        (
            f"start_{k}",
            str(defaults.get(k, "")),
            f"m {what[k]} the landing spot at the start (empty: approach.start_offset of "
            "config/landing.yaml; start_up 0: resting on the spot)",
        )
        for k in START_KEYS
    ]


def start_offset_argument(aft, right, up, cfg=None):
    """LandingCase.start_offset of the launch files' start arguments (strings; empty ones
    are config/landing.yaml's approach.start_offset); None when all are empty; a
    ValueError naming the argument that is not a finite number."""
    given = {"aft": aft, "right": right, "up": up}
    if not any(str(v).strip() for v in given.values()):
        return None
    default = landing.load_config(cfg)["approach.start_offset"]
    off = []
    for (k, v), d in zip(given.items(), default):
        try:
            x = float(v) if str(v).strip() else float(d)
        except ValueError:
            raise ValueError(f"start_{k} must be a number (m), got {v!r}") from None
        if not math.isfinite(x):
            raise ValueError(f"start_{k} must be finite, got {v!r}")
        off.append(x)
    if off[2] < 0.0:
        raise ValueError(f"start_up must be >= 0 m (0: on the spot), got {up!r}")
    return tuple(off)


def start_parameters(sc: Scenario) -> dict:
    """sim_node's start on the scenario's ship (the deck-landing scenario's rule,
    landing.start_of: ``start_offset`` (aft, right, up) m from the landing spot, moving with
    the ship, trimmed there in the air) and the flight deck's edges (landing.fly_batch's:
    the aft edge and the sides from config/ship.yaml; no forward edge, the hangar's face is
    not one) with the sea beyond them.  Up 0 is a start resting on the spot (initial.mode
    deck: sim_node gives the vehicle the deck's velocity at its first pose).  What the
    deck-landing nodes and launch/sim.launch.py ship:=true give sim_node."""
    st = sc.start
    deck_up = float(-st.spot_mean_ned[2])
    deck = FlightDeck.of_ship(sc.ship, landing.SEA_HEIGHT)
    height = float(-st.position_ned[2]) - deck_up
    on_deck = height <= 0.0
    return {
        "initial.mode": "deck" if on_deck else "air",
        "initial.x": float(st.position_ned[1]),
        "initial.y": float(st.position_ned[0]),
        "initial.heading": float(frames.enu_yaw_from_ned_heading(sc.ship.heading)),
        "initial.speed": 0.0 if on_deck else float(np.linalg.norm(st.ship_velocity)),
        # (unused on the deck; sim_node's default there)
        "initial.h_over_r": 5.4545 if on_deck else height / st.R,
        "initial.deck_height": deck_up,
        "deck.aft_length": deck.aft,
        "deck.fore_length": 0.0,
        "deck.half_width": deck.half_width,
        "deck.beyond_height": deck.sea_height,
    }


def ship_parameters(sc: Scenario, lockstep=True) -> dict:
    """ship_node's parameters of the scenario's ship (its sea, speed, heading, waves, seed)
    without the wind: what launch/sim.launch.py ship:=true starts it with, so that the ship
    sim_node starts on is the one ship_node moves."""
    c, ship = sc.case, sc.ship
    return {
        "sea_state": int(c.sea_state),
        "speed": float(ship.speed),
        "heading": float(frames.enu_yaw_from_ned_heading(ship.heading)),
        "wave_from_relative": math.radians(float(sc.cfg["ship.wave_from_relative"])),
        "seed": int(c.seed),
        "lockstep": bool(lockstep),
    }


def ros_args(values: dict) -> list:
    """``-p name:=value`` ROS arguments of a {parameter: value} dict (floats with their repr,
    so that an integral float stays a double)."""

    def arg(k, v):
        if isinstance(v, bool):
            v = "true" if v else "false"
        return ["-p", f"{k}:={v!r}" if isinstance(v, float) else f"{k}:={v}"]

    return [a for k, v in values.items() for a in arg(k, v)]


def node_parameters(sc: Scenario, real_time_factor=1.0, lockstep=True, vehicle_config="") -> dict:
    """{node: [ros args]} of node_parameter_values."""
    values = node_parameter_values(sc, real_time_factor, lockstep, vehicle_config)
    return {name: ros_args(v) for name, v in values.items()}


def launch_nodes(
    case: landing.LandingCase,
    real_time_factor=1.0,
    out_dir="",
    sim_yaml="",
    lockstep=True,
    vehicle_config="",
    duration=0.0,
):
    """What launch/deck_landing.launch.py starts: a list of {executable, name, parameters}
    (parameters as launch_ros takes them: a parameter file's path, then a dict), the
    referee last (the launch ends when it exits, after ``duration`` s of sim time at the
    latest; 0: the scenario's); the vehicle of ``vehicle_config`` (empty:
    config/vehicle.yaml; a ValueError of one line naming a file that cannot be used)."""
    from .common import load_vehicle

    sc = scenario(case, load_vehicle(vehicle_config))
    values = node_parameter_values(sc, real_time_factor, lockstep, vehicle_config)
    sim_params = ([sim_yaml] if sim_yaml else []) + [values["sim_node"]]
    return [
        {"executable": "ship_node", "parameters": [{"use_sim_time": True, **values["ship_node"]}]},
        {"executable": "sim_node", "parameters": sim_params},
        {"executable": "autopilot_node", "parameters": [values["autopilot_node"]]},
        {
            "executable": "landing_referee",
            "parameters": [
                {
                    **values["landing_referee"],
                    "out_dir": str(out_dir),
                    "duration": float(duration),
                }
            ],
        },
    ]


def deck_from_pose(msg):
    """(spot NED, deck frame -> NED quaternion (ship FRD axes), stamp s) of a deck_pose
    (ENU, deck FLU axes with z the normal up)."""
    from .common import stamp_seconds

    p, o = msg.pose.position, msg.pose.orientation
    q = frames.quat_enu_flu_to_ned_frd([o.w, o.x, o.y, o.z])
    return frames.enu_to_ned([p.x, p.y, p.z]), np.asarray(q, dtype=float), stamp_seconds(msg)


def contact_normal_force(msg, x, deck_quat):
    """The deck's normal force on the vehicle (N, >= 0) of a wrench/contact message (body
    FLU), with x the vehicle's state and deck_quat the deck frame -> NED quaternion: what the
    model's contact_normal_force is, less the friction."""
    f = msg.wrench.force
    F = frames.quat_to_dcm(x[_QUAT]) @ frames.flu_to_frd([f.x, f.y, f.z])
    n = frames.quat_to_dcm(deck_quat)[:, 2]  # into the deck
    return max(0.0, -float(np.dot(F, n)))


def relative_from_pose(msg):
    """Vehicle position in the deck frame, FRD (x forward, y starboard, z down), of a
    deck_relative PoseStamped (deck FLU)."""
    p = msg.pose.position
    return np.asarray(frames.flu_to_frd([p.x, p.y, p.z]), dtype=float)


class TopicAutopilot:
    """landing.DeckLandingAutopilot of one vehicle fed from the topics."""

    def __init__(self, vehicle, sc: Scenario):
        self.sc = sc
        reg = landing.regulator(vehicle, sc.start.condition, sc.cfg)
        self.ap = landing.DeckLandingAutopilot(
            vehicle, [reg], [sc.ship.heading], [sc.start.rel], sc.cfg
        )
        self.W = vehicle.params.values["mass.weight"]
        self.deck = None  # (spot NED, quat, stamp) of the last deck_pose
        self.deck_velocity = np.zeros(3)
        self.rel = None  # deck-frame FRD position of the last deck_relative
        self.contact = 0.0  # normal contact force, N
        self.h_over_r = math.nan

    def on_deck(self, msg):
        p, q, t = deck_from_pose(msg)
        if self.deck is not None and t > self.deck[2]:
            self.deck_velocity = (p - self.deck[0]) / (t - self.deck[2])
        self.deck = (p, q, t)

    def on_relative(self, msg, x):
        """A deck_relative, if it agrees with deck_pose about where the spot is (x: the
        vehicle's latest state); one of another deck (sim_node's initial deck, before its
        first deck_pose) is ignored.  Returns whether it was taken."""
        if self.deck is None or x is None:
            return False
        rel = relative_from_pose(msg)
        p, q, t = self.deck
        spot = x[_POS] - frames.quat_to_dcm(q) @ rel
        if np.linalg.norm(spot - p) > DECK_AGREEMENT:
            return False
        self.rel = rel
        return True

    def on_contact(self, msg, x):
        q = self.deck[1] if self.deck is not None else np.array([1.0, 0.0, 0.0, 0.0])
        self.contact = contact_normal_force(msg, x, q)

    def ready(self):
        return self.deck is not None and self.rel is not None

    def command(self, t, x):
        q = self.deck[1]
        C = frames.quat_to_dcm(q)
        rel_ned = C @ self.rel
        tilt = float(frames.tilt_from_dcm(C))
        yaw = frames.euler_from_quat(*q)[2]  # the deck's heading psi
        wow = self.contact > self.sc.cfg["touchdown.weight_on_wheels"] * self.W
        hr = self.h_over_r if math.isfinite(self.h_over_r) else math.nan
        U = self.ap.command(
            t,
            x[None],
            rel_ned[None],
            self.deck_velocity[None],
            np.array([tilt]),
            np.array([yaw]),
            np.array([wow]),
            np.array([hr]),
        )
        return U[0], int(self.ap.phase[0])


# A run's messages held for a listener that joins late or falls behind: about 100 s of
# states at the deck landing's 100 Hz (a few hundred bytes each).
HISTORY_DEPTH = 10000


def phase_qos():
    """landing/phase's QoS, on the autopilot's publisher and the referee's subscription:
    reliable, transient local, HISTORY_DEPTH deep.  The autopilot answers the first state as
    soon as it sees the referee's subscription, which can be before the referee's side has
    matched the publisher; a volatile ten-deep topic then lost the phases of the first states
    (a CI run's referee report began at t = 0.24 s).  Transient local, the referee receives
    every phase published since the start once it matches."""
    import rclpy.qos as qos

    return qos.QoSProfile(
        depth=HISTORY_DEPTH,
        reliability=qos.ReliabilityPolicy.RELIABLE,
        durability=qos.DurabilityPolicy.TRANSIENT_LOCAL,
    )


def phase_message(t_ns, name, phase, forced, u):
    """landing/phase: a diagnostic_msgs/DiagnosticArray stamped t_ns (the state it answers)
    whose one status says the procedure's phase (message: its name, "(forced)" added when the
    touchdown was forced; values: phase (landing.Phase number), forced, collective (rad))."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    from ..model.params import CONTROL_NAMES
    from .common import ns_to_stamp

    m = DiagnosticArray()
    m.header.stamp.sec, m.header.stamp.nanosec = ns_to_stamp(t_ns)
    st = DiagnosticStatus(
        name="landing", hardware_id="shroudfan_sim", message=name,
        level=DiagnosticStatus.WARN if forced else DiagnosticStatus.OK,
    )
    collective = float(u[CONTROL_NAMES.index("collective")])
    st.values = [
        KeyValue(key="phase", value=str(int(phase))),
        KeyValue(key="forced", value="true" if forced else "false"),
        KeyValue(key="collective", value=repr(collective)),
    ]
    m.status = [st]
    return m


def phase_of_message(m):
    """(phase number, name, forced, collective rad) of a landing/phase message."""
    st = m.status[0]
    v = {k.key: k.value for k in st.values}
    return int(v["phase"]), st.message, v.get("forced") == "true", float(v["collective"])


class Referee:
    """The landing report of a run over the topics: TouchdownMonitor on the vehicle's odom,
    the ship model of the scenario (the same motion ship_node publishes) and wrench/contact;
    the autopilot's phase from landing/phase."""

    def __init__(self, vehicle, sc: Scenario, record=True):
        self.sc = sc
        self.mon = landing.TouchdownMonitor(vehicle, 1, sc.cfg)
        self.phase = np.array([int(landing.Phase.approach)])
        self.contact = 0.0
        self.collective = math.nan
        self.deck_quat = sc.ship.spot(0.0).quat  # deck frame -> NED at the last odom
        self.hist = {k: [] for k in landing.HISTORY} if record else None
        self.deck = FlightDeck.of_ship(sc.ship, landing.SEA_HEIGHT)  # as fly_batch's

    def on_contact(self, msg, x):
        self.contact = contact_normal_force(msg, x, self.deck_quat)

    def update(self, t, x):
        """One odom sample at sim time t (s)."""
        spot = self.sc.ship.spot(t)
        self.deck_quat = spot.quat
        C = frames.quat_to_dcm(spot.quat)
        X = x[None]
        over = self.deck.over(x[_POS][None], spot.position[None], C[None])
        r_d, v_d, Crel, gear_h = self.mon.update(
            t,
            X,
            spot.position[None],
            spot.velocity[None],
            spot.omega_ned[None],
            C[None],
            np.array([self.contact]),
            np.ones(1, dtype=bool),
            self.phase,
            over,
        )
        if self.hist is not None:
            landing.record_history(
                self.hist,
                t,
                r_d,
                v_d,
                Crel,
                gear_h,
                self.phase,
                np.array([self.collective]),
                np.array([self.contact]),
                spot.position[None],
            )
        return bool(self.mon.done[0] or self.mon.ditched[0])

    def report(self, forced=False):
        rep = self.mon.report(0, forced=forced)
        rep["inputs"] = self.sc.case.inputs()
        return rep

    def history(self):
        """The time histories (None when not recorded, or before the first odom: a run
        whose nodes did not start)."""
        if self.hist is None or not self.hist["t"]:
            return None
        return landing.history_of(self.hist, 0)


def declare_vehicle(node):
    """The vehicle_config parameter (sim_node's: its description, read-only) -> the Vehicle
    (common.load_vehicle: a ValueError of one line naming a file that cannot be used)."""
    from .common import load_vehicle
    from .parameters import declare, spec_problem
    from .sim_parameters import PARAMETERS

    specs = {"vehicle_config": PARAMETERS["vehicle_config"]}
    g = declare(
        node, specs, {"vehicle_config": ""}, lambda n, v, _: spec_problem(n, specs[n], v)
    )
    return load_vehicle(g["vehicle_config"])


def declare_case(node):
    """The landing.* parameters (sea_state, wod_speed, wod_direction, seed; start_aft,
    start_right, start_up: the start offset from the spot, m, all nan for
    approach.start_offset of config/landing.yaml) -> LandingCase."""
    node.declare_parameter("landing.sea_state", 4)
    node.declare_parameter("landing.wod_speed", 15.0)
    node.declare_parameter("landing.wod_direction", 30.0)
    node.declare_parameter("landing.seed", 0)
    for k in START_KEYS:
        node.declare_parameter(f"landing.start_{k}", math.nan)

    def get(k):
        return node.get_parameter(f"landing.{k}").value

    off = tuple(float(get(f"start_{k}")) for k in START_KEYS)
    return landing.LandingCase(
        sea_state=int(get("sea_state")),
        wod_speed=float(get("wod_speed")),
        wod_direction=float(get("wod_direction")),
        seed=int(get("seed")),
        start_offset=off if all(math.isfinite(v) for v in off) else None,
    )
