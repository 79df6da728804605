"""Conformance checks: the modes and their stability (Fig. 13)."""

from __future__ import annotations

import math

import numpy as np

from .fig11 import trimmed_to
from .registry import SPEEDS, check, height_key, mode_eigenvalues, modes_at, rounded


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
    rows = modes_at(ctx, None, 3.0)
    names = [n for n, _ in rows]
    osc = [ev for n, ev in rows if n in ("Ph", "L.O.", "conical")]
    ok = (
        len(osc) >= 2
        and all(ev.real > 0 for ev in osc)
        and all(
            ev.real < 0 and abs(ev.imag) < 1e-9
            for ev in mode_eigenvalues(rows, "R.S.") + mode_eigenvalues(rows, "P.S.")
        )
        and "R.S." in names
        and "P.S." in names
        and all(
            ev.real <= 1e-6 for ev in mode_eigenvalues(rows, "Sp") + mode_eigenvalues(rows, "Hv")
        )
    )
    return (
        {"modes": {f"{n} {i}": rounded(ev) for i, (n, ev) in enumerate(rows)}},
        ok,
        ("as stated" if ok else f"modes {names}"),
    )


@check(
    "fig13a_hover_modes_named",
    "Results, Fig. 13a",
    "at hover the conical mode (Ph and L.O. degenerate), R.S., P.S., Sp and Hv are all found",
    "names of the hover modes out of ground effect",
    "stability.modes at V = 0; holds if conical, R.S., P.S. and Hv are named",
)
def _fig13_hover(ctx):
    rows = modes_at(ctx, None, 0.0)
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
    ev = mode_eigenvalues(r, name)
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
        val[n] = {"5": rounded(a), "20": rounded(b), "relative_change": rounded(rel)}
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
    end = trimmed_to(tr)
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
        m = [_max_real(modes_at(ctx, h, V)) for h in hs]
        val[f"{V:g}"] = rounded(m)
        missing += [f"h/R {height_key(h)}, {V:g} m/s" for h, x in zip(hs, m) if x is None]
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
        e = mode_eigenvalues(modes_at(ctx, h, 5.0), "Hv")
        ev[height_key(h)] = max(e, key=lambda z: z.imag) if e else None
    ok = all(e is not None and e.real < 0 and e.imag > 1e-6 for e in ev.values()) and (
        ev["0.5"].imag > ev["1"].imag
    )
    return {k: rounded(v) for k, v in ev.items()}, bool(ok), "as stated" if ok else "not as stated"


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
        e = [ev for n, ev in modes_at(ctx, h, 5.0) if n in ("Ph", "conical")]
        re.append(max(ev.real for ev in e) if e else math.nan)
    ok = all(b < a for a, b in zip(re, re[1:])) and all(x < 0 for x in re[1:])
    return (
        {"h_over_r": ["inf", 2, 1, 0.5], "real_part": rounded(re)},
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
    m = [_max_real(modes_at(ctx, 0.5, V)) for V in speeds]
    val = {"V": [0, 5, 10], "max_real": rounded(m)}
    if None in m:
        miss = ", ".join(f"{V:g}" for V, x in zip(speeds, m) if x is None)
        return val, False, f"no level trim at h/R 0.5, {miss} m/s"
    ok = all(x < 0 for x in m)
    return val, ok, "all stable" if ok else "a mode unstable"
