"""The warm-up (scenarios.warmup, `shroudfan-sim warm`, what `make setup` runs) leaves the nodes
nothing to compile: after it, the code paths sim_node, trim_node, autopilot_node, ship_node and
the landing referee run (their own functions, fed messages as the topics carry them), the
ArduPilot bridge's and the rl tasks' (a batch of 64: its rows over the cores) add no signature
to any compiled kernel.  A kernel the nodes call with a signature the warm-up does not make
would be compiled by the node when it first steps: sim time held at 0 for a minute on a fresh
machine.

The check runs in a fresh interpreter (this file run as a script): kernels compiled by other
tests in the same session could otherwise hide a gap.  The warmed entries serve the copy of
the package the warm-up ran from; warmup.seed_cache gives them to another copy (the source
tree the suite runs, beside the pip install `make setup` warmed: test/conftest.py)."""

import contextlib
import importlib
import inspect
import io
import json
import math
import os
import pkgutil
import shutil
import subprocess
import sys
from types import SimpleNamespace as NS

import numpy as np
import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))


def _modules():
    """Every module of shroudfan_sim, imported (those needing what is not installed, e.g. ROS,
    left out)."""
    import shroudfan_sim

    mods = []
    for info in pkgutil.walk_packages(shroudfan_sim.__path__, "shroudfan_sim."):
        if info.name.endswith("__main__"):
            continue
        try:
            mods.append(importlib.import_module(info.name))
        except ImportError:
            continue
    return mods


def all_dispatchers():
    """{id: (qualified name, dispatcher)} of every numba dispatcher in shroudfan_sim's modules."""
    from numba.core.dispatcher import Dispatcher

    out = {}
    for mod in _modules():
        for obj in vars(mod).values():
            if isinstance(obj, Dispatcher):
                f = obj.py_func
                out[id(obj)] = (f"{f.__module__}.{f.__qualname__}", obj)
    return out


def snapshot(ds):
    return {name: {str(s) for s in d.signatures} for name, d in ds.values()}


# -- messages as the topics carry them (the node code reads their fields: Python floats) ------
def _v3(a):
    return NS(x=float(a[0]), y=float(a[1]), z=float(a[2]))


def _q(q):
    return NS(w=float(q[0]), x=float(q[1]), y=float(q[2]), z=float(q[3]))


def _header(t, frame="odom"):
    sec, nsec = divmod(int(round(t * 1e9)), 1_000_000_000)
    return NS(stamp=NS(sec=sec, nanosec=nsec), frame_id=frame)


def odom_msg(t, y):
    """nav_msgs/Odometry of sim_node's packed row y (common.odom_matrix() @ x: position ENU,
    quaternion x, y, z, w, twist FLU)."""
    q = (y[6], y[3], y[4], y[5])
    pose = NS(position=_v3(y[0:3]), orientation=_q(q))
    twist = NS(linear=_v3(y[7:10]), angular=_v3(y[10:13]))
    return NS(header=_header(t), pose=NS(pose=pose), twist=NS(twist=twist))


def pose_msg(t, p, q, frame="odom"):
    return NS(header=_header(t, frame), pose=NS(position=_v3(p), orientation=_q(q)))


def wrench_msg(t, force_flu):
    wrench = NS(force=_v3(force_flu), torque=_v3((0.0, 0.0, 0.0)))
    return NS(header=_header(t, "base_link"), wrench=wrench)


# -- the nodes' code paths ----------------------------------------------------------------------
def sim_node_core(values):
    """The SimCore sim_node builds (SimNode._make_core) of config/sim.yaml with ``values``, the
    parameters as rclpy declares them (a float parameter a float)."""
    from shroudfan_sim.nodes import sim_node
    from shroudfan_sim.nodes.sim_parameters import PARAMETERS
    from shroudfan_sim.scenarios.scenario import sim_defaults

    d = {**sim_defaults(), **values}
    g = {k: (float(d[k]) if spec.kind is float else d[k]) for k, spec in PARAMETERS.items()}
    holder = NS(sub_steps=int(round(g["rate_hz"] / g["publish_rate_hz"])))
    sim_node.SimNode._make_core(holder, g)
    return holder.core, g


