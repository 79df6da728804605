"""Wind (world/wind.py): mean profile, MIL-F-8785C turbulence (Dryden exact filters, von
Karman synthesis), 1-cosine gusts, air-wake models (world/airwake.py), the per-step wind at
the vehicle."""

import math

import numpy as np
import pytest
from scipy.signal import welch

from shroudfan_sim.world import airwake as A
from shroudfan_sim.world import ship as S
from shroudfan_sim.world import wind as W

FT = 0.3048


def test_log_profile_through_reference_and_at_20_ft():
    m = W.MeanWind(10.0, direction_from=math.radians(90))  # an east wind
    assert m.speed(10.0) == pytest.approx(10.0, rel=1e-9)
    # Charnock: z0 = alpha u*^2/g and U(z) = u*/kappa ln(z/z0)
    assert m.z0 == pytest.approx(0.0144 * m.u_star**2 / S.G, rel=1e-9)
    assert m.speed(20 * FT) == pytest.approx(
        10.0 * math.log(6.096 / m.z0) / math.log(10.0 / m.z0), rel=1e-9
    )
    assert 9.4 < m.w20() < 9.7  # about 0.955 U10 over the sea
    assert np.allclose(m.velocity(10.0), [0.0, -10.0, 0.0], atol=1e-9)  # blowing toward the west
    p = W.MeanWind(10.0, profile="power")
    assert p.speed(6.0) == pytest.approx(10.0 * 0.6**0.12)
    assert W.MeanWind(10.0, profile="uniform").speed(2.0) == 10.0
    assert m.speed_at(3.0) == pytest.approx(m.speed(3.0))
    with pytest.raises(ValueError):
        W.MeanWind(-1.0)


def test_mil_f_8785c_low_altitude_parameters():
    sigma, L = W.low_altitude(100 * FT, 30 * 0.514444)
    d = 0.177 + 0.000823 * 100
    assert sigma[2] == pytest.approx(0.1 * 30 * 0.514444)
    assert sigma[0] == pytest.approx(sigma[2] / d**0.4) and sigma[1] == sigma[0]
    assert L[2] == pytest.approx(100 * FT)
    assert L[0] == pytest.approx(100 / d**1.2 * FT) and L[1] == L[0]
    # clamped to 10 ft below
    assert np.allclose(W.low_altitude(0.5, 10.0)[1], W.low_altitude(10 * FT, 10.0)[1])


def _welch_bands(x, dt, theory, bands):
    f, p = welch(x, fs=1 / dt, nperseg=4096)
    w, pw = 2 * math.pi * f, p / (2 * math.pi)
    th = theory(np.maximum(w, 1e-9))
    out = []
    for a, b in bands:
        m = (w >= a) & (w < b)
        out.append(np.trapezoid(pw[m], w[m]) / np.trapezoid(th[m], w[m]))
    return np.array(out)


def test_dryden_psd_intensity_and_correlation():
    """Welch PSD of the exact-filter Dryden series vs the MIL-F-8785C spectra, the sigmas,
    and the correlation at one scale length: e^-1 (u), (1 - 1/2) e^-1 (w)."""
    V, h, w20, dt, n = 30.0, 10.0, 12.0, 0.02, 2**17
    sigma, L = W.low_altitude(h, w20)
    x = W.Turbulence("dryden", seed=3).series(n, dt, V, h, w20)
    assert np.allclose(x.std(axis=0) / sigma, 1.0, atol=0.06)
    for i, comp in enumerate("uvw"):
        wc = V / L[i]
        bands = [(0.3 * wc, wc), (wc, 3 * wc), (3 * wc, 10 * wc), (10 * wc, 30 * wc)]
        bands = [(a, b) for a, b in bands if b < 0.25 * 2 * math.pi / dt]
        r = _welch_bands(x[:, i], dt, lambda w: W.dryden_psd(w, sigma[i], L[i], V, comp), bands)
        assert np.all(np.abs(r - 1.0) < 0.15), (comp, r)
    lag_u = int(round(L[0] / V / dt))
    lag_w = int(round(L[2] / V / dt))
    ru = np.mean(x[:-lag_u, 0] * x[lag_u:, 0]) / x[:, 0].var()
    rw = np.mean(x[:-lag_w, 2] * x[lag_w:, 2]) / x[:, 2].var()
    assert ru == pytest.approx(math.exp(-1), abs=0.06)
    assert rw == pytest.approx(0.5 * math.exp(-1), abs=0.06)


