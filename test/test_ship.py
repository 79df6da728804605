"""Ship motion in a seaway (world/ship.py): spectra, encounter frequency, deck-plane
kinematics, reproducibility, CSV replay (world/deck_replay.py), the configuration's
validation."""

import copy
import math
import time

import numpy as np
import pytest
from scipy.signal import welch

from shroudfan_sim.model import frames, ground
from shroudfan_sim.world import deck_replay as DR
from shroudfan_sim.world import ship as S
from shroudfan_sim.model.params import ParameterError
from shroudfan_sim.model.slots import GROUND


def _band_ratios(f_w, p_w, theory, edges):
    """Ratio of the Welch PSD integrated over bands to the theoretical integral (rad/s grid)."""
    out = []
    for a, b in zip(edges[:-1], edges[1:]):
        m = (f_w >= a) & (f_w < b)
        out.append(np.trapezoid(p_w[m], f_w[m]) / np.trapezoid(theory[m], f_w[m]))
    return np.array(out)


def test_config_loads_and_sea_state_table():
    cfg = S.load_config()
    assert S.sea_state(4, cfg) == (1.88, 8.8)
    assert S.sea_state(6, cfg) == (5.0, 12.4)
    for bad in (-1, 10, 2.5, True):
        with pytest.raises(ValueError):
            S.sea_state(bad, cfg)


@pytest.mark.parametrize(
    "key, value, word",
    [
        ("motion.roll_damping", -0.1, "non-physical"),
        ("hull.length", "long", "expected a number"),
        ("deck.spot", [1.0, 2.0], "shape"),
    ],
)
def test_config_errors_name_the_key(key, value, word):
    cfg = S.load_config()
    with pytest.raises(ParameterError, match=key.replace(".", r"\.")) as e:
        cfg.with_overrides({key: value})
    assert word in str(e.value)
    tree = copy.deepcopy(cfg.tree)
    del tree["motion"]["roll_period"]
    with pytest.raises(ParameterError, match="motion.roll_period"):
        S.config_from_tree(tree)
    tree = copy.deepcopy(cfg.tree)
    tree["hull"]["beam"]["unit"] = "ft"
    with pytest.raises(ParameterError, match="hull.beam.*unit"):
        S.config_from_tree(tree)


def test_spectra_have_m0_hs2_over_16():
    w = np.linspace(0.01, 20.0, 400001)
    for tp in (7.5, 12.4):
        for spec in (S.bretschneider(w, 2.0, tp), S.jonswap(w, 2.0, tp)):
            assert np.trapezoid(spec, w) == pytest.approx(2.0**2 / 16.0, rel=2e-3)
    # JONSWAP peaks at w_p and is higher there than Bretschneider
    wp = 2 * math.pi / 9.0
    assert S.jonswap(wp, 2.0, 9.0) > 2.0 * S.bretschneider(wp, 2.0, 9.0)


def test_wave_elevation_spectrum_and_significant_height():
    """Welch PSD of the generated elevation at a fixed point vs the Bretschneider input,
    band by band, and H_s = 4 sigma of a long record within 3 %."""
    hs, tp = 3.25, 9.7
    sea = S.make_seaway(hs, tp, wave_from=0.3, seed=11)
    dt = 0.5
    t = np.arange(2**15) * dt  # 4.5 h
    z = sea.elevation(t, 100.0, -40.0)
    assert 4.0 * z.std() == pytest.approx(hs, rel=0.03)
    f, p = welch(z, fs=1 / dt, nperseg=1024)
    w, pw = 2 * math.pi * f, p / (2 * math.pi)  # one-sided per rad/s
    wp = 2 * math.pi / tp
    r = _band_ratios(
        w, pw, S.bretschneider(w, hs, tp), wp * np.array([0.7, 0.85, 1.0, 1.2, 1.5, 2.0, 3.0])
    )
    assert np.all(np.abs(r - 1.0) < 0.12), r


def test_encounter_frequency():
    w = np.linspace(0.3, 2.0, 20)
    assert np.allclose(S.encounter_frequency(w, 0.0, math.pi), w)
    assert np.all(S.encounter_frequency(w, 5.0, math.pi) > w)  # head seas raise it
    assert np.all(S.encounter_frequency(w, 5.0, 0.0) < w)  # following seas lower it
    assert np.allclose(S.encounter_frequency(w, 5.0, math.pi / 2), w)  # beam seas: unchanged
    ship0 = S.Ship(sea_state=4, speed=0.0, seed=1)
    assert np.allclose(ship0.omega_e, ship0.sea.omega)
    head = S.Ship(sea_state=4, speed=8.0, wave_from_relative=0.0, spreading_exponent=0.0, seed=1)
    assert np.allclose(head.beta, math.pi)
    assert np.allclose(head.omega_e, head.sea.omega + head.sea.omega**2 * 8.0 / S.G)


