"""Ship motion in a seaway and the landing spot's motion (pure numpy, no ROS).

The seaway: a sea state code (WMO 3700 heights, NATO modal periods; config/ship.yaml) gives
the significant height H_s and the modal period T_p of a Bretschneider (ITTC two-parameter)
or JONSWAP spectrum; a cos^n directional spreading about the mean wave direction makes it
short-crested.  The sea is a sum of N deterministic-amplitude cosines with random phases,
jittered frequencies and (short-crested) one random direction per component — the
single-summation method, which cannot phase-lock (St Denis & Pierson 1953; Fossen, Handbook
of Marine Craft Hydrodynamics and Motion Control, 2011, sec. 8.2).  A numpy Generator
(PCG64) seeded by the user draws them in a fixed order, so a seed gives the same sea on any
machine.

The ship: a frigate advancing at speed U on a heading psi0.  Each component is met at the
encounter frequency w_e = w - k U cos(beta) (beta = wave travel direction relative to the
heading, pi = head seas; deep water k = w^2/g; Lewis, Principles of Naval Architecture
vol. III, 1989, ch. 8; Fossen 2011 eq. 8.70).  The motions (surge, sway, heave, roll, pitch,
yaw) are linear RAOs: Froude-Krylov excitation of a box-shaped waterplane (the wave averaged
over length and beam, attenuated over the draught), times a second-order response at the
encounter frequency for the three restored modes (heave, roll, pitch), see ``rao``.  The
rigid-body kinematics (deck_state.py) then give the landing spot's position, velocity,
acceleration, attitude, angular rate and the deck plane (point, normal into the deck, their
rates) as the 12 slots of ``slots.GROUND`` — what the environment row takes.

Replay: a recorded deck motion has the same ``spot``/``ground_plane`` interface
(deck_replay.DeckReplay).

Conventions: NED inertial (d = 0 at the mean sea surface), ship body FRD about its c.g.,
3-2-1 Euler angles, SI units and radians; wave directions are the direction the waves come
FROM (like wind), an azimuth from north, clockwise.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from ..model.atmosphere import G0 as G  # m/s^2, standard gravity
from ..model.schema import (
    Field,
    ParameterError,
    config_file,
    finite,
    integer_at_least,
    interval,
    nonneg,
    open_interval,
    positive,
    read_yaml,
    require_mapping,
    validate_leaves,
    with_values,
    within,
)
from .deck_state import DeckState, kinematics, kinematics_scalar

KNOT = 1852.0 / 3600.0  # m/s per knot (the international nautical mile, 1852 m, per hour)

# the default ship: sea state code, speed (m/s), waves off the bow (rad), seed; Ship's
# defaults and ship_node's
SHIP_DEFAULTS = {
    "sea_state": 4,
    "speed": 10.0 * KNOT,
    "wave_from_relative": math.pi / 4,
    "seed": 0,
}

# ----------------------------------------------------------------------------------------
# configuration (config/ship.yaml): {value, unit, source} leaves, schema-checked


SCHEMA = [
    Field("sea_states.significant_height", "m", (10,), nonneg),
    Field("sea_states.modal_period", "s", (10,), positive),
    Field("spectrum.jonswap_gamma", "1", (), within(1.0, 10.0)),
    Field("spectrum.jonswap_sigma", "1", (2,), open_interval(0.0, 0.5)),
    Field("spectrum.frequency_range", "1", (2,), positive),
    Field("spectrum.components", "1", (), integer_at_least(8)),
    Field("spectrum.spreading_exponent", "1", (), within(0.0, 100.0)),
    Field("hull.length", "m", (), positive),
    Field("hull.beam", "m", (), positive),
    Field("hull.draft", "m", (), positive),
    Field("hull.cg_height", "m", (), finite),
    Field("hull.metacentric_height", "m", (), positive),
    Field("motion.heave_period", "s", (), positive),
    Field("motion.heave_damping", "1", (), open_interval(0.0, 2.0)),
    Field("motion.pitch_period", "s", (), positive),
    Field("motion.pitch_damping", "1", (), open_interval(0.0, 2.0)),
    Field("motion.roll_period", "s", (), positive),
    Field("motion.roll_damping", "1", (), open_interval(0.0, 2.0)),
    Field("motion.roll_wave_slope_factor", "1", (), within(0.0, 1.5)),
    Field("motion.surge_gain", "1", (), within(0.0, 2.0)),
    Field("motion.sway_gain", "1", (), within(0.0, 2.0)),
    Field("motion.yaw_gain", "1", (), within(0.0, 2.0)),
    Field("deck.spot", "m", (3,), finite),
    Field("deck.hangar_face", "m", (), finite),
    Field("deck.aft_edge", "m", (), finite),
    Field("deck.width", "m", (), positive),
    Field("deck.hangar_height", "m", (), positive),
    Field("deck.hangar_width", "m", (), positive),
    Field("wind.reference_height", "m", (), positive),
    Field("wind.charnock", "1", (), open_interval(0.0, 0.1)),
    Field("wind.von_karman_constant", "1", (), open_interval(0.3, 0.5)),
    Field("wind.power_law_exponent", "1", (), interval(0.0, 0.5, "[)")),
    Field("wind.turbulence_intensity_factor", "1", (), nonneg),
    Field("wind.min_airspeed", "m/s", (), positive),
    Field("wind.min_height", "m", (), positive),
    Field("airwake.recirculation_length", "1", (), positive),
    Field("airwake.velocity_deficit", "1", (), within(0.0, 1.5)),
    Field("airwake.recovery_length", "1", (), positive),
    Field("airwake.downwash", "1", (), within(-1.0, 1.0)),
    Field("airwake.turbulence_intensity", "1", (), within(0.0, 1.0)),
    Field("airwake.shear_layer_spreading", "1", (), open_interval(0.0, 1.0)),
    Field("airwake.initial_thickness", "1", (), positive),
    Field("airwake.edge_width", "1", (), positive),
    Field("airwake.scale_length", "1", (), positive),
    Field("airwake.max_relative_angle", "rad", (), interval(0.0, math.pi, "(]")),
]


@dataclass
class ShipConfig:
    """Validated ship/seaway/wind parameters: ``values[dotted key]`` (float or ndarray, SI)."""

    tree: dict
    values: dict
    path: str | None = None

    def __getitem__(self, key):
        return self.values[key]

    def with_overrides(self, overrides: dict) -> "ShipConfig":
        """A copy with dotted keys replaced (values in the YAML's units), re-validated."""
        return config_from_tree(with_values(self.tree, overrides), self.path)


def config_from_tree(tree, path=None) -> ShipConfig:
    """Validate a parsed ship.yaml tree (errors name the dotted key)."""
    require_mapping(tree, "ship file")
    values = validate_leaves(tree, SCHEMA)
    lo, hi = values["spectrum.frequency_range"]
    if not lo < hi:
        raise ParameterError("'spectrum.frequency_range': must be [low, high] with low < high")
    return ShipConfig(tree=tree, values=values, path=path)


def load_config(path: str | None = None) -> ShipConfig:
    """Load and validate config/ship.yaml (default: the packaged one)."""
    path = path or config_file("ship.yaml")
    tree = read_yaml(path, "ship file")
    return config_from_tree(tree, path)


_DEFAULT = None


def default_config() -> ShipConfig:
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = load_config()
    return _DEFAULT


def config_of(config) -> ShipConfig:
    """The ShipConfig of ``config``: None (the packaged file), a ShipConfig or a path."""
    if config is None:
        return default_config()
    if isinstance(config, ShipConfig):
        return config
    return load_config(os.fspath(config))


# ----------------------------------------------------------------------------------------
# sea spectra


def sea_state(code: int, config=None) -> tuple[float, float]:
    """(H_s [m], T_p [s]) of a WMO/NATO sea state code 0..9 (config/ship.yaml table)."""
    c = config_of(config)
    if isinstance(code, bool) or int(code) != code or not 0 <= int(code) <= 9:
        raise ValueError(f"sea state code must be an integer 0..9, got {code!r}")
    return float(c["sea_states.significant_height"][int(code)]), float(
        c["sea_states.modal_period"][int(code)]
    )


def bretschneider(omega, hs, tp):
    """Bretschneider / ITTC two-parameter spectrum S(w) [m^2 s/rad], one-sided:
    S = 5/16 H_s^2 w_p^4 / w^5 exp(-5/4 (w_p/w)^4), w_p = 2 pi / T_p
    (Bretschneider 1959; ITTC 1978 two-parameter form; Fossen 2011 eq. 8.29); m0 = H_s^2/16."""
    w = np.asarray(omega, dtype=float)
    wp = 2.0 * math.pi / tp
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        s = 5.0 / 16.0 * hs**2 * wp**4 / w**5 * np.exp(-1.25 * (wp / w) ** 4)
    return np.where(w > 0.0, s, 0.0)


def jonswap(omega, hs, tp, gamma=3.3, sigma=(0.07, 0.09)):
    """JONSWAP spectrum (Hasselmann et al. 1973): the Bretschneider shape times the peak
    enhancement gamma^exp(-(w - w_p)^2 / (2 sigma^2 w_p^2)), normalised so that m0 = H_s^2/16
    exactly (the normalisation constant integrated numerically instead of Goda's
    1 - 0.287 ln(gamma) approximation)."""
    wp = 2.0 * math.pi / tp
    grid = np.linspace(0.2 * wp, 10.0 * wp, 8001)

    def shape(w):
        w = np.asarray(w, dtype=float)
        sg = np.where(w <= wp, sigma[0], sigma[1])
        return bretschneider(w, hs, tp) * gamma ** np.exp(-((w - wp) ** 2) / (2.0 * sg**2 * wp**2))

    m0 = (
        np.trapezoid(shape(grid), grid)
        if hasattr(np, "trapezoid")
        else np.trapz(shape(grid), grid)
    )
    m0_b = (
        np.trapezoid(bretschneider(grid, hs, tp), grid)
        if hasattr(np, "trapezoid")
        else np.trapz(bretschneider(grid, hs, tp), grid)
    )
    return shape(omega) * (m0_b / m0 if m0 > 0 else 1.0)


def encounter_frequency(omega, speed, beta, g=G):
    """w_e = w - w^2 U cos(beta) / g (deep water; beta = pi head seas, 0 following;
    Lewis PNA vol. III ch. 8, Fossen 2011 eq. 8.70).  Signed: negative in following seas
    when the ship overtakes the waves."""
    w = np.asarray(omega, dtype=float)
    return w - w * w * speed * np.cos(beta) / g


def spreading_cdf_inverse(u, n):
    """Direction offsets mu (rad) with density ~ cos^n(mu) on |mu| < pi/2 from uniforms u
    (inverse of the tabulated CDF; ITTC cos^2 for n = 2).  n = 0 -> long-crested (mu = 0)."""
    u = np.asarray(u, dtype=float)
    if n <= 0.0:
        return np.zeros_like(u)
    mu = np.linspace(-0.5 * math.pi, 0.5 * math.pi, 2001)
    pdf = np.cos(mu) ** n
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (pdf[1:] + pdf[:-1]) * np.diff(mu))])
    cdf /= cdf[-1]
    return np.interp(u, cdf, mu)