def fly_sim_node(core, periods, ship=None, wind=None):
    """sim_node's callbacks and loop for some publish periods: controls (and, from ship_node,
    deck_pose and wind) answering each state, its step (in lockstep once they are held), the
    state packed for odom, the sensors drained; the odom messages of the states."""
    from shroudfan_sim.nodes import common, ship_node
    from shroudfan_sim.model.params import CONTROL_NAMES

    stamped = "stamp" in inspect.signature(core.set_controls).parameters
    A = common.odom_matrix()
    odoms, sensors = [], {}
    for _ in range(periods):
        t = core.t
        y = (A @ core.X[0]).tolist()
        odom = odom_msg(t, y)
        odoms.append(odom)
        kw = {"stamp": t} if stamped else {}
        if ship is not None and (stamped or t > 0):
            p, q = ship_node.deck_pose_enu(ship.state(t, ship.spot_lever))
            m = pose_msg(t, p, q)
            o, pm = m.pose.orientation, m.pose.position
            core.set_deck(
                common.stamp_seconds(m), (pm.x, pm.y, pm.z), (o.w, o.x, o.y, o.z), "odom", now=t
            )
        if wind is not None:
            x = common.odom_to_state(odom)
            v = common.frames.quat_to_dcm(x[6:10]) @ x[3:6]
            w = common.frames.ned_to_enu(wind.velocity(t, x[0:3].copy(), v))
            core.set_wind_override(tuple(float(a) for a in w), **kw)
        core.set_controls(list(CONTROL_NAMES), [float(u) for u in core.U_cmd], **kw)
        n = core.step_lockstep() if core.lockstep else core.step(core.lockstep_steps)
        assert n > 0, "sim_node's core did not step"
        core.wind_enu()
        for name, ms in core.pop_sensors().items():
            sensors.setdefault(name, []).extend(ms)
    return odoms, sensors


def trim_node_paths(veh):
    from shroudfan_sim.model import trim
    from shroudfan_sim.nodes import trim_node

    trim.trim(veh, trim.TrimCondition(0.0))
    trim_node.solve(veh, 0.0, 0.0, 0.0, 0.0, 0.0, False)
    trim_node.solve(veh, 10.0, 1.0, 0.1, 0.05, math.pi / 2, True)


def default_autopilot(veh, odoms, hr):
    from shroudfan_sim.control.autopilot import HoverLQR
    from shroudfan_sim.model.frames import euler_from_quat
    from shroudfan_sim.nodes.common import odom_to_state
    from shroudfan_sim.scenarios import scenario

    ap = HoverLQR(veh)
    start = scenario.Start.from_defaults(veh.params.R)
    for m in odoms:
        x = odom_to_state(m)
        tgt, yaw = scenario.setpoint(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec, start)
        for h in (hr, math.nan, None):
            ap.command(x, tgt, yaw, h)
        euler_from_quat(*x[6:10])  # its status line
        o = m.pose.pose.orientation
        euler_from_quat(o.w, o.x, o.y, o.z)  # the launcher's status line


def deck_landing_paths(veh):
    """ship_node, sim_node, autopilot_node and the referee of `make land`'s case."""
    from shroudfan_sim.model import frames
    from shroudfan_sim.model.slots import OUT
    from shroudfan_sim.nodes import common, deck_landing as dl, ship_node
    from shroudfan_sim.scenarios import landing

    sc = dl.scenario(landing.LandingCase(sea_state=4, wod_speed=15.0, wod_direction=30.0), veh)
    values = dl.node_parameter_values(sc)
    g = {**ship_node.DEFAULTS, **values["ship_node"]}
    ship = ship_node.make_source(g)
    holder = NS(source=ship)
    wind = ship_node.ShipNode._make_wind(holder, g)
    for t in (0.0, 0.02, 0.04):
        ship_node.deck_pose_enu(ship.state(t, ship.spot_lever))
        ship_node.odom_enu(ship.state(t, np.zeros(3)))
    core, _ = sim_node_core(values["sim_node"])
    odoms, sensors = fly_sim_node(core, 30, ship, wind)
    pilot = dl.TopicAutopilot(veh, sc)
    ref = dl.Referee(veh, sc, record=True)
    rel = sensors.get("deck_relative", [])
    cf = OUT.slice("contact_force")
    for k, m in enumerate(odoms):
        t = common.stamp_seconds(m)
        x = common.odom_to_state(m)
        p, q = ship_node.deck_pose_enu(ship.state(t, ship.spot_lever))
        pilot.on_deck(pose_msg(t, p, q))
        for meas in rel[: k + 1]:
            pr, qr = frames.frd_to_flu(meas[1][0]), frames.quat_frd_to_flu(meas[2][0])
            pilot.on_relative(pose_msg(meas[0], pr, qr, "deck"), x)
        w = wrench_msg(t, frames.frd_to_flu(core.OUT[0, cf]))
        pilot.on_contact(w, x)
        ref.on_contact(w, x)
        pilot.h_over_r = float(core.OUT[0, OUT.I.h_over_r]) if k % 2 else math.nan
        if pilot.ready():
            pilot.command(t, x)
        ref.update(t, x)
    assert pilot.ready(), "the deck-landing autopilot never knew its deck"
    ref.report()
    ref.history()


