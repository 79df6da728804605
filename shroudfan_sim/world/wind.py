"""Wind at the vehicle: mean wind with a marine profile, MIL-F-8785C turbulence (Dryden, or
von Karman), discrete 1-cosine gusts and a ship air-wake (pure numpy, no ROS).

``Wind.velocity(t, position_ned, velocity_ned)`` is the one call the simulator makes each
step: it advances the turbulence from the previous call's time by the distance the vehicle
has flown through the air and returns the wind vector (NED, m/s, the velocity of the air) at
the vehicle — what ``E[ENV.slice("wind")]`` takes.

Mean wind: speed U_ref at the reference height (10 m, WMO) and the direction it blows FROM
(NED azimuth); profile with height above the sea:
  * 'log' (default): U(z) = u*/kappa ln(z / z0) with the Charnock roughness z0 = alpha u*^2/g
    (Charnock 1955; alpha = 0.0144, kappa = 0.41, Garratt 1977), u* solved from U_ref;
  * 'power': U(z) = U_ref (z / z_ref)^0.12 (DNV-RP-C205 sec. 2.3, open sea with waves);
  * 'uniform'.

Turbulence: MIL-F-8785C sec. 3.7.2 low-altitude model (h < 1000 ft), intensities and scale
lengths from the height and the wind at 20 ft, W20:
  sigma_w = 0.1 W20, sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4,
  L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2   (h in ft),
with the components in turbulence axes aligned with the mean wind (u along the wind, v to
its right, w down; MIL-HDBK-1797 for low altitude).  The spectra (one-sided, spatial
frequency Omega [rad/m], MIL-F-8785C):
  Dryden:     Phi_u = sigma_u^2 2 L_u/pi / (1 + (L_u Omega)^2),
              Phi_v = sigma_v^2 L_v/pi (1 + 3 (L_v Omega)^2) / (1 + (L_v Omega)^2)^2, w alike;
  von Karman: Phi_u = sigma_u^2 2 L_u/pi / (1 + (1.339 L_u Omega)^2)^(5/6),
              Phi_v = sigma_v^2 L_v/pi (1 + 8/3 (1.339 L_v Omega)^2)
                      / (1 + (1.339 L_v Omega)^2)^(11/6).
A vehicle flying at airspeed V through frozen turbulence sees omega = V Omega.  The Dryden
spectra are rational: their shaping filters are advanced EXACTLY (the Gauss-Markov
transition over the normalised distance ds / L and its exact process-noise covariance), so
any step size gives the right statistics.  The von Karman spectra are not rational: they are
synthesised as a sum of cosines in the normalised distance (log-spaced, jittered
frequencies), which has the exact spectrum instead of a rational approximation.

Gusts: MIL-F-8785C sec. 3.7.4 1-cosine: 'rise' v = v_m/2 (1 - cos(pi tau/d)) then held at
v_m; 'full' v = v_m/2 (1 - cos(2 pi tau/T)) back to zero (the CS-25.341 shape).

Air-wake (airwake.py): ``HangarWake``, the built-in engineering model of the flow behind a
frigate's hangar, or ``GriddedAirWake``, a CFD/wind-tunnel data set on a ship-fixed grid.
Both move with the ship's mean track and heading and scale with the wind over deck.

Limits (stated, not hidden): the turbulence is a point model (no spatial gradients over the
vehicle, no turbulence angular rates); the low-altitude model is clamped to 10 ft <= h <=
1000 ft; the built-in wake is a steady mean field plus Gaussian turbulence (no periodic vortex
shedding, no ship-motion-induced wake), valid for winds over deck within about 60 deg of the
bow and faded to zero at 90 deg; the wake ignores the ship's wave-induced motion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import ship as shipmod
from .airwake import GriddedAirWake, HangarWake

FT = 0.3048
G = shipmod.G


# ----------------------------------------------------------------------------------------
# mean wind


class MeanWind:
    """Mean wind: ``speed`` (m/s) at ``reference_height`` (m), blowing FROM ``direction_from``
    (rad, NED azimuth; 0 = a north wind, blowing toward the south), with a profile."""

    def __init__(
        self, speed=0.0, direction_from=0.0, profile="log", reference_height=None, config=None
    ):
        cfg = shipmod.config_of(config)
        if not (math.isfinite(speed) and speed >= 0.0):
            raise ValueError(f"mean wind speed must be finite and >= 0, got {speed!r}")
        if profile not in ("log", "power", "uniform"):
            raise ValueError(f"profile must be 'log', 'power' or 'uniform', got {profile!r}")
        self.speed_ref = float(speed)
        self.direction_from = float(direction_from)
        self.profile = profile
        self.z_ref = float(reference_height or cfg["wind.reference_height"])
        self.kappa = cfg["wind.von_karman_constant"]
        self.alpha = cfg["wind.charnock"]
        self.exponent = cfg["wind.power_law_exponent"]
        self.u_star, self.z0 = self._charnock(self.speed_ref)
        # unit vector of the direction the wind blows TOWARD (NED)
        self.unit = np.array([-math.cos(self.direction_from), -math.sin(self.direction_from), 0.0])

    def _charnock(self, U):
        """u*, z0 of the log law through (z_ref, U) with z0 = alpha u*^2 / g (Charnock 1955),
        by fixed-point iteration (converges in a few steps: z0 enters only logarithmically)."""
        if U <= 0.0:
            return 0.0, 1e-5
        u = 0.035 * U
        for _ in range(60):
            z0 = max(self.alpha * u * u / G, 1e-6)
            u_new = self.kappa * U / math.log(self.z_ref / z0)
            if abs(u_new - u) < 1e-12:
                break
            u = u_new
        return u, max(self.alpha * u * u / G, 1e-6)

    def speed(self, height):
        """Mean wind speed (m/s) at height(s) above the sea (m)."""
        h = np.asarray(height, dtype=float)
        if self.profile == "uniform" or self.speed_ref == 0.0:
            return np.full(h.shape, self.speed_ref) if h.ndim else float(self.speed_ref)
        if self.profile == "power":
            v = self.speed_ref * np.power(
                np.maximum(h, 0.0) / self.z_ref, self.exponent
            )  # DNV-RP-C205
        else:
            with np.errstate(divide="ignore"):
                v = self.u_star / self.kappa * np.log(np.maximum(h, self.z0) / self.z0)  # log law
        return v if h.ndim else float(v)

    def speed_at(self, h):
        """speed() for one height (plain float arithmetic, the per-step path)."""
        if self.profile == "uniform" or self.speed_ref == 0.0:
            return self.speed_ref
        if self.profile == "power":
            return self.speed_ref * (max(h, 0.0) / self.z_ref) ** self.exponent
        return self.u_star / self.kappa * math.log(max(h, self.z0) / self.z0)

    def velocity(self, height):
        """Mean wind velocity (NED, m/s) at height(s) above the sea."""
        if np.ndim(height) == 0:
            return self.speed_at(float(height)) * self.unit
        return np.multiply.outer(self.speed(height), self.unit)

    def w20(self):
        """MIL-F-8785C's W20: the mean wind speed at 20 ft."""
        return float(self.speed(20.0 * FT))


