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


def ship_nodes(domain, autopilot, start_offset, sensors=True):
    """sim.launch.py ship:=true's nodes (sim_launch_nodes, as ros2 launch starts them, less
    trim_node: a service nobody calls here) as processes on ``domain``, in lockstep as fast
    as they go; ``sensors`` False (no autopilot: nothing here reads them): sim_node's sensor
    topics off and its state published at 20 Hz (the lockstep's exchanges a fifth; its
    deck between poses moved on with their rates), a fraction of the cost."""
    import subprocess
    import sys

    from rosutil import node_env

    nodes = launcher.sim_launch_nodes(
        config_file("sim.yaml"), autopilot=autopilot, ship=True, real_time_factor=0.0,
        start_offset=start_offset,
    )
    procs = []
    for n in nodes:
        if n["executable"] == "trim_node":
            continue
        args = []
        for prm in n["parameters"]:
            args += ["--params-file", prm] if isinstance(prm, str) else dl.ros_args(prm)
        if n["executable"] == "sim_node" and not sensors:
            args += ["-p", "sensors.enabled:=false", "-p", "publish_rate_hz:=20.0"]
        cmd = [sys.executable, "-m", f"shroudfan_sim.nodes.{n['executable']}", "--ros-args"]
        procs.append(
            subprocess.Popen(
                cmd + args, env=node_env(domain), stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT, text=True,
            )
        )
    return procs


def fly_to(domain, t_end, autopilot=True, start_offset=(0.0, 0.0, 3.0), answer=None):
    """The nodes run to sim time ``t_end``: (odom, deck_pose, wrench/contact) of the last
    state at or before it; ``answer(listener, odom)``: a controller of the test's own (with
    autopilot False, sim_node in lockstep waits for its controls)."""
    from geometry_msgs.msg import PoseStamped, WrenchStamped
    from nav_msgs.msg import Odometry

    from rosutil import Listener, stamp, stop

    procs = ship_nodes(domain, autopilot, start_offset, sensors=autopilot)
    lis = Listener(domain)
    try:
        lis.listen(PoseStamped, "deck_pose", 200)
        lis.listen(WrenchStamped, "wrench/contact", 200)
        lis.msgs["odom"] = []

        def on_odom(m):
            lis.msgs["odom"].append(m)
            if answer is not None:
                answer(lis, m)

        lis.node.create_subscription(Odometry, "odom", on_odom, 200)
        assert lis.spin_until(
            lambda: lis.msgs["odom"] and stamp(lis.msgs["odom"][-1]) >= t_end, 300
        ), [stop(p)[-2000:] for p in procs]
        lis.spin(0.3)
    finally:
        lis.close()
        texts = [stop(p) for p in procs]
    odom = [m for m in lis.msgs["odom"] if stamp(m) <= t_end][-1]
    t = stamp(odom)
    deck = {stamp(m): m for m in lis.msgs["deck_pose"]}.get(t)
    wrench = {stamp(m): m for m in lis.msgs["wrench/contact"]}.get(t)
    assert deck is not None and wrench is not None, texts
    return odom, deck, wrench


def on_or_over_the_deck(odom, deck, wrench, reach=1.5):
    """The vehicle over the deck_pose spot within ``reach`` m, and its contact force that of
    its feet on that deck: (height of the c.g. over the deck, normal force N)."""
    from shroudfan_sim.model.slots import STATE
    from shroudfan_sim.nodes.common import odom_to_state

    p, d = odom.pose.pose.position, deck.pose.position
    assert math.hypot(p.x - d.x, p.y - d.y) < reach, (p, d)
    x = odom_to_state(odom)
    spot, q, _ = dl.deck_from_pose(deck)
    n = frames.quat_to_dcm(q)[:, 2]  # into the deck
    height = float(np.dot(spot - x[STATE.slice("position")], n))  # c.g. over the deck plane
    force = dl.contact_normal_force(wrench, x, q)
    W = Vehicle().params.values["mass.weight"]
    if force > 0.0:  # feet on this deck: the c.g. 0.22 m up less the gear's compression
        assert 0.05 < height < 0.25 and force < 4.0 * W, (height, force)
    else:
        assert height > 0.2, height
    assert p.z > 5.0  # the 6 m deck, not down at the sea
    return height, force


@pytest.mark.ros
def test_resting_on_the_spot_the_vehicle_rides_the_ship_at_30_s():
    """start_up:=0, autopilot:=false: the vehicle rests on the spot and the test is the
    controller sim_node waits for in lockstep (flat pitch, stamped as each odom); at t = 30 s
    it is on the moving deck (the ship 154 m on), its contact force about its weight on
    that deck, not a phantom one's."""
    pytest.importorskip("rclpy")
    from sensor_msgs.msg import JointState

    from shroudfan_sim.model.params import CONTROL_NAMES

    pub = {}
    flat = [-0.03 if n == "collective" else 0.0 for n in CONTROL_NAMES]

    def answer(lis, odom):
        if "p" not in pub:
            pub["p"] = lis.node.create_publisher(JointState, "controls", 10)
        js = JointState()
        js.header.stamp = odom.header.stamp
        js.name = list(CONTROL_NAMES)
        js.position = list(flat)
        pub["p"].publish(js)

    odom, deck, wrench = fly_to(domain_id_of(742), 30.0, False, (0.0, 0.0, 0.0), answer)
    height, force = on_or_over_the_deck(odom, deck, wrench, reach=3.0)
    W = Vehicle().params.values["mass.weight"]
    assert 0.5 * W < force < 2.0 * W, force
    assert deck.pose.position.y > 100.0  # the ship has moved on: the deck went with it


def domain_id_of(salt):
    from rosutil import domain_id

    return domain_id(salt)


def test_the_launchers_nodes_run_the_launchers_own_package(tmp_path):
    """Found comparing the two landing paths: `python -m shroudfan_sim.cli.main ros` in a
    source tree started its nodes with `python -P -m` and no PYTHONPATH, so they imported
    the installed copy of the package (another version: its older gear held the vehicle 9
    cm higher on the deck than the tree's referee judged) or none.  The nodes' environment
    now names the launcher's own package first, from any working directory."""
    import subprocess

    import shroudfan_sim

    code = "import shroudfan_sim; print(shroudfan_sim.__file__)"
    # the launcher run from a source tree: no PYTHONPATH of its own
    saved = os.environ.pop("PYTHONPATH", None)
    try:
        env = launcher.node_env()
    finally:
        if saved is not None:
            os.environ["PYTHONPATH"] = saved
    r = subprocess.run(
        [*launcher._node_cmd("x")[:2], "-c", code], env=env, cwd=tmp_path,
        capture_output=True, text=True,
    )
    got = os.path.realpath(r.stdout.strip())
    assert got == os.path.realpath(shroudfan_sim.__file__), r.stdout + r.stderr
