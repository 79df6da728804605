"""Figures of the paper's analyses (matplotlib is an optional extra: pip install .[plots])."""

from __future__ import annotations

import math

import numpy as np


def pyplot():
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise SystemExit(
            "plots need matplotlib: pip install 'shroudfan_sim[plots]' (or pip install matplotlib)"
        ) from None
    return plt


def _label(key):
    return "out of ground effect" if key == "inf" else f"h/R = {key}"


def trim_figure(speeds, trims_by_hr, path):
    """Fig. 11: hull CL and CD, hull moment, the four controls, pitch, power and k vs V."""
    plt = pyplot()
    fig, ax = plt.subplots(4, 2, figsize=(11, 13), sharex=True)
    panels = [
        ("(a) hull lift and drag coefficients", lambda t: (t.hull_CL, t.hull_CD), ("C_L", "C_D")),
        ("(b) hull pitching moment at trim, N m", lambda t: (t.hull_pitch_moment_Nm,), None),
        ("(c) collective delta_C, rad", lambda t: (t.controls[2],), None),
        ("(d) longitudinal cyclic delta_B, rad", lambda t: (t.controls[1],), None),
        ("(e) lateral cyclic delta_A, rad", lambda t: (t.controls[0],), None),
        ("(f) differential collective delta_P, rad", lambda t: (t.controls[3],), None),
        ("(g) pitch angle theta, deg", lambda t: (math.degrees(t.euler[1]),), None),
        (
            "(h) required power, kW (solid) and k (dashed)",
            lambda t: (t.power_W / 1000.0, t.k),
            ("power", "k"),
        ),
    ]
    for (title, fn, sub), a in zip(panels, ax.ravel()):
        for i, (key, trims) in enumerate(trims_by_hr.items()):
            vals = np.array([fn(t) if t.converged else (math.nan,) * len(fn(t)) for t in trims])
            style = "--" if key == "inf" else "-"
            color = f"C{i}"
            if title.startswith("(h)"):
                a.plot(speeds, vals[:, 0], style, color=color, label=_label(key))
                a2 = a.twinx() if not hasattr(a, "_k_axis") else a._k_axis
                a._k_axis = a2
                a2.plot(speeds, vals[:, 1], ":", color=color)
                a2.set_ylabel("k = V / w_D")
            else:
                for j in range(vals.shape[1]):
                    a.plot(
                        speeds,
                        vals[:, j],
                        style if j == 0 else ":",
                        color=color,
                        label=_label(key) if j == 0 else None,
                    )
        a.set_title(title, fontsize=10)
        a.grid(alpha=0.3)
    for a in ax[-1]:
        a.set_xlabel("V, m/s")
    ax[0, 0].legend(fontsize=8)
    fig.suptitle("Trim in straight and level flight (curves broken where no trim exists)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _name_runs(names, speeds):
    """A branch's names along the sweep as runs: "conical 0-1, Ph 2-14, A 15-35"; runs of one
    point between two longer ones (a name flickering at a crossing) are left out."""
    runs, k = [], 0
    while k < len(names):
        j = k
        while j + 1 < len(names) and names[j + 1] == names[k]:
            j += 1
        if names[k] not in (None, "neutral"):
            runs.append((k, j, names[k]))
        k = j + 1
    keep = [r for i, r in enumerate(runs) if r[1] > r[0] or i in (0, len(runs) - 1)]
    text = []
    for k0, k1, nm in keep[:4]:
        span = f"{speeds[k0]:g}" if k0 == k1 else f"{speeds[k0]:g}-{speeds[k1]:g}"
        text.append(f"{nm} {span}")
    return ", ".join(text) + (", ..." if len(keep) > 4 else "")


def _conjugate_of(branches, b):
    """The branch that is the complex conjugate of branch b at every point of the sweep (a
    lower half-plane twin, drawn in its partner's colour), or None."""
    ev = branches[b]["eigenvalues"]
    if not any(v is not None and v.imag < -1e-9 for v in ev):
        return None
    for c, other in enumerate(branches):
        if c == b:
            continue
        pairs = [(v, w) for v, w in zip(ev, other["eigenvalues"]) if v is not None]
        if pairs and all(
            w is not None and v.imag < -1e-9 and abs(v - w.conjugate()) <= 1e-9 * abs(v)
            for v, w in pairs
        ):
            return c
    return None


def _root_locus_fig(rl_by_hr):
    """The Fig. 13 figure: one panel per h/R; each branch drawn once in its own colour (a
    conjugate twin in its partner's), a square where the sweep starts and a dot where it
    ends, and named in a legend beside the panel by its mode names and the speeds (m/s) over
    which each holds - no labels inside the plot, where the real-axis branches crowd."""
    plt = pyplot()
    n = len(rl_by_hr)
    cols = 2 if n > 1 else 1
    rows = int(math.ceil(n / cols))
    fig, axs = plt.subplots(rows, cols, figsize=(9.0 * cols, 5.0 * rows), squeeze=False)
    palette = plt.get_cmap("tab10").colors + plt.get_cmap("Dark2").colors
    for a, (key, rl) in zip(axs.ravel(), rl_by_hr.items()):
        speeds = rl["speeds"]
        branches = rl["branches"]
        twin = {b: _conjugate_of(branches, b) for b in range(len(branches))}
        colour, nxt = {}, 0
        for b in range(len(branches)):
            if twin[b] is None:
                colour[b] = palette[nxt % len(palette)]
                nxt += 1
        for b, br in enumerate(branches):
            c = colour.get(b) if twin[b] is None else colour.get(twin[b], "0.5")
            pts = np.array(
                [
                    [v.real, v.imag] if v is not None else [math.nan, math.nan]
                    for v in br["eigenvalues"]
                ]
            )
            label = None if twin[b] is not None else _name_runs(br["names"], speeds)
            a.plot(pts[:, 0], pts[:, 1], "-", lw=1, color=c, marker=".", ms=3, label=label)
            ok = np.flatnonzero(np.isfinite(pts[:, 0]))
            if ok.size:
                a.plot(*pts[ok[0]], "s", ms=4, mfc="none", color=c)
                a.plot(*pts[ok[-1]], "o", ms=4, color=c)
        a.axvline(0.0, color="k", lw=0.6)
        a.axhline(0.0, color="k", lw=0.6)
        a.set_title(f"root locus, {_label(key)}", fontsize=9)
        a.set_xlabel("Re, 1/s")
        a.set_ylabel("Im, rad/s")
        a.grid(alpha=0.3)
        a.legend(
            fontsize=7,
            loc="upper left",
            bbox_to_anchor=(1.01, 1.0),
            borderaxespad=0.0,
            title="mode, m/s (square: start, dot: end)",
            title_fontsize=7,
            frameon=False,
        )
    for a in axs.ravel()[n:]:
        a.axis("off")
    fig.tight_layout()
    return fig


def root_locus_figure(rl_by_hr, path):
    """Fig. 13: root loci along the speed sweep, one panel per h/R, modes named in legends."""
    plt = pyplot()
    fig = _root_locus_fig(rl_by_hr)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def identification_figure(table, fit, out_dir):
    """Model (fitted) against the identification data, one panel per coefficient."""
    import os

    from .identify import COEFFS, model_coefficients

    plt = pyplot()
    os.makedirs(out_dir, exist_ok=True)
    C = model_coefficients(fit.params.P, table.cond)
    cols = list(table.data)
    fig, axs = plt.subplots(1, len(cols), figsize=(4 * len(cols), 4), squeeze=False)
    for a, c in zip(axs[0], cols):
        y = table.data[c]
        m = C[:, COEFFS.index(c)]
        a.plot(y, m, ".", ms=3)
        lo, hi = float(min(y.min(), m.min())), float(max(y.max(), m.max()))
        a.plot([lo, hi], [lo, hi], "k-", lw=0.6)
        a.set_xlabel(f"{c} data")
        a.set_ylabel(f"{c} model")
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "identification.png"), dpi=110)
    plt.close(fig)


