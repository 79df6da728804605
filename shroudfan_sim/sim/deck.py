"""The deck of a simulated vehicle: deck poses in, a validated moving plane out.

``DeckTracker`` keeps the deck plane in the vehicle's environment row (slots.ENV ground: a
point, the normal, their rates; NED) from successive deck poses (sim_node's deck_pose
input) or from a ship model's samples, and the finite flight deck (engine.FlightDeck): over
the deck the row holds the deck plane, beyond its edges the sea (the deck is kept aside
then and moved on with its rates).  The rules of the poses:

* stamps are compared in integer nanoseconds, exactly: sim_node hands over a header's
  sec * 10**9 + nanosec (``ns``; a stamp given only in seconds is rounded to the
  nanosecond, exact at sim-time stamps, while float seconds resolve only 0.24 us at ROS
  wall-clock stamps of 1.8e9 s).  They must be positive and at least
  ``DECK_MIN_INTERVAL_NS`` after the last accepted pose (zero, repeated, reversed,
  out-of-order or too close stamps are refused, ``deck_stamp``): poses at exactly 1 kHz
  (ship_node's highest rate) are all accepted, one 999,999 ns after the last is not.
* a stamp jump (``deck_stamp_jump``): a stamp that runs more than ``DECK_STAMP_LEAD`` ahead
  of the receiver's time elapsed since the last accepted pose (``now``, sim_node's clock,
  which runs on after a divergence; sim time without it), or more than
  DECK_STAMP_LEAD behind the last accepted stamp (a publisher restarted its clock).  On the
  receiver's clock a stamp can lead the elapsed time only by the lateness of the last pose,
  at most DECK_MAX_INTERVAL (1 s) under the late-pose rule below; DECK_STAMP_LEAD is twice
  that, for a publisher on another clock (ROS wall time against sim time) whose rate differs
  over a gap.  A stamp of 2e9 s is refused, whatever comes after it.
* the deck velocity and normal rate come from the stamps only and are refused beyond
  ``DECK_MAX_SPEED``, ``DECK_MAX_ACCEL`` and ``DECK_MAX_NORMAL_RATE``; a pose further than
  ``deck_jump_limit`` from where the deck was predicted to be (or turned by more than 0.5
  rad) is a jump.
* no lock-out: poses refused as jumps (of position or stamp), as too fast, or as reversed
  are kept as candidates: ``DECK_REACQUIRE`` (3) consistent candidates in a row (stamps
  increasing by at least the minimum interval and by no more than DECK_STAMP_LEAD beyond
  the receiver's elapsed time, plausible speeds among themselves) re-acquire the deck there
  and its clock, with a warning (``deck_reacquired``).  Three, because one stray pose (a
  wrong stamp or position, an old message out of order) must not move the deck, two give a
  velocity, and the third confirms it; an accepted pose clears the candidates.  So a pose
  stamped far in the future after accepted ones is refused alone, and after a first pose
  stamped in the far future or a publisher restarting its clock DECK_REACQUIRE poses are
  refused, the last of them re-acquiring the deck (3 ms at 1 kHz, 0.3 s at 10 Hz).
* the first deck (the first pose ever, or a re-acquired one) must not put any contact point
  of the vehicle (feet, hull rim) more than ``DECK_PENETRATION_TOL`` into it: a deck that
  would appear above the feet is refused (``deck_implausible``) until the vehicle is above
  it; a deck far below is fine (out of ground effect).
* a pose is the deck at its stamp: given the receiver's time on the stamp's clock (``now``;
  sim_node's own clock, which a /clock follower stamps with), a pose that arrives late by
  up to ``DECK_MAX_INTERVAL`` is moved on to now with the measured rates (a late pose of a
  heaving deck would otherwise put the deck where it was, a step under a resting vehicle).
  A stamp on another clock (age negative or beyond DECK_MAX_INTERVAL) is taken as current.
* between poses the deck moves on with the measured velocity and normal rate until the
  next pose is due (one stamp interval after the last pose's stamp), and on at those rates
  for ``DECK_LATE_HOLD`` seconds more while a pose is late (a loaded machine delays a
  publisher by a few periods; a ship does not stop meanwhile); if none comes, the rates
  decay linearly to zero over ``DECK_STALE_DECAY`` seconds and the deck stops
  (``deck_stale`` is set and counted once per silence).  So the deck can move on at most
  one interval plus DECK_LATE_HOLD + DECK_STALE_DECAY / 2 seconds of its last velocity.
"""

