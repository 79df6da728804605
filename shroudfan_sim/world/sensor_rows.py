"""The sensors of N vehicles each on its own clock (``SensorRows``): rl/'s sub-environments,
which reset at their own times, in one object instead of a SensorSuite each.  Every row's
measurements are bit for bit those of its own one-vehicle world.sensors.SensorSuite with the
same seed and noise scale, sampled at the same times (test_sensor_rows): the same models
(world.sensors' configuration, world.sensor_kernels' arithmetic, row by row), each row's own
random streams drawn in the same order (``RowNoise``), the same sample grid and delivery
latencies.  The measurements of a call are kept until delivered; ``deliver`` gives, per
sensor, the latest delivered by each row's time (what an observation holds).

Pure model code: no ROS here.
"""

from __future__ import annotations

import math

import numpy as np

from ..model.slots import ENV, GROUND, STATE
from . import sensor_kernels as kern
from . import sensors as sen

_POS, _QUAT = STATE.slice("position"), STATE.slice("quat")
_GS = ENV.slice("ground")
_GPOINT, _GNORMAL = GROUND.slice("point"), GROUND.slice("normal")

ROW_BLOCK = 512  # normal draws a row's Generator gives at once (the same numbers in any blocks)
ROW_BUFFER = 2**21  # at most this many draws buffered a sensor (fewer a row for many rows)
# the values a measurement keeps, per sensor (a row of floats each)
WIDTH = {"imu": 6, "range": 1, "fix": 3, "deck_relative": 7}