def test_heave_spectrum_in_encounter_domain():
    """Long-crested head seas at 10 kn: the heave record's PSD matches |X_3|^2 S(w) / |dw_e/dw|
    and its variance the integral of |X_3|^2 S (continuous spectrum), within a few %."""
    U = 10 * S.KNOT
    ship = S.Ship(
        sea_state=5,
        speed=U,
        wave_from_relative=0.0,
        spreading_exponent=0.0,
        seed=5,
        components=400,
    )
    dt = 0.25
    t = np.arange(2**15) * dt
    heave = ship.motions(t)[0][:, 2]
    w = np.linspace(0.05, 6.0, 200001)
    X3 = ship.rao(w, math.pi)[2]
    sz = np.abs(X3) ** 2 * S.bretschneider(w, ship.sea.hs, ship.sea.tp)
    var_theory = np.trapezoid(sz, w)
    assert heave.var() == pytest.approx(var_theory, rel=0.06)
    f, p = welch(heave, fs=1 / dt, nperseg=1024)
    we_grid = S.encounter_frequency(w, U, math.pi)
    se = sz / np.abs(1.0 + 2.0 * w * U / S.G)
    wq = 2 * math.pi * f
    theory = np.interp(wq, we_grid, se)
    wpe = S.encounter_frequency(2 * math.pi / ship.sea.tp, U, math.pi)
    r = _band_ratios(wq, p / (2 * math.pi), theory, wpe * np.array([0.6, 0.8, 1.0, 1.25, 1.6]))
    assert np.all(np.abs(r - 1.0) < 0.15), r


def test_long_wave_limit_of_raos():
    """Very long waves: the ship follows the surface (heave = -elevation, pitch = slope)."""
    ship = S.Ship(sea_state=4, speed=0.0, seed=0)
    w = np.array([0.01])
    k = w**2 / S.G
    X = ship.rao(w, math.pi)
    assert X[2, 0] == pytest.approx(-1.0, abs=5e-3)  # heave down = -zeta
    assert X[4, 0] == pytest.approx(1j * k[0], rel=1e-2)  # pitch = d zeta/dx (head seas)
    Xb = ship.rao(w, -math.pi / 2)  # waves travelling to port
    assert Xb[3, 0] == pytest.approx(-1j * k[0] * 0.75, rel=1e-2)  # roll = -r d zeta/dy


def _fd(f, t, h=1e-4):
    return (f(t + h) - f(t - h)) / (2 * h)


def test_deck_plane_kinematics():
    ship = S.Ship(sea_state=6, speed=8.0, heading=0.7, seed=3)
    t = np.linspace(3.0, 300.0, 37)
    st = ship.spot(t)
    assert np.allclose(np.linalg.norm(st.normal, axis=1), 1.0, atol=1e-12)
    assert np.allclose(st.normal_rate, _fd(lambda x: ship.spot(x).normal, t), atol=1e-7)
    assert np.allclose(st.velocity, _fd(lambda x: ship.spot(x).position, t), atol=1e-6)
    assert np.allclose(st.acceleration, _fd(lambda x: ship.spot(x).velocity, t), atol=1e-6)
    # angular velocity: skew(w_ned) = R' R^T
    Rd = _fd(lambda x: frames.euler_to_dcm_batch(*ship.spot(x).euler.T), t)
    R = frames.euler_to_dcm_batch(*st.euler.T)
    W = np.einsum("nij,nkj->nik", Rd, R)
    w_fd = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], 1)
    assert np.allclose(st.omega_ned, w_fd, atol=1e-7)
    # quaternion = Euler
    q = np.array(frames.quat_from_euler(*st.euler[5]))
    assert np.allclose(st.quat[5], q)
    # the scalar (per-step) path equals the vectorised one
    one = ship.spot(float(t[7]))
    for name in (
        "position",
        "velocity",
        "acceleration",
        "normal",
        "normal_rate",
        "omega_body",
        "quat",
    ):
        assert np.allclose(getattr(one, name), getattr(st, name)[7], atol=1e-12), name
    # the spot sits on the deck aft of the c.g.: mean height above the sea, ahead on track
    mean_d = ship.spot(np.linspace(0, 600, 3001)).position[:, 2].mean()
    assert mean_d == pytest.approx(-(1.5 + 4.5), abs=0.15)


