"""The sensors an autopilot reads (world/sensors.py), model only: the IMU's
specific force and its noise against the ADIS16470 figures (Allan deviation), the laser
range against geometry, WGS-84 against a published pair, the GNSS Gauss-Markov error, the
deck-relative pose against the exact one, rates, latencies, seeds and switches."""

import math

import numpy as np
import pytest

from shroudfan_sim.model import frames
from shroudfan_sim.model import ground as gnd
from shroudfan_sim.world import sensors as sen
from shroudfan_sim.model.atmosphere import G0
from shroudfan_sim.model.params import ParameterError
from shroudfan_sim.model.slots import GROUND, OUT, STATE
from shroudfan_sim.model.vehicle import Vehicle, make_env, make_state
from shroudfan_sim.sim.simcore import InitialCondition, SimCore, deck_quaternion_enu

CFG = sen.load_config()
_POS, _QUAT = STATE.slice("position"), STATE.slice("quat")


@pytest.fixture(scope="module")
def vehicle():
    return Vehicle()


def states(n, position=(0.0, 0.0, 0.0), euler=(0.0, 0.0, 0.0)):
    return np.tile(make_state(position_ned=position, euler=euler), (n, 1))


def allan(y, rate, tau):
    """Non-overlapping Allan variance of records y (..., samples) at cluster time tau."""
    m = int(round(tau * rate))
    k = y.shape[-1] // m
    avg = y[..., : k * m].reshape(y.shape[:-1] + (k, m)).mean(-1)
    return 0.5 * np.mean(np.diff(avg, axis=-1) ** 2)


def imu_record(imu, seconds, n):
    """(accel, gyro) records (N, 3, samples) of an IMU at rest in free fall (zero truth)."""
    X, out = states(n), np.zeros((n, OUT.N))
    acc, gyr = [], []
    steps = int(round(seconds / imu.period))
    for k in range(steps):
        t = k * imu.period
        imu.sample(t, X, out, 1.0)
        for _, f, w in imu.pop(t + 1.0):
            acc.append(f)
            gyr.append(w)
    return np.stack(acc, -1), np.stack(gyr, -1)


# --- IMU -----------------------------------------------------------------------------------
@pytest.mark.parametrize("mode", ["deck", "air"])
def test_imu_specific_force_is_minus_g_along_body_z_at_rest_and_in_hover(vehicle, mode):
    """At rest on the deck and in the trimmed hover the specific force is -g along body z
    (FRD), +9.81 m/s^2 up in FLU -- not the zero acceleration."""
    for noise in (False, True):
        core = SimCore(
            vehicle,
            initial=InitialCondition(mode=mode, h_over_r=4.0),
            command_timeout=0.0,
            sensors=sen.SensorSuite(noise=noise, seed=4),
        )
        core.step(200)  # 0.5 s
        msgs = core.pop_sensors()["imu"]
        f = np.array([m[1][0] for m in msgs[-40:]])
        w = np.array([m[2][0] for m in msgs[-40:]])
        tol = 1e-3 if not noise else 5 * CFG["imu.accel_turn_on_bias"] + 0.01
        assert f.mean(0) == pytest.approx([0.0, 0.0, -G0], abs=tol)
        assert frames.frd_to_flu(f.mean(0))[2] == pytest.approx(G0, abs=tol)
        assert np.abs(w.mean(0)).max() < (1e-4 if not noise else 5 * CFG["imu.gyro_turn_on_bias"])
        if noise:  # the white noise is there, of the datasheet's size
            sd = f.std(0).mean()
            expect = CFG["imu.accel_noise_density"] * math.sqrt(CFG["imu.rate"])
            assert 0.6 * expect < sd < 1.6 * expect


