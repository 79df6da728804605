"""Deck landing on the model alone (no ROS): the scenario, its autopilot and its report.

A frigate (world/ship.py) steams at 10 kn through a seaway of a given sea state; the wind over
the deck (speed, direction off the bow) carries turbulence (MIL-F-8785C) and the hangar's
air-wake (world/wind.py).  The vehicle starts astern of the ship, moving with it, and the
reference autopilot flies the procedure of config/landing.yaml: approach to a station above
the landing spot, descent to a low hover that tracks the deck, a wait for a quiescent deck,
a firm touchdown, flat pitch on the deck.  The autopilot reads its own state (an ideal
navigation solution), the ship's deck motion (what ship_node publishes) and its position
relative to the deck from the deck_relative sensor (world/sensors.py, with noise and latency).

The landing report is computed from the true motion: touchdown time, sink rate and speed along
the deck relative to the deck at first contact, position error from the spot, tilt and yaw
relative to the deck, peak gear load, bounce, rim strike, slide and tip on the deck; pass or
fail against the limits of config/landing.yaml, with the reasons.

``fly_batch(cases)`` flies N landings in lock-step through sim.engine (the compiled batch
kernels), each vehicle with its own environment row (its ship's deck plane or the sea beyond
the flight deck, and its wind), the autopilot vectorised across the vehicles.  ``fly(case)``
is one of them.  The autopilot lives in control/deck_autopilot.py, the report in
scenarios/landing_report.py (their names are re-exported here).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np

from ..control.autopilot import TrimLQR
from ..control.deck_autopilot import DeckLandingAutopilot, DeckMotionMonitor, Phase
from ..control.deck_autopilot import heading_matrix
from ..world import ship as shipmod
from ..model import trim as trim_mod
from ..world import wind as windmod
from ..model.frames import euler_to_dcm, quat_to_dcm_batch, tilt_from_dcm
from ..model.params import ParameterError, config_file, read_yaml, validate_leaves
from ..model.schema import Field, finite, interval, nonneg, open_interval, positive, within
from ..sim.engine import Engine, FlightDeck
from ..world.sensors import DeckRelative
from ..world.wind_batch import WindBatch
from ..model.slots import CONTROLS, ENV, OUT, STATE
from ..model.vehicle import Vehicle, make_env, make_state
from .landing_report import HISTORY, TouchdownMonitor, gear_limit_load, history_of
from .landing_report import record_history, report_text, write_history_csv

# what other modules take from here (the autopilot and the report live in their own)
__all__ = [
    "DeckLandingAutopilot",
    "DeckMotionMonitor",
    "HISTORY",
    "LandingCase",
    "LandingResult",
    "Phase",
    "Start",
    "TouchdownMonitor",
    "environment",
    "fly",
    "fly_batch",
    "gear_limit_load",
    "history_of",
    "load_config",
    "load_config_tree",
    "record_history",
    "regulator",
    "report_text",
    "start_of",
    "write_history_csv",
]


SCENARIO_DURATION_MAX = 3600.0  # s, the longest landing scenario flown (scenario.duration)

# the schema (model.schema.Field rows: dotted key, unit, shape, check) of config/landing.yaml
SCHEMA = [
    Field("ship.speed", "m/s", (), nonneg),
    Field("ship.wave_from_relative", "deg", (), finite),
    Field("approach.start_offset", "m", (3,), finite),
    Field("approach.speed", "m/s", (), positive),
    Field("approach.min_time", "s", (), positive),
    Field("station.height", "m", (), positive),
    Field("station.min_time", "s", (), nonneg),
    Field("station.tracker_frequency", "rad/s", (), positive),
    Field("station.tracker_damping", "1", (), positive),
    Field("station.integral_weights", "1/(m^2 s^2)", (3,), nonneg),
    Field("station.integral_limit", "m s", (), positive),
    Field("station.position_weights", "1/m^2", (3,), positive),
    Field("descent.low_hover_height", "m", (), positive),
    Field("descent.rate", "m/s", (), positive),
    Field("descent.blend_time", "s", (), positive),
    Field("descent.dwell", "s", (), nonneg),
    Field("descent.max_wait", "s", (), nonneg),
    Field("descent.position_gate", "m", (), positive),
    Field("quiescence.window", "s", (), positive),
    Field("quiescence.heave_rate", "m/s", (), positive),
    Field("quiescence.tilt", "rad", (), positive),
    Field("touchdown.sink_rate", "m/s", (), positive),
    Field("touchdown.weight_on_wheels", "1", (), open_interval(0.0, 1.0)),
    Field("touchdown.flat_pitch", "rad", (), finite),
    Field("touchdown.settle_time", "s", (), positive),
    # at most an hour: the longest landing flown is about 35 s (config/landing.yaml's 60 s
    # leaves the wait for a quiescent deck), an hour is sixty of them; fly_batch holds the
    # history of every step (1e9 s at 400 Hz tried to allocate 745 GiB: 3600 s is 2.7 MB)
    Field("scenario.duration", "s", (), interval(0.0, SCENARIO_DURATION_MAX, "(]")),
    # sim_node's rate_hz range (10-4000 Hz): the integration rate the autopilot is tuned at
    Field("scenario.rate", "Hz", (), within(10.0, 4000.0)),
    Field("scenario.control_rate", "Hz", (), positive),
    Field("limits.sink_rate", "m/s", (), positive),
    Field("limits.lateral_speed", "m/s", (), positive),
    Field("limits.position_error", "m", (), positive),
    Field("limits.attitude", "rad", (), positive),
    Field("limits.bounce_height", "m", (), nonneg),
    Field("limits.slide", "m", (), nonneg),
    Field("limits.tip", "rad", (), positive),
]


def load_config(path=None) -> dict:
    """{dotted key: value} of config/landing.yaml (default: the packaged one), validated."""
    if isinstance(path, dict):
        return path
    path = path or config_file("landing.yaml")
    tree = read_yaml(path, "landing file")
    return load_config_tree(tree)


def load_config_tree(tree) -> dict:
    """Validate a parsed landing YAML tree (errors name the dotted key)."""
    if not isinstance(tree, dict):
        raise ParameterError("the landing file must be a mapping at its top level")
    cfg = validate_leaves(tree, SCHEMA)
    r = cfg["scenario.rate"] / cfg["scenario.control_rate"]
    if abs(r - round(r)) > 1e-9 or round(r) < 1:
        raise ParameterError("'scenario.control_rate' must divide 'scenario.rate'")
    return cfg


@dataclass(frozen=True)
class LandingCase:
    """One landing: the sea, the wind over the deck, the seed of its random realisations
    (waves, turbulence, sensor noise) and its dispersions."""

    sea_state: int = 4
    wod_speed: float = 15.0  # m/s, free wind over the deck at hangar-roof height
    wod_direction: float = 30.0  # deg off the bow the wind comes from, + starboard
    seed: int = 0
    start_offset: tuple | None = None  # (aft, right, up) m from the spot; None: config
    gust: float = 0.0  # m/s, 1-cosine gust across the deck (from starboard) in the low hover
    gust_duration: float = 2.0  # s
    sensor_noise: float = 1.0  # scale of the deck_relative noise (0: perfect)
    turbulence: str = "dryden"  # or "von_karman", "none"
    airwake: str = "builtin"  # or "none", or a gridded air-wake file

    def inputs(self) -> dict:
        d = asdict(self)
        if d["start_offset"] is not None:
            d["start_offset"] = list(d["start_offset"])
        return d


@dataclass
class LandingResult:
    case: LandingCase
    report: dict
    history: dict | None = None  # time histories at the control rate (record=True)


# --------------------------------------------------------------------------------------
# flying


@dataclass
class _Env:
    """One landing's ship, wind and its spot's motion sampled at the control rate."""

    ship: object
    wind: object
    spot: object  # ship.DeckState over the control times
    plane: object = None  # its ground_plane() (None: computed from spot)


def _regulator(vehicle, cond, cfg, cache):
    """The landing regulator of a station-keeping condition, designed at the condition rounded
    to its cache key (so a landing does not depend on which case of a batch came first); the
    cache is per process and keyed on the vehicle's parameters, at most 512 designs."""
    weights = tuple(float(w) for w in cfg["station.integral_weights"])
    pos = tuple(float(w) for w in cfg["station.position_weights"])
    speed, heading = round(cond.speed, 3), round(cond.heading, 4)
    wind = tuple(round(w, 2) for w in cond.wind)
    key = (hash(vehicle.P.tobytes()), speed, heading, wind, weights, pos)
    if key not in cache:
        if len(cache) >= 512:
            cache.clear()
        rounded = trim_mod.TrimCondition(speed=speed, heading=heading, wind=wind)
        cache[key] = TrimLQR(vehicle, rounded, integral_weights=weights, position_weights=pos)
    return cache[key]


