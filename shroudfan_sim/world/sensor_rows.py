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

ROW_BLOCK = 256  # normal draws a row's Generator gives at once (the same numbers in any blocks)
# the values a measurement keeps, per sensor (a row of floats each)
WIDTH = {"imu": 6, "range": 1, "fix": 3, "deck_relative": 7}


class RowNoise:
    """Each row's own normal stream (world.sensors.Noise of one vehicle with the row's seed:
    the same numbers in the same order), drawn by the rows that sample, each from where it
    is.  A row with noise scale 0 draws nothing (zeros), as a Noise switched off."""

    def __init__(self, n, stream, block=ROW_BLOCK):
        self.stream, self.block = stream, int(block)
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
        p = self.pos[rows]
        for j in np.flatnonzero((p + count > self.block) & self.on[rows]):
            i = rows[j]
            rest = self.buf[i, p[j]:].copy()
            d = self.rngs[i].standard_normal(self.block - len(rest)) * self.scale[i]
            self.buf[i, : len(rest)] = rest
            self.buf[i, len(rest):] = d
            self.pos[i] = p[j] = 0
        on = self.on[rows]
        z = self.buf[rows[:, None], np.where(on, p, 0)[:, None] + np.arange(count)]
        z[~on] = 0.0
        self.pos[rows] = np.where(on, p + count, 0)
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
        due = np.flatnonzero(t >= self.k[rows] * self.period - sen.T_EPS)
        r, td = rows[due], t[due]
        last = self.last[r]
        dt = np.where(np.isnan(last), self.period, td - last)
        self.last[r] = td
        self.k[r] = np.floor((td + sen.T_EPS) / self.period).astype(np.int64) + 1
        return due, dt

    def keep(self, r, t, values):
        """Hold the measurements ``values`` (len(r), WIDTH) of rows r sampled at t until their
        delivery at t + latency."""
        slot = self.head[r] % self.cap
        if np.isfinite(self.due_t[r, slot]).any():
            raise RuntimeError(f"{self.name}: more measurements pending than kept ({self.cap})")
        self.due_t[r, slot] = t + self.latency
        self.stamp[r, slot] = t
        self.value[r, slot] = values
        self.head[r] += 1

    def deliver(self, rows, t):
        """(positions in rows, sample stamps, values) of the latest measurement delivered by
        each row's time t, for the rows that have one; the delivered are let go."""
        due = self.due_t[rows]
        got = due <= (t + sen.T_EPS)[:, None]
        has = np.flatnonzero(got.any(axis=1))
        if not len(has):
            return has, None, None
        stamps = np.where(got, self.stamp[rows], -np.inf)
        j = stamps[has].argmax(axis=1)
        r = rows[has]
        out = has, self.stamp[r, j], self.value[r, j]
        self.due_t[rows] = np.where(got, np.inf, due)
        return out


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
        models = {"imu": self._imu, "range": self._range, "fix": self._fix,
                  "deck_relative": self._deck}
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
        self.bias_imu[i] = np.concatenate([imu.accel_b0 * s["imu"].noise.take(one, 3), g],
                                          axis=1)[0]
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

    # -- the models, row by row as world.sensors' ------------------------------------------
    # each: the values (len(r), WIDTH) of rows r (their positions ``due`` in the inputs)
    def _imu(self, sr, r, due, dt, X, OUT, E, spot, spot_quat):
        imu = sr.s
        z = sr.noise.take(r, 12)
        par = np.array([imu.accel_sigma, imu.gyro_sigma, 1.0, 0.0, 0.0])
        f, w = sen.pair_rows(len(r))
        bias = self.bias_imu[r]
        for walk in (True, False):  # (Imu._par[2]: the walk when the row is noisy)
            m = self.noisy[r] == walk
            if m.any():
                par[2] = float(walk)
                b, fm, wm = bias[m], np.empty((m.sum(), 3)), np.empty((m.sum(), 3))
                kern.imu_rows(X[due][m], OUT[due][m], self._masses[r][m], par, imu.accel_rw,
                              imu.gyro_rw, dt[m], z[m], b, fm, wm)
                bias[m], f[m], w[m] = b, fm, wm
        self.bias_imu[r] = bias
        return np.concatenate([f, w], axis=1)

    def _range(self, sr, r, due, dt, X, OUT, E, spot, spot_quat):
        rng = sr.s
        x, g = X[due], E[due][:, _GS]
        d = np.empty(len(r))
        kern.true_range(x[:, _POS], x[:, _QUAT], g[:, _GPOINT], g[:, _GNORMAL], rng.mount,
                        0.5 * rng.field_of_view, rng.max_incidence, d)
        noisy = self.noisy[r]
        z = np.zeros((len(r), 1))
        if noisy.any():
            z[noisy] = sr.noise.take(r[noisy], 1)
        for flag in (True, False):
            m = noisy == flag
            if m.any():
                v = d[m]
                kern.range_errors(v, flag, self.bias_range[r][m], rng.sigma, z[m],
                                  rng.resolution, rng.range_min, rng.range_max)
                d[m] = v
        return d[:, None]

    def _fix(self, sr, r, due, dt, X, OUT, E, spot, spot_quat):
        fix = sr.s
        enu = X[due][:, _POS][:, [1, 0, 2]] * np.array([1.0, 1.0, -1.0])  # frames.ned_to_enu
        noisy = np.flatnonzero(self.noisy[r])
        if len(noisy):  # (Fix._measure: the Gauss-Markov step's draws, then the white ones)
            rn = r[noisy]
            e = self._gauss_markov(self.e_fix, rn, fix.error, dt[noisy], sr.noise.take(rn, 3))
            enu[noisy] = enu[noisy] + e + fix.white_sigma * sr.noise.take(rn, 3)
        out = np.empty((len(r), 3))
        for j in range(len(r)):  # (row by row: the conversion's matrix product of one row)
            lat, lon, alt = sen.enu_to_geodetic(enu[j : j + 1], fix.origin, fix._frame)
            out[j] = lat[0], lon[0], alt[0]
        return out

    def _deck(self, sr, r, due, dt, X, OUT, E, spot, spot_quat):
        deck = sr.s
        pos, q = sen.DeckRelative.exact(X[due], spot[due], spot_quat[due])
        noisy = np.flatnonzero(self.noisy[r])
        if len(noisy):  # (DeckRelative._measure: the Gauss-Markov step's draws, then six)
            rn = r[noisy]
            e = self._gauss_markov(self.e_deck, rn, deck.error, dt[noisy], sr.noise.take(rn, 3))
            p, qq = pos[noisy], q[noisy]
            kern.deck_errors(p, qq, e, deck.position_sigma, deck.attitude_sigma,
                             sr.noise.take(rn, 6))
            pos[noisy], q[noisy] = p, qq
        return np.concatenate([pos, q], axis=1)

    @staticmethod
    def _gauss_markov(e, r, gm, dt, z):
        """Rows r of the Gauss-Markov errors ``e`` one step of their dt on (``gm``: the one
        vehicle's world.sensors.GaussMarkov, its sigma and tau; the same operations as its
        step on each row): their new errors (len(r), 3)."""
        phi = np.array([math.exp(-d / gm.tau) for d in dt])  # (math.exp, as each row's own)
        drive = gm.sigma * np.sqrt(1.0 - phi * phi)[:, None]
        new = phi[:, None] * e[r] + drive * z
        e[r] = new
        return new
