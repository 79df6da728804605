"""Deck landing on the model alone (no ROS): the scenario, its autopilot and its report.

A frigate (model/ship.py) steams at 10 kn through a seaway of a given sea state; the wind over
the deck (speed, direction off the bow) carries turbulence (MIL-F-8785C) and the hangar's
air-wake (model/wind.py).  The vehicle starts astern of the ship, moving with it, and the
reference autopilot flies the procedure of config/landing.yaml: approach to a station above
the landing spot, descent to a low hover that tracks the deck, a wait for a quiescent deck,
a firm touchdown, flat pitch on the deck.  The autopilot reads its own state (an ideal
navigation solution), the ship's deck motion (what ship_node publishes) and its position
relative to the deck from the deck_relative sensor (model/sensors.py, with noise and latency).

The landing report is computed from the true motion: touchdown time, sink rate and speed along
the deck relative to the deck at first contact, position error from the spot, tilt and yaw
relative to the deck, peak gear load, bounce, rim strike, slide and tip on the deck; pass or
fail against the limits of config/landing.yaml, with the reasons.

``fly_batch(cases)`` flies N landings in lock-step through the compiled batch kernels, each
vehicle with its own environment row (its ship's deck plane and its wind), the autopilot
vectorised across the vehicles.  ``fly(case)`` is one of them.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass
from enum import IntEnum

import numpy as np

from ..control.autopilot import Gains, TrimLQR, track_batch
from ..model import dynamics as dyn
from ..model.contact import contact_points
from ..model import ground as gnd
from ..model.atmosphere import G0
from ..world import ship as shipmod
from ..model import trim as trim_mod
from ..world import wind as windmod
from ..model.frames import euler_from_dcm_batch, euler_to_dcm, quat_to_dcm_batch
from ..model.params import ParameterError, config_file, read_yaml, validate_leaves
from ..model.params import _any as _finite, _nonneg, _open, _pos
from ..world.sensors import DeckRelative
from ..model.slots import CONTROLS, ENV, GROUND, OUT, STATE
from ..model.vehicle import Vehicle, make_env, make_state


class Phase(IntEnum):
    approach = 0
    station = 1
    descent = 2
    low_hover = 3
    touchdown = 4
    on_deck = 5


# (dotted key, unit, shape, check, what the check is) of config/landing.yaml
SCHEMA = [
    ("ship.speed", "m/s", (), _nonneg, ">= 0"),
    ("ship.wave_from_relative", "deg", (), _finite, "finite"),
    ("approach.start_offset", "m", (3,), _finite, "finite"),
    ("approach.speed", "m/s", (), _pos, "> 0"),
    ("approach.min_time", "s", (), _pos, "> 0"),
    ("station.height", "m", (), _pos, "> 0"),
    ("station.min_time", "s", (), _nonneg, ">= 0"),
    ("station.tracker_frequency", "rad/s", (), _pos, "> 0"),
    ("station.tracker_damping", "1", (), _pos, "> 0"),
    ("station.integral_weights", "1/(m^2 s^2)", (3,), _nonneg, ">= 0"),
    ("station.integral_limit", "m s", (), _pos, "> 0"),
    ("station.position_weights", "1/m^2", (3,), _pos, "> 0"),
    ("descent.low_hover_height", "m", (), _pos, "> 0"),
    ("descent.rate", "m/s", (), _pos, "> 0"),
    ("descent.blend_time", "s", (), _pos, "> 0"),
    ("descent.dwell", "s", (), _nonneg, ">= 0"),
    ("descent.max_wait", "s", (), _nonneg, ">= 0"),
    ("descent.position_gate", "m", (), _pos, "> 0"),
    ("quiescence.window", "s", (), _pos, "> 0"),
    ("quiescence.heave_rate", "m/s", (), _pos, "> 0"),
    ("quiescence.tilt", "rad", (), _pos, "> 0"),
    ("touchdown.sink_rate", "m/s", (), _pos, "> 0"),
    ("touchdown.weight_on_wheels", "1", (), _open(0.0, 1.0), "in (0, 1)"),
    ("touchdown.flat_pitch", "rad", (), _finite, "finite"),
    ("touchdown.settle_time", "s", (), _pos, "> 0"),
    ("scenario.duration", "s", (), _pos, "> 0"),
    ("scenario.rate", "Hz", (), _pos, "> 0"),
    ("scenario.control_rate", "Hz", (), _pos, "> 0"),
    ("limits.sink_rate", "m/s", (), _pos, "> 0"),
    ("limits.lateral_speed", "m/s", (), _pos, "> 0"),
    ("limits.position_error", "m", (), _pos, "> 0"),
    ("limits.attitude", "rad", (), _pos, "> 0"),
    ("limits.bounce_height", "m", (), _nonneg, ">= 0"),
    ("limits.slide", "m", (), _nonneg, ">= 0"),
    ("limits.tip", "rad", (), _pos, "> 0"),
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
# the autopilot's procedure, vectorised over N vehicles


class DeckMotionMonitor:
    """Running RMS (first-order, time constant ``window``) of the spot's vertical velocity
    and of the deck's tilt: the deck is quiescent when both are below their limits."""

    def __init__(self, n, cfg):
        self.tau = cfg["quiescence.window"]
        self.w_lim = cfg["quiescence.heave_rate"]
        self.tilt_lim = cfg["quiescence.tilt"]
        self.w2 = np.full(n, np.nan)
        self.tilt2 = np.full(n, np.nan)

    def update(self, dt, heave_rate, tilt):
        a = min(1.0, dt / self.tau)
        first = np.isnan(self.w2)
        self.w2 = np.where(first, heave_rate**2, self.w2 + a * (heave_rate**2 - self.w2))
        self.tilt2 = np.where(first, tilt**2, self.tilt2 + a * (tilt**2 - self.tilt2))
        return (np.sqrt(self.w2) < self.w_lim) & (np.sqrt(self.tilt2) < self.tilt_lim)