def test_ground_plane_slots_feed_ground_geometry():
    ship = S.Ship(sea_state=5, speed=6.0, seed=2)
    t = 42.0
    G = ship.ground_plane(t)
    assert G.shape == (GROUND.N,)
    st = ship.spot(t)
    off = np.array([0.4, -0.2, 0.0])
    p = st.position - 3.0 * st.normal + off  # about 3 m above the deck
    h, hdot = ground.plane_geometry(G, *p, 0.0, 0.0, 0.0)
    assert h == pytest.approx(3.0 - np.dot(off, st.normal), abs=1e-9)

    def height(x):
        g = ship.ground_plane(x)
        return np.dot(g[GROUND.slice("point")] - p, g[GROUND.slice("normal")])

    assert hdot == pytest.approx((height(t + 1e-4) - height(t - 1e-4)) / 2e-4, abs=1e-6)
    assert ship.ground_plane(np.array([1.0, 2.0])).shape == (2, GROUND.N)


def test_reproducible_by_seed():
    a = S.Ship(sea_state=4, seed=123).ground_plane(np.array([0.0, 17.3, 99.9]))
    b = S.Ship(sea_state=4, seed=123).ground_plane(np.array([0.0, 17.3, 99.9]))
    c = S.Ship(sea_state=4, seed=124).ground_plane(np.array([0.0, 17.3, 99.9]))
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)
    # the draws themselves are pinned (PCG64 is platform independent)
    sea = S.make_seaway(1.0, 8.0, 0.0, seed=7, components=8)
    rng = np.random.Generator(np.random.PCG64(7))
    rng.random(8)
    assert np.allclose(sea.phase, rng.random(8) * 2 * math.pi)


def test_csv_replay_round_trip(tmp_path):
    ship = S.Ship(sea_state=5, speed=7.0, heading=3.0, seed=9)  # yaw near +-pi: unwrap
    t = np.arange(0.0, 120.0, 0.1)
    rec = ship.spot(t)
    path = tmp_path / "deck.csv"
    DR.write_deck_csv(path, rec)
    rp = DR.DeckReplay.from_csv(path)
    back = rp.spot(t)
    assert np.allclose(back.position, rec.position, atol=1e-9)
    assert np.allclose(np.angle(np.exp(1j * (back.euler - rec.euler))), 0.0, atol=1e-9)
    mid = t[100:-100] + 0.05  # between samples
    a, b = ship.spot(mid), rp.spot(mid)
    assert np.abs(a.position - b.position).max() < 2e-3
    assert np.abs(a.velocity - b.velocity).max() < 2e-2
    assert np.abs(a.normal - b.normal).max() < 1e-4
    # replay's rates are the derivatives of its interpolant
    assert np.allclose(b.velocity, _fd(lambda x: rp.spot(x).position, mid), atol=1e-6)
    assert np.allclose(b.normal_rate, _fd(lambda x: rp.spot(x).normal, mid), atol=1e-7)
    # held at the ends, with zero rates
    end = rp.spot(500.0)
    assert np.allclose(end.position, rec.position[-1], atol=1e-9) and np.allclose(
        end.velocity, 0.0
    )
    with pytest.raises(ValueError, match="outside"):
        DR.DeckReplay.from_csv(path, hold=False).spot(500.0)


