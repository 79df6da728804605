"""Conformance of the model to the paper's stated results (`shroudfan-sim conformance`).

One entry per stated result of de Divitiis, *Performance and stability analysis of a
shrouded-fan UAV* (the text of its sections "Validation of the Models" and "Results and
Discussion", Figs. 7-13), plus the physical checks of issue 9 (ground-effect smoothness,
stall, hover derivatives, energy and momentum).  Each entry gives the statement (quoted or
paraphrased) with its location, the quantity, how the model computes it, the model's number
and a verdict: ``holds`` or ``departs``, with the reason.  The criteria are written down
in each check (the paper gives figures, not tables, so "about 8 m/s" is read as 6-10 m/s,
"about 100 N m" as +-20 %, and so on: the tolerance is part of the entry).

The test suite (test/test_conformance.py) turns every holding entry into a test and lists
the departing ones, so a regression, or a departure that starts to hold, fails CI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from ..model import params as prm
from . import reference as ref
from ..model import stability, trim
from ..model.atmosphere import RHO0
from ..model.ground import tau_of
from ..model.hull import hull_loads
from ..model.slots import CONTROLS, EULER_STATE_NAMES, FLAG, OUT
from ..model.vehicle import Vehicle

OI = OUT.I
CI = CONTROLS.I
SPEEDS = np.arange(0.0, 36.0, 1.0)  # m/s, the paper's 0-35 m/s sweeps
HEIGHTS = (0.5, 1.0, 2.0, 3.0, None)  # h/R of Figs. 11 and 13 (None: out of ground effect)
R50_OVERRIDE = "r50_rotor.yaml"  # config/ override: the Yamaha R-50 rotor (Figs. 9b, 10d)
W_I = 15.0  # m/s, hull downwash of the hull-increment comparisons (validate.py)


@dataclass
class Entry:
    id: str
    where: str  # location in the paper (or "issue 9")
    statement: str  # quoted or paraphrased
    quantity: str
    method: str  # how the model computes it
    value: dict = field(default_factory=dict)  # the model's numbers
    holds: bool = False
    reason: str = ""
    source: str = "paper"  # "paper" or "issue 9" (a physical check, not a paper statement)

    @property
    def verdict(self):
        return "holds" if self.holds else "departs"

    def to_dict(self):
        return {
            "id": self.id,
            "where": self.where,
            "statement": self.statement,
            "quantity": self.quantity,
            "method": self.method,
            "value": self.value,
            "verdict": self.verdict,
            "reason": self.reason,
            "source": self.source,
        }


CHECKS = []


def check(id, where, statement, quantity, method, source="paper"):
    """Register a check: fn(ctx) -> (value dict, holds, reason)."""

    def deco(fn):
        CHECKS.append((Entry(id, where, statement, quantity, method, source=source), fn))
        return fn

    return deco


def _key(h):
    return "inf" if h is None else f"{h:g}"


class Context:
    """The vehicles and the (lazily computed, cached) sweeps the checks share."""

    def __init__(self, params=None):
        self.params = params if params is not None else prm.load()
        self.veh = Vehicle(self.params)
        self.free = Vehicle(self.params, shrouded=False)
        self.R = self.params.R
        self.W = self.params.values["mass.weight"]
        self._cache = {}

    def cached(self, key, fn):
        if key not in self._cache:
            self._cache[key] = fn()
        return self._cache[key]

    def sweep(self, h, epsilon=0.0, speeds=SPEEDS):
        return self.cached(
            ("sweep", h, epsilon, len(speeds)),
            lambda: trim.sweep(self.veh, speeds, h_over_r=h, epsilon=epsilon),
        )

    def locus(self, h):
        """Named modes at every speed of the sweep (None where no trim)."""

        def run():
            rows = []
            for t in self.sweep(h):
                if not t.equilibrium_found:
                    rows.append(None)
                    continue
                _, ms = stability.modes(self.veh, t)
                rows.append([(m.name, m.eigenvalue) for m in ms])
            return rows

        return self.cached(("locus", h), run)

    def r50(self):
        def load():
            p = prm.load(self.params.path, override=prm.config_file(R50_OVERRIDE))
            return Vehicle(p, shrouded=False)

        return self.cached("r50", load)


# --- helpers --------------------------------------------------------------------------


def _rotor_pitch_loads(veh, h, theta, collective):
    """Rotor force X, Z (N) and moment M (N m) at V = 0 pitched by theta at h/R = h."""
    x, E = veh.condition(pitch=theta, h_over_r=h)
    o, _ = veh.evaluate(x, [0.0, 0.0, collective, 0.0], E)
    return o[OI.rot_force_X], o[OI.rot_force_Z], o[OI.rot_moment_M], o


def _pitch_slopes(veh, h, collective, d=math.radians(2.0)):
    """d(rotor X)/dtheta (N/rad) and d(rotor M)/dtheta (N m/rad) at theta = 0, V = 0."""
    xp, _, mp, _ = _rotor_pitch_loads(veh, h, d, collective)
    xm, _, mm, _ = _rotor_pitch_loads(veh, h, -d, collective)
    return (xp - xm) / (2 * d), (mp - mm) / (2 * d)


def _hull_increments(veh, h, pitch):
    P = veh.P
    lam = (-math.sin(pitch), 0.0, math.cos(pitch))
    g = hull_loads(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, W_I, *lam, tau_of(h), 0.0, RHO0, P)
    o = hull_loads(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, W_I, *lam, 0.0, 0.0, RHO0, P)
    return g.CX - o.CX, g.CZ - o.CZ, g.Cm - o.Cm


def _modes_at(ctx, h, speed):
    rows = ctx.locus(h)
    i = int(np.argmin(np.abs(SPEEDS - speed)))
    return rows[i]


def _first(rows, name):
    return [ev for n, ev in rows if n == name] if rows else []


def _trim_row(veh, t):
    """The output row (slots.OUT) of a trim (Euler-form state)."""
    (row,), _ = veh.evaluate_euler_batch(t.state[None, :], t.controls[None, :], t.env[None, :])
    return row


def _hover_c(ctx, h=None):
    return ctx.cached(("hover", h), lambda: trim.hover(ctx.veh, h).collective)


def _fine_slope_jump(hs, f):
    """Largest change of slope between neighbouring intervals of a fine sampling, relative
    to the largest slope: O(dh) for a smooth curve, O(1) at a kink."""
    s = np.diff(f) / np.diff(hs)
    return float(np.max(np.abs(np.diff(s))) / max(np.max(np.abs(s)), 1e-12)), s


def _r(x, n=4):
    """Round for the report (None for non-finite)."""
    if x is None:
        return None
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_r(v, n) for v in x]
    if isinstance(x, complex):
        return [_r(x.real, n), _r(x.imag, n)]
    x = float(x)
    if not math.isfinite(x):
        return None
    return float(f"{x:.{n}g}")


# --- validation: hull in ground effect (Fig. 7) ----------------------------------------


@check(
    "fig7a_hull_lift_loss",
    "Validation, Fig. 7a",
    "the hull exhibits a substantial lift reduction that becomes more influent as the "
    "fuselage approaches the ground, qualitatively in good agreement with Refs. 10, 11 "
    "(Wyatt; Levin & Wardwell)",
    "hover lift loss Delta Z / Z_inf of the hull at h/R 1-4",
    "hull increments at V = 0, level (validate.hull_increments), against the single-jet "
    "suckdown correlation (reference.jet_suckdown); holds if the loss grows monotonically as "
    "h/R -> 0 and stays within a factor 2 of the correlation",
)
def _fig7a(ctx):
    v = ctx.params.values
    D, d = v["geometry.overall_diameter"], v["geometry.rotor_diameter"]
    hl = np.array([1.0, 1.5, 2.0, 3.0, 4.0])
    z0 = v["hull.Z0"]
    model = np.array([_hull_increments(ctx.veh, h, 0.0)[1] / z0 for h in hl])
    corr = ref.jet_suckdown(hl * ctx.R / d, math.pi * (D * D - d * d) / 4, math.pi * d * d / 4)
    corr = corr / (0.25 / 1.25)  # per unit hull lift (hull lift = 0.25/1.25 of the total)
    mono = bool(np.all(np.diff(np.abs(model)) < 0))
    ratio = model / corr
    ok = mono and bool(np.all((ratio > 0.5) & (ratio < 2.0)))
    return (
        {"h_over_r": hl.tolist(), "model": _r(model), "correlation": _r(corr)},
        ok,
        "monotone and within a factor 2 of the correlation"
        if ok
        else f"monotone={mono}, model/correlation {_r(ratio, 3)}",
    )


@check(
    "fig7bd_symmetry",
    "Validation, Fig. 7b-d",
    "because of the symmetry around z_B, Delta C_x and Delta C_m are odd functions, while "
    "Delta C_z is an even function of theta",
    "Delta C_x, C_z, C_m of the hull at theta = +-10 deg, h/R = 1",
    "hull increments in hover at +-theta; holds to 1e-9",
)
def _fig7_sym(ctx):
    a = np.array(_hull_increments(ctx.veh, 1.0, math.radians(10)))
    b = np.array(_hull_increments(ctx.veh, 1.0, -math.radians(10)))
    err = [abs(a[0] + b[0]), abs(a[1] - b[1]), abs(a[2] + b[2])]
    ok = max(err) < 1e-9 * (1 + np.max(np.abs(a)))
    return {"plus": _r(a), "minus": _r(b)}, bool(ok), "exact symmetry" if ok else f"{err}"


@check(
    "fig7_hull_cm_slope",
    "Validation, Fig. 7d",
    "C_m exhibits a negative slope whose absolute value increases as h/R approaches zero "
    "(a positive contribution to the stability in ground effect)",
    "d(Delta C_m)/d(theta) of the hull at theta = 0, h/R 3, 2, 1, 0.75, 0.5",
    "central difference of the hull increments in hover; holds if negative at every h/R "
    "and growing in magnitude as h/R decreases",
)
def _fig7_cm(ctx):
    hs = [3.0, 2.0, 1.0, 0.75, 0.5]
    d = math.radians(2)
    s = [
        (_hull_increments(ctx.veh, h, d)[2] - _hull_increments(ctx.veh, h, -d)[2]) / (2 * d)
        for h in hs
    ]
    ok = all(x < 0 for x in s) and all(abs(b) > abs(a) for a, b in zip(s, s[1:]))
    return (
        {"h_over_r": hs, "dCm_dtheta": _r(s)},
        ok,
        ("negative, growing as h/R -> 0" if ok else "not negative and monotone"),
    )


@check(
    "fig7c_hull_cz_theta",
    "Validation, Fig. 7c",
    "Delta C_z presents minor variations with theta but for h/R -> 0",
    "|Delta C_z(20 deg) - Delta C_z(0)| / |Delta C_z(0)| at h/R 1, 2, 3",
    "hull increments in hover; holds if below 20 % at h/R >= 1",
)
def _fig7c(ctx):
    rel = []
    for h in (1.0, 2.0, 3.0):
        z0 = _hull_increments(ctx.veh, h, 0.0)[1]
        z20 = _hull_increments(ctx.veh, h, math.radians(20))[1]
        rel.append(abs(z20 - z0) / max(abs(z0), 1e-12))
    ok = max(rel) < 0.2
    return (
        {"h_over_r": [1, 2, 3], "relative_change": _r(rel)},
        ok,
        ("minor (< 20 %)" if ok else "variation above 20 %"),
    )


@check(
    "fig7e_dcz_dgamma",
    "Validation, Fig. 7e",
    "a negative flight path angle (positive sink rate) produces a negative variation of C_z "
    "(more hull lift); for each curve dC_z/dgamma exhibits its maximum at about k = 1",
    "dC_z/dgamma of the hull at alpha = 90 deg vs k (0.1-3), h/R 0.5, 1, 2",
    "central difference in the sink rate (validate._dcz_dgamma); holds if positive and its "
    "maximum lies in k = 0.6-1.5 at every h/R",
)
def _fig7e(ctx):
    from .validate import _dcz_dgamma

    d = _dcz_dgamma(ctx.veh)
    ks = np.array(d["k"])
    kmax = {h: float(ks[int(np.argmax(d[h]))]) for h in ("0.5", "1", "2")}
    pos = all(min(d[h]) > 0 for h in kmax)
    ok = pos and all(0.6 <= k <= 1.5 for k in kmax.values())
    return (
        {"k_at_max": kmax, "max": {h: _r(max(d[h])) for h in kmax}},
        ok,
        ("positive, maximum near k = 1" if ok else f"positive={pos}, k at max {kmax}"),
    )


# --- validation: rotors (Figs. 8-10) -----------------------------------------------------


def _static_gain(ctx, c, v_axial=0.0):
    return (
        trim.vertical_force(ctx.veh, c, speed_axial=v_axial)[0]
        / trim.vertical_force(ctx.free, c, speed_axial=v_axial)[0]
    )


@check(
    "fig8_static_gain",
    "Validation, Fig. 8",
    "for each collective pitch, at gamma = 0 (static case), the fuselage generates a thrust "
    "gain of about 25 % with respect to the unshrouded rotor",
    "upward force shrouded / free at V = 0, collectives 0.12-0.28 rad",
    "trim.vertical_force of the two vehicles; holds if every ratio is 1.20-1.30",
)
def _fig8_gain(ctx):
    cs = [0.12, 0.16, 0.20, 0.24, 0.28]
    g = [_static_gain(ctx, c) for c in cs]
    ok = all(1.2 <= x <= 1.3 for x in g)
    return {"collective": cs, "ratio": _r(g)}, ok, "1.20-1.30" if ok else "outside 1.20-1.30"


@check(
    "fig8_gain_fades",
    "Validation, Fig. 8",
    "as soon as the advance ratio increases, a more limited thrust gain is observed",
    "thrust gain at axial advance ratio 0.05 against the static gain, collective 0.20 rad",
    "trim.vertical_force in axial climb at 0.05 Omega R; holds if the gain is smaller",
)
def _fig8_fade(ctx):
    OR = ctx.params.omega * ctx.R
    g0 = _static_gain(ctx, 0.2)
    g1 = _static_gain(ctx, 0.2, 0.05 * OR)
    return (
        {"static": _r(g0), "advance_0.05": _r(g1)},
        g1 < g0,
        ("gain fades" if g1 < g0 else "gain does not fade"),
    )


@check(
    "fig8_torque_minor",
    "Validation, Fig. 8",
    "as for the torque coefficient, minor variations are observed (shrouded vs free)",
    "C_Q shrouded / free at V = 0, collectives 0.12-0.28 rad",
    "rotor C_Q of the two vehicles; holds if within +-10 %",
)
def _fig8_cq(ctx):
    cs = [0.12, 0.2, 0.28]
    r = [
        trim.vertical_force(ctx.veh, c)[1][OI.rot_CQ]
        / trim.vertical_force(ctx.free, c)[1][OI.rot_CQ]
        for c in cs
    ]
    ok = all(abs(x - 1) < 0.1 for x in r)
    return {"collective": cs, "ratio": _r(r)}, ok, "within 10 %" if ok else "beyond 10 %"


@check(
    "fig9a_free_rotor",
    "Validation, Fig. 9a",
    "the present results (a single free rotor) are in good agreement with the flight tests "
    "and with Cheeseman & Bennett; the Hayden results overpredict the rotor thrust",
    "T/T_inf at equal power, free rotor, h/R 0.5-3",
    "trim.thrust_ratio_equal_power; holds if within 0.02 of Cheeseman-Bennett and below "
    "Hayden at every h/R <= 1",
)
def _fig9a(ctx):
    hr = np.array([0.5, 0.75, 1.0, 1.5, 2.0, 3.0])
    m = np.array([trim.thrust_ratio_equal_power(ctx.free, h) for h in hr])
    cb = ref.cheeseman_bennett(hr)
    hay = ref.hayden(hr)
    err = float(np.max(np.abs(m - cb)))
    below = bool(np.all(m[hr <= 1] < hay[hr <= 1]))
    ok = err < 0.02 and below
    return (
        {"h_over_r": hr.tolist(), "model": _r(m), "cheeseman_bennett": _r(cb), "hayden": _r(hay)},
        ok,
        f"max error {err:.1e} vs Cheeseman-Bennett" + ("" if below else "; above Hayden"),
    )


def _r50_hover(ctx, h, theta=0.0):
    """Collective, C_Q and lambda_i of the R-50 rotor carrying its weight along the shaft."""
    veh = ctx.r50()
    W = veh.params.values["mass.weight"]

    def f(c):
        x, E = veh.condition(pitch=theta, h_over_r=h)
        return veh.evaluate(x, [0, 0, c, 0], E)[0]

    c = brentq(lambda c: f(c)[OI.rot_thrust] - W, 0.0, 0.45, xtol=1e-10)
    o = f(c)
    return c, o[OI.rot_CQ], o[OI.rot_lambda_i], o


@check(
    "fig9b_r50_inflow",
    "Validation, Fig. 9b",
    "the rotor model applied to the Yamaha R-50 rotor (D = 3.07 m, 850 rpm) gives a "
    "normalised average inflow vs h/R in good agreement with Xin & Prasad (Ref. 12)",
    "average inflow through the disk (the rotor's own lambda_i less the image's g lambda_i) "
    "over its value out of ground effect, R-50 rotor at its hover thrust, h/R 0.5-2",
    "config/r50_rotor.yaml, hover thrust held; Xin & Prasad's points are not in the paper, "
    "so the reference is the image-source inflow ratio 1 - (R/4h)^2 that their level-ground "
    "data follow (Cheeseman-Bennett at constant thrust); holds within 7 % (the paper's "
    "quoted agreement of Fig. 10d)",
)
def _fig9b(ctx):
    hs = [0.5, 0.75, 1.0, 1.5, 2.0]
    lam_inf = _r50_hover(ctx, None)[2]
    m = []
    for h in hs:
        o = _r50_hover(ctx, h)[3]
        m.append(o[OI.rot_lambda_i] * (1.0 - o[OI.rot_image_strength]) / lam_inf)
    cb = ref.cheeseman_bennett_power_ratio(np.array(hs))
    err = float(np.max(np.abs(np.array(m) / cb - 1)))
    ok = err < 0.07
    return (
        {"h_over_r": hs, "model": _r(m), "image_source": _r(cb)},
        ok,
        (f"max relative difference {err:.3f}"),
    )


def _fig10_set(ctx):
    def run():
        c = _hover_c(ctx)
        out = {}
        for name, veh in (("shrouded", ctx.veh), ("free", ctx.free)):
            rows = {}
            for h in (2.0, 1.5, 1.0, 0.75, 0.6, 0.5):
                rows[h] = _pitch_slopes(veh, h, c)
            out[name] = rows
        return c, out

    return ctx.cached("fig10", run)


@check(
    "fig10_symmetry",
    "Validation, Fig. 10a-c",
    "C_ZT is an even function, while C_XT and C_mT are both odd functions of the pitch angle",
    "rotor X, Z, M at theta = +-10 deg, V = 0, h/R = 1 (shrouded)",
    "rotor loads at +-theta at the hover collective; holds to 1e-6 relative",
)
def _fig10_sym(ctx):
    c = _hover_c(ctx)
    a = np.array(_rotor_pitch_loads(ctx.veh, 1.0, math.radians(10), c)[:3])
    b = np.array(_rotor_pitch_loads(ctx.veh, 1.0, -math.radians(10), c)[:3])
    err = max(abs(a[0] + b[0]), abs(a[1] - b[1]), abs(a[2] + b[2])) / np.max(np.abs(a))
    ok = err < 1e-6
    return {"plus": _r(a), "minus": _r(b)}, bool(ok), f"relative asymmetry {err:.1e}"


@check(
    "fig10_czt_minor",
    "Validation, Fig. 10a",
    "the pitch angle produces minor variations on C_ZT",
    "rotor Z at theta = 10 deg over theta = 0, V = 0, h/R 0.5-2 (shrouded and free)",
    "rotor loads at the hover collective; holds if within +-5 %",
)
def _fig10_czt(ctx):
    c = _hover_c(ctx)
    rel = {}
    for name, veh in (("shrouded", ctx.veh), ("free", ctx.free)):
        rel[name] = [
            _rotor_pitch_loads(veh, h, math.radians(10), c)[1]
            / _rotor_pitch_loads(veh, h, 0.0, c)[1]
            - 1
            for h in (0.5, 1.0, 2.0)
        ]
    worst = max(abs(x) for v in rel.values() for x in v)
    ok = worst < 0.05
    return {k: _r(v) for k, v in rel.items()}, ok, f"largest change {worst:.3f}"


@check(
    "fig10_cmt_slope",
    "Validation, Fig. 10c",
    "C_mT exhibits negative slopes whose absolute value increases as h/R tends to zero "
    "(the contribution of the fans to the stability in ground effect)",
    "d(rotor M)/d(theta), N m/rad, V = 0, h/R 2, 1.5, 1, 0.75, 0.6, 0.5, shrouded and free",
    "central difference (+-2 deg) at the shrouded hover collective; holds if negative and "
    "monotonically growing in magnitude for both",
)
def _fig10_cmt(ctx):
    _, s = _fig10_set(ctx)
    val, ok = {}, True
    for name, rows in s.items():
        m = [rows[h][1] for h in rows]
        val[name] = _r(m)
        ok = ok and all(x < 0 for x in m) and all(abs(b) > abs(a) for a, b in zip(m, m[1:]))
    val["h_over_r"] = list(s["shrouded"])
    return val, ok, "negative, monotone" if ok else "not negative and monotone in h/R"


@check(
    "fig10_shroud_slope_reduction",
    "Validation, Fig. 10b-c",
    "the presence of the shroud produces an important slope reduction of both C_XT and "
    "C_mT, caused by the shroud-induced velocity",
    "|dX/dtheta| and |dM/dtheta| of the rotors, shrouded over free, V = 0, h/R 0.5, 1, 2",
    "central differences at the same collective; holds if both ratios are below 0.8 at every h/R",
)
def _fig10_red(ctx):
    _, s = _fig10_set(ctx)
    hs = (0.5, 1.0, 2.0)
    rx = [abs(s["shrouded"][h][0]) / max(abs(s["free"][h][0]), 1e-12) for h in hs]
    rm = [abs(s["shrouded"][h][1]) / max(abs(s["free"][h][1]), 1e-12) for h in hs]
    ok = max(rx + rm) < 0.8
    return (
        {
            "h_over_r": list(hs),
            "CXT_ratio": _r(rx),
            "CmT_ratio": _r(rm),
            "dX_dtheta_shrouded_free_h1": _r([s["shrouded"][1.0][0], s["free"][1.0][0]]),
            "dM_dtheta_shrouded_free_h1": _r([s["shrouded"][1.0][1], s["free"][1.0][1]]),
        },
        ok,
        "reduced" if ok else "the shroud does not reduce the slopes (ratio >= 0.8)",
    )


@check(
    "fig10_czt_increment",
    "Validation, Fig. 10a",
    "the shroud produces a sizable C_ZT increment, in agreement with Fig. 8",
    "upward force shrouded / free at V = 0, theta = 0, hover collective, h/R 0.5, 1, 2",
    "holds if above 1.1 at every h/R",
)
def _fig10_inc(ctx):
    c = _hover_c(ctx)
    r = [
        trim.vertical_force(ctx.veh, c, h)[0] / trim.vertical_force(ctx.free, c, h)[0]
        for h in (0.5, 1.0, 2.0)
    ]
    ok = min(r) > 1.1
    return {"h_over_r": [0.5, 1, 2], "ratio": _r(r)}, ok, "sizable" if ok else "not sizable"


@check(
    "fig10d_r50_attitude",
    "Validation, Fig. 10d",
    "(R-50 rotor) for each h/R, the vehicle attitude tends to reduce the torque coefficient",
    "C_Q of the R-50 rotor at its hover thrust, theta = 0, 5, 10 deg, h/R 0.5-2",
    "config/r50_rotor.yaml, thrust along the shaft held at the weight; holds if C_Q does "
    "not increase with theta at any h/R (1e-6 relative) and decreases at h/R <= 1",
)
def _fig10d(ctx):
    hs = [0.5, 0.75, 1.0, 1.5, 2.0]
    th = [0.0, 5.0, 10.0]
    cq = [[_r50_hover(ctx, h, math.radians(t))[1] for t in th] for h in hs]
    tol = 1e-6
    ok = all(row[1] <= row[0] * (1 + tol) and row[2] <= row[1] * (1 + tol) for row in cq) and all(
        row[2] < row[0] * (1 - 1e-4) for h, row in zip(hs, cq) if h <= 1.0
    )
    return (
        {"h_over_r": hs, "theta_deg": th, "CQ": _r(cq, 5)},
        ok,
        ("attitude reduces C_Q" if ok else "attitude does not reduce C_Q at every h/R"),
    )


@check(
    "fig10d_r50_within_7pc",
    "Validation, Fig. 10d",
    "the maximum difference from Xin & Prasad (Ref. 12) is always less than 7 %",
    "C_Q(h)/C_Q,inf of the R-50 rotor at theta = 0, h/R 0.5-2",
    "Xin & Prasad's points are not in the paper: the reference is the image-source power "
    "ratio 1 - (R/4h)^2 applied to the induced part of C_Q (the profile part unchanged); "
    "holds within 7 %",
)
def _fig10d_7(ctx):
    hs = [0.5, 0.75, 1.0, 1.5, 2.0]
    c_inf, cq_inf, lam_inf, o = _r50_hover(ctx, None)
    ct = o[OI.rot_CT]
    cq_i = ct * lam_inf  # induced torque coefficient (uniform inflow, hover)
    refv = [(cq_inf - cq_i + cq_i * ref.cheeseman_bennett_power_ratio(h)) / cq_inf for h in hs]
    m = [_r50_hover(ctx, h)[1] / cq_inf for h in hs]
    err = float(np.max(np.abs(np.array(m) / np.array(refv) - 1)))
    ok = err < 0.07
    return (
        {"h_over_r": hs, "model": _r(m), "reference": _r(refv)},
        ok,
        (f"max relative difference {err:.3f}"),
    )


@check(
    "fig10e_dynamic_ground_effect",
    "Validation, Fig. 10e",
    "the thrust variation with the sink rate agrees well with the unsteady actuator disk "
    "theory and the vortex-lattice code",
    "Delta T / T vs sink rate at h/R 0.5, 1, 2: model over the distributed actuator disk",
    "validate._dynamic_ge; holds if the mean ratio is within 0.85-1.15 at every h/R",
)
def _fig10e(ctx):
    from .validate import _dynamic_ge

    d = _dynamic_ge(ctx.veh)
    r = {h: d[h]["ratio_model_to_disk"] for h in d}
    ok = all(0.85 <= x <= 1.15 for x in r.values())
    return {"ratio": {h: _r(x) for h, x in r.items()}}, ok, "within 15 %" if ok else "beyond 15 %"


# --- results: trim (Figs. 11, 12) --------------------------------------------------------


def _at(trims, V):
    for t in trims:
        if abs(t.condition.speed - V) < 1e-9:
            return t
    return None


def _series(trims, fn):
    return np.array([fn(t) if t.converged else math.nan for t in trims])


def _trimmed_to(trims):
    """The highest speed up to which every level trim of a sweep from V = 0 converged (-1 if
    not even hover): a shape stated over a speed range needs its trims over that range (an
    envelope cut short must not read as a maximum or a minimum)."""
    v = -1.0
    for t in trims:
        if not t.converged:
            break
        v = t.condition.speed
    return v


@check(
    "fig11a_low_speed_lift",
    "Results, Fig. 11a",
    "due to the suction force of the inlet lip, a sizable nonzero hull lift coefficient is "
    "observed at low velocities",
    "hull C_L at trim, out of ground effect, V = 3, 5, 10 m/s",
    "trim sweep (C_L on 1/2 rho V_f^2 S, V_f^2 = V^2 + w_D^2, Eq. aero_coeff); holds if "
    "C_L(3 m/s) > 0.2 and C_L falls with V",
)
def _fig11a(ctx):
    tr = ctx.sweep(None)
    cl = [_at(tr, v).hull_CL for v in (3.0, 5.0, 10.0)]
    ok = cl[0] > 0.2 and cl[0] > cl[1] > cl[2]
    return {"V": [3, 5, 10], "CL": _r(cl)}, ok, "sizable, falling" if ok else "not as stated"


def _hull_moment_near(ctx, speed, nominal):
    """The trim's hull pitching moment at ``speed`` against ``nominal`` N m, within 20 %."""
    m = abs(_at(ctx.sweep(None), speed).hull_pitch_moment_Nm)
    ok = 0.8 * nominal <= m <= 1.2 * nominal
    return {"moment_Nm": _r(m)}, ok, f"{m:.0f} N m vs about {nominal:.0f}"