def test_dryden_exact_for_any_step():
    """Coarse steps (ds = 0.7 L) keep the variance and the lag-one correlation exact."""
    V, h, w20 = 10.0, 20.0, 10.0
    sigma, L = W.low_altitude(h, w20)
    dt = 0.7 * L[2] / V
    x = W.Turbulence("dryden", seed=8).series(40000, dt, V, h, w20)
    assert x[:, 2].std() / sigma[2] == pytest.approx(1.0, abs=0.03)
    r1 = np.mean(x[:-1, 2] * x[1:, 2]) / x[:, 2].var()
    assert r1 == pytest.approx((1 - 0.35) * math.exp(-0.7), abs=0.02)


def test_von_karman_psd():
    V, h, w20, dt, n = 30.0, 10.0, 12.0, 0.02, 2**16
    sigma, L = W.low_altitude(h, w20)
    x = W.Turbulence("von_karman", seed=4).series(n, dt, V, h, w20)
    assert np.allclose(x.std(axis=0) / sigma, 1.0, atol=0.08)
    for i, comp in enumerate("uvw"):
        wc = V / L[i]
        bands = [
            (a, b)
            for a, b in [(wc, 3 * wc), (3 * wc, 10 * wc), (10 * wc, 30 * wc)]
            if b < 0.25 * 2 * math.pi / dt
        ]
        r = _welch_bands(
            x[:, i], dt, lambda w: W.von_karman_psd(w, sigma[i], L[i], V, comp), bands
        )
        assert np.all(np.abs(r - 1.0) < 0.2), (comp, r)


def test_turbulence_reproducible_by_seed():
    a = W.Turbulence("dryden", seed=1).series(500, 0.01, 10.0, 10.0, 8.0)
    b = W.Turbulence("dryden", seed=1).series(500, 0.01, 10.0, 10.0, 8.0)
    c = W.Turbulence("dryden", seed=2).series(500, 0.01, 10.0, 10.0, 8.0)
    assert np.array_equal(a, b) and not np.allclose(a, c)
    w1 = W.Wind(8.0, seed=5)
    w2 = W.Wind(8.0, seed=5)
    s1 = [w1.velocity(k * 0.01, (0, 0, -10.0), (3.0, 0, 0)) for k in range(200)]
    s2 = [w2.velocity(k * 0.01, (0, 0, -10.0), (3.0, 0, 0)) for k in range(200)]
    assert np.array_equal(np.array(s1), np.array(s2))
    w1.reset()
    assert np.array_equal(w1.velocity(0.0, (0, 0, -10.0)), s1[0])


def test_gusts():
    g = W.Gust((0.0, 4.0, -2.0), start=10.0, duration=4.0)
    t = np.array([9.0, 10.0, 11.0, 12.0, 14.0, 15.0])
    v = g.velocity(t)
    assert np.allclose(v[[0, 1, 4, 5]], 0.0)
    assert np.allclose(v[3], [0.0, 4.0, -2.0])  # peak at T/2
    assert np.allclose(v[2], 0.5 * np.array([0.0, 4.0, -2.0]))
    r = W.Gust((3.0, 0, 0), start=0.0, duration=2.0, shape="rise")
    assert np.allclose(r.velocity(np.array([-1.0, 1.0, 2.0, 50.0]))[:, 0], [0.0, 1.5, 3.0, 3.0])
    w = W.Wind(0.0, turbulence=None, gusts=[g])
    assert np.allclose(w.velocity(12.0, (0, 0, -5)), [0.0, 4.0, -2.0])


