"""launch/sim.launch.py ship:=true starts the vehicle on or above the ship's landing spot
with the flight deck's edges (issue 22, item 4): before, sim_node had no start on the ship
and no deck edges, and at t = 30 s it sat on a phantom deck plane 64 m astern of the deck
(/wrench/contact 960 N, odom 45 m north, deck_pose 109 m north).  The start is the
deck-landing scenario's (deck_landing.start_parameters); the nodes are run as processes
and at t = 30 s odom, deck_pose and wrench/contact agree."""

import ast
import math
import os

import numpy as np
import pytest

from shroudfan_sim.model import frames
from shroudfan_sim.model.params import config_file
from shroudfan_sim.model.vehicle import Vehicle
from shroudfan_sim.nodes import deck_landing as dl
from shroudfan_sim.nodes import launcher
from shroudfan_sim.world import ship as ship_mod

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _params(nodes):
    return {
        n["executable"]: {
            k: v for p in n["parameters"] if isinstance(p, dict) for k, v in p.items()
        }
        for n in nodes
    }


def test_sim_launch_takes_its_nodes_and_start_from_one_place():
    with open(os.path.join(ROOT, "launch", "sim.launch.py"), encoding="utf-8") as f:
        tree = ast.parse(f.read())
    calls = {ast.unparse(c.func) for c in ast.walk(tree) if isinstance(c, ast.Call)}
    assert {"launcher.sim_launch_nodes", "dl.start_offset_argument"} <= calls
    declared = {
        c.args[0].value
        for c in ast.walk(tree)
        if isinstance(c, ast.Call) and ast.unparse(c.func) == "DeclareLaunchArgument" and c.args
        and isinstance(c.args[0], ast.Constant)
    }
    assert {"ship", "sea_state", "seed"} <= declared
    assert [n for n, _, _ in dl.start_argument_specs()] == ["start_aft", "start_right", "start_up"]


def test_the_ship_start_is_over_the_spot_with_the_deck_edges():
    nodes = launcher.sim_launch_nodes(ship=True, sea_state=5, seed=3, start_offset=(0, 0, 3.0))
    p = _params(nodes)
    assert set(p) == {"sim_node", "trim_node", "autopilot_node", "ship_node"}
    sim, ship = p["sim_node"], p["ship_node"]
    cfg = ship_mod.default_config()
    spot = np.asarray(cfg["deck.spot"], dtype=float)  # ship FRD from the c.g.
    R = Vehicle().params.R
    # ship_node's ship at the origin heading north: the spot 45 m south, 4.5 m above the c.g.
    assert ship["heading"] == pytest.approx(math.pi / 2) and ship["sea_state"] == 5
    assert ship["seed"] == 3 and ship["speed"] == pytest.approx(sim["initial.speed"])
    assert (sim["initial.x"], sim["initial.y"]) == pytest.approx((0.0, spot[0]))
    assert sim["initial.mode"] == "air" and sim["initial.h_over_r"] * R == pytest.approx(3.0)
    assert sim["initial.deck_height"] == pytest.approx(1.5 + 4.5)  # c.g. 1.5 m up, spot 4.5
    assert sim["deck.aft_length"] == pytest.approx(spot[0] - cfg["deck.aft_edge"])
    assert sim["deck.half_width"] == pytest.approx(cfg["deck.width"] / 2)
    assert sim["deck.fore_length"] == 0.0 and sim["deck.beyond_height"] == 0.0
    assert sim["lockstep_inputs"] == "controls,deck_pose"
    assert p["autopilot_node"]["scenario"] == "deck-landing"
    assert p["autopilot_node"]["landing.start_up"] == 3.0
    # resting on the spot
    on = _params(launcher.sim_launch_nodes(ship=True, start_offset=(0, 0, 0)))["sim_node"]
    assert on["initial.mode"] == "deck" and on["initial.y"] == pytest.approx(spot[0])
    # without the ship: config/sim.yaml's start, the example autopilot, no ship_node
    plain = _params(launcher.sim_launch_nodes())
    assert set(plain) == {"sim_node", "trim_node", "autopilot_node"}
    assert "initial.x" not in plain["sim_node"] and "scenario" not in plain["autopilot_node"]
    with pytest.raises(ValueError, match="start_up"):
        dl.start_offset_argument("0", "0", "x")


@pytest.mark.ros
def test_at_30_s_odom_deck_pose_and_contact_agree():
    """sim.launch.py ship:=true's nodes (sim_launch_nodes, as ros2 launch starts them) in
    lockstep as fast as they go: at t = 30 s the vehicle is over the moving spot (or on
    it), its contact force is that of its feet on that deck, not of a phantom one."""
    pytest.importorskip("rclpy")
    from geometry_msgs.msg import PoseStamped, WrenchStamped
    from nav_msgs.msg import Odometry

    from rosutil import Listener, domain_id, node_env, stamp, stop
    from shroudfan_sim.model.slots import STATE
    from shroudfan_sim.nodes.common import odom_to_state

    import subprocess
    import sys

    nodes = launcher.sim_launch_nodes(
        config_file("sim.yaml"), ship=True, real_time_factor=0.0, sea_state=4
    )
    dom = domain_id(741)
    procs = []
    for n in nodes:
        if n["executable"] == "trim_node":  # (a service nobody calls here)
            continue
        args = []
        for prm in n["parameters"]:
            args += ["--params-file", prm] if isinstance(prm, str) else dl.ros_args(prm)
        cmd = [sys.executable, "-m", f"shroudfan_sim.nodes.{n['executable']}", "--ros-args"]
        procs.append(
            subprocess.Popen(
                cmd + args, env=node_env(dom), stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT, text=True,
            )
        )
    lis = Listener(dom)
    try:
        lis.listen(Odometry, "odom", 200)
        lis.listen(PoseStamped, "deck_pose", 200)
        lis.listen(WrenchStamped, "wrench/contact", 200)
        assert lis.spin_until(
            lambda: lis.msgs["odom"] and stamp(lis.msgs["odom"][-1]) >= 30.0, 240
        ), [stop(p)[-2000:] for p in procs]
        lis.spin(0.3)
    finally:
        lis.close()
        texts = [stop(p) for p in procs]
    near = [m for m in lis.msgs["odom"] if 29.5 <= stamp(m) <= 30.0]
    assert near, texts
    odom = near[-1]
    t = stamp(odom)
    deck = {stamp(m): m for m in lis.msgs["deck_pose"]}[t]
    wrench = {stamp(m): m for m in lis.msgs["wrench/contact"]}[t]
    p, d = odom.pose.pose.position, deck.pose.position
    # on or over the spot (the deck-landing autopilot keeps station there, then lands)
    assert math.hypot(p.x - d.x, p.y - d.y) < 1.5, (p, d)
    x = odom_to_state(odom)
    spot, q, _ = dl.deck_from_pose(deck)
    n = frames.quat_to_dcm(q)[:, 2]  # into the deck
    height = float(np.dot(spot - x[STATE.slice("position")], n))  # c.g. over the deck plane
    force = dl.contact_normal_force(wrench, x, q)
    W = Vehicle().params.values["mass.weight"]
    if force > 0.0:  # feet on this deck: the c.g. 0.22 m up less the gear's stroke
        assert 0.05 < height < 0.25 and force < 4.0 * W, (height, force)
    else:
        assert height > 0.2, height
    assert p.z > 5.0  # 6 m deck: not down at the sea