@check(
    "fig11b_moment_10",
    "Results, Fig. 11b (Ref. 1)",
    "the hull trim moments at 10 and 20 m/s are about 100 and 180 N m (Ref. 1)",
    "hull pitching moment at trim, out of ground effect, V = 10 m/s",
    "trim sweep; holds within +-20 % of 100 N m",
)
def _fig11b10(ctx):
    return _hull_moment_near(ctx, 10.0, 100.0)


@check(
    "fig11b_moment_20",
    "Results, Fig. 11b (Ref. 1)",
    "the hull trim moments at 10 and 20 m/s are about 100 and 180 N m (Ref. 1)",
    "hull pitching moment at trim, out of ground effect, V = 20 m/s",
    "trim sweep; holds within +-20 % of 180 N m",
)
def _fig11b20(ctx):
    return _hull_moment_near(ctx, 20.0, 180.0)


@check(
    "fig11b_moment_rising",
    "Results, Fig. 11b (Ref. 1)",
    "the trim moment is a rising function of the forward speed in 0-30 m/s (Ref. 1)",
    "hull pitching moment at trim, out of ground effect, V = 0-30 m/s",
    "trim sweep; holds if non-decreasing (1 N m tolerance) where trims exist",
)
def _fig11b_rise(ctx):
    tr = ctx.sweep(None)
    m = np.abs(_series(tr[:31], lambda t: t.hull_pitch_moment_Nm))
    end = _trimmed_to(tr[:31])
    good = m[np.isfinite(m)]
    vpk = float(SPEEDS[int(np.nanargmax(m))])
    val = {"moment_Nm": _r(m.tolist(), 3), "peak_at_mps": vpk, "trimmed_to_mps": end}
    if end < 30.0:
        return val, False, f"no level trim beyond {end:g} m/s"
    ok = bool(np.all(np.diff(good) > -1.0))
    return val, ok, ("rising" if ok else f"peaks at {vpk:g} m/s and falls")


