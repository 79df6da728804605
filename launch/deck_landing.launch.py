"""ros2 launch shroudfan_sim deck_landing.launch.py [sea_state:=4] [wod_speed:=15.0]
[wod_direction:=30.0] [seed:=0] [real_time_factor:=1.0] [out_dir:=] [lockstep:=true]
[vehicle_config:=] [duration:=0.0] [start_aft:= start_right:= start_up:=]

The deck-landing scenario: ship_node (a frigate at 10 kn in the sea state, its deck_pose and
the wind at the vehicle with the hangar air-wake), sim_node (starting 20 m astern of the
landing spot, moving with the ship, in lockstep with the autopilot), autopilot_node in its
deck-landing mode, and landing_referee (shroudfan_sim.nodes.referee_node), which prints the
landing report (and writes it with its plot to out_dir) and ends the launch when the landing
is judged.  The node parameters are shroudfan_sim.nodes.deck_landing.launch_nodes (the
parameters the same as `shroudfan-sim ros --scenario deck-landing`).  The nodes run in
lockstep (the same landing however busy the machine; real_time_factor is a ceiling);
lockstep:=false runs them free at the real-time factor (hardware in the loop: the outcome
then depends on the machine's load).  vehicle_config: the vehicle YAML of every node that
builds a Vehicle (sim_node, autopilot_node, landing_referee; empty: the paper vehicle,
config/vehicle.yaml; a bare name such as vehicle_measured.yaml is looked up in config/).
start_aft/start_right/start_up: the start in m from the spot (empty: config/landing.yaml's
20 m astern, 6 m up); duration: s of sim time the referee judges at most (0: the
scenario's).  The launch exits 1 when the landing fails (the referee's exit code 1: an
error raised in the exit handler, the way launch 3.4 returns non-zero), 0 when it passes."""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from shroudfan_sim.nodes.deck_landing import start_argument_specs


def _nodes(context):
    from shroudfan_sim.scenarios.landing import LandingCase
    from shroudfan_sim.nodes import deck_landing as dl

    def arg(name):
        return LaunchConfiguration(name).perform(context)

    case = LandingCase(
        sea_state=int(arg("sea_state")),
        wod_speed=float(arg("wod_speed")),
        wod_direction=float(arg("wod_direction")),
        seed=int(arg("seed")),
        start_offset=dl.start_offset_argument(
            arg("start_aft"), arg("start_right"), arg("start_up")
        ),
    )
    sim_yaml = os.path.join(get_package_share_directory("shroudfan_sim"), "config", "sim.yaml")
    nodes = [
        Node(package="shroudfan_sim", name=n["executable"], output="screen", **n)
        for n in dl.launch_nodes(
            case,
            float(arg("real_time_factor")),
            arg("out_dir"),
            sim_yaml,
            lockstep=arg("lockstep").lower() in ("true", "1", "yes"),
            vehicle_config=arg("vehicle_config"),
            duration=float(arg("duration") or 0.0),
        )
    ]
    referee = nodes[-1]  # the launch ends when the referee has judged the landing
    return nodes + [RegisterEventHandler(OnProcessExit(target_action=referee, on_exit=_judged))]


def _judged(event, context):
    """The referee's exit ends the launch: 0 (the landing passed) a shutdown; any other
    code (1: failed, 2: refused its parameters) an error raised, the one way launch's
    LaunchService.run (launch 3.4, jazzy) returns non-zero, so `ros2 launch` exits 1 (its
    log names the referee's code)."""
    if event.returncode != 0:
        raise RuntimeError(
            f"landing_referee exited with code {event.returncode}: the landing failed "
            "(its report above)" if event.returncode == 1 else
            f"landing_referee exited with code {event.returncode}"
        )
    return [EmitEvent(event=Shutdown(reason="landing_referee: the landing passed"))]


def generate_launch_description():
    return LaunchDescription(
        [
            DeclareLaunchArgument("sea_state", default_value="4"),
            DeclareLaunchArgument("wod_speed", default_value="15.0"),
            DeclareLaunchArgument("wod_direction", default_value="30.0"),
            DeclareLaunchArgument("seed", default_value="0"),
            DeclareLaunchArgument("real_time_factor", default_value="1.0"),
            DeclareLaunchArgument("out_dir", default_value=""),
            DeclareLaunchArgument(
                "duration", default_value="0.0",
                description="s of sim time the referee judges at most (0: the scenario's 60 s)",
            ),
            *[
                DeclareLaunchArgument(n, default_value=d, description=t)
                for n, d, t in start_argument_specs()
            ],
            DeclareLaunchArgument("lockstep", default_value="true"),
            DeclareLaunchArgument(
                "vehicle_config",
                default_value="",
                description="vehicle YAML (empty: config/vehicle.yaml; e.g. "
                "vehicle_measured.yaml)",
            ),
            OpaqueFunction(function=_nodes),
        ]
    )