# ----------------------------------------------------------------------------------------
# turbulence


def low_altitude(height, w20, intensity_factor=1.0, min_height=10.0 * FT):
    """MIL-F-8785C sec. 3.7.2.3 low-altitude intensities and scale lengths (SI):
    returns (sigma (3,) m/s, L (3,) m) for (u, v, w); h clamped to [10 ft, 1000 ft]."""
    h_ft = min(max(float(height), min_height) / FT, 1000.0)
    d = 0.177 + 0.000823 * h_ft
    sw = 0.1 * w20 * intensity_factor  # sigma_w = 0.1 W20
    su = sw / d**0.4  # sigma_u/sigma_w = 1/(0.177+0.000823h)^0.4
    Lu = h_ft / d**1.2 * FT  # L_u = L_v = h/(0.177+0.000823h)^1.2
    Lw = h_ft * FT  # L_w = h
    return np.array([su, su, sw]), np.array([Lu, Lu, Lw])


def dryden_psd(omega, sigma, L, V, component):
    """One-sided temporal Dryden PSD (m^2/s^2 per rad/s) seen at airspeed V
    (MIL-F-8785C: Phi(omega) = Phi(Omega) / V, Omega = omega / V)."""
    W = np.asarray(omega, dtype=float) / V
    x = (L * W) ** 2
    if component == "u":
        phi = sigma**2 * 2.0 * L / math.pi / (1.0 + x)
    else:
        phi = sigma**2 * L / math.pi * (1.0 + 3.0 * x) / (1.0 + x) ** 2
    return phi / V


