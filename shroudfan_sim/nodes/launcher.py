"""Start sim_node, trim_node and the example autopilot as processes, and print a status
line (height, h/R, attitude, speed, real-time factor) from the simulator's topics.  The
pip-only counterpart of launch/sim.launch.py.

``duration`` is sim time: the run ends when odom's stamp reaches it (so the kernels compiling
on a fresh machine do not eat into the scenario), or after a generous wall-clock limit.  The
nodes are children in their own process group that receive SIGTERM when the launcher dies,
whatever kills it (PR_SET_PDEATHSIG); SIGINT/SIGTERM of the launcher end the run cleanly."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time


# s of wall time the launcher waits for the first sim time, and for sim time to move on again,
# before it gives a run up (exit code 3; ``--wall-limit`` sets a limit on the whole run too):
# a lockstep run slowed by a busy machine goes on to its end however long it takes
FIRST_SIM_TIME = 180.0
STALL = 120.0


def _node_cmd(module, *ros_args):
    """A node as ``python -P -m``: -P keeps the working directory off sys.path, so that the
    node imports the same package as the launcher (node_env puts the launcher's first on
    PYTHONPATH) and finds the kernels compiled for its files in numba's cache (a source tree in
    the working directory is another set of files: its kernels compiled again, 4 minutes
    beside three CPU hogs on a fresh machine)."""
    cmd = [sys.executable, "-P", "-m", f"shroudfan_sim.nodes.{module}"]
    if ros_args:
        cmd += ["--ros-args", *ros_args]
    return cmd


def _sim_args(extra, record_bag=""):
    """sim_node's ROS arguments: the packaged sim.yaml, then ``extra`` (and the bag)."""
    from ..model.params import ParameterError, config_file

    try:
        share = config_file("sim.yaml")
    except ParameterError:
        share = ""
    args = list(extra)
    if record_bag:
        args += ["-p", f"record_bag:={record_bag}"]
    if os.path.isfile(share):
        args = ["--params-file", share] + args
    return args


def node_env():
    """The nodes' environment: the launcher's, with the directory holding the launcher's own
    package first on PYTHONPATH, so that a node (``python -P -m``, the working directory off
    its path) imports the package the launcher runs from.  Without it a launcher run from
    a source tree (``python -m shroudfan_sim.cli.main ros``) started the installed copy's
    nodes, another version (the landing over ROS then flew an older gear than its referee
    judged), or none at all."""
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    path = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    return dict(os.environ, PYTHONPATH=os.pathsep.join([root] + [p for p in path if p != root]))


def _spawn(cmd):
    """A node as a child (of node_env) that gets SIGTERM when the launcher dies."""
    from .common import parent_death_preexec

    return subprocess.Popen(cmd, env=node_env(), preexec_fn=parent_death_preexec())


def _start(cmds):
    """The nodes as children (_spawn), and the stop event set by the launcher's
    SIGINT/SIGTERM."""
    from .common import StopEvent, install_stop_handlers

    stop = StopEvent()
    install_stop_handlers(stop)
    return [_spawn(c) for c in cmds], stop


