"""The warm-up: every compiled kernel signature (model.jit, numba) that the main job (`make run`:
sim_node + trim_node + autopilot_node) and the deck landing (`make land`: ship_node + sim_node
+ autopilot_node + the referee; `shroudfan-sim land`, the model-only landing) use, compiled
once into numba's on-disk cache or loaded from it, without ROS.  On a fresh machine a node
would otherwise compile its kernels when it first steps (a minute or more), holding sim time at
0 meanwhile.  ``make setup`` runs it (`shroudfan-sim warm`).

Each part builds what a node builds from the same defaults (config/sim.yaml, config/landing.yaml,
the landing case of `make land`) and runs it for a handful of steps: a kernel's signature is the
types of its arguments, so the same construction and the same calls give the same signatures.
The rl package's batch has a part of its own (its rows over the cores from 64 sub-environments:
dynamics.step_batch_parallel, which no node runs).  test/test_warmup.py checks that the nodes'
own code paths, the ArduPilot bridge's and the rl tasks' find nothing left to compile.

numba keys its cache by the directory of each kernel's source file: what the warm-up compiles
serves the copy of the package it ran from.  ``seed_cache`` gives another copy of the same files
(the source tree beside the pip install that `make setup` warmed) the warmed copy's entries."""

from __future__ import annotations

import glob
import math
import os
import shutil
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from . import demo, landing, scenario
from .sim_setup import sim_core
from ..control.autopilot import HoverLQR
from ..model import frames, stability, trim as trim_mod
from ..model.params import CONTROL_NAMES
from ..model.slots import STATE
from ..model.vehicle import Vehicle
from ..model.atmosphere import G0
from ..sim.engine import Engine, FlightDeck
from ..sim.simcore import SimCore
from ..world.sensor_rows import SensorRows
from ..world.sensors import load_config as load_sensor_config
from ..world.wind import Wind

_POS, _VEL, _QUAT = (STATE.slice(g) for g in ("position", "velocity", "quat"))
STEPS = 8  # publish (control) periods each part runs


@dataclass
class Part:
    """One part of the warm-up: its name, the wall time it took and the kernel signatures it
    added in this process (``compiled``: how many of those numba compiled rather than loaded
    from its cache)."""

    name: str
    seconds: float = 0.0
    cpu_seconds: float = 0.0
    signatures: list = field(default_factory=list)  # [(kernel, signature text)]
    compiled: int = 0


def dispatchers() -> dict:
    """{qualified name: numba dispatcher} of the compiled kernels of the shroudfan_sim modules
    loaded ({} without numba, or with SHROUDFAN_NO_JIT)."""
    try:
        from numba.core.dispatcher import Dispatcher
    except ImportError:
        return {}
    out = {}
    for name, mod in list(sys.modules.items()):
        if mod is None or not name.startswith("shroudfan_sim."):
            continue
        for obj in list(vars(mod).values()):
            if isinstance(obj, Dispatcher):
                f = obj.py_func
                out[f"{f.__module__}.{f.__qualname__}"] = obj
    return out


def signatures() -> dict:
    """{kernel: set of its compiled signatures} in this process."""
    return {k: set(d.signatures) for k, d in dispatchers().items()}


def _misses():
    # numba counts a signature it had to compile (not found in its cache) per dispatcher
    return {k: sum(getattr(d, "_cache_misses", {}).values()) for k, d in dispatchers().items()}


# -- the parts ----------------------------------------------------------------------------------
def _trim(veh):
    """trim_node: the hover trim it solves at start, a solve of a condition (heading ENU, in
    ground effect, with its modes) and the REP 103 attitude of its reply."""
    trim_mod.trim(veh, trim_mod.TrimCondition(0.0))
    cond = trim_mod.TrimCondition(
        speed=5.0,
        h_over_r=2.0,
        epsilon=0.0,
        gamma=0.0,
        heading=frames.ned_heading_from_enu_yaw(0.0),
    )
    tr = trim_mod.trim(veh, cond)
    stability.modes_dict(veh, tr)
    a = tr.to_dict()["attitude"]
    q = frames.quat_ned_frd_to_enu_flu(
        np.array(frames.quat_from_euler(a["roll"], a["pitch"], a["yaw"]))
    )
    frames.euler_from_quat(*q)


