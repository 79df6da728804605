"""The winds of a batch of vehicles advanced together: ``WindBatch(winds).sample(E, X, t,
rows)`` sets the wind rows of E for the vehicles ``rows`` in one compiled call per control
step, where engine.sample_wind calls ``Wind.velocity`` once per vehicle.

Same arithmetic, bit for bit (test/test_wind_batch.py): the kernel repeats wind.Wind.velocity
operation by operation -- the mean profile (log law with the Charnock roughness, power law,
uniform), the MIL-F-8785C low-altitude intensities and scale lengths, the exact Dryden
transitions with the same reuse of the transition while the step is unchanged (relative
change <= 1e-9), the 1-cosine gusts and the built-in hangar air-wake (airwake.HangarWake
with its Dryden stream) -- on arrays of the vehicles' turbulence states, each vehicle's own
normal stream (its PCG64 generators, drawn in blocks: the same numbers one draw at a time
gives).  Two things are matched deliberately: libm's pow for the powers Python takes with
``**`` (numpy squares with a multiply, pow rounds its own way), passed as run-time exponents
so the compiler keeps the call; and the order of the 3x3 matrix-vector products of numpy's
OpenBLAS (a C-ordered matrix: y_i = fma(a_i2, x_2, fma(a_i0, x_0, a_i1 x_1)); its transpose:
the plain sum), which ``blas_order_matches`` checks on this machine.

Winds the kernel does not cover (von Karman turbulence, a gridded air-wake) are sampled by
their own ``velocity`` call, as before.  The batch owns its winds' turbulence from its
construction: the Wind objects are not advanced by it.
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np

from ..model.frames import quat_to_dcm_batch
from ..model.jit import ENABLED, njit
from ..model.slots import ENV, STATE
from . import wind as windmod
from .airwake import HangarWake

_POS, _VEL, _QUAT, _WIND = (
    STATE.slice("position"),
    STATE.slice("velocity"),
    STATE.slice("quat"),
    ENV.slice("wind"),
)
_S3 = math.sqrt(3.0)
STEP_NORMALS = 5  # normals a Dryden advance draws (u: 1, v: 2, w: 2)
BLOCK = 256 * STEP_NORMALS  # normals drawn at a time into a vehicle's buffer


class C(IntEnum):
    """The columns of a vehicle's constants (WindBatch.const)."""

    profile = 0  # 0 uniform (or calm), 1 power, 2 log
    speed_ref = 1
    z_ref = 2
    exponent = 3
    u_star = 4
    kappa = 5
    z0 = 6
    unit_n = 7
    unit_e = 8
    unit_d = 9
    turbulence = 10  # 1: Dryden
    w20 = 11
    intensity = 12
    min_airspeed = 13
    min_height = 14
    origin_altitude = 15
    wake = 16  # 1: the built-in wake (0: none or faded out, its perturbation zero)
    wake_scale = 17  # Lw
    wake_speed = 18  # U = |vrel| horizontal
    vrel_x = 19
    vrel_y = 20
    tan_alpha = 21  # tan of the relative direction clamped to +-1.0472
    fade = 22  # cos(alpha)^2
    xh = 23
    H = 24
    z_deck = 25
    b = 26
    Lr = 27
    D0 = 28
    Lrec = 29
    W0 = 30
    TI = 31
    spread = 32
    delta0 = 33
    edge = 34
    track_n = 35  # the ship's mean track at t = 0 (NED)
    track_e = 36
    track_d = 37
    vship_n = 38
    vship_e = 39
    vship_d = 40


N_CONST = len(C)


class S(IntEnum):
    """The columns of a vehicle's turbulence state (WindBatch.state): the wind's Dryden
    stream (u, then v and w as (x1, x2)), then the wake's."""

    xu = 0
    v1 = 1
    v2 = 2
    w1 = 3
    w2 = 4
    wake_xu = 5
    wake_v1 = 6
    wake_v2 = 7
    wake_w1 = 8
    wake_w2 = 9