from __future__ import annotations

import math
import operator

import numpy as np

from ..model import dynamics
from ..model.atmosphere import G0
from ..model.frames import enu_to_ned, ned_to_enu, quat_enu_flu_to_ned_frd, quat_from_rotvec
from ..model.frames import quat_mul, quat_to_dcm
from ..model.slots import ENV, GROUND
from .lockstep import NS, stamp_ns

DECK_MIN_INTERVAL = 1e-3  # s between deck pose stamps
DECK_MIN_INTERVAL_NS = 1_000_000  # the same, in the integer nanoseconds stamps are compared in
DECK_STAMP_LEAD = 2.0  # s: a stamp further ahead of (or behind) the receiver's time is a jump
DECK_MAX_SPEED = 30.0  # m/s, a ship deck (or a fast platform)
DECK_MAX_ACCEL = 5.0 * G0  # m/s^2
DECK_MAX_NORMAL_RATE = 2.0  # rad/s (|d n / dt|)
DECK_MAX_INTERVAL = 1.0  # s: a longer stamp interval is extrapolated for at most this long
DECK_LATE_HOLD = 0.5  # s: the rates held this long after the next pose was due
DECK_STALE_DECAY = 0.5  # s: then they decay to zero over this time
DECK_DECAY_CHUNK = 4  # steps per constant-rate piece while decaying
DECK_REACQUIRE = 3  # consistent refused poses that re-acquire the deck
DECK_PENETRATION_TOL = 0.05  # m: a new deck may not put a contact point deeper than this

_GS = ENV.slice("ground")
_GPOINT, _GNORMAL = GROUND.slice("point"), GROUND.slice("normal")
_GVEL, _GNDOT = GROUND.slice("velocity"), GROUND.slice("normal_rate")