_REGULATORS: dict = {}  # per process: the design of one condition is reused by every case


@dataclass(frozen=True)
class Start:
    """Where a landing starts: astern of the spot, moving with the ship, trimmed in the mean
    wind there."""

    position_ned: np.ndarray  # c.g., NED (m)
    rel: np.ndarray  # the same relative to the spot, heading frame (x fwd, y stbd, z down)
    spot_mean_ned: np.ndarray  # the spot's mean position at t = 0 (no wave motion)
    ship_velocity: np.ndarray  # NED (m/s)
    wind: np.ndarray  # mean wind at the start, NED (m/s)
    condition: object  # trim.TrimCondition of the station keeping (the regulator's design)
    R: float  # rotor radius (m)


def start_of(case: LandingCase, ev, cfg, R) -> Start:
    """The start of a case in its environment ``ev`` (R: the vehicle's rotor radius, m)."""
    off = np.asarray(
        case.start_offset if case.start_offset is not None else cfg["approach.start_offset"],
        dtype=float,
    )
    rel = np.array([-off[0], off[1], -off[2]])
    ship = ev.ship
    track0, vship = ship.mean_track(0.0)
    Rh = heading_matrix(ship.heading)
    spot_mean = track0 + Rh @ ship.spot_lever
    p0 = spot_mean + Rh @ rel
    W = ev.wind.mean.velocity(max(-p0[2], 0.0))
    cond = trim_mod.TrimCondition(
        speed=float(np.linalg.norm(vship)),
        heading=ship.heading,
        wind=tuple(float(w) for w in W),
    )
    return Start(p0, rel, spot_mean, np.asarray(vship, dtype=float), W, cond, float(R))