def _heading_matrix(psi):
    c, s = np.cos(psi), np.sin(psi)
    R = np.zeros(np.shape(psi) + (3, 3))
    R[..., 0, 0], R[..., 0, 1] = c, -s
    R[..., 1, 0], R[..., 1, 1] = s, c
    R[..., 2, 2] = 1.0
    return R


def _min_jerk(s):
    """Position and rate (per unit time fraction) of the minimum-jerk profile 0 -> 1."""
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s * s), 30.0 * s * s * (1.0 - s) ** 2


class DeckLandingAutopilot:
    """The landing procedure for N vehicles (one TrimLQR each, designed at its station-keeping
    condition: moving with its ship in its mean wind).

    Each control step takes the vehicles' states, the latest deck_relative positions (NED,
    vehicle minus spot, from the sensor's deck-frame measurement and the deck attitude), the
    spot's velocity and the deck's tilt (ship data), weight on wheels and h/R; it returns the
    controls and advances the phases."""

    def __init__(self, vehicle, regulators, ship_heading, start_rel, cfg):
        self.cfg = cfg
        self.n = n = len(regulators)
        self.gains = Gains.stack(regulators)
        self.psi = np.asarray(ship_heading, dtype=float) * np.ones(n)
        self.Rh = _heading_matrix(self.psi)
        self.start_rel = np.asarray(start_rel, dtype=float).reshape(n, 3)  # heading frame
        self.phase = np.full(n, int(Phase.approach))
        self.t_phase = np.zeros(n)
        self.forced = np.zeros(n, dtype=bool)
        self.monitor = DeckMotionMonitor(n, cfg)
        self.pos_f = None
        self.vel_f = None
        self.integral = np.zeros((n, 3))
        self.t_last = None
        dist = np.linalg.norm(self.start_rel - self._station(), axis=1)
        self.t_approach = np.maximum(cfg["approach.min_time"], dist / cfg["approach.speed"])
        self.flat = np.array(vehicle.params.control_limits[:, 0] * 0.0)
        self.flat[CONTROLS.I.collective] = cfg["touchdown.flat_pitch"]
        self.U = self.gains.u_trim.copy()

    def _station(self):
        return np.array([0.0, 0.0, -self.cfg["station.height"]])

    def _enter(self, mask, phase, t):
        self.phase = np.where(mask, int(phase), self.phase)
        self.t_phase = np.where(mask, t, self.t_phase)

    def command(self, t, X, rel_ned, spot_velocity, deck_tilt, deck_yaw, wow, h_over_r):
        cfg = self.cfg
        n = self.n
        spot_meas = X[:, STATE.slice("position")] - rel_ned  # the spot as measured
        if self.pos_f is None:
            self.pos_f = spot_meas.copy()
            self.vel_f = np.asarray(spot_velocity, dtype=float).copy()
            self.vel_f[:, 2] = 0.0
            self.t_last = t
        dt = t - self.t_last
        self.t_last = t
        # alpha-beta tracker of the spot: its mean motion (no lag at constant ship velocity)
        if dt > 0:
            wn, z = cfg["station.tracker_frequency"], cfg["station.tracker_damping"]
            e = spot_meas - self.pos_f
            self.pos_f = self.pos_f + dt * (self.vel_f + 2.0 * z * wn * e)
            self.vel_f = self.vel_f + dt * wn * wn * e
        quiet = self.monitor.update(dt, spot_velocity[:, 2], deck_tilt)
        tp = t - self.t_phase
        ph = self.phase
        # phase changes
        self._enter((ph == Phase.approach) & (tp >= self.t_approach), Phase.station, t)
        ph = self.phase
        tp = t - self.t_phase
        self._enter((ph == Phase.station) & (tp >= cfg["station.min_time"]), Phase.descent, t)
        t_desc = (cfg["station.height"] - cfg["descent.low_hover_height"]) / cfg["descent.rate"]
        ph, tp = self.phase, t - self.t_phase
        self._enter(
            (ph == Phase.descent) & (tp >= max(t_desc, cfg["descent.blend_time"])),
            Phase.low_hover,
            t,
        )
        ph, tp = self.phase, t - self.t_phase
        go = (ph == Phase.low_hover) & (tp >= cfg["descent.dwell"])
        # over the spot (measured) and a quiescent deck; after max_wait the touchdown is forced
        over = np.hypot(rel_ned[:, 0], rel_ned[:, 1]) < cfg["descent.position_gate"]
        ready = quiet & over
        forced = go & ~ready & (tp >= cfg["descent.max_wait"])
        self.forced |= forced
        self._enter(go & (ready | forced), Phase.touchdown, t)
        self._enter((self.phase != Phase.on_deck) & wow, Phase.on_deck, t)
        ph, tp = self.phase, t - self.t_phase
        # reference relative to the spot, heading frame, and its rate
        rel = np.tile(self._station(), (n, 1))
        rate = np.zeros((n, 3))
        a = ph == Phase.approach
        if np.any(a):
            s, ds = _min_jerk(tp / self.t_approach)
            d = self._station() - self.start_rel
            rel[a] = (self.start_rel + s[:, None] * d)[a]
            rate[a] = (ds[:, None] * d / self.t_approach[:, None])[a]
        h_st, h_lo = cfg["station.height"], cfg["descent.low_hover_height"]
        blend = np.zeros(n)
        dsc = ph == Phase.descent
        rel[dsc, 2] = -np.maximum(h_lo, h_st - cfg["descent.rate"] * tp[dsc])
        rate[dsc, 2] = np.where(-rel[dsc, 2] > h_lo, cfg["descent.rate"], 0.0)
        blend[dsc] = np.clip(tp[dsc] / cfg["descent.blend_time"], 0.0, 1.0)
        low = ph == Phase.low_hover
        rel[low, 2] = -h_lo
        blend[low | (ph >= Phase.touchdown)] = 1.0
        td = ph == Phase.touchdown
        rel[td, 2] = -h_lo + cfg["touchdown.sink_rate"] * tp[td]
        rate[td, 2] = cfg["touchdown.sink_rate"]
        # the target: the tracked (mean) spot blended into the measured one, plus the reference
        b = blend[:, None]
        spot = self.pos_f + b * (spot_meas - self.pos_f)
        vspot = self.vel_f + b * (np.asarray(spot_velocity, dtype=float) - self.vel_f)
        target = spot + np.einsum("nij,nj->ni", self.Rh, rel)
        vel = vspot + np.einsum("nij,nj->ni", self.Rh, rate)
        # integral of the position deviation (LQI), held through the approach's transient
        hold = (ph >= Phase.station) & (ph <= Phase.touchdown)
        if dt > 0 and np.any(hold):
            dev = X[:, STATE.slice("position")] - target
            lim = cfg["station.integral_limit"]
            self.integral[hold] = np.clip(self.integral[hold] + dt * dev[hold], -lim, lim)
        # heading: the ship's mean heading, then the deck's own (it yaws in the waves)
        dyaw = (np.asarray(deck_yaw, dtype=float) - self.psi + math.pi) % (2 * math.pi) - math.pi
        yaw = self.psi + blend * dyaw
        U = track_batch(self.gains, X, target, vel, yaw, h_over_r, self.integral)
        on = ph == Phase.on_deck
        U[on] = self.flat
        self.U = U
        return U