class RowNoise:
    """Each row's own normal stream (world.sensors.Noise of one vehicle with the row's seed:
    the same numbers in the same order), drawn by the rows that sample, each from where it
    is.  A row with noise scale 0 draws nothing (zeros), as a Noise switched off."""

    def __init__(self, n, stream, block=None):
        self.stream = stream
        self.block = int(block or max(64, min(ROW_BLOCK, ROW_BUFFER // max(int(n), 1))))
        self.rngs = [None] * n
        self.buf = np.zeros((n, self.block))
        self.pos = np.full(n, self.block, dtype=np.int64)  # (empty: the first take refills)
        self.scale = np.ones(n)
        self.on = np.zeros(n, dtype=bool)

    def reset(self, i, seed, scale):
        """Row i from the start of its stream (seed, this stream): Noise(1, seed, stream)."""
        self.rngs[i] = np.random.default_rng((int(seed), self.stream, 0))
        self.scale[i] = scale
        self.on[i] = scale > 0.0
        self.pos[i] = self.block if self.on[i] else 0  # (an off row reads zeros from 0 on)

    def take(self, rows, count):
        """(len(rows), count) the next draws of each row (zeros where its noise is off)."""
        n = len(rows)
        need, keep = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
        m = kern.draws_short(self.buf, self.pos, self.on, rows, count, need, keep)
        if m:  # (those rows' rests moved to the front; the new draws after them, scaled)
            need, keep = need[:m], keep[:m]
            buf, rngs = self.buf, self.rngs
            for i, k in zip(need.tolist(), keep.tolist()):
                rngs[i].standard_normal(out=buf[i, k:])
            kern.scale_draws(buf, need, keep, self.scale)
        z = np.empty((n, count))
        kern.take_draws(self.buf, self.pos, self.on, rows, count, z)
        return z


class _Rows:
    """One sensor over the rows: its configuration (a world.sensors sensor of one vehicle),
    each row's sample grid, last sample time, random stream and pending measurements."""

    def __init__(self, sensor, n, capacity):
        self.s = sensor
        self.name = sensor.name
        self.enabled = sensor.enabled
        self.period, self.latency = sensor.period, sensor.latency
        self.noise = RowNoise(n, sensor.stream)
        self.k = np.zeros(n, dtype=np.int64)  # the next sample's grid index
        self.last = np.full(n, np.nan)  # the last sample time (nan: none yet)
        self.cap = capacity
        self.due_t = np.full((n, capacity), np.inf)  # delivery times of the pending (inf: free)
        self.stamp = np.zeros((n, capacity))
        self.value = np.zeros((n, capacity, WIDTH[sensor.name]))
        self.head = np.zeros(n, dtype=np.int64)

    def reset(self, i):
        self.k[i] = 0
        self.last[i] = np.nan
        self.due_t[i] = np.inf
        self.head[i] = 0

    def tick(self, rows, t):
        """The rows among ``rows`` due at their times t: (their positions in rows, their dt
        since the last sample: one period for the first), their grids moved on (Sensor._tick)."""
        n = len(rows)
        due, dt = np.empty(n, dtype=np.int64), np.empty(n)
        m = kern.tick_rows(self.k, self.last, rows, t, self.period, sen.T_EPS, due, dt)
        return due[:m], dt[:m]

    def keep(self, r, t, values):
        """Hold the measurements ``values`` (len(r), WIDTH) of rows r sampled at t until their
        delivery at t + latency."""
        if not kern.keep_rows(
            self.due_t, self.stamp, self.value, self.head, r, t, self.latency, values
        ):
            raise RuntimeError(f"{self.name}: more measurements pending than kept ({self.cap})")

    def deliver(self, rows, t):
        """(positions in rows, sample stamps, values) of the latest measurement delivered by
        each row's time t, for the rows that have one; the delivered are let go."""
        n = len(rows)
        has, stamps = np.empty(n, dtype=np.int64), np.empty(n)
        values = np.empty((n, self.value.shape[2]))
        k = kern.deliver_rows(
            self.due_t, self.stamp, self.value, rows, t, sen.T_EPS, has, stamps, values
        )
        if not k:
            return has[:0], None, None
        return has[:k], stamps[:k], values[:k]


class SensorRows:
    """The sensors of world/sensors.py's configuration (validated ``values``) for N rows, each
    on its own clock.  ``reset_row(i, seed, noise)`` starts row i as SensorSuite(values, n=1,
    seed=seed, noise=[noise]) starts; ``sample(rows, t, X, OUT, E, spot, spot_quat)`` makes
    every sensor due at a row's time measure it (X (len(rows), 13) and the others likewise,
    the rows' own); ``deliver(rows, t)`` is {name: (positions in rows, stamps, values)} of
    the latest measurements delivered by each row's time.  ``min_interval``: the shortest
    time between two calls of a row (measurements kept pending: latency / min_interval + 2
    a sensor)."""

    def __init__(self, values, n, mass, min_interval):
        self.n = int(n)
        self.mass = float(mass)
        suite = sen.SensorSuite(values, n=1)  # (each sensor's configuration)
        self.sensors = {}
        for name in sen.SENSOR_NAMES:
            s = suite[name]
            cap = int(math.floor(s.latency / float(min_interval) + 1e-9)) + 2
            self.sensors[name] = _Rows(s, self.n, cap)
        self.active = [r for r in self.sensors.values() if r.enabled]
        models = {
            "imu": self._imu,
            "range": self._range,
            "fix": self._fix,
            "deck_relative": self._deck,
        }
        self._models = [(r, models[r.name]) for r in self.active]
        self.bias_imu = np.zeros((self.n, 6))
        self.bias_range = np.zeros(self.n)
        self.e_fix = np.zeros((self.n, 3))
        self.e_deck = np.zeros((self.n, 3))
        self.noisy = np.zeros(self.n, dtype=bool)
        self._masses = np.full(self.n, self.mass)

    def __getitem__(self, name):
        return self.sensors[name].s

    def reset_row(self, i, seed, noise=1.0):
        """Row i back to t = 0 with its seed and noise scale (the turn-on biases and the
        Gauss-Markov starts drawn as each sensor's _init_noise draws them)."""
        scale = float(noise)
        if not (math.isfinite(scale) and scale >= 0.0):
            raise ValueError("noise scales must be finite and >= 0")
        self.noisy[i] = scale > 0.0
        one = np.array([i])
        for r in self.sensors.values():
            r.reset(i)
            r.noise.reset(i, seed, scale)
        s = self.sensors
        imu = s["imu"].s
        g = imu.gyro_b0 * s["imu"].noise.take(one, 3)
        self.bias_imu[i] = np.concatenate([imu.accel_b0 * s["imu"].noise.take(one, 3), g], axis=1)[
            0
        ]
        self.bias_range[i] = s["range"].s.b0 * s["range"].noise.take(one, 1)[0, 0]
        for e, sr in ((self.e_fix, s["fix"]), (self.e_deck, s["deck_relative"])):
            e[i] = sr.s.error.sigma * sr.noise.take(one, 3)[0]  # (GaussMarkov's start)

    def sample(self, rows, t, X, OUT, E, spot, spot_quat):
        rows = np.asarray(rows, dtype=np.int64)
        t = np.asarray(t, dtype=float)
        for sr, model in self._models:
            due, dt = sr.tick(rows, t)
            if len(due):
                r = rows[due]
                sr.keep(r, t[due], model(sr, r, due, dt, X, OUT, E, spot, spot_quat))

    def deliver(self, rows, t):
        rows = np.asarray(rows, dtype=np.int64)
        t = np.asarray(t, dtype=float)
        return {r.name: r.deliver(rows, t) for r in self.active}

    def fix_to_enu(self, values):
        """Local ENU rows (K, 3) m about the fix's origin of fix values (K, 3) (lat deg, lon
        deg, h m: what ``deliver`` gives): each row the bits of world.sensors.geodetic_to_enu
        of that row alone, whatever K."""
        return sen.geodetic_rows_to_enu(values, self.sensors["fix"].s.frame)

    # -- the models, row by row as world.sensors' ------------------------------------------
    # each: the values (len(r), WIDTH) of rows r (their positions ``due`` in the inputs)
    def _imu(self, sr, r, due, dt, X, OUT, E, spot, spot_quat):
        imu = sr.s
        z = sr.noise.take(r, 12)
        par = np.array([imu.accel_sigma, imu.gyro_sigma, 0.0, 0.0, 0.0])
        f, w = sen.pair_rows(len(r))  # (contiguous: one compiled signature for any K)
        # (Imu._par[2], the walk, per row: when the row is noisy)
        kern.imu_rows(
            X,
            OUT,
            due,
            r,
            self._masses,
            par,
            self.noisy,
            imu.accel_rw,
            imu.gyro_rw,
            dt,
            z,
            self.bias_imu,
            f,
            w,
        )
        return np.concatenate([f, w], axis=1)

    def _range(self, sr, r, due, dt, X, OUT, E, spot, spot_quat):
        rng = sr.s
        x, g = X[due], E[due, _GS]
        d = np.empty(len(r))
        kern.true_range(
            x[:, _POS],
            x[:, _QUAT],
            g[:, _GPOINT],
            g[:, _GNORMAL],
            rng.mount,
            0.5 * rng.field_of_view,
            rng.max_incidence,
            d,
        )
        z = sr.noise.take(r, 1)  # (zeros where a row's noise is off: it draws none)
        kern.range_errors_rows(
            d,
            r,
            self.noisy,
            self.bias_range,
            rng.sigma,
            z,
            rng.resolution,
            rng.range_min,
            rng.range_max,
        )
        return d[:, None]

    def _fix(self, sr, r, due, dt, X, OUT, E, spot, spot_quat):
        fix = sr.s
        enu = X[due][:, _POS][:, [1, 0, 2]] * np.array([1.0, 1.0, -1.0])  # frames.ned_to_enu
        noisy = np.flatnonzero(self.noisy[r])
        if len(noisy) == len(r):  # (Fix._measure: the Gauss-Markov step's draws, then white)
            e = self._gauss_markov(self.e_fix, r, fix.error, dt, sr.noise.take(r, 3))
            enu = enu + e + fix.white_sigma * sr.noise.take(r, 3)
        elif len(noisy):  # (the noisy rows only: the others draw nothing)
            rn = r[noisy]
            e = self._gauss_markov(self.e_fix, rn, fix.error, dt[noisy], sr.noise.take(rn, 3))
            enu[noisy] = enu[noisy] + e + fix.white_sigma * sr.noise.take(rn, 3)
        # (WGS-84 about the origin, compiled row by row: each row's bits as its own Fix's)
        return sen.enu_rows_to_geodetic(enu, fix.frame)

    def _deck(self, sr, r, due, dt, X, OUT, E, spot, spot_quat):
        deck = sr.s
        pos, q = sen.DeckRelative.exact(X[due], spot[due], spot_quat[due])
        noisy = np.flatnonzero(self.noisy[r])
        if len(noisy) == len(r):  # (DeckRelative._measure: the Gauss-Markov draws, then six)
            e = self._gauss_markov(self.e_deck, r, deck.error, dt, sr.noise.take(r, 3))
            kern.deck_errors(
                pos, q, e, deck.position_sigma, deck.attitude_sigma, sr.noise.take(r, 6)
            )
        elif len(noisy):  # (the noisy rows only: the others draw nothing)
            rn = r[noisy]
            e = self._gauss_markov(self.e_deck, rn, deck.error, dt[noisy], sr.noise.take(rn, 3))
            p, qq = pos[noisy], q[noisy]
            kern.deck_errors(
                p, qq, e, deck.position_sigma, deck.attitude_sigma, sr.noise.take(rn, 6)
            )
            pos[noisy], q[noisy] = p, qq
        return np.concatenate([pos, q], axis=1)

    @staticmethod
    def _gauss_markov(e, r, gm, dt, z):
        """Rows r of the Gauss-Markov errors ``e`` one step of their dt on (``gm``: the one
        vehicle's world.sensors.GaussMarkov, its sigma and tau; the same operations as its
        step on each row): their new errors (len(r), 3)."""
        u, back = np.unique(dt, return_inverse=True)  # (the rows' few distinct dt)
        phi = np.array([math.exp(-d / gm.tau) for d in u])[back]  # (math.exp, as each row's)
        drive = gm.sigma * np.sqrt(1.0 - phi * phi)[:, None]
        new = phi[:, None] * e[r] + drive * z
        e[r] = new
        return new