def _supervise(procs, node, stop, wall_limit, tick, out):
    """Spin the launcher's node until ``tick()`` says the run is over, a node exits early
    (exit code 1), the run is given up (exit code 3, saying why: no sim time FIRST_SIM_TIME
    s after the start, sim time stuck for STALL s, or ``wall_limit`` s passed: None for no
    limit on the whole run) or a stop signal comes; then end the node and the children
    (SIGTERM, SIGKILL after 10 s).  Returns the exit code."""
    import rclpy
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock

    from .common import stamp_seconds

    stalled_s = 2.0  # s of wall time without sim time moving on: stuck, not slow
    # sim time as the simulator gives it (/clock, odom's stamps): the latest, and the wall
    # time it last moved on
    sim = {"t": None, "moved": None}

    def heard(stamp):
        t = stamp_seconds(stamp)
        if sim["t"] is None or t > sim["t"]:
            sim["t"], sim["moved"] = t, time.monotonic()

    def why(now):
        """The reason to give the run up now, or None."""
        limit = wall_limit if wall_limit is not None else math.inf
        waited = min(now - t0, limit)  # (said as the limit when the limit ends it)
        if sim["t"] is None:
            if now - t0 <= min(limit, FIRST_SIM_TIME):
                return None
            return (
                f"no sim time after {waited:.0f} s of wall time: kernels still compiling? "
                "(run `make setup` or `shroudfan-sim warm` first) or sim_node not started"
            )
        stuck = now - sim["moved"]
        if now - t0 <= limit and stuck <= STALL:
            return None
        if stuck >= stalled_s:
            return (
                f"sim time stuck at {sim['t']:.2f} s for {stuck:.0f} s of wall "
                f"time (stopped after {waited:.0f} s): sim_node paused or diverged, or in "
                "lockstep waiting for an input nobody sends (see /diagnostics)"
            )
        return (
            f"stopped after {waited:.0f} s of wall time at sim time {sim['t']:.2f} s: sim "
            "time still moving on, too slowly for the wall-clock limit (a larger --wall-limit)"
        )

    node.create_subscription(Clock, "/clock", lambda m: heard(m.clock), 10)
    node.create_subscription(Odometry, "odom", lambda m: heard(m.header.stamp), 10)
    t0 = time.monotonic()
    rc = 0
    try:
        while not stop.is_set():
            reason = why(time.monotonic())
            if reason:
                out(reason)
                rc = 3
                break
            rclpy.spin_once(node, timeout_sec=0.05)
            if any(p.poll() is not None for p in procs):
                out("a node exited early")
                rc = 1
                break
            if tick():
                break
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        for p in procs:
            if p.poll() is None:
                p.terminate()
        for p in procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
    return rc


def default_commands(
    duration=42.0,
    real_time_factor=1.0,
    autopilot=True,
    record_bag="",
    lockstep=True,
    vehicle_config="",
):
    """The default scenario's node commands: sim_node (in lockstep with the autopilot's
    controls unless ``lockstep`` is false, or without an autopilot), trim_node and (with
    ``autopilot``) autopilot_node, each with ``vehicle_config`` (empty: config/vehicle.yaml)."""
    from .deck_landing import ros_args

    lockstep = bool(lockstep and autopilot)  # (without an autopilot nobody answers)
    vehicle = {"vehicle_config": str(vehicle_config)} if vehicle_config else {}
    sim_args = ros_args(
        {
            "real_time_factor": float(real_time_factor),
            "lockstep": lockstep,
            "lockstep_inputs": "controls",
            "end_time": float(duration),
            **vehicle,
        }
    )
    cmds = [
        _node_cmd("sim_node", *_sim_args(sim_args, record_bag)),
        _node_cmd("trim_node", *ros_args({"use_sim_time": True, **vehicle})),
    ]
    if autopilot:
        cmds.append(
            _node_cmd(
                "autopilot_node",
                *ros_args({"status_period_s": 1e9, "lockstep": lockstep, **vehicle}),
            )
        )
    return cmds


def ship_case(sea_state=4, seed=0, start_offset=None, cfg=None):
    """The deck-landing case of a flight from a ship in calm air (launch/sim.launch.py
    ship:=true): the ship of the sea state and seed, the wind over the deck the ship's own
    speed from the bow (no true wind, as sim.launch.py's nodes have none), no turbulence
    or air-wake, the start ``start_offset`` (aft, right, up) m from the landing spot."""
    from ..scenarios import landing

    cfg = landing.load_config(cfg)
    return landing.LandingCase(
        sea_state=int(sea_state),
        wod_speed=float(cfg["ship.speed"]),
        wod_direction=0.0,
        seed=int(seed),
        start_offset=None if start_offset is None else tuple(float(v) for v in start_offset),
        turbulence="none",
        airwake="none",
    )