# --------------------------------------------------------------------------------------
# the report


def gear_limit_load(vehicle, sink_rate, dt=1e-4):
    """Peak normal load (N) of the gear in a level drop onto a fixed deck at ``sink_rate``
    (m/s), all feet at once, rotor thrust balancing the weight: the gear's own limit load at
    the limit sink rate (each foot a linear spring-damper, contact.gear_stiffness/_damping)."""
    v = vehicle.params.values
    n = len(np.asarray(v["contact.gear_points"]))
    k, c = n * v["contact.gear_stiffness"], n * v["contact.gear_damping"]
    m = v["mass.weight"] / G0
    x, xd, peak = 0.0, float(sink_rate), 0.0
    while xd > 0.0 or x > 0.0:
        f = max(k * x + c * xd, 0.0)
        peak = max(peak, f)
        if xd <= 0.0:
            break
        xd -= f / m * dt
        x += xd * dt
    return peak


class TouchdownMonitor:
    """The landing figures of N vehicles, accumulated step by step from the true motion."""

    FIELDS = (
        "touchdown",
        "touchdown_time_s",
        "sink_rate_mps",
        "lateral_speed_mps",
        "position_error_m",
        "tilt_deg",
        "yaw_error_deg",
        "peak_gear_load_N",
        "peak_load_factor",
        "bounce_height_m",
        "bounces",
        "rim_strike",
        "slide_m",
        "max_tilt_on_deck_deg",
        "forced",
        "early_contact",
        "ditched",
        "diverged",
    )

    def __init__(self, vehicle, n, cfg):
        self.cfg = cfg
        self.W = vehicle.params.values["mass.weight"]
        self.load_limit = gear_limit_load(vehicle, cfg["limits.sink_rate"])
        self.gear, self.rim = contact_points(vehicle.params.values)
        # farthest contact point from the c.g. (m)
        self.reach = float(np.max(np.linalg.norm(np.vstack([self.gear, self.rim]), axis=1)))
        self.n = n
        self.touch = np.zeros(n, dtype=bool)
        self.t_td = np.full(n, np.nan)
        self.sink = np.full(n, np.nan)
        self.lateral = np.full(n, np.nan)
        self.pos_err = np.full(n, np.nan)
        self.tilt = np.full(n, np.nan)
        self.yaw_err = np.full(n, np.nan)
        self.peak = np.zeros(n)
        self.bounce = np.zeros(n)
        self.bounces = np.zeros(n, dtype=int)
        self.airborne = np.zeros(n, dtype=bool)
        self.rim_strike = np.zeros(n, dtype=bool)
        self.settle_pos = np.full((n, 3), np.nan)
        self.slide = np.zeros(n)
        self.max_tilt = np.zeros(n)
        self.diverged = np.zeros(n, dtype=bool)
        self.done = np.zeros(n, dtype=bool)
        self.early = np.zeros(n, dtype=bool)  # first contact before the final descent
        self.ditched = np.zeros(n, dtype=bool)  # down in the sea beyond the deck's edges

    def relative(self, X, spot_pos, spot_vel, omega, deck_C):
        """Per vehicle: c.g. position in the deck frame, velocity relative to the deck point
        under it (deck frame), body -> deck matrix, lowest gear and rim heights over the deck."""
        C = quat_to_dcm_batch(X[:, STATE.slice("quat")])
        p = X[:, STATE.slice("position")]
        v = np.einsum("nij,nj->ni", C, X[:, STATE.slice("velocity")])
        r = p - spot_pos
        v_deck = spot_vel + np.cross(omega, r)
        r_d = np.einsum("nji,nj->ni", deck_C, r)
        v_d = np.einsum("nji,nj->ni", deck_C, v - v_deck)
        Crel = np.einsum("nji,njk->nik", deck_C, C)
        # heights of the contact points over the deck (deck z down: height = -z)
        gear_h = -(r_d[:, None, 2] + np.einsum("nij,kj->nki", Crel, self.gear)[..., 2])
        rim_h = -(r_d[:, None, 2] + np.einsum("nij,kj->nki", Crel, self.rim)[..., 2])
        return r_d, v_d, Crel, gear_h.min(axis=1), rim_h.min(axis=1)

    def update(self, t, X, spot_pos, spot_vel, omega, deck_C, contact_force, active, phase, over):
        """One step: ``over`` marks the vehicles over the flight deck (elsewhere the ground is
        the sea: down to it is ditching)."""
        rows = np.arange(self.n)
        args = (X, spot_pos, spot_vel, omega, deck_C, contact_force, active, phase, over)
        return self._step(rows, t, *args)[:4]

    def _step(
        self, rows, t, X, spot_pos, spot_vel, omega, deck_C, contact_force, active, phase, over
    ):
        """update() of the vehicles ``rows`` (indices) alone, the arguments being theirs;
        (r_d, v_d, Crel, gear_h, rim_h) of those rows."""
        r_d, v_d, Crel, gear_h, rim_h = self.relative(X, spot_pos, spot_vel, omega, deck_C)
        live = active & ~self.done[rows]
        sea = live & ~over & (-X[:, STATE.I.position_d] < 0.5)
        if np.any(sea):
            self.ditched[rows[sea]] = True
            self.done[rows[sea]] = True
            live &= ~sea
        live &= over
        if not np.any(live):
            return r_d, v_d, Crel, gear_h, rim_h
        tilt = np.arccos(np.clip(Crel[:, 2, 2], -1.0, 1.0))
        self.rim_strike[rows[live & (rim_h <= 0.0)]] = True
        new = live & ~self.touch[rows] & (gear_h <= 0.0)
        if np.any(new):
            i = rows[new]
            self.touch[i] = True
            self.t_td[i] = t
            self.sink[i] = v_d[new, 2]
            self.lateral[i] = np.hypot(v_d[new, 0], v_d[new, 1])
            self.pos_err[i] = np.hypot(r_d[new, 0], r_d[new, 1])
            self.tilt[i] = tilt[new]
            self.yaw_err[i] = np.arctan2(Crel[new, 1, 0], Crel[new, 0, 0])
            self.early[i] = phase[new] < Phase.touchdown
        on = live & self.touch[rows]
        if np.any(on):
            i = rows[on]
            g = gear_h[on]
            self.peak[i] = np.maximum(self.peak[i], contact_force[on])
            up = g > 0.005
            self.bounces[i] += (up & ~self.airborne[i]).astype(int)
            self.airborne[i] = up
            self.bounce[i] = np.maximum(self.bounce[i], g)
            age = t - self.t_td[i]
            sp = self.settle_pos[i]
            rd = r_d[on]
            start = (age >= 0.5) & ~np.isfinite(sp[:, 0])
            sp[start] = rd[start]
            self.settle_pos[i] = sp
            s = np.isfinite(sp[:, 0])
            d = np.hypot(rd[:, 0] - sp[:, 0], rd[:, 1] - sp[:, 1])
            self.slide[i] = np.where(s, np.maximum(self.slide[i], d), self.slide[i])
            self.max_tilt[i] = np.maximum(self.max_tilt[i], tilt[on])
            self.done[i] |= age >= self.cfg["touchdown.settle_time"]
        return r_d, v_d, Crel, gear_h, rim_h

    def _near(self, X, r_d, v_d, Crel, gear_h, rim_h, ahead):
        """Which of these vehicles (the arguments theirs, from _step) could reach the deck
        plane or the sea within ``ahead`` seconds: their lowest contact point within a margin
        of twice the distance their c.g. (relative to the deck) and their farthest contact
        point (rotating) cover in that time at their present speeds, plus 0.1 m.  The
        others can touch nothing, strike nothing and ditch nowhere in that time: their
        monitor need not run before its end."""
        speed = np.sqrt(np.einsum("ni,ni->n", v_d, v_d))
        w = X[:, STATE.slice("rates")]
        spin = self.reach * np.sqrt(np.einsum("ni,ni->n", w, w))
        margin = 0.1 + 2.0 * ahead * (speed + spin)
        lowest = np.minimum(gear_h, rim_h)
        height = -X[:, STATE.I.position_d]
        return ~(lowest > margin) | ~(height > 0.5 + margin)

    def report(self, i, forced=False) -> dict:
        """The landing report of vehicle i: figures, limits and pass/fail with the reasons."""
        c = self.cfg
        fig = {
            "touchdown": bool(self.touch[i]),
            "touchdown_time_s": float(self.t_td[i]),
            "sink_rate_mps": float(self.sink[i]),
            "lateral_speed_mps": float(self.lateral[i]),
            "position_error_m": float(self.pos_err[i]),
            "tilt_deg": math.degrees(self.tilt[i]),
            "yaw_error_deg": math.degrees(self.yaw_err[i]),
            "peak_gear_load_N": float(self.peak[i]),
            "peak_load_factor": float(self.peak[i] / self.W),
            "bounce_height_m": float(self.bounce[i]),
            "bounces": int(self.bounces[i]),
            "rim_strike": bool(self.rim_strike[i]),
            "slide_m": float(self.slide[i]),
            "max_tilt_on_deck_deg": math.degrees(self.max_tilt[i]),
            "forced": bool(forced),
            "early_contact": bool(self.early[i]),
            "ditched": bool(self.ditched[i]),
            "diverged": bool(self.diverged[i]),
        }
        fails = []
        if self.diverged[i]:
            fails.append("the simulation diverged")
        if self.ditched[i]:
            fails.append("the vehicle came down in the sea beyond the flight deck")
        elif not self.touch[i]:
            fails.append("no touchdown within the scenario time")
        else:
            if self.early[i]:
                fails.append("the deck was struck before the final descent (deck motion)")
            for key, lim, what, scale, unit in (
                ("sink_rate_mps", "limits.sink_rate", "relative sink rate", 1.0, "m/s"),
                ("lateral_speed_mps", "limits.lateral_speed", "speed along the deck", 1.0, "m/s"),
                ("position_error_m", "limits.position_error", "position error", 1.0, "m"),
                ("tilt_deg", "limits.attitude", "tilt relative to the deck", 180 / math.pi, "deg"),
                ("bounce_height_m", "limits.bounce_height", "bounce", 1.0, "m"),
                ("slide_m", "limits.slide", "slide on the deck", 1.0, "m"),
                ("max_tilt_on_deck_deg", "limits.tip", "tilt on the deck", 180 / math.pi, "deg"),
            ):
                val, L = fig[key], c[lim] * scale
                if not val <= L:
                    fails.append(f"{what} {val:.3g} {unit} beyond the limit {L:.3g} {unit}")
            if not fig["peak_gear_load_N"] <= self.load_limit:
                fails.append(
                    f"peak gear load {fig['peak_load_factor']:.3g} W beyond the gear's limit "
                    f"load {self.load_limit / self.W:.3g} W"
                )
            if self.rim_strike[i]:
                fails.append("the hull rim struck the deck")
        limits = {k.split(".", 1)[1]: float(v) for k, v in c.items() if k.startswith("limits.")}
        limits["peak_load_factor"] = self.load_limit / self.W
        return {"figures": fig, "limits": limits, "passed": not fails, "failures": fails}


