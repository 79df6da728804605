"""The deck landing's report from the true motion of N vehicles (TouchdownMonitor): touchdown
time, sink rate and speed along the deck relative to the deck at first contact, position
error from the spot, tilt and yaw relative to the deck, peak gear load, bounce, rim strike,
slide and tip on the deck, early contact, ditching, capsize; pass or fail against the limits
of config/landing.yaml with the reasons, each failure named (``failed``: FAILURES' names, one
per text of ``failures``); its text (report_text) and time histories (HISTORY,
record_history, history_of, write_history_csv).  The model-only landing (landing.fly_batch)
and the ROS one (nodes.deck_landing.Referee) both judge with this one monitor.

What happened is named whenever it happens, touchdown or not: a capsize, a rim strike, a
ditching, an early contact (any contact point, feet or hull rim, on the deck before the
final descent), a divergence.  A capsize is the vehicle on the deck (a foot or the rim on
it) tilted from the deck normal beyond its static rollover angle (rollover_angle: the tilt
at which the c.g. is over the edge of the feet's polygon, from contact.gear_points of the
vehicle file: 64.4 deg for the paper vehicle's feet at +-0.46 m, 0.22 m below the c.g.),
inverted included; beyond it the vehicle does not right itself on its gear.  The landing is
judged when it capsizes (the monitor is done).  limits.tip (20 deg, config/landing.yaml) is
the smaller tilt on the deck a landing may not exceed; a capsize is beyond both.  A vehicle
that turns over in flight (tilt from the deck normal beyond 90 deg, a loss of control) is
named too ("inverted"), whether or not it rights itself before it comes down.

The sink-rate and the load limits are two criteria, each from its own requirement:
limits.sink_rate of config/landing.yaml (1.98 m/s) is the contact velocity of the limit drop
test of 14 CFR 27.725 (the 8 in minimum drop height), the sink rate the gear is shown to take;
the load limit is the gear's own limit load, contact.gear_limit_load_factor of
config/vehicle.yaml (3.6): a reaction factor, peak normal gear load / weight, not less than the
27.725 drop of this gear (27.473(b); gear_limit_load: 3.53 with the 27.473(a) rotor lift of
2/3 W), fixed in the vehicle file.  The peak load of a landing comes from the legs' stroke
(model/contact.py), so the two part: a tilted or rolling vehicle that strikes one leg hard can
bottom it at a low sink rate of its c.g., a level one can sink faster than the limit and
spread the load over four legs."""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np

from ..control.deck_autopilot import Phase
from ..model.atmosphere import G0
from ..model.contact import contact_points, gear_law, normal_law
from ..model.frames import euler_from_dcm_batch, quat_to_dcm_batch, tilt_from_dcm
from ..model.jit import njit
from ..model.slots import STATE


def gear_limit_load(vehicle, sink_rate, lift=2.0 / 3.0, dt=1e-4):
    """Peak normal load (N) of the gear in a level drop onto a fixed deck, all feet at once,
    contact at ``sink_rate`` (m/s) with a rotor lift of ``lift`` times the weight through the
    impact (14 CFR 27.473(a): at most 2/3): the limit drop test of 14 CFR 27.725 of the gear
    model (contact.normal_law of each leg), integrated with the semi-implicit Euler step
    ``dt`` (s) to the end of the compression."""
    P = vehicle.P
    v = vehicle.params.values
    n = len(np.asarray(v["contact.gear_points"]))
    W = v["mass.weight"]
    m = W / G0
    law = gear_law(P)[0]
    s, sd, peak = 0.0, float(sink_rate), 0.0
    while sd > 0.0:
        f = n * normal_law(s, sd, law) if s > 0.0 else 0.0
        peak = max(peak, f)
        sd += (W * (1.0 - lift) - f) / m * dt  # m s'' = W - L - F (Newton, the drop mass)
        s += sd * dt
    return peak


# the names of the failures (the report's ``failed``), in the order they are listed
FAILURES = (
    "diverged",
    "ditched",
    "capsized",
    "inverted",
    "rim_strike",
    "early_contact",
    "no_touchdown",
    "sink_rate",
    "lateral_speed",
    "position_error",
    "attitude",
    "bounce",
    "slide",
    "tip",
    "gear_load",
)


