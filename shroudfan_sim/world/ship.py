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

import functools
import math
import os
from dataclasses import dataclass, field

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
from .deck_state import BODY, DeckState, kinematics, kinematics_rows
from .ship_kernels import (
    DOF,
    MOTION,
    RAO_PARAMETERS,
    body_rows,
    grid_basis,
    rao_rows,
    ship_matrices,
)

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
    _rao: tuple | None = field(default=None, repr=False, compare=False)

    def __getitem__(self, key):
        return self.values[key]

    def rao_parameters(self):
        """(par, gains) of ship_kernels.rao_rows (made once): the RAO_PARAMETERS' values,
        and surge_gain (-i), sway_gain (-i) as (re, im) each, then yaw_gain (-1)."""
        if self._rao is None:
            su, sw = self["motion.surge_gain"] * (-1j), self["motion.sway_gain"] * (-1j)
            self._rao = (
                np.array([float(self[name]) for name in RAO_PARAMETERS]),
                np.array([su.real, su.imag, sw.real, sw.imag, self["motion.yaw_gain"] * (-1.0)]),
            )
        return self._rao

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
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        s = _bretschneider(w, hs, tp)
    return np.where(w > 0.0, s, 0.0)


def _bretschneider(w, hs, tp):
    """bretschneider's formula at frequencies w > 0 (make_seaway's)."""
    wp = 2.0 * math.pi / tp
    return 5.0 / 16.0 * hs**2 * wp**4 / w**5 * np.exp(-1.25 * (wp / w) ** 4)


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
    return _encounter(np.asarray(omega, dtype=float), speed, np.cos(beta), g)


def _encounter(w, speed, cos_beta, g=G):
    """encounter_frequency given cos(beta) (the Ship has it already)."""
    return w - w * w * speed * cos_beta / g


@functools.lru_cache(maxsize=64)
def spreading_table(n):
    """(cdf, mu): the cos^n spreading's CDF tabulated on 2001 offsets mu in [-pi/2, pi/2]
    (trapezoidal rule, normalised to 1), computed once per exponent n (every seaway of that
    spreading draws through the same table); read-only arrays."""
    mu = np.linspace(-0.5 * math.pi, 0.5 * math.pi, 2001)
    pdf = np.cos(mu) ** n
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (pdf[1:] + pdf[:-1]) * np.diff(mu))])
    cdf /= cdf[-1]
    cdf.flags.writeable = mu.flags.writeable = False
    return cdf, mu


def spreading_cdf_inverse(u, n):
    """Direction offsets mu (rad) with density ~ cos^n(mu) on |mu| < pi/2 from uniforms u
    (inverse of the tabulated CDF, spreading_table; ITTC cos^2 for n = 2).  n = 0 ->
    long-crested (mu = 0)."""
    u = np.asarray(u, dtype=float)
    if n <= 0.0:
        return np.zeros_like(u)
    return np.interp(u, *spreading_table(float(n)))


# ----------------------------------------------------------------------------------------
# the ship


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


def _spectrum(kind, omega, hs, tp, cfg, positive=False):
    """S(w) of the spectrum ``kind`` (``positive``: every w > 0)."""
    if kind == "bretschneider":
        return _bretschneider(omega, hs, tp) if positive else bretschneider(omega, hs, tp)
    if kind == "jonswap":
        return jonswap(
            omega, hs, tp, cfg["spectrum.jonswap_gamma"], tuple(cfg["spectrum.jonswap_sigma"])
        )
    raise ValueError(f"spectrum must be 'bretschneider' or 'jonswap', got {kind!r}")


@functools.lru_cache(maxsize=64)
def _band_edges(lo, hi, n):
    """np.linspace(lo, hi, n), once per band (a sea state's bands are the same every seed);
    read-only."""
    edges = np.linspace(lo, hi, n)
    edges.flags.writeable = False
    return edges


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
    edges = _band_edges(lo * wp, hi * wp, n + 1)
    dw = edges[1] - edges[0]
    u = rng.random(3 * n)  # (the three draws of n in one: the same numbers)
    omega = edges[:-1] + u[:n] * dw
    phase = u[n : 2 * n] * 2.0 * math.pi
    mu = spreading_cdf_inverse(u[2 * n :], s)
    amp = np.sqrt(2.0 * _spectrum(spectrum, omega, hs, tp, cfg, positive=True) * dw)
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