@check(
    "fig11c_collective_flat",
    "Results, Fig. 11c",
    "for each h/R, delta_C remains practically constant until about 20 m/s, over which it "
    "becomes a rising function of V",
    "delta_C at trim, V = 0-20 and 20-30 m/s, h/R 1, 2, 3, inf",
    "trim sweeps; holds if its range over 0-20 m/s is below 0.035 rad (2 deg) and "
    "delta_C(30) > delta_C(20)",
)
def _fig11c(ctx):
    val, ok = {}, True
    for h in (1.0, 2.0, 3.0, None):
        dc = _series(ctx.sweep(h), lambda t: t.controls[CI.collective])
        lo = dc[:21][np.isfinite(dc[:21])]
        rng = float(lo.max() - lo.min())
        rise = dc[30] - dc[20] if np.isfinite(dc[30]) else math.nan
        val[_key(h)] = {"range_0_20": _r(rng), "rise_20_30": _r(rise)}
        ok = ok and rng < 0.035 and (not np.isfinite(rise) or rise > 0)
    return val, ok, "flat then rising" if ok else "not flat to 20 m/s, or not rising"


@check(
    "fig11d_cyclic_min_20",
    "Results, Fig. 11d",
    "for h/R = 2, 3, delta_B diminishes until 20 m/s, where it reaches its minimum; at "
    "higher velocities it rises with V",
    "speed of the minimum of delta_B, h/R 2 and 3",
    "trim sweeps; holds if the minimum lies in 15-25 m/s",
)
def _fig11d(ctx):
    vmin, end = {}, {}
    for h in (2.0, 3.0):
        tr = ctx.sweep(h)
        db = _series(tr, lambda t: t.controls[CI.longitudinal_cyclic])
        vmin[_key(h)] = float(SPEEDS[int(np.nanargmin(db))])
        end[_key(h)] = _trimmed_to(tr)
    # a minimum, not the end of the trims: delta_B seen rising at least 5 m/s beyond it
    ok = all(15 <= v <= 25 and end[k] >= v + 5.0 for k, v in vmin.items())
    return {"V_min_mps": vmin, "trimmed_to_mps": end}, ok, f"minimum at {vmin}, trims to {end}"


