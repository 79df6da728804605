"""The sensors an autopilot reads: IMU, downward laser range, GNSS fix and the pose relative
to the deck -- measurement models with white noise, biases, rates and latencies (pure numpy).

Every sensor is vectorised over N vehicles (arrays with a leading vehicle axis), draws its
noise from one numpy Generator per vehicle (seeded from ``seed``: one integer, or one per
vehicle, and the sensor's own stream number, so switching one sensor off does not change
the noise of another) and follows one pattern (``Sensor``):

* ``sample(t, ...)`` may be called every integration step or at any rate; the sensor takes a
  measurement whenever t has reached its next sample time (a grid k / rate from t = 0;
  between grid points nothing happens), from the state given, stamped t;
* the measurement is delivered ``latency`` seconds later: ``pop(t)`` returns, oldest first,
  the list of measurements due by t (possibly empty), each a tuple (stamp, arrays...).

``enabled=False`` gives a sensor that never measures; ``noise=False`` a perfect one (no white
noise, no bias).  Axes are the model's (body FRD, inertial NED); the ROS node converts to
REP 103.  Parameters: config/sensors.yaml ({value, unit, source} leaves, validated by
schema.validate_leaves; ``load_config(path, overrides)``).

Sensors and outputs (per vehicle row):

* ``Imu``: specific force f = (aerodynamic + rotor + contact force) / m in body axes (the
  model's OUT "total_force", which excludes gravity: at rest f = -g along body z) and body
  rates; white noise of the datasheet's noise densities (sigma = N sqrt(rate)), a turn-on
  bias and a bias random walk (K sqrt(dt) per sample).  At the c.g. (no lever arm).  No
  orientation (an attitude estimate is the autopilot's job).
  -> (stamp, specific_force (N, 3) FRD m/s^2, rates (N, 3) FRD rad/s)
* ``Range``: a laser altimeter along body +z (down) from a mount point, to the deck plane.
  A beam of full width ``field_of_view``: the nearest return inside the cone (the
  perpendicular distance if the deck normal is inside it, else along the cone's edge
  nearest the normal); no return when the incidence on the deck exceeds ``max_incidence``
  (too weak a diffuse echo) or the beam does not reach the deck.  REP 117: +inf no return or
  beyond range_max, -inf closer than range_min.  White noise, turn-on bias, resolution.
  -> (stamp, range (N,) m)
* ``Fix``: WGS-84 geodetic position (the odom origin at ``origin`` = lat, lon, h) with a
  first-order Gauss-Markov position error plus white noise, in ENU.
  -> (stamp, latitude (N,) deg, longitude (N,) deg, altitude (N,) m above the ellipsoid,
     variance (N, 3) ENU m^2)
* ``DeckRelative``: the vehicle's pose in the deck frame (origin the landing spot, axes the
  deck's, ship FRD), as a ship-relative positioning system gives it: Gauss-Markov + white
  position error, white attitude error.
  -> (stamp, position_deck (N, 3) FRD m, quat_deck (N, 4) body FRD -> deck FRD, w first)
"""

from __future__ import annotations

import functools
import math
import os
from collections import deque

import numpy as np

from ..model.schema import (
    Field,
    ParameterError,
    config_file,
    finite,
    interval,
    read_yaml,
    require_mapping,
    validate_leaves,
    with_values,
    within,
)
from ..model.slots import ENV, GROUND, OUT, STATE
from . import sensor_kernels as kern

T_EPS = 1e-9  # s: a time within this of a sample or delivery time has reached it
QUEUE_MAX = 65536  # measurements a sensor holds for pop; the oldest go beyond (nobody pops)
NOISE_BLOCK = 4096  # normal draws a vehicle's Generator gives at once (Noise.take)

_POS, _VEL, _QUAT, _RATES = (STATE.slice(g) for g in ("position", "velocity", "quat", "rates"))
_FORCE = OUT.slice("total_force")
_GS = ENV.slice("ground")
_GPOINT, _GNORMAL = GROUND.slice("point"), GROUND.slice("normal")

# WGS-84 (NIMA TR8350.2, 3rd ed., 2000, Table 3.1): semi-major axis and flattening
WGS84_A = 6378137.0
WGS84_F = 1.0 / 298.257223563
WGS84_B = WGS84_A * (1.0 - WGS84_F)
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)


RATE = interval(0.0, 10000.0, "(]")  # Hz, a sensor's sample rate
LATENCY = within(0.0, 10.0)  # s, a sensor's delivery delay
LATITUDE = within(-90.0, 90.0)  # deg, of the GNSS origin (fix.origin or Fix's origin)
LONGITUDE = within(-180.0, 180.0)  # deg, of the GNSS origin
ORIGIN_ALTITUDE = within(-1e4, 1e5)  # m above the ellipsoid, as sim_node's origin_altitude