def rollover_angle(values):
    """The vehicle's static rollover angle (rad) on a flat deck: the smallest tilt at which
    its c.g. is over an edge of the feet's polygon (contact.gear_points, body FRD from the
    c.g.: the distance from the c.g.'s projection to the nearest edge over the c.g.'s height
    above the feet's plane)."""
    feet = np.asarray(values["contact.gear_points"], dtype=float)
    xy = feet[:, :2]
    centre = xy.mean(axis=0)
    order = np.argsort(np.arctan2(xy[:, 1] - centre[1], xy[:, 0] - centre[0]))
    poly = xy[order]
    dist = math.inf
    for a, b in zip(poly, np.roll(poly, -1, axis=0)):
        e = b - a
        # distance of the c.g.'s projection (the body origin) from the edge's line
        dist = min(dist, abs(e[0] * (0.0 - a[1]) - e[1] * (0.0 - a[0])) / float(np.hypot(*e)))
    height = float(np.mean(feet[:, 2]))  # the feet's plane below the c.g. (FRD z down)
    return math.atan2(dist, height)


class MonFig(IntEnum):
    """The rows of TouchdownMonitor.figures (each also an attribute of that name)."""

    t_td = 0  # touchdown time
    sink = 1
    lateral = 2
    pos_err = 3
    tilt = 4  # relative to the deck at touchdown
    yaw_err = 5
    peak = 6  # peak gear load
    bounce = 7
    slide = 8
    max_tilt = 9  # on the deck
    max_tilt_contact = 10  # largest tilt with a contact point on the deck
    max_tilt_all = 11  # largest tilt from the deck normal, flying or not
    t_inverted = 12  # when it first turned over (tilt beyond 90 deg)


NAN_FIGURES = (
    MonFig.t_td, MonFig.sink, MonFig.lateral, MonFig.pos_err, MonFig.tilt, MonFig.yaw_err,
    MonFig.t_inverted,
)


class MonFlag(IntEnum):
    """The rows of TouchdownMonitor.flags (each also an attribute of that name)."""

    touch = 0
    airborne = 1
    rim_strike = 2
    diverged = 3
    done = 4
    early = 5  # first contact before the final descent
    ditched = 6  # down in the sea beyond the deck's edges
    contact = 7  # any contact point (feet or rim) on the deck
    capsized = 8  # on the deck beyond the rollover angle