@check(
    "fig11d_cyclic_h1_decreasing",
    "Results, Fig. 11d",
    "at h/R = 1, delta_B is a decreasing function of V in the entire speed range",
    "delta_B at trim, h/R = 1",
    "trim sweep; holds if non-increasing (1e-3 rad tolerance) over the feasible trims",
)
def _fig11d1(ctx):
    db = _series(ctx.sweep(1.0), lambda t: t.controls[CI.longitudinal_cyclic])
    g = db[np.isfinite(db)]
    ok = bool(np.all(np.diff(g) < 1e-3))
    return {"delta_B": _r(g.tolist(), 3)}, ok, "decreasing" if ok else "not monotone"


@check(
    "fig11ef_lateral_small",
    "Results, Fig. 11e-f",
    "for delta_A and delta_P quite small variations are obtained, but for h/R < 1",
    "max |delta_A|, |delta_P| at trim, h/R 1, 2, 3, inf, 0-35 m/s",
    "trim sweeps; holds if below 0.03 rad",
)
def _fig11ef(ctx):
    val = {}
    for h in (1.0, 2.0, 3.0, None):
        tr = [t for t in ctx.sweep(h) if t.converged]
        val[_key(h)] = _r(
            max(
                max(
                    abs(t.controls[CI.lateral_cyclic]), abs(t.controls[CI.differential_collective])
                )
                for t in tr
            )
        )
    ok = max(val.values()) < 0.03
    return val, ok, "small" if ok else "not small"


@check(
    "fig11_h1_envelope_end",
    "Results, Fig. 11 (discussion)",
    "at h/R = 1 the peripheral parts of the airframe can touch the ground: the curves are "
    "broken at a flight speed less than 24 m/s, where theta ~ 35 deg",
    "last feasible speed of the h/R = 1 sweep, its pitch and the reason the next fails",
    "trim sweep (1 m/s steps); holds if the last feasible speed is 20-24 m/s, |theta| there "
    "is 30-40 deg and the next trim fails on ground clearance",
)
def _fig11_end(ctx):
    tr = ctx.sweep(1.0)
    ok_idx = [i for i, t in enumerate(tr) if t.converged]
    last = tr[ok_idx[-1]]
    nxt = tr[ok_idx[-1] + 1] if ok_idx[-1] + 1 < len(tr) else None
    th = abs(math.degrees(last.euler[1]))
    why = nxt.reason if nxt else "end of sweep"
    ground = "clear" in why or "touch" in why or "ground" in why
    ok = 20 <= last.condition.speed < 24 and 30 <= th <= 40 and ground
    return (
        {
            "last_feasible_mps": last.condition.speed,
            "pitch_deg": _r(th),
            "clearance_m": _r(last.clearance_m),
            "next_reason": why,
        },
        ok,
        f"ends at {last.condition.speed:g} m/s, theta {th:.1f} deg: {why}",
    )


@check(
    "fig11g_pitch_vs_h",
    "Results, Fig. 11g",
    "the pitch angle exhibits relatively small variations as h/R changes",
    "max |theta(h/R = 1, 2) - theta(inf)| over the common feasible speeds",
    "trim sweeps; holds if below 5 deg",
)
def _fig11g(ctx):
    base = _series(ctx.sweep(None), lambda t: t.euler[1])
    d = {}
    for h in (1.0, 2.0):
        th = _series(ctx.sweep(h), lambda t: t.euler[1])
        d[_key(h)] = _r(math.degrees(float(np.nanmax(np.abs(th - base)))))
    ok = max(d.values()) < 5.0
    return d, ok, "small" if ok else "above 5 deg"


@check(
    "fig11h_power_h1",
    "Results, Fig. 11h",
    "at h/R = 1, for V < 10 m/s, a reduction of the 10 % of the required power is observed",
    "power at trim, h/R = 1 over out of ground effect, V = 0 and 5 m/s",
    "trim sweeps; holds if the ratio is 0.85-0.95",
)
def _fig11h(ctx):
    r = [_at(ctx.sweep(1.0), v).power_W / _at(ctx.sweep(None), v).power_W for v in (0.0, 5.0)]
    ok = all(0.85 <= x <= 0.95 for x in r)
    return {"V": [0, 5], "ratio": _r(r)}, ok, f"ratio {_r(r, 3)}"


@check(
    "fig11h_k_ground",
    "Results, Fig. 11h",
    "the downwash reduction due to the ground effect causes smaller values of k as h/R "
    "approaches zero",
    "k at trim, V = 10 m/s, h/R 1, 2, 3, inf",
    "trim sweeps; holds if k(1) < k(2) < k(3) < k(inf)",
)
def _fig11hk(ctx):
    ks = [_at(ctx.sweep(h), 10.0).k for h in (1.0, 2.0, 3.0, None)]
    ok = ks[0] < ks[1] < ks[2] < ks[3]
    return {"k": _r(ks)}, ok, "ordered" if ok else "not ordered"


def _inclined(ctx, eps_deg):
    sp = np.arange(0.0, 26.0, 2.0)
    return ctx.cached(
        ("incl", eps_deg),
        lambda: trim.sweep(ctx.veh, sp, h_over_r=1.0, epsilon=math.radians(eps_deg)),
    )


@check(
    "fig12_inclined_infeasible",
    "Results, Fig. 12",
    "at h/R = 1 over a ground inclined by +-20 deg, the rim close to the wall gives high "
    "rotor and fuselage moments that yield not feasible trim for V <= 20 m/s",
    "feasible trims at V = 0-20 m/s, epsilon = +-20 deg, h/R = 1 (2 m/s steps)",
    "trim sweeps; holds if none is feasible",
)
def _fig12(ctx):
    feas, at = {}, {}
    for e in (20, -20):
        tr = _inclined(ctx, e)
        feas[str(e)] = [t.condition.speed for t in tr if t.converged and t.condition.speed <= 20]
        at[str(e)] = {
            f"{v:g}": {
                "converged": bool(_at(tr, v).converged),
                "reason": _at(tr, v).reason,
                "controls": _r(_at(tr, v).controls.tolist(), 3),
            }
            for v in (10.0, 20.0)
        }
    ok = not any(feas.values())
    return (
        {"feasible_le_20": feas, "trims": at},
        ok,
        ("none feasible" if ok else f"feasible at {feas}"),
    )


@check(
    "fig12_lateral_cyclic",
    "Results, Fig. 12",
    "the controls are quite different from those at epsilon = 0, especially delta_A",
    "change of each control from epsilon = 0 at the trims that exist, h/R = 1",
    "trim sweeps; holds if delta_A changes most",
)
def _fig12_da(ctx):
    base = _inclined(ctx, 0)
    dmax = np.zeros(4)
    for e in (20, -20):
        for t, b in zip(_inclined(ctx, e), base):
            if t.converged and b.converged:
                dmax = np.maximum(dmax, np.abs(t.controls - b.controls))
    ok = int(np.argmax(dmax)) == CI.lateral_cyclic
    return (
        {"max_change_rad": _r(dmax.tolist(), 3)},
        ok,
        ("delta_A changes most" if ok else "another control changes more"),
    )


