"""N vehicles flown in lock-step for reinforcement learning (``BatchFlight``): the rows of
sim.engine's batch step, each row a sub-environment with its own clock, its own world (ship,
wind, sensors: the task's, rl/tasks.py) drawn from its own numpy Generator, reset on its own
(autoreset) without touching its neighbours.  One control step of every live row is one
vectorised engine call per integration step; what stays per row is what the world models
are per vehicle (world.wind's ``velocity``; world.sensor_rows keeps the sensors of all rows,
each on its row's clock).

Actions: the four controls u = (delta_A, delta_B, delta_C, delta_P) normalised to [-1, 1]
about the row's trim u0 with the vehicle's limits [lo, hi] (config/vehicle.yaml
controls.limits): u = u0 + a (hi - u0) for a >= 0, u0 + a (u0 - lo) for a < 0, so a = 0 is
the trim, a = +-1 the limits (a piecewise-linear map of [-1, 1] onto [lo, hi]; actions
outside [-1, 1] are clipped).  The engine then moves the actuators at their rate limits.

Observations (float32), ``observe="sensors"`` (what a real vehicle has: world/sensors.py's
models at config/sensors.yaml's rates, noise and latencies, sampled at the control steps; a
sensor's slots hold its latest delivered measurement, zeros before the first):
SENSOR_OBS below.  ``observe="state"`` (privileged): STATE_OBS, the true state relative to
the deck (or the hover point).  Both end with the previous action.

Pure model code: no ROS here.
"""

from __future__ import annotations

import numpy as np
from gymnasium.utils import seeding

from ..model.atmosphere import G0
from ..model.frames import quat_to_dcm_batch
from ..model.slots import OUT, STATE
from ..model.vehicle import Vehicle
from ..sim.engine import Engine
from ..world import sensors as sensmod
from ..world.sensor_rows import SensorRows

# the observation vectors, (name, size, low, high) in order; each value is clipped to its
# bounds (beyond them the vehicle is lost: engine.ABSURD_SPEED_FACTOR / ABSURD_RATE_FACTOR)
SENSOR_OBS = (
    ("imu.specific_force", 3, -500.0, 500.0),  # m/s^2 body FRD (total force / m, no gravity)
    ("imu.rates", 3, -100.0, 100.0),  # rad/s body FRD
    ("range.range", 1, 0.0, 1000.0),  # m along body +z to the deck; range_max: no return, 0:
    ("range.valid", 1, 0.0, 1.0),  # too close.  1: a finite return, 0: none (REP 117 +-inf)
    ("fix.enu", 3, -1.0e5, 1.0e5),  # m ENU about the odom origin (the fix converted back)
    ("deck_relative.position", 3, -1.0e4, 1.0e4),  # m, deck FRD from the spot
    ("deck_relative.quat", 4, -1.0, 1.0),  # body FRD -> deck FRD, w first
    ("previous_action", 4, -1.0, 1.0),
)
STATE_OBS = (
    ("position_deck", 3, -1.0e4, 1.0e4),  # m, deck FRD from the spot (DeckRelative.exact)
    ("velocity_relative", 3, -500.0, 500.0),  # m/s NED, vehicle minus spot
    ("quat_deck", 4, -1.0, 1.0),  # body FRD -> deck FRD, w first
    ("rates", 3, -100.0, 100.0),  # rad/s body FRD
    ("h_over_r", 1, 0.0, 1.0e4),  # c.g. height over the ground under it / R (OUT.h_over_r)
    ("previous_action", 4, -1.0, 1.0),
)
OBSERVE = {"sensors": SENSOR_OBS, "state": STATE_OBS}
# each sensor's slots of the held measurements (SENSOR_OBS; range and fix are converted)
_HELD = (("imu", 0, 6), ("range", 6, 8), ("fix", 8, 11), ("deck_relative", 11, 18))


def obs_bounds(observe):
    """(low, high) float32 arrays of an observation vector."""
    lo = np.concatenate([np.full(k, a) for _, k, a, _ in OBSERVE[observe]])
    hi = np.concatenate([np.full(k, b) for _, k, _, b in OBSERVE[observe]])
    return lo.astype(np.float32), hi.astype(np.float32)


_POS, _VEL, _QUAT, _RATES = (STATE.slice(g) for g in ("position", "velocity", "quat", "rates"))
_NO_STEPS = 0


def obs_size(observe):
    if observe not in OBSERVE:
        raise ValueError(f"observe must be one of {sorted(OBSERVE)}, got {observe!r}")
    return sum(k for _, k, _, _ in OBSERVE[observe])