# the powers Python's ** takes (libm pow), as run-time arguments of the kernel
POWERS = np.array([0.4, 1.2, 2.0, 3.0, 1.0])
_TAYLOR = np.array(windmod.TAYLOR)  # (3, 10): the series of wind._int_e2t_all


def _fma_impl():
    """fma(a, b, c) compiled to the hardware instruction (llvm.fma): numba has no fma."""
    from numba.core import types
    from numba.extending import intrinsic

    @intrinsic
    def fma(typingctx, a, b, c):
        sig = types.float64(types.float64, types.float64, types.float64)

        def codegen(context, builder, signature, args):
            return builder.fma(*args)

        return sig, codegen

    return fma


if ENABLED:
    _fma = _fma_impl()
else:  # pragma: no cover - SHROUDFAN_NO_JIT=1: math.fma (Python 3.13) or a rounded sum
    _fma = getattr(math, "fma", lambda a, b, c: a * b + c)


@njit
def _mv(M, x0, x1, x2, i):
    """(M @ x)[i] of a C-ordered 3x3 M as OpenBLAS's dgemv computes it."""
    return _fma(M[i, 2], x2, _fma(M[i, 0], x0, M[i, 1] * x1))


@njit
def _mvt(M, x0, x1, x2, i):
    """(M.T @ x)[i] as numpy computes it (a transposed view: the plain sum)."""
    return (M[0, i] * x0 + M[1, i] * x1) + M[2, i] * x2


@njit
def _pymax(a, b):
    return b if b > a else a  # Python's max(a, b)


@njit
def _pymin(a, b):
    return b if b < a else a  # Python's min(a, b)


@njit
def _transition(d, pw, taylor, res):
    """wind._dryden_transition(d) into res (e^-d, l11, l21, l22)."""
    if d >= 0.05:
        E = math.exp(-2.0 * d)
        q11 = 0.25 - E * (0.5 * d * d + 0.5 * d + 0.25)
        E = math.exp(-2.0 * d)
        q12 = 0.25 * (1.0 - E * (1.0 + 2.0 * d))
        q22 = 0.5 * (1.0 - math.exp(-2.0 * d))
    else:
        a0 = a1 = a2 = 0.0
        for j in range(taylor.shape[1]):
            a0 = a0 * d + taylor[0, j]
            a1 = a1 * d + taylor[1, j]
            a2 = a2 * d + taylor[2, j]
        q11, q12, q22 = a2 * d ** pw[3], a1 * d ** pw[2], a0 * d ** pw[4]
    l11 = math.sqrt(_pymax(q11, 0.0))
    l21 = q12 / l11 if l11 > 0 else 0.0
    res[0] = math.exp(-d)
    res[1] = l11
    res[2] = l21
    res[3] = math.sqrt(_pymax(q22 - l21 * l21, 0.0))


@njit
def _advance(st, k, dc, tr, ci, du, dv, dw, buf, ptr, pw, taylor):
    """Turbulence.advance((du, dv, dw)) of the Dryden stream at st[k:k + 5] (its transition
    caches dc[ci:ci + 2], tr[ci:ci + 2]; its normals buf from ptr); the new ptr."""
    if du > 0.0:
        a = math.exp(-du)
        st[k] = a * st[k] + math.sqrt(-math.expm1(-2.0 * du)) * buf[ptr]
        ptr += 1
    for c in range(2):
        d = dv if c == 0 else dw
        if d <= 0.0:
            continue
        cc = dc[ci + c]
        if not (cc == cc) or abs(d - cc) > 1e-9 * cc:  # NaN: none cached yet
            dc[ci + c] = d
            _transition(d, pw, taylor, tr[ci + c])
        e, l11, l21, l22 = tr[ci + c, 0], tr[ci + c, 1], tr[ci + c, 2], tr[ci + c, 3]
        j = k + 1 + 2 * c
        x1, x2 = e * (st[j] + d * st[j + 1]), e * st[j + 1]
        n1, n2 = buf[ptr], buf[ptr + 1]
        ptr += 2
        st[j] = x1 + l11 * n1
        st[j + 1] = x2 + l21 * n1 + l22 * n2
    return ptr