def von_karman_psd(omega, sigma, L, V, component):
    """One-sided temporal von Karman PSD (MIL-F-8785C forms), as dryden_psd."""
    W = np.asarray(omega, dtype=float) / V
    x = (1.339 * L * W) ** 2
    if component == "u":
        phi = sigma**2 * 2.0 * L / math.pi / (1.0 + x) ** (5.0 / 6.0)
    else:
        phi = sigma**2 * L / math.pi * (1.0 + 8.0 / 3.0 * x) / (1.0 + x) ** (11.0 / 6.0)
    return phi / V


_EXP_SERIES = [(-2.0) ** j / math.factorial(j) for j in range(10)]


def _int_tm_e2t(m, d):
    """int_0^d tau^m exp(-2 tau) dtau for m = 0, 1, 2: the Taylor series of exp(-2 tau)
    integrated term by term for d < 0.05 (10 terms: remainder < 1e-17 relative; no
    cancellation), the closed form above."""
    if d < 0.05:
        acc = 0.0
        for j in range(9, -1, -1):
            acc = acc * d + _EXP_SERIES[j] / (m + j + 1)
        return acc * d ** (m + 1)
    E = math.exp(-2.0 * d)
    if m == 0:
        return 0.5 * (1.0 - E)
    if m == 1:
        return 0.25 * (1.0 - E * (1.0 + 2.0 * d))
    return 0.25 - E * (0.5 * d * d + 0.5 * d + 0.25)


# _EXP_SERIES[j] / (m + j + 1) of _int_tm_e2t, m = 0, 1, 2, highest j first
TAYLOR = [tuple(_EXP_SERIES[j] / (m + j + 1) for j in range(9, -1, -1)) for m in range(3)]


def _int_e2t_all(d):
    """(I_2, I_1, I_0) = _int_tm_e2t(m, d) for m = 2, 1, 0 in one pass (the same
    arithmetic, bit for bit)."""
    if d >= 0.05:
        return _int_tm_e2t(2, d), _int_tm_e2t(1, d), _int_tm_e2t(0, d)
    a0 = a1 = a2 = 0.0
    for c0, c1, c2 in zip(*TAYLOR):
        a0 = a0 * d + c0
        a1 = a1 * d + c1
        a2 = a2 * d + c2
    return a2 * d**3, a1 * d**2, a0 * d**1


def _dryden_transition(d):
    """(e^-d, l11, l21, l22): transition factor and Cholesky factor of the exact process-noise
    covariance [[I2, I1], [I1, I0]] (I_m = int_0^d t^m e^-2t dt) of the (x1, x2) filter."""
    q11, q12, q22 = _int_e2t_all(d)
    l11 = math.sqrt(max(q11, 0.0))
    l21 = q12 / l11 if l11 > 0 else 0.0
    return math.exp(-d), l11, l21, math.sqrt(max(q22 - l21 * l21, 0.0))


_S3 = math.sqrt(3.0)


def whole_seed(seed):
    """The int of a turbulence seed: a whole number >= 0 (an int or a float such as 3.0); a
    ValueError naming 'wind.seed' otherwise (0.5 was truncated to 0, silently)."""
    if isinstance(seed, (bool, np.bool_)) or not isinstance(
        seed, (int, float, np.integer, np.floating)
    ):
        raise ValueError(f"'wind.seed' must be a whole number >= 0, got {seed!r}")
    if not (math.isfinite(float(seed)) and float(seed).is_integer() and seed >= 0):
        raise ValueError(f"'wind.seed' must be a whole number >= 0, got {seed!r}")
    return int(seed)


