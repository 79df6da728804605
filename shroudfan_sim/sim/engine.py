"""The one stepper of the aircraft: N vehicles' rows of X, U, E and OUT advanced by the
compiled RK4 of the 6-DOF equations of motion (model.dynamics.step_batch), with what every
caller needs around it -- SimCore (N = 1, sim_node's engine), landing.fly_batch (N landings
in lock-step) and demo.fly (N = 1):

* the actuators: each step moves U toward the command at most ``controls.rate_limit`` x dt
  per control, then clamps it to ``controls.limits``; once U no longer moves, ``step`` takes
  its k fixed steps in one compiled call (the command is reached), else one step;
* substeps: each step of dt may be integrated as ``substeps`` equal RK4 steps of
  dt / substeps (the actuators held over them), for a contact stiffer than an RK4 at dt
  carries (SimCore picks the number: a low rate_hz);
* divergence, per vehicle: a non-finite state or loads, or a physically absurd one (speed
  beyond ABSURD_SPEED_FACTOR x envelope.speed_max, body rate beyond ABSURD_RATE_FACTOR x
  envelope.rate_max); a non-finite row is put back to its last finite state (its total force
  and moment zeroed): nothing non-finite stays in X;
* the environment rows: the wind at each vehicle from its wind source, and the finite flight
  deck (``FlightDeck``): over it the ground is the deck plane, beyond its edges the sea.

Pure model code: no ROS here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model import dynamics
from ..model import ground as gnd
from ..model.frames import quat_to_dcm_batch
from ..model.slots import ENV, OUT, STATE

ABSURD_SPEED_FACTOR = 5.0  # x envelope.speed_max (40 m/s -> 200 m/s)
ABSURD_RATE_FACTOR = 16.0  # x envelope.rate_max (6 rad/s -> 96 rad/s)

_POS, _VEL, _QUAT, _RATES = (STATE.slice(g) for g in ("position", "velocity", "quat", "rates"))
_FS = slice(OUT.slice("total_force").start, OUT.slice("total_moment").stop)
_WIND, _GROUND = ENV.slice("wind"), ENV.slice("ground")


@dataclass(frozen=True)
class FlightDeck:
    """A flight deck of finite size: its edges in the deck frame (FRD, x forward along the
    deck, y to starboard) from the deck's point (the landing spot) -- ``aft`` and ``fore``
    along x, ``half_width`` either side of the centreline (m; inf: no edge on that side),
    which runs ``centreline_offset`` m to port of the point (0: through it; a ship's spot off
    its centreline) -- and the flat sea at ENU height ``sea_height`` beyond them."""

    aft: float = math.inf
    fore: float = math.inf
    half_width: float = math.inf
    sea_height: float = 0.0
    centreline_offset: float = 0.0

    @classmethod
    def from_extent(cls, extent, sea_height=0.0):
        """(aft, fore, half width) >= 0 m, each 0 or inf for no edge; None (or no edge at
        all): None, the deck plane unbounded."""
        if extent is None:
            return None
        ext = [float(a) for a in extent]
        if len(ext) != 3 or not all(a >= 0.0 for a in ext):  # (NaN fails too)
            raise ValueError(
                f"'deck_extent' must be (aft, fore, half width) >= 0 m, got {extent!r}"
            )
        ext = [a if a > 0.0 else math.inf for a in ext]
        if all(math.isinf(a) for a in ext):
            return None
        return cls(*ext, sea_height=float(sea_height))

    @classmethod
    def of_ship(cls, ship, sea_height=0.0):
        """A ship's flight deck (world.ship: deck.aft_edge, deck.width of its config, about
        the ship's centreline) from its landing spot (spot_lever): no forward edge (the
        hangar's face is not one)."""
        cfg = ship.config
        aft = float(ship.spot_lever[0]) - float(cfg["deck.aft_edge"])
        half = 0.5 * float(cfg["deck.width"])
        return cls(aft, math.inf, half, float(sea_height), float(ship.spot_lever[1]))

    @property
    def extent(self):
        return (self.aft, self.fore, self.half_width)

    @property
    def sea(self):
        """The sea surface beyond the edges as the slots.GROUND plane (NED)."""
        return gnd.flat(self.sea_height)

    def over(self, position_ned, point_ned, deck_C):
        """Which of N c.g. positions (N, 3) are over the deck whose point (N, 3) and deck
        FRD -> NED matrix (N, 3, 3) are given: the position in the deck frame within the
        edges."""
        r = np.einsum("nji,nj->ni", deck_C, np.asarray(position_ned) - point_ned)
        along = (-self.aft <= r[:, 0]) & (r[:, 0] <= self.fore)
        return along & (np.abs(r[:, 1] + self.centreline_offset) <= self.half_width)

    def ground(self, over, plane):
        """The ground rows (N, GROUND.N): the deck plane where ``over``, the sea elsewhere."""
        return np.where(np.asarray(over)[:, None], plane, self.sea)