def test_turbulence_axes_follow_the_mean_wind():
    """u (the larger sigma) along the wind: an east wind puts sigma_u on the e axis."""
    w = W.Wind(10.0, direction_from=math.radians(90), seed=2)
    mean = w.mean.velocity(30.0)
    x = np.array([w.velocity(k * 0.05, (0, 0, -30.0)) for k in range(20000)]) - mean
    sd = x.std(axis=0)
    sigma, _ = W.low_altitude(30.0, w.w20)
    assert sd[1] == pytest.approx(sigma[0], rel=0.15)
    assert sd[2] == pytest.approx(sigma[2], rel=0.15)
    with pytest.raises(ValueError, match="backwards"):
        w.velocity(1.0, (0, 0, -30.0))


def test_gridded_airwake_exact_on_nodes_and_trilinear(tmp_path):
    x, y, z = np.linspace(-80, -30, 6), np.linspace(-10, 10, 5), np.linspace(-20, -4, 4)
    X, Y, Z = np.meshgrid(x, y, z, indexing="ij")
    rng = np.random.default_rng(0)
    vel = rng.normal(size=X.shape + (3,))
    sig = rng.uniform(0, 0.3, size=X.shape + (3,))
    g = A.GriddedAirWake(x, y, z, vel, sig, azimuth=0.0)
    nodes = np.stack([X, Y, Z], -1).reshape(-1, 3)
    v, s, inside = g.interpolate(nodes)
    assert inside.all()
    assert np.allclose(v, vel.reshape(-1, 3)) and np.allclose(s, sig.reshape(-1, 3))
    # a trilinear field is reproduced exactly between the nodes
    f = lambda p: (1 + 0.1 * p[..., 0]) * (2 - 0.05 * p[..., 1]) * (0.3 + 0.02 * p[..., 2])
    lin = A.GriddedAirWake(x, y, z, np.repeat(f(np.stack([X, Y, Z], -1))[..., None], 3, -1))
    q = rng.uniform([-80, -10, -20], [-30, 10, -4], (50, 3))
    assert np.allclose(lin.interpolate(q)[0][:, 0], f(q))
    # outside the grid: no perturbation
    dv, ds = g.perturbation(np.array([[0.0, 0.0, -10.0]]), np.array([-15.0, 0, 0]))
    assert np.allclose(dv, 0) and np.allclose(ds, 0)
    # NPZ and CSV round trips
    g.save_npz(tmp_path / "wake.npz")
    g2 = A.GriddedAirWake.load(tmp_path / "wake.npz")
    assert np.allclose(g2.interpolate(q)[0], g.interpolate(q)[0])
    order = rng.permutation(len(nodes))
    rows = np.concatenate([nodes, vel.reshape(-1, 3), sig.reshape(-1, 3)], 1)[order]
    with open(tmp_path / "wake.csv", "w") as fh:
        fh.write("# azimuth_deg: 30\nx,y,z,u,v,w,sigma_u,sigma_v,sigma_w\n")
        for r in rows:
            fh.write(",".join(repr(float(c)) for c in r) + "\n")
    g3 = A.GriddedAirWake.load(tmp_path / "wake.csv")
    assert g3.azimuth == pytest.approx(math.radians(30))
    assert np.allclose(g3.interpolate(q)[1], g.interpolate(q)[1])
    with open(tmp_path / "bad.csv", "w") as fh:
        fh.write("x,y,z,u,v\n0,0,0,1,1\n")
    with pytest.raises(ValueError, match="missing column"):
        A.GriddedAirWake.load(tmp_path / "bad.csv")


def test_gridded_airwake_csv_beyond_the_bound_is_refused(tmp_path):
    # a header and then a sparse tail past CSV_LIMIT: refused at the bound with one line
    p = tmp_path / "huge.csv"
    with open(p, "wb") as f:  # sparse: no disk used
        f.write(b"x,y,z,u,v,w\n")
        f.truncate(A.CSV_LIMIT + 1)
    with pytest.raises(ValueError, match=r"huge\.csv: larger than 256 MB$"):
        A.GriddedAirWake.load(p)


