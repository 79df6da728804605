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
from ..model.jit import njit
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
        X = np.ascontiguousarray(X, dtype=float)
        rel_ned = np.ascontiguousarray(rel_ned, dtype=float)
        spot_velocity = np.ascontiguousarray(spot_velocity, dtype=float)
        if self.pos_f is None:
            self.pos_f = X[:, STATE.slice("position")] - rel_ned  # the spot as measured
            self.vel_f = spot_velocity.copy()
            self.vel_f[:, 2] = 0.0
            self.t_last = t
        dt = t - self.t_last
        self.t_last = t
        m = self.monitor
        a = min(1.0, dt / m.tau)  # DeckMotionMonitor.update's
        target, vel, yaw = np.empty((self.n, 3)), np.empty((self.n, 3)), np.empty(self.n)
        t_desc = (cfg["station.height"] - cfg["descent.low_hover_height"]) / cfg["descent.rate"]
        consts = np.array([0.0] * len(K))
        for k, v in (
            (K.wn, cfg["station.tracker_frequency"]),
            (K.zeta, cfg["station.tracker_damping"]),
            (K.w_lim, m.w_lim),
            (K.tilt_lim, m.tilt_lim),
            (K.station_time, cfg["station.min_time"]),
            (K.descent_time, max(t_desc, cfg["descent.blend_time"])),
            (K.dwell, cfg["descent.dwell"]),
            (K.gate, cfg["descent.position_gate"]),
            (K.max_wait, cfg["descent.max_wait"]),
            (K.h_st, cfg["station.height"]),
            (K.h_lo, cfg["descent.low_hover_height"]),
            (K.descent_rate, cfg["descent.rate"]),
            (K.blend_time, cfg["descent.blend_time"]),
            (K.sink, cfg["touchdown.sink_rate"]),
            (K.integral_limit, cfg["station.integral_limit"]),
        ):
            consts[k] = v
        procedure(
            float(t), float(dt), float(a), X, rel_ned, spot_velocity,
            np.ascontiguousarray(deck_tilt, dtype=float),
            np.ascontiguousarray(deck_yaw, dtype=float), np.ascontiguousarray(wow, dtype=bool),
            consts, self.t_approach, self.start_rel, self.Rh, self.psi, self.phase,
            self.t_phase, self.forced, m.w2, m.tilt2, self.pos_f, self.vel_f, self.integral,
            _POWERS, target, vel, yaw,
        )
        U = track_batch(self.gains, X, target, vel, yaw, h_over_r, self.integral)
        on = self.phase == Phase.on_deck
        U[on] = self.flat
        self.U = U
        return U


class K(IntEnum):
    """The procedure's constants (config/landing.yaml) as procedure() takes them."""

    wn = 0
    zeta = 1
    w_lim = 2
    tilt_lim = 3
    station_time = 4
    descent_time = 5  # max(descent time, blend time): the descent's end
    dwell = 6
    gate = 7
    max_wait = 8
    h_st = 9
    h_lo = 10
    descent_rate = 11
    blend_time = 12
    sink = 13
    integral_limit = 14


_POWERS = np.array([3.0])  # s**3 of min_jerk as Python takes it (libm pow), a run-time value
_PX = STATE.slice("position").start
_APP, _STA, _DSC, _LOW, _TD, _ON = (int(p) for p in Phase)


@njit
def _clip(x, lo, hi):
    """np.clip (NaN kept)."""
    return lo if x < lo else (hi if x > hi else x)