class Turbulence:
    """Unit-variance turbulence processes in normalised distance (s = x / L per component),
    scaled by the MIL-F-8785C intensities at the current height.

    model='dryden': u is the first-order Gauss-Markov process (exponential correlation
    e^-s); v and w the output (1 - sqrt3) x1 + sqrt3 x2 of x1' = -x1 + x2, x2' = -x2 + n
    (transfer function (1 + sqrt3 p)/(1 + p)^2, correlation (1 - s/2) e^-s).  A step of ds
    uses the exact transition e^{A ds} = e^-ds [[1, ds], [0, 1]] and the exact noise
    covariance int_0^ds e^{A t} B B^T e^{A^T t} dt, so the statistics hold for any step.
    model='von_karman': spectral synthesis of the normalised von Karman spectra.
    The initial state is drawn from the stationary distribution.  A seed gives the same
    sequence on any machine (numpy PCG64).
    """

    BLOCK = 256  # normals drawn at a time by advance()

    def __init__(self, model="dryden", seed=0, components=240):
        if model not in ("dryden", "von_karman"):
            raise ValueError(f"turbulence model must be 'dryden' or 'von_karman', got {model!r}")
        self.model = model
        self.components = int(components)
        self.reset(seed)

    def reset(self, seed=None):
        if seed is not None:
            self.seed = whole_seed(seed)
        self.rng = np.random.Generator(np.random.PCG64(self.seed))
        self._d_cache = [(None, None), (None, None)]
        self._normals, self._next = [], 0
        if self.model == "dryden":
            self.xu = float(self.rng.standard_normal())
            # stationary covariance of (x1, x2): [[1/4, 1/4], [1/4, 1/2]]
            self.x = []
            for _ in range(2):
                a, b = self.rng.standard_normal(2)
                x1 = 0.5 * a
                x2 = 0.5 * a + 0.5 * b  # var 1/2, cov 1/4
                self.x.append([x1, x2])
        else:
            n = self.components
            edges = np.linspace(-3.0, 3.0, n + 1)  # log10 of Omega L
            lw = edges[:-1] + self.rng.random((3, n)) * (edges[1] - edges[0])
            W = 10.0**lw
            dW = 10.0 ** (lw + 0.5 * (edges[1] - edges[0])) - 10.0 ** (
                lw - 0.5 * (edges[1] - edges[0])
            )
            x = (1.339 * W) ** 2
            phi = np.empty_like(W)
            phi[0] = 2.0 / math.pi / (1.0 + x[0]) ** (5.0 / 6.0)
            phi[1:] = 1.0 / math.pi * (1.0 + 8.0 / 3.0 * x[1:]) / (1.0 + x[1:]) ** (11.0 / 6.0)
            a2 = 2.0 * phi * dW
            a2 /= a2.sum(axis=1, keepdims=True) / 2.0  # unit variance per component
            self.vk_amp = np.sqrt(a2)
            self.vk_W = W
            self.vk_phase = self.rng.random((3, n)) * 2.0 * math.pi
            self.s = np.zeros(3)

    def _normal(self):
        """The next standard normal of the stream: the numbers one draw at a time would
        give (standard_normal fills an array with the same per-sample draws), fetched a
        block at a time."""
        if self._next >= len(self._normals):
            self._normals = self.rng.standard_normal(self.BLOCK).tolist()
            self._next = 0
        self._next += 1
        return self._normals[self._next - 1]

    def advance(self, ds):
        """Advance by the normalised distances ds = (dx/L_u, dx/L_v, dx/L_w) (>= 0)."""
        if self.model == "dryden":
            du = float(ds[0])
            if du > 0.0:
                a = math.exp(-du)
                self.xu = a * self.xu + math.sqrt(-math.expm1(-2.0 * du)) * self._normal()
            for i in (1, 2):
                d = float(ds[i])
                if d <= 0.0:
                    continue
                cache = self._d_cache[i - 1]
                c = cache[0]
                if c is None or abs(d - c) > 1e-9 * c:  # (reused while the step is unchanged)
                    cache = self._d_cache[i - 1] = (d, _dryden_transition(d))
                e, l11, l21, l22 = cache[1]
                x1, x2 = self.x[i - 1]
                x1, x2 = e * (x1 + d * x2), e * x2
                n1 = self._normal()
                n2 = self._normal()
                self.x[i - 1] = [x1 + l11 * n1, x2 + l21 * n1 + l22 * n2]
        else:
            self.s = self.s + np.asarray(ds, dtype=float)

    def unit(self):
        """Current unit-variance (u, v, w)."""
        if self.model == "dryden":
            return np.array([self.xu] + [(1.0 - _S3) * x1 + _S3 * x2 for x1, x2 in self.x])
        return np.einsum(
            "ij,ij->i", self.vk_amp, np.cos(self.vk_W * self.s[:, None] + self.vk_phase)
        )

    def series(self, n, dt, airspeed, height, w20, intensity_factor=1.0):
        """(n, 3) turbulence (m/s, turbulence axes) sampled every dt at constant airspeed and
        height, continuing from the current state (the per-step path, for tests/benches)."""
        sigma, L = low_altitude(height, w20, intensity_factor)
        ds = airspeed * dt / L
        out = np.empty((n, 3))
        for k in range(n):
            out[k] = self.unit()
            self.advance(ds)
        return out * sigma


