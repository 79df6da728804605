"""The reference deck-landing autopilot, vectorised over N vehicles (config/landing.yaml's
procedure): approach to a station above the landing spot on a minimum-jerk path, descent to a
low hover that tracks the deck, a wait for a quiescent deck (DeckMotionMonitor), a firm
touchdown at a set sink rate relative to the deck, flat pitch on the deck.  One TrimLQR each
(control.autopilot), designed at its station-keeping condition.  No ROS here: the
model-only landing (scenarios.landing) and the autopilot node both fly it."""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np

from .autopilot import Gains, track_batch
from ..model.slots import CONTROLS, STATE


class Phase(IntEnum):
    approach = 0
    station = 1
    descent = 2
    low_hover = 3
    touchdown = 4
    on_deck = 5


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


def heading_matrix(psi):
    c, s = np.cos(psi), np.sin(psi)
    R = np.zeros(np.shape(psi) + (3, 3))
    R[..., 0, 0], R[..., 0, 1] = c, -s
    R[..., 1, 0], R[..., 1, 1] = s, c
    R[..., 2, 2] = 1.0
    return R


def min_jerk(s):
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
        self.Rh = heading_matrix(self.psi)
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
            s, ds = min_jerk(tp / self.t_approach)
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