# ----------------------------------------------------------------------------------------
# the ship

DOF = ("surge", "sway", "heave", "roll", "pitch", "yaw")


def _second_order(we, period, zeta):
    """H(w_e) = w_n^2 / (w_n^2 - w_e^2 + 2 i zeta w_n w_e): a restored mode driven at the
    encounter frequency (Lewis PNA vol. III ch. 8).  Evaluated at the signed w_e it is the
    conjugate for negative w_e, as a real system must be."""
    wn = 2.0 * math.pi / period
    return wn * wn / (wn * wn - we * we + 2j * zeta * wn * we)


def _sinc(x):
    return np.sinc(np.asarray(x) / math.pi)  # sin(x)/x


def _moment_factor(x):
    """3 (sin x - x cos x) / x^3: the first moment of cos(k x) over a rectangle, normalised by
    its second moment of area (-> 1 as x -> 0); the length-averaged wave slope."""
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < 1e-3
    xs = np.where(small, 1.0, x)
    return np.where(small, 1.0 - x * x / 10.0, 3.0 * (np.sin(xs) - xs * np.cos(xs)) / xs**3)


@dataclass
class Seaway:
    """A realised sea: component amplitudes a, frequencies w, wave numbers k, travel
    directions chi (NED azimuth the waves travel toward) and phases eps at t = 0, origin."""

    hs: float
    tp: float
    spectrum: str
    amplitude: np.ndarray
    omega: np.ndarray
    k: np.ndarray
    chi: np.ndarray
    phase: np.ndarray
    spreading_exponent: float
    mean_from: float
    seed: int
    config: "ShipConfig | None" = None

    def elevation(self, t, n=0.0, e=0.0):
        """Wave elevation zeta (m, up) at earth-fixed (n, e) and time(s) t:
        zeta = sum a cos(w t - k (n cos chi + e sin chi) + eps)  (linear Airy waves)."""
        t = np.asarray(t, dtype=float)
        arg = (
            t[..., None] * self.omega
            - self.k
            * (
                np.asarray(n)[..., None] * np.cos(self.chi)
                + np.asarray(e)[..., None] * np.sin(self.chi)
            )
            + self.phase
        )
        return np.cos(arg) @ self.amplitude

    def spectral_density(self, omega):
        """The target spectrum S(w) of this sea (m^2 s/rad)."""
        return _spectrum(self.spectrum, omega, self.hs, self.tp, self.config or default_config())