@njit
def _unit(st, k, i):
    """Turbulence.unit()[i] of the Dryden stream at st[k:k + 5]."""
    if i == 0:
        return st[k]
    j = k + 2 * i - 1
    return (1.0 - 1.7320508075688772) * st[j] + 1.7320508075688772 * st[j + 1]


@njit
def _wake(t, p, dt, cn, Rt, st, dc, tr, buf, ptr, pw, taylor, wv):
    """Wind._wake (HangarWake._perturbation_point, its Dryden stream) added to wv; the
    new ptr."""
    q = np.empty(3)
    for i in range(3):
        track = cn[C.track_n + i] + t * cn[C.vship_n + i]  # ship.mean_track(t)
        q[i] = p[i] - track
    r0, r1, r2 = (
        _mv(Rt, q[0], q[1], q[2], 0),
        _mv(Rt, q[0], q[1], q[2], 1),
        _mv(Rt, q[0], q[1], q[2], 2),
    )
    dv0 = dv1 = dv2 = sg = 0.0
    xi = (cn[C.xh] - r0) / cn[C.H]
    if cn[C.wake] > 0.0 and not xi < 0.0:
        H, Lr, U = cn[C.H], cn[C.Lr], cn[C.wake_speed]
        zeta = (cn[C.z_deck] - r2) / H
        eta = r1 / H + xi * cn[C.tan_alpha]
        zs = 1.0 - 0.5 * (_pymin(xi, Lr) / Lr) ** pw[2]
        delta = cn[C.delta0] + cn[C.spread] * xi
        F = 0.5 * (1.0 - math.tanh(2.0 * (zeta - zs) / delta))
        S_ = 0.5 * (1.0 + math.tanh(2.0 * (cn[C.b] - abs(eta)) / cn[C.edge]))
        R = 1.0 if xi <= Lr else math.exp(-(xi - Lr) / cn[C.Lrec])
        k = cn[C.fade] * S_
        a = cn[C.D0] * R * F * k
        g = (xi / Lr) * math.exp(1.0 - xi / Lr)
        w = cn[C.W0] * U * g * math.exp(-(((zeta - zs) / (delta + 0.5)) ** pw[2])) * k
        ti = cn[C.TI] * R * _pymax(math.exp(-(((zeta - zs) / delta) ** pw[2])), 0.6 * F) * k
        dv0, dv1, dv2, sg = -a * cn[C.vrel_x], -a * cn[C.vrel_y], w, U * ti
    if dt > 0.0:
        d = _pymax(cn[C.wake_speed], cn[C.min_airspeed]) * dt / cn[C.wake_scale]
        ptr = _advance(st, S.wake_xu, dc, tr, 2, d, d, d, buf, ptr, pw, taylor)
    z0 = dv0 + sg * _unit(st, S.wake_xu, 0)
    z1 = dv1 + sg * _unit(st, S.wake_xu, 1)
    z2 = dv2 + sg * _unit(st, S.wake_xu, 2)
    for i in range(3):
        wv[i] = wv[i] + _mvt(Rt, z0, z1, z2, i)
    return ptr


@njit
def _mean_speed(cn, h):
    """MeanWind.speed_at(h)."""
    if cn[C.profile] == 0.0:
        return cn[C.speed_ref]
    if cn[C.profile] == 1.0:
        return cn[C.speed_ref] * (_pymax(h, 0.0) / cn[C.z_ref]) ** cn[C.exponent]
    return cn[C.u_star] / cn[C.kappa] * math.log(_pymax(h, cn[C.z0]) / cn[C.z0])


@njit
def _gusts(t, gust, amp, n_g, wv):
    """The 1-cosine gusts (Gust.velocity) added to wv; gust rows (start, duration, shape
    0 'full' / 1 'rise')."""
    for g in range(n_g):
        tau = t - gust[g, 0]
        dur = gust[g, 1]
        full = gust[g, 2] == 0.0
        if tau < 0.0 or (full and tau > dur):
            continue
        if full:
            f = 0.5 * (1.0 - math.cos(2.0 * math.pi * tau / dur))
        elif tau <= dur:
            f = 0.5 * (1.0 - math.cos(math.pi * tau / dur))
        else:
            f = 1.0
        for i in range(3):
            wv[i] = wv[i] + f * amp[g, i]