class DeckTracker:
    """The deck plane of one vehicle's environment row E (1, ENV.N), validated pose by pose.

    ``counters`` (simcore.Counters) counts the refusals; ``depth(p_ned, n_ned)`` is the
    vehicle's deepest contact point into a plane (m, > 0 inside); ``co_move(velocity_ned)``
    is told the deck's first measured velocity; ``flight_deck`` (engine.FlightDeck or None)
    bounds the deck; ``from_model``: the deck comes from a ship model (``set_sample``)."""

    def __init__(self, dt, counters, depth, co_move, jump_limit=2.0, flight_deck=None,
                 from_model=False):
        self.dt = dt
        self.counters = counters
        self.depth = depth
        self.co_move = co_move
        self.jump_limit = jump_limit
        self.flight_deck = flight_deck
        self.from_model = from_model
        self.E = None

    def reset(self, E, t=0.0):
        """Start over on the environment row E (its ground the initial flat deck)."""
        self.E = E
        self.t = t
        # (stamp ns, point_ned, normal_ned, velocity or None, receiver's time) of the last pose
        self.last = None
        self._rates = None  # (velocity, normal rate) measured from the last pair
        self._due = 0.0  # sim time the rates are held to (next pose due + DECK_LATE_HOLD)
        self._candidates = []  # refused poses that may re-acquire the deck
        self.stale = False
        # the deck frame's attitude (deck FRD -> NED, w first) of the last accepted pose (the
        # ship model's at each sample); the initial flat deck's x axis points north
        self.quat = np.array([1.0, 0.0, 0.0, 0.0])
        self._pose_quat = self.quat
        self._pose_age = 0.0  # s: how late the pose being checked arrived
        # beyond the finite deck's edges the environment row holds the sea; the deck is kept
        # here then (an environment row with its plane, and the sim time it is of)
        self.beyond = False
        self._kept = None

    # -- the plane ---------------------------------------------------------------------
    def row(self, t):
        """The deck plane at sim time t (slots.GROUND, NED): the environment row's ground over
        the deck, the kept one moved on to t beyond it."""
        if not self.beyond:
            return self.E[0, _GS]
        row, t0 = self._kept
        if t != t0:
            row = dynamics.env_at(row, t - t0)
            self._kept = (row, t)
        return row[_GS]

    def _set_row(self, g, t):
        if self.beyond:
            row = self._kept[0]
            row[_GS] = g
            self._kept = (row, t)
        else:
            self.E[0, _GS] = g

    def set_sample(self, g, quat, t):
        """A ship model's deck plane (and attitude, or None) at sim time t."""
        self._set_row(g, t)
        if quat is not None:
            self.quat = np.asarray(quat, dtype=float)

    def quat_ned(self, t):
        """The deck frame's attitude at t (deck FRD -> NED, w first): the last accepted pose's
        (or the ship model's), turned by the least rotation that brings its z axis onto the
        deck normal as it moves on between poses."""
        q = self.quat
        z = quat_to_dcm(q)[:, 2]
        n = self.row(t)[_GNORMAL]
        axis = np.array(
            [z[1] * n[2] - z[2] * n[1], z[2] * n[0] - z[0] * n[2], z[0] * n[1] - z[1] * n[0]]
        )
        s = float(np.linalg.norm(axis))
        if s < 1e-12 or not np.all(np.isfinite(n)):
            return q
        turn = math.atan2(s, float(z @ n)) / s
        return quat_mul(quat_from_rotvec(axis * turn), q)

    def over_or_beyond(self, t, position_ned):
        """The ground under the vehicle's c.g. (FlightDeck's rule): the deck plane over the
        flight deck, the sea beyond its edges; the initial flat deck (before the first pose)
        has no edges."""
        fd = self.flight_deck
        g = self.row(t)
        if self.last is None and not self.from_model:
            over = True
        else:
            C = quat_to_dcm(self.quat_ned(t))  # deck FRD -> NED
            over = bool(fd.over(np.asarray(position_ned)[None], g[_GPOINT][None], C[None])[0])
        if over and self.beyond:
            self.E[0, _GS] = g
            self.beyond, self._kept = False, None
        elif not over and not self.beyond:
            self._kept = (self.E[0].copy(), t)
            self.beyond = True
            self.E[0, _GS] = fd.sea

    # -- poses -------------------------------------------------------------------------
    def set_pose(self, t, stamp, position_enu, quat_enu, now=None, current=False, ns=None):
        """A deck pose in odom (ENU) at sim time t: a point of the deck and its attitude
        quaternion (w, x, y, z), whose z axis is the deck normal; ``stamp`` in seconds, ``ns``
        the same stamp in integer nanoseconds (a header's sec * 10**9 + nanosec: the one the
        rules compare; None: ``stamp`` to the nearest nanosecond); ``now`` the receiver's
        time on the stamp's clock (None: the pose is current); ``current``: the pose is
        stamped with the sim time t itself (a lockstep answer), so a stamp 0 at t = 0 is a
        time, not a missing stamp.  Returns a list of problems (empty if accepted; a
        re-acquisition is accepted with a warning text)."""
        self.t = t
        # the receiver's time the stamp leads are measured on: now (sim_node's clock, /clock,
        # which runs on after a divergence while sim time holds), else sim time
        self._recv = t if now is None or not math.isfinite(float(now)) else float(now)
        try:
            stamp = float(stamp)
            ns = None if ns is None else operator.index(ns)
            p = np.asarray(position_enu, dtype=float).reshape(3)
            q = np.asarray(quat_enu, dtype=float).reshape(4)
        except (TypeError, ValueError):
            self.counters.nonfinite_deck += 1
            return ["malformed deck pose"]
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q)) and math.isfinite(stamp)):
            self.counters.nonfinite_deck += 1
            return ["non-finite deck pose"]
        nq = float(np.linalg.norm(q))
        if abs(nq - 1.0) > 1e-3:
            self.counters.bad_deck_quaternion += 1
            return [f"deck quaternion norm {nq:.4f}, not a unit quaternion"]
        if stamp <= 0.0 and not (current and stamp == 0.0 and t == 0.0):
            self.counters.deck_stamp += 1
            return ["deck pose with a zero (or negative) stamp: refused"]
        C = quat_to_dcm(q / nq)
        n_ned = -enu_to_ned(C[:, 2])  # into the deck, NED
        self._pose_quat = quat_enu_flu_to_ned_frd(q / nq)  # kept if the pose is accepted
        age = 0.0 if now is None else float(now) - stamp
        self._pose_age = age if 0.0 <= age <= DECK_MAX_INTERVAL else 0.0  # (else another clock)
        p_ned = enu_to_ned(p)
        s_ns = stamp_ns(stamp) if ns is None else ns
        if self.last is None:
            return self._new_deck(s_ns, p_ned, n_ned, None, "first deck pose")
        t0, p0, n0, v0, r0 = self.last
        d_ns = s_ns - t0
        lead = d_ns / NS - (self._recv - r0)  # s the stamp ran ahead of the receiver's time
        if lead > DECK_STAMP_LEAD or d_ns < -DECK_STAMP_LEAD * NS:
            self.counters.deck_stamp_jump += 1
            problem = (
                f"deck pose stamp jump ({d_ns / NS:+.9g} s after the last accepted one in "
                f"{self._recv - r0:.3f} s of the receiver's; at most {DECK_STAMP_LEAD:g} s ahead "
                "or behind): "
                "refused"
            )
            return [problem] + self._candidate(s_ns, p_ned, n_ned)
        if d_ns < DECK_MIN_INTERVAL_NS:
            self.counters.deck_stamp += 1
            what = (
                "repeated" if d_ns == 0
                else ("reversed or out of order" if d_ns < 0 else "too close")
            )
            problem = (
                f"deck pose stamp {what} ({d_ns * 1e-6:+.6f} ms after the last accepted one, "
                f"at least {DECK_MIN_INTERVAL * 1e3:g} ms): refused"
            )
            # a reversed stamp may be a publisher's restarted clock: a candidate
            return [problem] + (self._candidate(s_ns, p_ned, n_ned) if d_ns < 0 else [])
        dt = d_ns / NS
        stamp = s_ns
        vel = (p_ned - p0) / dt
        ndot = (n_ned - n0) / dt
        pred = p0 + (v0 if v0 is not None else 0.0) * min(dt, DECK_MAX_INTERVAL)
        jump = float(np.linalg.norm(p_ned - pred))
        turn = math.acos(max(-1.0, min(1.0, float(n_ned @ n0))))
        bad = self._rates_problem(vel, ndot, v0, dt)
        if jump > self.jump_limit or turn > 0.5:
            self.counters.deck_jump += 1
            problem = f"deck pose jump of {jump:.2f} m / {math.degrees(turn):.1f} deg rejected"
        elif bad:
            self.counters.deck_speed += 1
            problem = bad
        else:
            self._candidates = []
            self._accept(stamp, p_ned, n_ned, vel, ndot, dt)
            return []
        return [problem] + self._candidate(stamp, p_ned, n_ned)

    @staticmethod
    def _rates_problem(vel, ndot, v_prev, dt):
        sp = float(np.linalg.norm(vel))
        if sp > DECK_MAX_SPEED:
            return f"deck speed {sp:.3g} m/s beyond {DECK_MAX_SPEED:g} m/s: refused"
        nr = float(np.linalg.norm(ndot))
        if nr > DECK_MAX_NORMAL_RATE:
            return (
                f"deck normal rate {nr:.3g} rad/s beyond {DECK_MAX_NORMAL_RATE:g} rad/s: refused"
            )
        if v_prev is not None:
            acc = float(np.linalg.norm(vel - v_prev)) / dt
            if acc > DECK_MAX_ACCEL:
                return (
                    f"deck acceleration {acc:.3g} m/s^2 beyond {DECK_MAX_ACCEL:.3g} m/s^2: refused"
                )
        return ""

    def _candidate(self, stamp, p_ned, n_ned):
        """A refused (jump, stamp jump, reversed or too fast) pose, stamped ``stamp`` ns:
        re-acquire the deck after DECK_REACQUIRE consistent ones in a row."""
        cands = self._candidates
        if cands:
            t1, p1, n1, r1 = cands[-1]
            d_ns = stamp - t1
            dt = d_ns / NS
            ok = (
                d_ns >= DECK_MIN_INTERVAL_NS
                and dt - (self._recv - r1) <= DECK_STAMP_LEAD
            )
            if ok:
                vel, ndot = (p_ned - p1) / dt, (n_ned - n1) / dt
                ok = (
                    np.linalg.norm(vel) <= DECK_MAX_SPEED
                    and np.linalg.norm(ndot) <= DECK_MAX_NORMAL_RATE
                )
            if not ok:
                cands.clear()
        cands.append((stamp, p_ned, n_ned, self._recv))
        if len(cands) < DECK_REACQUIRE:
            return []
        t1, p1, n1, _ = cands[-2]
        dt = (stamp - t1) / NS
        res = self._new_deck(
            stamp,
            p_ned,
            n_ned,
            ((p_ned - p1) / dt, (n_ned - n1) / dt, dt),
            f"deck re-acquired after {len(cands)} consistent poses",
        )
        if self.last is not None and self.last[0] == stamp:
            cands.clear()
        return res

    def _new_deck(self, stamp, p_ned, n_ned, rates, what):
        depth = self.depth(p_ned, n_ned)
        if depth > DECK_PENETRATION_TOL:
            self.counters.deck_implausible += 1
            return [
                f"{what} refused: it would put the vehicle {depth:.2f} m into the deck "
                f"(at most {DECK_PENETRATION_TOL:g} m); accepted once the vehicle is above it"
            ]
        if rates is None:
            self._accept(stamp, p_ned, n_ned, None, None, None)
            return []
        self.counters.deck_reacquired += 1
        self._accept(stamp, p_ned, n_ned, *rates)
        return [
            f"{what}: warning, the deck moved to "
            f"({', '.join(f'{a:.2f}' for a in ned_to_enu(p_ned))}) m (ENU)"
        ]

    def _accept(self, stamp, p_ned, n_ned, vel, ndot, dt):
        g = np.zeros(GROUND.N)
        g[_GPOINT] = p_ned
        g[_GNORMAL] = n_ned
        if vel is not None:
            age = self._pose_age
            g[_GPOINT] = p_ned + vel * age  # the deck now, not at the late pose's stamp
            n_now = n_ned + ndot * age
            g[_GNORMAL] = n_now / np.linalg.norm(n_now)
            g[_GVEL] = vel
            g[_GNDOT] = ndot
            self._rates = (vel.copy(), ndot.copy())
            self._due = self.t + max(0.0, min(dt, DECK_MAX_INTERVAL) - age) + DECK_LATE_HOLD
            self.co_move(vel)
        else:
            self._rates = None
        self.stale = False
        self.quat = self._pose_quat
        self.last = (
            stamp, p_ned.copy(), n_ned.copy(), None if vel is None else vel.copy(), self._recv
        )
        self._set_row(g, self.t)

    # -- between poses -----------------------------------------------------------------
    def acts_at(self, t):
        """Whether ``schedule(t)`` changes the deck rates (the held rates' decay is due)."""
        return self._rates is not None and t - self._due >= 0.0

    def steps_until(self, t):
        """Before the decay is due: the steps from t up to it (None: no rates held)."""
        if self._rates is None:
            return None
        return max(1, int(math.ceil(-(t - self._due) / self.dt - 1e-9)))

    def schedule(self, t):
        """Set the deck rates for the next piece of integration from sim time t; returns the
        most steps the piece may take (None: no limit)."""
        if not self.acts_at(t):
            return self.steps_until(t)
        age = t - self._due
        if age >= DECK_STALE_DECAY:
            s = 0.0
        else:
            s = 1.0 - (age + 0.5 * DECK_DECAY_CHUNK * self.dt) / DECK_STALE_DECAY
            s = max(0.0, s)
        vel, ndot = self._rates
        g = self.row(t)
        g[_GVEL] = s * vel
        g[_GNDOT] = s * ndot
        if s == 0.0:
            self._rates = None
            self.stale = True
            self.counters.deck_stale += 1
            return None
        return DECK_DECAY_CHUNK