def _spectrum(kind, omega, hs, tp, cfg):
    if kind == "bretschneider":
        return bretschneider(omega, hs, tp)
    if kind == "jonswap":
        return jonswap(
            omega, hs, tp, cfg["spectrum.jonswap_gamma"], tuple(cfg["spectrum.jonswap_sigma"])
        )
    raise ValueError(f"spectrum must be 'bretschneider' or 'jonswap', got {kind!r}")


def make_seaway(
    hs,
    tp,
    wave_from,
    seed=0,
    spectrum="bretschneider",
    components=None,
    spreading_exponent=None,
    config=None,
) -> Seaway:
    """Realise a sea: N components on equal bands of [f_lo, f_hi] w_p with one uniformly
    jittered frequency per band, amplitude a = sqrt(2 S(w) dw) (deterministic-amplitude
    scheme, so the variance of every realisation equals the spectrum's), phase uniform in
    [0, 2 pi), direction from the cos^n spreading (Fossen 2011 sec. 8.2; ITTC cos^2).
    Draw order (fixed, PCG64): frequency jitter, phases, directions."""
    cfg = config_of(config)
    n = int(components or cfg["spectrum.components"])
    s = float(
        cfg["spectrum.spreading_exponent"] if spreading_exponent is None else spreading_exponent
    )
    if hs < 0 or not math.isfinite(hs):
        raise ValueError(f"significant height must be >= 0, got {hs!r}")
    if not (tp > 0 and math.isfinite(tp)):
        raise ValueError(f"modal period must be > 0, got {tp!r}")
    rng = np.random.Generator(np.random.PCG64(int(seed)))
    wp = 2.0 * math.pi / tp
    lo, hi = cfg["spectrum.frequency_range"]
    edges = np.linspace(lo * wp, hi * wp, n + 1)
    dw = edges[1] - edges[0]
    omega = edges[:-1] + rng.random(n) * dw
    phase = rng.random(n) * 2.0 * math.pi
    mu = spreading_cdf_inverse(rng.random(n), s)
    amp = np.sqrt(2.0 * _spectrum(spectrum, omega, hs, tp, cfg) * dw)
    chi = np.mod(wave_from + math.pi + mu, 2.0 * math.pi)  # travel direction
    return Seaway(
        hs=float(hs),
        tp=float(tp),
        spectrum=spectrum,
        amplitude=amp,
        omega=omega,
        k=omega * omega / G,
        chi=chi,
        phase=phase,
        spreading_exponent=s,
        mean_from=float(wave_from),
        seed=int(seed),
        config=cfg,
    )