def test_imu_samples_at_exactly_its_period_and_is_delivered_after_its_latency(vehicle):
    core = SimCore(vehicle, command_timeout=0.0, sensors=sen.SensorSuite(noise=False))
    core.step(401)  # 1.0025 s
    msgs = core.pop_sensors()
    stamps = np.array([m[0] for m in msgs["imu"]])
    period = 1.0 / CFG["imu.rate"]
    np.testing.assert_allclose(np.diff(stamps), period, atol=1e-12)
    assert stamps[0] == 0.0
    # measurements are delivered latency after their stamp: the last one is due by now
    assert stamps[-1] + CFG["imu.latency"] <= core.t + 1e-9
    assert stamps[-1] + period + CFG["imu.latency"] > core.t
    assert len(msgs["range"]) == 1 + int(CFG["range.rate"] * (core.t - CFG["range.latency"]))


def test_gyro_and_accel_allan_deviation_at_one_second_match_the_noise_densities():
    imu = sen.Imu(CFG, n=8, seed=11)
    acc, gyr = imu_record(imu, 120.0, 8)
    rate = CFG["imu.rate"]
    for rec, key in ((gyr, "imu.gyro_noise_density"), (acc, "imu.accel_noise_density")):
        adev = math.sqrt(allan(rec, rate, 1.0))
        assert adev == pytest.approx(CFG[key], rel=0.10), key  # sigma(1 s) = N / sqrt(1 s)
        # and the white noise per sample is N sqrt(rate)
        assert np.std(np.diff(rec, axis=-1)) / math.sqrt(2) == pytest.approx(
            CFG[key] * math.sqrt(rate), rel=0.05
        )


def test_bias_random_walk_grows_as_k_sqrt_tau_over_3():
    """With the white noise off the Allan deviation of the bias is K sqrt(tau / 3) and grows
    as sqrt(tau) (sampled at 10 Hz to keep the record short: K sqrt(dt) per sample)."""
    v = sen.load_config(
        overrides={"imu.gyro_noise_density": 0.0, "imu.accel_noise_density": 0.0, "imu.rate": 10}
    )
    imu = sen.Imu(v, n=20, seed=5)
    acc, gyr = imu_record(imu, 4000.0, 20)
    for rec, key in ((gyr, "imu.gyro_bias_random_walk"), (acc, "imu.accel_bias_random_walk")):
        a100 = math.sqrt(allan(rec, 10.0, 100.0))
        a400 = math.sqrt(allan(rec, 10.0, 400.0))
        assert a100 == pytest.approx(CFG[key] * math.sqrt(100.0 / 3.0), rel=0.15), key
        assert a400 / a100 == pytest.approx(2.0, rel=0.2)  # sqrt(400 / 100)
    # and the default ADIS16470 record is white at 1 s (the walk is 80 x smaller there)
    assert (
        CFG["imu.gyro_bias_random_walk"] * math.sqrt(1 / 3) < 0.02 * CFG["imu.gyro_noise_density"]
    )


# --- range ---------------------------------------------------------------------------------
def one_range(X, ground):
    r = sen.Range(CFG, n=len(X), noise=False)
    E = np.tile(make_env(ground), (len(X), 1))
    r.sample(0.0, X, E)
    return r.pop(10.0)[0][1]