# --- results: stability (Fig. 13) --------------------------------------------------------


@check(
    "fig13a_low_speed_modes",
    "Results, Fig. 13a",
    "out of ground effect, at low speed: phugoid and lateral oscillation unstable, roll and "
    "pitch subsidence aperiodic and stable, spiral and heave stable",
    "named modes at V = 3 m/s, out of ground effect",
    "stability.modes; holds if the oscillatory Ph/L.O. (or conical) pairs are unstable, "
    "R.S., P.S. real and stable, Sp and Hv stable",
)
def _fig13a(ctx):
    rows = _modes_at(ctx, None, 3.0)
    names = [n for n, _ in rows]
    osc = [ev for n, ev in rows if n in ("Ph", "L.O.", "conical")]
    ok = (
        len(osc) >= 2
        and all(ev.real > 0 for ev in osc)
        and all(
            ev.real < 0 and abs(ev.imag) < 1e-9
            for ev in _first(rows, "R.S.") + _first(rows, "P.S.")
        )
        and "R.S." in names
        and "P.S." in names
        and all(ev.real <= 1e-6 for ev in _first(rows, "Sp") + _first(rows, "Hv"))
    )
    return (
        {"modes": {f"{n} {i}": _r(ev) for i, (n, ev) in enumerate(rows)}},
        ok,
        ("as stated" if ok else f"modes {names}"),
    )


@check(
    "fig13a_hover_modes_named",
    "Results, Fig. 13a; issue 9 item 11",
    "at hover the conical mode (Ph and L.O. degenerate), R.S., P.S., Sp and Hv are all found",
    "names of the hover modes out of ground effect",
    "stability.modes at V = 0; holds if conical, R.S., P.S. and Hv are named",
)
def _fig13_hover(ctx):
    rows = _modes_at(ctx, None, 0.0)
    names = sorted({n for n, _ in rows})
    ok = all(n in names for n in ("conical", "R.S.", "P.S.", "Hv"))
    return {"names": names}, ok, "all named" if ok else f"names {names}"


@check(
    "fig13a_phugoid_real_axis",
    "Results, Fig. 13a",
    "the phugoid eigenvalue diminishes its imaginary part until it intersects the "
    "horizontal axis at about 8 m/s, where two unstable aperiodic modes A and B appear",
    "lowest speed out of ground effect where no oscillatory phugoid/conical pair is left",
    "stability.modes along the sweep; holds at 6-10 m/s",
)
def _fig13_ph(ctx):
    rows = ctx.locus(None)
    v = math.nan
    for V, r in zip(SPEEDS, rows):
        if r is None or V == 0:
            continue
        long_osc = [ev for n, ev in r if n in ("Ph", "conical") and abs(ev.imag) > 1e-9]
        if not long_osc:
            v = float(V)
            break
    ok = 6 <= v <= 10
    return {"speed_mps": v}, ok, f"real axis at {v:g} m/s"


def _branch(rows, name, V):
    r = rows[int(np.argmin(np.abs(SPEEDS - V)))]
    ev = _first(r, name)
    return ev[0] if ev else None


@check(
    "fig13a_lo_rs_constant",
    "Results, Fig. 13a",
    "the L.O. and R.S. eigenvalues are approximately constant until about 20 m/s",
    "relative change of the L.O. and R.S. eigenvalues from 5 to 20 m/s, out of ground effect",
    "stability.modes; holds if below 30 %",
)
def _fig13_lors(ctx):
    rows = ctx.locus(None)
    val, ok = {}, True
    for n in ("L.O.", "R.S."):
        a, b = _branch(rows, n, 5.0), _branch(rows, n, 20.0)
        if a is None or b is None:
            val[n] = None
            ok = False
            continue
        rel = abs(b - a) / abs(a)
        val[n] = {"5": _r(a), "20": _r(b), "relative_change": _r(rel)}
        ok = ok and rel < 0.3
    return val, ok, "about constant" if ok else "not constant (or not found)"


@check(
    "fig13a_ps_minimum",
    "Results, Fig. 13a",
    "the pitch subsidence eigenvalue decreases, reaching its minimum at about 20 m/s",
    "speed of the most negative P.S. eigenvalue, out of ground effect",
    "stability.modes along the sweep; holds at 15-25 m/s",
)
def _fig13_ps(ctx):
    rows = ctx.locus(None)
    ps = [(_branch(rows, "P.S.", V), V) for V in SPEEDS]
    ps = [(ev.real, V) for ev, V in ps if ev is not None]
    vmin = float(min(ps)[1]) if ps else math.nan
    last = float(max(V for _, V in ps)) if ps else math.nan
    # a minimum, not the end of the locus: P.S. found at least 5 m/s beyond it
    ok = 15 <= vmin <= 25 and last >= vmin + 5.0
    val = {"speed_of_minimum_mps": vmin, "last_speed_mps": last}
    return val, ok, f"minimum at {vmin:g} m/s (P.S. found to {last:g} m/s)"


@check(
    "fig13a_trims_to_35",
    "Results, Fig. 13a",
    "the root locus is calculated ... in level flight varying the velocity from 0 to 35 m/s "
    "(out of ground effect: Fig. 13a; the dashed lines of Fig. 11)",
    "highest speed to which every level trim out of ground effect converges, V = 0-35 m/s",
    "trim sweep in 1 m/s steps; holds if every trim to 35 m/s converges",
)
def _fig13_range(ctx):
    tr = ctx.sweep(None)
    end = _trimmed_to(tr)
    ok = end >= 35.0
    if ok:
        return {"trimmed_to_mps": end}, True, "level trims 0-35 m/s"
    nxt = next(t for t in tr if not t.converged)
    return {"trimmed_to_mps": end}, False, f"no level trim beyond {end:g} m/s: {nxt.reason}"


def _max_real(rows, exclude=("Sp",)):
    """The largest real part of the modes but ``exclude``; None where there is no trim."""
    if rows is None:
        return None
    return max(ev.real for n, ev in rows if n not in exclude)


@check(
    "fig13_ground_real_part",
    "Results, Fig. 13b-d",
    "for an assigned velocity, a significant reduction of the eigenvalues' real part is "
    "observed for h/R -> 0",
    "largest real part (spiral excluded) at V = 5 and 10 m/s, h/R inf, 3, 2, 1, 0.5",
    "stability.modes; holds if it decreases as h/R decreases",
)
def _fig13_gr(ctx):
    val, ok, missing = {}, True, []
    hs = (None, 3.0, 2.0, 1.0, 0.5)
    for V in (5.0, 10.0):
        m = [_max_real(_modes_at(ctx, h, V)) for h in hs]
        val[f"{V:g}"] = _r(m)
        missing += [f"h/R {_key(h)}, {V:g} m/s" for h, x in zip(hs, m) if x is None]
        ok = ok and None not in m and all(b < a for a, b in zip(m, m[1:]))
    if missing:
        return val, False, "no level trim at " + "; ".join(missing)
    return val, ok, "decreasing" if ok else "not monotone"


@check(
    "fig13_heave_oscillatory",
    "Results, Fig. 13b-d",
    "under h/R < 2, Hv becomes an oscillating and stable mode whose imaginary part increases "
    "when h/R goes to zero",
    "heave eigenvalue at V = 5 m/s, h/R 1 and 0.5",
    "stability.modes; holds if oscillatory and stable, Im(0.5) > Im(1)",
)
def _fig13_hv(ctx):
    ev = {}
    for h in (1.0, 0.5):
        e = _first(_modes_at(ctx, h, 5.0), "Hv")
        ev[_key(h)] = max(e, key=lambda z: z.imag) if e else None
    ok = all(e is not None and e.real < 0 and e.imag > 1e-6 for e in ev.values()) and (
        ev["0.5"].imag > ev["1"].imag
    )
    return {k: _r(v) for k, v in ev.items()}, bool(ok), "as stated" if ok else "not as stated"


@check(
    "fig13_lo_stable_ground",
    "Results, Fig. 13b-d",
    "the lateral oscillation ... results to be stable for h/R < 2",
    "L.O. (or conical) real parts at h/R = 1, V = 0-20 m/s",
    "stability.modes; holds if every one is negative",
)
def _fig13_lo(ctx):
    rows = ctx.locus(1.0)
    bad = []
    for V, r in zip(SPEEDS[:21], rows[:21]):
        if r is None:
            continue
        for n, ev in r:
            if n in ("L.O.", "conical") and ev.real >= 0:
                bad.append(float(V))
    bad = sorted(set(bad))
    return (
        {"unstable_at_mps": bad},
        not bad,
        ("stable" if not bad else f"unstable from {bad[0]:g} m/s"),
    )


@check(
    "fig13_phugoid_margin",
    "Results, Fig. 13b-d",
    "the phugoid degenerates in a sort of short period mode whose stability margin increases "
    "when the vehicle approaches the ground",
    "real part of the phugoid (or conical) pair at V = 5 m/s, h/R inf, 2, 1, 0.5",
    "stability.modes; holds if stable in ground effect and decreasing with h/R",
)
def _fig13_phm(ctx):
    re = []
    for h in (None, 2.0, 1.0, 0.5):
        e = [ev for n, ev in _modes_at(ctx, h, 5.0) if n in ("Ph", "conical")]
        re.append(max(ev.real for ev in e) if e else math.nan)
    ok = all(b < a for a, b in zip(re, re[1:])) and all(x < 0 for x in re[1:])
    return (
        {"h_over_r": ["inf", 2, 1, 0.5], "real_part": _r(re)},
        ok,
        ("margin grows" if ok else "margin does not grow to stability"),
    )