class TouchdownMonitor:
    """The landing figures of N vehicles, accumulated step by step from the true motion."""

    FIELDS = (
        "touchdown",
        "touchdown_time_s",
        "sink_rate_mps",
        "lateral_speed_mps",
        "position_error_m",
        "tilt_deg",
        "yaw_error_deg",
        "peak_gear_load_N",
        "peak_load_factor",
        "bounce_height_m",
        "bounces",
        "rim_strike",
        "slide_m",
        "max_tilt_on_deck_deg",
        "max_tilt_in_contact_deg",
        "forced",
        "early_contact",
        "ditched",
        "capsized",
        "inverted",
        "inverted_time_s",
        "max_tilt_deg",
        "diverged",
    )

    def __init__(self, vehicle, n, cfg):
        self.vehicle = vehicle
        self.cfg = cfg
        self.W = vehicle.params.values["mass.weight"]
        # the gear's limit load (N): its limit load factor x the weight (the module's docstring)
        self.load_factor = vehicle.params.values["contact.gear_limit_load_factor"]
        self.load_limit = self.load_factor * self.W
        self.gear, self.rim = contact_points(vehicle.params.values)
        # farthest contact point from the c.g. (m)
        self.reach = float(np.max(np.linalg.norm(np.vstack([self.gear, self.rim]), axis=1)))
        self.n = n
        # the figures and flags as rows of two tables (the compiled monitor_rows takes them);
        # each attribute below is a view of its row
        self.figures = np.zeros((len(MonFig), n))
        self.flags = np.zeros((len(MonFlag), n), dtype=bool)
        for f in MonFig:
            setattr(self, f.name, self.figures[f])
        for f in MonFlag:
            setattr(self, f.name, self.flags[f])
        for f in NAN_FIGURES:
            self.figures[f] = np.nan
        self.bounces = np.zeros(n, dtype=np.int64)
        self.settle_pos = np.full((n, 3), np.nan)
        self.rollover = rollover_angle(vehicle.params.values)  # rad
        self._fresh = None  # reset_rows' fresh one-vehicle monitor

    def reset_rows(self, rows):
        """Vehicles ``rows`` (indices) back to their state before the first step (a new
        landing in their place: rl/'s autoreset): each per-vehicle array's rows from a fresh
        one-vehicle monitor (the geometry, e.g. the 4 feet or the 12 rim points, is no
        per-vehicle array whatever the number of rows)."""
        fresh = self._fresh
        if fresh is None:  # (a monitor before its first step, kept: read, never written)
            fresh = self._fresh = TouchdownMonitor(self.vehicle, 1, self.cfg)
        rows = np.asarray(rows, dtype=np.int64)
        for name, value in vars(fresh).items():
            mine = getattr(self, name)
            if name in ("figures", "flags"):
                continue  # their rows are the attributes reset here
            if (isinstance(value, np.ndarray) and value.shape[:1] == (1,)
                    and mine.shape[:1] == (self.n,)):
                mine[rows] = value[0]

    def relative(self, X, spot_pos, spot_vel, omega, deck_C):
        """Per vehicle: c.g. position in the deck frame, velocity relative to the deck point
        under it (deck frame), body -> deck matrix, lowest gear and rim heights over the deck."""
        C = quat_to_dcm_batch(X[:, STATE.slice("quat")])
        p = X[:, STATE.slice("position")]
        v = np.einsum("nij,nj->ni", C, X[:, STATE.slice("velocity")])
        r = p - spot_pos
        v_deck = spot_vel + np.cross(omega, r)
        r_d = np.einsum("nji,nj->ni", deck_C, r)
        v_d = np.einsum("nji,nj->ni", deck_C, v - v_deck)
        Crel = np.einsum("nji,njk->nik", deck_C, C)
        # heights of the contact points over the deck (deck z down: height = -z)
        gear_h = -(r_d[:, None, 2] + np.einsum("nij,kj->nki", Crel, self.gear)[..., 2])
        rim_h = -(r_d[:, None, 2] + np.einsum("nij,kj->nki", Crel, self.rim)[..., 2])
        return r_d, v_d, Crel, gear_h.min(axis=1), rim_h.min(axis=1)

    def update(self, t, X, spot_pos, spot_vel, omega, deck_C, contact_force, active, phase, over):
        """One step: ``over`` marks the vehicles over the flight deck (elsewhere the ground is
        the sea: down to it is ditching)."""
        rows = np.arange(self.n)
        args = (X, spot_pos, spot_vel, omega, deck_C, contact_force, active, phase, over)
        return self.update_rows(rows, t, *args)[:4]

    def update_rows(
        self, rows, t, X, spot_pos, spot_vel, omega, deck_C, contact_force, active, phase, over
    ):
        """update() of the vehicles ``rows`` (indices) alone, the arguments being theirs (t:
        one time, or one per row: rl/'s sub-environments each keep their own clock);
        (r_d, v_d, Crel, gear_h, rim_h) of those rows.  One compiled call (monitor_rows)."""
        rows = np.ascontiguousarray(rows, dtype=np.int64)
        m = rows.size
        t = np.ascontiguousarray(np.broadcast_to(np.asarray(t, dtype=float), (m,)))
        r_d, v_d, Crel = np.empty((m, 3)), np.empty((m, 3)), np.empty((m, 3, 3))
        gear_h, rim_h = np.empty(m), np.empty(m)

        def c(a, dtype=float):
            return np.ascontiguousarray(a, dtype=dtype)

        monitor_rows(
            rows, t, c(X), c(spot_pos), c(spot_vel), c(omega), c(deck_C), c(contact_force),
            c(active, bool), c(phase, np.int64), c(over, bool), self.gear, self.rim,
            self.rollover, float(self.cfg["touchdown.settle_time"]), self.flags, self.figures,
            self.bounces, self.settle_pos, r_d, v_d, Crel, gear_h, rim_h,
        )
        return r_d, v_d, Crel, gear_h, rim_h

    def near(self, X, r_d, v_d, Crel, gear_h, rim_h, ahead):
        """Which of these vehicles (the arguments theirs, from update_rows) could reach the deck
        plane or the sea within ``ahead`` seconds: their lowest contact point within a margin
        of twice the distance their c.g. (relative to the deck) and their farthest contact
        point (rotating) cover in that time at their present speeds, plus 0.1 m.  The
        others can touch nothing, strike nothing and ditch nowhere in that time: their
        monitor need not run before its end."""
        speed = np.sqrt(np.einsum("ni,ni->n", v_d, v_d))
        w = X[:, STATE.slice("rates")]
        spin = self.reach * np.sqrt(np.einsum("ni,ni->n", w, w))
        margin = 0.1 + 2.0 * ahead * (speed + spin)
        lowest = np.minimum(gear_h, rim_h)
        height = -X[:, STATE.I.position_d]
        return ~(lowest > margin) | ~(height > 0.5 + margin)

    def report(self, i, forced=False) -> dict:
        """The landing report of vehicle i: figures, limits and pass/fail with the reasons."""
        c = self.cfg
        fig = {
            "touchdown": bool(self.touch[i]),
            "touchdown_time_s": float(self.t_td[i]),
            "sink_rate_mps": float(self.sink[i]),
            "lateral_speed_mps": float(self.lateral[i]),
            "position_error_m": float(self.pos_err[i]),
            "tilt_deg": math.degrees(self.tilt[i]),
            "yaw_error_deg": math.degrees(self.yaw_err[i]),
            "peak_gear_load_N": float(self.peak[i]),
            "peak_load_factor": float(self.peak[i] / self.W),
            "bounce_height_m": float(self.bounce[i]),
            "bounces": int(self.bounces[i]),
            "rim_strike": bool(self.rim_strike[i]),
            "slide_m": float(self.slide[i]),
            "max_tilt_on_deck_deg": math.degrees(self.max_tilt[i]),
            "max_tilt_in_contact_deg": math.degrees(self.max_tilt_contact[i]),
            "forced": bool(forced),
            "early_contact": bool(self.early[i]),
            "ditched": bool(self.ditched[i]),
            "capsized": bool(self.capsized[i]),
            "inverted": bool(np.isfinite(self.t_inverted[i])),
            "inverted_time_s": float(self.t_inverted[i]),
            "max_tilt_deg": math.degrees(self.max_tilt_all[i]),
            "diverged": bool(self.diverged[i]),
        }
        fails = []  # (name, text)
        if self.diverged[i]:
            fails.append(("diverged", "the simulation diverged"))
        if self.ditched[i]:
            fails.append(("ditched", "the vehicle came down in the sea beyond the flight deck"))
        if self.capsized[i]:
            fails.append((
                "capsized",
                f"the vehicle capsized on the deck: tilted {fig['max_tilt_in_contact_deg']:.0f} "
                f"deg from the deck normal, beyond its rollover angle "
                f"{math.degrees(self.rollover):.1f} deg",
            ))
        if np.isfinite(self.t_inverted[i]) and not self.capsized[i]:
            fails.append((
                "inverted",
                f"the vehicle turned over in flight at {self.t_inverted[i]:.2f} s (tilt "
                f"{fig['max_tilt_deg']:.0f} deg from the deck normal)",
            ))
        if self.rim_strike[i]:
            fails.append(("rim_strike", "the hull rim struck the deck"))
        if self.early[i]:
            fails.append((
                "early_contact", "the deck was struck before the final descent (deck motion)"
            ))
        if not self.touch[i]:
            if not self.ditched[i]:
                fails.append(("no_touchdown", "no touchdown within the scenario time"))
        else:
            for name, key, lim, what, scale, unit in (
                ("sink_rate", "sink_rate_mps", "limits.sink_rate", "relative sink rate", 1.0,
                 "m/s"),
                ("lateral_speed", "lateral_speed_mps", "limits.lateral_speed",
                 "speed along the deck", 1.0, "m/s"),
                ("position_error", "position_error_m", "limits.position_error",
                 "position error", 1.0, "m"),
                ("attitude", "tilt_deg", "limits.attitude", "tilt relative to the deck",
                 180 / math.pi, "deg"),
                ("bounce", "bounce_height_m", "limits.bounce_height", "bounce", 1.0, "m"),
                ("slide", "slide_m", "limits.slide", "slide on the deck", 1.0, "m"),
                ("tip", "max_tilt_on_deck_deg", "limits.tip", "tilt on the deck", 180 / math.pi,
                 "deg"),
            ):
                val, L = fig[key], c[lim] * scale
                if not val <= L:
                    fails.append(
                        (name, f"{what} {val:.3g} {unit} beyond the limit {L:.3g} {unit}")
                    )
            if not fig["peak_gear_load_N"] <= self.load_limit:
                fails.append((
                    "gear_load",
                    f"peak gear load {fig['peak_load_factor']:.3g} W beyond the gear's limit "
                    f"load {self.load_factor:.3g} W",
                ))
        limits = {k.split(".", 1)[1]: float(v) for k, v in c.items() if k.startswith("limits.")}
        limits["peak_load_factor"] = self.load_factor
        limits["rollover_angle"] = self.rollover
        return {
            "figures": fig,
            "limits": limits,
            "passed": not fails,
            "failures": [text for _, text in fails],
            "failed": [name for name, _ in fails],
        }