def sim_launch_nodes(
    sim_yaml="",
    autopilot=True,
    ship=False,
    real_time_factor=1.0,
    lockstep=True,
    vehicle_config="",
    sea_state=4,
    seed=0,
    start_offset=(0.0, 0.0, 3.0),
):
    """What launch/sim.launch.py starts: [{executable, parameters}] (parameters as
    launch_ros takes them: a parameter file's path, then dicts): sim_node, trim_node, with
    ``autopilot`` autopilot_node and with ``ship`` ship_node.  With ``ship`` the flight is
    the deck-landing scenario's from ship_case (deck_landing.start_parameters: sim_node
    starts ``start_offset`` (aft, right, up) m from the landing spot, moving with the ship,
    up 0 resting on it, with the flight deck's edges of config/ship.yaml and the sea
    beyond; ship_node moves that ship, deck_landing.ship_parameters), and the autopilot is
    the deck-landing one (station over the spot, then the landing); without, sim_node
    starts from config/sim.yaml's initial.* and the example autopilot flies the default
    course.  ``vehicle_config`` goes to every node that builds a Vehicle (empty: none, each
    node's default config/vehicle.yaml; a ValueError naming a file that cannot be used)."""
    from . import deck_landing as dl
    from .common import load_vehicle

    vehicle = {"vehicle_config": str(vehicle_config)} if vehicle_config else {}
    sim = {
        "real_time_factor": float(real_time_factor),
        "lockstep": bool(lockstep),
        "lockstep_inputs": "controls,deck_pose" if ship else "controls",
        **vehicle,
    }
    nodes = []
    pilot = {"lockstep": bool(lockstep), **vehicle}
    if ship:
        sc = dl.scenario(ship_case(sea_state, seed, start_offset), load_vehicle(vehicle_config))
        sim.update(dl.start_parameters(sc))
        values = dl.node_parameter_values(sc, real_time_factor, lockstep, vehicle_config)
        # the deck-landing autopilot of the same scenario, with no referee to wait for
        pilot = {**values["autopilot_node"], "landing.wait_for_referee": False}
        nodes.append(
            {
                "executable": "ship_node",
                "parameters": [{"use_sim_time": True, **dl.ship_parameters(sc, lockstep)}],
            }
        )
    nodes[:0] = [
        {"executable": "sim_node", "parameters": ([sim_yaml] if sim_yaml else []) + [sim]},
        {"executable": "trim_node", "parameters": [{"use_sim_time": True, **vehicle}]},
    ]
    if autopilot:
        nodes.insert(2, {"executable": "autopilot_node", "parameters": [pilot]})
    return nodes


def run(
    duration=42.0,
    real_time_factor=1.0,
    autopilot=True,
    record_bag="",
    out=print,
    wall_limit=None,
    lockstep=True,
    vehicle_config="",
):
    """The default scenario (default_commands' nodes) with a status line once a second; the
    exit code (0, or 1 when a node exited early, 3 at the wall-clock limit)."""
    import numpy as np
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState

    from ..model.frames import euler_from_quat
    from .common import stamp_seconds

    lockstep = bool(lockstep and autopilot)
    cmds = default_commands(
        duration, real_time_factor, autopilot, record_bag, lockstep, vehicle_config
    )
    procs, stop = _start(cmds)
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node("shroudfan_status")
    st = {"odom": None, "hr": math.nan, "rtf": math.nan, "diag": ""}

    def on_odom(m):
        st["odom"] = m

    def on_inflow(m):
        st["hr"] = dict(zip(m.name, m.position)).get("h_over_r", math.nan)

    def on_diag(m):
        said = []  # what the latest diagnostics say is wrong: errors, and a lockstep wait
        for s in m.status:
            level = s.level[0] if isinstance(s.level, (bytes, bytearray)) else int(s.level)
            if s.name.endswith("integrator"):
                st["rtf"] = float(
                    dict((k.key, k.value) for k in s.values).get(
                        "real_time_factor_measured", "nan"
                    )
                )
                if level >= 1 and s.message.startswith("lockstep"):
                    level = 2
            if level >= 2:
                said.append(s.message)
        st["diag"] = "; ".join(said)

    node.create_subscription(Odometry, "odom", on_odom, 10)
    node.create_subscription(JointState, "rotor_inflow", on_inflow, 10)
    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 10)
    out(
        f"shroudfan_sim: sim_node + trim_node{' + autopilot_node' if autopilot else ''} "
        f"(ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '0')}), {duration:g} s of sim time, "
        + ("lockstep" if lockstep else "free-running")
        + (
            f" at {'most ' if lockstep else ''}{real_time_factor:g}x real time"
            if real_time_factor > 0
            else " as fast as the nodes go"
        )
    )
    pace = {"last": -1.0}

    def tick():
        m = st["odom"]
        if m is None:
            return False
        # sim time from 0 (sim_node's start; its end_time is the duration)
        done = stamp_seconds(m) >= duration - 1e-9
        if done or time.monotonic() - pace["last"] >= 1.0:
            pace["last"] = time.monotonic()
            p = m.pose.pose.position
            o = m.pose.pose.orientation
            phi, th, psi = euler_from_quat(o.w, o.x, o.y, o.z)  # of FLU -> ENU: REP 103
            v = m.twist.twist.linear
            ts = stamp_seconds(m)
            out(
                f"t {ts:6.1f} s | east {p.x:6.2f} north {p.y:6.2f} m  height {p.z:6.2f} m  "
                f"h/R {st['hr']:6.2f} | roll {math.degrees(phi):+5.1f} "
                f"pitch {math.degrees(th):+5.1f} yaw {math.degrees(psi):+6.1f} deg | "
                f"speed {float(np.linalg.norm([v.x, v.y, v.z])):5.2f} m/s | "
                f"RTF {st['rtf']:5.2f}" + (f" | {st['diag']}" if st["diag"] else "")
            )
        return done

    return _supervise(procs, node, stop, wall_limit, tick, out)


