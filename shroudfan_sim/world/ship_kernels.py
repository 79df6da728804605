"""The ship's compiled kernels (model.jit: numba, or the same scalar Python without it): the
RAOs of the seaway's components and the matrices of their motions (world.ship.Ship's
constructor: one call instead of some eighty numpy operations on 512 components), the
phasors on a grid of times and the c.g.'s motion rows (Ship.spot(t, grid=True)).

The RAO kernel does the numpy expressions' arithmetic in their order, complex products as
numpy forms them ((a_r b_r - a_i b_i, a_r b_i + a_i b_r), a real factor as (b, 0)) and its
complex division (Smith's), so the constructor gives the numpy form's bits (test_ship: the
sines, cosines, exponentials and powers are the C library's in both).
"""

from __future__ import annotations

import math

import numpy as np

from ..model.atmosphere import G0 as G  # m/s^2, standard gravity
from ..model.jit import njit, njit_inline
from ..model.slots import Layout, group
from .deck_state import BODY

DOF = ("surge", "sway", "heave", "roll", "pitch", "yaw")
_UNITS = ("m", "m", "m", "rad", "rad", "rad")
# the six motions about the mean track (heave down) and their first two derivatives: the
# rows of the motion matrix (Ship), the columns of the grid's product
MOTION = Layout(
    "ship motion",
    [
        group("eta", _UNITS, DOF, "surge, sway, heave (down), roll, pitch, yaw"),
        group("rate", tuple(u + "/s" for u in _UNITS), DOF, "their time derivatives"),
        group("accel", tuple(u + "/s^2" for u in _UNITS), DOF, "their second derivatives"),
    ],
)
# the RAO kernel's parameters (config/ship.yaml), in this order
RAO_PARAMETERS = (
    "hull.length",
    "hull.beam",
    "hull.draft",
    "motion.heave_period",
    "motion.heave_damping",
    "motion.roll_period",
    "motion.roll_damping",
    "motion.pitch_period",
    "motion.pitch_damping",
    "motion.roll_wave_slope_factor",
)
_ETA, _RATE, _ACCEL = (MOTION.spans[n][0] for n in ("eta", "rate", "accel"))
_SURGE, _SWAY, _HEAVE, _ROLL, _PITCH, _YAW = range(len(DOF))  # within each group of MOTION
_BPOS, _BVEL, _BACC, _BE, _BED, _BEDD = (BODY.spans[f.name][0] for f in BODY.fields)


@njit_inline
def _cmul(ar, ai, br, bi):
    """(a_r + i a_i)(b_r + i b_i) as numpy forms it."""
    return ar * br - ai * bi, ar * bi + ai * br


@njit_inline
def _cdiv(ar, ai, br, bi):
    """(a_r + i a_i) / (b_r + i b_i) as numpy forms it (Smith's algorithm)."""
    if abs(br) >= abs(bi):
        if abs(br) == 0.0 and abs(bi) == 0.0:
            return ar / abs(br), ai / abs(br)
        rat = bi / br
        scl = 1.0 / (br + bi * rat)
        return (ar + ai * rat) * scl, (ai - ar * rat) * scl
    rat = br / bi
    scl = 1.0 / (bi + br * rat)
    return (ar * rat + ai) * scl, (ai * rat - ar) * scl


@njit_inline
def _sinc(x):
    """sin(x)/x as numpy's sinc(x / pi) forms it (pi (x / pi), the double's epsilon for 0)."""
    y = math.pi * (x / math.pi)
    if y == 0.0:
        y = 2.220446049250313e-16
    return math.sin(y) / y


@njit_inline
def _moment_factor(x):
    """3 (sin x - x cos x) / x^3: the first moment of cos(k x) over a rectangle, normalised by
    its second moment of area (-> 1 as x -> 0); the length-averaged wave slope."""
    if abs(x) < 1e-3:
        return 1.0 - x * x / 10.0
    return 3.0 * (math.sin(x) - x * math.cos(x)) / math.pow(x, 3.0)