# Physical upper bounds of the error figures: the worst datasheet class of each kind of unit
# times 100, so that any real sensor fits and the noise stays finite at every rate (a noise
# density of 1e308 overflowed sigma = N sqrt(rate) and every sample was NaN or inf).
#   gyro white noise: consumer MEMS gyros, 0.005 deg/s/sqrt(Hz) (MPU-6000 data sheet) to
#     0.01 deg/s/sqrt(Hz) = 1.7e-4 rad/s/sqrt(Hz) for the noisiest, x100 -> 0.02
#   gyro bias random walk (assumed: data sheets of consumer gyros give none): an in-run
#     drift of 20 deg/h (1e-4 rad/s) within a second, K = 1e-4 rad/s/sqrt(s), x100 -> 0.01
#   gyro turn-on bias: the MPU-6000's zero-rate offset tolerance +-20 deg/s (0.35 rad/s),
#     x100 -> 35 rad/s
#   accel white noise: consumer MEMS accelerometers 400 micro-g/sqrt(Hz) (3.9e-3
#     m/s^2/sqrt(Hz)), x100 -> 0.4
#   accel bias random walk (assumed as the gyro's): a drift of 0.1 milli-g (1e-3 m/s^2)
#     within a second, K = 1e-3, x100 -> 0.1
#   accel turn-on bias: the MPU-6000's zero-g offset tolerance +-80 milli-g on z (0.78
#     m/s^2), x100 -> 80 m/s^2
#   range noise, bias and resolution: ultrasonic altimeters +-10 cm, x100 -> 10 m
#   range_max: radar altimeters read to 2500 ft (762 m) above ground; 1e4 m covers them
#   range mount: the vehicle is 1.9 m across; a mount within 10 m of the c.g.
#   GNSS error and scatter: autonomous single-frequency GPS without augmentation, 10 m
#     (1 sigma), x100 -> 1000 m
#   correlation times: a day (86 400 s, about the repeat of the GPS ground tracks); longer
#     is a constant error
#   deck-relative position: float (unfixed) RTK or an optical tracker at range, 1 m, x100 ->
#     100 m; attitude error: a rotation of at most pi (a larger rotation vector is a smaller
#     rotation the other way)
GYRO_NOISE = within(0.0, 0.02)
GYRO_RW = within(0.0, 0.01)
GYRO_BIAS = within(0.0, 35.0)
ACCEL_NOISE = within(0.0, 0.4)
ACCEL_RW = within(0.0, 0.1)
ACCEL_BIAS = within(0.0, 80.0)
RANGE_ERROR = within(0.0, 10.0)
GNSS_ERROR = within(0.0, 1000.0)
CORRELATION = interval(0.0, 86400.0, "(]")
DECK_ERROR = within(0.0, 100.0)

SCHEMA = [
    Field("imu.rate", "Hz", (), RATE),
    Field("imu.latency", "s", (), LATENCY),
    Field("imu.gyro_noise_density", "rad/s/sqrt(Hz)", (), GYRO_NOISE),
    Field("imu.gyro_bias_random_walk", "rad/s/sqrt(s)", (), GYRO_RW),
    Field("imu.gyro_turn_on_bias", "rad/s", (), GYRO_BIAS),
    Field("imu.accel_noise_density", "m/s^2/sqrt(Hz)", (), ACCEL_NOISE),
    Field("imu.accel_bias_random_walk", "m/s^2/sqrt(s)", (), ACCEL_RW),
    Field("imu.accel_turn_on_bias", "m/s^2", (), ACCEL_BIAS),
    Field("range.rate", "Hz", (), RATE),
    Field("range.latency", "s", (), LATENCY),
    Field("range.range_min", "m", (), within(0.0, 1e4)),
    Field("range.range_max", "m", (), interval(0.0, 1e4, "(]")),
    Field("range.field_of_view", "rad", (), within(0.0, math.pi)),
    Field("range.max_incidence", "rad", (), within(0.0, 0.5 * math.pi, "in [0, pi/2]")),
    Field("range.noise", "m", (), RANGE_ERROR),
    Field("range.turn_on_bias", "m", (), RANGE_ERROR),
    Field("range.resolution", "m", (), RANGE_ERROR),
    Field("range.mount", "m", (3,), within(-10.0, 10.0)),
    Field("fix.rate", "Hz", (), RATE),
    Field("fix.latency", "s", (), LATENCY),
    Field("fix.origin", "deg, deg, m", (3,), finite),
    Field("fix.horizontal_error", "m", (), GNSS_ERROR),
    Field("fix.vertical_error", "m", (), GNSS_ERROR),
    Field("fix.correlation_time", "s", (), CORRELATION),
    Field("fix.horizontal_noise", "m", (), GNSS_ERROR),
    Field("fix.vertical_noise", "m", (), GNSS_ERROR),
    Field("deck_relative.rate", "Hz", (), RATE),
    Field("deck_relative.latency", "s", (), LATENCY),
    Field("deck_relative.position_error", "m", (), DECK_ERROR),
    Field("deck_relative.correlation_time", "s", (), CORRELATION),
    Field("deck_relative.position_noise", "m", (), DECK_ERROR),
    Field("deck_relative.attitude_noise", "rad", (), within(0.0, math.pi)),
]