def run_deck_landing(
    case, real_time_factor=1.0, record_bag="", out_dir=None, duration=None, out=print,
    wall_limit=None, lockstep=True, vehicle_config="",
):
    """The deck-landing scenario over ROS with its report printed (and written to out_dir):
    0 when the landing passes its limits, 1 when it fails (or a node exits early)."""
    from ..scenarios import landing
    from .referee_node import write_outputs

    rc, rep, hist = fly_deck_landing(
        case, real_time_factor, record_bag, duration, out=out, wall_limit=wall_limit,
        lockstep=lockstep, vehicle_config=vehicle_config,
    )
    out(landing.report_text(rep))
    if out_dir is not None:
        write_outputs(out_dir, case, rep, hist)
        out(f"report and plot written to {out_dir}")
    return rc if rc else (0 if rep["passed"] else 1)


def deck_landing_arguments(case, vehicle, real_time_factor=1.0, lockstep=True,
                           duration=None, vehicle_config=""):
    """(scenario, {node: [ros args]}, sim time s of the run) of a deck landing of ``vehicle``
    (loaded from ``vehicle_config``, which every node that builds a Vehicle is given): the
    launch file's node parameters, sim_node's ending at the run's last state."""
    from . import deck_landing as dl

    sc = dl.scenario(case, vehicle)
    args = dl.node_parameters(sc, real_time_factor, lockstep, vehicle_config)
    duration = float(sc.cfg["scenario.duration"] if duration is None else duration)
    args["sim_node"] += dl.ros_args({"end_time": duration})  # the run's last state
    return sc, args, duration


def fly_deck_landing(
    case, real_time_factor=1.0, record_bag="", duration=None, out=print, wall_limit=None,
    lockstep=True, vehicle_config="",
):
    """The deck-landing scenario over ROS: ship_node (ship, deck_pose, the wind at the vehicle
    with the air-wake), sim_node in lockstep with its sensors, autopilot_node in its
    deck-landing mode, for the landing's scenario time (or ``duration`` s of sim time), judged
    by referee_node.RefereeNode in this process; the vehicle of ``vehicle_config`` (empty:
    config/vehicle.yaml) in every node; (exit code: 1 when a node exited early, the landing
    report, the time histories)."""
    import rclpy

    from .common import load_vehicle
    from .referee_node import RefereeNode

    vehicle = load_vehicle(vehicle_config)
    sc, args, duration = deck_landing_arguments(
        case, vehicle, real_time_factor, lockstep, duration, vehicle_config
    )
    # the three nodes at once, as ros2 launch starts them: the autopilot's first command,
    # which starts the lockstep run, waits for the referee (landing.wait_for_referee), which
    # waits to hear sim_node, so the referee hears the run from its first state
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node("shroudfan_landing_referee")
    ref = RefereeNode(node, sc, vehicle, lockstep)
    procs, stop = _start(
        [
            _node_cmd("ship_node", *args["ship_node"]),
            _node_cmd("sim_node", *_sim_args(args["sim_node"], record_bag)),
            _node_cmd("autopilot_node", "-p", "status_period_s:=1e9", *args["autopilot_node"]),
        ]
    )
    out(
        f"shroudfan_sim deck landing: ship_node + sim_node + autopilot_node "
        f"(ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '0')}): sea state {case.sea_state}, "
        f"wind over deck {case.wod_speed:g} m/s from {case.wod_direction:g} deg, seed {case.seed}"
    )
    last = [-1.0]

    def tick():
        if ref.finished(duration):
            return True
        if ref.x is not None and time.monotonic() - last[0] >= 1.0:
            last[0] = time.monotonic()
            out(ref.status())
        return False

    return _supervise(procs, node, stop, wall_limit, tick, out), *ref.result()
