#!/usr/bin/env python3
"""Tune the free parameters of config/vehicle.yaml to the facts the paper states.

Run from the repository root:  python tools/tune_vehicle.py [--write] [--config FILE]
Without --write it prints what it would set and the resulting figures; with --write it
rewrites the tuned values in place (comments and sources are kept).

Targets, in the order they are fitted (each stage uses the values of the stages before):
 1. hull.Z0: the shroud gives 25 % more static thrust than the free rotors at the same
    collective (paper, discussion of Fig. 8).  In hover the rotor regime does not see the
    shroud (u_s = v_s = w_s = 0 at V = 0), so the gain is the inlet-lip lift of the hull.
 1b. hull.Z1: the gain fades in axial climb (paper, Introduction and Fig. 8: "as soon as the
    advance ratio increases, a more limited thrust gain"); target chosen here: half the
    static gain at the axial advance ratio V/(Omega R) = 0.05 (8.6 m/s), same collective.
 2. rotor_ground.image_strength g_1..g_3: free rotor T/T_inf at equal power equal to
    Cheeseman-Bennett over h/R = 0.5 ... 3 (paper, Fig. 9a), least squares.
 3. hull.ground.G (m = 0 row) and B = G: hover lift loss of the hull, Delta L/L_inf, from the
    single-jet suckdown correlation (Wyatt, paper Ref. 10) over h/R = 1 ... 4 (its data
    range h/D_j = 0.5 ... 2), least squares on the single term tau^2 (the correlation's
    (h/D_j)^-2 is the leading order of tau^2 = (R/4h)^2 + ...; a cubic in tau would fit the
    range as well but extrapolates to a suckdown of ten times the hull lift at h = 0).
 4. rotor_ground.shroud_image_factor: the shrouded vehicle hovers at h/R = 1 with 10 % less
    power than out of ground effect (paper, discussion of Fig. 11h).
 5. hull.X1, hull.X2, hull.M1, hull.M2 (forward flight, Eq. aero_coeff), least squares on
    level-flight trims out of ground effect: pitch -35 deg at 24 m/s (paper: the h/R = 1
    trims end near 24 m/s at theta ~ 35 deg, and pitch varies little with h/R), hull trim
    moment 100 N m at 10 m/s and 180 N m at 20 m/s (Ref. 1 as quoted in the paper) and
    220 N m at 28 m/s (rising through 0-30 m/s as in Ref. 1, about the 200 N m maximum of
    the Cypher, Ref. 26).  X2 (the V^2 drag) is bounded to [-0.35, -0.05], a frontal drag
    coefficient of at most about 1 on the hull's 0.95 m^2 frontal area.
 7. rotor_ground.dynamic_series: the dynamic ground effect's dphi/dh / w_D as 2 tau^2 (the
    exact far field of an image point source) + c3 tau^3 + c4 tau^4 + c5 tau^5, least squares
    (relative) on the distributed actuator disk and its image (reference.py), h/R 0.25-20.
    Independent of the other stages (run first).
 8. shroud.image_inplane_factor: the fraction of the ground image's in-plane velocity and
    cross-disk non-uniformity passing the duct, so that at V = 0 the shrouded C_XT and C_mT
    slopes are half the free rotor's at h/R 1-2 (paper, Fig. 10b-c: "an important slope
    reduction ... caused by the shroud induced velocity"; run after stage 4).
 6. hull.ground.R = [[0, -r, -r], [0, r/2, r/2], [0, 0, 0]]: a ground pitch stiffness
    R_0 w_D^2 + R_1 V w_D = R_0 w_D (w_D - V/2) that fades with k and vanishes at k = 2 (the
    wake swept back behind the hull).  The paper states that at h/R ~ 0.5 and low speed
    all modes are stable because C_m,theta (and C_mT,theta, C_l,phi, ...) are negative: r is
    the value at which the least stable mode other than the (neutral) spiral has a real
    part of -0.005 1/s over V = 0, 5, 10 m/s at h/R = 0.5 (the margin saturates near -0.02
    for larger r, so the smallest r that stabilises is taken).

Whole-set fit (``--whole-set``): the stages above fit each free parameter to its own
target; the whole set then moves the parameters that the paper's statements (rather than a
physical reference) set -- hull.X1, X2, M1, M2, the ground pitch stiffness r,
rotor_ground.shroud_image_factor and shroud.image_inplane_factor -- against every entry of
the conformance report at once (shroudfan_sim/analysis/conformance/): a pattern search that
maximises the number of holding entries (ties: the smaller staged-target residual), each
round evaluating the 2 n neighbours on a Dask cluster (embedded LocalCluster, or
--scheduler).  Kept out of it: the Cheeseman-Bennett fit of the free rotor (stage 2), the
25 % static shroud gain (stage 1) and the physical references (stages 1b, 3, 7).
``--terms M,D`` sets hull.momentum_drag and hull.duct_lift_power for the run (default: the
file's values).
At the end it prints, for each parameter moved one step either way from the point found,
the entries that start and stop holding (which statements pull against which), and with
--write it writes the point if it holds more entries than the file's values.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys

import numpy as np
from scipy.optimize import brentq, least_squares

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from shroudfan_sim.model.slots import OUT  # noqa: E402
from shroudfan_sim.model import params as prm  # noqa: E402
from shroudfan_sim.analysis import reference as ref  # noqa: E402
from shroudfan_sim.model import trim  # noqa: E402
from shroudfan_sim.model.ground import tau_of  # noqa: E402
from shroudfan_sim.model.vehicle import Vehicle  # noqa: E402

C_REF = 0.20  # rad, reference collective of the static comparisons
STATIC_GAIN = 0.25  # paper: about 25 % static thrust gain
CLIMB_ADVANCE = 0.05  # axial advance ratio where the gain has halved (chosen)
HR_CB = np.linspace(0.5, 3.0, 11)  # Cheeseman-Bennett fit range
HR_LIFT = np.linspace(1.0, 4.0, 13)
POWER_RATIO_HR1 = 0.90  # paper: 10 % less hover power at h/R = 1


def static_thrusts(params, collective=C_REF, h_over_r=None):
    """(total upward force shrouded, rotor thrust shrouded, rotor thrust free) at V = 0."""
    sh = Vehicle(params, shrouded=True)
    fr = Vehicle(params, shrouded=False)
    t_sh, out = trim.vertical_force(sh, collective, h_over_r)
    t_fr, _ = trim.vertical_force(fr, collective, h_over_r)
    return t_sh, out[OUT.I.rot_thrust], t_fr


def tune_z0(params):
    p1 = params.with_overrides({"hull.Z0": -1.0})
    total, rotor, _ = static_thrusts(p1)
    hull_per_unit = total - rotor
    return -STATIC_GAIN * rotor / hull_per_unit


def climb_gain(params, advance=CLIMB_ADVANCE, collective=C_REF):
    vc = advance * params.omega * params.R
    sh = trim.vertical_force(Vehicle(params, True), collective, speed_axial=vc)[0]
    fr = trim.vertical_force(Vehicle(params, False), collective, speed_axial=vc)[0]
    return sh / fr - 1.0


def tune_z1(params):
    f = lambda z1: climb_gain(params.with_overrides({"hull.Z1": z1})) - 0.5 * STATIC_GAIN  # noqa: E731
    return brentq(f, -5.0, 5.0, xtol=1e-8)


def tune_image(params):
    target = ref.cheeseman_bennett(HR_CB)

    def resid(g):
        fr = Vehicle(
            params.with_overrides({"rotor_ground.image_strength": list(g)}), shrouded=False
        )
        return np.array([trim.thrust_ratio_equal_power(fr, h) for h in HR_CB]) - target

    sol = least_squares(resid, x0=[0.0, 2.5, 0.0], bounds=([0, 0, -20], [20, 20, 20]), x_scale=1.0)
    return sol.x, resid(sol.x)


def lift_loss_target(params, h_over_r):
    v = params.values
    D, d = v["geometry.overall_diameter"], v["geometry.rotor_diameter"]
    sp = math.pi * (D * D - d * d) / 4.0
    aj = math.pi * d * d / 4.0
    h_over_dj = np.asarray(h_over_r) * (0.5 * d) / d
    # Delta L / T of the correlation, T the whole system's thrust; hull share of T:
    hull_share = STATIC_GAIN / (1.0 + STATIC_GAIN)
    return ref.jet_suckdown(h_over_dj, sp, aj) / hull_share  # Delta L_hull / L_hull,inf


def tune_lift_loss(params):
    z0 = params.values["hull.Z0"]
    taus = np.array([tau_of(h) for h in HR_LIFT])
    basis = (taus**2 / z0)[:, None]  # Delta Z / Z_inf = G_02 tau^2 / Z0
    target = lift_loss_target(params, HR_LIFT)
    coef, *_ = np.linalg.lstsq(basis, target, rcond=None)
    return np.array([0.0, coef[0], 0.0]), basis @ coef - target


def hover_power_ratio(params, h_over_r=1.0):
    sh = Vehicle(params, shrouded=True)
    a = trim.hover(sh, h_over_r)
    b = trim.hover(sh, None)
    return a.power_W / b.power_W


def tune_shroud_image(params):
    f = lambda s: (
        hover_power_ratio(params.with_overrides({"rotor_ground.shroud_image_factor": s}))
        - POWER_RATIO_HR1
    )  # noqa: E731
    return brentq(f, 0.5, 8.0, xtol=1e-6)


FWD_SPEEDS = [0.0, 5.0, 10.0, 15.0, 20.0, 24.0, 28.0]
FWD_KEYS = ["hull.X1", "hull.M1", "hull.M2", "hull.X2"]


def forward_residual(params, x):
    res = trim.sweep(Vehicle(params.with_overrides(dict(zip(FWD_KEYS, x)))), FWD_SPEEDS)
    d = {r.condition.speed: r for r in res}
    return np.array(
        [
            (d[24.0].euler[1] - math.radians(-35.0)) / math.radians(3.0),
            (d[10.0].hull_pitch_moment_Nm - 100.0) / 30.0,
            (d[20.0].hull_pitch_moment_Nm - 180.0) / 30.0,
            (d[28.0].hull_pitch_moment_Nm - 220.0) / 30.0,
        ]
    ), res


def tune_forward(params):
    x0 = [params.values[k] for k in FWD_KEYS]
    sol = least_squares(
        lambda x: forward_residual(params, x)[0],
        x0,
        x_scale=[0.3, 0.3, 0.1, 0.1],
        bounds=([-5, -5, -5, -0.35], [5, 5, 5, -0.05]),
    )
    return sol.x, forward_residual(params, sol.x)


DYN_HR = np.concatenate(
    [np.linspace(0.25, 1.0, 16), np.linspace(1.1, 4.0, 15), [5.0, 6.0, 8.0, 10.0, 15.0, 20.0]]
)


def tune_dynamic_series():
    f = np.array([ref._disk_image_kernel(h) / 4.0 for h in DYN_HR])  # dphi/dh / w_D (R = 1)
    t = np.array([tau_of(h) for h in DYN_HR])
    A = np.stack([t**3, t**4, t**5], axis=1) / f[:, None]
    c, *_ = np.linalg.lstsq(A, (f - 2.0 * t**2) / f, rcond=None)
    fit = 2.0 * t**2 + np.stack([t**3, t**4, t**5], axis=1) @ c
    return c, float(np.max(np.abs(fit / f - 1.0)))


STAB_SPEEDS = (0.0, 5.0, 10.0)
STAB_MARGIN = -0.005


def least_stable(params, h_over_r=0.5, speeds=STAB_SPEEDS):
    from shroudfan_sim.model import stability

    veh = Vehicle(params)
    worst = -math.inf
    for V in speeds:
        tr = trim.trim(veh, trim.TrimCondition(speed=V, h_over_r=h_over_r))
        _, ms = stability.modes(veh, tr)
        worst = max(worst, max(m.eigenvalue.real for m in ms if m.name != "Sp"))
    return worst


def _r_table(r):
    return [[0.0, -r, -r], [0.0, 0.5 * r, 0.5 * r], [0.0, 0.0, 0.0]]


def tune_ground_pitch_stiffness(params):
    def f(r):
        return least_stable(params.with_overrides({"hull.ground.R": _r_table(r)})) - STAB_MARGIN

    return brentq(f, 0.5, 5.0, xtol=1e-4)


# ---------------------------------------------------------------------------------------
_LEAF = re.compile(r"^(\s*)([A-Za-z0-9_]+): \{value: (.*?), unit: ")
_GROUP = re.compile(r"^(\s*)([A-Za-z0-9_]+):\s*(#.*)?$")


def _fmt(v):
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return f"{float(v):.6g}"


def write_values(path, new_values: dict):
    lines = open(path, encoding="utf-8").read().split("\n")
    stack = []
    done = set()
    for i, line in enumerate(lines):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        m = _LEAF.match(line) or _GROUP.match(line)
        if not m:
            continue
        indent = len(m.group(1))
        while stack and stack[-1][0] >= indent:
            stack.pop()
        key = ".".join([k for _, k in stack] + [m.group(2)])
        if _LEAF.match(line):
            if key in new_values:
                start, end = m.span(3)
                lines[i] = line[:start] + _fmt(new_values[key]) + line[end:]
                done.add(key)
        else:
            stack.append((indent, m.group(2)))
    missing = set(new_values) - done
    if missing:
        raise SystemExit(f"keys not found in {path}: {sorted(missing)}")
    open(path, "w", encoding="utf-8").write("\n".join(lines))


def report(params):
    t_sh, t_rot, t_fr = static_thrusts(params)
    print(
        f"static thrust at collective {C_REF} rad: shrouded {t_sh:.1f} N (rotors {t_rot:.1f} N), "
        f"free rotors {t_fr:.1f} N, gain {100 * (t_sh / t_fr - 1):.1f} %"
    )
    fr = Vehicle(params, shrouded=False)
    sh = Vehicle(params, shrouded=True)
    for h in (0.5, 1.0, 2.0, 3.0):
        print(
            f"  h/R={h}: free-rotor T/T_inf (equal power) "
            f"{trim.thrust_ratio_equal_power(fr, h):.4f}, "
            f"shrouded rotors {trim.thrust_ratio_equal_power(sh, h):.4f}, Cheeseman-Bennett "
            f"{float(ref.cheeseman_bennett(h)):.4f}, Hayden {float(ref.hayden(h)):.4f}"
        )
    oge = trim.hover(sh, None)
    print(
        f"hover OGE at {params.values['mass.weight']:.0f} N: collective {oge.collective:.4f} rad, "
        f"power {oge.power_W / 1000:.2f} kW of {params.power_available / 1000:.2f} kW available, "
        f"rotor thrust {oge.rotor_thrust_N:.1f} N, hull lift {oge.hull_lift_N:.1f} N"
    )
    for h in (0.5, 1.0, 2.0):
        t = trim.hover(sh, h)
        print(
            f"  hover h/R={h}: power ratio {t.power_W / oge.power_W:.3f}, "
            f"hull lift {t.hull_lift_N:.1f} N"
        )


SLOPE_RATIO = 0.5  # paper, Fig. 10b-c: "an important slope reduction" read as one half


def slope_ratios(params):
    """Shrouded over free d(X_T)/dtheta and d(M_T)/dtheta at V = 0, h/R 1 and 2."""
    from shroudfan_sim.analysis.conformance import pitch_slopes

    sh, fr = Vehicle(params), Vehicle(params, shrouded=False)
    c = trim.hover(sh).collective
    out = []
    for h in (1.0, 2.0):
        a, b = pitch_slopes(sh, h, c), pitch_slopes(fr, h, c)
        out += [a[0] / b[0], a[1] / b[1]]
    return np.array(out)


def tune_image_inplane(params):
    """8. shroud.image_inplane_factor: the mean shrouded/free slope ratio of C_XT and C_mT at
    h/R 1-2 equal to SLOPE_RATIO (bisection; the ratios grow monotonically with the factor)."""

    def f(k):
        p = params.with_overrides({"shroud.image_inplane_factor": k})
        return float(np.mean(slope_ratios(p))) - SLOPE_RATIO

    k = round(brentq(f, 0.01, 1.0, xtol=1e-4), 3)
    return k, slope_ratios(params.with_overrides({"shroud.image_inplane_factor": k}))


# --- whole-set fit ----------------------------------------------------------------------
# (name, relative step, bounds): the parameters the paper's statements set
WHOLE = [
    ("hull.X1", 0.25, (-5.0, 5.0)),
    ("hull.M1", 0.25, (-5.0, 5.0)),
    ("hull.M2", 0.25, (-5.0, 5.0)),
    ("hull.X2", 0.25, (-0.35, -0.05)),
    ("ground_pitch_stiffness", 0.25, (0.0, 20.0)),
    ("rotor_ground.shroud_image_factor", 0.15, (0.5, 8.0)),
    ("shroud.image_inplane_factor", 0.25, (0.01, 1.0)),
]
TERMS = ("hull.momentum_drag", "hull.duct_lift_power")


def whole_overrides(x):
    """vehicle.yaml overrides of a whole-set point {name: value}."""
    out = {}
    for k, v in x.items():
        if k == "ground_pitch_stiffness":
            out["hull.ground.R"] = _r_table(float(v))
        else:
            out[k] = float(v)
    return out


def whole_start(params):
    """The file's whole-set point {name: value} (r from hull.ground.R, _r_table's inverse)."""
    v = params.values
    r = -float(np.asarray(v["hull.ground.R"])[0][1])
    return {k: r if k == "ground_pitch_stiffness" else float(v[k]) for k, _, _ in WHOLE}


def staged_residual(params):
    """The staged targets together (stages 4, 5, 6, 8), normalised: a tie-break between
    points that hold as many entries."""
    fres, _ = forward_residual(params, [params.values[k] for k in FWD_KEYS])
    r = list(fres)
    r.append((hover_power_ratio(params) - POWER_RATIO_HR1) / 0.01)
    r.append((float(np.mean(slope_ratios(params))) - SLOPE_RATIO) / 0.1)
    r.append(max(0.0, least_stable(params) - STAB_MARGIN) / 0.01)
    return float(np.sqrt(np.mean(np.square(r))))


def evaluate_point(path, overrides):
    """(holding ids, {id: reason}, staged residual) of the conformance set at a point (run on
    a worker)."""
    from shroudfan_sim.analysis import conformance as conf

    params = prm.load(path).with_overrides(overrides)
    entries, _ = conf.run(params)
    try:
        res = staged_residual(params)
    except Exception:  # noqa: BLE001 - a point where a staged target has no trim
        res = math.inf
    return (
        sorted(e.id for e in entries if e.holds),
        {e.id: e.reason for e in entries},
        res,
    )


def _score(ev):
    return (len(ev[0]), -ev[2])


def _neighbours(x, steps):
    out = []
    for (k, _, (lo, hi)), s in zip(WHOLE, steps):
        for sign in (+1, -1):
            v = x[k] * (1.0 + sign * s) if x[k] != 0.0 else sign * s
            v = min(hi, max(lo, v))
            if v != x[k]:
                y = dict(x)
                y[k] = v
                out.append((k, sign, y))
    return out


def whole_set_search(client, path, terms, rounds=4, min_step=0.03, log=print):
    """Pattern search over WHOLE from the file's values, with TERMS set to ``terms``;
    returns (point, its evaluation, [(name, sign, point, evaluation)] of the last round's
    neighbours, [(point, evaluation)] of every point evaluated)."""
    fixed = dict(zip(TERMS, terms))
    x = whole_start(prm.load(path))

    def ov(y):
        return {**fixed, **whole_overrides(y)}

    best = client.submit(evaluate_point, path, ov(x), pure=False).result()
    log(f"start: {len(best[0])} entries hold, staged residual {best[2]:.3g}")
    steps = [s for _, s, _ in WHOLE]
    last = []
    history = [(x, best)]
    for rnd in range(rounds):
        nb = _neighbours(x, steps)
        evs = client.gather(
            [client.submit(evaluate_point, path, ov(y), pure=False) for _, _, y in nb]
        )
        last = [(k, sgn, y, ev) for (k, sgn, y), ev in zip(nb, evs)]
        history += [(y, ev) for _, _, y, ev in last]
        top = max(last, key=lambda t: _score(t[3]))
        for k, sgn, y, ev in last:
            log(
                f"  round {rnd + 1}: {k} {'+' if sgn > 0 else '-'}: {len(ev[0])} hold, "
                f"residual {ev[2]:.3g}"
            )
        if _score(top[3]) > _score(best):
            x, best = top[2], top[3]
            log(f"round {rnd + 1}: moved {top[0]} to {x[top[0]]:.6g}: {len(best[0])} hold")
        else:
            steps = [s / 2.0 for s in steps]
            log(f"round {rnd + 1}: no neighbour better; steps halved")
            if max(steps) < min_step:
                break
    return x, best, last, history


def conflict_lines(x, best, history):
    """Markdown rows: each entry that departs at the point found, the best evaluated point
    where it holds and the entries that point loses (what pulls against it)."""
    hold = set(best[0])
    rows = [
        "| departs at the point | best point holding it (entries) | moved from the point "
        "| it loses |",
        "|---|---|---|---|",
    ]
    for i in sorted(set(best[1]) - hold):
        pts = [(y, ev) for y, ev in history if i in ev[0]]
        if not pts:
            rows.append(f"| `{i}` ({best[1][i]}) | none of the {len(history)} points | | |")
            continue
        y, ev = max(pts, key=lambda t: _score(t[1]))
        moved = ", ".join(f"{k} {x[k]:.4g} -> {y[k]:.4g}" for k in x if y[k] != x[k])
        lost = ", ".join(f"`{j}` ({ev[1][j]})" for j in sorted(hold - set(ev[0]))) or "-"
        rows.append(f"| `{i}` ({best[1][i]}) | {len(ev[0])} | {moved} | {lost} |")
    return rows


def tradeoff_lines(x, best, last):
    """Markdown rows: each neighbour of the point found, the entries it gains and loses."""
    hold = set(best[0])
    rows = [
        "| parameter moved | to | entries holding | starts holding | stops holding |",
        "|---|---|---|---|---|",
    ]
    for k, sgn, y, ev in last:
        now = set(ev[0])
        gain = ", ".join(f"`{i}` ({ev[1][i]})" for i in sorted(now - hold)) or "-"
        lose = ", ".join(f"`{i}` ({ev[1][i]})" for i in sorted(hold - now)) or "-"
        rows.append(
            f"| {k} {'+' if sgn > 0 else '-'} | {y[k]:.4g} (from {x[k]:.4g}) | {len(now)} "
            f"| {gain} | {lose} |"
        )
    return rows


def main_whole_set(args, path):
    from shroudfan_sim.scenarios.campaign import dask_client

    # the workers import shroudfan_sim from this tree, not an installed copy
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    os.environ["PYTHONPATH"] = os.pathsep.join(
        [root] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    )
    if args.terms is None:  # the file's own
        terms = [float(prm.load(path).values[k]) for k in TERMS]
    else:
        terms = [float(t) for t in args.terms.split(",")]
    client, cluster = dask_client(args.scheduler, args.workers)
    try:
        x, best, last, history = whole_set_search(client, path, terms, rounds=args.rounds)
        file_ev = client.submit(evaluate_point, path, {}, pure=False).result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    print(
        f"\nwhole set, terms {dict(zip(TERMS, terms))}: {len(best[0])} entries hold "
        f"(the file's values: {len(file_ev[0])}); point:"
    )
    for k, v in x.items():
        print(f"  {k} = {v:.6g}")
    gained = sorted(set(best[0]) - set(file_ev[0]))
    lost = sorted(set(file_ev[0]) - set(best[0]))
    print(f"against the file's values: starts holding {gained}, stops holding {lost}")
    print("\none step from the point:\n" + "\n".join(tradeoff_lines(x, best, last)))
    print(
        "\nwhat pulls against the departing entries:\n"
        + "\n".join(conflict_lines(x, best, history))
    )
    if args.write:
        if len(best[0]) > len(file_ev[0]):
            new = {**dict(zip(TERMS, terms)), **whole_overrides(x)}
            write_values(path, new)
            print(f"written to {path}")
        else:
            print("not written: the point holds no more entries than the file's values")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", default=None)
    ap.add_argument("--write", action="store_true")
    ap.add_argument("--whole-set", action="store_true", help="the whole-set fit (see above)")
    ap.add_argument(
        "--terms",
        default=None,
        help="hull.momentum_drag,hull.duct_lift_power (default: the file's)",
    )
    ap.add_argument("--rounds", type=int, default=4)
    ap.add_argument("--scheduler", default=None, help="a Dask scheduler address")
    ap.add_argument("--workers", type=int, default=None)
    args = ap.parse_args(argv)
    path = args.config or prm.default_config_path()
    if args.whole_set:
        return main_whole_set(args, path)
    params = prm.load(path)
    new = {}

    c, err = tune_dynamic_series()
    new["rotor_ground.dynamic_series"] = list(c)
    params = params.with_overrides(new)
    print(
        f"7. rotor_ground.dynamic_series = {np.round(c, 6).tolist()}  "
        f"(max relative error {err:.3f} vs the "
        "distributed actuator disk, h/R 0.25-20)"
    )

    z0 = tune_z0(params)
    new["hull.Z0"] = z0
    params = params.with_overrides(new)
    print(f"1. hull.Z0 = {z0:.6g}")

    z1 = tune_z1(params)
    new["hull.Z1"] = z1
    params = params.with_overrides(new)
    print(
        f"1b. hull.Z1 = {z1:.6g} (gain at advance ratio {CLIMB_ADVANCE}: "
        f"{100 * climb_gain(params):.1f} %)"
    )

    g, res = tune_image(params)
    new["rotor_ground.image_strength"] = list(g)
    params = params.with_overrides(new)
    print(
        f"2. rotor_ground.image_strength = {np.round(g, 6).tolist()}  "
        f"(CB residual rms {np.sqrt(np.mean(res**2)):.2e}, max {np.abs(res).max():.2e})"
    )

    G, res = tune_lift_loss(params)
    Gtab = np.zeros((3, 3))
    Gtab[0] = G
    new["hull.ground.G"] = Gtab.tolist()
    new["hull.ground.B"] = Gtab.tolist()
    params = params.with_overrides(new)
    print(
        f"3. hull.ground.G[0] = B[0] = {np.round(G, 6).tolist()}  "
        f"(lift-loss residual rms {np.sqrt(np.mean(res**2)):.3f}, "
        f"max {np.abs(res).max():.3f} of Delta L/L_inf)"
    )

    s = tune_shroud_image(params)
    new["rotor_ground.shroud_image_factor"] = s
    params = params.with_overrides(new)
    print(f"4. rotor_ground.shroud_image_factor = {s:.6g}")

    kimg, ratios = tune_image_inplane(params)
    new["shroud.image_inplane_factor"] = kimg
    params = params.with_overrides(new)
    print(
        f"8. shroud.image_inplane_factor = {kimg:.6g}  (shrouded/free slopes of C_XT, C_mT at "
        f"h/R 1, 2: {np.round(ratios, 3).tolist()})"
    )

    x, (fres, sweep) = tune_forward(params)
    new.update(dict(zip(FWD_KEYS, x)))
    params = params.with_overrides(new)
    print(
        "5. "
        + ", ".join(f"{k} = {v:.6g}" for k, v in zip(FWD_KEYS, x))
        + f"  (normalised residuals {np.round(fres, 3).tolist()})"
    )
    for r in sweep:
        print(
            f"   V {r.condition.speed:4.0f} m/s: pitch {math.degrees(r.euler[1]):6.1f} deg, "
            "hull moment "
            f"{r.hull_pitch_moment_Nm:6.1f} N m, collective {r.controls[2]:.4f}, "
            f"long. cyclic {r.controls[1]:+.4f} rad, "
            f"power {r.power_W / 1000:.2f} kW, k {r.k:.3f}"
        )

    r = tune_ground_pitch_stiffness(params)
    new["hull.ground.R"] = _r_table(r)
    params = params.with_overrides(new)
    print(
        f"6. hull.ground.R = {_r_table(round(r, 6))}  (least stable non-spiral mode at h/R = 0.5: "
        f"{least_stable(params):+.4f} 1/s)"
    )

    report(params)
    if args.write:
        write_values(path, new)
        print(f"written to {path}")


if __name__ == "__main__":
    main()
