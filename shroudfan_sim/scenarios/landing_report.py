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

import numpy as np

from ..control.deck_autopilot import Phase
from ..model.atmosphere import G0
from ..model.contact import contact_points, gear_law, normal_law
from ..model.frames import euler_from_dcm_batch, quat_to_dcm_batch, tilt_from_dcm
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
        self.touch = np.zeros(n, dtype=bool)
        self.t_td = np.full(n, np.nan)
        self.sink = np.full(n, np.nan)
        self.lateral = np.full(n, np.nan)
        self.pos_err = np.full(n, np.nan)
        self.tilt = np.full(n, np.nan)
        self.yaw_err = np.full(n, np.nan)
        self.peak = np.zeros(n)
        self.bounce = np.zeros(n)
        self.bounces = np.zeros(n, dtype=int)
        self.airborne = np.zeros(n, dtype=bool)
        self.rim_strike = np.zeros(n, dtype=bool)
        self.settle_pos = np.full((n, 3), np.nan)
        self.slide = np.zeros(n)
        self.max_tilt = np.zeros(n)
        self.diverged = np.zeros(n, dtype=bool)
        self.done = np.zeros(n, dtype=bool)
        self.early = np.zeros(n, dtype=bool)  # first contact before the final descent
        self.ditched = np.zeros(n, dtype=bool)  # down in the sea beyond the deck's edges
        self.contact = np.zeros(n, dtype=bool)  # any contact point (feet or rim) on the deck
        self.capsized = np.zeros(n, dtype=bool)  # on the deck beyond the rollover angle
        self.rollover = rollover_angle(vehicle.params.values)  # rad
        self.max_tilt_contact = np.zeros(n)  # largest tilt with a contact point on the deck
        self.max_tilt_all = np.zeros(n)  # largest tilt from the deck normal, flying or not
        self.t_inverted = np.full(n, np.nan)  # when it first turned over (tilt beyond 90 deg)

    def reset_rows(self, rows):
        """Vehicles ``rows`` (indices) back to their state before the first step (a new
        landing in their place: rl/'s autoreset)."""
        fresh = TouchdownMonitor(self.vehicle, len(rows), self.cfg)
        for name, value in vars(fresh).items():
            mine = getattr(self, name)
            if isinstance(value, np.ndarray) and value.shape[:1] == (len(rows),):
                mine[rows] = value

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
        (r_d, v_d, Crel, gear_h, rim_h) of those rows."""
        t = np.broadcast_to(np.asarray(t, dtype=float), np.shape(rows))
        r_d, v_d, Crel, gear_h, rim_h = self.relative(X, spot_pos, spot_vel, omega, deck_C)
        live = active & ~self.done[rows]
        tilt = tilt_from_dcm(Crel)
        if np.any(live):
            i = rows[live]
            self.max_tilt_all[i] = np.maximum(self.max_tilt_all[i], tilt[live])
            turned = live & (tilt > 0.5 * math.pi) & ~np.isfinite(self.t_inverted[rows])
            self.t_inverted[rows[turned]] = t[turned]
        sea = live & ~over & (-X[:, STATE.I.position_d] < 0.5)
        if np.any(sea):
            self.ditched[rows[sea]] = True
            self.done[rows[sea]] = True
            live &= ~sea
        live &= over
        if not np.any(live):
            return r_d, v_d, Crel, gear_h, rim_h
        self.rim_strike[rows[live & (rim_h <= 0.0)]] = True
        # the first contact of any point (feet or rim) before the final descent is early
        touching = live & ((gear_h <= 0.0) | (rim_h <= 0.0))
        first = touching & ~self.contact[rows]
        self.early[rows[first & (phase < Phase.touchdown)]] = True
        self.contact[rows[touching]] = True
        if np.any(touching):
            i = rows[touching]
            self.max_tilt_contact[i] = np.maximum(self.max_tilt_contact[i], tilt[touching])
            over_ = touching & (tilt > self.rollover)
            self.capsized[rows[over_]] = True
            self.done[rows[over_]] = True  # judged: nothing after a capsize rights it
        new = live & ~self.touch[rows] & (gear_h <= 0.0)
        if np.any(new):
            i = rows[new]
            self.touch[i] = True
            self.t_td[i] = t[new]
            self.sink[i] = v_d[new, 2]
            self.lateral[i] = np.hypot(v_d[new, 0], v_d[new, 1])
            self.pos_err[i] = np.hypot(r_d[new, 0], r_d[new, 1])
            self.tilt[i] = tilt[new]
            self.yaw_err[i] = np.arctan2(Crel[new, 1, 0], Crel[new, 0, 0])
        on = live & self.touch[rows]
        if np.any(on):
            i = rows[on]
            g = gear_h[on]
            self.peak[i] = np.maximum(self.peak[i], contact_force[on])
            up = g > 0.005
            self.bounces[i] += (up & ~self.airborne[i]).astype(int)
            self.airborne[i] = up
            self.bounce[i] = np.maximum(self.bounce[i], g)
            age = t[on] - self.t_td[i]
            sp = self.settle_pos[i]
            rd = r_d[on]
            start = (age >= 0.5) & ~np.isfinite(sp[:, 0])
            sp[start] = rd[start]
            self.settle_pos[i] = sp
            s = np.isfinite(sp[:, 0])
            d = np.hypot(rd[:, 0] - sp[:, 0], rd[:, 1] - sp[:, 1])
            self.slide[i] = np.where(s, np.maximum(self.slide[i], d), self.slide[i])
            self.max_tilt[i] = np.maximum(self.max_tilt[i], tilt[on])
            self.done[i] |= age >= self.cfg["touchdown.settle_time"]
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
