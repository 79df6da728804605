"""Linearisation and mode naming."""

import math

import numpy as np
import pytest
from scipy.linalg import expm

from shroudfan_sim.model import stability as S
from shroudfan_sim.model import trim as T


@pytest.fixture(scope="module")
def trims(vehicle):
    return {
        key: T.trim(vehicle, T.TrimCondition(speed, h_over_r=hr))
        for key, (speed, hr) in {
            "hover": (0.0, None),
            "v20": (20.0, None),
            "ige": (8.0, 1.0),
            "incl": (12.0, 1.0),
        }.items()
    }


@pytest.mark.parametrize("key", ["hover", "v20", "ige"])
def test_linearisation_predicts_the_nonlinear_response(vehicle, trims, key):
    tr = trims[key]
    lin = S.linearise(vehicle, tr)
    rng = np.random.default_rng(1)
    dx = rng.normal(size=12) * np.array([0.05] * 3 + [0.002] * 3 + [0.005] * 3 + [0.01] * 3)
    du = rng.normal(size=4) * 0.002
    # directional derivative of the nonlinear model with another step size
    eps = 0.3
    _, XD = vehicle.evaluate_euler_batch(
        np.array([tr.state + eps * dx, tr.state - eps * dx]),
        np.array([tr.controls + eps * du, tr.controls - eps * du]),
        tr.env,
    )
    fd = (XD[0] - XD[1]) / (2 * eps)
    lin_pred = lin.A @ dx + lin.B @ du
    assert np.allclose(lin_pred, fd, rtol=2e-3, atol=2e-5)
    # short-time response: x(t) - x_trim ~ expm(A t) dx for a small perturbation
    tt = 0.1
    x0 = tr.state + 0.01 * dx
    X = x0.copy()
    n = 40

    def f(x):
        return vehicle.evaluate_euler_batch(x[None], tr.controls[None], tr.env)[1][0]

    h = tt / n
    for _ in range(n):  # RK4 on the Euler form (no singularity here)
        k1 = f(X)
        k2 = f(X + h / 2 * k1)
        k3 = f(X + h / 2 * k2)
        k4 = f(X + h * k3)
        X = X + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    pred = expm(lin.A * tt) @ (0.01 * dx)
    drift = np.zeros(12)
    drift[9:12] = _trim_velocity(tr) * tt  # the trim itself moves on
    assert np.allclose(X - tr.state - drift, pred, rtol=0.02, atol=2e-6)


def _trim_velocity(tr):
    from shroudfan_sim.model.frames import euler_to_dcm

    return euler_to_dcm(*tr.state[3:6]) @ tr.state[0:3]


def test_hover_modes_out_of_ground_effect(vehicle, trims):
    lin, ms = S.modes(vehicle, trims["hover"])
    names = [m.name for m in ms]
    assert lin.kept == ["u", "v", "w", "phi", "theta", "p", "q", "r"]
    conical = [m for m in ms if m.name == "conical"]
    # Ph and L.O. coincide in one unstable conical (whirl) mode near hover (paper)
    osc = [m for m in conical if abs(m.eigenvalue.imag) > 0.1]
    assert len(osc) == 2 and all(not m.stable for m in osc)
    assert abs(osc[0].eigenvalue - osc[1].eigenvalue) < 0.05 * abs(osc[0].eigenvalue)
    assert "Hv" in names and all(m.stable for m in ms if m.name == "Hv")
    assert "Sp" in names


def test_modes_at_20_mps(vehicle, trims):
    _, ms = S.modes(vehicle, trims["v20"])
    d = {m.name: m for m in ms}
    # the phugoid has split into two unstable aperiodic modes (paper: A and B above ~8 m/s)
    assert {"A", "B", "P.S.", "R.S.", "L.O.", "Hv", "Sp"} <= set(d)
    assert d["A"].eigenvalue.real > 0 and d["B"].eigenvalue.real > 0
    assert d["P.S."].stable and d["R.S."].stable and d["Hv"].stable
    assert abs(d["L.O."].eigenvalue.imag) > 0 and not d["L.O."].stable


def test_heave_oscillates_in_ground_effect(vehicle, trims):
    lin, ms = S.modes(vehicle, trims["ige"])
    assert "z" in lin.kept
    hv = [m for m in ms if m.name == "Hv"]
    assert len(hv) == 1 and hv[0].eigenvalue.imag > 0.5 and hv[0].stable


def test_inclined_ground_keeps_position_and_heading(vehicle):
    tr = T.trim(vehicle, T.TrimCondition(12.0, h_over_r=1.0, epsilon=math.radians(20)))
    lin = S.linearise(vehicle, tr)
    assert {"y", "z", "psi"} <= set(lin.kept) and "x" not in lin.kept


def test_all_modes_stable_near_ground_at_low_speed(vehicle):
    """Paper: at h/R ~ 0.5 and low speed all modes are stable (C_m,theta < 0)."""
    for V in (0.0, 5.0, 10.0):
        _, ms = S.modes(vehicle, T.trim(vehicle, T.TrimCondition(V, h_over_r=0.5)))
        assert max(m.eigenvalue.real for m in ms) < 1e-3