@check(
    "fig13d_all_stable_h05",
    "Results, Fig. 13d",
    "at relatively low velocities, for h/R ~ 0.5, all the modes are stable",
    "largest real part (neutral spiral excluded) at h/R = 0.5, V = 0, 5, 10 m/s",
    "stability.modes; holds if negative at every speed",
)
def _fig13d(ctx):
    speeds = (0.0, 5.0, 10.0)
    m = [_max_real(_modes_at(ctx, 0.5, V)) for V in speeds]
    val = {"V": [0, 5, 10], "max_real": _r(m)}
    if None in m:
        miss = ", ".join(f"{V:g}" for V, x in zip(speeds, m) if x is None)
        return val, False, f"no level trim at h/R 0.5, {miss} m/s"
    ok = all(x < 0 for x in m)
    return val, ok, "all stable" if ok else "a mode unstable"


# --- issue 9: physics near the ground ----------------------------------------------------


def _fine(ctx):
    def run():
        hs = np.arange(0.30, 1.001, 0.002)
        c = _hover_c(ctx)
        out = {}
        for name, veh in (("shrouded", ctx.veh), ("free", ctx.free)):
            rows = np.array([trim.vertical_force(veh, c, h)[1] for h in hs])
            out[name] = rows
        return hs, c, out

    return ctx.cached("fine", run)


@check(
    "issue_smooth_thrust",
    "issue 9 item 1",
    "thrust and its height derivative continuous from out of ground effect to touchdown "
    "(no slope jump where the image strength saturates: h/R 0.418 shrouded, 0.600 lower "
    "rotor, 0.341 free)",
    "largest relative slope jump of the rotor thrust (system, upper, lower) vs h/R, "
    "sampled every 0.002 over 0.30-1.0 at the hover collective",
    "holds if below 0.05 (a smooth curve gives O(dh), a kink O(1))",
    source="issue 9",
)
def _smooth(ctx):
    hs, _, rows = _fine(ctx)
    val = {}
    for name, r in rows.items():
        for slot in ("rot_thrust", "rot_upper_thrust", "rot_lower_thrust"):
            j, s = _fine_slope_jump(hs, r[:, OI[slot]])
            i = int(np.argmax(np.abs(np.diff(s))))
            val[f"{name}.{slot}"] = {"jump": _r(j, 3), "at_h_over_r": _r(hs[i + 1], 3)}
    worst = max(v["jump"] for v in val.values())
    ok = worst < 0.05
    return val, ok, "smooth" if ok else f"slope jump up to {worst:.2f}"


@check(
    "issue_smooth_pitch_moment",
    "issue 9 item 1",
    "pitch-moment slope of the rotors monotone in h/R (not -81 -> -45 N m/rad from h/R "
    "0.75 to 0.5)",
    "d(rotor M)/d(theta) at V = 0 over h/R 0.3-1 (0.05 steps), shrouded",
    "holds if negative and its magnitude grows monotonically as h/R decreases",
    source="issue 9",
)
def _smooth_m(ctx):
    c = _hover_c(ctx)
    hs = np.arange(1.0, 0.299, -0.05)
    m = [_pitch_slopes(ctx.veh, h, c)[1] for h in hs]
    ok = all(x < 0 for x in m) and all(abs(b) >= abs(a) for a, b in zip(m, m[1:]))
    return (
        {"h_over_r": _r(hs.tolist(), 3), "dM_dtheta": _r(m, 3)},
        ok,
        ("monotone" if ok else "non-monotone"),
    )


def _ratio_equal_power(ctx):
    def run():
        return {
            name: [trim.thrust_ratio_equal_power(v, h) for h in (0.5, 1.0, 2.0)]
            for name, v in (("free", ctx.free), ("shrouded", ctx.veh))
        }

    return ctx.cached("teq", run)


@check(
    "issue_shrouded_ground_bounded",
    "issue 9 item 2",
    "the shrouded ground effect is physically bounded: a ducted fan's blades gain thrust "
    "near the ground while its duct loses it, the total rising by a few per cent at "
    "h = 0.8 D (Zhao, Tian & Wan, Aerospace 9:572, 2022; Zhou et al., Engineering, 2025); "
    "it does not exceed the open rotor's image-source gain",
    "rotor T/T_inf at equal power, h/R 0.5, 1, 2, shrouded and free",
    "trim.thrust_ratio_equal_power; holds if the shrouded ratio is at most 1.05 x "
    "Cheeseman-Bennett at every h/R",
    source="issue 9",
)
def _bounded(ctx):
    t = _ratio_equal_power(ctx)
    cb = ref.cheeseman_bennett(np.array([0.5, 1.0, 2.0]))
    ok = bool(np.all(np.array(t["shrouded"]) <= 1.05 * cb))
    return (
        {
            "h_over_r": [0.5, 1, 2],
            "free": _r(t["free"]),
            "shrouded": _r(t["shrouded"]),
            "cheeseman_bennett": _r(cb),
        },
        ok,
        "bounded" if ok else f"shrouded {_r(t['shrouded'], 3)} vs CB {_r(cb, 3)}",
    )


@check(
    "issue_no_stall_trims",
    "issue 9 item 2",
    "no trim relies on linear lift past stall: the hover trims at h/R 0.5-1 are not "
    "flagged blade_stall",
    "largest blade-section incidence and the blade_stall flag at the hover trims",
    "trim.trim at V = 0; holds if no flag",
    source="issue 9",
)
def _stall(ctx):
    val, ok = {}, True
    for h in (0.5, 0.75, 1.0):
        t = trim.trim(ctx.veh, trim.TrimCondition(speed=0.0, h_over_r=h))
        o = _trim_row(ctx.veh, t)
        aoa = math.degrees(o[OI.rot_max_aoa])
        flagged = bool(int(o[OI.rot_flags]) & FLAG.blade_stall)
        val[f"{h:g}"] = {"max_aoa_deg": _r(aoa, 3), "blade_stall": flagged}
        ok = ok and not flagged
    return val, ok, "unstalled" if ok else "stall flagged"


def _hover_lin(ctx, speed, steps=None):
    t = trim.trim(ctx.veh, trim.TrimCondition(speed=speed))
    lin = stability.linearise(ctx.veh, t)
    iu, iw = EULER_STATE_NAMES.index("u"), EULER_STATE_NAMES.index("w")
    return t, lin.A[iw, iw], lin.A[iu, iu]


def _zw_step(ctx, step):
    t = trim.trim(ctx.veh, trim.TrimCondition(speed=0.0))
    iw = EULER_STATE_NAMES.index("w")
    X = np.tile(t.state, (2, 1))
    X[0, iw] += step
    X[1, iw] -= step
    _, XD = ctx.veh.evaluate_euler_batch(X, np.tile(t.controls, (2, 1)), t.env)
    return (XD[0, iw] - XD[1, iw]) / (2 * step)


@check(
    "issue_hover_heave_damping",
    "issue 9 item 4",
    "heave damping Z_w well defined at hover: continuous with V = 0.5 and 1 m/s and "
    "independent of the difference step",
    "Z_w (1/s) at V = 0, 0.5, 1 m/s (level trims, out of ground effect), and at V = 0 with "
    "steps 0.01 and 0.3 m/s",
    "stability.linearise and central differences; holds if Z_w(0) is within 10 % of "
    "Z_w(0.5) and Z_w(1) and the two steps agree to 5 %",
    source="issue 9",
)
def _zw(ctx):
    z = [_hover_lin(ctx, v)[1] for v in (0.0, 0.5, 1.0)]
    s = [_zw_step(ctx, d) for d in (0.01, 0.3)]
    ok = abs(z[0] / z[1] - 1) < 0.1 and abs(z[0] / z[2] - 1) < 0.1 and abs(s[0] / s[1] - 1) < 0.05
    return (
        {"Z_w_V0_0.5_1": _r(z), "Z_w_steps_0.01_0.3": _r(s)},
        bool(ok),
        ("continuous" if ok else "depends on the speed or the step"),
    )


@check(
    "issue_figure_of_merit",
    "issue 9 item 9",
    "energy: the hull lift is paid for in power; against an ideal ducted fan with the "
    "model's own rotor/hull thrust split the figure of merit stays below 1",
    "FM = P_ideal / P_shaft at the hover trim out of ground effect, P_ideal = T^1.5 / "
    "sqrt(4 sigma rho A) with sigma = T / (2 T_rotor) (ideal ducted fan)",
    "trim.hover; holds if FM < 1",
    source="issue 9",
)
def _fm(ctx):
    hv = trim.hover(ctx.veh)
    T = hv.rotor_thrust_N + hv.hull_lift_N
    A = math.pi * ctx.R**2
    sigma = T / (2 * hv.rotor_thrust_N)
    p_ideal = T**1.5 / math.sqrt(4 * sigma * RHO0 * A)
    fm = p_ideal / hv.power_W
    return (
        {
            "FM": _r(fm),
            "sigma": _r(sigma),
            "power_W": _r(hv.power_W),
            "rotor_N": _r(hv.rotor_thrust_N),
            "hull_N": _r(hv.hull_lift_N),
        },
        fm < 1,
        f"FM = {fm:.3f}",
    )


@check(
    "issue_momentum_drag",
    "issue 9 item 9",
    "the through-flow's momentum (ram) drag: X_u at hover of the order of -mdot/m, mdot the "
    "mass flow through the fan",
    "X_u (1/s) at hover out of ground effect, against -rho A w_D / m",
    "stability.linearise; holds if X_u <= -0.5 mdot/m",
    source="issue 9",
)
def _xu(ctx):
    t, _, xu = _hover_lin(ctx, 0.0)
    o = _trim_row(ctx.veh, t)
    m = ctx.params.mass
    mdot = RHO0 * math.pi * ctx.R**2 * o[OI.w_D]
    ok = xu <= -0.5 * mdot / m
    return (
        {"X_u": _r(xu), "minus_mdot_over_m": _r(-mdot / m)},
        bool(ok),
        (f"X_u = {xu:.4f} vs {-mdot / m:.3f}"),
    )