def regulator(vehicle, condition, cfg):
    """The landing regulator (TrimLQR with integral action) of a station-keeping condition,
    from the per-process cache."""
    return _regulator(vehicle, condition, cfg, _REGULATORS)


SHIP_CACHE = 32  # ships (and their spot motions) kept per process: a cell's seeds, and more


def _ship_motion(case: LandingCase, cfg, times, grid=False):
    """(ship, its spot's DeckState at ``times``, its deck planes then): built once per process
    for each sea, ship speed, wave direction, seed and times (the seed k of every cell of a
    campaign is the same sea: common random numbers), the same arrays each time (a cache of
    the same computation: the same bits).  The ship's motion at 6,001 control times is
    3 million sines and cosines (512 wave components); ``grid``: the times a chunk of evenly
    spaced ones, the motion by the phasors' rotation (world.ship Ship._basis)."""
    t = np.asarray(times, dtype=float)
    key = (
        int(case.sea_state),
        float(cfg["ship.speed"]),
        float(cfg["ship.wave_from_relative"]),
        int(case.seed),
        t.shape,
        hash(t.tobytes()),
        bool(grid),
    )
    got = _SHIPS.get(key)
    if got is None:
        ship = shipmod.Ship(
            sea_state=case.sea_state,
            speed=cfg["ship.speed"],
            heading=0.0,
            wave_from_relative=math.radians(cfg["ship.wave_from_relative"]),
            seed=case.seed,
        )
        spot = ship.spot(t, grid)
        got = (ship, spot, spot.ground_plane())
        for a in (*vars(spot).values(), got[2]):
            if isinstance(a, np.ndarray):
                a.flags.writeable = False  # shared by the landings of the process
        if len(_SHIPS) >= SHIP_CACHE:
            _SHIPS.pop(next(iter(_SHIPS)))  # the oldest
        _SHIPS[key] = got
    return got