@njit_inline
def _second_order(we, period, zeta):
    """H(w_e) = w_n^2 / (w_n^2 - w_e^2 + 2 i zeta w_n w_e): a restored mode driven at the
    encounter frequency (Lewis PNA vol. III ch. 8).  Evaluated at the signed w_e it is the
    conjugate for negative w_e, as a real system must be."""
    wn = 2.0 * math.pi / period
    cr, ci = _cmul(0.0, 2.0, zeta, 0.0)  # 2i zeta w_n w_e
    cr, ci = _cmul(cr, ci, wn, 0.0)
    cr, ci = _cmul(cr, ci, we, 0.0)
    return _cdiv(wn * wn, 0.0, wn * wn - we * we + cr, 0.0 + ci)


@njit_inline
def _rao_one(ki, c, s, w, par, gains):
    """Ship.rao's six values (surge, sway, heave, roll, pitch, yaw; complex) of one component:
    wave number ki, cos and sin of the relative travel direction beta, encounter frequency w;
    ``par`` the RAO_PARAMETERS' values, ``gains`` surge_gain (-i), sway_gain (-i) as (re, im)
    each, then yaw_gain (-1).  The equations of Ship.rao's docstring (Lewis PNA vol. III
    ch. 8; Jensen, Mansour & Olsen 2004)."""
    uL, uB = 0.5 * ki * par[0] * c, 0.5 * ki * par[1] * s
    sL, sB = _sinc(uL), _sinc(uB)
    mL, mB = _moment_factor(uL), _moment_factor(uB)
    att = math.exp(-ki * par[2])
    h3 = _second_order(w, par[3], par[4])
    h4 = _second_order(w, par[5], par[6])
    h5 = _second_order(w, par[7], par[8])
    mean_elev = sL * sB * att
    r, m = _cmul(gains[0], gains[1], c, 0.0)  # surge: gain (-i) cos(beta) mean elevation
    surge = complex(*_cmul(r, m, mean_elev, 0.0))
    r, m = _cmul(gains[2], gains[3], s, 0.0)  # sway: gain (-i) sin(beta) mean elevation
    sway = complex(*_cmul(r, m, mean_elev, 0.0))
    heave = complex(*_cmul(-mean_elev, 0.0, h3[0], h3[1]))
    # roll: i k sin(beta) M(u_B) sinc(u_L) r H4
    r, m = _cmul(0.0, 1.0, ki, 0.0)
    r, m = _cmul(r, m, s, 0.0)
    for f in (mB, sL, par[9]):
        r, m = _cmul(r, m, f, 0.0)
    roll = complex(*_cmul(r, m, h4[0], h4[1]))
    # pitch: -i k cos(beta) M(u_L) sinc(u_B) exp(-k T) H5
    r, m = _cmul(-0.0, -1.0, ki, 0.0)  # (-1j is (-0, -1))
    r, m = _cmul(r, m, c, 0.0)
    for f in (mL, sB, att):
        r, m = _cmul(r, m, f, 0.0)
    pitch = complex(*_cmul(r, m, h5[0], h5[1]))
    yaw = complex(gains[4] * ki * s * c * mL * sB * att, 0.0)
    return surge, sway, heave, roll, pitch, yaw


@njit
def rao_rows(k, cb, sb, we, par, gains, X):
    """Ship.rao's six rows into X (6, n) complex from the wave numbers k, cos and sin of the
    relative travel direction beta and the encounter frequencies w_e (n each): _rao_one."""
    for i in range(k.shape[0]):
        x = _rao_one(k[i], cb[i], sb[i], we[i], par, gains)
        for d in range(6):
            X[d, i] = x[d]


