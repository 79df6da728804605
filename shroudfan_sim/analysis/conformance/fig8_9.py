"""Conformance checks: the shrouded and free rotors, the R-50 rotor (Figs. 8, 9)."""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from ...model import trim
from .. import reference as ref
from .registry import OI, check, rounded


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
    return {"collective": cs, "ratio": rounded(g)}, ok, "1.20-1.30" if ok else "outside 1.20-1.30"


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
        {"static": rounded(g0), "advance_0.05": rounded(g1)},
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
    return {"collective": cs, "ratio": rounded(r)}, ok, "within 10 %" if ok else "beyond 10 %"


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
        {
            "h_over_r": hr.tolist(),
            "model": rounded(m),
            "cheeseman_bennett": rounded(cb),
            "hayden": rounded(hay),
        },
        ok,
        f"max error {err:.1e} vs Cheeseman-Bennett" + ("" if below else "; above Hayden"),
    )


def r50_hover(ctx, h, theta=0.0):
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
    lam_inf = r50_hover(ctx, None)[2]
    m = []
    for h in hs:
        o = r50_hover(ctx, h)[3]
        m.append(o[OI.rot_lambda_i] * (1.0 - o[OI.rot_image_strength]) / lam_inf)
    cb = ref.cheeseman_bennett_power_ratio(np.array(hs))
    err = float(np.max(np.abs(np.array(m) / cb - 1)))
    ok = err < 0.07
    return (
        {"h_over_r": hs, "model": rounded(m), "image_source": rounded(cb)},
        ok,
        (f"max relative difference {err:.3f}"),
    )