@njit
def _velocity_rows(
    rows,
    ts,
    P,
    Cb,
    V,
    const,
    axes,
    Rt,
    state,
    dcache,
    trans,
    buf,
    ptr,
    t_last,
    gust,
    amp,
    n_gust,
    pw,
    taylor,
    res,
):
    """Wind.velocity(ts[j], P[j], Cb[j] @ V[j]) of the vehicles rows[j] into res[j]."""
    for j in range(rows.size):
        i = rows[j]
        t = ts[j]
        cn, st = const[i], state[i]
        p = P[j]
        v0, v1, v2 = (
            _mv(Cb[j], V[j, 0], V[j, 1], V[j, 2], 0),
            _mv(Cb[j], V[j, 0], V[j, 1], V[j, 2], 1),
            _mv(Cb[j], V[j, 0], V[j, 1], V[j, 2], 2),
        )
        tl = t_last[i]
        dt = 0.0 if not (tl == tl) else t - tl
        t_last[i] = t
        h = cn[C.origin_altitude] - p[2]
        s = _mean_speed(cn, _pymax(h, 0.0))
        wm0, wm1, wm2 = s * cn[C.unit_n], s * cn[C.unit_e], s * cn[C.unit_d]
        wv = res[j]
        wv[0], wv[1], wv[2] = wm0, wm1, wm2
        if cn[C.turbulence] > 0.0:
            h_ft = _pymin(_pymax(h, cn[C.min_height]) / 0.3048, 1000.0)
            d = 0.177 + 0.000823 * h_ft
            sw = 0.1 * cn[C.w20] * cn[C.intensity]
            su = sw / d ** pw[0]
            Lu, Lw = h_ft / d ** pw[1] * 0.3048, h_ft * 0.3048
            dvx, dvy, dvz = v0 - wm0, v1 - wm1, v2 - wm2
            Va = _pymax(math.sqrt(dvx * dvx + dvy * dvy + dvz * dvz), cn[C.min_airspeed])
            if dt > 0.0:
                x = Va * dt
                ptr[i, 0] = _advance(
                    st,
                    S.xu,
                    dcache[i],
                    trans[i],
                    0,
                    x / Lu,
                    x / Lu,
                    x / Lw,
                    buf[i, 0],
                    ptr[i, 0],
                    pw,
                    taylor,
                )
            tv0 = su * st[S.xu]
            tv1 = su * _unit(st, S.xu, 1)
            tv2 = sw * _unit(st, S.xu, 2)
            A = axes[i]
            for k in range(3):
                wv[k] = wv[k] + _mv(A, tv0, tv1, tv2, k)
        _gusts(t, gust[i], amp[i], n_gust[i], wv)
        if cn[C.wake] >= 0.0:
            ptr[i, 1] = _wake(
                t,
                p,
                dt,
                cn,
                Rt[i],
                st,
                dcache[i],
                trans[i],
                buf[i, 1],
                ptr[i, 1],
                pw,
                taylor,
                wv,
            )


def compiled(wind) -> bool:
    """Whether the batch kernel covers this Wind (else its own velocity call is used)."""
    return (wind.turb is None or wind.turb.model == "dryden") and (
        wind.airwake is None or isinstance(wind.airwake, HangarWake)
    )