def config_from_tree(tree, overrides=None) -> dict:
    """{dotted key: value} of a parsed sensors tree, with ``overrides`` ({dotted key: value in
    the file's unit}) applied first; a ParameterError names a bad or unknown key."""
    require_mapping(tree, "sensors file")
    if overrides:
        tree = with_values(tree, overrides)
    values = validate_leaves(tree, SCHEMA)
    if not values["range.range_min"] < values["range.range_max"]:
        raise ParameterError("'range.range_min': must be smaller than range.range_max")
    lat, lon, alt = (float(a) for a in values["fix.origin"])
    if not LATITUDE(lat):
        raise ParameterError("'fix.origin': latitude must be in [-90, 90] deg")
    if not LONGITUDE(lon):
        raise ParameterError("'fix.origin': longitude must be in [-180, 180] deg")
    if not ORIGIN_ALTITUDE(alt):
        raise ParameterError("'fix.origin': altitude must be in [-1e4, 1e5] m")
    return values


def load_config(path=None, overrides=None) -> dict:
    """Validated values of a sensors YAML (default: the packaged config/sensors.yaml)."""
    path = os.fspath(path) if path else config_file("sensors.yaml")
    return config_from_tree(read_yaml(path, "sensors file"), overrides)


def _values(config):
    """The validated values of ``config``: None (packaged file), a path, or a values dict."""
    if config is None or isinstance(config, (str, os.PathLike)):
        return load_config(config)
    return config


# --- WGS-84 geodetic <-> ECEF <-> local ENU -------------------------------------------------
# Compiled row by row (sensor_kernels: explicit scalar arithmetic, no matrix product), so a
# row's result is the same bits whatever the other rows of the call: a one-vehicle Fix and
# world.sensor_rows' rows measure alike.
def _rows3(a, b, c):
    """Three (broadcast) arrays as contiguous (M, 3) float rows, and their common shape."""
    a, b, c = (np.asarray(v, dtype=float) for v in (a, b, c))
    if not a.shape == b.shape == c.shape:
        a, b, c = np.broadcast_arrays(a, b, c)
    rows = np.empty(a.shape + (3,))
    rows[..., 0], rows[..., 1], rows[..., 2] = a, b, c
    return rows.reshape(-1, 3), a.shape


def _by_rows(kernel, v, *args):
    """``kernel(rows, *args, out)`` of ``v`` (..., 3) as contiguous float rows (M, 3): out."""
    rows = np.ascontiguousarray(np.asarray(v, dtype=float).reshape(-1, 3))
    out = np.empty(rows.shape)
    kernel(rows, *args, out)
    return out


def geodetic_to_ecef(lat, lon, h):
    """ECEF (..., 3) m of geodetic latitude, longitude (rad) and ellipsoidal height (m): the
    prime-vertical radius of curvature N = a / sqrt(1 - e^2 sin^2 lat), then ((N + h) cos lat
    cos lon, (N + h) cos lat sin lon, (N (1 - e^2) + h) sin lat) (compiled:
    sensor_kernels.geodetic_to_ecef)."""
    rows, shape = _rows3(lat, lon, h)
    return _by_rows(kern.geodetic_to_ecef, rows, WGS84_A, WGS84_E2).reshape(shape + (3,))


def ecef_to_geodetic(xyz):
    """(lat rad, lon rad, h m) of ECEF (..., 3) m: the exact closed form of Heikkinen (1982;
    Zhu, IEEE Trans. AES 30(3), 1994), valid everywhere outside the Earth's centre region
    (compiled: sensor_kernels.ecef_to_geodetic)."""
    shape = np.shape(xyz)[:-1]
    llh = _by_rows(kern.ecef_to_geodetic, xyz, WGS84_A, WGS84_B, WGS84_E2)
    return llh[:, 0].reshape(shape), llh[:, 1].reshape(shape), llh[:, 2].reshape(shape)


def _enu_rotation(lat, lon):
    """The 3x3 matrix of ECEF -> local ENU components at (lat, lon) rad."""
    sl, cl, so, co = math.sin(lat), math.cos(lat), math.sin(lon), math.cos(lon)
    return np.array([[-so, co, 0.0], [-sl * co, -sl * so, cl], [cl * co, cl * so, sl]])


@functools.lru_cache(maxsize=64)
def _frame_of(lat_deg, lon_deg, h):
    lat, lon = math.radians(lat_deg), math.radians(lon_deg)
    ecef0, R = geodetic_to_ecef(lat, lon, h), _enu_rotation(lat, lon)
    ecef0.flags.writeable = R.flags.writeable = False  # (shared: the cache's)
    return ecef0, R