_SHIPS: dict = {}  # per process: _ship_motion's ships, in the order they were built


def environment(case: LandingCase, cfg, times, grid=False):
    """The case's ship, wind and spot motion at ``times`` (control times of the landing;
    ``grid``: _ship_motion's)."""
    ship, spot, plane = _ship_motion(case, cfg, times, grid)
    gusts = ()
    if case.gust != 0.0:
        # across the deck from starboard (ship heading 0: from the east), in the low hover
        gusts = (
            windmod.Gust(
                (0.0, -float(case.gust), 0.0), _gust_start(cfg), float(case.gust_duration)
            ),
        )
    wind = windmod.wind_for_wod(
        ship,
        float(case.wod_speed),
        math.radians(float(case.wod_direction)),
        turbulence=None if case.turbulence == "none" else case.turbulence,
        airwake=None if case.airwake == "none" else case.airwake,
        seed=case.seed,
        gusts=gusts,
    )
    return _Env(ship, wind, spot, plane)


def _gust_start(cfg):
    """A little after the low hover begins (with the configured approach distance)."""
    off = np.asarray(cfg["approach.start_offset"], dtype=float)
    st = np.array([0.0, 0.0, cfg["station.height"]])
    t_app = max(cfg["approach.min_time"], float(np.linalg.norm(off - st)) / cfg["approach.speed"])
    t_desc = (cfg["station.height"] - cfg["descent.low_hover_height"]) / cfg["descent.rate"]
    return t_app + cfg["station.min_time"] + max(t_desc, cfg["descent.blend_time"]) + 0.5


@dataclass
class _Spots:
    """The batch's spot motion at the control times, stacked once: (times, vehicles, ...)."""

    position: np.ndarray  # (T, N, 3) NED
    velocity: np.ndarray  # (T, N, 3)
    omega: np.ndarray  # (T, N, 3) deck rates, NED
    quat: np.ndarray  # (T, N, 4) deck -> NED
    C: np.ndarray  # (T, N, 3, 3) deck -> NED
    tilt: np.ndarray  # (T, N) of the deck normal from the vertical
    yaw: np.ndarray  # (T, N)
    plane: np.ndarray  # (T, N, GROUND.N) the deck plane through the spot


def spots_of(envs) -> _Spots:
    """The spot motion of these environments at their control times, stacked (_Spots)."""
    def stack(name):
        return np.stack([getattr(ev.spot, name) for ev in envs], axis=1)

    quat = stack("quat")
    C = quat_to_dcm_batch(quat)
    return _Spots(
        position=stack("position"),
        velocity=stack("velocity"),
        omega=stack("omega_ned"),
        quat=quat,
        C=C,
        tilt=tilt_from_dcm(C),
        yaw=np.stack([ev.spot.euler[:, 2] for ev in envs], axis=1),
        plane=np.stack(
            [
                ev.spot.ground_plane() if getattr(ev, "plane", None) is None else ev.plane
                for ev in envs
            ],
            axis=1,
        ),
    )


_POS, _GROUND = STATE.slice("position"), ENV.slice("ground")
SEA_HEIGHT = 0.0  # m, ENU: the mean sea surface beyond the flight deck