# ----------------------------------------------------------------------------------------
# gusts


@dataclass
class Gust:
    """A discrete 1-cosine gust (MIL-F-8785C sec. 3.7.4): ``amplitude`` (NED, m/s) from
    ``start`` (s) over ``duration`` (s; for a gust of length d_m met at speed V, d_m / V).
    shape 'full': v = v_m/2 (1 - cos(2 pi tau / T)), 0 <= tau <= T, back to zero (peak at T/2;
    the CS-25.341 form); 'rise': v = v_m/2 (1 - cos(pi tau / d)) for tau <= d, then v_m."""

    amplitude: tuple
    start: float
    duration: float
    shape: str = "full"

    def __post_init__(self):
        self.amplitude = np.asarray(self.amplitude, dtype=float)
        if self.amplitude.shape != (3,) or not np.all(np.isfinite(self.amplitude)):
            raise ValueError("gust amplitude must be 3 finite numbers (NED, m/s)")
        if not self.duration > 0:
            raise ValueError("gust duration must be > 0")
        if self.shape not in ("full", "rise"):
            raise ValueError("gust shape must be 'full' or 'rise'")

    def velocity(self, t):
        tau = np.asarray(t, dtype=float) - self.start
        if self.shape == "full":
            f = np.where(
                (tau >= 0) & (tau <= self.duration),
                0.5 * (1.0 - np.cos(2.0 * math.pi * tau / self.duration)),
                0.0,
            )
        else:
            f = np.where(
                tau < 0,
                0.0,
                np.where(
                    tau <= self.duration, 0.5 * (1.0 - np.cos(math.pi * tau / self.duration)), 1.0
                ),
            )
        return np.multiply.outer(f, self.amplitude)


# ----------------------------------------------------------------------------------------
# the wind at the vehicle