def landing_figure(history, report, path, title=""):
    """One deck landing: height over the deck (c.g. and lowest foot) with the spot's heave,
    the sink rate and the speed along the deck relative to the deck, the attitude relative to
    the deck and the gear load, through the touchdown (marked)."""
    plt = pyplot()
    h = history
    t = np.asarray(h["t"])
    fig, ax = plt.subplots(4, 1, figsize=(9, 11), sharex=True)
    ax[0].plot(t, h["height_m"], label="c.g. over the deck")
    ax[0].plot(t, h["feet_height_m"], label="lowest foot over the deck")
    a2 = ax[0].twinx()
    a2.plot(t, np.asarray(h["deck_heave_m"]), "k:", lw=0.8, label="spot height above the sea")
    a2.set_ylabel("spot height above the sea (m)")
    ax[0].set_ylabel("height over the deck (m)")
    ax[0].legend(loc="upper right", fontsize=8)
    ax[1].plot(t, h["sink_rate_mps"], label="sink rate relative to the deck")
    ax[1].plot(t, h["lateral_speed_mps"], label="speed along the deck")
    ax[1].set_ylabel("m/s")
    ax[1].legend(loc="upper right", fontsize=8)
    ax[2].plot(t, h["roll_rel_deg"], label="roll relative to the deck")
    ax[2].plot(t, h["pitch_rel_deg"], label="pitch relative to the deck")
    ax[2].plot(t, h["tilt_deg"], label="tilt from the deck normal")
    ax[2].set_ylabel("deg")
    ax[2].legend(loc="upper right", fontsize=8)
    ax[3].plot(t, np.asarray(h["contact_force_N"]) / 1000.0, label="gear normal load")
    ax[3].set_ylabel("kN")
    ax[3].set_xlabel("time (s)")
    fig_ = report["figures"]
    td = fig_["touchdown_time_s"]
    if math.isfinite(td):
        for a in ax:
            a.axvline(td, color="r", lw=0.8)
        lo = max(float(t[0]), td - 8.0)
        ax[3].set_xlim(lo, min(float(t[-1]), td + 4.0))
    verdict = "PASS" if report["passed"] else "FAIL: " + "; ".join(report["failures"])
    fig.suptitle(
        f"{title}\ntouchdown {td:.2f} s, sink {fig_['sink_rate_mps']:.2f} m/s, "
        f"position error {fig_['position_error_m']:.2f} m, tilt {fig_['tilt_deg']:.1f} deg, "
        f"peak load {fig_['peak_load_factor']:.1f} W -- {verdict}",
        fontsize=9,
    )
    for a in ax:
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