def start_batch(cases, envs, planes, veh, cfg):
    """The batch at t = 0 (``planes``: the deck planes then): each vehicle astern of its spot,
    moving with its ship, trimmed in the mean wind there; (X, E, the autopilot)."""
    n = len(cases)
    X = np.zeros((n, STATE.N))
    E = np.zeros((n, ENV.N))
    regs, start_rel, psi = [], [], []
    for i, (c, ev) in enumerate(zip(cases, envs)):
        st = start_of(c, ev, cfg, R=veh.params.R)
        reg = regulator(veh, st.condition, cfg)
        regs.append(reg)
        start_rel.append(st.rel)
        psi.append(ev.ship.heading)
        Ct = euler_to_dcm(reg.euler_trim[0], reg.euler_trim[1], ev.ship.heading)
        X[i] = make_state(
            position_ned=st.position_ned,
            velocity_body=Ct.T @ st.ship_velocity,
            euler=(reg.euler_trim[0], reg.euler_trim[1], ev.ship.heading),
        )
        E[i] = make_env(planes[i], wind_ned=st.wind)
    return X, E, DeckLandingAutopilot(veh, regs, psi, start_rel, cfg)


def fly_substeps(engine, mon, a, t, sub, Xa, Ua, Uc, Ea, Oa, fast, spot, phase, over):
    """The sub-steps of one control step of the vehicles ``a`` (their rows Xa, Ua, Ea, Oa,
    stepped in place by the engine toward the commands Uc): the touchdown monitor of the
    ``fast`` ones at every sub-step, of all at the last; (its figures, not diverged).  ``t``
    is the control step's start, one time for all or one per vehicle of ``a`` (rl/: each
    sub-environment has its own clock)."""
    sp, sv, om, dC = spot
    live = np.ones(a.size, dtype=bool)
    every = np.arange(a.size)
    cnf = OUT.I.contact_normal_force
    for j in range(sub):
        _, health = engine.step(Xa, Ua, Uc, Ea, Oa, 1)
        bad = health.diverged & live
        mon.diverged[a[bad]] = True
        live &= ~bad
        r = every if j == sub - 1 else fast
        if r.size:
            tj = (j + 1) * engine.dt
            res = mon.update_rows(
                a[r], (t if np.ndim(t) == 0 else t[r]) + tj, Xa[r], sp[r] + tj * sv[r], sv[r],
                om[r], dC[r], Oa[r, cnf], live[r], phase[r], over[r],
            )
    return res, live