def test_range_against_the_deck_geometry():
    mount = CFG["range.mount"][2]
    half = 0.5 * CFG["range.field_of_view"]
    deck = gnd.flat(0.0)
    # level over a flat deck: the height of the mount point
    assert one_range(states(1, (0, 0, -3.0)), deck)[0] == pytest.approx(3.0 - mount, abs=1e-9)
    # rolled 20 deg: along the beam's edge nearest the normal, from the mount point
    phi = math.radians(20.0)
    X = states(1, (0, 0, -3.0), (phi, 0.0, 0.3))
    h = 3.0 - mount * math.cos(phi)
    got = one_range(X, deck)[0]
    assert got == pytest.approx(round(h / math.cos(phi - half), 2), abs=1e-9)  # 1 cm steps
    # level vehicle over a deck inclined 15 deg about north, 2 m below the c.g. along its normal
    eps = math.radians(15.0)
    n = np.array([0.0, math.sin(eps), math.cos(eps)])
    tilted = gnd.plane(2.0 * n, n)
    expect = (2.0 - mount * math.cos(eps)) / math.cos(eps - half)
    assert one_range(states(1), tilted)[0] == pytest.approx(round(expect, 2), abs=1e-9)
    # beyond range_max: +inf (REP 117); closer than range_min: -inf
    far = CFG["range.range_max"] + 5.0
    assert one_range(states(1, (0, 0, -far)), deck)[0] == math.inf
    assert one_range(states(1, (0, 0, -mount - 0.02)), deck)[0] == -math.inf
    # the deck outside the beam: incidence beyond max_incidence, or the beam pointing up
    past = CFG["range.max_incidence"] + 0.05
    assert one_range(states(1, (0, 0, -3.0), (past, 0, 0)), deck)[0] == math.inf
    assert one_range(states(1, (0, 0, -3.0), (0, past, 0)), deck)[0] == math.inf
    assert one_range(states(1, (0, 0, -3.0), (math.pi, 0, 0)), deck)[0] == math.inf
    # no deck at all
    assert one_range(states(1, (0, 0, -3.0)), gnd.none())[0] == math.inf
    # vectorised: all of them in one call, row by row
    X = np.concatenate([states(1, (0, 0, -3.0)), states(1, (0, 0, -far))])
    np.testing.assert_array_equal(one_range(X, deck), [round(3.0 - mount, 2), math.inf])


def test_range_noise_is_the_datasheet_accuracy():
    r = sen.Range(CFG, n=400, seed=2)
    X, E = states(400, (0, 0, -5.0)), np.tile(make_env(gnd.flat(0.0)), (400, 1))
    vals = []
    for k in range(20):
        r.sample(k * r.period, X, E)
    for m in r.pop(100.0):
        vals.append(m[1])
    vals = np.array(vals)  # (samples, vehicles)
    white = np.std(vals - vals.mean(0)) * math.sqrt(20 / 19)
    assert white == pytest.approx(math.hypot(CFG["range.noise"], 0.01 / math.sqrt(12)), rel=0.1)
    bias = vals.mean(0) - (5.0 - CFG["range.mount"][2])
    assert np.std(bias) == pytest.approx(
        math.hypot(CFG["range.turn_on_bias"], CFG["range.noise"] / math.sqrt(20)), rel=0.15
    )


# --- WGS-84 and the fix -----------------------------------------------------------------------
def test_wgs84_against_published_pairs_and_round_trip():
    # IOGP Guidance Note 7-2 (EPSG geographic/geocentric conversion example, WGS 84):
    # 53 deg 48' 33.820" N, 2 deg 07' 46.380" E, h = 73.0 m
    lat = math.radians(53 + 48 / 60 + 33.820 / 3600)
    lon = math.radians(2 + 7 / 60 + 46.380 / 3600)
    xyz = sen.geodetic_to_ecef(lat, lon, 73.0)
    np.testing.assert_allclose(xyz, [3771793.968, 140253.342, 5124304.349], atol=1e-3)
    la, lo, h = sen.ecef_to_geodetic(xyz)
    assert la == pytest.approx(lat, abs=1e-11) and lo == pytest.approx(lon, abs=1e-11)
    assert h == pytest.approx(73.0, abs=1e-4)
    # the pole: the semi-minor axis b = 6 356 752.3142 m (NIMA TR8350.2, Table 3.1)
    assert sen.geodetic_to_ecef(math.pi / 2, 0.0, 0.0)[2] == pytest.approx(6356752.3142, abs=1e-3)
    # round trip of random points to < 1 mm
    rng = np.random.default_rng(0)
    lat = np.radians(rng.uniform(-89.9, 89.9, 2000))
    lon = np.radians(rng.uniform(-180, 180, 2000))
    h = rng.uniform(-500.0, 20000.0, 2000)
    p = sen.geodetic_to_ecef(lat, lon, h)
    back = sen.geodetic_to_ecef(*sen.ecef_to_geodetic(p))
    assert np.max(np.linalg.norm(back - p, axis=-1)) < 1e-3
    # ENU about an origin and back
    origin = (38.2861, -76.4117, 12.0)
    enu = rng.uniform(-5000.0, 5000.0, (500, 3))
    la, lo, hh = sen.enu_to_geodetic(enu, origin)
    assert np.max(np.abs(sen.geodetic_to_enu(la, lo, hh, origin) - enu)) < 1e-3
    # one metre north of the origin is 1 / (meridian radius) rad of latitude
    la, lo, hh = sen.enu_to_geodetic(np.array([0.0, 1.0, 0.0]), origin)
    s = math.sin(math.radians(origin[0]))
    m = sen.WGS84_A * (1 - sen.WGS84_E2) / (1 - sen.WGS84_E2 * s * s) ** 1.5
    assert math.radians(la - origin[0]) == pytest.approx(1.0 / (m + 12.0), rel=1e-6)
    assert lo == pytest.approx(origin[1], abs=1e-12)