HISTORY = (
    "t",
    "height_m",
    "feet_height_m",
    "sink_rate_mps",
    "lateral_speed_mps",
    "tilt_deg",
    "roll_rel_deg",
    "pitch_rel_deg",
    "deck_heave_m",
    "phase",
    "collective_rad",
    "contact_force_N",
    "x_deck_m",
    "y_deck_m",
)


def record_history(h, t, r_d, v_d, Crel, gear_h, phase, collective, contact, spot_pos):
    """Append one sample of N vehicles to the history lists ``h`` (keys HISTORY)."""
    eul = euler_from_dcm_batch(Crel)  # body relative to the deck
    tilt = tilt_from_dcm(Crel)
    h["t"].append(t)
    h["height_m"].append(-r_d[:, 2].copy())
    h["feet_height_m"].append(gear_h.copy())
    h["sink_rate_mps"].append(v_d[:, 2].copy())
    h["lateral_speed_mps"].append(np.hypot(v_d[:, 0], v_d[:, 1]))
    h["tilt_deg"].append(np.degrees(tilt))
    h["roll_rel_deg"].append(np.degrees(eul[:, 0]))
    h["pitch_rel_deg"].append(np.degrees(eul[:, 1]))
    h["deck_heave_m"].append(-spot_pos[:, 2].copy())
    h["phase"].append(np.array(phase, copy=True))
    h["collective_rad"].append(np.array(collective, dtype=float, copy=True))
    h["contact_force_N"].append(np.array(contact, dtype=float, copy=True))
    h["x_deck_m"].append(r_d[:, 0].copy())
    h["y_deck_m"].append(r_d[:, 1].copy())