# --------------------------------------------------------------------------------------
# flying


@dataclass
class _Env:
    """One landing's ship, wind and its spot's motion sampled at the control rate."""

    ship: object
    wind: object
    spot: object  # ship.DeckState over the control times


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
    Rh = _heading_matrix(ship.heading)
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


def environment(case: LandingCase, cfg, times):
    """The case's ship, wind and spot motion at ``times`` (control times of the landing)."""
    ship = shipmod.Ship(
        sea_state=case.sea_state,
        speed=cfg["ship.speed"],
        heading=0.0,
        wave_from_relative=math.radians(cfg["ship.wave_from_relative"]),
        seed=case.seed,
    )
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
    return _Env(ship, wind, ship.spot(times))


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


def _spots(envs) -> _Spots:
    def stack(name):
        return np.stack([getattr(ev.spot, name) for ev in envs], axis=1)

    position, velocity, quat = stack("position"), stack("velocity"), stack("quat")
    C = quat_to_dcm_batch(quat)
    plane = np.zeros(position.shape[:2] + (GROUND.N,))
    plane[..., GROUND.slice("point")] = position
    plane[..., GROUND.slice("normal")] = stack("normal")
    plane[..., GROUND.slice("velocity")] = velocity
    plane[..., GROUND.slice("normal_rate")] = stack("normal_rate")
    return _Spots(
        position=position,
        velocity=velocity,
        omega=stack("omega_ned"),
        quat=quat,
        C=C,
        tilt=np.arccos(np.clip(C[..., 2, 2], -1.0, 1.0)),
        yaw=np.stack([ev.spot.euler[:, 2] for ev in envs], axis=1),
        plane=plane,
    )


