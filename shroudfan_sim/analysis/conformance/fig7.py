"""Conformance checks: the hull in ground effect (Fig. 7)."""

from __future__ import annotations

import math

import numpy as np

from .. import reference as ref
from ..validate import hull_increments
from .registry import check, rounded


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
    model = np.array([hull_increments(ctx.veh, h, 0.0)[1] / z0 for h in hl])
    corr = ref.jet_suckdown(hl * ctx.R / d, math.pi * (D * D - d * d) / 4, math.pi * d * d / 4)
    corr = corr / (0.25 / 1.25)  # per unit hull lift (hull lift = 0.25/1.25 of the total)
    mono = bool(np.all(np.diff(np.abs(model)) < 0))
    ratio = model / corr
    ok = mono and bool(np.all((ratio > 0.5) & (ratio < 2.0)))
    return (
        {"h_over_r": hl.tolist(), "model": rounded(model), "correlation": rounded(corr)},
        ok,
        "monotone and within a factor 2 of the correlation"
        if ok
        else f"monotone={mono}, model/correlation {rounded(ratio, 3)}",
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
    a = np.array(hull_increments(ctx.veh, 1.0, math.radians(10)))
    b = np.array(hull_increments(ctx.veh, 1.0, -math.radians(10)))
    err = [abs(a[0] + b[0]), abs(a[1] - b[1]), abs(a[2] + b[2])]
    ok = max(err) < 1e-9 * (1 + np.max(np.abs(a)))
    return (
        {"plus": rounded(a), "minus": rounded(b)},
        bool(ok),
        "exact symmetry" if ok else f"{err}",
    )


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
        (hull_increments(ctx.veh, h, d)[2] - hull_increments(ctx.veh, h, -d)[2]) / (2 * d)
        for h in hs
    ]
    ok = all(x < 0 for x in s) and all(abs(b) > abs(a) for a, b in zip(s, s[1:]))
    return (
        {"h_over_r": hs, "dCm_dtheta": rounded(s)},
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
        z0 = hull_increments(ctx.veh, h, 0.0)[1]
        z20 = hull_increments(ctx.veh, h, math.radians(20))[1]
        rel.append(abs(z20 - z0) / max(abs(z0), 1e-12))
    ok = max(rel) < 0.2
    return (
        {"h_over_r": [1, 2, 3], "relative_change": rounded(rel)},
        ok,
        ("minor (< 20 %)" if ok else "variation above 20 %"),
    )


@check(
    "fig7e_dcz_dgamma",
    "Validation, Fig. 7e",
    "a negative flight path angle (positive sink rate) produces a negative variation of C_z "
    "(more hull lift); for each curve dC_z/dgamma exhibits its maximum at about k = 1",
    "dC_z/dgamma of the hull at alpha = 90 deg vs k (0.1-3), h/R 0.5, 1, 2",
    "central difference in the sink rate (validate.dcz_dgamma); holds if positive and its "
    "maximum lies in k = 0.6-1.5 at every h/R",
)
def _fig7e(ctx):
    from ..validate import dcz_dgamma

    d = dcz_dgamma(ctx.veh)
    ks = np.array(d["k"])
    kmax = {h: float(ks[int(np.argmax(d[h]))]) for h in ("0.5", "1", "2")}
    pos = all(min(d[h]) > 0 for h in kmax)
    ok = pos and all(0.6 <= k <= 1.5 for k in kmax.values())
    return (
        {"k_at_max": kmax, "max": {h: rounded(max(d[h])) for h in kmax}},
        ok,
        ("positive, maximum near k = 1" if ok else f"positive={pos}, k at max {kmax}"),
    )