def history_of(h, i):
    """The history of vehicle i (arrays)."""
    return {k: (np.asarray(v) if k == "t" else np.asarray(v)[:, i]) for k, v in h.items()}


def report_text(report: dict) -> str:
    """The landing report as a few lines of text."""
    i, f, lim = report["inputs"], report["figures"], report["limits"]
    head = (
        f"deck landing: sea state {i['sea_state']}, wind over deck {i['wod_speed']:g} m/s "
        f"from {i['wod_direction']:g} deg, seed {i['seed']}: "
        + ("PASS" if report["passed"] else "FAIL")
    )
    if not f["touchdown"]:
        return head + "\n  " + "\n  ".join(report["failures"])
    lines = [
        head,
        f"  touchdown at {f['touchdown_time_s']:.2f} s"
        + (" (forced: no quiescent deck within the wait)" if f["forced"] else ""),
        f"  relative sink rate {f['sink_rate_mps']:.2f} m/s (limit {lim['sink_rate']:g})",
        f"  speed along the deck {f['lateral_speed_mps']:.2f} m/s "
        f"(limit {lim['lateral_speed']:g})",
        f"  position error {f['position_error_m']:.2f} m (limit {lim['position_error']:g})",
        f"  tilt relative to the deck {f['tilt_deg']:.1f} deg "
        f"(limit {math.degrees(lim['attitude']):.0f}), yaw error {f['yaw_error_deg']:.1f} deg",
        f"  peak gear load {f['peak_gear_load_N']:.0f} N = {f['peak_load_factor']:.2f} W "
        f"(limit {lim['peak_load_factor']:.1f} W)",
        f"  bounce {f['bounce_height_m'] * 100:.1f} cm ({f['bounces']} lift-offs), "
        f"slide {f['slide_m'] * 100:.1f} cm, largest tilt on the deck "
        f"{f['max_tilt_on_deck_deg']:.1f} deg, rim strike {'yes' if f['rim_strike'] else 'no'}",
    ]
    lines += [f"  failed: {x}" for x in report["failures"]]
    return "\n".join(lines)