def test_csv_errors_name_the_problem(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("t,n,e,d,roll,pitch\n0,0,0,0,0,0\n")
    with pytest.raises(ValueError, match="yaw"):
        DR.DeckReplay.from_csv(p)
    p.write_text(
        "t,n,e,d,roll,pitch,yaw\n"
        + "".join(f"{i},0,0,0,0,0,{'x' if i == 3 else 0}\n" for i in range(6))
    )
    with pytest.raises(ValueError, match="line 5"):
        DR.DeckReplay.from_csv(p)
    p.write_text(
        "t,n,e,d,roll,pitch,yaw\n"
        + "".join(f"{[0, 1, 1, 2, 3][i]},0,0,0,0,0,0\n" for i in range(5))
    )
    with pytest.raises(ValueError, match="increase"):
        DR.DeckReplay.from_csv(p)


def test_statistics_grow_with_sea_state():
    prev = None
    for ss in (3, 4, 5, 6):
        st = S.Ship(
            sea_state=ss, speed=10 * S.KNOT, wave_from_relative=math.radians(45), seed=1
        ).statistics()
        assert st["heave"]["significant_amplitude"] == pytest.approx(2 * st["heave"]["rms"])
        if prev:
            for k in ("heave", "roll", "pitch", "spot_vertical"):
                assert st[k]["rms"] > prev[k]["rms"]
        prev = st
    # the analytic statistics equal a record's
    ship = S.Ship(sea_state=5, seed=4)
    rec = ship.motions(np.arange(0, 20000.0, 0.5))[0]
    assert rec[:, 2].std() == pytest.approx(ship.statistics()["heave"]["rms"], rel=0.05)


def test_replay_csv_without_end_is_refused_promptly():
    # /dev/zero never ends: the read stops at the size bound with a one-line error
    t0 = time.monotonic()
    with pytest.raises(ValueError) as exc:
        DR.DeckReplay.from_csv("/dev/zero")
    assert time.monotonic() - t0 < 30.0
    msg = str(exc.value)
    assert "\n" not in msg and msg == "/dev/zero: larger than 64 MB"


def test_replay_csv_larger_than_the_bound_is_refused(tmp_path):
    p = tmp_path / "huge.csv"
    with open(p, "wb") as f:  # sparse: no disk used
        f.write(b"t,n,e,d,roll,pitch,yaw\n")
        f.truncate(64 * 2**20 + 1)
    with pytest.raises(ValueError, match=r"huge\.csv: larger than 64 MB$"):
        DR.DeckReplay.from_csv(p)


def test_replay_csv_not_utf8_names_the_file(tmp_path):
    p = tmp_path / "latin1.csv"
    p.write_bytes(b"t,n,e,d,roll,pitch,yaw\n0,0,0,0,0,0,0\n# caf\xe9\n")
    with pytest.raises(ValueError, match=r"latin1\.csv: not UTF-8 text \(byte 0xe9 on line 3\)"):
        DR.DeckReplay.from_csv(p)


@pytest.mark.parametrize("t0", [0.0, 37.26, 4000.02])
def test_the_motion_on_a_grid_of_times_is_the_direct_one(t0):
    """Ship.spot(t, grid=True) (the phasors rotated step by step, rl/tasks.py's chunks) gives
    the direct form's motion to rounding: 51 control times of 0.02 s, three seas."""
    t = t0 + np.arange(51) / 50.0
    for sea, seed in ((3, 1), (5, 7), (6, 2)):
        ship = S.Ship(sea_state=sea, speed=8.0, heading=0.3, seed=seed)
        a, b = ship.spot(t), ship.spot(t, grid=True)
        for name in ("position", "velocity", "quat", "omega_ned"):
            x, y = getattr(a, name), getattr(b, name)
            scale = max(1.0, float(np.max(np.abs(x))))
            assert np.max(np.abs(x - y)) < 1e-12 * scale, (name, np.max(np.abs(x - y)))
        assert not np.array_equal(a.position, b.position)  # (not the direct form itself)
    with pytest.raises(ValueError, match="evenly spaced"):
        ship.spot(np.array([0.0, 0.02, 0.05]), grid=True)


def test_the_deck_kinematics_cross_product_is_numpys():
    """deck_state._cross (the spot motion's w x r) is np.cross bit for bit, broadcast both ways,
    at extreme magnitudes and with non-finite entries."""
    from shroudfan_sim.world.deck_state import _cross

    rng = np.random.default_rng(3)
    for sa, sb in (((51, 3), (51, 3)), ((3,), (51, 3)), ((51, 3), (3,)), ((3,), (3,))):
        a = rng.normal(size=sa) * rng.choice([1e-300, 1.0, 1e300], size=sa)
        b = rng.normal(size=sb)
        b.flat[0] = np.inf
        a.flat[-1] = np.nan
        assert np.array_equal(_cross(a, b), np.cross(a, b), equal_nan=True)


def test_the_spreading_table_is_made_once_per_exponent():
    """spreading_cdf_inverse draws through one tabulated CDF per exponent (spreading_table,
    cached): the trapezoidal CDF of cos^n on 2001 offsets, made once, read-only, and the
    draws those of np.interp on the table made afresh, bit for bit."""
    S.spreading_table.cache_clear()
    u = np.random.default_rng(5).random(300)
    for n in (2.0, 7.5):
        mu = np.linspace(-0.5 * math.pi, 0.5 * math.pi, 2001)
        pdf = np.cos(mu) ** n
        cdf = np.concatenate([[0.0], np.cumsum(0.5 * (pdf[1:] + pdf[:-1]) * np.diff(mu))])
        cdf /= cdf[-1]
        first = S.spreading_cdf_inverse(u, n)
        assert first.tobytes() == np.interp(u, cdf, mu).tobytes()
        assert S.spreading_cdf_inverse(u, n).tobytes() == first.tobytes()
        table_cdf, table_mu = S.spreading_table(n)
        assert table_cdf.tobytes() == cdf.tobytes() and table_mu.tobytes() == mu.tobytes()
        assert not table_cdf.flags.writeable and not table_mu.flags.writeable
    info = S.spreading_table.cache_info()
    assert info.misses == 2 and info.hits >= 4, info


def _numpy_ship_arrays(ship, w, beta):
    """The RAOs, beta, w_e and motion matrices as the numpy expressions of Ship.rao's
    docstring form them (the constructor's form before ship_kernels)."""
    c = ship.config
    k = w * w / S.G
    L, B, T = c["hull.length"], c["hull.beam"], c["hull.draft"]
    cb, sb = np.cos(beta), np.sin(beta)
    uL, uB = 0.5 * k * L * cb, 0.5 * k * B * sb
    sL, sB = np.sinc(uL / math.pi), np.sinc(uB / math.pi)

    def moment(x):
        small = np.abs(x) < 1e-3
        xs = np.where(small, 1.0, x)
        return np.where(small, 1.0 - x * x / 10.0, 3.0 * (np.sin(xs) - xs * np.cos(xs)) / xs**3)

    def second_order(we, period, zeta):
        wn = 2.0 * math.pi / period
        return wn * wn / (wn * wn - we * we + 2j * zeta * wn * we)

    att = np.exp(-k * T)
    we = w - w * w * ship.speed * np.cos(beta) / S.G
    H3, H4, H5 = (
        second_order(we, c[f"motion.{m}_period"], c[f"motion.{m}_damping"])
        for m in ("heave", "roll", "pitch")
    )
    me = sL * sB * att
    X = np.stack(
        np.broadcast_arrays(
            c["motion.surge_gain"] * (-1j) * cb * me,
            c["motion.sway_gain"] * (-1j) * sb * me,
            -me * H3,
            (1j) * k * sb * moment(uB) * sL * c["motion.roll_wave_slope_factor"] * H4,
            (-1j) * k * cb * moment(uL) * sB * att * H5,
            c["motion.yaw_gain"] * (-1.0) * k * sb * cb * moment(uL) * sB * att,
        )
    ).astype(complex)
    return X, we


@pytest.mark.parametrize(
    "kw",
    [
        dict(sea_state=4, speed=5.0, wave_from_relative=0.7, seed=3),
        dict(sea_state=6, speed=12.0, heading=-2.0, wave_from_relative=2.9, seed=8),  # w_e < 0
        dict(sea_state=2, speed=0.0, heading=3.0, seed=1, spreading_exponent=0.0),
        dict(sea_state=5, speed=8.0, seed=2, components=100, spectrum="jonswap"),
        dict(sea_state=9, speed=4.0, seed=4, position=(120.0, -35.0)),
    ],
)
def test_the_constructor_gives_the_numpy_forms_bits(kw):
    """Ship's compiled constructor (ship_kernels.ship_matrices, rao_rows) gives the numpy
    expressions' bits: beta, w_e, the complex amplitudes and the motion matrices, and
    Ship.rao on any grid."""
    ship = S.Ship(**kw)
    sea = ship.sea
    beta = np.mod(sea.chi - ship.heading, 2.0 * math.pi)
    X, we = _numpy_ship_arrays(ship, sea.omega, beta)
    A = X * sea.amplitude
    expect = {
        "beta": beta,
        "omega_e": we,
        "complex_amplitude": A,
        "_M0": np.concatenate([A.real, -A.imag], axis=1),
        "_M1": np.concatenate([-A.imag * we, -A.real * we], axis=1),
        "_M2": np.concatenate([-A.real * we**2, A.imag * we**2], axis=1),
    }
    for name, want in expect.items():
        got = getattr(ship, name)
        assert got.shape == want.shape and got.tobytes() == want.tobytes(), name
    w = np.linspace(0.01, 4.0, 57)
    for b in (math.pi, 0.3, np.linspace(-7.0, 7.0, 57), np.linspace(0.0, 6.0, 3)[:, None]):
        want = _numpy_ship_arrays(ship, w, np.asarray(b, dtype=float))[0]
        got = ship.rao(w, b)
        assert got.shape == want.shape and got.tobytes() == want.tobytes(), b


def test_kinematics_rows_is_the_broadcast_kinematics():
    """deck_state.kinematics_rows (the compiled rows of the grid form and of a single time)
    gives the broadcast numpy kinematics' values to rounding, every field."""
    from shroudfan_sim.world import deck_state as D

    rng = np.random.default_rng(11)
    T = 40
    Bd = rng.normal(size=(T, D.BODY.N)) * 3.0
    Bd[:, D.BODY.slice("euler")] = rng.uniform(-3.0, 3.0, (T, 3))
    lever = np.array([-12.0, 1.5, -4.0])
    t = np.arange(T) * 0.1
    rows = D.kinematics_rows(t, Bd, lever)
    part = {n: Bd[:, D.BODY.slice(n)] for n in D.BODY.spans}
    base = (part["position"], part["velocity"], part["acceleration"])
    angles = (part["euler"], part["euler_rate"], part["euler_accel"])
    broad = D.kinematics(t, *base, *angles, lever)
    assert set(vars(broad)) == set(vars(rows))
    for name in vars(broad):
        x, y = getattr(broad, name), getattr(rows, name)
        assert x.shape == y.shape, name
        assert np.allclose(x, y, rtol=0.0, atol=1e-13 * max(1.0, np.abs(x).max())), name


def test_the_grid_motions_are_one_product_of_the_stacked_matrices(monkeypatch):
    """On a grid the three motion matrices are one stacked (18, 2K) matrix (the direct
    form's M0, M1, M2 are views of it) times the basis, in blocks of rows of fewer than 2^19
    multiply-adds (OpenBLAS runs those on one thread): the three products' values to
    rounding."""
    ship = S.Ship(sea_state=6, speed=8.0, heading=0.3, seed=2)
    t = 37.26 + np.arange(51) / 50.0
    B = ship._basis(t, grid=True)
    three = (B @ ship._M0.T, B @ ship._M1.T, B @ ship._M2.T)
    for m in (ship._M0, ship._M1, ship._M2):
        assert np.shares_memory(m, ship._M)
    sizes, matmul = [], np.matmul

    def counted(a, b, **kw):
        sizes.append(a.shape[0] * a.shape[1] * b.shape[1])
        return matmul(a, b, **kw)

    monkeypatch.setattr(np, "matmul", counted)
    grid = ship.motions(t, grid=True)
    monkeypatch.undo()
    assert sizes and max(sizes) < 2**19 and sum(sizes) == 51 * 18 * B.shape[1], sizes
    for a, b in zip(three, grid):
        assert a.shape == b.shape and np.max(np.abs(a - b)) < 1e-13 * np.max(np.abs(a))


def test_the_grid_kernels_take_one_signature_whatever_the_times():
    """The grid form's kernels are compiled for one signature: read-only, strided or integer
    times (a landing's frozen chunk times, a slice) and a read-only lever compile nothing
    new (the nodes' warm-up compiles that one: test_warmup)."""
    from shroudfan_sim.model import jit
    from shroudfan_sim.world import ship_kernels as K
    from shroudfan_sim.world.deck_state import _point_rows

    if not jit.ENABLED:
        pytest.skip("the kernels run as plain Python (SHROUDFAN_NO_JIT)")
    ship = S.Ship(sea_state=4, seed=1)
    frozen = np.arange(51) * 0.02
    frozen.flags.writeable = False
    lever = np.array([-10.0, 0.5, -3.0])
    lever.flags.writeable = False
    ship.spot(np.arange(51) * 0.02, grid=True)
    ship.rao(np.linspace(0.1, 2.0, 5), np.broadcast_to(math.pi, (5,)))
    kernels = (K.grid_basis, K.body_rows, K.rao_rows, _point_rows)
    before = [len(k.signatures) for k in kernels]
    for t in (frozen, (np.arange(102) * 0.01)[::2], np.arange(51)):
        ship.spot(t, grid=True)
        ship.state(t, lever, grid=True)
    ship.rao(np.linspace(0.1, 2.0, 5), np.broadcast_to(math.pi, (5,)))
    assert [len(k.signatures) for k in kernels] == before == [1, 1, 1, 1]