@njit
def procedure(
    t, dt, a, X, rel_ned, spot_velocity, deck_tilt, deck_yaw, wow, c, t_approach, start_rel,
    Rh, psi, phase, t_phase, forced, w2, tilt2, pos_f, vel_f, integral, pw, target, vel, yaw,
):
    """One control step of DeckLandingAutopilot.command before the regulator, compiled (the
    same operations as the vectorised procedure it replaced, vehicle by vehicle): the spot's
    alpha-beta tracker, DeckMotionMonitor.update, the phase changes, the reference relative
    to the spot and its rate, the blend of the tracked spot into the measured one, the LQI
    integral and the heading; target, vel and yaw for track_batch.  The state arrays (phase,
    t_phase, forced, w2, tilt2, pos_f, vel_f, integral) are updated in place."""
    wn, z = c[K.wn], c[K.zeta]
    h_st, h_lo = c[K.h_st], c[K.h_lo]
    for n in range(X.shape[0]):
        sm = np.empty(3)
        for k in range(3):
            sm[k] = X[n, _PX + k] - rel_ned[n, k]
        if dt > 0:
            for k in range(3):
                e = sm[k] - pos_f[n, k]
                pos_f[n, k] = pos_f[n, k] + dt * (vel_f[n, k] + 2.0 * z * wn * e)
                vel_f[n, k] = vel_f[n, k] + dt * wn * wn * e
        hv, dt_ = spot_velocity[n, 2], deck_tilt[n]
        first = np.isnan(w2[n])
        w2[n] = hv * hv if first else w2[n] + a * (hv * hv - w2[n])
        tilt2[n] = dt_ * dt_ if first else tilt2[n] + a * (dt_ * dt_ - tilt2[n])
        quiet = math.sqrt(w2[n]) < c[K.w_lim] and math.sqrt(tilt2[n]) < c[K.tilt_lim]
        # phase changes
        if phase[n] == _APP and t - t_phase[n] >= t_approach[n]:
            phase[n], t_phase[n] = _STA, t
        if phase[n] == _STA and t - t_phase[n] >= c[K.station_time]:
            phase[n], t_phase[n] = _DSC, t
        if phase[n] == _DSC and t - t_phase[n] >= c[K.descent_time]:
            phase[n], t_phase[n] = _LOW, t
        tp = t - t_phase[n]
        go = phase[n] == _LOW and tp >= c[K.dwell]
        # over the spot (measured) and a quiescent deck; after max_wait the touchdown is forced
        over = math.hypot(rel_ned[n, 0], rel_ned[n, 1]) < c[K.gate]
        ready = quiet and over
        late = go and not ready and tp >= c[K.max_wait]
        forced[n] = forced[n] or late
        if go and (ready or late):
            phase[n], t_phase[n] = _TD, t
        if phase[n] != _ON and wow[n]:
            phase[n], t_phase[n] = _ON, t
        ph, tp = phase[n], t - t_phase[n]
        # reference relative to the spot, heading frame, and its rate
        rel = np.array([0.0, 0.0, -h_st])
        rate = np.zeros(3)
        if ph == _APP:
            s = _clip(tp / t_approach[n], 0.0, 1.0)  # min_jerk
            pos = s ** pw[0] * (10.0 - 15.0 * s + 6.0 * s * s)
            q = 1.0 - s
            ds = 30.0 * s * s * (q * q)
            for k in range(3):
                d = (0.0 if k < 2 else -h_st) - start_rel[n, k]
                rel[k] = start_rel[n, k] + pos * d
                rate[k] = ds * d / t_approach[n]
        blend = 0.0
        if ph == _DSC:
            lo = h_st - c[K.descent_rate] * tp
            rel[2] = -(h_lo if not lo > h_lo and lo == lo else lo)  # np.maximum(h_lo, lo)
            rate[2] = c[K.descent_rate] if -rel[2] > h_lo else 0.0
            blend = _clip(tp / c[K.blend_time], 0.0, 1.0)
        if ph == _LOW:
            rel[2] = -h_lo
        if ph == _LOW or ph >= _TD:
            blend = 1.0
        if ph == _TD:
            rel[2] = -h_lo + c[K.sink] * tp
            rate[2] = c[K.sink]
        # the target: the tracked (mean) spot blended into the measured one, plus the reference
        for k in range(3):
            spot = pos_f[n, k] + blend * (sm[k] - pos_f[n, k])
            vspot = vel_f[n, k] + blend * (spot_velocity[n, k] - vel_f[n, k])
            # np.einsum("nij,nj->ni") sums a contiguous axis as (0 + 2) + 1
            target[n, k] = spot + (
                (Rh[n, k, 0] * rel[0] + Rh[n, k, 2] * rel[2]) + Rh[n, k, 1] * rel[1]
            )
            vel[n, k] = vspot + (
                (Rh[n, k, 0] * rate[0] + Rh[n, k, 2] * rate[2]) + Rh[n, k, 1] * rate[1]
            )
        # integral of the position deviation (LQI), held through the approach's transient
        if dt > 0 and _STA <= ph <= _TD:
            lim = c[K.integral_limit]
            for k in range(3):
                dev = X[n, _PX + k] - target[n, k]
                integral[n, k] = _clip(integral[n, k] + dt * dev, -lim, lim)
        # heading: the ship's mean heading, then the deck's own (it yaws in the waves)
        dyaw = (deck_yaw[n] - psi[n] + math.pi) % (2 * math.pi) - math.pi
        yaw[n] = psi[n] + blend * dyaw