@njit
def ship_matrices(omega, k, chi, amp, heading, speed, par, gains, beta, we, A, M):
    """The constructor's arrays of the components (n each): the relative travel directions
    beta = chi - heading (mod 2 pi), the encounter frequencies w_e = w - w^2 U cos(beta) / g
    (world.ship.encounter_frequency: Lewis PNA vol. III ch. 8, Fossen 2011 eq. 8.70), the
    complex amplitudes A = X a (6, n) of the RAOs X (_rao_one) and the motion matrix M
    (MOTION.N, 2n): eta_j(t) = Re sum A_jk exp(i th_k) = sum Re(A) cos th - Im(A) sin th
    (th = w_e t + eps), so M's eta rows are (Re A | -Im A), its rates' (-Im A w_e | -Re A w_e)
    and its accelerations' (-Re A w_e^2 | Im A w_e^2)."""
    n = omega.shape[0]
    for i in range(n):
        b = (chi[i] - heading) % (2.0 * math.pi)  # (fmod, then the divisor's sign: numpy's mod)
        c, s = math.cos(b), math.sin(b)
        wi = omega[i]
        w = wi - wi * wi * speed * c / G
        beta[i], we[i] = b, w
        x = _rao_one(k[i], c, s, w, par, gains)
        for d in range(6):
            ar, ai = _cmul(x[d].real, x[d].imag, amp[i], 0.0)
            A[d, i] = complex(ar, ai)
            M[_ETA + d, i], M[_ETA + d, n + i] = ar, -ai
            M[_RATE + d, i], M[_RATE + d, n + i] = -ai * w, -ar * w
            M[_ACCEL + d, i], M[_ACCEL + d, n + i] = -ar * (w * w), ai * (w * w)


@njit
def grid_basis(t0, dt, we, ph, B):
    """Ship._basis on the grid t0 + j dt, j = 0..T-1, into B (T, 2K): the phasor
    z = e^(i (w_e t0 + eps)) of each component and its step s = e^(i w_e dt) exactly, then
    z <- z s (one complex product a step); B[j] = (Re z | Im z)."""
    K = we.shape[0]
    zr, zi, sr, si = np.empty(K), np.empty(K), np.empty(K), np.empty(K)
    for k in range(K):
        th = t0 * we[k] + ph[k]
        zr[k], zi[k] = math.cos(th), math.sin(th)
        a = dt * we[k]
        sr[k], si[k] = math.cos(a), math.sin(a)
    for j in range(B.shape[0]):
        row = B[j]
        for k in range(K):
            a, b = zr[k], zi[k]
            row[k], row[K + k] = a, b
            zr[k], zi[k] = a * sr[k] - b * si[k], a * si[k] + b * sr[k]


@njit
def body_rows(t, Y, cg_height, n0, e0, U, psi, Bd):
    """The c.g.'s motion rows (deck_state.BODY) at the times t from the motion rows Y
    (T, MOTION.N): the mean track plus the surge, sway, heave rotated by the heading psi;
    roll, pitch, psi + yaw; a row at a time (Ship.state's grid form and its single time)."""
    c, s_ = math.cos(psi), math.sin(psi)
    for j in range(t.shape[0]):
        tf = t[j]
        x, y = Y[j, _ETA + _SURGE], Y[j, _ETA + _SWAY]
        Bd[j, _BPOS] = n0 + U * c * tf + c * x - s_ * y
        Bd[j, _BPOS + 1] = e0 + U * s_ * tf + s_ * x + c * y
        Bd[j, _BPOS + 2] = -cg_height + Y[j, _ETA + _HEAVE]
        x, y = Y[j, _RATE + _SURGE], Y[j, _RATE + _SWAY]
        Bd[j, _BVEL] = U * c + c * x - s_ * y
        Bd[j, _BVEL + 1] = U * s_ + s_ * x + c * y
        Bd[j, _BVEL + 2] = Y[j, _RATE + _HEAVE]
        x, y = Y[j, _ACCEL + _SURGE], Y[j, _ACCEL + _SWAY]
        Bd[j, _BACC] = c * x - s_ * y
        Bd[j, _BACC + 1] = s_ * x + c * y
        Bd[j, _BACC + 2] = Y[j, _ACCEL + _HEAVE]
        for g, b in ((_ETA, _BE), (_RATE, _BED), (_ACCEL, _BEDD)):
            Bd[j, b] = Y[j, g + _ROLL]
            Bd[j, b + 1] = Y[j, g + _PITCH]
            Bd[j, b + 2] = Y[j, g + _YAW]
        Bd[j, _BE + 2] = Bd[j, _BE + 2] + psi