def sample_wind(E, X, t, winds):
    """The wind rows of E at time t (one time, or one per vehicle: rl/'s sub-environments
    each keep their own clock): each vehicle's source (world.wind: ``velocity(t,
    position_ned, velocity_ned)``) at its position and inertial velocity."""
    Cb = quat_to_dcm_batch(X[:, _QUAT])  # body -> NED
    one = np.ndim(t) == 0
    for j, w in enumerate(winds):
        E[j, _WIND] = w.velocity(t if one else t[j], X[j, _POS], Cb[j] @ X[j, _VEL])


@dataclass
class Health:
    """Per vehicle after a step: all finite, speed |v| (m/s), body rate |omega| (rad/s), and
    diverged (non-finite or absurd)."""

    finite: np.ndarray
    speed: np.ndarray
    rate: np.ndarray
    diverged: np.ndarray


class Engine:
    """The stepper of one vehicle type at a fixed step ``dt``: ``step`` advances N rows in
    place (X (N, STATE.N), U (N, 4) the actuator positions, E (N, ENV.N), OUT (N, OUT.N));
    each step in ``substeps`` RK4 steps of dt / substeps; ``parallel``: the rows spread over
    the cores (dynamics.step_batch_parallel: the same results, bit for bit)."""

    def __init__(self, vehicle, dt, P=None, substeps=1, parallel=False):
        v = vehicle.params.values
        self.P = np.asarray(vehicle.P if P is None else P, dtype=float)
        self.dt = float(dt)
        if int(substeps) < 1:
            raise ValueError(f"substeps must be >= 1, got {substeps!r}")
        self.substeps = int(substeps)
        self.parallel = bool(parallel)
        rate = np.asarray(v["controls.rate_limit"], dtype=float)
        self.du_lo, self.du_hi = -rate * self.dt, rate * self.dt
        lim = vehicle.params.control_limits
        self.u_lo, self.u_hi = lim[:, 0], lim[:, 1]
        self.speed_max, self.rate_max = v["envelope.speed_max"], v["envelope.rate_max"]
        self.speed_absurd = ABSURD_SPEED_FACTOR * self.speed_max
        self.rate_absurd = ABSURD_RATE_FACTOR * self.rate_max

    def actuate(self, U, U_cmd):
        """One step of the actuators, in place: toward the command at the rate limits, then
        clamped to the control limits.  Returns True if any moved."""
        new = self._toward(U, U_cmd)
        if new is None:
            return False
        U[...] = new
        return True

    def moves(self, U, U_cmd):
        """Whether ``actuate`` would move the actuators (they stay as they are)."""
        return self._toward(U, U_cmd) is not None

    def _toward(self, U, U_cmd):
        """The actuators one step on (None: they stay, bit for bit)."""
        if U.tobytes() == U_cmd.tobytes():  # the command is reached (cheaper than array_equal)
            return None
        new = np.clip(U + np.clip(U_cmd - U, self.du_lo, self.du_hi), self.u_lo, self.u_hi)
        return None if new.tobytes() == U.tobytes() else new

    def step(self, X, U, U_cmd, E, OUT, k=1):
        """Advance the rows: one step while the actuators move toward U_cmd, else k steps in
        one compiled call.  Returns (steps taken, Health); non-finite rows are put back to
        their state before the step."""
        n, X_good = self._advance(X, U, U_cmd, E, OUT, k)
        return n, self.check(X, OUT, X_good)

    def step_one(self, X, U, U_cmd, E, OUT, k=1):
        """``step`` of a single row with its health as scalars, no Health arrays (SimCore's
        cost per Python call): (steps taken, finite, speed m/s, body rate rad/s)."""
        n, X_good = self._advance(X, U, U_cmd, E, OUT, k)
        return (n, *self._check_one(X, OUT, X_good))

    def step_sampled(self, X, U, E, OUT, k, at, n_at, XS, OS, HS):
        """k steps of row 0 whose actuators stay (``moves`` False), with a sensor sample after
        each step number at[j], j < n_at (dynamics.step_sampled: XS, OS, HS; HS[n_at] the
        end's figures).  The state is left as the steps make it, finite or not."""
        m = self.substeps
        dynamics.step_sampled(X, U, E, self.P, self.dt / m if m > 1 else self.dt, m, int(k),
                              OUT, at, n_at, XS, OS, HS)

    def _advance(self, X, U, U_cmd, E, OUT, k):
        n = 1 if self.actuate(U, U_cmd) else int(k)
        X_good = X.copy()
        m = self.substeps
        # looked up at each call (a test wraps dynamics.step_batch to see who steps)
        h = self.dt / m if m > 1 else self.dt
        if self.parallel:
            dynamics.step_batch_parallel(X, U, E, self.P, h, n * m, OUT,
                                         dynamics.parallel_blocks(len(X)))
        else:
            dynamics.step_batch(X, U, E, self.P, h, n * m, OUT)
        return n, X_good

    def _check_one(self, X, OUT, X_good=None):
        ok, sp, rt = dynamics.state_check(X[0], OUT[0])
        if X_good is not None and not ok:
            X[0] = X_good[0]
            OUT[0, _FS] = 0.0
        return ok, sp, rt

    def check(self, X, OUT, X_good=None):
        """Health of the rows (dynamics.state_check's figures, in one compiled call: a row's
        scalars for one, dynamics.check_batch for more); with X_good the non-finite rows are
        restored from it."""
        if len(X) == 1:  # (scalar arithmetic: numpy's per-call cost dominates one row)
            ok, sp, rt = self._check_one(X, OUT, X_good)
            div = not ok or sp > self.speed_absurd or rt > self.rate_absurd
            return Health(np.array([ok]), np.array([sp]), np.array([rt]), np.array([div]))
        n = len(X)
        finite, speed, rate = np.empty(n, dtype=bool), np.empty(n), np.empty(n)
        dynamics.check_batch(X, OUT, finite, speed, rate)
        diverged = ~finite | (speed > self.speed_absurd) | (rate > self.rate_absurd)
        if X_good is not None and not finite.all():
            bad = ~finite
            X[bad] = X_good[bad]
            OUT[bad, _FS] = 0.0
        return Health(finite, speed, rate, diverged)

    def reason(self, health, i=0):
        """The text of vehicle i's divergence ('' if none)."""
        return self.reason_of(health.finite[i], health.speed[i], health.rate[i])

    def reason_of(self, finite, speed, rate):
        """The divergence text of one row's health figures ('' if none)."""
        if not finite:
            return "non-finite state"
        if speed > self.speed_absurd:
            return (
                f"speed {speed:.1f} m/s: physically absurd "
                f"(> {ABSURD_SPEED_FACTOR:g} x envelope.speed_max)"
            )
        if rate > self.rate_absurd:
            return (
                f"body rate {rate:.1f} rad/s: physically absurd "
                f"(> {ABSURD_RATE_FACTOR:g} x envelope.rate_max)"
            )
        return ""

    def beyond_envelope(self, health, i=None):
        """Per vehicle (or vehicle i alone, as a bool): beyond the flight envelope (speed_max,
        rate_max): a diagnostic."""
        if i is not None:
            return self.beyond(health.speed[i], health.rate[i])
        return (health.speed > self.speed_max) | (health.rate > self.rate_max)

    def beyond(self, speed, rate):
        """One row's speed (m/s) and body rate (rad/s) beyond the flight envelope."""
        return bool(speed > self.speed_max or rate > self.rate_max)