def enu_frame(origin):
    """(ECEF (3,) of origin = (lat deg, lon deg, h m), its ECEF -> ENU matrix): what the ENU
    conversions about one origin compute first (a sensor keeps it; read-only arrays, kept
    for the last origins asked)."""
    return _frame_of(float(origin[0]), float(origin[1]), float(origin[2]))


def enu_to_ecef(enu, origin, frame=None):
    """ECEF (..., 3) of local ENU (..., 3) m about origin = (lat deg, lon deg, h m) (``frame``:
    its enu_frame, if kept): p0 + R^T enu (compiled: sensor_kernels.enu_to_ecef)."""
    ecef0, R = enu_frame(origin) if frame is None else frame
    return _by_rows(kern.enu_to_ecef, enu, ecef0, R).reshape(np.shape(enu))


def ecef_to_enu(xyz, origin):
    """Local ENU (..., 3) m about origin = (lat deg, lon deg, h m) of ECEF (..., 3): R (p -
    p0) (compiled: sensor_kernels.ecef_to_enu)."""
    return _by_rows(kern.ecef_to_enu, xyz, *enu_frame(origin)).reshape(np.shape(xyz))


def enu_rows_to_geodetic(enu, frame):
    """Geodetic rows (M, 3) (lat deg, lon deg, h m) of local ENU rows (M, 3) m about the
    origin of ``frame`` (its enu_frame): enu_to_ecef, then ecef_to_geodetic, in one
    compiled call (sensor_kernels.enu_geodetic)."""
    return _by_rows(kern.enu_geodetic, enu, *frame, WGS84_A, WGS84_B, WGS84_E2, False)


def geodetic_rows_to_enu(llh, frame):
    """Local ENU rows (M, 3) m about the origin of ``frame`` (its enu_frame) of geodetic rows
    (M, 3) (lat deg, lon deg, h m): geodetic_to_ecef, then ecef_to_enu, in one compiled call
    (sensor_kernels.enu_geodetic)."""
    return _by_rows(kern.enu_geodetic, llh, *frame, WGS84_A, WGS84_B, WGS84_E2, True)


def enu_to_geodetic(enu, origin, frame=None):
    """(lat deg, lon deg, h m) of local ENU (..., 3) m about origin (lat deg, lon deg, h m)."""
    shape = np.shape(enu)[:-1]
    llh = enu_rows_to_geodetic(enu, enu_frame(origin) if frame is None else frame)
    return tuple(np.ascontiguousarray(llh[:, k]).reshape(shape) for k in range(3))


def geodetic_to_enu(lat, lon, h, origin):
    """Local ENU (..., 3) m about origin of geodetic (lat deg, lon deg, h m)."""
    rows, shape = _rows3(lat, lon, h)
    return geodetic_rows_to_enu(rows, enu_frame(origin)).reshape(shape + (3,))