class Ship:
    """A frigate advancing through a seaway; motions from linear RAOs.

    Ship(sea_state=4, speed=10 kn, heading=0, wave_from_relative=45 deg, seed=0):
    ``speed`` m/s, ``heading`` rad (NED azimuth of the bow), the waves come from
    ``wave_from`` (absolute NED azimuth, rad) or, if that is None, from ``wave_from_relative``
    (rad off the bow, positive to starboard: 0 head seas, pi/4 starboard bow-quartering, pi/2
    starboard beam).  ``sea_state`` is a code 0..9, or give ``hs``/``tp`` explicitly.
    ``spot``: lever arm of the landing spot (body FRD from the c.g., m; default config).
    ``position``: the c.g.'s mean horizontal NED position at t = 0.
    """

    def __init__(
        self,
        sea_state=SHIP_DEFAULTS["sea_state"],
        speed=SHIP_DEFAULTS["speed"],
        heading=0.0,
        wave_from=None,
        wave_from_relative=SHIP_DEFAULTS["wave_from_relative"],
        seed=SHIP_DEFAULTS["seed"],
        hs=None,
        tp=None,
        spectrum="bretschneider",
        components=None,
        spreading_exponent=None,
        spot=None,
        position=(0.0, 0.0),
        config=None,
    ):
        self.config = cfg = config_of(config)
        if hs is None or tp is None:
            hs0, tp0 = globals()["sea_state"](sea_state, cfg)
            hs = hs0 if hs is None else hs
            tp = tp0 if tp is None else tp
        for name, v in (("speed", speed), ("heading", heading)):
            if not math.isfinite(v):
                raise ValueError(f"{name} must be finite, got {v!r}")
        self.speed = float(speed)
        self.heading = float(heading)
        if wave_from is None:
            wave_from = heading + wave_from_relative  # head seas (0) come from the bow
        self.wave_from = float(np.mod(wave_from, 2.0 * math.pi))
        self.sea = make_seaway(
            hs, tp, self.wave_from, seed, spectrum, components, spreading_exponent, cfg
        )
        self.spot_lever = np.asarray(cfg["deck.spot"] if spot is None else spot, dtype=float)
        if self.spot_lever.shape != (3,) or not np.all(np.isfinite(self.spot_lever)):
            raise ValueError("spot lever arm must be 3 finite numbers (m, body FRD)")
        self.position0 = np.asarray(position, dtype=float)
        sea = self.sea
        self.beta = np.mod(sea.chi - self.heading, 2.0 * math.pi)  # relative travel direction
        self.omega_e = encounter_frequency(sea.omega, self.speed, self.beta)
        # phase at the c.g.'s mean position: eps - k (n0 cos chi + e0 sin chi)
        self.phase_e = sea.phase - sea.k * (
            self.position0[0] * np.cos(sea.chi) + self.position0[1] * np.sin(sea.chi)
        )
        X = self.rao(sea.omega, self.beta)  # (6, N) complex
        A = X * sea.amplitude  # complex amplitudes
        # eta_j(t) = Re sum A_jk exp(i th_k) = sum Re(A) cos th - Im(A) sin th, th = w_e t + eps
        we = self.omega_e
        self._M0 = np.concatenate([A.real, -A.imag], axis=1)  # (6, 2N)
        self._M1 = np.concatenate([-A.imag * we, -A.real * we], axis=1)  # d/dt
        self._M2 = np.concatenate([-A.real * we**2, A.imag * we**2], axis=1)
        self.complex_amplitude = A
        self._cg_height = float(cfg["hull.cg_height"])
        c, s_ = math.cos(self.heading), math.sin(self.heading)
        self._Rpsi = np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]])
        self._track = np.array([c, s_, 0.0]) * self.speed

    def hangar_roof_height(self):
        """Height of the hangar roof above the mean sea surface (m), at the ship's mean
        attitude: c.g. height - deck.spot z (FRD, down) + deck.hangar_height."""
        c = self.config
        return self._cg_height - float(c["deck.spot"][2]) + float(c["deck.hangar_height"])

    # -- RAOs ----------------------------------------------------------------------------
    def rao(self, omega, beta):
        """Complex RAOs (6, ...) of (surge, sway, heave, roll, pitch, yaw) per metre of wave
        amplitude, relative to the wave elevation at the c.g.; units m/m and rad/m; heave
        positive down (NED), roll starboard down, pitch bow up, yaw bow to starboard.

        Froude-Krylov on a box waterplane L x B (Lewis PNA vol. III ch. 8; Jensen, Mansour &
        Olsen, Ocean Eng. 31, 2004): with u_L = k L cos(beta)/2, u_B = k B sin(beta)/2, the
        mean elevation over the waterplane is sinc(u_L) sinc(u_B) zeta, the mean along-ship
        slope -i k cos(beta) M(u_L) sinc(u_B) zeta and the mean athwartship slope
        -i k sin(beta) M(u_B) sinc(u_L) zeta (M = 3 (sin u - u cos u)/u^3), the pressure
        attenuated over the draught by exp(-k T) (Smith effect).  Quasi-statically the ship
        follows them (heave = -mean elevation, pitch = along-ship slope, roll = -effective
        athwartship slope, effective wave slope factor r); the restored modes multiply by the
        second-order H(w_e).  Surge/sway follow the averaged horizontal particle displacement
        -i zeta along the travel direction, yaw its along-ship gradient.
        """
        c = self.config
        w = np.asarray(omega, dtype=float)
        b = np.asarray(beta, dtype=float)
        k = w * w / G
        L, B, T = c["hull.length"], c["hull.beam"], c["hull.draft"]
        cb, sb = np.cos(b), np.sin(b)
        uL, uB = 0.5 * k * L * cb, 0.5 * k * B * sb
        sL, sB = _sinc(uL), _sinc(uB)
        att = np.exp(-k * T)
        we = encounter_frequency(w, self.speed, b)
        H3 = _second_order(we, c["motion.heave_period"], c["motion.heave_damping"])
        H4 = _second_order(we, c["motion.roll_period"], c["motion.roll_damping"])
        H5 = _second_order(we, c["motion.pitch_period"], c["motion.pitch_damping"])
        mean_elev = sL * sB * att
        surge = c["motion.surge_gain"] * (-1j) * cb * mean_elev
        sway = c["motion.sway_gain"] * (-1j) * sb * mean_elev
        heave = -mean_elev * H3
        pitch = (-1j) * k * cb * _moment_factor(uL) * sB * att * H5
        roll = (1j) * k * sb * _moment_factor(uB) * sL * c["motion.roll_wave_slope_factor"] * H4
        yaw = c["motion.yaw_gain"] * (-1.0) * k * sb * cb * _moment_factor(uL) * sB * att
        return np.stack(np.broadcast_arrays(surge, sway, heave, roll, pitch, yaw)).astype(complex)

    # -- motions -------------------------------------------------------------------------
    def _basis(self, t, grid=False):
        """(cos, sin) of every component's encounter phase at t, (..., 2K).  ``grid``: t is
        an evenly spaced 1-D array (a chunk of control times), and the phasors e^(i theta)
        are taken exactly at t[0] and for one step, the rest by repeated rotation: within a
        few n eps of the direct values for n times (test_ship), where the direct form costs a
        chunk of 51 times 52,000 sines and cosines (rl/tasks.py)."""
        t = np.asarray(t, dtype=float)
        if grid and t.ndim == 1 and len(t) > 2:
            d = np.diff(t)
            if np.ptp(d) > 1e-9 * abs(d[0]) + 1e-12:
                raise ValueError("a grid of times is evenly spaced")
            z = np.empty((len(t), len(self.omega_e)), dtype=complex)
            z[0] = np.exp(1j * (t[0] * self.omega_e + self.phase_e))  # (cos, sin: the same bits)
            step = np.exp(1j * (d[0] * self.omega_e))
            for j in range(1, len(t)):
                np.multiply(z[j - 1], step, out=z[j])
            return np.concatenate([z.real, z.imag], axis=-1)
        th = t[..., None] * self.omega_e + self.phase_e
        c, s = np.cos(th), np.sin(th)
        return np.concatenate([c, s], axis=-1)

    def motions(self, t, grid=False):
        """(eta, eta_dot, eta_ddot): the six motions (surge, sway, heave [m], roll, pitch,
        yaw [rad]) about the mean track and their derivatives, shape (..., 6) (``grid``:
        _basis')."""
        b = self._basis(t, grid)
        return b @ self._M0.T, b @ self._M1.T, b @ self._M2.T

    def wave_elevation(self, t):
        """Wave elevation (m, up) at the c.g.'s mean position moving with the ship."""
        th = np.asarray(t, dtype=float)[..., None] * self.omega_e + self.phase_e
        return np.cos(th) @ self.sea.amplitude

    def state(self, t, lever=(0.0, 0.0, 0.0), grid=False) -> DeckState:
        """DeckState of the ship-fixed point ``lever`` (body FRD from the c.g., m) at t
        (``grid``: t evenly spaced, _basis')."""
        t = np.asarray(t, dtype=float)
        eta, etad, etadd = self.motions(t, grid)
        if t.ndim == 0:
            return self._state_scalar(t, eta, etad, etadd, lever)
        mean = np.concatenate([self.position0, [-self._cg_height]]) + t[..., None] * self._track
        base_pos = mean + eta[..., :3] @ self._Rpsi.T
        base_vel = self._track + etad[..., :3] @ self._Rpsi.T
        base_acc = etadd[..., :3] @ self._Rpsi.T
        e = eta[..., 3:].copy()
        e[..., 2] += self.heading
        return kinematics(
            t, base_pos, base_vel, base_acc, e, etad[..., 3:], etadd[..., 3:], lever
        )

    def _state_scalar(self, t, eta, etad, etadd, lever):
        tf = float(t)
        c, s_ = math.cos(self.heading), math.sin(self.heading)
        U = self.speed
        bp = (
            self.position0[0] + U * c * tf + c * eta[0] - s_ * eta[1],
            self.position0[1] + U * s_ * tf + s_ * eta[0] + c * eta[1],
            -self._cg_height + eta[2],
        )
        bv = (U * c + c * etad[0] - s_ * etad[1], U * s_ + s_ * etad[0] + c * etad[1], etad[2])
        ba = (c * etadd[0] - s_ * etadd[1], s_ * etadd[0] + c * etadd[1], etadd[2])
        e = (float(eta[3]), float(eta[4]), float(eta[5]) + self.heading)
        r = tuple(float(x) for x in np.asarray(lever, dtype=float))
        return kinematics_scalar(
            t, bp, bv, ba, e, tuple(etad[3:].tolist()), tuple(etadd[3:].tolist()), r
        )

    def spot(self, t, grid=False) -> DeckState:
        """DeckState of the landing spot (``grid``: t evenly spaced, _basis')."""
        return self.state(t, self.spot_lever, grid)

    def ground_plane(self, t) -> np.ndarray:
        """The deck plane at the landing spot as the 12 slots of slots.GROUND (NED):
        what ``E[ENV.slice("ground")]`` takes each step; (N, 12) for N times."""
        return self.spot(t).ground_plane()

    def mean_track(self, t):
        """(position (..., 3), velocity (3,)) of the c.g.'s mean track (no wave motion)."""
        t = np.asarray(t, dtype=float)
        return (
            np.concatenate([self.position0, [-self._cg_height]]) + t[..., None] * self._track,
            self._track.copy(),
        )

    # -- statistics ----------------------------------------------------------------------
    def statistics(self, lever=None):
        """Exact statistics of this realisation's six motions (and the spot's vertical
        motion): RMS sigma = sqrt(sum |A|^2 / 2), significant single amplitude 2 sigma,
        mean zero-crossing period T_z = 2 pi sqrt(m0 / m2) in the encounter domain
        (Lewis PNA vol. III ch. 8; m_n = sum |A|^2 w_e^n / 2)."""
        out = {}
        A = self.complex_amplitude
        we2 = self.omega_e**2
        for j, name in enumerate(DOF):
            m0 = 0.5 * np.sum(np.abs(A[j]) ** 2)
            m2 = 0.5 * np.sum(np.abs(A[j]) ** 2 * we2)
            out[name] = {
                "rms": math.sqrt(m0),
                "significant_amplitude": 2.0 * math.sqrt(m0),
                "zero_crossing_period": 2.0 * math.pi * math.sqrt(m0 / m2) if m2 > 0 else math.inf,
            }
        # vertical motion of the spot, linearised: heave - x_s pitch + y_s roll (NED down)
        r = self.spot_lever if lever is None else np.asarray(lever, dtype=float)
        Az = A[2] - r[0] * A[4] + r[1] * A[3]
        m0 = 0.5 * np.sum(np.abs(Az) ** 2)
        m2 = 0.5 * np.sum(np.abs(Az) ** 2 * we2)
        out["spot_vertical"] = {
            "rms": math.sqrt(m0),
            "significant_amplitude": 2.0 * math.sqrt(m0),
            "zero_crossing_period": 2.0 * math.pi * math.sqrt(m0 / m2) if m2 > 0 else math.inf,
            "velocity_rms": math.sqrt(m2),
        }
        return out
