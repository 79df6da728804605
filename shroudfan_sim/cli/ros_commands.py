"""The commands that start or talk to ROS nodes: ros, record, trim-request (the only module
of the command line that imports shroudfan_sim.nodes and rclpy, when a command runs)."""

from __future__ import annotations

import argparse
import json
import math
import os
import re

from .args import (
    add_landing_case,
    add_trim_args,
    check_new_dir,
    check_out_dir,
    finite,
    load_params,
)
from .landing_commands import add_vehicle_config


_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def ros_namespace(text):
    """A ROS namespace ('', 'uav1', '/fleet/uav1'): names of letters, digits and '_', none
    starting with a digit, joined by '/' (rclpy raises on anything else once it runs)."""
    parts = text.strip("/").split("/") if text.strip("/") else []
    if text.count("//") or not all(_NAME.fullmatch(n) for n in parts):
        raise argparse.ArgumentTypeError(
            f"'{text[:60]}' is not a ROS namespace (names of letters, digits and '_', none "
            "starting with a digit, joined by '/')"
        )
    return text


def topic_list(text):
    """'all', or topic names separated by commas ('odom,imu,/clock'), each a ROS name."""
    if text == "all":
        return text
    names = [t.strip() for t in text.split(",")]
    for t in names:
        if not t or not all(_NAME.fullmatch(n) for n in t.lstrip("/").split("/")):
            raise argparse.ArgumentTypeError(
                f"'{t[:60]}' is not a topic name (names of letters, digits and '_', none "
                "starting with a digit, joined by '/'); give 'all' or names separated by ','"
            )
    return names


def add_ros(sub):
    p = sub.add_parser(
        "ros",
        help="start sim_node, trim_node and the example autopilot (pip-only launcher)",
        description="Starts the nodes as processes (what launch/sim.launch.py does in a ROS "
        "install) and prints a status line from the simulator's topics.",
    )
    p.add_argument(
        "--duration",
        type=finite("--duration", 1.0, 86400.0),
        default=None,
        help="s of sim time from 0: sim_node's end_time, where the run ends (default "
        "42: the whole demo course, or the deck landing's scenario.duration)",
    )
    p.add_argument(
        "--real-time-factor",
        type=finite("--real-time-factor", 0.0, 100.0),
        default=1.0,
        help="sim s per wall s at most (lockstep: a ceiling, a slow node slows the run and "
        "never changes it; 0: as fast as the nodes go)",
    )
    p.add_argument(
        "--free-run",
        action="store_true",
        help="no lockstep: sim_node runs at the real-time factor whether or not the other "
        "nodes keep up (hardware in the loop); the flight then depends on the machine's load",
    )
    p.add_argument("--no-autopilot", action="store_true")
    p.add_argument(
        "--wall-limit",
        type=finite("--wall-limit", 1.0, 1e6),
        default=None,
        metavar="S",
        help="s of wall time before the run is given up with exit code 3, saying why (no sim "
        "time: kernels still compiling; sim time stuck; too slow); default none: a run slowed "
        "by a busy machine goes on, given up only with no sim time 180 s after the start or "
        "sim time stuck for 120 s",
    )
    p.add_argument(
        "--record-bag",
        default=None,
        metavar="DIR",
        help="record a rosbag2 of the simulator's topics",
    )
    p.add_argument(
        "--scenario",
        choices=("default", "deck-landing"),
        default="default",
        help="default: the demo course; deck-landing: ship_node + sim_node + the autopilot's "
        "deck landing, with its landing report (exit code 1 when it fails its limits)",
    )
    add_landing_case(p, "deck landing: ")
    p.add_argument("--out", default=None, metavar="DIR", help="deck landing: report and plot")
    add_vehicle_config(p)
    p.set_defaults(func=_cmd_ros)
    p = sub.add_parser(
        "record", help="record the simulator's topics to a rosbag2 (rosbags writer)"
    )
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument(
        "--duration", type=finite("--duration", 0.1, 86400.0), default=10.0, help="s of wall time"
    )
    p.add_argument("--storage", choices=("sqlite3", "mcap"), default="sqlite3")
    p.add_argument(
        "--namespace", type=ros_namespace, default="", help="namespace of sim_node's topics"
    )
    p.add_argument(
        "--topics",
        type=topic_list,
        default="all",
        metavar="all|T1,T2",
        help="the topics to record (names relative to --namespace): 'all' (default) is every "
        "topic in the graph (under --namespace, its topics and /clock, /diagnostics, /tf, "
        "/tf_static), found again every 0.5 s",
    )
    p.set_defaults(func=_cmd_record)
    p = sub.add_parser("trim-request", help="ask a running trim_node for a trim (client helper)")
    add_trim_args(p)
    p.add_argument("--modes", action="store_true")
    p.set_defaults(func=_cmd_trim_request)


def _cmd_ros(a):
    if a.record_bag is not None:
        check_new_dir("--record-bag", a.record_bag)
    record_bag = a.record_bag or ""
    vehicle_config = _vehicle_config(a.config)
    if a.scenario == "deck-landing":
        from ..model.vehicle import Vehicle
        from ..scenarios.landing import LandingCase
        from .landing_commands import check_landing_case, landing_config

        out = check_out_dir("--out", a.out) if a.out is not None else None
        spd, dr = a.wind_over_deck
        case = LandingCase(sea_state=a.sea_state, wod_speed=spd, wod_direction=dr, seed=a.seed)
        # the autopilot's design condition, as autopilot_node will find it: a wind it cannot
        # keep station in is one line here, before any node is started
        check_landing_case(case, Vehicle(load_params(a.config)), landing_config(None))
        from ..nodes import launcher

        return launcher.run_deck_landing(
            case,
            real_time_factor=a.real_time_factor,
            record_bag=record_bag,
            out_dir=out,
            duration=a.duration,
            wall_limit=a.wall_limit,
            lockstep=not a.free_run,
            vehicle_config=vehicle_config,
        )
    from ..nodes import launcher

    return launcher.run(
        duration=42.0 if a.duration is None else a.duration,
        real_time_factor=a.real_time_factor,
        autopilot=not a.no_autopilot,
        record_bag=record_bag,
        wall_limit=a.wall_limit,
        lockstep=not a.free_run,
        vehicle_config=vehicle_config,
    )


def _vehicle_config(path):
    """The nodes' vehicle_config of --config: empty for the packaged config/vehicle.yaml,
    else the file's absolute path (a bare name resolved in config/ as params.vehicle_path
    does), once it has loaded as a vehicle (a file that cannot be used: one line, exit 2,
    no node started)."""
    if path is None:
        return ""
    from ..model.params import vehicle_path

    load_params(path)
    return os.path.abspath(vehicle_path(path))


def _cmd_record(a):
    from ..nodes import record

    check_new_dir("--out", a.out)
    n, stopped = record.record(
        a.out, a.duration, storage=a.storage, namespace=a.namespace, topics=a.topics
    )
    print(f"recorded {n} messages to {a.out}")
    return 1 if stopped else 0


def _cmd_trim_request(a):
    import rclpy

    from ..nodes.trim_client import request_trim

    rclpy.init()
    node = rclpy.create_node("trim_request_cli")
    try:
        d = request_trim(
            node,
            a.speed,
            a.h_over_r,
            math.radians(a.ground_inclination_deg),
            math.radians(a.flight_path_deg),
            with_modes=a.modes,
        )
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    print(json.dumps(d) if a.json else json.dumps(d, indent=1))
    return 0 if d.get("converged") else 1