def _odom_state(p_enu, q_enu_flu, v_flu, w_flu):
    """The model state of an Odometry (nodes.common.odom_to_state's conversion: Python floats
    in, as a message's fields are)."""
    x = np.zeros(STATE.N)
    x[0:3] = frames.enu_to_ned([float(a) for a in p_enu])
    x[3:6] = frames.flu_to_frd([float(a) for a in v_flu])
    x[6:10] = frames.quat_enu_flu_to_ned_frd([float(a) for a in q_enu_flu])
    x[10:13] = frames.flu_to_frd([float(a) for a in w_flu])
    return x


def _hover_lqr(veh):
    """autopilot_node's default scenario: HoverLQR toward the course's set-points from
    sim_node's default start, its status line; the launcher's status line."""
    ap = HoverLQR(veh)
    start = scenario.Start.from_defaults(veh.params.R)
    x = _odom_state((0.0, 0.0, 3.0), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    for k, hr in enumerate((None, 5.0, 1.0)):
        tgt, yaw = scenario.setpoint(0.5 * k, start)
        ap.command(x, tgt, yaw, hr)
    frames.euler_from_quat(*x[_QUAT])
    frames.euler_from_quat(1.0, 0.0, 0.0, 0.0)


def sim_parameters(overrides=None) -> dict:
    """sim_node's parameters: config/sim.yaml's defaults (floats where the file has a float),
    with ``overrides``."""
    g = scenario.sim_defaults()
    g.update(overrides or {})
    return g


def _fly_core(core, ship=None, wind=None):
    """sim_node's loop for STEPS publish periods: a command per period, the deck poses and the
    wind override ship_node sends (of ``ship``, ``wind``), the state's outputs and the sensors
    drained."""
    names = list(CONTROL_NAMES)
    if wind is not None:
        wind.reset()  # (ship_node: sim time went back)
    for k in range(STEPS):
        t = core.t
        if ship is not None and k > 0:  # (free-running: a pose stamped 0 is no time)
            p, q = ship_deck_pose(ship.spot(t))
            core.set_deck(t, tuple(float(a) for a in p), tuple(float(a) for a in q), "", now=t)
        if wind is not None:
            p, q, v, w = core.odom()
            x = _odom_state(p, q, v, w)
            v = frames.quat_to_dcm(x[_QUAT]) @ x[_VEL]
            u = frames.ned_to_enu(wind.velocity(t, x[_POS].copy(), v))
            core.set_wind_override(tuple(float(a) for a in u))
        core.set_controls(names, [float(a) for a in core.u_trim])
        core.step(core.lockstep_steps)
        core.odom()
        core.wind_enu()
        core.deck_pose_enu()
        core.pop_sensors()


def _sim_main(veh):
    """sim_node of the main job (config/sim.yaml: sensors on, calm, no deck edges), and with a
    Dryden turbulence (wind.turbulence:=dryden)."""
    for over in ({}, {"wind.speed": 8.0, "wind.turbulence": "dryden"}):
        g = sim_parameters(over)
        _fly_core(sim_core(veh, g))


def ship_deck_pose(spot):
    """ship_node's deck_pose of a DeckState: (position ENU, quaternion FLU -> ENU)."""
    q = frames.quat_ned_frd_to_enu_flu(np.asarray(spot.quat, dtype=float))
    return frames.ned_to_enu(spot.position), q


def ship_odom(cg):
    """ship_node's ship/odom of the c.g.'s DeckState."""
    p, q = ship_deck_pose(cg)
    v = frames.quat_to_dcm(cg.quat).T @ np.asarray(cg.velocity, dtype=float)
    return p, q, frames.frd_to_flu(v), frames.frd_to_flu(cg.omega_body)


def deck_landing_nodes(case=None, vehicle=None):
    """The scenario of the deck landing over ROS (nodes.deck_landing.scenario's): the case's
    ship, wind and start; (config, environment, start)."""
    case = case or landing.LandingCase()
    veh = vehicle or Vehicle()
    cfg = landing.load_config()
    ev = landing.environment(case, cfg, np.zeros(1))
    return cfg, ev, landing.start_of(case, ev, cfg, veh.params.R)


def _ship_node(ev):
    """ship_node: the case's ship, its deck_pose and ship/odom at a few times, the wind at the
    vehicle with turbulence and the air-wake (ship, wind)."""
    ship, mean = ev.ship, ev.wind.mean
    wind = Wind(
        speed=float(mean.speed_ref),
        direction_from=float(mean.direction_from) % (2.0 * math.pi),
        turbulence="dryden",
        ship=ship,
        airwake="builtin",
        seed=0,
    )
    x = _odom_state((0.0, -20.0, 8.0), (1.0, 0.0, 0.0, 0.0), (5.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    for k in range(STEPS):
        t = k / 50.0
        ship_deck_pose(ship.state(t, ship.spot_lever))
        ship_odom(ship.state(t, np.zeros(3)))
        v = frames.quat_to_dcm(x[_QUAT]) @ x[_VEL]
        frames.ned_to_enu(wind.velocity(t, x[_POS].copy(), v))
    return ship, wind


def _sim_deck(veh, ev, st, ship, wind):
    """sim_node of the deck landing (the node parameters of
    nodes.deck_landing.node_parameter_values): publishing at 200 Hz, the finite flight deck,
    the mean wind, deck poses and the wind override from ship_node."""
    deck = FlightDeck.of_ship(ev.ship, landing.SEA_HEIGHT)
    up = float(-st.spot_mean_ned[2])
    mean = ev.wind.mean
    g = sim_parameters(
        {
            "initial.x": float(st.position_ned[1]),
            "initial.y": float(st.position_ned[0]),
            "initial.heading": float(frames.enu_yaw_from_ned_heading(ev.ship.heading)),
            "initial.speed": float(np.linalg.norm(st.ship_velocity)),
            "initial.h_over_r": (float(-st.position_ned[2]) - up) / st.R,
            "initial.deck_height": up,
            "deck.aft_length": deck.aft,
            "deck.fore_length": 0.0,
            "deck.half_width": deck.half_width,
            "deck.beyond_height": deck.sea_height,
            "wind.speed": float(mean.speed_ref),
            "wind.direction_from": float(frames.enu_yaw_from_ned_heading(mean.direction_from)),
            "publish_rate_hz": 200.0,
            "command_timeout": 0.0,
        }
    )
    _fly_core(sim_core(veh, g), ship, wind)


def _deck_autopilot(veh, cfg, ev, st):
    """autopilot_node's deck landing (nodes.deck_landing.TopicAutopilot) and the referee's
    touchdown monitor (nodes.deck_landing.Referee) on a few states near the deck, on it and
    in the air, with the landing report and its history."""
    ship = ev.ship
    reg = landing.regulator(veh, st.condition, cfg)
    ap = landing.DeckLandingAutopilot(veh, [reg], [ship.heading], [st.rel], cfg)
    mon = landing.TouchdownMonitor(veh, 1, cfg)
    deck = FlightDeck.of_ship(ship, landing.SEA_HEIGHT)
    hist = {k: [] for k in landing.HISTORY}
    phase = np.array([int(landing.Phase.approach)])
    for k in range(STEPS):
        t = 0.01 * k
        spot = ship.spot(t)
        p, q = ship_deck_pose(spot)  # the deck_pose the autopilot reads
        qd = np.asarray(frames.quat_enu_flu_to_ned_frd([float(a) for a in q]), dtype=float)
        C = frames.quat_to_dcm(qd)
        x = _odom_state(*ship_odom(ship.state(t, np.zeros(3))))
        x[_POS] = spot.position + C @ (st.rel if k < STEPS // 2 else np.array([0.0, 0.0, -0.5]))
        rel = np.asarray(frames.flu_to_frd(frames.frd_to_flu(C.T @ (x[_POS] - spot.position))))
        U = ap.command(
            t,
            x[None],
            (C @ rel)[None],
            np.asarray(spot.velocity, dtype=float)[None],
            np.array([float(frames.tilt_from_dcm(C))]),
            np.array([frames.euler_from_quat(*qd)[2]]),
            np.array([k >= STEPS - 2]),
            np.array([math.nan if k % 2 else 1.5]),
        )
        Cs = frames.quat_to_dcm(spot.quat)
        over = deck.over(x[_POS][None], spot.position[None], Cs[None])
        contact = 0.5 * veh.params.values["mass.weight"] * (k >= STEPS - 2)
        res = mon.update(
            t, x[None], spot.position[None], spot.velocity[None], spot.omega_ned[None],
            Cs[None], np.array([contact]), np.ones(1, dtype=bool), phase, over,
        )
        landing.record_history(
            hist, t, *res, phase, np.array([U[0, 2]]), np.array([contact]), spot.position[None]
        )
    mon.report(0, forced=False)
    landing.history_of(hist, 0)


def _landing(veh):
    """The model-only landing (`shroudfan-sim land`: landing.fly) for a short scenario time."""
    cfg = dict(landing.load_config())
    cfg["scenario.duration"] = STEPS / cfg["scenario.control_rate"]
    landing.fly(landing.LandingCase(), veh, cfg, record=True)


def _demo():
    """The demo (`shroudfan-sim demo`) for a few control periods, as fast as it goes."""
    demo.fly(duration=0.05, real_time_factor=0.0, out=lambda _text: None)


def _rl_batch(veh):
    """The kernels of the rl package's batch (rl/flight.py; not imported here: it stands above
    the scenarios), as it runs from 64 sub-environments: its rows spread over the cores
    (Engine(parallel=True): dynamics.step_batch_parallel), each row's sensors on its own
    clock (world.sensor_rows.SensorRows) and the deck landing's spot motion on a grid of
    control times (world.ship Ship.spot(t, grid=True)); two rows of a hover (a kernel's
    signature is the arrays' types, not their length)."""
    landing.environment(landing.LandingCase(), landing.load_config(), np.arange(51) * 0.02,
                        grid=True)
    core = SimCore(veh, command_timeout=0.0)
    X, U, E, OUT = (np.repeat(a, 2, axis=0) for a in (core.X, core.U[None], core.E, core.OUT))
    engine = Engine(veh, core.dt, parallel=True)
    rows = SensorRows(load_sensor_config(None), 2, veh.params.values["mass.weight"] / G0,
                      8 * core.dt)
    for i in range(2):
        rows.reset_row(i, i)
    spot, quat = np.zeros((2, 3)), np.tile([1.0, 0.0, 0.0, 0.0], (2, 1))
    idx = np.arange(2)
    for k in range(STEPS):
        engine.step(X, U, U.copy(), E, OUT, 8)
        rows.sample(idx, np.full(2, k * 8 * core.dt), X, OUT, E, spot, quat)
        rows.deliver(idx, np.full(2, k * 8 * core.dt))


def parts():
    """[(name, function of no argument)]: the warm-up's parts, in order (each runs alone too:
    what a deck part needs is made when first needed)."""
    veh = Vehicle()
    deck = {}

    def scenario_of_the_deck():
        if "ev" not in deck:
            deck["cfg"], deck["ev"], deck["st"] = deck_landing_nodes(vehicle=veh)
        return deck

    def ship():
        d = scenario_of_the_deck()
        if "ship" not in d:
            d["ship"], d["wind"] = _ship_node(d["ev"])
        return d

    def sim_deck():
        d = ship()
        _sim_deck(veh, d["ev"], d["st"], d["ship"], d["wind"])

    def deck_autopilot():
        d = scenario_of_the_deck()
        _deck_autopilot(veh, d["cfg"], d["ev"], d["st"])

    return [
        ("trim (trim_node)", lambda: _trim(veh)),
        ("HoverLQR (autopilot_node)", lambda: _hover_lqr(veh)),
        ("sim core, sensors, wind (sim_node)", lambda: _sim_main(veh)),
        ("deck-landing scenario", scenario_of_the_deck),
        ("ship, air-wake (ship_node)", ship),
        ("sim core, flight deck, deck poses, wind override (sim_node, deck landing)", sim_deck),
        ("deck-landing autopilot and referee", deck_autopilot),
        ("landing (model only)", lambda: _landing(veh)),
        ("demo", _demo),
        ("rl batch kernels: rows over the cores, each row's sensors (rl/flight.py)",
         lambda: _rl_batch(veh)),
    ]


def warm(out=None, skip=()) -> list:
    """Run every part (but those named in ``skip``); a Part each.  ``out(part)``, if given, is
    called as each one ends."""
    done = []
    for name, fn in parts():
        if name in skip:
            continue
        before, misses = signatures(), _misses()
        wall, cpu = time.perf_counter(), time.process_time()
        fn()
        part = Part(name, time.perf_counter() - wall, time.process_time() - cpu)
        after, misses_after = signatures(), _misses()
        part.signatures = sorted(
            (k, str(s)) for k, sigs in after.items() for s in sigs - before.get(k, set())
        )
        part.compiled = sum(misses_after[k] - misses.get(k, 0) for k in misses_after)
        done.append(part)
        if out is not None:
            out(part)
    return done


def kernel_cache_dirs(package, cache_dir=None) -> dict:
    """{directory relative to ``package`` (a copy's shroudfan_sim directory): numba's cache
    directory of its kernels}, for each source directory of the copy: numba keys its on-disk
    cache by the directory of each kernel's source file.  ``cache_dir``: numba's (model.jit's)
    by default; {} without numba or a cache directory."""
    try:
        import numba
        from numba.core.caching import _CacheLocator
    except ImportError:
        return {}
    from ..model import jit

    cache_dir = cache_dir or numba.config.CACHE_DIR
    if not jit.ENABLED or not cache_dir:
        return {}
    dirs = {}
    for here, _, files in os.walk(package):
        if "__pycache__" in here or not any(f.endswith(".py") for f in files):
            continue
        path = os.path.join(os.path.abspath(here), "x.py")
        dirs[os.path.relpath(here, package)] = os.path.join(
            cache_dir, _CacheLocator.get_suitable_cache_subpath(path)
        )
    return dirs


def seed_cache(warmed, other, cache_dir=None) -> int:
    """Give the copy ``other`` of the package (its shroudfan_sim directory) the numba cache
    entries of the copy ``warmed`` it has none of (kernel_cache_dirs: a second copy of the same
    files would compile every kernel again; the test suite imports the source tree, `make
    setup` warms the pip install).  An entry serves only the same source (numba checks it
    against a hash of the file): a copied entry of a file that differs is compiled again, as
    without it.  Returns the number of kernels whose entries were copied (0 without numba)."""
    sources = kernel_cache_dirs(warmed, cache_dir)
    copied = 0
    for rel, dst in kernel_cache_dirs(other, cache_dir).items():
        src = sources.get(rel)
        if src is None:
            continue
        for index in sorted(glob.glob(os.path.join(glob.escape(src), "*.nbi"))):
            name = os.path.basename(index)
            if os.path.exists(os.path.join(dst, name)):
                continue  # (fresh or stale: numba's to judge)
            os.makedirs(dst, exist_ok=True)
            data = glob.glob(os.path.join(glob.escape(src), glob.escape(name[:-4]) + ".*.nbc"))
            for f in [*data, index]:  # the index last: it names data files already there
                _copy_atomic(f, os.path.join(dst, os.path.basename(f)))
            copied += 1
    return copied


def _copy_atomic(src, dst):
    """Copy a file so that a process reading ``dst`` meanwhile sees it whole or not at all."""
    tmp = f"{dst}.{os.getpid()}.tmp"
    shutil.copy2(src, tmp)
    os.replace(tmp, dst)