def test_fix_is_at_the_origin_and_reports_its_covariance():
    fix = sen.Fix(CFG, n=1, noise=False, origin=(10.0, 20.0, 30.0))
    X = states(1, (100.0, -50.0, -2.0))  # 100 m north, 50 m west, 2 m up
    fix.sample(0.0, X)
    assert fix.pop(CFG["fix.latency"] - 1e-3) == []
    ((stamp, lat, lon, alt, var),) = fix.pop(CFG["fix.latency"])
    assert stamp == 0.0
    enu = sen.geodetic_to_enu(lat, lon, alt, (10.0, 20.0, 30.0))
    np.testing.assert_allclose(enu[0], [-50.0, 100.0, 2.0], atol=1e-6)
    noisy = sen.Fix(CFG, n=1)
    h2 = CFG["fix.horizontal_error"] ** 2 + CFG["fix.horizontal_noise"] ** 2
    v2 = CFG["fix.vertical_error"] ** 2 + CFG["fix.vertical_noise"] ** 2
    np.testing.assert_allclose(noisy.variance, [h2, h2, v2])


def test_gnss_gauss_markov_error_has_the_configured_std_and_correlation_time():
    v = sen.load_config(overrides={"fix.horizontal_noise": 0.0, "fix.vertical_noise": 0.0})
    n, origin = 100, tuple(CFG["fix.origin"])
    fix = sen.Fix(v, n=n, seed=9)
    X = states(n)
    steps = 6000  # 1200 s at 5 Hz: 20 correlation times per vehicle
    err = np.empty((steps, n, 3))
    for k in range(steps):
        t = k * fix.period
        fix.sample(t, X)
        ((_, lat, lon, alt, _),) = fix.pop(t + 1.0)
        err[k] = sen.geodetic_to_enu(lat, lon, alt, origin)
    sd = err.std(axis=(0, 1))
    expect = [CFG["fix.horizontal_error"]] * 2 + [CFG["fix.vertical_error"]]
    np.testing.assert_allclose(sd, expect, rtol=0.1)
    phi = np.sum(err[1:] * err[:-1], axis=(0, 1)) / np.sum(err[:-1] ** 2, axis=(0, 1))
    tau = -fix.period / np.log(phi)
    np.testing.assert_allclose(tau, CFG["fix.correlation_time"], rtol=0.1)


