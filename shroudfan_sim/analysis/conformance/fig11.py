"""Conformance checks: the level-flight trims (Fig. 11)."""

from __future__ import annotations

import math

import numpy as np

from .registry import CI, SPEEDS, check, height_key, rounded


def trim_at(trims, V):
    for t in trims:
        if abs(t.condition.speed - V) < 1e-9:
            return t
    return None


def _series(trims, fn):
    return np.array([fn(t) if t.converged else math.nan for t in trims])


def trimmed_to(trims):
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
    cl = [trim_at(tr, v).hull_CL for v in (3.0, 5.0, 10.0)]
    ok = cl[0] > 0.2 and cl[0] > cl[1] > cl[2]
    return {"V": [3, 5, 10], "CL": rounded(cl)}, ok, "sizable, falling" if ok else "not as stated"


def _hull_moment_near(ctx, speed, nominal):
    """The trim's hull pitching moment at ``speed`` against ``nominal`` N m, within 20 %."""
    m = abs(trim_at(ctx.sweep(None), speed).hull_pitch_moment_Nm)
    ok = 0.8 * nominal <= m <= 1.2 * nominal
    return {"moment_Nm": rounded(m)}, ok, f"{m:.0f} N m vs about {nominal:.0f}"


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
    end = trimmed_to(tr[:31])
    good = m[np.isfinite(m)]
    vpk = float(SPEEDS[int(np.nanargmax(m))])
    val = {"moment_Nm": rounded(m.tolist(), 3), "peak_at_mps": vpk, "trimmed_to_mps": end}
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
        val[height_key(h)] = {"range_0_20": rounded(rng), "rise_20_30": rounded(rise)}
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
        vmin[height_key(h)] = float(SPEEDS[int(np.nanargmin(db))])
        end[height_key(h)] = trimmed_to(tr)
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
    return {"delta_B": rounded(g.tolist(), 3)}, ok, "decreasing" if ok else "not monotone"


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
        val[height_key(h)] = rounded(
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
            "pitch_deg": rounded(th),
            "clearance_m": rounded(last.clearance_m),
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
        d[height_key(h)] = rounded(math.degrees(float(np.nanmax(np.abs(th - base)))))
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
    r = [
        trim_at(ctx.sweep(1.0), v).power_W / trim_at(ctx.sweep(None), v).power_W
        for v in (0.0, 5.0)
    ]
    ok = all(0.85 <= x <= 0.95 for x in r)
    return {"V": [0, 5], "ratio": rounded(r)}, ok, f"ratio {rounded(r, 3)}"


@check(
    "fig11h_k_ground",
    "Results, Fig. 11h",
    "the downwash reduction due to the ground effect causes smaller values of k as h/R "
    "approaches zero",
    "k at trim, V = 10 m/s, h/R 1, 2, 3, inf",
    "trim sweeps; holds if k(1) < k(2) < k(3) < k(inf)",
)
def _fig11hk(ctx):
    ks = [trim_at(ctx.sweep(h), 10.0).k for h in (1.0, 2.0, 3.0, None)]
    ok = ks[0] < ks[1] < ks[2] < ks[3]
    return {"k": rounded(ks)}, ok, "ordered" if ok else "not ordered"
