"""The virtual aircraft without ROS: fixed-step integration, held commands with limits and
rate limits, validated inputs with counters, a moving deck from successive poses,
failsafe on command timeout, the lockstep gate (sim.lockstep) and divergence detection.
sim_node is a thin ROS adapter over this class; the frame conversions to REP 103 live in
model/frames.

Input rules (each refusal is counted in ``counters`` and returned as a short text):

* controls (``set_controls``): at most ``max_joint_names`` names (checked before anything
  is built from the message), names known and unique, positions finite, one per name; an
  empty message is refused and does not reset the command timeout; out-of-limit values are
  clamped (accepted).  The returned texts name a few joints at most ("... and N more").
* deck poses (``set_deck``): the frame must be the odom frame (an empty frame_id is taken as
  odom); the rules of the poses themselves (stamps, rates, jumps, re-acquisition, a first
  deck above the feet, late and missing poses) are sim.deck's (DeckTracker).

The steps themselves (actuator rate limits and clamp, the compiled kernel, divergence) are
sim.engine's, the deck-pose filtering sim.deck's (DeckTracker); SimCore schedules them.
Divergence (the integration stops until reset) means a non-finite state or loads, or a
physically absurd one (speed beyond engine.ABSURD_SPEED_FACTOR x envelope.speed_max = 200 m/s,
body rate beyond ``ABSURD_RATE_FACTOR`` x envelope.rate_max = 96 rad/s for the default
vehicle); the non-finite state itself never stays in ``X`` (the last finite one is kept).
Leaving the flight envelope (speed_max, rate_max) is only a diagnostic: ``beyond_envelope``
and the counter ``envelope_exceeded`` -- crash landings are simulated to rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..model import dynamics
from ..model.contact import contact_points
from ..model import ground as gnd
from ..model import params as prm
from ..model import trim as trim_mod
from ..model.atmosphere import G0
from ..model.frames import (
    enu_to_ned,
    frd_to_flu,
    ned_heading_from_enu_yaw,
    ned_to_enu,
    quat_from_euler,
    quat_ned_frd_to_enu_flu,
    quat_to_dcm,
)
from ..model.params import CONTROL_NAMES
from ..model.slots import CONTROLS, ENV, EULER_STATE, GROUND, STATE
from .deck import DeckTracker
from .engine import Engine, FlightDeck, sample_wind
from .pieces import Pieces
from ..model.vehicle import Vehicle, make_env, make_state
from .lockstep import Gate, refusal, stamp_ns

# named slots of the flat arrays
_GPOINT, _GNORMAL = GROUND.slice("point"), GROUND.slice("normal")
_GS = ENV.slice("ground")
_I_VSLIP = prm.PI.v_slip
_POS, _VEL, _QUAT, _RATES = (STATE.slice(g) for g in ("position", "velocity", "quat", "rates"))
_WIND = ENV.slice("wind")

WIND_OVERRIDE_TIMEOUT = 1.0  # s of sim time an external wind override holds without renewal
WIND_MAX = 100.0  # m/s: a wind override beyond this is refused
RK4_LIMIT = 2.78  # |lambda dt| of RK4's stability boundary (real axis 2.785, imaginary 2.83)
STIFFNESS_MARGIN = 1.5  # the contact modes must stay inside RK4_LIMIT / STIFFNESS_MARGIN
SLIP_MARGIN = 1.5  # friction slope mu g / v_slip at most RK4_LIMIT / SLIP_MARGIN / dt
# a step of 1/rate_hz that cannot carry the contact is split into substeps no finer than this
# (sim_node's default rate_hz): substeps make the low documented rates work; a contact that
# needs finer steps is refused, naming rate_hz to raise (then the integration runs at it)
SUBSTEP_RATE_MAX = 400.0  # Hz
MAX_JOINT_NAMES = 64
_NAME_SHOWN = 40  # characters of one name quoted in a message


@dataclass
class InitialCondition:
    mode: str = "air"  # "air": trimmed at h/R above the deck; "deck": resting on it
    x: float = 0.0  # m, ENU east
    y: float = 0.0  # m, ENU north
    heading: float = 0.0  # rad, ENU yaw (0 = facing east, REP 103)
    speed: float = 0.0  # m/s, along the heading (air mode)
    h_over_r: float = 4.0  # height of the c.g. over the deck / R (air mode)
    deck_height: float = 0.0  # m, ENU z of the (initially flat) deck


@dataclass
class Counters:
    unknown_joint: int = 0
    nonfinite: int = 0
    length_mismatch: int = 0
    clamped: int = 0
    empty_command: int = 0
    duplicate_joint: int = 0
    oversized_command: int = 0
    bad_deck_quaternion: int = 0
    deck_jump: int = 0
    nonfinite_deck: int = 0
    deck_stamp: int = 0  # zero, repeated, reversed, out-of-order or too close stamps
    deck_stamp_jump: int = 0  # stamps far ahead or behind (a clock jump or restart: sim.deck)
    deck_speed: int = 0  # deck speed, acceleration or normal rate beyond the limits
    deck_frame: int = 0  # frame_id other than the odom frame
    deck_implausible: int = 0  # a new deck that would swallow the vehicle's feet
    deck_reacquired: int = 0  # (not a rejection) deck re-acquired after consistent jumps
    deck_stale: int = 0  # (not a rejection) poses stopped: deck motion decayed to rest
    deck_from_model: int = 0  # deck poses ignored: the deck comes from the ship model
    bad_wind: int = 0  # wind overrides refused (non-finite or beyond WIND_MAX)
    foreign_stamp: int = 0  # lockstep inputs stamped with no state's time (or unstamped)
    repeated_answer: int = 0  # (not a rejection) lockstep answers repeated (dropped)
    envelope_exceeded: int = 0  # (not a rejection) entries beyond the flight envelope
    timeouts: int = 0

    def total_rejected(self):
        return (
            self.unknown_joint
            + self.nonfinite
            + self.length_mismatch
            + self.empty_command
            + self.duplicate_joint
            + self.oversized_command
            + self.bad_deck_quaternion
            + self.deck_jump
            + self.nonfinite_deck
            + self.deck_stamp
            + self.deck_stamp_jump
            + self.deck_speed
            + self.deck_frame
            + self.deck_implausible
            + self.bad_wind
            + self.foreign_stamp
        )


def _few(names, n=3):
    """O(1) text naming at most n of the given names (each cut to a few dozen characters)."""
    shown = []
    for s in names[:n]:
        s = str(s)
        shown.append(repr(s if len(s) <= _NAME_SHOWN else s[:_NAME_SHOWN] + "..."))
    more = len(names) - len(shown)
    return ", ".join(shown) + (f" and {more} more" if more > 0 else "")


def _finite(key, value):
    try:
        ok = math.isfinite(float(value))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ValueError(f"'{key}' must be a finite number, got {value!r}")
    return float(value)


@dataclass
class SimCore(Pieces):
    vehicle: Vehicle
    rate: float = 400.0
    initial: InitialCondition = field(default_factory=InitialCondition)
    command_timeout: float = 0.5
    failsafe: str = "hold_trim"  # or "hold_last"
    deck_jump_limit: float = 2.0  # m from the predicted deck per pose update (or 0.5 rad)
    odom_frame: str = "odom"  # the frame deck poses must be given in
    # lockstep (sim.lockstep): step_lockstep integrates one period of lockstep_steps from t
    # only once every topic of lockstep_inputs has given an accepted input stamped t
    lockstep: bool = False
    lockstep_steps: int = 1  # steps per lockstep period (sim_node: one publish period)
    lockstep_inputs: tuple = ("controls",)
    # s of sim time at which the integration ends and the state holds (0: never): a run of a
    # set length ends on the same state however it was paced
    end_time: float = 0.0
    max_joint_names: int = MAX_JOINT_NAMES
    # environment sources of a model-only run (no deck_pose input then): the deck from a ship
    # model (world.ship.Ship or world.deck_replay.DeckReplay: ``ground_plane(t)``, the
    # slots.GROUND plane with its rates) and the wind at the vehicle (world.wind.Wind:
    # ``velocity(t, position_ned, velocity_ned)``, with its mean ``mean.velocity(height)`` for
    # the initial trim), sampled every ``env_period`` s (between samples the deck moves on
    # with its rates)
    ship: object = None
    wind: object = None
    env_period: float = 0.01
    # a flight deck of finite size (the model-only landing's): (aft, fore, half width) in m,
    # in the deck frame from the deck's point (the deck_pose position: the landing spot),
    # each 0 or inf for no edge on that side (None: the deck plane is unbounded); beyond its
    # edges the ground is the flat surface at ENU z = beyond_height (the mean sea level).
    # Where the vehicle's c.g. is (over the deck or beyond) is checked every env_period; the
    # initial flat deck (initial.deck_height, before the first pose) has no edges.
    deck_extent: tuple = None
    beyond_height: float = 0.0
    # the sensors (world.sensors.SensorSuite for one vehicle, or None): sampled between steps
    # at their sample times (the integration is cut there), drained with ``pop_sensors``
    sensors: object = None

    def __post_init__(self):
        self.set_command_policy(self.command_timeout, self.failsafe)
        self.rate = _finite("rate_hz", self.rate)
        if self.rate <= 0:
            raise ValueError(f"'rate_hz' must be > 0, got {self.rate!r}")
        self.deck_jump_limit = _finite("deck_jump_limit", self.deck_jump_limit)
        self.env_period = _finite("env_period", self.env_period)
        if self.env_period <= 0:
            raise ValueError(f"'env_period' must be > 0, got {self.env_period!r}")
        self.beyond_height = _finite("beyond_height", self.beyond_height)
        self.flight_deck = FlightDeck.from_extent(self.deck_extent, self.beyond_height)
        self.deck_extent = None if self.flight_deck is None else self.flight_deck.extent
        self.set_end_time(self.end_time)
        if int(self.lockstep_steps) < 1:
            raise ValueError(f"'lockstep_steps' must be >= 1, got {self.lockstep_steps!r}")
        self.lockstep_steps = int(self.lockstep_steps)
        self.gate = Gate(self.lockstep_inputs)  # (refuses an unknown input)
        self.lockstep_inputs = self.gate.inputs
        self.dt = 1.0 / self.rate
        self._check_initial()
        self.limits = self.vehicle.params.control_limits
        self.P = self._integrator_params()
        self.engine = Engine(self.vehicle, self.dt, self.P, self.substeps)
        self.counters = Counters()
        self.deck = DeckTracker(
            self.dt,
            self.counters,
            self._deepest_contact,
            self._co_move,
            jump_limit=self.deck_jump_limit,
            flight_deck=self.flight_deck,
            from_model=self.ship is not None,
        )
        if self.sensors is not None:
            self.sensors.mass = self.vehicle.params.values["mass.weight"] / G0
        self._out_now = np.zeros((1, dynamics.NOUT))  # the loads at the state the sensors sample
        self._sampled = None  # _run_sampled's buffers
        self._xdot = np.zeros(STATE.N)
        self._index = {n: i for i, n in enumerate(CONTROL_NAMES)}
        self.reset()

    # -- validation of everything that feeds the state ---------------------------------------
    def _check_initial(self):
        ic = self.initial
        for name in ("x", "y", "heading", "speed", "h_over_r", "deck_height"):
            setattr(ic, name, _finite(f"initial.{name}", getattr(ic, name)))
        if ic.h_over_r <= 0:
            raise ValueError(f"'initial.h_over_r' must be > 0, got {ic.h_over_r!r}")
        vmax = self.vehicle.params.values["envelope.speed_max"]
        if not 0.0 <= ic.speed <= vmax:
            raise ValueError(
                f"'initial.speed' must be within [0, {vmax:g}] m/s (envelope.speed_max), "
                f"got {ic.speed!r}"
            )

    def _resting_on_the_deck(self, north, east, feet_down, psi, u):
        """The state at rest, level on the deck whose feet-touch height is ``feet_down``
        (NED), in static equilibrium: the gear's sink under the weight and the idle rotors'
        force found by the secant method on the vertical acceleration (the gear law is
        nonlinear: pad, preload, leg), so a deck start does not begin with a bounce."""
        W = self.vehicle.params.values["mass.weight"]
        k = self.vehicle.params.values["contact.gear_stiffness"]

        def accel(sink):
            x = make_state(position_ned=(north, east, feet_down + sink), euler=(0.0, 0.0, psi))
            return x, self.vehicle.evaluate(x, u, self.E[0])[1][STATE.I.velocity_w]

        s0, s1 = 0.0, W / (4.0 * k)
        (_, a0), (x, a1) = accel(s0), accel(s1)
        for _ in range(30):
            if abs(a1) < 1e-9 or a1 == a0:
                break
            s0, s1, a0 = s1, s1 - a1 * (s1 - s0) / (a1 - a0), a1
            x, a1 = accel(s1)
        return x

    def _contact_points(self):
        return contact_points(self.vehicle.params.values)

    def _integrator_params(self):
        """Refuse contact stiffness/damping that cannot hold the vehicle up; set ``substeps``,
        the fewest equal RK4 substeps of a step of 1/rate_hz that carry the contact modes
        (|lambda| dt / substeps within RK4_LIMIT / STIFFNESS_MARGIN; 1 at the rates the
        packaged vehicles carry, 130 Hz and up; 13 at rate_hz 10), refusing a contact that
        needs substeps finer than SUBSTEP_RATE_MAX; return the parameter vector with the friction
        regularisation set to the smallest slip velocity the substep resolves (the vehicle
        file's value if larger)."""
        v = self.vehicle.params.values
        m = v["mass.weight"] / G0
        W = v["mass.weight"]
        Minv = 1.0 / np.array([m, m, m, v["mass.Ix"], v["mass.Iy"], v["mass.Iz"]])
        gear, rim = self._contact_points()
        leg = float(np.max(gear[:, 2]) - v["geometry.rim_offset_z"])  # feet below the hull rim
        zlim = RK4_LIMIT / STIFFNESS_MARGIN
        self.substeps = 1
        for key, pts, k, c, carrying in (
            ("gear", gear, v["contact.gear_stiffness"], v["contact.gear_damping"], len(gear)),
            ("rim", rim, v["contact.rim_stiffness"], v["contact.rim_damping"], 2),
        ):
            sink = W / (carrying * k)
            if sink > max(leg, 0.05):
                raise ValueError(
                    f"'contact.{key}_stiffness' = {k:g} N/m is too soft: the weight alone "
                    f"sinks the vehicle {sink:.3g} m into the deck "
                    f"(more than the {max(leg, 0.05):.2f} m gear leg)"
                )
            for sets in (pts, pts[:1]):  # all points in contact, and one alone
                z_k = self._contact_mode(sets, k, 0.0, Minv)
                z = self._contact_mode(sets, k, c, Minv)
                need = max(1, math.ceil(z / zlim - 1e-12))
                if need > 1 and need * self.rate > SUBSTEP_RATE_MAX * (1 + 1e-12):
                    name = f"contact.{key}_stiffness" if z_k > zlim else f"contact.{key}_damping"
                    raise ValueError(
                        f"'{name}' (stiffness {k:g} N/m, damping {c:g} N s/m): its contact mode "
                        f"(|lambda| dt = {z:.2f}) is beyond what the RK4 at "
                        f"rate_hz = {self.rate:g} can carry (at most {zlim:.2f}, in substeps "
                        f"up to {SUBSTEP_RATE_MAX:g} Hz); lower it or raise rate_hz"
                    )
                self.substeps = max(self.substeps, need)
        P = np.array(self.vehicle.P, dtype=float, copy=True)
        mu = v["contact.friction"]
        self.slip_velocity = max(
            float(v["contact.slip_velocity"]),
            SLIP_MARGIN * mu * G0 * self.dt / self.substeps / RK4_LIMIT,
        )
        P[_I_VSLIP] = self.slip_velocity
        return P

    def _contact_mode(self, pts, k, c, Minv):
        """Largest |lambda| dt of the contact points' normal spring-damper on the rigid body
        (normal = body z, the vehicle level on the deck)."""
        J = np.array(
            [[0.0, 0.0, 1.0, b[1], -b[0], 0.0] for b in pts]
        )  # d(normal displacement)/d(x, y, z, p, q, r)
        K = k * J.T @ J
        C = c * J.T @ J
        A = np.zeros((12, 12))
        A[:6, 6:] = np.eye(6)
        A[6:, :6] = -Minv[:, None] * K
        A[6:, 6:] = -Minv[:, None] * C
        return float(np.max(np.abs(np.linalg.eigvals(A)))) * self.dt

    # -- state -------------------------------------------------------------------------
    def reset(self):
        ic = self.initial
        self.t = 0.0
        self.steps = 0
        self.paused = False
        self.diverged = False
        self.diverged_reason = ""
        self.in_failsafe = False
        self.beyond_envelope = False
        self.gate.restart()
        self.gate.open(0)
        psi = ned_heading_from_enu_yaw(ic.heading)
        north, east, _ = enu_to_ned((ic.x, ic.y, 0.0))
        deck_down = -ic.deck_height
        self.E = make_env(gnd.flat(ic.deck_height))[None].copy()
        self.deck.reset(self.E)
        R = self.vehicle.params.R
        if ic.mode == "deck":
            feet = float(
                np.max(np.asarray(self.vehicle.params.values["contact.gear_points"])[:, 2])
            )
            idle = np.zeros(CONTROLS.N)
            idle[CONTROLS.I.collective] = max(self.limits[CONTROLS.I.collective, 0], -0.03)
            self.u_trim = idle
            x = self._resting_on_the_deck(north, east, deck_down - feet, psi, idle)
        elif ic.mode == "air":
            cond = trim_mod.TrimCondition(
                speed=ic.speed,
                h_over_r=ic.h_over_r,
                heading=psi,
                altitude=ic.deck_height + ic.h_over_r * R,
                wind=self._mean_wind(ic.deck_height + ic.h_over_r * R),
            )
            tr = trim_mod.trim(self.vehicle, cond)
            if not tr.converged:
                raise ValueError(f"no trim for the initial condition: {tr.reason}")
            s = tr.state
            x = make_state(
                position_ned=(north, east, deck_down - ic.h_over_r * R),
                velocity_body=s[EULER_STATE.slice("velocity")],
                euler=(s[EULER_STATE.I.euler_phi], s[EULER_STATE.I.euler_theta], psi),
            )
            self.u_trim = tr.controls.copy()
        else:
            raise ValueError("initial mode must be 'air' or 'deck'")
        if not np.all(np.isfinite(x)):
            raise ValueError("the initial condition gives a non-finite state")
        self.X = x[None].copy()
        self.U_cmd = self.u_trim.copy()
        self.U = self.u_trim.copy()
        self.OUT = np.zeros((1, dynamics.NOUT))
        self.last_command_t = 0.0
        if self.wind is not None and hasattr(self.wind, "reset"):
            self.wind.reset()
        self._co_move_pending = ic.mode == "deck"
        self._wind_override = None
        self._env_next = 0.0
        self._update_env()
        if self.ship is not None:
            self._co_move(self.E[0, ENV.slice("ground_velocity")])
            if ic.mode == "air":
                self._clear_of_the_deck()
        self.OUT[0], _ = self.vehicle.evaluate(self.X[0], self.U, self.E[0])
        self._sensor_next = math.inf
        # the IMU whose samples step takes inside its calls (fuse_samples), the other sensors
        s = self.sensors
        on = s is not None and s["imu"].enabled
        self._imu = s["imu"] if on else None
        self._other_sensors = [o for o in s.active if o.name != "imu"] if on else []
        if s is not None:
            s.reset()
            self._sample_sensors()

    def _clear_of_the_deck(self):
        """An air start over a ship's deck is above it: initial.deck_height is the ground the
        hover height counts from, and a vehicle put inside the deck would be thrown out of it
        at once (hundreds of m/s in the first steps: a divergence, not a flight)."""
        g = self.E[0, _GS]
        depth = self._deepest_contact(g[_GPOINT], g[_GNORMAL])
        if depth > 0.0:
            up = -float(g[_GPOINT][2])
            raise ValueError(
                f"the initial condition puts the vehicle {depth:.2f} m inside the ship's deck "
                f"(its surface at {up:.2f} m above the sea under the start): initial.deck_height "
                f"({self.initial.deck_height:g} m) is the height the hover counts from"
            )

    def _co_move(self, deck_velocity_ned):
        """A vehicle that starts resting on the deck (initial.mode deck) moves with it: at the
        deck's first measured velocity the vehicle takes it (once), instead of being dragged up
        to the ship's speed by friction (a slide of U^2 / (2 mu g), 0.8 m at 3 m/s)."""
        if not self._co_move_pending:
            return
        self._co_move_pending = False
        x = self.X[0]
        x[_VEL] = quat_to_dcm(x[_QUAT]).T @ np.asarray(deck_velocity_ned, dtype=float)

    # -- environment sources (model-only runs) ------------------------------------------------
    def _mean_wind(self, height):
        """The wind source's mean wind at a height (m above the sea), NED, for the trim."""
        mean = getattr(self.wind, "mean", None)
        if mean is None:
            return (0.0, 0.0, 0.0)
        return tuple(float(w) for w in mean.velocity(max(height, 0.0)))

    def _update_env(self):
        """Sample the deck and wind sources into the environment row at the present time; an
        external wind override (set_wind_override) replaces the wind model while it is fresh."""
        if self.ship is not None:
            spot = getattr(self.ship, "spot", None)
            if spot is None:
                self.deck.set_sample(self.ship.ground_plane(self.t), None, self.t)
            else:
                s = spot(self.t)
                self.deck.set_sample(s.ground_plane(), s.quat, self.t)
        if self.flight_deck is not None:
            self.deck.over_or_beyond(self.t, self.X[0, _POS])
        override = self._wind_override
        if override is not None and self.t - override[0] <= WIND_OVERRIDE_TIMEOUT:
            self.E[0, _WIND] = override[1]
        elif self.wind is not None:
            sample_wind(self.E, self.X, self.t, (self.wind,))
        else:
            self.E[0, _WIND] = 0.0
        self._env_next = self.t + self.env_period

    # -- the deck plane (sim.deck.DeckTracker), and the surface beyond a finite deck ----------
    def deck_row(self):
        """The deck plane now (slots.GROUND: point, normal, velocity, normal rate; NED): the
        environment row's ground over the deck, the kept one moved on to now beyond it."""
        return self.deck.row(self.t)

    def deck_quat_ned(self):
        """The deck frame's attitude now (deck FRD -> NED, w first)."""
        return self.deck.quat_ned(self.t)

    @property
    def beyond_deck(self):
        """The vehicle's c.g. is beyond the finite deck's edges (the ground is the sea)."""
        return self.deck.beyond

    @property
    def deck_stale(self):
        """Deck poses stopped coming: the deck motion decayed to rest."""
        return self.deck.stale

    def set_wind_override(self, wind_enu, stamp=None):
        """An external wind (ENU, m/s) that replaces the wind model at the vehicle for the next
        WIND_OVERRIDE_TIMEOUT s of sim time (then the model, or calm, again); ``stamp`` (s):
        the state it answers (lockstep, ``gate``).  Returns a list of problems (empty if
        accepted or dropped as a repeat)."""
        verdict, problems = self._lockstep_check("wind", stamp)
        if problems is not None:
            return problems
        w = np.asarray(wind_enu, dtype=float)
        if w.shape != (3,) or not np.all(np.isfinite(w)) or np.linalg.norm(w) > WIND_MAX:
            self.counters.bad_wind += 1
            return [f"wind override must be 3 finite components of at most {WIND_MAX:g} m/s"]
        self._wind_override = (self.t, enu_to_ned(w))
        self._update_env()
        if verdict == "now":
            self.gate.hold("wind")
        return []

    def _lockstep_check(self, topic, stamp, ns=None):
        """(the gate's verdict, None: go on and apply the input | the problems to return):
        in lockstep an input of a topic that takes part is applied only when it answers the
        state waited on (sim.lockstep.Gate.check); a repeat is dropped, a foreign stamp (or
        none) refused and counted.  ``ns``: the stamp in integer nanoseconds, if known."""
        if not self.lockstep:
            return "free", None
        if stamp is None:
            if topic not in self.gate.inputs:
                return "free", None
            self.counters.foreign_stamp += 1
            return "ahead", [f"{topic} without a stamp in lockstep: refused"]
        s = stamp_ns(stamp) if ns is None else ns
        verdict = self.gate.check(topic, s)
        if verdict in ("held", "repeat"):
            self.counters.repeated_answer += 1
            return verdict, []
        if verdict in ("stale", "ahead"):
            self.counters.foreign_stamp += 1
            return verdict, [refusal(topic, verdict, s, self.gate.t_ns)]
        return verdict, None

    def wind_enu(self):
        """The wind applied at the vehicle now (ENU, m/s)."""
        return ned_to_enu(self.E[0, _WIND])

    # -- inputs --------------------------------------------------------------------------
    def set_controls(self, names, positions, stamp=None):
        """Apply a (possibly partial) command; ``stamp`` (s): the state it answers (lockstep,
        ``gate``).  Returns a list of problems (empty if accepted or dropped as a repeat;
        clamping is accepted with a problem text).  O(n) in the message size, refused before
        anything is built beyond ``max_joint_names``; the texts are a few names long."""
        verdict, refused = self._lockstep_check("controls", stamp)
        if refused is not None:
            return refused
        n, npos = len(names), len(positions)
        if n == 0 and npos == 0:
            self.counters.empty_command += 1
            return ["empty command (no names): ignored, the command timeout is not reset"]
        if n > self.max_joint_names or npos > self.max_joint_names:
            self.counters.oversized_command += 1
            return [f"{n} names / {npos} positions: more than {self.max_joint_names}, refused"]
        if n != npos:
            self.counters.length_mismatch += 1
            return [f"{n} names but {npos} positions"]
        names = list(names)
        unknown = [s for s in names if not isinstance(s, str) or s not in self._index]
        if unknown:
            self.counters.unknown_joint += 1
            return [f"unknown joint names {_few(unknown)} (known: {', '.join(CONTROL_NAMES)})"]
        if len(set(names)) != n:
            seen, dup = set(), []
            for s in names:
                if s in seen and s not in dup:
                    dup.append(s)
                seen.add(s)
            self.counters.duplicate_joint += 1
            return [f"duplicate joint names {_few(dup)}: refused"]
        try:
            vals = np.array(positions, dtype=float)
        except (TypeError, ValueError):
            self.counters.nonfinite += 1
            return ["positions are not numbers"]
        if vals.shape != (n,) or not np.all(np.isfinite(vals)):
            self.counters.nonfinite += 1
            return ["non-finite positions"]
        problems = []
        u = self.U_cmd.copy()
        for s, v in zip(names, vals):
            i = self._index[s]
            lo, hi = self.limits[i]
            if v < lo or v > hi:
                self.counters.clamped += 1
                problems.append(f"{s} = {v:.6g} rad clamped to [{lo:.3f}, {hi:.3f}]")
                v = min(max(v, lo), hi)
            u[i] = v
        self.U_cmd = u
        self.last_command_t = self.t
        self.in_failsafe = False
        if verdict == "now":
            self.gate.hold("controls")
        return problems

    def _deepest_contact(self, p_ned, n_ned):
        """Deepest penetration (m, > 0 inside) of the vehicle's contact points into a plane."""
        x = self.X[0]
        C = quat_to_dcm(x[_QUAT])
        gear, rim = self._contact_points()
        pts = x[_POS] + np.concatenate([gear, rim]) @ C.T
        return float(np.max((pts - p_ned) @ n_ned))

    def set_deck(self, stamp, position_enu, quat_enu, frame_id=None, now=None, ns=None):
        """A deck pose in odom (ENU): a point of the deck and its attitude quaternion (w, x, y, z),
        whose z axis is the deck normal; ``stamp`` in seconds, ``ns`` the same stamp in integer
        nanoseconds (sim_node: the header's sec * 10**9 + nanosec, compared exactly; None:
        ``stamp`` to the nearest nanosecond), ``frame_id`` (None: not checked; "" is taken as
        the odom frame), ``now`` the receiver's time on the stamp's clock (s; None: the pose is
        taken as current).  The deck velocity and normal rate follow from the previous pose
        and the stamps.  Returns a list of problems (empty if accepted; a re-acquisition is
        accepted with a warning text)."""
        if self.ship is not None:
            self.counters.deck_from_model += 1
            return ["deck pose ignored: the deck comes from the ship model"]
        if frame_id is not None and frame_id not in ("", self.odom_frame):
            self.counters.deck_frame += 1
            return [f"deck pose in frame {_few([frame_id])}, not '{self.odom_frame}': refused"]
        verdict, refused = self._lockstep_check("deck_pose", stamp, ns)
        if refused is not None:
            return refused
        before = self.counters.total_rejected()
        # a lockstep answer is stamped with the state's own time, t = 0 included
        problems = self.deck.set_pose(
            self.t, stamp, position_enu, quat_enu, now, current=verdict == "now", ns=ns
        )
        if verdict == "now" and self.counters.total_rejected() == before:
            self.gate.hold("deck_pose")
        return problems

    # -- lockstep, pause, counters (what a driver such as sim_node sets) ---------------------
    def set_lockstep(self, flag=None, inputs=None, steps=None):
        """Lockstep on or off, the topics that take part (sim.lockstep.INPUTS), the steps of one
        period; None keeps a value.  The gate waits on the state of now from here on."""
        if steps is not None:
            if int(steps) < 1:
                raise ValueError(f"'lockstep_steps' must be >= 1, got {steps!r}")
            self.lockstep_steps = int(steps)
        if inputs is not None:
            self.gate.set_inputs(inputs)
            self.lockstep_inputs = self.gate.inputs
        if flag is not None:
            self.lockstep = bool(flag)
        self.gate.open(stamp_ns(self.t))

    def set_end_time(self, end_time):
        """The sim time (s, >= 0; 0: never) at which the integration ends (``ended``)."""
        v = _finite("end_time", end_time)
        if v < 0:
            raise ValueError("'end_time' must be >= 0 (0: never)")
        self.end_time = v

    @property
    def ended(self):
        """Sim time has reached end_time (> 0): no step starts any more."""
        return self.end_time > 0.0 and self.t >= self.end_time - 0.5 / self.rate

    def lockstep_waiting(self):
        """(the inputs not yet held for the state of now, wall s waited): sim.lockstep.Gate."""
        return self.gate.waiting()

    def set_command_policy(self, command_timeout=None, failsafe=None):
        """Change at run time the s without a command before the failsafe (0: never) and
        the failsafe (hold_trim or hold_last); None keeps a value."""
        if failsafe is not None:
            if failsafe not in ("hold_trim", "hold_last"):
                raise ValueError("failsafe must be 'hold_trim' or 'hold_last'")
            self.failsafe = failsafe
        if command_timeout is not None:
            t = _finite("command_timeout", command_timeout)
            if t < 0:
                raise ValueError("'command_timeout' must be >= 0 (0: no timeout)")
            self.command_timeout = t

    def pause(self, flag):
        """Pause (True) or resume (False) the integration (``reset`` resumes it)."""
        self.paused = bool(flag)

    def count(self, name):
        """Count one input refused by the caller before it reached SimCore (sim_node: a
        controls message refused unread, a wind in another frame); ``name``: a Counters
        field."""
        if not isinstance(getattr(self.counters, name, None), int):
            raise ValueError(f"no counter {name!r}")
        setattr(self.counters, name, getattr(self.counters, name) + 1)

    # -- time ----------------------------------------------------------------------------
    def step_lockstep(self):
        """In lockstep: one period (lockstep_steps) from t once every input of lockstep_inputs
        answering the state of t is held; returns the steps taken (0: still waiting, paused or
        diverged).  The gate then waits on the new state."""
        if self.paused or self.diverged or self.ended or not self.gate.ready():
            return 0
        n = self.step(self.lockstep_steps)
        self.gate.open(stamp_ns(self.t))
        return n

    def _check_timeout(self):
        """The failsafe: no accepted command for command_timeout s (0: never)."""
        if (
            self.command_timeout > 0
            and self.t - self.last_command_t > self.command_timeout
            and not self.in_failsafe
        ):
            self.in_failsafe = True
            self.counters.timeouts += 1
            if self.failsafe == "hold_trim":
                self.U_cmd = self.u_trim.copy()

    def step(self, n=1):
        """Advance n fixed steps (no-op while paused or diverged).  Returns the steps taken.
        The engine (sim.engine) moves the actuators at their rate limits one step at a time;
        once the command is reached it takes the steps in one compiled call, cut here at the
        next possible command timeout, deck schedule change, environment sample and sensor
        sample; a run of cuts that are IMU samples alone is one call that takes the samples
        inside it (``_imu_run``: the same steps, samples and figures).  Nothing once
        ``ended``."""
        if self.paused or self.diverged or self.ended:
            return 0
        done = 0
        while done < n:
            self._check_timeout()
            kd = self.deck.schedule(self.t)
            if self._env_sources() and self.t >= self._env_next - 1e-9:
                self._update_env()
            k = self._piece(self.t, n - done, kd, self._sensor_next)
            moved = self._imu_run(k, n - done)
            if moved:
                done += moved
                continue
            k, finite, speed, rate = self.engine.step_one(
                self.X, self.U[None], self.U_cmd[None], self.E, self.OUT, k
            )
            self.steps += k
            self.t = self.steps * self.dt
            done += k
            reason = self._divergence(finite, speed, rate)
            if reason:
                self.diverged = True
                self.diverged_reason = reason
                break
            if self.t >= self._sensor_next - 1e-9:
                self._sample_sensors()
        return done

    # -- sensors -------------------------------------------------------------------------
    def _sample_sensors(self):
        """The due sensors measure the present state (with the loads evaluated at it: OUT
        holds those of the last step's start)."""
        s = self.sensors
        if s["imu"].next_time <= self.t + 1e-9:  # (only the IMU reads them)
            dynamics.derivs(self.X[0], self.U, self.E[0], self.P, self._out_now[0], self._xdot)
        g = self.deck_row()[None]  # (the range sensor sees the ground in E: the sea beyond)
        due = self.t >= s["deck_relative"].next_time - 1e-9  # (the deck attitude only then)
        q = self.deck_quat_ned()[None] if due else None
        s.sample(self.t, self.X, self._out_now, self.E, g[:, _GPOINT], q)
        self._sensor_next = s.next_time

    def pop_sensors(self):
        """{sensor name: [measurements delivered by now]} (world.sensors; {} without)."""
        return {} if self.sensors is None else self.sensors.pop(self.t)

    def _divergence(self, finite, speed, rate):
        """The engine's divergence text ('' if none) of the row's health figures
        (Engine.step_one); the envelope diagnostic meanwhile."""
        if finite:
            beyond = self.engine.beyond(speed, rate)
            if beyond and not self.beyond_envelope:
                self.counters.envelope_exceeded += 1
            self.beyond_envelope = beyond
        return self.engine.reason_of(finite, speed, rate)

    # -- outputs in ROS conventions ----------------------------------------------------------
    def odom(self):
        """(position ENU, quaternion (w,x,y,z) FLU->ENU, linear velocity FLU, angular FLU)."""
        x = self.X[0]
        return (
            ned_to_enu(x[_POS]),
            quat_ned_frd_to_enu_flu(x[_QUAT]),
            frd_to_flu(x[_VEL]),
            frd_to_flu(x[_RATES]),
        )

    def deck_pose_enu(self):
        g = self.deck_row()
        return ned_to_enu(g[_GPOINT]), -ned_to_enu(g[_GNORMAL])


def deck_quaternion_enu(roll=0.0, pitch=0.0, yaw=0.0):
    """ENU attitude quaternion (w, x, y, z) of a deck rolled/pitched about its own axes (the
    same Z-Y-X composition as the body attitude, frames.quat_from_euler)."""
    return np.array(quat_from_euler(roll, pitch, yaw))