class Wind:
    """Mean wind + turbulence + gusts + ship air-wake; ``velocity(t, position, velocity)``.

    Wind(speed=10, direction_from=0, profile='log', turbulence='dryden' | 'von_karman' | None,
         w20=None (from the profile), gusts=(), ship=None, airwake='builtin' | None |
         GriddedAirWake | path, seed=0, origin_altitude=0)
    ``ship``: a world.ship.Ship (its mean track and heading carry the air-wake); without a
    ship there is no air-wake.  ``origin_altitude``: height of the NED origin above the sea
    (the ENV row's altitude slot) — heights are origin_altitude - d.
    """

    def __init__(
        self,
        speed=0.0,
        direction_from=0.0,
        profile="log",
        turbulence="dryden",
        w20=None,
        gusts=(),
        ship=None,
        airwake="builtin",
        seed=0,
        origin_altitude=0.0,
        config=None,
        reference_height=None,
    ):
        self.config = cfg = shipmod.config_of(config)
        self.mean = MeanWind(speed, direction_from, profile, reference_height, cfg)
        self.w20 = self.mean.w20() if w20 is None else float(w20)
        self.intensity_factor = cfg["wind.turbulence_intensity_factor"]
        self.min_airspeed = cfg["wind.min_airspeed"]
        self.min_height = cfg["wind.min_height"]
        self.gusts = [g if isinstance(g, Gust) else Gust(**g) for g in gusts]
        self.ship = ship
        if ship is None or airwake is None:
            self.airwake = None
        elif isinstance(airwake, str) and airwake == "builtin":
            self.airwake = HangarWake(cfg)
        elif isinstance(airwake, (HangarWake, GriddedAirWake)):
            self.airwake = airwake
        else:
            self.airwake = GriddedAirWake.load(airwake)
        self.origin_altitude = float(origin_altitude)
        self.turbulence_model = turbulence
        self.seed = whole_seed(seed)
        self.reset(seed)

    def reset(self, seed=None):
        """Restart the turbulence (same seed: the same sequence)."""
        if seed is not None:
            self.seed = whole_seed(seed)
        self.turb = Turbulence(self.turbulence_model, self.seed) if self.turbulence_model else None
        # the wake's turbulence: an independent Dryden stream (seed offset), scale = hangar height
        self.wake_turb = (
            Turbulence("dryden", self.seed + 7919) if self.airwake is not None else None
        )
        self.t_last = None
        self._axes = None  # _turb_axes(), made at the first step
        self._wake_const = None  # _wake_frame()

    # turbulence axes (u along the mean wind, v to its right, w down) -> NED
    def _turb_axes(self):
        u = self.mean.unit if self.mean.speed_ref > 0 else np.array([1.0, 0.0, 0.0])
        return np.array([[u[0], -u[1], 0.0], [u[1], u[0], 0.0], [0.0, 0.0, 1.0]])

    def height(self, position_ned):
        return self.origin_altitude - float(position_ned[2])

    def velocity(self, t, position_ned, velocity_ned=(0.0, 0.0, 0.0)):
        """Wind (NED, m/s) at the vehicle at time t; advances the turbulence from the last
        call by the air distance flown (|v - W_mean| dt, at least min_airspeed dt).  Call once
        per step with non-decreasing t (a repeated t returns the same turbulence)."""
        p = np.asarray(position_ned, dtype=float)
        v = np.asarray(velocity_ned, dtype=float)
        t = float(t)
        if self.t_last is not None and t < self.t_last - 1e-12:
            raise ValueError(f"wind time went backwards ({t} < {self.t_last}); call reset()")
        dt = 0.0 if self.t_last is None else t - self.t_last
        self.t_last = t
        h = self.origin_altitude - float(p[2])  # self.height(p)
        w_mean = self.mean.velocity(max(h, 0.0))
        w = w_mean
        turb = self.turb
        if turb is not None:
            # low_altitude() in floats (the same arithmetic)
            h_ft = min(max(h, self.min_height) / FT, 1000.0)
            d = 0.177 + 0.000823 * h_ft
            sw = 0.1 * self.w20 * self.intensity_factor
            su = sw / d**0.4
            Lu, Lw = h_ft / d**1.2 * FT, h_ft * FT
            dvx, dvy, dvz = v[0] - w_mean[0], v[1] - w_mean[1], v[2] - w_mean[2]
            V = max(math.sqrt(dvx * dvx + dvy * dvy + dvz * dvz), self.min_airspeed)
            if dt > 0.0:
                x = V * dt
                turb.advance((x / Lu, x / Lu, x / Lw))
            if turb.model == "dryden":  # sigma * unit() in floats
                (x1, x2), (y1, y2) = turb.x
                tv = np.array(
                    [
                        su * turb.xu,
                        su * ((1.0 - _S3) * x1 + _S3 * x2),
                        sw * ((1.0 - _S3) * y1 + _S3 * y2),
                    ]
                )
            else:
                tv = np.array([su, su, sw]) * turb.unit()
            if self._axes is None:
                self._axes = self._turb_axes()
            w = w + self._axes @ tv
        for g in self.gusts:
            tau = t - g.start
            if tau < 0.0 or (g.shape == "full" and tau > g.duration):
                continue  # g.velocity(t) is zero: w + 0 is w
            w = w + g.velocity(t)
        if self.airwake is not None:
            w = w + self._wake(t, p, dt)
        return w

    def _h_ref(self):
        """Height of the hangar roof above the sea (m), where the wind over deck is taken."""
        return self.ship.hangar_roof_height()

    def _wake_frame(self):
        """(NED -> ship matrix (heading only), free relative wind in the ship frame, its
        horizontal speed, the wake turbulence's scale length): the same at every step."""
        if self._wake_const is None:
            _, vship = self.ship.mean_track(0.0)
            psi = self.ship.heading
            c, s = math.cos(psi), math.sin(psi)
            Rt = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
            vrel = Rt @ (self.mean.velocity(self._h_ref()) - vship)
            Lw = (
                self.airwake.scale_length
                if isinstance(self.airwake, HangarWake)
                else float(self.ship.config["deck.hangar_height"])
            )
            self._wake_const = (Rt, vrel, math.hypot(vrel[0], vrel[1]), Lw)
        return self._wake_const

    def _wake(self, t, p, dt):
        track, _ = self.ship.mean_track(t)
        Rt, vrel, U, Lw = self._wake_frame()
        r_ship = Rt @ (p - track)
        dv, sigma = self.airwake.perturbation(r_ship, vrel)
        if dt > 0.0:
            d = max(U, self.min_airspeed) * dt / Lw
            self.wake_turb.advance((d, d, d))
        return Rt.T @ (dv + sigma * self.wake_turb.unit())

    def wind_over_deck(self, t=0.0):
        """(speed m/s, relative direction rad off the bow, + starboard) of the free wind over
        the deck at hangar-roof height, in the ship's frame (ship needed)."""
        if self.ship is None:
            raise ValueError("wind over deck needs a ship")
        _, vship = self.ship.mean_track(t)
        vr = self.mean.velocity(self._h_ref()) - vship
        psi = self.ship.heading
        x = math.cos(psi) * vr[0] + math.sin(psi) * vr[1]
        y = -math.sin(psi) * vr[0] + math.cos(psi) * vr[1]
        return math.hypot(x, y), math.atan2(-y, -x)


