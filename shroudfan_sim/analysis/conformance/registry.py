"""The conformance checks' registry (Entry, check, CHECKS), the Context they share, their
common helpers, and run."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...model import params as prm
from ...model import stability, trim
from ...model.slots import CONTROLS, OUT
from ...model.vehicle import Vehicle

OI = OUT.I
CI = CONTROLS.I
SPEEDS = np.arange(0.0, 36.0, 1.0)  # m/s, the paper's 0-35 m/s sweeps
HEIGHTS = (0.5, 1.0, 2.0, 3.0, None)  # h/R of Figs. 11 and 13 (None: out of ground effect)
R50_OVERRIDE = "r50_rotor.yaml"  # config/ override: the Yamaha R-50 rotor (Figs. 9b, 10d)


@dataclass
class Entry:
    id: str
    where: str  # location in the paper (or "Physics, <topic>")
    statement: str  # quoted or paraphrased
    quantity: str
    method: str  # how the model computes it
    value: dict = field(default_factory=dict)  # the model's numbers
    holds: bool = False
    reason: str = ""
    source: str = "paper"  # "paper" or "physics" (a physical check, not a paper statement)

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


def height_key(h):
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


def rotor_pitch_loads(veh, h, theta, collective):
    """Rotor force X, Z (N) and moment M (N m) at V = 0 pitched by theta at h/R = h."""
    x, E = veh.condition(pitch=theta, h_over_r=h)
    o, _ = veh.evaluate(x, [0.0, 0.0, collective, 0.0], E)
    return o[OI.rot_force_X], o[OI.rot_force_Z], o[OI.rot_moment_M], o


def pitch_slopes(veh, h, collective, d=math.radians(2.0)):
    """d(rotor X)/dtheta (N/rad) and d(rotor M)/dtheta (N m/rad) at theta = 0, V = 0."""
    xp, _, mp, _ = rotor_pitch_loads(veh, h, d, collective)
    xm, _, mm, _ = rotor_pitch_loads(veh, h, -d, collective)
    return (xp - xm) / (2 * d), (mp - mm) / (2 * d)


def modes_at(ctx, h, speed):
    rows = ctx.locus(h)
    i = int(np.argmin(np.abs(SPEEDS - speed)))
    return rows[i]


def mode_eigenvalues(rows, name):
    return [ev for n, ev in rows if n == name] if rows else []


def trim_row(veh, t):
    """The output row (slots.OUT) of a trim (Euler-form state)."""
    (row,), _ = veh.evaluate_euler_batch(t.state[None, :], t.controls[None, :], t.env[None, :])
    return row


def hover_collective(ctx, h=None):
    return ctx.cached(("hover", h), lambda: trim.hover(ctx.veh, h).collective)


def fine_slope_jump(hs, f):
    """Largest change of slope between neighbouring intervals of a fine sampling, relative
    to the largest slope: O(dh) for a smooth curve, O(1) at a kink."""
    s = np.diff(f) / np.diff(hs)
    return float(np.max(np.abs(np.diff(s))) / max(np.max(np.abs(s)), 1e-12)), s


def rounded(x, n=4):
    """Round for the report (None for non-finite)."""
    if x is None:
        return None
    if isinstance(x, (list, tuple, np.ndarray)):
        return [rounded(v, n) for v in x]
    if isinstance(x, complex):
        return [rounded(x.real, n), rounded(x.imag, n)]
    x = float(x)
    if not math.isfinite(x):
        return None
    return float(f"{x:.{n}g}")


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