# --- deck-relative ---------------------------------------------------------------------------
def test_deck_relative_is_the_exact_pose_on_a_rolled_pitched_yawed_deck_after_its_latency():
    q_deck = np.array(frames.quat_from_euler(0.12, -0.07, 2.3))  # deck FRD -> NED
    spot = np.array([40.0, -25.0, -5.0])
    p_rel = np.array([1.5, -0.4, -3.0])  # in the deck frame: above it (z up is negative)
    q_rel = np.array(frames.quat_from_euler(0.05, 0.1, -0.4))  # body -> deck
    C = frames.quat_to_dcm(q_deck)
    x = make_state(position_ned=spot + C @ p_rel)
    x[_QUAT] = frames.dcm_to_quat(C @ frames.quat_to_dcm(q_rel))
    X = np.stack([x, x])
    d = sen.DeckRelative(n=2, noise=False)
    lat = CFG["deck_relative.latency"]
    d.sample(0.0, X, np.stack([spot, spot]), np.stack([q_deck, q_deck]))
    d.sample(0.01, X, np.stack([spot, spot]), np.stack([q_deck, q_deck]))  # not yet due
    assert d.pop(lat - 1e-6) == []
    ((stamp, pos, quat),) = d.pop(lat)
    assert stamp == 0.0
    np.testing.assert_allclose(pos, [p_rel, p_rel], atol=1e-12)
    np.testing.assert_allclose(quat, [q_rel, q_rel], atol=1e-12)
    assert d.pop(1.0) == []
    # with the noise on: centred on the truth, of the configured size
    d = sen.DeckRelative(n=500, seed=1)
    X500 = np.tile(x, (500, 1))
    d.sample(0.0, X500, np.tile(spot, (500, 1)), np.tile(q_deck, (500, 1)))
    ((_, pos, quat),) = d.pop(1.0)
    s = math.hypot(CFG["deck_relative.position_error"], CFG["deck_relative.position_noise"])
    assert np.std(pos - p_rel) == pytest.approx(s, rel=0.1)
    dq = frames.quat_mul(frames.quat_conj(np.tile(q_rel, (500, 1))), quat)
    assert np.std(2 * dq[:, 1:]) == pytest.approx(CFG["deck_relative.attitude_noise"], rel=0.1)


def test_simcore_keeps_the_deck_heading_for_deck_relative(vehicle):
    """A deck pose yawed 30 deg (ENU) and heeled: the vehicle's heading relative to the deck
    and its position above the spot, from SimCore's kept deck attitude."""
    ic = InitialCondition(heading=math.pi / 2, h_over_r=5.0)  # facing north
    core = SimCore(vehicle, initial=ic, command_timeout=0.0, sensors=sen.SensorSuite(noise=False))
    q_enu = deck_quaternion_enu(0.03, 0.0, math.radians(30.0))
    assert core.set_deck(0.001, (1.0, 2.0, 0.0), q_enu) == []
    core.step(40)
    stamp, pos, quat = core.pop_sensors()["deck_relative"][-1]
    x = core.X[0]
    q_ned = frames.quat_enu_flu_to_ned_frd(q_enu)
    exact = sen.DeckRelative.exact(x[None], frames.enu_to_ned((1.0, 2.0, 0.0))[None], q_ned[None])
    # the sample was taken at its stamp; the vehicle hovers (it has barely moved since)
    np.testing.assert_allclose(pos[0], exact[0][0], atol=2e-3)
    np.testing.assert_allclose(np.abs(quat[0] @ exact[1][0]), 1.0, atol=1e-6)
    # the ENU deck yaw 30 deg is a NED heading of 60 deg: the north-facing body is 60 deg
    # to port of the deck's x axis, above the deck (z < 0 in deck FRD)
    psi = frames.euler_from_quat(*quat[0])[2]
    assert psi == pytest.approx(-math.radians(60.0), abs=0.01)
    assert pos[0][2] < -2.0


