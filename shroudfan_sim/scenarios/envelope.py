"""The wind-over-deck landing envelope of a campaign: success rate per (speed, direction) cell.

Per sea state, the landings of a campaign (campaign.py's table) are counted per cell of wind
over the deck; the polar plot has the relative direction the wind comes from around (0 = the
bow at the top, starboard to the right) and the speed outward, each cell coloured by the
fraction of its landings that passed, with the contour where that fraction crosses ``level``
(the limit of the envelope, 0.9 by default).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from .campaign import MERGED, PARTS, read_rows

DEFAULT_LEVEL = 0.9


@dataclass
class Envelope:
    """One sea state's cells: rate[i, j] (NaN where no landing) and counts at speeds[i] m/s,
    directions[j] deg off the bow (+ starboard)."""

    sea_state: int
    speeds: np.ndarray
    directions: np.ndarray
    flown: np.ndarray  # (n_speeds, n_directions) landings
    passed: np.ndarray

    @property
    def rate(self):
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.flown > 0, self.passed / np.maximum(self.flown, 1), np.nan)


def load(directory):
    """The rows of a campaign directory: its merged table, or (a campaign still running or
    interrupted) its part files so far; (rows, complete)."""
    merged = os.path.join(directory, MERGED)
    if os.path.isfile(merged):
        return read_rows(merged), True
    d = os.path.join(directory, PARTS)
    # the finished parts (a part being written is a hidden temporary, '.chunk-...')
    parts = (
        sorted(p for p in os.listdir(d) if p.endswith(".parquet") and not p.startswith("."))
        if os.path.isdir(d)
        else []
    )
    if not parts:
        raise FileNotFoundError(f"'{directory}': no {MERGED} and no part files")
    rows = []
    for p in parts:
        rows.extend(read_rows(os.path.join(d, p)))
    return rows, False


def envelopes(rows):
    """{sea state: Envelope} of campaign rows (each with sea_state, wod_speed, wod_direction
    and passed)."""
    out = {}
    for ss in sorted({int(r["sea_state"]) for r in rows}):
        mine = [r for r in rows if int(r["sea_state"]) == ss]
        speeds = np.array(sorted({float(r["wod_speed"]) for r in mine}))
        dirs = np.array(sorted({float(r["wod_direction"]) for r in mine}))
        flown = np.zeros((len(speeds), len(dirs)), dtype=int)
        passed = np.zeros_like(flown)
        for r in mine:
            i = int(np.searchsorted(speeds, float(r["wod_speed"])))
            j = int(np.searchsorted(dirs, float(r["wod_direction"])))
            flown[i, j] += 1
            passed[i, j] += bool(r["passed"])
        out[ss] = Envelope(ss, speeds, dirs, flown, passed)
    return out


def table(envs, level=DEFAULT_LEVEL) -> str:
    """The success rates behind the plot: per sea state, a speed x direction table ('-' for an
    empty cell, '*' after a rate below the level)."""
    lines = []
    for ss, env in envs.items():
        n = int(env.flown.sum())
        lines.append(
            f"sea state {ss}: success rate per cell ({int(env.passed.sum())}/{n} landings "
            f"passed; * below {level:g})"
        )
        head = "  speed m/s \\ dir deg " + "".join(f"{d:>7g}" for d in env.directions)
        lines.append(head)
        rate = env.rate
        for i, v in enumerate(env.speeds):
            cells = []
            for j in range(len(env.directions)):
                r = rate[i, j]
                cells.append(
                    f"{'-':>7}" if not np.isfinite(r) else f"{r:6.2f}{'*' if r < level else ' '}"
                )
            lines.append(f"  {v:>19g} " + "".join(cells))
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"


def _edges(values, lo=None):
    """Cell edges around sorted centre values (half-way between neighbours)."""
    v = np.asarray(values, dtype=float)
    if len(v) == 1:
        half = 0.5 * max(abs(v[0]), 1.0) if lo is None else max(0.5 * v[0], 0.5)
        e = np.array([v[0] - half, v[0] + half])
    else:
        mid = 0.5 * (v[1:] + v[:-1])
        e = np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])
    if lo is not None:
        e[0] = max(e[0], lo)
    return e


def _fine(theta_edges, rate, step=math.radians(2.0)):
    """Each direction cell split into sub-cells of about ``step`` (polar pcolormesh draws
    straight edges: a fine split makes the cells' arcs round); (edges, rate columns)."""
    edges, cols = [theta_edges[0]], []
    for j in range(len(theta_edges) - 1):
        k = max(1, math.ceil((theta_edges[j + 1] - theta_edges[j]) / step))
        edges.extend(np.linspace(theta_edges[j], theta_edges[j + 1], k + 1)[1:])
        cols.extend([j] * k)
    return np.array(edges), rate[:, cols]


def plot(envs, path, level=DEFAULT_LEVEL):
    """The polar envelope of each sea state side by side, written to ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(envs)
    fig, axes = plt.subplots(
        1, n, figsize=(4.6 * n + 1.2, 4.8), subplot_kw={"projection": "polar"}, squeeze=False
    )
    mesh = None
    for ax, (ss, env) in zip(axes[0], envs.items()):
        ax.set_theta_zero_location("N")  # the bow at the top
        ax.set_theta_direction(-1)  # starboard (+) clockwise, to the right
        th_e = np.radians(_edges(env.directions))
        r_e = _edges(env.speeds, lo=0.0)
        th_f, rate_f = _fine(th_e, env.rate)
        mesh = ax.pcolormesh(
            th_f,
            r_e,
            np.ma.masked_invalid(rate_f),
            cmap="RdYlGn",
            vmin=0.0,
            vmax=1.0,
            shading="flat",
        )
        r = env.rate
        if len(env.speeds) > 1 and len(env.directions) > 1 and np.isfinite(r).all():
            if r.min() < level <= r.max():
                th, rr = np.meshgrid(np.radians(env.directions), env.speeds)
                ax.contour(th, rr, r, levels=[level], colors="k", linewidths=2.0)
        if th_e[-1] - th_e[0] < 2.0 * math.pi - 1e-9:
            ax.set_thetamin(math.degrees(th_e[0]))
            ax.set_thetamax(math.degrees(th_e[-1]))
        ax.set_rlim(0.0, r_e[-1])
        ax.set_title(
            f"sea state {ss}: {int(env.passed.sum())}/{int(env.flown.sum())} passed", fontsize=10
        )
    fig.suptitle(
        "landing success rate by wind over the deck: from (deg off the bow, + starboard), "
        f"m/s outward; black: {level:g}",
        fontsize=9,
    )
    cb = fig.colorbar(mesh, ax=axes[0].tolist(), shrink=0.7, pad=0.06)
    cb.set_label("landing success rate")
    fig.savefig(path, dpi=110)
    plt.close(fig)