def _constants(w):
    """A Wind's row of WindBatch.const, its turbulence axes and its wake's Rt."""
    cn = np.zeros(N_CONST)
    m = w.mean
    cn[C.profile] = (
        0.0
        if m.profile == "uniform" or m.speed_ref == 0.0
        else (1.0 if m.profile == "power" else 2.0)
    )
    cn[C.speed_ref], cn[C.z_ref], cn[C.exponent] = m.speed_ref, m.z_ref, m.exponent
    cn[C.u_star], cn[C.kappa], cn[C.z0] = m.u_star, m.kappa, m.z0
    cn[C.unit_n : C.unit_d + 1] = m.unit
    cn[C.turbulence] = 1.0 if w.turb is not None else 0.0
    cn[C.w20], cn[C.intensity] = w.w20, w.intensity_factor
    cn[C.min_airspeed], cn[C.min_height] = w.min_airspeed, w.min_height
    cn[C.origin_altitude] = w.origin_altitude
    axes = w._turb_axes()
    Rt = np.eye(3)
    cn[C.wake] = -1.0  # no wake at all
    if w.airwake is not None:
        Rt, vrel, U, Lw = w._wake_frame()
        aw = w.airwake
        alpha = math.atan2(-vrel[1], -vrel[0])
        # _perturbation_point's early zeros: no relative wind, or beyond max_relative_angle
        live = not (math.hypot(vrel[0], vrel[1]) < 1e-9 or abs(alpha) >= aw.max_angle)
        cn[C.wake] = 1.0 if live else 0.0
        cn[C.wake_scale], cn[C.wake_speed] = Lw, math.hypot(vrel[0], vrel[1])
        cn[C.vrel_x], cn[C.vrel_y] = vrel[0], vrel[1]
        cn[C.tan_alpha] = math.tan(max(min(alpha, 1.0472), -1.0472))
        cn[C.fade] = math.cos(alpha) ** 2
        cn[C.xh], cn[C.H], cn[C.z_deck], cn[C.b] = aw.xh, aw.H, aw.z_deck, aw.b
        cn[C.Lr], cn[C.D0], cn[C.Lrec], cn[C.W0] = aw.Lr, aw.D0, aw.Lrec, aw.W0
        cn[C.TI], cn[C.spread], cn[C.delta0], cn[C.edge] = aw.TI, aw.spread, aw.delta0, aw.edge
        track0, vship = w.ship.mean_track(0.0)
        cn[C.track_n : C.track_d + 1] = track0
        cn[C.vship_n : C.vship_d + 1] = vship
    return cn, axes, Rt


def _dryden_state(turb):
    """A Dryden Turbulence's (xu, x1v, x2v, x1w, x2w), its generator and its drawn-but-unused
    normals."""
    (v1, v2), (w1, w2) = turb.x
    return [turb.xu, v1, v2, w1, w2], turb.rng, list(turb._normals[turb._next :])