# --- noise ----------------------------------------------------------------------------------
class Noise:
    """One numpy Generator per vehicle for one sensor -- reproducible, independent between
    vehicles and between sensors: with one integer ``seed`` vehicle i draws from the entropy
    (seed, stream, i); with one seed per vehicle, vehicle i from (seed_i, stream, 0) (equal
    seeds, equal noise).  The draws come from each Generator in blocks (NOISE_BLOCK per
    vehicle; numpy's standard_normal gives a block the same numbers, in order, as the
    single draws it replaces) and are handed out in order: ``take``."""

    def __init__(self, n, seed, stream, enabled=True, scale=1.0):
        seeds = np.asarray(seed, dtype=np.int64)
        if seeds.ndim == 0:
            entropy = [(int(seeds), stream, i) for i in range(n)]
        elif seeds.shape == (n,):
            entropy = [(int(s), stream, 0) for s in seeds]
        else:
            raise ValueError(f"seed must be one integer or one per vehicle ({n}), got {seed!r}")
        if np.any(seeds < 0):
            raise ValueError("seeds must be >= 0")
        self.n = n
        self.enabled = enabled
        self.rngs = [np.random.default_rng(e) for e in entropy]
        # per-vehicle multiplier of every error (a dispersion of the sensor quality)
        self.scale = np.broadcast_to(np.asarray(scale, dtype=float), (n,)).copy()
        self._scaled = bool(np.any(self.scale != 1.0))
        self._block = max(64, min(NOISE_BLOCK, 262144 // n))
        self._buf = np.zeros((n, 0))
        self._pos = 0

    def take(self, count):
        """(N, count) the next draws of every vehicle (standard normal times the vehicle's
        scale; zeros when off): a view, to be read, not written."""
        if not self.enabled:
            return np.zeros((self.n, count))
        pos = self._pos
        if pos + count > self._buf.shape[1]:
            size = max(self._block, count)
            if self.n == 1:
                d = self.rngs[0].standard_normal((1, size))
            else:
                d = np.stack([g.standard_normal(size) for g in self.rngs])
            if self._scaled:
                d *= self.scale[:, None]
            self._buf = np.concatenate([self._buf[:, pos:], d], axis=1)
            pos = 0
        self._pos = pos + count
        return self._buf[:, pos : pos + count]

    def normal(self, *shape):
        """(N, *shape) normal draws, standard times the vehicle's scale (zeros when off)."""
        return self.take(math.prod(shape)).reshape((self.n,) + shape).copy()


class GaussMarkov:
    """First-order Gauss-Markov errors (N, k): stationary standard deviation ``sigma`` (one
    per component or one for all), correlation time ``tau``; started from the stationary
    distribution, then e <- phi e + sigma sqrt(1 - phi^2) w with phi = exp(-dt / tau) (the
    exact discretisation for any dt)."""

    def __init__(self, noise, sigma, tau, k):
        self.noise, self.tau = noise, float(tau)
        self.sigma = np.broadcast_to(np.asarray(sigma, dtype=float), (k,)).copy()
        self.e = self.sigma * noise.normal(k)
        self._dt = None  # the last step's dt, and its phi and sigma sqrt(1 - phi^2)

    def step(self, dt):
        if dt != self._dt:
            phi = math.exp(-dt / self.tau)
            self._dt, self._phi, self._drive = dt, phi, self.sigma * math.sqrt(1.0 - phi * phi)
        self.e = self._phi * self.e + self._drive * self.noise.take(self.sigma.size)
        return self.e


# --- the sampling / latency machinery ---------------------------------------------------------
class Sensor:
    """Rate, latency and delivery queue of one sensor; subclasses define ``_measure(t, dt,
    *inputs)`` returning the measurement's arrays (dt: time since the previous sample)."""

    name = ""
    stream = 0  # the noise stream of this kind of sensor

    def __init__(self, config=None, n=1, seed=0, enabled=True, noise=True):
        """config: None (the packaged file), a path or load_config values; n vehicles; seed
        one integer or one per vehicle; enabled: it measures at all; noise: errors on (True /
        False), or one scale of every error per vehicle (N,) (0: perfect, 1: as configured)."""
        values = _values(config)
        self.n = int(n)
        if self.n < 1:
            raise ValueError("n must be >= 1")
        self.enabled = bool(enabled)
        if isinstance(noise, (bool, np.bool_)):
            self.noise_scale = np.ones(self.n)
            self.noisy = bool(noise)
        else:
            self.noise_scale = np.broadcast_to(np.asarray(noise, dtype=float), (self.n,)).copy()
            if not np.all(np.isfinite(self.noise_scale)) or np.any(self.noise_scale < 0):
                raise ValueError("noise scales must be finite and >= 0")
            self.noisy = bool(np.any(self.noise_scale > 0))
        self.period = 1.0 / float(values[f"{self.name}.rate"])
        self.latency = float(values[f"{self.name}.latency"])
        self.seed = seed
        self._configure(values)
        self.reset()

    def _configure(self, v):
        """The sensor's own parameters from the validated values."""

    def reset(self):
        """Back to t = 0: empty queue, new turn-on biases (the same draws for the same seed)."""
        self.noise = Noise(self.n, self.seed, self.stream, self.noisy, self.noise_scale)
        self._queue = deque(maxlen=QUEUE_MAX)
        self._k = 0  # index of the next sample time on the grid k * period
        self._last = None  # time of the last sample
        self._init_noise()

    def _init_noise(self):
        pass

    @property
    def next_time(self):
        """The next sample time (inf when switched off)."""
        return self._k * self.period if self.enabled else math.inf

    def sample(self, t, *inputs):
        """Take a measurement from these inputs if t has reached the next sample time."""
        if not self.enabled or t < self._k * self.period - T_EPS:
            return
        dt = self._tick(t)
        self._queue.append((t + self.latency, (t,) + tuple(self._measure(t, dt, *inputs))))

    def _tick(self, t):
        """A sample at t: the time since the previous one (the first: one period), the next
        sample time moved on."""
        dt = self.period if self._last is None else t - self._last
        self._last = t
        self._k = self._k_after(t)
        return dt

    def _k_after(self, t):
        """The grid index of the next sample time once a sample is taken at t."""
        return int(math.floor((t + T_EPS) / self.period)) + 1

    def after(self, t):
        """The next sample time once a sample is taken at t (``_tick``'s, without taking it)."""
        return self._k_after(t) * self.period

    def pop(self, t):
        """The measurements delivered by t, oldest first: [(stamp, arrays...), ...]."""
        q = self._queue
        out = []
        while q and q[0][0] <= t + T_EPS:
            out.append(q.popleft()[1])
        return out

    def _measure(self, t, dt, *inputs):
        raise NotImplementedError


def pair_rows(n):
    """Two (n, 3) arrays (the specific force and the rates) in one allocation (indexed: an
    ndarray unpacked as ``f, w = a`` is iterated through __getitem__ to an IndexError)."""
    fw = np.empty((2, n, 3))
    return fw[0], fw[1]


class Imu(Sensor):
    """Specific force and body rates (FRD) of a MEMS IMU at the c.g.  ``sample(t, X, OUT,
    mass)``: X (N, 13) state, OUT (N, NOUT) output rows of the loads at that state, mass kg
    (scalar or (N,))."""

    name = "imu"
    stream = 1

    def _configure(self, v):
        rate = float(v["imu.rate"])
        # white noise of a noise density N sampled at the rate: sigma = N sqrt(rate)
        self.gyro_sigma = float(v["imu.gyro_noise_density"]) * math.sqrt(rate)
        self.accel_sigma = float(v["imu.accel_noise_density"]) * math.sqrt(rate)
        self.gyro_rw = float(v["imu.gyro_bias_random_walk"])
        self.accel_rw = float(v["imu.accel_bias_random_walk"])
        self.gyro_b0 = float(v["imu.gyro_turn_on_bias"])
        self.accel_b0 = float(v["imu.accel_turn_on_bias"])

    def _init_noise(self):
        self._mass = (math.nan, None)
        self._par = np.array([self.accel_sigma, self.gyro_sigma, float(self.noisy), 0.0, 0.0])
        self._par_dt = None  # the dt of the kernel's random-walk steps in _par
        g = self.gyro_b0 * self.noise.normal(3)
        self.bias = np.concatenate([self.accel_b0 * self.noise.normal(3), g], axis=1)

    @property
    def accel_bias(self):
        """(N, 3) the accelerometer biases now (turn-on bias plus its random walk)."""
        return self.bias[:, :3]

    @property
    def gyro_bias(self):
        """(N, 3) the gyro biases now."""
        return self.bias[:, 3:]

    def _mass_rows(self, mass):
        """(N,) masses of a scalar or per-row ``mass`` (the last scalar's kept)."""
        if isinstance(mass, float) and mass == self._mass[0]:
            return self._mass[1]
        m = np.asarray(mass, dtype=float).reshape(-1)
        m = np.full(self.n, m[0]) if m.size == 1 else m
        if isinstance(mass, float):
            self._mass = (mass, m)
        return m

    def sample_series(self, ts, X, out, mass):
        """Consecutive samples of one vehicle at the times ``ts`` (each a time ``sample``
        would take, in order) from its states X (k, 13) and loads out (k, NOUT) there: the
        measurements, draws and bias walk of ``sample`` called at each in turn, in one
        compiled call (sim.simcore takes the samples inside its integration call)."""
        k = len(ts)
        if self.n != 1 or len(X) != k or len(out) != k:
            raise ValueError("sample_series: one vehicle, a state and loads row per time")
        first = self._last is None  # (the dt of _tick: one period for the first sample)
        t_prev = 0.0 if first else self._last
        self._last = ts[-1]
        self._k = self._k_after(ts[-1])
        z = self.noise.take(12 * k).reshape(k, 12)
        f, w = pair_rows(k)
        kern.imu_series(
            X,
            out,
            self._mass_rows(mass),
            self._par,
            self.accel_rw,
            self.gyro_rw,
            np.array(ts),
            t_prev,
            first,
            self.period,
            z,
            self.bias,
            f,
            w,
        )
        lat = self.latency
        self._queue.extend([(t + lat, (t, f[j : j + 1], w[j : j + 1])) for j, t in enumerate(ts)])

    def _measure(self, t, dt, X, out, mass):
        m = self._mass_rows(mass)
        par = self._par  # (sigma_a, sigma_g, walk, K_a sqrt(dt), K_g sqrt(dt))
        if dt != self._par_dt:
            self._par_dt = dt
            par[3], par[4] = self.accel_rw * math.sqrt(dt), self.gyro_rw * math.sqrt(dt)
        z = self.noise.take(12)  # (4, 3): white accel, white gyro, the two bias increments
        f, w = pair_rows(self.n)
        # f = F / m + b_a + sigma_a z0, w = omega + b_g + sigma_g z1; when noisy the bias
        # random walk, b += K sqrt(dt) z2, z3 (compiled: sensor_kernels.imu)
        kern.imu(X, out, m, par, z, self.bias, f, w)
        return f, w


class Range(Sensor):
    """Downward laser altimeter to the deck plane.  ``sample(t, X, E)``: X (N, 13) state,
    E (N, NENV) environment rows (their GROUND slots: the deck plane)."""

    name = "range"
    stream = 2

    def _configure(self, v):
        self.range_min = float(v["range.range_min"])
        self.range_max = float(v["range.range_max"])
        self.field_of_view = float(v["range.field_of_view"])
        self.max_incidence = float(v["range.max_incidence"])
        self.sigma = float(v["range.noise"])
        self.b0 = float(v["range.turn_on_bias"])
        self.resolution = float(v["range.resolution"])
        self.mount = np.asarray(v["range.mount"], dtype=float)

    def _init_noise(self):
        self.bias = self.b0 * self.noise.normal()
        self._no_draws = np.zeros((self.n, 1))  # (the noiseless kernel call's)

    def true_range(self, X, E):
        """(N,) range the beam sees (no noise, before the beam limits): +inf without a return.
        The beam's incidence on the plane is the angle of body +z to the normal into the deck;
        the nearest return is at the perpendicular distance h from the mount point when the
        normal is inside the cone, else along the cone's edge nearest it, h / cos(edge)
        (compiled: sensor_kernels.true_range)."""
        g = E[:, _GS]
        r = np.empty(len(X))
        kern.true_range(
            X[:, _POS],
            X[:, _QUAT],
            g[:, _GPOINT],
            g[:, _GNORMAL],
            self.mount,
            0.5 * self.field_of_view,
            self.max_incidence,
            r,
        )
        return r

    def _measure(self, t, dt, X, E):
        r = self.true_range(X, E)
        z = self.noise.take(1) if self.noisy else self._no_draws
        kern.range_errors(
            r,
            self.noisy,
            self.bias,
            self.sigma,
            z,
            self.resolution,
            self.range_min,
            self.range_max,
        )
        return (r,)


class Fix(Sensor):
    """GNSS position (WGS-84).  ``sample(t, X)``: X (N, 13) state (NED position about the
    odom origin, which is the geodetic ``origin`` (lat deg, lon deg, ellipsoidal height m);
    default: the file's fix.origin)."""

    name = "fix"
    stream = 3

    def __init__(self, config=None, n=1, seed=0, enabled=True, noise=True, origin=None):
        self._origin = origin
        super().__init__(config, n, seed, enabled, noise)

    def _configure(self, v):
        origin = v["fix.origin"] if self._origin is None else self._origin
        self.origin = tuple(float(a) for a in origin)
        if len(self.origin) != 3 or not all(math.isfinite(a) for a in self.origin):
            raise ValueError("origin must be (latitude deg, longitude deg, altitude m), finite")
        if not LATITUDE(self.origin[0]):
            raise ValueError(f"origin latitude {self.origin[0]:g} deg outside [-90, 90]")
        if not LONGITUDE(self.origin[1]):
            raise ValueError(f"origin longitude {self.origin[1]:g} deg outside [-180, 180]")
        if not ORIGIN_ALTITUDE(self.origin[2]):
            raise ValueError(f"origin altitude {self.origin[2]:g} m outside [-1e4, 1e5]")
        h, vt = float(v["fix.horizontal_error"]), float(v["fix.vertical_error"])
        self.gm_sigma = np.array([h, h, vt])
        self.tau = float(v["fix.correlation_time"])
        hw, vw = float(v["fix.horizontal_noise"]), float(v["fix.vertical_noise"])
        self.white_sigma = np.array([hw, hw, vw])
        self.variance = self.gm_sigma**2 + self.white_sigma**2 if self.noisy else np.zeros(3)
        self.frame = enu_frame(self.origin)  # (ECEF of the origin, ECEF -> ENU matrix)

    def _init_noise(self):
        self.error = GaussMarkov(self.noise, self.gm_sigma, self.tau, 3)

    def _measure(self, t, dt, X):
        enu = X[:, _POS][:, [1, 0, 2]] * np.array([1.0, 1.0, -1.0])  # frames.ned_to_enu
        if self.noisy:
            enu = enu + self.error.step(dt) + self.white_sigma * self.noise.normal(3)
        lat, lon, alt = enu_to_geodetic(enu, self.origin, self.frame)
        return lat, lon, alt, np.repeat(self.variance[None], self.n, axis=0)


def _rows(a, n, k):
    """``a`` as (n, k) float rows (one row given: repeated)."""
    a = np.asarray(a, dtype=float).reshape(-1, k)
    return a if len(a) == n else np.repeat(a, n, axis=0)


class DeckRelative(Sensor):
    """The vehicle's pose in the deck frame (origin the landing spot; axes the deck's, ship
    FRD: x forward, y starboard, z down into the deck).  ``sample(t, X, deck_point_ned,
    deck_quat_ned)``: X (N, 13) state, deck_point_ned (N, 3) the spot, deck_quat_ned (N, 4)
    deck frame -> NED (w first).  Rows with a non-finite deck (none) measure NaN."""

    name = "deck_relative"
    stream = 4

    def _configure(self, v):
        self.gm_sigma = float(v["deck_relative.position_error"])
        self.tau = float(v["deck_relative.correlation_time"])
        self.position_sigma = float(v["deck_relative.position_noise"])
        self.attitude_sigma = float(v["deck_relative.attitude_noise"])

    def _init_noise(self):
        self.error = GaussMarkov(self.noise, self.gm_sigma, self.tau, 3)

    @staticmethod
    def exact(X, deck_point_ned, deck_quat_ned):
        """(position (N, 3) deck FRD, quaternion (N, 4) body -> deck) without errors:
        C_deck^T (p - spot) and conj(q_deck) q, canonical (compiled:
        sensor_kernels.deck_relative, the model.frames forms bit for bit)."""
        n = len(X)
        qd, spot = _rows(deck_quat_ned, n, 4), _rows(deck_point_ned, n, 3)
        pos, q = np.empty((n, 3)), np.empty((n, 4))
        kern.deck_relative(X[:, _POS], X[:, _QUAT], spot, qd, pos, q)
        return pos, q

    def _measure(self, t, dt, X, deck_point_ned, deck_quat_ned):
        pos, q = self.exact(X, deck_point_ned, deck_quat_ned)
        if self.noisy:  # Gauss-Markov + white position error, a white rotation of attitude
            e = self.error.step(dt)
            kern.deck_errors(
                pos, q, e, self.position_sigma, self.attitude_sigma, self.noise.take(6)
            )
        return pos, q


SENSOR_TYPES = {c.name: c for c in (Imu, Range, Fix, DeckRelative)}
SENSOR_NAMES = tuple(SENSOR_TYPES)


class SensorSuite:
    """The sensors of config/sensors.yaml (or ``config``: a path or validated values, with
    ``overrides`` {dotted key: value}), each on or off (``enabled``: a bool for all or
    {name: bool}, missing names on), built for N vehicles of mass ``mass`` (kg, scalar or
    (N,)), the GNSS about ``origin`` (None: the file's).  ``sample`` feeds every sensor the
    inputs it reads; ``pop(t)`` is {name: [measurements due by t]} of the enabled ones.
    ``step_rate``: the integration rate (Hz) sample is called at; an enabled sensor faster
    than it is refused (a ParameterError naming its rate key) instead of sampling at the
    integration rate."""

    def __init__(
        self,
        config=None,
        n=1,
        seed=0,
        enabled=True,
        noise=True,
        mass=1.0,
        origin=None,
        overrides=None,
        step_rate=None,
    ):
        if isinstance(config, dict):  # validated values (load_config) as they are
            if overrides:
                raise ValueError("overrides apply to a sensors file, not to validated values")
            v = config
        else:
            v = load_config(config, overrides)
        self.values = v
        on = enabled if isinstance(enabled, dict) else {k: bool(enabled) for k in SENSOR_NAMES}
        unknown = set(on) - set(SENSOR_NAMES)
        if unknown:
            raise ValueError(f"unknown sensors {sorted(unknown)} (known: {SENSOR_NAMES})")
        self.mass = mass
        self.sensors = {}
        for name, cls in SENSOR_TYPES.items():
            kw = {"origin": origin} if cls is Fix else {}
            self.sensors[name] = cls(v, n, seed, on.get(name, True), noise, **kw)
        self.active = [s for s in self.sensors.values() if s.enabled]
        self._order = tuple(self.sensors[k] for k in ("imu", "range", "fix", "deck_relative"))
        if step_rate is not None:
            for s in self.active:
                rate = float(v[f"{s.name}.rate"])
                if rate > float(step_rate) * (1.0 + 1e-9):
                    raise ParameterError(
                        f"'{s.name}.rate': {rate:g} Hz is above the integration rate "
                        f"{float(step_rate):g} Hz (rate_hz): a sensor samples on integration "
                        "steps only, so it would sample at the integration rate"
                    )

    def __getitem__(self, name):
        return self.sensors[name]

    @property
    def next_time(self):
        """The earliest next sample time of the enabled sensors (inf: none on)."""
        t = math.inf
        for s in self.active:
            if s._k * s.period < t:  # (Sensor.next_time of an enabled sensor)
                t = s._k * s.period
        return t

    def reset(self):
        for s in self.sensors.values():
            s.reset()

    def sample(self, t, X, out, E, deck_point_ned, deck_quat_ned):
        """Every due sensor measures: X (N, 13) state, out (N, NOUT) the loads at X, E (N,
        NENV) environment rows, the deck spot (N, 3) NED and its attitude (N, 4) deck -> NED."""
        imu, rng, fix, deck = self._order
        late = t + T_EPS  # (Sensor.sample's own test, without the call when not due)
        if imu.enabled and imu._k * imu.period <= late:
            imu.sample(t, X, out, self.mass)
        if rng.enabled and rng._k * rng.period <= late:
            rng.sample(t, X, E)
        if fix.enabled and fix._k * fix.period <= late:
            fix.sample(t, X)
        if deck.enabled and deck._k * deck.period <= late:
            deck.sample(t, X, deck_point_ned, deck_quat_ned)

    def pop(self, t):
        """{name: [measurements delivered by t]} of the enabled sensors."""
        late = t + T_EPS  # (Sensor.pop's test, without the call when nothing is due)
        return {
            s.name: s.pop(t) if s._queue and s._queue[0][0] <= late else [] for s in self.active
        }
