"""The two tasks over rl/flight.py's rows: a hover hold in ground effect (``HoverFlight``)
and the deck landing of the campaign (``LandingFlight``).  Their rewards term by term, with
the source of each, are in docs/rl.md; the weights are the class constants below.

Hover: flat ground at ENU height 0, the vehicle trimmed at ``h_over_r`` (default 1: c.g.
0.55 m over the ground, in ground effect; model.trim's hover trim) over the origin, started
with a small random perturbation of its state; optional wind (world.wind.Wind: a mean wind
from a random direction with Dryden turbulence, no ship).

Deck landing: the landing of scenarios/landing.py, the world of each episode built by its
own functions (``environment``: the ship in its seaway, the wind over the deck with
turbulence and air-wake; ``start_batch``: astern of the spot, moving with the ship, trimmed
in the mean wind) for a LandingCase drawn as the campaign draws its landings (its seed and
dispersions: scenarios/campaign.py ``landing_seed``, ``draw_dispersions``), and judged by the
landing report's monitor (scenarios/landing_report.py TouchdownMonitor, at every
integration step near the deck: landing.fly_substeps) -- its end (settled after the settle
time, capsized, ditched), a divergence or a turn-over end the episode, and the report rides
in the last step's info.  The policy has no procedure phases: every contact counts as the
final descent's (no "early contact").
"""

from __future__ import annotations

import math

import numpy as np

from ..control.deck_autopilot import Phase
from ..model import ground as gnd
from ..model import trim as trim_mod
from ..model.frames import quat_to_dcm_batch, tilt_from_dcm
from ..model.slots import ENV, GROUND, OUT, STATE
from ..model.vehicle import make_env, make_state
from ..scenarios import campaign, landing
from ..sim.engine import FlightDeck, sample_wind
from ..world import wind as windmod
from ..world.wind_batch import WindBatch
from .flight import BatchFlight

_POS, _VEL, _QUAT, _RATES = (STATE.slice(g) for g in ("position", "velocity", "quat", "rates"))
_GROUND = ENV.slice("ground")
_GPOINT, _GVEL = GROUND.slice("point"), GROUND.slice("velocity")
SEED_MAX = 2**31 - 1  # an episode's world seed is drawn in [0, SEED_MAX)
_HOVER_TRIMS: dict = {}  # per process: (vehicle parameters, h/R) -> hover trim


def _integrate_plain(engine, sub, X, U, u_cmd, E, OUT, rows):
    """``sub`` integration steps of ``rows`` toward u_cmd (engine.step: k steps in one call
    once the actuators rest); which rows diverged."""
    Xa, Ua, Ea, Oa = X[rows], U[rows], E[rows], OUT[rows]
    diverged = np.zeros(len(rows), dtype=bool)
    done = 0
    while done < sub:
        n, health = engine.step(Xa, Ua, u_cmd, Ea, Oa, sub - done)
        diverged |= health.diverged
        done += n
    X[rows], U[rows], E[rows], OUT[rows] = Xa, Ua, Ea, Oa
    return diverged


class _Spot:
    """A ship's spot motion (world.deck_state.DeckState) as landing.spots_of reads it."""

    def __init__(self, spot):
        self.spot = spot