_PRODUCT = 2**19  # multiply-adds of a product OpenBLAS runs on one thread: below it


def _on_grid(t, grid):
    """Whether ``grid`` asks for the grid form and t (float array) is one: 1-D, more than two
    times, evenly spaced (else ValueError)."""
    if not (grid and t.ndim == 1 and len(t) > 2):
        return False
    d = np.diff(t)
    if np.ptp(d) > 1e-9 * abs(d[0]) + 1e-12:
        raise ValueError("a grid of times is evenly spaced")
    return True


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
        self.wave_from = float(wave_from) % (2.0 * math.pi)  # (numpy's mod: the same bits)
        self.sea = make_seaway(
            hs, tp, self.wave_from, seed, spectrum, components, spreading_exponent, cfg
        )
        self.spot_lever = np.asarray(cfg["deck.spot"] if spot is None else spot, dtype=float)
        if self.spot_lever.shape != (3,) or not np.all(np.isfinite(self.spot_lever)):
            raise ValueError("spot lever arm must be 3 finite numbers (m, body FRD)")
        self.position0 = np.asarray(position, dtype=float)
        sea = self.sea
        # the relative travel directions beta, encounter frequencies w_e, complex amplitudes
        # A = X a (X = rao(sea.omega, beta)) and the matrix M of the motions, their rates and
        # accelerations (MOTION.N, 2N): ship_kernels.ship_matrices; the direct form's
        # products take M0, M1, M2 (6, 2N) each, the grid's one of M (_grid_motions)
        K = len(sea.omega)
        self.beta, self.omega_e = np.empty(K), np.empty(K)
        A = np.empty((len(DOF), K), dtype=complex)
        self._M = M = np.empty((MOTION.N, 2 * K))
        ship_matrices(
            sea.omega, sea.k, sea.chi, sea.amplitude, self.heading, self.speed,
            *cfg.rao_parameters(), self.beta, self.omega_e, A, M,
        )  # fmt: skip
        self._M0, self._M1, self._M2 = (M[MOTION.slice(n)] for n in ("eta", "rate", "accel"))
        self._MT = M.T  # (2N, 18): the grid's product
        # phase at the c.g.'s mean position: eps - k (n0 cos chi + e0 sin chi) (eps itself, a
        # copy, at the origin: the same bits)
        if self.position0[0] == 0.0 and self.position0[1] == 0.0:
            self.phase_e = sea.phase.copy()
        else:
            self.phase_e = sea.phase - sea.k * (
                self.position0[0] * np.cos(sea.chi) + self.position0[1] * np.sin(sea.chi)
            )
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
        w = np.asarray(omega, dtype=float)
        b = np.asarray(beta, dtype=float)
        cb, sb = np.cos(b), np.sin(b)
        k, cb, sb, we = np.broadcast_arrays(w * w / G, cb, sb, _encounter(w, self.speed, cb))
        flat = (np.array(a, dtype=float).reshape(-1) for a in (k, cb, sb, we))  # (copies)
        return self._rao(*flat).reshape((len(DOF),) + k.shape)

    def _rao(self, k, cb, sb, we):
        """rao's (6, n) from k, cos(beta), sin(beta) and w_e (n each, contiguous; the
        constructor has them already): ship_kernels.rao_rows."""
        X = np.empty((len(DOF), len(k)), dtype=complex)
        rao_rows(k, cb, sb, we, *self.config.rao_parameters(), X)
        return X

    # -- motions -------------------------------------------------------------------------
    def _basis(self, t, grid=False):
        """(cos, sin) of every component's encounter phase at t, (..., 2K).  ``grid``: t is
        an evenly spaced 1-D array (a chunk of control times), and the phasors e^(i theta)
        are taken exactly at t[0] and for one step, the rest by repeated rotation (compiled:
        ship_kernels.grid_basis): within a few n eps of the direct values for n times
        (test_ship), where the direct form costs a chunk of 51 times 52,000 sines and cosines
        (rl/tasks.py)."""
        t = np.asarray(t, dtype=float)
        if _on_grid(t, grid):
            B = np.empty((len(t), 2 * len(self.omega_e)))
            grid_basis(float(t[0]), float(t[1] - t[0]), self.omega_e, self.phase_e, B)
            return B
        th = t[..., None] * self.omega_e + self.phase_e
        c, s = np.cos(th), np.sin(th)
        return np.concatenate([c, s], axis=-1)

    def motions(self, t, grid=False):
        """(eta, eta_dot, eta_ddot): the six motions (surge, sway, heave [m], roll, pitch,
        yaw [rad]) about the mean track and their derivatives, shape (..., 6) (``grid``:
        _basis', the three in one product, _grid_motions)."""
        t = np.asarray(t, dtype=float)
        if _on_grid(t, grid):
            Y = self._grid_motions(t)
            return tuple(Y[:, MOTION.slice(name)] for name in ("eta", "rate", "accel"))
        b = self._basis(t, grid)
        return b @ self._M0.T, b @ self._M1.T, b @ self._M2.T

    def _grid_motions(self, t):
        """The motions on a grid of times (_on_grid), (T, MOTION.N): the basis times the
        stacked (M0, M1, M2), in blocks of rows of fewer than 2^19 multiply-adds each:
        OpenBLAS spreads a larger product over threads (its threshold), and one of
        51 x 18 x 1024 took 1-4 times as long on these two busy cores as two blocks of rows
        (90 us), its threads spinning on beside the batch's own: the rl landing task at
        N = 1,024 made 9,400-9,600 env-steps/s with it, 14,000-14,700 with the blocks."""
        B = self._basis(t, True)
        Y = np.empty((len(t), MOTION.N))
        rows = max(1, (_PRODUCT - 1) // (MOTION.N * B.shape[1]))
        for a in range(0, len(t), rows):
            np.matmul(B[a : a + rows], self._MT, out=Y[a : a + rows])
        return Y

    def wave_elevation(self, t):
        """Wave elevation (m, up) at the c.g.'s mean position moving with the ship."""
        th = np.asarray(t, dtype=float)[..., None] * self.omega_e + self.phase_e
        return np.cos(th) @ self.sea.amplitude

    def state(self, t, lever=(0.0, 0.0, 0.0), grid=False) -> DeckState:
        """DeckState of the ship-fixed point ``lever`` (body FRD from the c.g., m) at t
        (``grid``: t evenly spaced, _basis')."""
        t = np.asarray(t, dtype=float)
        if _on_grid(t, grid):
            t = t.copy()  # (contiguous and writable: the kernels' one signature)
            Bd = np.empty((len(t), BODY.N))
            body_rows(
                t,
                self._grid_motions(t),
                self._cg_height,
                self.position0[0],
                self.position0[1],
                self.speed,
                self.heading,
                Bd,
            )
            return kinematics_rows(t, Bd, lever)
        eta, etad, etadd = self.motions(t, grid)
        if t.ndim == 0:
            return self._state_scalar(t, eta, etad, etadd, lever)
        mean = np.concatenate([self.position0, [-self._cg_height]]) + t[..., None] * self._track
        base_pos = mean + eta[..., :3] @ self._Rpsi.T
        base_vel = self._track + etad[..., :3] @ self._Rpsi.T
        base_acc = etadd[..., :3] @ self._Rpsi.T
        e = eta[..., 3:].copy()
        e[..., 2] += self.heading
        return kinematics(t, base_pos, base_vel, base_acc, e, etad[..., 3:], etadd[..., 3:], lever)

    def _state_scalar(self, t, eta, etad, etadd, lever):
        """state() at one time t: the grid form's compiled rows (ship_kernels.body_rows,
        deck_state.kinematics_rows) for a single row, their fields that row."""
        Y = np.empty((1, MOTION.N))
        for name, v in zip(("eta", "rate", "accel"), (eta, etad, etadd)):
            Y[0, MOTION.slice(name)] = v
        Bd = np.empty((1, BODY.N))
        body_rows(
            t.reshape(1), Y, self._cg_height, self.position0[0], self.position0[1],
            self.speed, self.heading, Bd,
        )  # fmt: skip
        rows = kinematics_rows(t, Bd, lever)
        return DeckState(t=t, **{k: v[0] for k, v in vars(rows).items() if k != "t"})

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