def test_simcore_with_a_ship_gives_the_pose_relative_to_its_spot(vehicle):
    from shroudfan_sim.world.ship import Ship

    ship = Ship(sea_state=4, speed=5.0, heading=0.7, seed=3)
    ic = InitialCondition(h_over_r=10.0, deck_height=float(-ship.spot(0.0).position[2]))
    core = SimCore(
        vehicle, initial=ic, command_timeout=0.0, ship=ship, sensors=sen.SensorSuite(noise=False)
    )
    core.step(200)
    msgs = core.pop_sensors()["deck_relative"]
    assert len(msgs) == 1 + int(
        CFG["deck_relative.rate"] * (core.t - CFG["deck_relative.latency"])
    )
    stamp, pos, quat = msgs[-1]
    assert core.t - CFG["deck_relative.latency"] - 0.05 < stamp <= core.t
    spot = ship.spot(core.t)
    exact = sen.DeckRelative.exact(core.X, spot.position[None], spot.quat[None])
    # the deck's heading is the ship's (0.7 rad NED), so is the body's relative to it; the
    # sample is at most latency + one period old (the ship and vehicle moved a little since)
    assert frames.euler_from_quat(*quat[0])[2] == pytest.approx(
        frames.euler_from_quat(*exact[1][0])[2], abs=0.02
    )
    assert np.linalg.norm(pos[0] - exact[0][0]) < 0.5


# --- seeds and switches ---------------------------------------------------------------------
def run_suite(vehicle, **kw):
    core = SimCore(vehicle, command_timeout=0.0, sensors=sen.SensorSuite(**kw))
    core.step(100)
    return core, core.pop_sensors()


def flat(msgs):
    return np.concatenate(
        [np.ravel(a) for name in sorted(msgs) for m in msgs[name] for a in m[1:]]
    )


def test_seeded_noise_is_reproducible_and_independent_per_sensor(vehicle):
    _, a = run_suite(vehicle, seed=7)
    _, b = run_suite(vehicle, seed=7)
    _, c = run_suite(vehicle, seed=8)
    np.testing.assert_array_equal(flat(a), flat(b))
    assert not np.array_equal(flat(a), flat(c))
    # switching the range off leaves the IMU's noise as it was
    _, d = run_suite(vehicle, seed=7, enabled={"range": False})
    np.testing.assert_array_equal(flat({"imu": a["imu"]}), flat({"imu": d["imu"]}))
    # vehicles of a batch get their own streams; an array of seeds gives each its own
    imu = sen.Imu(CFG, n=3, seed=[5, 5, 6])
    acc, _ = imu_record(imu, 0.1, 3)
    np.testing.assert_array_equal(acc[0], acc[1])
    assert not np.array_equal(acc[0], acc[2])


def test_switched_off_sensors_give_no_messages_and_cost_no_cuts(vehicle):
    core, msgs = run_suite(vehicle, enabled={"imu": False, "fix": False})
    assert set(msgs) == {"range", "deck_relative"} and msgs["range"]
    off, msgs = run_suite(vehicle, enabled=False)
    assert msgs == {} and off.sensors.next_time == math.inf
    bare = SimCore(vehicle, command_timeout=0.0)
    bare.step(100)
    np.testing.assert_array_equal(off.X, bare.X)
    s = sen.Range(CFG, enabled=False)
    s.sample(0.0, states(1), make_env(gnd.flat(0.0))[None])
    assert s.pop(100.0) == []


def test_config_is_validated_naming_the_key():
    with pytest.raises(ParameterError, match="imu.rate"):
        sen.load_config(overrides={"imu.rate": -5.0})
    with pytest.raises(ParameterError, match="range.range_min"):
        sen.load_config(overrides={"range.range_min": 50.0})
    with pytest.raises(ParameterError, match="imu.nonsense"):
        sen.load_config(overrides={"imu.nonsense": 1.0})
    with pytest.raises(ParameterError, match="fix.origin"):
        sen.load_config(overrides={"fix.origin": [95.0, 0.0, 0.0]})
    with pytest.raises(ValueError, match="unknown sensors"):
        sen.SensorSuite(enabled={"lidar": True})