def test_tracking_follows_crossing_branches():
    """Two eigenvalues that cross in value keep their branch (tracking, not sorting)."""
    Q = np.linalg.qr(np.random.default_rng(0).normal(size=(3, 3)))[0]
    seq = []
    for s in np.linspace(-1, 1, 21):
        A = Q @ np.diag([-1.0 + s, -1.0 - s, -3.0]) @ Q.T
        vals, vecs = np.linalg.eig(A)
        order = np.argsort(vals.real)  # scrambled order at every point
        seq.append((vals[order], vecs[:, order]))
    idx = S.track(seq)
    first = seq[0][0]
    b = int(np.argmin(np.abs(first - (-2.0))))  # the branch that starts at -1 + (-1) = -2
    path = [seq[k][0][idx[k][b]].real for k in range(len(seq))]
    assert np.allclose(path, -1.0 + np.linspace(-1, 1, 21), atol=1e-9)


def test_root_locus_names_along_a_sweep(vehicle):
    trims = T.sweep(vehicle, [0, 4, 8, 12, 16, 20])
    rl = S.root_locus(vehicle, trims)
    assert len(rl["branches"]) == 8
    names_at_20 = {b["names"][-1] for b in rl["branches"]}
    assert {"A", "B", "P.S."} <= names_at_20
    assert all(len(b["eigenvalues"]) == 6 for b in rl["branches"])


def test_hover_subsidences_both_named(vehicle, trims):
    """At hover the pitch and roll subsidences coalesce (axial symmetry, a
    nearly-real pair); both are named, on the rotated basis of their plane (one purely
    longitudinal, one purely lateral vector)."""
    _, ms = S.modes(vehicle, trims["hover"])
    d = {m.name: m for m in ms}
    assert {"P.S.", "R.S.", "conical", "Hv", "Sp"} <= set(d)
    ps, rs = d["P.S."], d["R.S."]
    assert ps.stable and rs.stable
    assert abs(ps.eigenvalue - rs.eigenvalue) < 1e-2 * abs(ps.eigenvalue)
    kept = ["u", "v", "w", "phi", "theta", "p", "q", "r"]
    assert S._shares(ps.vector, kept)[1] > 0.99 and S._shares(rs.vector, kept)[2] > 0.99


def test_degenerate_real_plane_is_split_by_shares():
    """Two equal real roots whose eigen basis mixes a longitudinal and a lateral vector are
    rotated back to the two pure vectors (and named P.S., R.S.)."""
    kept = ["u", "v", "theta", "phi"]
    lon = np.array([1.0, 0.0, 1.0, 0.0]) / math.sqrt(2)
    lat = np.array([0.0, 1.0, 0.0, 1.0]) / math.sqrt(2)
    vals = np.array([-1.0 + 0.0j, -1.0 + 0.0j, -3.0 + 0.0j, -0.01 + 0.0j])
    mixed = np.column_stack([lon + lat, 0.8 * lon - 0.6 * lat, lon, lat])
    mixed = mixed / np.linalg.norm(mixed, axis=0)
    vecs = S._split_coalesced(vals, mixed.astype(complex), kept)
    assert abs(abs(vecs[:, 0] @ lon) - 1) < 1e-12 and abs(abs(vecs[:, 1] @ lat) - 1) < 1e-12


def test_root_locus_figure_labels_do_not_overlap():
    """Fig. 13's labels no longer overlap: every branch is named once, in a legend
    beside the panel, and no two texts of the figure overlap."""
    pytest.importorskip("matplotlib")
    from shroudfan_sim.analysis import plots

    speeds = list(range(6))
    reals = [-0.5, -0.52, -0.55, -1.0, -1.02]  # real branches that start close together
    branches = [
        {"eigenvalues": [complex(x - 0.01 * k, 0.0) for k in speeds], "names": [nm] * 6}
        for x, nm in zip(reals, ["P.S.", "R.S.", "Hv", "A", "B"])
    ]
    branches += [
        {"eigenvalues": [complex(0.4, s * (1.0 + 0.01 * k)) for k in speeds], "names": ["Ph"] * 6}
        for s in (1.0, -1.0)
    ]
    fig = plots._root_locus_fig({"inf": {"speeds": speeds, "branches": branches}})
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    from matplotlib.text import Text

    texts = [t for t in fig.findobj(Text) if t.get_text()]
    texts = list({id(t): t for t in texts if t.get_visible()}.values())  # each artist once
    legend = fig.axes[0].get_legend()
    assert sorted(t.get_text() for t in legend.get_texts()) == sorted(
        ["P.S. 0-5", "R.S. 0-5", "Hv 0-5", "A 0-5", "B 0-5", "Ph 0-5"]
    )  # the conjugate twin of Ph shares its entry
    boxes = [t.get_window_extent(r) for t in texts]
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            assert not boxes[i].overlaps(boxes[j]), (texts[i].get_text(), texts[j].get_text())
    import matplotlib.pyplot as plt

    plt.close(fig)