class WindBatch:
    """The winds of N vehicles (world.wind.Wind each), sampled together (module docstring)."""

    def __init__(self, winds):
        self.winds = list(winds)
        n = len(self.winds)
        self.kernel = np.array([compiled(w) for w in self.winds], dtype=bool)
        self.const = np.zeros((n, N_CONST))
        self.axes = np.zeros((n, 3, 3))
        self.Rt = np.zeros((n, 3, 3))
        self.state = np.zeros((n, len(S)))
        self.dcache = np.full((n, 4), np.nan)  # the d of the cached transitions
        self.trans = np.zeros((n, 4, 4))
        self.buf = np.zeros((n, 2, BLOCK))
        self.ptr = np.zeros((n, 2), dtype=np.int64)
        self.fill = np.zeros((n, 2), dtype=np.int64)
        self.rngs = [[None, None] for _ in range(n)]
        self.t_last = np.full(n, np.nan)
        g = max([len(w.gusts) for w in self.winds] + [1])
        self.gust = np.zeros((n, g, 3))
        self.amp = np.zeros((n, g, 3))
        self.n_gust = np.zeros(n, dtype=np.int64)
        for i, w in enumerate(self.winds):
            if self.kernel[i]:
                self._load(i, w)

    def set_row(self, i, wind):
        """Vehicle i's wind replaced by ``wind`` (a new episode of a sub-environment: rl/),
        from that wind's present state; a wind the kernel does not cover, or with more gusts
        than the batch has room for, is sampled by its own ``velocity`` call."""
        self.winds[i] = wind
        self.kernel[i] = compiled(wind) and len(wind.gusts) <= self.gust.shape[1]
        self.state[i], self.dcache[i], self.trans[i] = 0.0, np.nan, 0.0
        self.ptr[i], self.fill[i], self.rngs[i] = 0, 0, [None, None]
        self.t_last[i], self.gust[i], self.amp[i], self.n_gust[i] = np.nan, 0.0, 0.0, 0
        if self.kernel[i]:
            self._load(i, wind)

    def _load(self, i, w):
        self.const[i], self.axes[i], self.Rt[i] = _constants(w)
        for k, turb in enumerate((w.turb, w.wake_turb)):
            if turb is None:
                continue
            st, rng, left = _dryden_state(turb)
            self.state[i, 5 * k : 5 * k + 5] = st
            self.rngs[i][k] = rng
            self.buf[i, k, : len(left)] = left
            self.fill[i, k] = len(left)
        if w.t_last is not None:
            self.t_last[i] = w.t_last
        for j, gu in enumerate(w.gusts):
            self.gust[i, j] = (gu.start, gu.duration, 0.0 if gu.shape == "full" else 1.0)
            self.amp[i, j] = gu.amplitude
        self.n_gust[i] = len(w.gusts)

    def _refill(self, rows):
        """At least STEP_NORMALS normals ahead in the buffers of these vehicles."""
        left = self.fill[rows] - self.ptr[rows]
        for i, k in zip(*np.nonzero(left < STEP_NORMALS)):
            i = rows[i]
            rng = self.rngs[i][k]
            if rng is None:
                continue
            p, f = self.ptr[i, k], self.fill[i, k]
            b = self.buf[i, k]
            b[: f - p] = b[p:f]
            b[f - p :] = rng.standard_normal(BLOCK - (f - p))
            self.ptr[i, k], self.fill[i, k] = 0, BLOCK

    def velocity(self, t, rows, position_ned, velocity_body, C_body):
        """(len(rows), 3) wind (NED) at time t (one, or one per vehicle: rl/'s sub-environments
        keep their own clocks) of the vehicles ``rows`` at their positions, with inertial
        velocities C_body @ velocity_body (Wind.velocity of each)."""
        rows = np.asarray(rows, dtype=np.int64)
        ts = np.ascontiguousarray(np.broadcast_to(np.asarray(t, dtype=float), rows.shape))
        tl = self.t_last[rows]
        if np.any(ts < tl - 1e-12):
            j = int(np.argmax(ts < tl - 1e-12))
            raise ValueError(f"wind time went backwards ({ts[j]} < {tl[j]}); call reset()")
        out = np.empty((rows.size, 3))
        k = self.kernel[rows]
        if np.any(k):
            r = rows[k]
            self._refill(r)
            got = np.empty((r.size, 3))
            _velocity_rows(
                r,
                ts[k],
                np.ascontiguousarray(position_ned[k]),
                np.ascontiguousarray(C_body[k]),
                np.ascontiguousarray(velocity_body[k]),
                self.const,
                self.axes,
                self.Rt,
                self.state,
                self.dcache,
                self.trans,
                self.buf,
                self.ptr,
                self.t_last,
                self.gust,
                self.amp,
                self.n_gust,
                POWERS,
                _TAYLOR,
                got,
            )
            out[k] = got
        for j in np.flatnonzero(~k):
            w = self.winds[rows[j]]
            out[j] = w.velocity(float(ts[j]), position_ned[j], C_body[j] @ velocity_body[j])
        return out

    def sample(self, E, X, t, rows):
        """engine.sample_wind(E, X, t, [winds[i] for i in rows]) of the vehicles ``rows``
        (X, E their rows)."""
        Cb = quat_to_dcm_batch(X[:, _QUAT])  # body -> NED
        E[:, _WIND] = self.velocity(t, rows, X[:, _POS], X[:, _VEL], Cb)


def blas_order_matches(trials=64, seed=0) -> bool:
    """Whether numpy's 3x3 matrix-vector products here have the order the kernel repeats
    (_mv, _mvt): then the batch equals Wind.velocity bit for bit (else to rounding)."""
    rng = np.random.default_rng(seed)
    for _ in range(trials):
        M, x = rng.standard_normal((3, 3)), rng.standard_normal(3)
        y, yt = M @ x, M.T @ x
        for i in range(3):
            if y[i] != _mv(M, x[0], x[1], x[2], i) or yt[i] != _mvt(M, x[0], x[1], x[2], i):
                return False
    return True