def test_noise_scale_per_vehicle_multiplies_every_error():
    """noise=(0, 1, 2.5) with equal seeds: the same draws, so the errors are exactly 0, e and
    2.5 e (Gauss-Markov start, its steps and the white noise alike)."""
    from shroudfan_sim.world.sensors import DeckRelative
    from shroudfan_sim.model.vehicle import make_state

    X = np.stack([make_state(position_ned=(1.0, 2.0, -3.0))] * 3)
    spot = np.zeros((3, 3))
    q = np.tile([1.0, 0.0, 0.0, 0.0], (3, 1))
    s = DeckRelative(n=3, seed=[4, 4, 4], noise=np.array([0.0, 1.0, 2.5]))
    exact, _ = DeckRelative.exact(X, spot, q)
    errs = []
    for k in range(40):
        s.sample(k / 20.0, X, spot, q)
        for _, pos, _ in s.pop(k / 20.0 + 1.0):
            errs.append(pos - exact)
    e = np.array(errs)
    assert len(e) > 30
    np.testing.assert_array_equal(e[:, 0], 0.0)
    assert np.std(e[:, 1]) > 1e-3
    np.testing.assert_allclose(e[:, 2], 2.5 * e[:, 1], rtol=1e-12, atol=1e-15)
    with pytest.raises(ValueError):
        DeckRelative(n=2, noise=np.array([1.0, -1.0]))


# --- the compiled sample arithmetic against the numpy forms it replaced --------------------
def _random_rows(rng, n):
    X = states(n)
    X[:, _POS] = rng.normal(0.0, 5.0, (n, 3))
    q = rng.normal(size=(n, 4))
    X[:, _QUAT] = q / np.linalg.norm(q, axis=1, keepdims=True)
    X[:, STATE.slice("rates")] = rng.normal(0.0, 1.0, (n, 3))
    return X


def test_noise_blocks_are_the_generators_single_draws_in_order():
    """Noise draws its Generators in blocks: the numbers, in order, of the single draws of
    shapes (4, 3), (), (3,) it replaces, for one vehicle and for several, scaled per vehicle."""
    for n, seed, scale in ((1, 7, 1.0), (3, 7, np.array([0.0, 1.0, 2.5])), (2, [4, 9], 1.0)):
        noise = sen.Noise(n, seed, stream=1, scale=scale)
        one = np.ndim(seed) == 0
        seeds = [(seed, 1, i) for i in range(n)] if one else [(s, 1, 0) for s in seed]
        ref = [np.random.default_rng(e) for e in seeds]
        scale = np.broadcast_to(scale, (n,))
        for k in range(2000):
            shape = ((4, 3), (), (3,))[k % 3]
            got = noise.normal(*shape)
            want = np.stack([g.standard_normal(shape) * s for g, s in zip(ref, scale)])
            assert got.tobytes() == want.tobytes(), (n, k)


