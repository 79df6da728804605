"""world.sensors' WGS-84 conversions (compiled row by row: world.sensor_kernels): a row's
result is the same bits whatever the number of rows in the call (a one-vehicle Fix and
world.sensor_rows' rows measure alike), the conversions invert each other, and the
ellipsoid's known points come out where they are."""

import math

import numpy as np
import pytest

from shroudfan_sim.world import sensors as sen
from shroudfan_sim.world.sensor_rows import SensorRows

ORIGIN = (38.2861, -76.4117, 12.0)
SIZES = (1, 2, 3, 4, 5, 8, 37, 1024)


def _geodetic(rng, k, origin=ORIGIN, span=5000.0):
    """k geodetic rows (lat deg, lon deg, h m) within about ``span`` m of ``origin``."""
    return np.column_stack(
        [
            origin[0] + rng.uniform(-span, span, k) / 111e3,
            origin[1] + rng.uniform(-span, span, k) / 111e3,
            origin[2] + rng.uniform(-0.1 * span, 0.1 * span, k),
        ]
    )


def _conversions(frame):
    """{name: f(rows (K, 3)) -> (K, 3)} of every conversion, each of a batch of rows."""
    rad = np.radians
    return {
        "geodetic_to_ecef": lambda v: sen.geodetic_to_ecef(rad(v[:, 0]), rad(v[:, 1]), v[:, 2]),
        "ecef_to_geodetic": lambda v: np.column_stack(
            sen.ecef_to_geodetic(sen.geodetic_to_ecef(rad(v[:, 0]), rad(v[:, 1]), v[:, 2]))
        ),
        "ecef_to_enu": lambda v: sen.ecef_to_enu(1e3 * v + [1e6, -4.8e6, 3.9e6], ORIGIN),
        "enu_to_ecef": lambda v: sen.enu_to_ecef(10.0 * v, ORIGIN),
        "enu_to_ecef (frame)": lambda v: sen.enu_to_ecef(10.0 * v, ORIGIN, frame),
        "enu_to_geodetic": lambda v: np.column_stack(sen.enu_to_geodetic(10.0 * v, ORIGIN)),
        "enu_rows_to_geodetic": lambda v: sen.enu_rows_to_geodetic(10.0 * v, frame),
        "geodetic_to_enu": lambda v: sen.geodetic_to_enu(v[:, 0], v[:, 1], v[:, 2], ORIGIN),
        "geodetic_rows_to_enu": lambda v: sen.geodetic_rows_to_enu(v, frame),
    }


@pytest.mark.parametrize("name", list(_conversions(None)))
def test_a_row_converts_to_the_same_bits_whatever_the_batch(name):
    rng = np.random.default_rng(3)
    rows = _geodetic(rng, max(SIZES))
    f = _conversions(sen.enu_frame(ORIGIN))[name]
    alone = np.array([f(rows[j : j + 1])[0] for j in range(40)])
    for k in SIZES:
        got = f(rows[:k])
        assert got.shape == (k, 3)
        m = min(k, len(alone))
        bad = np.flatnonzero(np.any(got[:m] != alone[:m], axis=1))
        assert not len(bad), (name, k, bad)


def test_the_rows_fix_values_back_to_enu_as_one_row_each():
    values = sen.load_config(None)
    rows = SensorRows(values, 4, 11.0, 0.02)
    origin = rows["fix"].origin
    llh = _geodetic(np.random.default_rng(4), 37, origin)
    got = rows.fix_to_enu(llh)
    for j in range(len(llh)):
        lat, lon, alt = llh[j : j + 1].T
        assert np.array_equal(got[j], sen.geodetic_to_enu(lat, lon, alt, origin)[0]), j