def write_history_csv(path, hist):
    """The time histories of one landing (history_of) as a CSV, one column per quantity."""
    import csv

    keys = list(HISTORY)
    cols = [np.asarray(hist[k], dtype=float) for k in keys]
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(keys)
        for row in zip(*cols):
            w.writerow([f"{v:.6g}" for v in row])


_QW = STATE.slice("quat").start
_VX = STATE.slice("velocity").start
_PX = STATE.slice("position").start
_PD = int(STATE.I.position_d)
_TD = int(Phase.touchdown)
_HALF_PI = 0.5 * math.pi


@njit
def _npmax(a, b):
    """np.maximum(a, b) (NaN wins)."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a >= b else b


@njit
def _dot021(a0, a1, a2, x0, x1, x2):
    """A 3-term sum of products as numpy's einsum sums a contiguous axis: (0 + 2) + 1."""
    return (a0 * x0 + a2 * x2) + a1 * x1


@njit
def _lowest(Crel, r_d2, pts):
    """min over the points of -(r_d z + (Crel @ point) z) (relative()'s heights; NaN wins)."""
    low = np.inf
    for k in range(pts.shape[0]):
        z = _dot021(Crel[2, 0], Crel[2, 1], Crel[2, 2], pts[k, 0], pts[k, 1], pts[k, 2])
        h = -(r_d2 + z)
        if h != h or h < low:
            low = h
            if h != h:
                return h
    return low


@njit
def _relative_row(x, sp, sv, om, dC, gear, rim, r_d, v_d, Crel):
    """TouchdownMonitor.relative of one vehicle (the same operations in numpy's order);
    (gear_h, rim_h)."""
    w, qx, qy, qz = x[_QW], x[_QW + 1], x[_QW + 2], x[_QW + 3]
    C = np.empty((3, 3))  # frames.quat_to_dcm_batch
    C[0, 0] = 1.0 - 2.0 * (qy * qy + qz * qz)
    C[0, 1] = 2.0 * (qx * qy - w * qz)
    C[0, 2] = 2.0 * (qx * qz + w * qy)
    C[1, 0] = 2.0 * (qx * qy + w * qz)
    C[1, 1] = 1.0 - 2.0 * (qx * qx + qz * qz)
    C[1, 2] = 2.0 * (qy * qz - w * qx)
    C[2, 0] = 2.0 * (qx * qz - w * qy)
    C[2, 1] = 2.0 * (qy * qz + w * qx)
    C[2, 2] = 1.0 - 2.0 * (qx * qx + qy * qy)
    v = np.empty(3)
    r = np.empty(3)
    for i in range(3):
        v[i] = _dot021(C[i, 0], C[i, 1], C[i, 2], x[_VX], x[_VX + 1], x[_VX + 2])
        r[i] = x[_PX + i] - sp[i]
    vd0 = sv[0] + (om[1] * r[2] - om[2] * r[1])  # np.cross
    vd1 = sv[1] + (om[2] * r[0] - om[0] * r[2])
    vd2 = sv[2] + (om[0] * r[1] - om[1] * r[0])
    e0, e1, e2 = v[0] - vd0, v[1] - vd1, v[2] - vd2
    for i in range(3):
        r_d[i] = (dC[0, i] * r[0] + dC[1, i] * r[1]) + dC[2, i] * r[2]
        v_d[i] = (dC[0, i] * e0 + dC[1, i] * e1) + dC[2, i] * e2
        for k in range(3):
            Crel[i, k] = (dC[0, i] * C[0, k] + dC[1, i] * C[1, k]) + dC[2, i] * C[2, k]
    return _lowest(Crel, r_d[2], gear), _lowest(Crel, r_d[2], rim)