class HoverFlight(BatchFlight):
    """Hover hold in ground effect.  Reward per control step (docs/rl.md, "Hover"):
    ALIVE (1 - min(1, c)) with the cost c = (|dp| / P_SCALE)^2 + W_SPEED |v|^2
    + (tilt / TILT_SCALE)^2 + W_RATE |omega|^2 + W_ACTION |a|^2 / 4 (each step alive is worth
    0 to ALIVE, so ending early never pays); CRASH once on a termination."""

    ALIVE = 1.0
    P_SCALE = 0.5  # m
    W_SPEED = 0.1  # 1/(m/s)^2
    TILT_SCALE = 0.35  # rad (20 deg)
    W_RATE = 0.05  # 1/(rad/s)^2
    W_ACTION = 0.05
    CRASH = -10.0
    TILT_LIMIT = math.radians(60.0)  # beyond it the hover is lost
    BOX = 2.0  # m from the hover point

    def __init__(self, n, h_over_r=1.0, wind_speed=0.0, perturbation=1.0, max_time=10.0, **kw):
        super().__init__(n, **kw)
        self.h_over_r = float(h_over_r)
        key = (hash(self.vehicle.P.tobytes()), self.h_over_r)
        if key not in _HOVER_TRIMS:
            tr = trim_mod.trim(self.vehicle, trim_mod.TrimCondition(h_over_r=self.h_over_r))
            if not tr.converged:
                raise ValueError(f"no hover trim at h/R = {h_over_r:g}: {tr.reason}")
            _HOVER_TRIMS[key] = (tr.controls.copy(), tr.euler.copy())
        self.trim_u, self.trim_euler = _HOVER_TRIMS[key]
        self.target = np.array([0.0, 0.0, -self.h_over_r * self.vehicle.params.R])
        self.wind_speed = float(wind_speed)
        self.perturbation = float(perturbation)
        self.max_steps = int(math.ceil(float(max_time) / self.control_period - 1e-9))
        self.E = np.tile(make_env(gnd.flat(0.0)), (self.n, 1))
        self.winds = [None] * self.n

    def _episode(self, i, rng, options):
        z = rng.standard_normal(12) * self.perturbation
        seed = int(rng.integers(SEED_MAX))
        direction = float(rng.uniform(0.0, 2.0 * math.pi))
        e = self.trim_euler + 0.03 * z[6:9] * np.array([1.0, 1.0, 0.0])
        self.X[i] = make_state(
            position_ned=self.target + z[0:3] * np.array([0.1, 0.1, 0.03]),
            velocity_body=0.1 * z[3:6],
            euler=e,
            rates=0.03 * z[9:12],
        )
        self.U[i] = self.u_trim[i] = self.trim_u
        self.E[i] = make_env(gnd.flat(0.0))
        self.winds[i] = (
            windmod.Wind(speed=self.wind_speed, direction_from=direction, seed=seed)
            if self.wind_speed > 0.0 else None
        )
        self.reset_sensors(i, seed)
        self.spot_pos[i] = (self.target[0], self.target[1], 0.0)  # the ground under the point

    def _world(self, rows, t):
        if self.wind_speed > 0.0:
            Ea = self.E[rows]
            sample_wind(Ea, self.X[rows], t, [self.winds[i] for i in rows])
            self.E[rows] = Ea

    def _integrate(self, rows, t, u_cmd):
        return _integrate_plain(self.engine, self.sub, self.X, self.U, u_cmd, self.E, self.OUT,
                                rows)

    def _judge(self, rows, actions, diverged):
        X = self.X[rows]
        C = quat_to_dcm_batch(X[:, _QUAT])
        dp = X[:, _POS] - self.target
        v = np.einsum("nij,nj->ni", C, X[:, _VEL])
        tilt = tilt_from_dcm(C)
        w = X[:, _RATES]
        dist2 = np.einsum("ni,ni->n", dp, dp)
        cost = (
            dist2 / self.P_SCALE**2
            + self.W_SPEED * np.einsum("ni,ni->n", v, v)
            + (tilt / self.TILT_SCALE) ** 2
            + self.W_RATE * np.einsum("ni,ni->n", w, w)
            + self.W_ACTION * np.einsum("ni,ni->n", actions, actions) / 4.0
        )
        reward = self.ALIVE * (1.0 - np.minimum(cost, 1.0))
        touched = self.OUT[rows, OUT.I.contact_normal_force] > 0.0
        terminated = (
            diverged | touched | (tilt > self.TILT_LIMIT) | (dist2 > self.BOX**2)
            | ~np.isfinite(reward)
        )
        reward = np.where(np.isfinite(reward), reward, 0.0) + np.where(terminated, self.CRASH, 0.0)
        truncated = (self.k[rows] >= self.max_steps) & ~terminated
        return reward, terminated, truncated, [None] * len(rows)