def fly_batch(cases, vehicle=None, config=None, record=False, progress=None):
    """Fly the landings of ``cases`` (LandingCase) in lock-step; a LandingResult each.

    Each control step integrates only the vehicles still flying: their rows of X, U, E and
    OUT are gathered into compact arrays for the sub-steps (sim.engine: rate limits, clamp,
    divergence) and scattered back (a vehicle's motion does not depend on its batch
    neighbours, so it is the same motion).  The ground of each row is its deck plane over
    the flight deck, the sea beyond its edges (engine.FlightDeck).  The touchdown monitor
    runs at every sub-step for the vehicles that could reach the deck or the sea within the
    control step, at the control rate for the others (TouchdownMonitor.near).  A vehicle's
    report and history end at the control step it finished at (settled on the deck, ditched
    or diverged), as when it is flown alone."""
    cfg = load_config(config)
    veh = vehicle if vehicle is not None else Vehicle()
    cases = list(cases)
    n = len(cases)
    rate, crate = cfg["scenario.rate"], cfg["scenario.control_rate"]
    sub = int(round(rate / crate))
    n_ctl = int(math.ceil(cfg["scenario.duration"] * crate))
    times = np.arange(n_ctl + 1) / crate
    envs = [environment(c, cfg, times) for c in cases]
    wall0 = time.perf_counter()
    spots = spots_of(envs)
    X, E, ap = start_batch(cases, envs, spots.plane[0], veh, cfg)
    noise = np.array([c.sensor_noise for c in cases], dtype=float)  # each case's scale
    sensor = DeckRelative(n=n, seed=[c.seed for c in cases], noise=noise)
    mon = TouchdownMonitor(veh, n, cfg)
    winds = WindBatch([ev.wind for ev in envs])  # the batch's turbulence, one call a step
    OUTS = np.zeros((n, OUT.N))
    U = ap.U.copy()
    engine = Engine(veh, 1.0 / rate)
    deck = FlightDeck.of_ship(envs[0].ship, SEA_HEIGHT)  # (one ship design per batch)
    W, cnf = veh.params.values["mass.weight"], OUT.I.contact_normal_force
    rel_ned = None
    hist = {k: [] for k in HISTORY} if record else None
    active = np.ones(n, dtype=bool)
    near = np.ones(n, dtype=bool)  # monitored at every sub-step in the next control step
    end = np.full(n, n_ctl - 1)  # the control step each vehicle finished at
    forced = np.zeros(n, dtype=bool)  # the autopilot's forced touchdown, when it finished
    last = (np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3, 3)), np.zeros(n))
    for k in range(n_ctl):
        t = times[k]
        a = np.flatnonzero(active)  # the vehicles still flying
        spot_pos, deck_C = spots.position[k], spots.C[k]
        spot_vel = spots.velocity[k].copy()
        Xa, Ea = X[a], E[a]
        spot_a = (spot_pos[a], spot_vel[a], spots.omega[k, a], deck_C[a])
        # the environment rows: the deck or the sea under the vehicle, the wind at it
        over = deck.over(Xa[:, _POS], spot_a[0], spot_a[3])
        Ea[:, _GROUND] = deck.ground(over, spots.plane[k, a])
        winds.sample(Ea, Xa, t, a)
        # the sensor: vehicle pose in the deck frame, with noise and latency
        sensor.sample(t, X, spot_pos, spots.quat[k])
        for _stamp, pos_deck, _q in sensor.pop(t):
            rel_ned = np.einsum("nij,nj->ni", deck_C, pos_deck)
        if rel_ned is None:
            rel_ned = X[:, _POS] - spot_pos  # before the first message
        wow = OUTS[:, cnf] > cfg["touchdown.weight_on_wheels"] * W
        hr = OUTS[:, OUT.I.h_over_r] if k > 0 else np.full(n, np.nan)
        U_cmd = ap.command(
            t, X, rel_ned, spot_vel, spots.tilt[k].copy(), spots.yaw[k].copy(), wow, hr
        )
        Ua, Oa = U[a], OUTS[a]
        res, live = fly_substeps(
            engine, mon, a, t, sub, Xa, Ua, U_cmd[a], Ea, Oa, np.flatnonzero(near[a]),
            spot_a, ap.phase[a], over,
        )
        X[a], U[a], E[a], OUTS[a] = Xa, Ua, Ea, Oa
        active[a] = live
        near[a] = mon.near(Xa, *res, sub * engine.dt) | mon.touch[a]
        if record:
            for full, part in zip(last, res):
                full[a] = part
            # the state reached at the step's end, times[k + 1], with the phase flown into it
            # (the ROS referee's pairing: the state of t with the phase answering t - dt)
            record_history(
                hist, times[k + 1], *last, ap.phase, U[:, CONTROLS.I.collective], OUTS[:, cnf],
                spot_pos,
            )
        active &= ~mon.done
        fin = a[~active[a]]
        end[fin] = k
        forced[fin] = ap.forced[fin]
        if progress is not None:
            progress(k + 1, n_ctl)
        if not np.any(active):
            break
    forced[active] = ap.forced[active]
    wall = time.perf_counter() - wall0
    results = []
    for i, c in enumerate(cases):
        rep = mon.report(i, forced=bool(forced[i]))
        rep["inputs"] = c.inputs()
        rep["wall_s"] = wall / n
        # the history up to the step it finished at
        h = {key: v[: end[i] + 1] for key, v in hist.items()} if record else None
        results.append(LandingResult(c, rep, history_of(h, i) if record else None))
    return results


def fly(case: LandingCase = LandingCase(), vehicle=None, config=None, record=True):
    """One landing (a batch of one)."""
    return fly_batch([case], vehicle, config, record)[0]