@pytest.mark.parametrize(
    "origin", [ORIGIN, (0.0, 0.0, 0.0), (89.9, 170.0, 1e3), (-60.0, -179.0, -50.0)]
)
def test_geodetic_to_enu_and_back(origin):
    # float64 ECEF holds 6.4e6 m to one ulp of 9.3e-10 m: the heights come back within a few
    # (measured 3-4e-9 m), the angles within 1e-13 deg
    rng = np.random.default_rng(5)
    frame = sen.enu_frame(origin)
    for span in (1.0, 100.0, 5000.0):
        llh = _geodetic(rng, 500, origin, span)
        enu = sen.geodetic_rows_to_enu(llh, frame)
        back = sen.enu_rows_to_geodetic(enu, frame)
        assert np.max(np.abs(back[:, :2] - llh[:, :2])) < 1e-12
        assert np.max(np.abs(back[:, 2] - llh[:, 2])) < 1e-8
        lat, lon, h = sen.enu_to_geodetic(sen.geodetic_to_enu(*llh.T, origin), origin)
        assert np.max(np.abs(lat - llh[:, 0])) < 1e-12 and np.max(np.abs(lon - llh[:, 1])) < 1e-12
        assert np.max(np.abs(h - llh[:, 2])) < 1e-8
        again = sen.ecef_to_enu(sen.enu_to_ecef(enu, origin), origin)
        assert np.max(np.abs(again - enu)) < 1e-8
    # the origin itself is ENU zero (to the ulp of its ECEF), one metre up is (0, 0, 1)
    up = sen.geodetic_to_enu(origin[0], origin[1], origin[2] + np.array([0.0, 1.0]), origin)
    np.testing.assert_allclose(up, [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]], atol=1e-8)


def test_the_ellipsoid_s_known_points():
    a, b = sen.WGS84_A, sen.WGS84_B
    # on the equator at the prime meridian: (a, 0, 0) exactly; 90 deg east: (0, a, 0)
    assert np.array_equal(sen.geodetic_to_ecef(0.0, 0.0, 0.0), [a, 0.0, 0.0])
    np.testing.assert_allclose(
        sen.geodetic_to_ecef(0.0, math.pi / 2, 10.0), [0.0, a + 10.0, 0.0], atol=1e-8
    )
    # the north pole: (0, 0, b), b = 6 356 752.3142 m (NIMA TR8350.2, Table 3.1)
    np.testing.assert_allclose(
        sen.geodetic_to_ecef(math.pi / 2, 0.0, 0.0), [0.0, 0.0, b], atol=1e-8
    )
    assert b == pytest.approx(6356752.3142, abs=1e-4)
    np.testing.assert_allclose(
        sen.geodetic_to_ecef(-math.pi / 2, 0.0, 5.0), [0.0, 0.0, -b - 5.0], atol=1e-8
    )
    # and back
    la, lo, h = sen.ecef_to_geodetic(np.array([[a, 0.0, 0.0], [0.0, 0.0, b]]))
    np.testing.assert_allclose(la, [0.0, math.pi / 2], atol=1e-15)
    np.testing.assert_allclose(h, [0.0, 0.0], atol=1e-8)
    assert lo[0] == 0.0
    # the ENU axes at the equator's prime meridian: east = +y, north = +z, up = +x
    e = sen.ecef_to_enu(
        np.array([[a, 1.0, 0.0], [a, 0.0, 1.0], [a + 1.0, 0.0, 0.0]]), (0.0, 0.0, 0.0)
    )
    np.testing.assert_allclose(e, np.eye(3), atol=1e-12)


def test_the_conversions_keep_their_shapes():
    assert sen.geodetic_to_ecef(0.1, 0.2, 3.0).shape == (3,)
    assert sen.geodetic_to_ecef(np.zeros((4, 1)), np.zeros(5), 0.0).shape == (4, 5, 3)
    lat, lon, h = sen.enu_to_geodetic(np.zeros((2, 6, 3)), ORIGIN)
    assert lat.shape == lon.shape == h.shape == (2, 6)
    assert sen.geodetic_to_enu(ORIGIN[0], ORIGIN[1], ORIGIN[2], ORIGIN).shape == (3,)
    assert sen.ecef_to_enu(np.zeros((7, 3)), ORIGIN).shape == (7, 3)
    assert sen.enu_to_ecef(np.zeros(3), ORIGIN).shape == (3,)
    ecef0, R = sen.enu_frame(ORIGIN)
    assert not ecef0.flags.writeable and not R.flags.writeable  # (the kept frame is shared)