def wind_for_wod(ship, wod_speed, wod_direction, height=None, **kw):
    """A Wind whose free wind over the deck (at hangar-roof height, relative to the ship
    moving on its mean track) has ``wod_speed`` (m/s) from ``wod_direction`` (rad off the bow,
    + starboard) — the scenario's 'wind over deck 15,30'.  Extra keywords go to Wind."""
    cfg = ship.config
    h_ref = ship.hangar_roof_height() if height is None else height
    psi = ship.heading
    a = psi + wod_direction
    vrel = -wod_speed * np.array([math.cos(a), math.sin(a), 0.0])  # air relative to the ship
    _, vship = ship.mean_track(0.0)
    w = vrel + vship  # true wind at h_ref
    spd = math.hypot(w[0], w[1])
    frm = math.atan2(-w[1], -w[0]) if spd > 0 else 0.0
    ref = _reference_speed(spd, frm, h_ref, kw.get("profile", "log"), kw.get("reference_height"),
                           cfg)
    return Wind(speed=ref, direction_from=frm, ship=ship, config=cfg, **kw)


WOD_CACHE = 64  # reference speeds kept per process (a campaign's or rl task's few winds)
_REFERENCE_SPEEDS: dict = {}  # (config id, spd, frm, h_ref, profile, z_ref) -> (config, ref)


def _reference_speed(spd, frm, h_ref, profile, reference_height, cfg):
    """The reference speed of the mean-wind profile that gives ``spd`` at ``h_ref``: the
    log profile by iteration (its u* and z0 move with the speed, Charnock), each step a
    MeanWind.  Kept per process for each input (the same computation: the same bits; an
    rl task's episodes share a few winds over the deck)."""
    key = (id(cfg), spd, frm, h_ref, profile, reference_height)
    got = _REFERENCE_SPEEDS.get(key)
    if got is not None and got[0] is cfg:
        return got[1]
    probe = MeanWind(1.0, frm, profile, reference_height, cfg)
    ref = spd / max(probe.speed(h_ref), 1e-9)
    for _ in range(20):
        probe = MeanWind(ref, frm, profile, reference_height, cfg)
        got = probe.speed(h_ref)
        if got <= 0 or abs(got - spd) < 1e-10:
            break
        ref *= spd / got
    if len(_REFERENCE_SPEEDS) >= WOD_CACHE:
        _REFERENCE_SPEEDS.pop(next(iter(_REFERENCE_SPEEDS)))  # the oldest
    _REFERENCE_SPEEDS[key] = (cfg, ref)  # (the config kept: its id is not reused meanwhile)
    return ref
