"""ros2 launch shroudfan_sim sim.launch.py [autopilot:=true] [real_time_factor:=1.0]
[ship:=false] [lockstep:=true] [vehicle_config:=] [sea_state:=4] [seed:=0]
[start_aft:=0.0] [start_right:=0.0] [start_up:=3.0]

sim_node (the virtual aircraft), trim_node (trim service), the example autopilot and, with
ship:=true, ship_node (a frigate at 10 kn in a seaway of sea_state and seed, publishing
deck_pose and ship/odom).

ship:=false: sim_node starts from config/sim.yaml's initial.* and the example autopilot flies
the default course.  ship:=true: the vehicle starts start_aft m aft of, start_right m to
starboard of and start_up m above the ship's landing spot, moving with the ship (start_up:=0:
resting on the spot), with the flight deck's edges of config/ship.yaml and the sea beyond
them (the deck-landing scenario's start and deck, shroudfan_sim.nodes.deck_landing
.start_parameters); the autopilot is the deck-landing one of that ship in calm air: it keeps
station over the spot and lands on a quiescent deck.  The nodes' parameters are
shroudfan_sim.nodes.launcher.sim_launch_nodes.

lockstep:=true (the default): sim_node integrates from t only once it holds the controls
answering its odom of t (and, with ship:=true, ship_node's deck_pose of t), so the flight is
the same however busy the machine is; real_time_factor is then a ceiling.  With
autopilot:=false your own controller answers each odom with controls stamped with the odom's
stamp (README, "Lockstep").  lockstep:=false runs free at the real-time factor (hardware in the
loop; the flight then depends on the machine's load).  vehicle_config: the vehicle YAML of
sim_node, trim_node and the autopilot (empty: the paper vehicle, config/vehicle.yaml; a bare
name such as vehicle_measured.yaml is looked up in config/)."""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from shroudfan_sim.nodes.deck_landing import start_argument_specs

START = {"aft": "0.0", "right": "0.0", "up": "3.0"}  # over the spot at the station height


def _nodes(context):
    from shroudfan_sim.nodes import deck_landing as dl
    from shroudfan_sim.nodes import launcher

    def arg(name):
        return LaunchConfiguration(name).perform(context)

    def flag(name):
        return arg(name).lower() in ("true", "1", "yes")

    share = get_package_share_directory("shroudfan_sim")
    return [
        Node(package="shroudfan_sim", name=n["executable"], output="screen", **n)
        for n in launcher.sim_launch_nodes(
            os.path.join(share, "config", "sim.yaml"),
            autopilot=flag("autopilot"),
            ship=flag("ship"),
            real_time_factor=float(arg("real_time_factor")),
            lockstep=flag("lockstep"),
            vehicle_config=arg("vehicle_config"),
            sea_state=int(arg("sea_state")),
            seed=int(arg("seed")),
            start_offset=dl.start_offset_argument(
                arg("start_aft"), arg("start_right"), arg("start_up")
            ),
        )
    ]


def generate_launch_description():
    return LaunchDescription(
        [
            DeclareLaunchArgument("autopilot", default_value="true"),
            DeclareLaunchArgument("real_time_factor", default_value="1.0"),
            DeclareLaunchArgument("ship", default_value="false"),
            DeclareLaunchArgument("lockstep", default_value="true"),
            DeclareLaunchArgument(
                "vehicle_config",
                default_value="",
                description="vehicle YAML (empty: config/vehicle.yaml; e.g. "
                "vehicle_measured.yaml)",
            ),
            DeclareLaunchArgument(
                "sea_state", default_value="4", description="ship:=true: the sea state (0-9)"
            ),
            DeclareLaunchArgument(
                "seed", default_value="0", description="ship:=true: the seed of the sea"
            ),
            *[
                DeclareLaunchArgument(n, default_value=d, description="ship:=true: " + t)
                for n, d, t in start_argument_specs(START)
            ],
            OpaqueFunction(function=_nodes),
        ]
    )