def ardupilot_bridge_paths(veh):
    """The ArduPilot bridge (`shroudfan-sim ardupilot fly` and `ardupilot deck`, ardupilot_node)
    at the parameter file's rate: its flight from flat ground and on the moving deck, a tenth
    of a second of servo packets each."""
    from shroudfan_sim.ardupilot import bridge as br
    from shroudfan_sim.ardupilot.deck import DeckFlight
    from shroudfan_sim.ardupilot.flight import flat_ground_core
    from shroudfan_sim.ardupilot.mixing import ControlMap
    from shroudfan_sim.ardupilot.parm import read_parm

    parm = read_parm()
    rate = int(parm.get("SIM_RATE_HZ", br.DEFAULT_RATE))
    idle = ControlMap(parm, veh.params.control_limits).pwm(0.0, 0.0, 0.08, 0.0)
    deck = DeckFlight(veh, duration=5.0)
    for make, on_frame in ((flat_ground_core(veh), None), (deck.make_core, deck.on_frame)):
        b = br.Bridge(make, parm=parm, rate=rate, on_frame=on_frame, log=None)
        for k in range(rate // 10):
            b.answer(br.encode(rate, k, idle))


def rl_paths(veh):
    """The rl tasks (rl/tasks.py: hover and deck landing) of one sub-environment and of 64, where
    the batch's rows go over the cores (rl/flight.py), reset and stepped."""
    from shroudfan_sim.rl import tasks

    for n in (1, 64):
        for task in (tasks.HoverFlight, tasks.LandingFlight):
            flight = task(n, vehicle=veh)
            rows = np.arange(n)
            for i in rows:
                flight.seed_row(int(i), seed=int(i))
            flight.reset_rows(rows)
            for _ in range(3):
                flight.step_rows(rows, np.zeros((n, 4)))


def exercise():
    """The nodes' code paths for a few steps each (what `make run` and `make land` run), the
    ArduPilot bridge's and the rl tasks'."""
    from shroudfan_sim.nodes.common import load_vehicle
    from shroudfan_sim.model.slots import OUT

    veh = load_vehicle("")
    trim_node_paths(veh)
    core, _ = sim_node_core({})  # the main job: sensors on, calm, no deck edges
    odoms, _ = fly_sim_node(core, 6)
    default_autopilot(veh, odoms, float(core.OUT[0, OUT.I.h_over_r]))
    core, _ = sim_node_core({"wind.speed": 8.0, "wind.turbulence": "dryden"})
    fly_sim_node(core, 6)
    deck_landing_paths(veh)
    ardupilot_bridge_paths(veh)
    rl_paths(veh)


def check(skip=()):
    """The kernel signatures the nodes' paths add after the warm-up (its parts but ``skip``):
    {kernel: [signatures]}, and the number of kernels found."""
    from shroudfan_sim.scenarios import warmup

    ds = all_dispatchers()
    warmup.warm(skip=skip)
    before = snapshot(ds)
    exercise()
    after = snapshot(ds)
    gained = {k: sorted(after[k] - before[k]) for k in after if after[k] - before[k]}
    return {"kernels": len(ds), "gained": gained}


def _run_check(*skip):
    env = dict(os.environ, PYTHONPATH=ROOT)
    env.pop("SHROUDFAN_NO_JIT", None)
    r = subprocess.run(
        [sys.executable, os.path.abspath(__file__), *skip],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=900,
    )
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


def _numba():
    pytest.importorskip("numba")
    from shroudfan_sim.model import jit

    if not jit.ENABLED:
        pytest.skip("the kernels run as plain Python (SHROUDFAN_NO_JIT)")


def test_the_warmup_leaves_the_nodes_nothing_to_compile():
    _numba()
    got = _run_check()
    assert got["kernels"] > 20, f"only {got['kernels']} numba dispatchers found in shroudfan_sim"
    gained = "\n".join(f"{k}: {s}" for k, sigs in got["gained"].items() for s in sigs)
    assert not got["gained"], "the warm-up misses kernel signatures the nodes use:\n" + gained


def test_the_check_sees_what_a_warmup_left_out():
    # without the warm-up's parts the nodes' paths add signatures, and the check names them
    _numba()
    from shroudfan_sim.scenarios import warmup

    got = _run_check(*(name for name, _ in warmup.parts()))
    assert any("step_batch" in k for k in got["gained"]), got
    assert any("evaluate_euler_batch" in k for k in got["gained"]), got


_FIRST_CALL = (
    "import json; from shroudfan_sim.model import atmosphere as a; a.isa(100.0); "
    "s = a.isa.stats; print(json.dumps([sum(s.cache_hits.values()), "
    "sum(s.cache_misses.values())]))"
)


def _first_call(copy, cache):
    """(cache hits, cache misses) of a kernel's first call (atmosphere.isa) in a fresh
    interpreter running the shroudfan_sim of the directory ``copy``, numba's cache in ``cache``."""
    env = dict(os.environ, PYTHONPATH=str(copy), NUMBA_CACHE_DIR=str(cache))
    env.pop("SHROUDFAN_NO_JIT", None)
    r = subprocess.run(
        [sys.executable, "-c", _FIRST_CALL],
        cwd=str(cache), env=env, capture_output=True, text=True, timeout=300,
    )
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return tuple(json.loads(r.stdout.strip().splitlines()[-1]))


def test_the_source_tree_takes_the_kernels_warmed_for_the_installed_copy(tmp_path):
    """numba keys its cache by the directory of the source file: the suite (the source tree)
    did not find what `make setup` warmed for the pip install and compiled it again in each
    worker's first SimCore (the first bridge tests of test_ardupilot.py: 31 s each in the CI
    runs, 0.5 s alone).  warmup.seed_cache (test/conftest.py, before the workers start) gives
    the tree the installed copy's entries, and its first call loads them."""
    _numba()
    from shroudfan_sim.scenarios import warmup

    site = tmp_path / "site"  # the pip install's copy of the same files
    shutil.copytree(
        os.path.join(ROOT, "shroudfan_sim"), site / "shroudfan_sim",
        ignore=shutil.ignore_patterns("__pycache__"),
    )
    warmed = tmp_path / "warmed"
    warmed.mkdir()
    assert _first_call(site, warmed) == (0, 1)  # compiled for the installed copy
    seeded = tmp_path / "seeded"
    shutil.copytree(warmed, seeded)
    assert _first_call(ROOT, warmed) == (0, 1)  # the tree: not found, compiled again
    tree = os.path.join(ROOT, "shroudfan_sim")
    assert warmup.seed_cache(site / "shroudfan_sim", tree, str(seeded)) == 1
    assert _first_call(ROOT, seeded) == (1, 0)  # the tree: loaded
    assert warmup.seed_cache(site / "shroudfan_sim", tree, str(seeded)) == 0  # (had it)


def test_the_warm_command_says_what_it_compiled():
    _numba()
    from shroudfan_sim.cli import main as cli_main
    from shroudfan_sim.scenarios import warmup

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert cli_main.main(["warm"]) == 0
    text = buf.getvalue()
    for name, _ in warmup.parts():
        assert name in text, text
    assert "kernel signatures" in text and text.rstrip().splitlines()[-1].startswith("warm:"), text


if __name__ == "__main__":
    with contextlib.redirect_stdout(sys.stderr):  # (stdout: the one JSON line)
        res = check(tuple(sys.argv[1:]))
    print(json.dumps(res))