@njit
def monitor_rows(
    rows, t, X, spot_pos, spot_vel, omega, deck_C, cf, active, phase, over, gear, rim,
    rollover, settle, flags, fig, bounces, settle_pos, r_d, v_d, Crel, gear_h, rim_h,
):
    """TouchdownMonitor.update_rows, compiled: the same per-vehicle logic and arithmetic
    (relative(), np.arccos of the clipped Crel[2, 2], np.hypot, np.arctan2 are libm's, as
    here); flags and fig the monitor's tables (MonFlag, MonFig rows)."""
    for j in range(rows.size):
        i = rows[j]
        gh, rh = _relative_row(
            X[j], spot_pos[j], spot_vel[j], omega[j], deck_C[j], gear, rim, r_d[j], v_d[j],
            Crel[j],
        )
        gear_h[j], rim_h[j] = gh, rh
        c22 = Crel[j, 2, 2]
        tilt = math.acos(-1.0 if c22 < -1.0 else (1.0 if c22 > 1.0 else c22))
        live = active[j] and not flags[MonFlag.done, i]
        if live:
            fig[MonFig.max_tilt_all, i] = _npmax(fig[MonFig.max_tilt_all, i], tilt)
            if tilt > _HALF_PI and not np.isfinite(fig[MonFig.t_inverted, i]):
                fig[MonFig.t_inverted, i] = t[j]
        if live and not over[j] and -X[j, _PD] < 0.5:
            flags[MonFlag.ditched, i] = True
            flags[MonFlag.done, i] = True
            live = False
        if not (live and over[j]):
            continue
        if rh <= 0.0:
            flags[MonFlag.rim_strike, i] = True
        touching = gh <= 0.0 or rh <= 0.0
        if touching:
            if not flags[MonFlag.contact, i] and phase[j] < _TD:
                flags[MonFlag.early, i] = True
            flags[MonFlag.contact, i] = True
            fig[MonFig.max_tilt_contact, i] = _npmax(fig[MonFig.max_tilt_contact, i], tilt)
            if tilt > rollover:
                flags[MonFlag.capsized, i] = True
                flags[MonFlag.done, i] = True
        if not flags[MonFlag.touch, i] and gh <= 0.0:
            flags[MonFlag.touch, i] = True
            fig[MonFig.t_td, i] = t[j]
            fig[MonFig.sink, i] = v_d[j, 2]
            fig[MonFig.lateral, i] = math.hypot(v_d[j, 0], v_d[j, 1])
            fig[MonFig.pos_err, i] = math.hypot(r_d[j, 0], r_d[j, 1])
            fig[MonFig.tilt, i] = tilt
            fig[MonFig.yaw_err, i] = math.atan2(Crel[j, 1, 0], Crel[j, 0, 0])
        if not flags[MonFlag.touch, i]:
            continue
        fig[MonFig.peak, i] = _npmax(fig[MonFig.peak, i], cf[j])
        up = gh > 0.005
        if up and not flags[MonFlag.airborne, i]:
            bounces[i] += 1
        flags[MonFlag.airborne, i] = up
        fig[MonFig.bounce, i] = _npmax(fig[MonFig.bounce, i], gh)
        age = t[j] - fig[MonFig.t_td, i]
        sp = settle_pos[i]
        if age >= 0.5 and not np.isfinite(sp[0]):
            sp[0], sp[1], sp[2] = r_d[j, 0], r_d[j, 1], r_d[j, 2]
        if np.isfinite(sp[0]):
            d = math.hypot(r_d[j, 0] - sp[0], r_d[j, 1] - sp[1])
            fig[MonFig.slide, i] = _npmax(fig[MonFig.slide, i], d)
        fig[MonFig.max_tilt, i] = _npmax(fig[MonFig.max_tilt, i], tilt)
        if age >= settle:
            flags[MonFlag.done, i] = True