def test_compiled_sensor_arithmetic_is_the_numpy_forms():
    """sensor_kernels against the numpy expressions of model.frames: the IMU and the
    deck-relative pose bit for bit; the range to an ulp of the mount lever (numpy's C @ m
    goes through BLAS, fused otherwise) before the range's 1 cm resolution."""
    from shroudfan_sim.world import sensor_kernels as kern

    rng = np.random.default_rng(5)
    n = 400
    X = _random_rows(rng, n)
    # IMU: f = F / m + b_a + sigma_a z0, w = omega + b_g + sigma_g z1, b += K sqrt(dt) z2, z3
    loads = rng.normal(0, 30, (n, OUT.N))
    F, m, z = loads[:, OUT.slice("total_force")], rng.uniform(5, 10, n), rng.normal(size=(n, 4, 3))
    bias = rng.normal(0, 0.02, (n, 6))
    f, w = np.empty((n, 3)), np.empty((n, 3))
    b2 = bias.copy()
    par = np.array([0.03, 0.002, 1.0, 1e-3 * 0.05, 2e-6 * 0.05])
    kern.imu(X, loads, m, par, z.reshape(n, 12), b2, f, w)
    assert f.tobytes() == (F / m[:, None] + bias[:, :3] + 0.03 * z[:, 0]).tobytes()
    assert w.tobytes() == (X[:, STATE.slice("rates")] + bias[:, 3:] + 0.002 * z[:, 1]).tobytes()
    assert b2[:, :3].tobytes() == (bias[:, :3] + 1e-3 * 0.05 * z[:, 2]).tobytes()
    assert b2[:, 3:].tobytes() == (bias[:, 3:] + 2e-6 * 0.05 * z[:, 3]).tobytes()
    # deck-relative: C_deck^T (p - spot), canonical(conj(q_deck) q), then the white rotation
    spot, qd = rng.normal(0, 4, (n, 3)), rng.normal(size=(n, 4))
    pos, q = sen.DeckRelative.exact(X, spot, qd)
    C = frames.quat_to_dcm_batch(qd)
    assert pos.tobytes() == np.einsum("nji,nj->ni", C, X[:, _POS] - spot).tobytes()
    want = frames.quat_canonical(frames.quat_mul(frames.quat_conj(qd), X[:, _QUAT]))
    assert q.tobytes() == want.tobytes()
    e, zz = rng.normal(0, 0.1, (n, 3)), rng.normal(size=(n, 6))
    p2, q2 = pos.copy(), q.copy()
    kern.deck_errors(p2, q2, e, 0.02, 0.01, zz)
    assert p2.tobytes() == (pos + e + 0.02 * zz[:, :3]).tobytes()
    want = frames.quat_canonical(frames.quat_mul(q, frames.quat_from_rotvec(0.01 * zz[:, 3:])))
    assert q2.tobytes() == want.tobytes()
    # range: the numpy geometry of the beam, over planes of every tilt, some of them missed
    v = sen.load_config(overrides={"range.resolution": 0.0})
    r = sen.Range(v, n=n, noise=False)
    nrm = rng.normal(size=(n, 3)) + [0.0, 0.0, 3.0]  # decks tilted up to ~50 deg, some beyond
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    X[:, _QUAT] = frames.quat_canonical(rng.normal(size=(n, 4)) * [4.0, 1.0, 1.0, 1.0])
    spots = rng.normal(0, 3, (n, 3)) + [0.0, 0.0, 4.0]  # mostly below the vehicles
    env = np.stack([make_env(gnd.plane(p, k)) for p, k in zip(spots, nrm)])
    got = r.true_range(X, env)
    Cb = frames.quat_to_dcm_batch(X[:, _QUAT])
    point = np.array([gnd.plane(p, k)[GROUND.slice("point")] for p, k in zip(spots, nrm)])
    h = np.einsum("ij,ij->i", point - (X[:, _POS] + Cb @ r.mount), nrm)
    inc = np.arccos(np.clip(np.einsum("ij,ij->i", Cb[:, :, 2], nrm), -1.0, 1.0))
    ce = np.cos(np.maximum(inc - 0.5 * r.field_of_view, 0.0))
    ok = (inc <= r.max_incidence) & (ce > 0.0)
    want = np.where(ok, np.where(h > 0.0, h / np.where(ok, ce, 1.0), -math.inf), math.inf)
    assert 100 < np.isfinite(want).sum() < n - 20
    np.testing.assert_array_equal(np.isfinite(got), np.isfinite(want))
    np.testing.assert_array_equal(got[~np.isfinite(got)], want[~np.isfinite(want)])
    fin = np.isfinite(got)
    assert np.all(np.abs(got[fin] - want[fin]) <= 4e-15 * (1.0 + np.abs(want[fin])))