def test_builtin_wake_deficit_and_recovery():
    wk = A.HangarWake()
    H, xh, zd = wk.H, wk.xh, wk.z_deck
    vrel = np.array([-15.0, 0.0, 0.0])  # 15 m/s head wind over deck

    def at(xi, zeta, y=0.0, v=vrel):
        return wk.perturbation(np.array([xh - xi * H, y, zd - zeta * H]), v)

    dv, sg = at(0.5, 0.4)
    assert dv[0] > 0.6 * 15.0  # deficit behind the hangar (opposes -x flow)
    assert sg[0] > 0.08 * 15.0  # raised turbulence
    assert at(1.0, 0.6)[0][2] > 0.0  # downwash (NED/FRD down positive)
    assert at(10.0, 0.4)[0][0] < 0.1 * 15.0  # recovery downstream
    assert np.allclose(at(-1.0, 1.5)[0], 0.0)  # nothing ahead of the hangar face
    assert np.allclose(at(1.0, 3.0)[0][:2], 0.0, atol=1e-3)  # nothing well above it
    assert abs(at(0.5, 0.4, y=20.0)[0][0]) < 1e-3  # nor beside it
    assert np.allclose(at(0.5, 0.4, v=np.array([15.0, 0, 0]))[0], 0.0)  # wind from astern
    # vectorised == per point
    pts = np.array([[xh - 3.0, 1.0, zd - 2.0], [xh - 12.0, -3.0, zd - 5.0]])
    dvv, sgv = wk.perturbation(pts, vrel)
    assert np.allclose(dvv[1], wk.perturbation(pts[1], vrel)[0])


def test_wind_for_wod_reference_speed_kept_per_config():
    # the kept reference speed is the computed one bit for bit, and a config with another
    # Charnock constant (another profile) gets its own, not the kept one
    ship = S.Ship(sea_state=4, speed=8.0, seed=1)
    W._REFERENCE_SPEEDS.clear()
    first = W.wind_for_wod(ship, 12.0, 0.3, turbulence=None).mean.speed_ref
    kept = W.wind_for_wod(ship, 12.0, 0.3, turbulence=None).mean.speed_ref
    W._REFERENCE_SPEEDS.clear()
    again = W.wind_for_wod(ship, 12.0, 0.3, turbulence=None).mean.speed_ref
    assert first == kept == again
    rough = S.default_config().with_overrides({"wind.charnock": 0.05})
    other = S.Ship(sea_state=4, speed=8.0, seed=1, config=rough)
    w = W.wind_for_wod(other, 12.0, 0.3, turbulence=None)
    assert w.mean.speed_ref != first
    assert w.wind_over_deck()[0] == pytest.approx(12.0, rel=1e-6)


def test_wind_over_deck_and_airwake_move_with_the_ship():
    ship = S.Ship(sea_state=4, speed=8.0, heading=math.radians(30), seed=1)
    w = W.wind_for_wod(ship, 15.0, math.radians(20), turbulence=None)
    spd, ang = w.wind_over_deck()
    assert spd == pytest.approx(15.0, rel=1e-6) and ang == pytest.approx(
        math.radians(20), abs=1e-6
    )
    free = W.wind_for_wod(ship, 15.0, math.radians(20), turbulence=None, airwake=None)
    for t in (0.0, 60.0):
        track, _ = ship.mean_track(t)
        c, s = math.cos(ship.heading), math.sin(ship.heading)
        behind = track + np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ np.array(
            [-40.0, 0.0, -6.5]
        )
        ahead = track + np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ np.array([40.0, 0.0, -8.5])
        wb, fb = w.velocity(t, behind), free.velocity(t, behind)
        # relative wind over the deck is reduced behind the hangar, not ahead of the ship
        vs = ship.mean_track(t)[1]
        assert np.linalg.norm((wb - vs)[:2]) < 0.7 * np.linalg.norm((fb - vs)[:2])
        assert np.allclose(w.velocity(t, ahead), free.velocity(t, ahead))