@check(
    "issue_low_height_consistent",
    "issue 9 item 11",
    "below the ground-effect envelope (h/R 0.25) the rotor and the hull are treated alike",
    "rotor thrust and hull lift at h/R 0.20 against 0.25, hover collective",
    "holds if both change or both are held",
    source="issue 9",
)
def _lowh(ctx):
    c = _hover_c(ctx)
    a = trim.vertical_force(ctx.veh, c, 0.25)[1]
    b = trim.vertical_force(ctx.veh, c, 0.20)[1]
    dr = abs(b[OI.rot_thrust] - a[OI.rot_thrust])
    dh = abs(b[OI.hull_force_Z] - a[OI.hull_force_Z])
    ok = (dr > 1e-9) == (dh > 1e-9)
    return (
        {"rotor_change_N": _r(dr), "hull_change_N": _r(dh)},
        ok,
        ("consistent" if ok else "the rotor is frozen while the hull is not"),
    )


@check(
    "issue_axial_descent_flag",
    "issue 9 item 11",
    "axial descent faster than 2 v_h (windmill brake state) is flagged",
    "flags at an axial descent of 2.5 v_h, hover collective",
    "holds if outside_normal_working_state, vortex_ring_state or windmill_brake_state is set",
    source="issue 9",
)
def _descent(ctx):
    c = _hover_c(ctx)
    vh = math.sqrt(ctx.W / (2 * RHO0 * math.pi * ctx.R**2))
    x, E = ctx.veh.condition(speed=2.5 * vh, alpha=math.pi / 2)
    o, _ = ctx.veh.evaluate(x, [0, 0, c, 0], E)
    f = int(o[OI.rot_flags])
    ok = bool(
        f
        & (FLAG.outside_normal_working_state | FLAG.vortex_ring_state | FLAG.windmill_brake_state)
    )
    return {"descent_mps": _r(2.5 * vh), "flags": f}, ok, "flagged" if ok else "no flag"


# --- run and report ---------------------------------------------------------------------


def run(params=None, only=None):
    """Evaluate every check; a list of Entry.  ``only``: ids to evaluate (default all)."""
    ctx = Context(params)
    out = []
    for proto, fn in CHECKS:
        if only is not None and proto.id not in only:
            continue
        e = Entry(
            **{
                k: getattr(proto, k)
                for k in ("id", "where", "statement", "quantity", "method", "source")
            }
        )
        try:
            e.value, e.holds, e.reason = fn(ctx)
            e.holds = bool(e.holds)
        except Exception as exc:  # noqa: BLE001 - a check that cannot be evaluated departs
            e.value, e.holds, e.reason = {}, False, f"not evaluated: {type(exc).__name__}: {exc}"
        out.append(e)
    return out, ctx


def summary(entries):
    n = len(entries)
    h = sum(e.holds for e in entries)
    return {"statements": n, "hold": h, "depart": n - h}


NOTES = """
## Changes of issue 9 and their trade-offs

* **Image strength**: the hard cap at 0.9 is replaced by a smooth saturation above the knee
  0.5 (rotor_ground.image_saturation): thrust and moments have no slope jump down to
  touchdown (`issue_smooth_thrust` holds; jumps were 0.53-0.69 of the slope at h/R 0.418,
  0.342), the Cheeseman-Bennett fit of the free rotor is untouched (max error 2e-4).  The
  rotor no longer freezes below h/R 0.25 (flagged; the image is bounded).
* **Post-stall sections** (rotor.lift_linear_limit, lift_saturation_width, post_stall_drag):
  lift saturates at Cl_max 1.2, drag rises past 10 deg; the exact polynomial quadrature and
  solve are kept wherever no element is past the linear range (a second, element-by-element
  solve otherwise).  Trade-off: the forward-flight trims at 16-24 m/s have retreating-side
  sections at 12-20 deg; with post-stall lift the longitudinal cyclic saturates earlier, so
  the h/R = 1 envelope now ends at 18 m/s instead of 22 m/s (`fig11_h1_envelope_end`, still
  departing, for the same reason: the cyclic limit, not the rim) and the collective rises
  before 20 m/s (`fig11c_collective_flat` now departs).
* **Shroud and the ground slopes** (shroud.image_inplane_factor, tuning stage 8): the duct
  passes 19 % of the image's in-plane velocity and non-uniformity, so the shrouded C_XT and
  C_mT slopes are half the free rotor's (`fig10_shroud_slope_reduction` now holds).
* **Hover regularisation**: V_reg only where the paper's form is singular; Z_w at hover is
  -0.325 1/s (the paper's formula), equal at 0, 0.5 and 1 m/s and step-independent
  (was -0.145 ... -0.306).
* **Shrouded ground effect, not bounded**: with the image factor set by the paper's 10 % power
  reduction at h/R = 1 (2.61 with the duct lift unpaid; the whole-set fit's 2.91 with it
  paid, an 8 % reduction), the shrouded rotors' own T/T_inf at equal power is 1.74 at
  h/R = 0.5 (1.99 before the whole-set fit) and the h/R = 0.5 hover still needs sections
  past Cl_max.  Factor 1 (the image-source of the through-flow, bounded by
  Cheeseman-Bennett) keeps `issue_shrouded_ground_bounded` and `issue_no_stall_trims` but
  loses five paper statements (`fig11h_power_h1` 1.03 instead of 0.90, `fig10_czt_increment`,
  `fig13d_all_stable_h05`, `fig13_ground_real_part`, `fig13_heave_oscillatory`: the hull's
  Wyatt suckdown then dominates and heave diverges at h/R 0.5).  With the model's suckdown,
  the measured +3.2 % total thrust of an isolated ducted fan at h = 0.8 D (Zhou et al.,
  Engineering 2025; blade thrust up, duct thrust down, as Zhao, Tian & Wan, Aerospace 9:572,
  2022) needs a factor of about 2.7, so the paper's figure was kept: the pull is between the
  hull suckdown correlation (Wyatt, tuned h/R 1-4, extrapolated below) and a bounded rotor
  image, and is left open (issue 9 item 1).
* **Energy and momentum** (item 2; two factors in config/vehicle.yaml, 0 = the paper's
  literal form, 1 = as derived).  At the hover trim out of ground effect, with the file's
  other values (X_u, Z_w from stability.linearise):

  | hull.momentum_drag, hull.duct_lift_power | 0, 0 (paper) | 1, 0 | 0, 1 (default) | 1, 1 |
  |---|---|---|---|---|
  | X_u (1/s), against -mdot/m = -0.237 | -0.0095 | -0.246 | -0.0095 | -0.246 |
  | Z_w (1/s) | -0.325 | -0.325 | -0.325 | -0.325 |
  | hover power (W) | 12 967 | 12 967 | 15 620 | 15 620 |
  | FM against the ideal ducted fan | 1.023 | 1.023 | 0.849 | 0.849 |
  | entries holding (of 52; the paper's of 43) | 35 (31) | 31 (26) | 35 (30) | 31 (25) |
  | refitted as a whole (below) | 35 | 34 | 35 | 34 |

  *Momentum drag* (hull.momentum_drag): -mdot (u, v) at the c.g., mdot = rho pi R^2 w_D
  (19.3 kg/s at hover; ram drag of a ducted fan in edgewise flow, Ko, Ohanian & Gelhausen,
  AIAA 2007-6375; X at 5 m/s -19 N without, -115 N with it, against mdot u = 96.5 N, with
  X1 0.159).  Even
  refitted as a whole it holds one entry fewer than without: it makes two of the paper's
  Fig. 13a statements hold that nothing else does (`fig13a_phugoid_real_axis`, the phugoid
  on the real axis at 8-10 m/s, and `fig13a_ps_minimum`) and `issue_momentum_drag`, and
  loses `fig11b_moment_20` (the trims pitch further nose-down and the hull moment at 20 m/s
  falls to 36-74 N m), and at h/R = 0.5 `fig13_ground_real_part` and
  `fig13d_all_stable_h05` (no level trim at 5-10 m/s: the attitude the ram drag asks for
  puts the rim on the ground), and with the duct power `fig8_torque_minor`: **off by
  default**, selectable; the phugoid statement is the one that wants it.
  *Duct-lift power* (hull.duct_lift_power): the hull's axial lift (the F_0 Z_0 + F_1 Z_1
  terms, 160 N at hover, hull.duct_lift) costs T_duct w_D of shaft power, charged as induced
  torque of the rotors in proportion to their thrusts: the power is then (T_rotor + T_duct)
  w_D + profile, which is the ideal ducted fan P = T^1.5 / sqrt(4 rho A sigma_d) with the
  model's exit-area ratio sigma_d = T / (2 T_rotor) = 0.625 (Pereira, PhD thesis, U.
  Maryland 2008, ch. 1) plus the blade losses, so FM < 1 whenever the rotors' own FM is.  It is
  an induced-power correction, not a change of the momentum balance: no force, trim or mode
  changes (only the yaw reaction of the extra torque, taken by delta_P); the 25 % static
  gain and the Cheeseman-Bennett fit are untouched.  It cannot keep `fig8_torque_minor`:
  with the rotors' inflow from the free-rotor balance the blade loads at equal collective
  are the same shrouded or free, so C_Q rises by T_duct w_D / P (14-21 %); the paper's "+25 %
  thrust, minor torque change" is, in this model's structure, exactly the free lift.
  Refitted as a whole (shroud_image_factor 2.61 -> 2.91, X1 0.159 -> 0.151) it holds as many
  entries as the paper's form, one of the paper's fewer (`fig8_torque_minor` for
  `issue_figure_of_merit`): **on by default** -- an energy balance that makes 160 N of lift
  for nothing (FM 1.02 > 1) is a physical error, the torque statement is the paper's
  consequence of it, and the paper's form stays selectable (0).
* **Whole-set fit** (item 4; `python tools/tune_vehicle.py --whole-set --terms M,D
  [--write]`).  The stages fit each parameter to its own target; the whole set then moves
  the seven parameters the paper's statements (not a physical reference) set -- hull X1,
  X2, M1, M2, the ground pitch stiffness r, rotor_ground.shroud_image_factor,
  shroud.image_inplane_factor -- against every entry at once: a pattern search maximising
  the entries that hold (ties: the staged targets' residual), the 14 neighbours of each
  round evaluated on a Dask cluster (embedded LocalCluster; 8 rounds, about 7 minutes on
  2 cores).  Kept out, as the issue asks: the Cheeseman-Bennett fit, the 25 % static gain,
  and the physical references (climb fade, Wyatt suckdown, dynamic ground effect).
  Found by the first run: a point holding 36 of 51 (hull.M2 0.216 -> 0.270, r 4.83 ->
  6.04) made the longitudinal cyclic saturate above 21 m/s out of ground effect, and the
  hull moment "rising to 30 m/s", the P.S. "minimum near 20 m/s" and delta_B's "minimum near
  20 m/s" held only because the trims ended there.  The paper's 0-35 m/s level-flight range
  is now an entry (`fig13a_trims_to_35`) and those shapes need their trims over the range
  they speak of.  Rerun (52 entries), from the staged values (34 hold):

  | terms M, D | holds | starts holding | stops holding |
  |---|---|---|---|
  | 0, 0 | 35 | `fig11c_collective_flat` | - |
  | 0, 1 (default) | 35 | `fig11c_collective_flat`, `issue_figure_of_merit` | `fig8_torque_minor` |
  | 1, 0 | 34 | phugoid real axis, P.S. minimum, momentum drag | (a) |
  | 1, 1 | 34 | those three, `issue_figure_of_merit` | (a), `fig8_torque_minor` |

  (a) `fig11b_moment_20`, `fig13_ground_real_part`, `fig13d_all_stable_h05`.  The points:
  0, 0: X1 0.159 -> 0.147, M1 0.0654 -> 0.0674; 0, 1: X1 -> 0.151, shroud_image_factor
  2.61 -> 2.91; 1, 0: X1 -> 0.104, X2 -0.35 -> -0.306, M1 -> 0.0736, M2 0.216 -> 0.182,
  r -> 3.62; 1, 1: X2 -> -0.2625, M2 -> 0.162, shroud_image_factor -> 3.23,
  image_inplane_factor 0.191 -> 0.146.

  What pulls against what (the best evaluated point holding each departing entry, and what
  it loses there):
  - `fig11b_moment_10` (64 N m against about 100) against `fig11b_moment_20`,
    `fig11c_collective_flat`, `fig13a_trims_to_35` and `fig13d_all_stable_h05`: the point
    holding it (M2 0.216 -> 0.270) has 262 N m at 20 m/s and no trim beyond 21 m/s.  In
    this hull model the trim moment at 20 m/s is 2.6-3.9 times that at 10 m/s over M1
    0.065-0.2, M2 0.1-0.33 (Ref. 1: 1.8), so no M1, M2 holds both (0.12, 0.28: 79 and
    221 N m, each just outside).
  - `fig11b_moment_rising` against `fig13a_phugoid_real_axis` and `fig13a_ps_minimum` (with
    the momentum drag): held only with the ram drag and M1 0.049, M2 0.216, where the phugoid
    reaches the real axis at 13 m/s.
  - exactly the paper's 10 % power cut at h/R = 1 against `fig13_heave_oscillatory` (with
    the duct power paid): shroud_image_factor 3.19 gives 0.900 and loses it; 2.91 gives 0.919.
  - None of the 105-140 points of each run holds `fig10_cmt_slope`, `fig10d_r50_attitude`,
    `fig11_h1_envelope_end`, `fig11d_cyclic_min_20`, `fig12_inclined_infeasible`,
    `fig13_lo_stable_ground`, `fig13_phugoid_margin`, `fig13a_lo_rs_constant` or the
    issue's bounded shrouded ground effect and stall-free h/R 0.5 hover: these depart for
    the model's structure (the rotor and ground models), not for its tuned values.
  The landings move little with the default change: the five seeds of sea state 4, 15 m/s
  over the deck, pass with touchdown times within 0.2 s and tilts within 0.4 deg of
  before; the landing campaign in docs/campaigns.md was flown with the staged values.
* **Not done**: the structural departures above (the rotor pitch-moment shape below
  h/R 0.65, the R-50 attitude effect at h/R >= 1.5, the lateral-directional modes in ground
  effect, the inclined-ground infeasibility, the h/R = 1 envelope ending on the cyclic
  limit rather than the rim).
"""