def action_to_controls(a, u_trim, lo, hi):
    """The controls (rad) of normalised actions a (N, 4) about the trims u_trim (N, 4) with
    the limits lo, hi (4,): the module's docstring."""
    a = np.clip(np.asarray(a, dtype=float), -1.0, 1.0)
    return np.where(a >= 0.0, u_trim + a * (hi - u_trim), u_trim + a * (u_trim - lo))


def controls_to_action(u, u_trim, lo, hi):
    """The inverse of action_to_controls (u clipped to the limits first)."""
    u = np.clip(np.asarray(u, dtype=float), lo, hi)
    up, down = np.maximum(hi - u_trim, 1e-12), np.maximum(u_trim - lo, 1e-12)
    return np.where(u >= u_trim, (u - u_trim) / up, (u - u_trim) / down)


class BatchFlight:
    """The rows of N sub-environments.  Subclasses (rl/tasks.py) give the world of a new
    episode (``_episodes``), the environment rows at the rows' times (``_world``), the
    integration of one control step (``_integrate``) and the reward and end (``_judge``)."""

    def __init__(
        self,
        n,
        vehicle=None,
        control_period=0.02,
        rate=400.0,
        observe="sensors",
        sensor_config=None,
        sensor_noise=1.0,
        parallel=None,
    ):
        self.n = n = int(n)
        if n < 1:
            raise ValueError(f"the number of sub-environments must be >= 1, got {n}")
        self.vehicle = vehicle if vehicle is not None else Vehicle()
        self.rate = float(rate)
        self.control_period = float(control_period)
        sub = self.control_period * self.rate
        if not (sub >= 1.0 - 1e-9 and abs(sub - round(sub)) < 1e-9):
            raise ValueError(
                f"control_period {control_period!r} s must be a whole number (>= 1) of "
                f"integration steps of 1/{self.rate:g} s"
            )
        self.sub = int(round(sub))
        # times are k / control_rate (as landing.fly_batch's control times: k / 100 Hz)
        self.control_rate = round(1.0 / self.control_period, 9)
        self.observe = observe
        self.obs_n = obs_size(observe)
        self.bounds = obs_bounds(observe)
        # rows spread over the cores from 64 sub-environments (the same results: engine)
        self.engine = Engine(self.vehicle, 1.0 / self.rate, parallel=n >= 64 if parallel is None
                             else bool(parallel))
        lim = self.vehicle.params.control_limits
        self.lo, self.hi = lim[:, 0].copy(), lim[:, 1].copy()
        self.mass = self.vehicle.params.values["mass.weight"] / G0
        self.sensor_values = sensmod.load_config(sensor_config) if observe == "sensors" else None
        self.sensor_noise = sensor_noise
        self.X = np.zeros((n, STATE.N))
        self.U = np.zeros((n, 4))
        self.E = None  # (n, ENV.N): the subclass's _episode fills its rows
        self.OUT = np.zeros((n, OUT.N))
        self.u_trim = np.zeros((n, 4))
        self.k = np.zeros(n, dtype=np.int64)  # control steps since the row's reset
        self.prev_action = np.zeros((n, 4))
        self.held = np.zeros((n, self.obs_n))  # the latest measurements (sensors)
        self.stamp = np.full((n, len(sensmod.SENSOR_NAMES)), np.nan)  # their sample times
        # every row's sensors, each on its row's clock (world.sensor_rows)
        self.sensors = (
            None if self.sensor_values is None
            else SensorRows(self.sensor_values, n, self.mass, self.control_period)
        )
        self.rngs = [None] * n
        self.seeds = [None] * n
        self.spot_pos = np.zeros((n, 3))  # the deck spot (or hover point) at the row's time
        self.spot_vel = np.zeros((n, 3))
        self.spot_quat = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))

    # ------------------------------------------------------------------------------------
    def seed_row(self, i, seed=None, rng=None):
        """Row i's Generator: ``rng`` itself, or gymnasium.utils.seeding.np_random(seed) (the
        Generator Env.reset(seed=...) makes); None and no Generator yet: a random one."""
        if rng is not None:
            self.rngs[i] = rng
        elif seed is not None or self.rngs[i] is None:
            self.rngs[i], self.seeds[i] = seeding.np_random(seed)

    def reset_rows(self, rows, options=None):
        """New episodes in ``rows`` (each from its own Generator): their observations."""
        rows = np.asarray(rows, dtype=np.int64)
        self._episodes(rows, options or {})
        self.k[rows] = 0
        self.prev_action[rows] = 0.0
        self.held[rows] = 0.0
        self.stamp[rows] = np.nan
        t0 = self.k[rows] / self.control_rate
        self._world(rows, t0)
        # the loads at the start (the IMU's first sample reads them), row by row in one call
        self.OUT[rows] = self.vehicle.evaluate_batch(self.X[rows], self.U[rows], self.E[rows])[0]
        self._sense(rows, t0, first=True)
        self._start_judge(rows)
        return self.observation(rows)

    def step_rows(self, rows, actions):
        """One control step of ``rows`` with their actions (len(rows), 4): (observations,
        rewards, terminated, truncated, [info dict or None per row])."""
        rows = np.asarray(rows, dtype=np.int64)
        a = np.clip(np.asarray(actions, dtype=float).reshape(len(rows), 4), -1.0, 1.0)
        u_cmd = action_to_controls(a, self.u_trim[rows], self.lo, self.hi)
        t = self.k[rows] / self.control_rate
        diverged = self._integrate(rows, t, u_cmd)
        self.k[rows] += 1
        t1 = self.k[rows] / self.control_rate
        self._world(rows, t1)
        self._sense(rows, t1)
        self.prev_action[rows] = a
        reward, terminated, truncated, infos = self._judge(rows, a, diverged)
        return self.observation(rows), reward, terminated, truncated, infos

    # ------------------------------------------------------------------------------------
    def reset_sensors(self, i, seed, noise=None):
        """Row i's sensors from t = 0 with their own seed (each as a one-vehicle
        world.sensors.SensorSuite of that seed and noise scale); nothing when the
        observation is the true state."""
        if self.sensors is not None:
            self.sensors.reset_row(i, int(seed), self.sensor_noise if noise is None else noise)

    def _sense(self, rows, t, first=False):
        """Every row's sensors sampled at its time t (their latest deliveries held); at the
        start (``first``) their first samples, of the start state (a steady trim), are
        delivered at once: the observation of a reset is not empty."""
        if self.sensors is None:
            return
        late = max(float(self.sensor_values[f"{k}.latency"]) for k in sensmod.SENSOR_NAMES)
        s = self.sensors
        s.sample(rows, t, self.X[rows], self.OUT[rows], self.E[rows], self.spot_pos[rows],
                 self.spot_quat[rows])
        got = s.deliver(rows, t + late if first else t)
        H, stamp = self.held, self.stamp
        for c, (name, lo, hi) in enumerate(_HELD):
            pos, stamps, values = got.get(name, (None, None, None))
            if pos is None or not len(pos):
                continue
            r = rows[pos]
            stamp[r, c] = stamps
            if name == "range":
                v = values[:, 0]
                ok = np.isfinite(v)
                H[r, 6] = np.where(ok, v, np.where(v > 0, s["range"].range_max, 0.0))
                H[r, 7] = ok
            elif name == "fix":  # (back to ENU about the origin: each row a suite's bits)
                H[r, 8:11] = s.fix_to_enu(values)
            else:
                H[r, lo:hi] = values

    def observation(self, rows):
        """The observations of ``rows`` (len(rows), obs_n) float32."""
        if self.observe == "sensors":
            obs = self.held[rows].copy()
            obs[:, -4:] = self.prev_action[rows]  # the last action, as the obs' last four
            return np.clip(obs.astype(np.float32), *self.bounds)
        X = self.X[rows]
        pos, q = sensmod.DeckRelative.exact(X, self.spot_pos[rows], self.spot_quat[rows])
        v = np.einsum("nij,nj->ni", quat_to_dcm_batch(X[:, _QUAT]), X[:, _VEL])
        o = np.concatenate(
            [pos, v - self.spot_vel[rows], q, X[:, _RATES], self.OUT[rows, OUT.I.h_over_r, None],
             self.prev_action[rows]],
            axis=1,
        )
        return np.clip(np.nan_to_num(o).astype(np.float32), *self.bounds)

    # the task's parts (rl/tasks.py)
    def _episodes(self, rows, options):
        """The worlds of new episodes in ``rows``: ``_episode`` row by row (a task may build
        the rows that reset together at once, each from its own Generator)."""
        for i in rows:
            self._episode(int(i), self.rngs[i], options)

    def _episode(self, i, rng, options):
        raise NotImplementedError

    def _world(self, rows, t):
        raise NotImplementedError

    def _integrate(self, rows, t, u_cmd):
        raise NotImplementedError

    def _start_judge(self, rows):
        pass

    def _judge(self, rows, actions, diverged):
        raise NotImplementedError
