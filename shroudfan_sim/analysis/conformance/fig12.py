"""Conformance checks: the trims over inclined ground (Fig. 12)."""

from __future__ import annotations

import math

import numpy as np

from ...model import trim
from .fig11 import trim_at
from .registry import CI, check, rounded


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
                "converged": bool(trim_at(tr, v).converged),
                "reason": trim_at(tr, v).reason,
                "controls": rounded(trim_at(tr, v).controls.tolist(), 3),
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
        {"max_change_rad": rounded(dmax.tolist(), 3)},
        ok,
        ("delta_A changes most" if ok else "another control changes more"),
    )