def markdown(entries, baseline=None, notes=NOTES):
    """docs/conformance.md: the table, then one paragraph per entry."""
    base = {e["id"]: e for e in (baseline or {}).get("entries", [])}
    s = summary(entries)
    L = [
        "# shroudfan_sim: conformance to the paper's stated results",
        "",
        "Generated by `shroudfan-sim conformance --out docs` "
        "(shroudfan_sim/analysis/conformance.py); "
        "each holding entry is a test in test/test_conformance.py.",
        "",
        f"**{s['hold']} of {s['statements']} statements hold**"
        + (
            f" (before issue 9: {summary_dict(baseline)['hold']} of "
            f"{summary_dict(baseline)['statements']})."
            if baseline
            else "."
        ),
        "",
        "| id | where | verdict | " + ("before | " if baseline else "") + "reason |",
        "|---|---|---|" + ("---|" if baseline else "") + "---|",
    ]
    for e in entries:
        b = base.get(e.id)
        bcol = ("(new) |" if b is None else f"{b['verdict']} |") if baseline else ""
        L.append(f"| `{e.id}` | {e.where} | **{e.verdict}** | {bcol} {e.reason} |")
    if notes:
        L += ["", notes.strip()]
    L += ["", "## The statements", ""]
    for e in entries:
        L += [
            f"### `{e.id}` — {e.verdict}",
            "",
            f"*{e.where}* ({e.source}): {e.statement}.",
            "",
            f"- quantity: {e.quantity}",
            f"- method: {e.method}",
            f"- model: `{_compact(e.value)}`",
        ]
        b = base.get(e.id)
        if b is not None:
            L.append(f"- before issue 9: {b['verdict']}, `{_compact(b['value'])}`")
        L += [f"- verdict: **{e.verdict}** — {e.reason}", ""]
    return "\n".join(L) + "\n"


def summary_dict(doc):
    ents = doc.get("entries", [])
    h = sum(e["verdict"] == "holds" for e in ents)
    return {"statements": len(ents), "hold": h, "depart": len(ents) - h}


def _compact(v):
    import json

    from ..io.jsonable import jsonable

    s = json.dumps(jsonable(v), separators=(", ", ": "))
    return s if len(s) < 600 else s[:597] + "..."


def to_json(entries):
    return {"summary": summary(entries), "entries": [e.to_dict() for e in entries]}


def plots(ctx, out_dir):
    """Figures where a plot tells it better: thrust vs height through the old kinks,
    T/T_inf at equal power, the rotor pitch-moment slope vs h/R, the R-50 torque."""
    import os

    from .plots import _plt

    plt = _plt()
    files = []

    def save(fig, name):
        fig.tight_layout()
        files.append(os.path.join(out_dir, name))
        fig.savefig(files[-1], dpi=90)
        plt.close(fig)

    hs, c, rows = _fine(ctx)
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for name, r in rows.items():
        for slot, st in (
            ("rot_thrust", "-"),
            ("rot_upper_thrust", "--"),
            ("rot_lower_thrust", ":"),
        ):
            ax[0].plot(hs, r[:, OI[slot]], st, label=f"{name} {slot[4:]}")
            s = np.diff(r[:, OI[slot]]) / np.diff(hs)
            ax[1].plot(0.5 * (hs[1:] + hs[:-1]), s, st, label=f"{name} {slot[4:]}")
    ax[0].set(xlabel="h/R", ylabel="thrust, N", title=f"rotor thrust at collective {c:.3f} rad")
    ax[1].set(xlabel="h/R", ylabel="dT/d(h/R), N", title="its height derivative")
    ax[0].legend(fontsize=7)
    save(fig, "conformance_thrust_vs_height.png")
    # T/T_inf at equal power
    fig, ax = plt.subplots(figsize=(6, 4))
    hr = np.linspace(0.4, 3.0, 27)
    for name, veh, st in (("free rotor", ctx.free, "-"), ("shrouded", ctx.veh, "-")):
        ax.plot(hr, [trim.thrust_ratio_equal_power(veh, h) for h in hr], st, label=name)
    ax.plot(hr, ref.cheeseman_bennett(hr), "k-.", label="Cheeseman-Bennett")
    ax.plot(hr, ref.hayden(hr), "k--", label="Hayden")
    ax.set(xlabel="h/R", ylabel="T / T_inf at equal power", ylim=(0.95, 2.2))
    ax.legend()
    save(fig, "conformance_thrust_ratio.png")
    # pitch-moment slope vs h/R
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    hh = np.arange(0.3, 2.01, 0.05)
    for name, veh in (("shrouded", ctx.veh), ("free", ctx.free)):
        sl = np.array([_pitch_slopes(veh, h, c) for h in hh])
        ax[0].plot(hh, sl[:, 0], label=name)
        ax[1].plot(hh, sl[:, 1], label=name)
    ax[0].set(xlabel="h/R", ylabel="dX_T/dtheta, N/rad", title="Fig. 10b slope, V = 0")
    ax[1].set(xlabel="h/R", ylabel="dM_T/dtheta, N m/rad", title="Fig. 10c slope, V = 0")
    ax[0].legend()
    save(fig, "conformance_fig10_slopes.png")
    # R-50 torque (Fig. 10d)
    fig, ax = plt.subplots(figsize=(6, 4))
    hr = np.array([0.5, 0.6, 0.75, 1.0, 1.25, 1.5, 2.0, 3.0])
    for t in (0.0, 5.0, 10.0):
        ax.plot(hr, [_r50_hover(ctx, h, math.radians(t))[1] for h in hr], label=f"theta {t:g} deg")
    ax.set(xlabel="h/R", ylabel="C_Q", title="Yamaha R-50 rotor at its hover thrust (Fig. 10d)")
    ax.legend()
    save(fig, "conformance_r50_torque.png")
    return files