_POS, _VEL, _QUAT = STATE.slice("position"), STATE.slice("velocity"), STATE.slice("quat")
_WIND, _GROUND = ENV.slice("wind"), ENV.slice("ground")


def fly_batch(cases, vehicle=None, config=None, record=False, progress=None):
    """Fly the landings of ``cases`` (LandingCase) in lock-step; a LandingResult each.

    Each control step integrates only the vehicles still flying: their rows of X, U, E and
    OUT are gathered into compact arrays for the sub-steps and scattered back (a vehicle's
    motion does not depend on its batch neighbours, so it is the same motion).  The touchdown
    monitor runs at every sub-step for the vehicles that could reach the deck or the sea
    within the control step, at the control rate for the others (TouchdownMonitor._near).  A
    vehicle's report and history end at the control step it finished at (settled on the
    deck, ditched or diverged), as when it is flown alone."""
    cfg = load_config(config)
    veh = vehicle if vehicle is not None else Vehicle()
    cases = list(cases)
    n = len(cases)
    rate, crate = cfg["scenario.rate"], cfg["scenario.control_rate"]
    dt = 1.0 / rate
    sub = int(round(rate / crate))
    n_ctl = int(math.ceil(cfg["scenario.duration"] * crate))
    times = np.arange(n_ctl + 1) / crate
    envs = [environment(c, cfg, times) for c in cases]
    wall0 = time.perf_counter()
    # start: astern of the spot, moving with the ship, trimmed in the mean wind there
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
        E[i] = make_env(_plane(ev.spot, 0), wind_ned=st.wind)
    ap = DeckLandingAutopilot(veh, regs, psi, start_rel, cfg)
    noise = np.array([c.sensor_noise for c in cases], dtype=float)  # each case's scale
    sensor = DeckRelative(n=n, seed=[c.seed for c in cases], noise=noise)
    mon = TouchdownMonitor(veh, n, cfg)
    spots = _spots(envs)
    winds = [ev.wind for ev in envs]
    OUTS = np.zeros((n, OUT.N))
    U = ap.U.copy()
    rate_lim = np.asarray(veh.params.values["controls.rate_limit"], dtype=float)
    du_lo, du_hi = -rate_lim * dt, rate_lim * dt
    lim = veh.params.control_limits
    u_lo, u_hi = lim[:, 0], lim[:, 1]
    W = veh.params.values["mass.weight"]
    cnf = OUT.I.contact_normal_force
    rel_ned = None
    hist = {k: [] for k in HISTORY} if record else None
    active = np.ones(n, dtype=bool)
    near = np.ones(n, dtype=bool)  # monitored at every sub-step in the next control step
    end = np.full(n, n_ctl - 1)  # the control step each vehicle finished at
    forced = np.zeros(n, dtype=bool)  # the autopilot's forced touchdown, when it finished
    last = (np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3, 3)), np.zeros(n))
    lever = np.stack([ev.ship.spot_lever for ev in envs])
    sc = envs[0].ship.config
    aft_edge, half_width = float(sc["deck.aft_edge"]), 0.5 * float(sc["deck.width"])
    for k in range(n_ctl):
        t = times[k]
        a = np.flatnonzero(active)  # the vehicles still flying
        spot_pos, deck_C = spots.position[k], spots.C[k]
        spot_vel = spots.velocity[k].copy()
        Xa, Ea = X[a], E[a]
        sp_a, sv_a, om_a, dC_a = spot_pos[a], spot_vel[a], spots.omega[k, a], deck_C[a]
        # the environment rows: the deck under the vehicle, or the sea beyond the flight
        # deck's edges; the wind at the vehicle
        r_ship = np.einsum("nji,nj->ni", dC_a, Xa[:, _POS] - sp_a)
        r_ship += lever[a]
        over = (r_ship[:, 0] >= aft_edge) & (np.abs(r_ship[:, 1]) <= half_width)
        Ea[:, _GROUND] = np.where(over[:, None], spots.plane[k, a], SEA)
        Cb = quat_to_dcm_batch(Xa[:, _QUAT])
        for j, i in enumerate(a):
            Ea[j, _WIND] = winds[i].velocity(t, Xa[j, _POS], Cb[j] @ Xa[j, _VEL])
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
        # the sub-steps of the vehicles still flying
        Ua, Uc, Oa = U[a], U_cmd[a], OUTS[a]
        ph_a = ap.phase[a]
        live = np.ones(a.size, dtype=bool)  # not diverged
        fast = np.flatnonzero(near[a])
        every = np.arange(a.size)
        for j in range(sub):
            Ua = Ua + np.clip(Uc - Ua, du_lo, du_hi)
            Ua = np.clip(Ua, u_lo, u_hi)
            X_good = Xa.copy()
            dyn.step_batch(Xa, Ua, Ea, veh.P, dt, 1, Oa)
            bad = ~np.all(np.isfinite(Xa), axis=1) & live
            if np.any(bad):
                Xa[bad] = X_good[bad]
                mon.diverged[a[bad]] = True
                live &= ~bad
            r = every if j == sub - 1 else fast
            if r.size:
                res = mon._step(
                    a[r],
                    t + (j + 1) * dt,
                    Xa[r],
                    sp_a[r] + ((j + 1) * dt) * sv_a[r],
                    sv_a[r],
                    om_a[r],
                    dC_a[r],
                    Oa[r, cnf],
                    live[r],
                    ph_a[r],
                    over[r],
                )
        X[a], U[a], E[a], OUTS[a] = Xa, Ua, Ea, Oa
        active[a] = live
        near[a] = mon._near(Xa, *res, sub * dt) | mon.touch[a]
        if record:
            for full, part in zip(last, res):
                full[a] = part
            record_history(
                hist, t, *last, ap.phase, U[:, CONTROLS.I.collective], OUTS[:, cnf], spot_pos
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


SEA = gnd.flat(0.0)  # the mean sea surface (NED d = 0), beyond the flight deck


def _plane(spot, k):
    g = np.zeros(GROUND.N)
    g[GROUND.slice("point")] = spot.position[k]
    g[GROUND.slice("normal")] = spot.normal[k]
    g[GROUND.slice("velocity")] = spot.velocity[k]
    g[GROUND.slice("normal_rate")] = spot.normal_rate[k]
    return g


HISTORY = (
    "t",
    "height_m",
    "feet_height_m",
    "sink_rate_mps",
    "lateral_speed_mps",
    "tilt_deg",
    "roll_rel_deg",
    "pitch_rel_deg",
    "deck_heave_m",
    "phase",
    "collective_rad",
    "contact_force_N",
    "x_deck_m",
    "y_deck_m",
)


def record_history(h, t, r_d, v_d, Crel, gear_h, phase, collective, contact, spot_pos):
    """Append one sample of N vehicles to the history lists ``h`` (keys HISTORY)."""
    eul = euler_from_dcm_batch(Crel)  # body relative to the deck
    tilt = np.arccos(np.clip(Crel[:, 2, 2], -1.0, 1.0))
    h["t"].append(t)
    h["height_m"].append(-r_d[:, 2].copy())
    h["feet_height_m"].append(gear_h.copy())
    h["sink_rate_mps"].append(v_d[:, 2].copy())
    h["lateral_speed_mps"].append(np.hypot(v_d[:, 0], v_d[:, 1]))
    h["tilt_deg"].append(np.degrees(tilt))
    h["roll_rel_deg"].append(np.degrees(eul[:, 0]))
    h["pitch_rel_deg"].append(np.degrees(eul[:, 1]))
    h["deck_heave_m"].append(-spot_pos[:, 2].copy())
    h["phase"].append(np.array(phase, copy=True))
    h["collective_rad"].append(np.array(collective, dtype=float, copy=True))
    h["contact_force_N"].append(np.array(contact, dtype=float, copy=True))
    h["x_deck_m"].append(r_d[:, 0].copy())
    h["y_deck_m"].append(r_d[:, 1].copy())


def history_of(h, i):
    """The history of vehicle i (arrays)."""
    return {k: (np.asarray(v) if k == "t" else np.asarray(v)[:, i]) for k, v in h.items()}


def fly(case: LandingCase = LandingCase(), vehicle=None, config=None, record=True):
    """One landing (a batch of one)."""
    return fly_batch([case], vehicle, config, record)[0]


def report_text(report: dict) -> str:
    """The landing report as a few lines of text."""
    i, f, lim = report["inputs"], report["figures"], report["limits"]
    head = (
        f"deck landing: sea state {i['sea_state']}, wind over deck {i['wod_speed']:g} m/s "
        f"from {i['wod_direction']:g} deg, seed {i['seed']}: "
        + ("PASS" if report["passed"] else "FAIL")
    )
    if not f["touchdown"]:
        return head + "\n  " + "\n  ".join(report["failures"])
    lines = [
        head,
        f"  touchdown at {f['touchdown_time_s']:.2f} s"
        + (" (forced: no quiescent deck within the wait)" if f["forced"] else ""),
        f"  relative sink rate {f['sink_rate_mps']:.2f} m/s (limit {lim['sink_rate']:g})",
        f"  speed along the deck {f['lateral_speed_mps']:.2f} m/s "
        f"(limit {lim['lateral_speed']:g})",
        f"  position error {f['position_error_m']:.2f} m (limit {lim['position_error']:g})",
        f"  tilt relative to the deck {f['tilt_deg']:.1f} deg "
        f"(limit {math.degrees(lim['attitude']):.0f}), yaw error {f['yaw_error_deg']:.1f} deg",
        f"  peak gear load {f['peak_gear_load_N']:.0f} N = {f['peak_load_factor']:.2f} W "
        f"(limit {lim['peak_load_factor']:.1f} W)",
        f"  bounce {f['bounce_height_m'] * 100:.1f} cm ({f['bounces']} lift-offs), "
        f"slide {f['slide_m'] * 100:.1f} cm, largest tilt on the deck "
        f"{f['max_tilt_on_deck_deg']:.1f} deg, rim strike {'yes' if f['rim_strike'] else 'no'}",
    ]
    lines += [f"  failed: {x}" for x in report["failures"]]
    return "\n".join(lines)


def write_history_csv(path, hist):
    """The time histories of one landing (history_of) as a CSV, one column per quantity."""
    import csv

    keys = list(HISTORY)
    cols = [np.asarray(hist[k], dtype=float) for k in keys]
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(keys)
        for row in zip(*cols):
            w.writerow([f"{v:.6g}" for v in row])