class LandingFlight(BatchFlight):
    """The deck landing.  Reward per control step (docs/rl.md, "Deck landing"):
    W_PROGRESS (Phi' - Phi) with Phi = -(horizontal distance from the spot + height of the
    lowest foot over the deck) (potential-based shaping), - W_TILT tilt^2 - W_RATE |omega|^2
    - W_ACTION |a|^2 / 4; on a termination PASS or FAIL by the landing report."""

    CHUNK = 50  # control steps of spot motion computed at a time (world.ship, on a grid)
    W_PROGRESS = 10.0  # 1/m
    W_TILT = 1.0  # 1/rad^2, tilt from the deck normal
    W_RATE = 0.1  # 1/(rad/s)^2
    W_ACTION = 0.01
    PASS = 100.0
    FAIL = -100.0

    def __init__(
        self,
        n,
        sea_states=(4,),
        wod_speeds=(10.0,),
        wod_directions=(0.0,),
        dispersions=True,
        max_time=40.0,
        config=None,
        rate=None,
        **kw,
    ):
        cfg = landing.load_config(config)
        super().__init__(n, rate=cfg["scenario.rate"] if rate is None else rate, **kw)
        self.cfg = cfg
        self.sea_states = tuple(int(s) for s in np.atleast_1d(sea_states))
        self.wod_speeds = tuple(float(s) for s in np.atleast_1d(wod_speeds))
        self.wod_directions = tuple(float(s) for s in np.atleast_1d(wod_directions))
        self.dispersions = campaign.load_dispersions() if dispersions else None
        self.max_steps = int(math.ceil(float(max_time) / self.control_period - 1e-9))
        T = self.CHUNK + 1  # the spot motion of a row's next CHUNK control steps
        self.plane = np.zeros((n, T, GROUND.N))
        self.quat = np.zeros((n, T, 4))
        self.omega = np.zeros((n, T, 3))
        self.tilt = np.zeros((n, T))  # of the deck normal from the vertical
        self.yaw = np.zeros((n, T))  # the deck's
        self.E = np.zeros((n, ENV.N))
        self.mon = landing.TouchdownMonitor(self.vehicle, n, cfg)
        self.deck = None  # engine.FlightDeck of the ship (one design: the first episode's)
        self.k0 = np.zeros(n, dtype=np.int64)  # the control step of each row's chunk start
        self.winds = [None] * n
        self._wind_batch = None  # world.wind_batch over the rows' winds, once all have one
        self.ships = [None] * n
        self.cases = [None] * n
        self.autopilots = [None] * n  # the reference autopilot of each episode (rl/evaluate)
        self.over = np.ones(n, dtype=bool)
        self.near = np.ones(n, dtype=bool)
        self.phi = np.zeros(n)
        self._res = None

    def draw_case(self, rng):
        """A LandingCase as the campaign draws one: the conditions from the task's lists, the
        seed and (with dispersions) the start offset, gust and sensor-noise scale."""
        ss = self.sea_states[int(rng.integers(len(self.sea_states)))]
        v = self.wod_speeds[int(rng.integers(len(self.wod_speeds)))]
        d = self.wod_directions[int(rng.integers(len(self.wod_directions)))]
        seed = int(rng.integers(SEED_MAX))
        if self.dispersions is None:
            return landing.LandingCase(sea_state=ss, wod_speed=v, wod_direction=d, seed=seed)
        off, gust, gust_t, noise = campaign.draw_dispersions(
            self.dispersions, self.cfg["approach.start_offset"],
            float(self.cfg["descent.low_hover_height"]), seed, 0,
        )
        return landing.LandingCase(
            sea_state=ss, wod_speed=v, wod_direction=d, seed=seed, start_offset=off,
            gust=gust, gust_duration=gust_t, sensor_noise=noise,
        )

    def _episodes(self, rows, options):
        """The rows that reset together at once: each row's case from its own Generator, its
        own ship, wind and first chunk of spot motion (landing.environment), then one
        landing.start_batch and one spot stacking for all (row by row the same arithmetic)."""
        cases = [options.get("case") or self.draw_case(self.rngs[i]) for i in rows]
        times = self._chunk_times(0)
        evs = [landing.environment(c, self.cfg, times, grid=True) for c in cases]
        sp = landing.spots_of(evs)
        X0, E0, ap = landing.start_batch(cases, evs, sp.plane[0], self.vehicle, self.cfg)
        self.X[rows], self.E[rows] = X0, E0
        self.U[rows] = self.u_trim[rows] = ap.U
        self._keep(rows, 0, sp)
        if self.deck is None:
            self.deck = FlightDeck.of_ship(evs[0].ship, landing.SEA_HEIGHT)
        for j, i in enumerate(rows):
            case, ev = cases[j], evs[j]
            # (the autopilot of the reset, one row per row reset with this one: a one-row
            # env's is its own, rl/evaluate.ReferenceAutopilot)
            self.winds[i], self.cases[i], self.autopilots[i] = ev.wind, case, ap
            if self._wind_batch is not None:
                self._wind_batch.set_row(i, ev.wind)
            self.ships[i] = ev.ship
            self.reset_sensors(i, case.seed, noise=case.sensor_noise)
        self.mon.reset_rows(rows)
        self.near[rows] = True

    def _chunk_times(self, k0):
        return (k0 + np.arange(self.CHUNK + 1)) / self.control_rate

    def _keep(self, rows, k0, sp):
        """The spot motion of ``rows`` from control step(s) k0 on (landing.spots_of's arrays,
        (times, rows, ...), one column per row)."""
        self.k0[rows] = k0
        self.plane[rows] = sp.plane.swapaxes(0, 1)
        self.quat[rows] = sp.quat.swapaxes(0, 1)
        self.omega[rows] = sp.omega.swapaxes(0, 1)
        self.tilt[rows], self.yaw[rows] = sp.tilt.T, sp.yaw.T

    def _world(self, rows, t):
        due = rows[self.k[rows] - self.k0[rows] > self.CHUNK]  # the next chunk's motion
        if due.size:
            k0 = self.k[due]
            spots = [_Spot(self.ships[i].spot(self._chunk_times(k), grid=True))
                     for i, k in zip(due, k0)]
            self._keep(due, k0, landing.spots_of(spots))
        k = self.k[rows] - self.k0[rows]
        plane = self.plane[rows, k]
        self.spot_pos[rows], self.spot_vel[rows] = plane[:, _GPOINT], plane[:, _GVEL]
        self.spot_quat[rows] = self.quat[rows, k]
        C = quat_to_dcm_batch(self.spot_quat[rows])
        Xa, Ea = self.X[rows], self.E[rows]
        over = self.deck.over(Xa[:, _POS], self.spot_pos[rows], C)
        Ea[:, _GROUND] = self.deck.ground(over, plane)
        if self._wind_batch is None and all(w is not None for w in self.winds):
            self._wind_batch = WindBatch(self.winds)  # (each row's clock its own: t per row)
        if self._wind_batch is not None:
            self._wind_batch.sample(Ea, Xa, t, rows)
        else:
            sample_wind(Ea, Xa, t, [self.winds[i] for i in rows])
        self.E[rows], self.over[rows] = Ea, over

    def _spot(self, rows):
        k = self.k[rows] - self.k0[rows]
        C = quat_to_dcm_batch(self.spot_quat[rows])
        return self.spot_pos[rows], self.spot_vel[rows], self.omega[rows, k], C

    def _integrate(self, rows, t, u_cmd):
        Xa, Ua, Ea, Oa = self.X[rows], self.U[rows], self.E[rows], self.OUT[rows]
        phase = np.full(len(rows), int(Phase.touchdown))
        res, live = landing.fly_substeps(
            self.engine, self.mon, rows, t, self.sub, Xa, Ua, u_cmd, Ea, Oa,
            np.flatnonzero(self.near[rows]), self._spot(rows), phase, self.over[rows],
        )
        self.X[rows], self.U[rows], self.E[rows], self.OUT[rows] = Xa, Ua, Ea, Oa
        self.near[rows] = self.mon.near(Xa, *res, self.sub * self.engine.dt) | self.mon.touch[rows]
        self._res = res
        return ~live

    def _potential(self, r_d, gear_h):
        return -(np.hypot(r_d[:, 0], r_d[:, 1]) + np.maximum(gear_h, 0.0))

    def _start_judge(self, rows):
        r_d, _, _, gear_h, _ = self.mon.relative(self.X[rows], *self._spot(rows))
        self.phi[rows] = self._potential(r_d, gear_h)

    def _judge(self, rows, actions, diverged):
        r_d, _, Crel, gear_h, _ = self._res
        phi = self._potential(r_d, gear_h)
        w = self.X[rows][:, _RATES]
        reward = (
            self.W_PROGRESS * (phi - self.phi[rows])
            - self.W_TILT * tilt_from_dcm(Crel) ** 2
            - self.W_RATE * np.einsum("ni,ni->n", w, w)
            - self.W_ACTION * np.einsum("ni,ni->n", actions, actions) / 4.0
        )
        self.phi[rows] = phi
        mon = self.mon
        terminated = mon.done[rows] | diverged | np.isfinite(mon.t_inverted[rows])
        truncated = (self.k[rows] >= self.max_steps) & ~terminated
        reward = np.where(np.isfinite(reward), reward, 0.0)
        infos = [None] * len(rows)
        for j in np.flatnonzero(terminated | truncated):
            rep = self.report(int(rows[j]))
            infos[j] = {"report": rep}
            if terminated[j]:
                reward[j] += self.PASS if rep["passed"] else self.FAIL
        return reward, terminated, truncated, infos

    def report(self, i):
        """The landing report of row i so far (TouchdownMonitor.report, with its inputs)."""
        rep = self.mon.report(i)
        rep["inputs"] = self.cases[i].inputs()
        return rep
