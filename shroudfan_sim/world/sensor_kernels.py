"""The per-sample arithmetic of the IMU, the laser range, the deck-relative pose and the
fix's WGS-84 conversions (world.sensors) as compiled kernels over the N vehicle rows
(model.jit: numba, or the same scalar Python without it): one call per sample instead of
some thirty small numpy operations (sim_node samples the IMU twice a publish period).

Each kernel does the arithmetic of the numpy expressions it replaces in the same order, so
the results are the same bit for bit (test_sensors checks it against the numpy forms): a
sum of three products as numpy's einsum ``ij,ij->i`` forms it, (a0 b0 + a2 b2) + a1 b1; a
``nji,nj->ni`` product and a norm as plain sums in index order.  One exception: the range
mount's lever C m is summed in index order, where numpy's ``C @ m`` calls BLAS (OpenBLAS
fuses it as fma(C2 m2, fma(C0 m0, C1 m1)) on this machine, another order on another CPU):
the two differ by at most an ulp of the lever (1e-17 m for the 0.1 m mount), far below the
range's 1 cm resolution.  Likewise the WGS-84 conversions' rotations to and from ENU: sums
in index order, one row at a time, where numpy's (K, 3) @ (3, 3) took BLAS paths that
depend on K, so a row's result no longer depends on the rows beside it (test_geodesy).
The noise comes in as draws (z); the sensors own the streams.
"""

from __future__ import annotations

import math

import numpy as np

from ..model.jit import njit
from ..model.slots import OUT, STATE

_FORCE = OUT.spans["total_force"][0]  # the first of the output row's total force (X, Y, Z)
_RATES = STATE.spans["rates"][0]  # the first of the state's body rates (p, q, r)


@njit
def _imu_one(X, out, i, m, sa, sg, walk, ka, kg, z, bias, b, f, w, j):
    """One IMU sample of row i of X and out into row j of f and w (its draws z's row j),
    with bias row b: f = F / m + b_a + sigma_a z0 (F the output row's total force, which
    excludes gravity), w = omega + b_g + sigma_g z1 (the state's body rates), FRD; then, when
    ``walk`` is not 0 (the noise on), the bias random walks b_a += K_a sqrt(dt) z2, b_g +=
    K_g sqrt(dt) z3 (ka, kg: K sqrt(dt))."""
    for k in range(3):
        f[j, k] = out[i, _FORCE + k] / m + bias[b, k] + sa * z[j, k]
        w[j, k] = X[i, _RATES + k] + bias[b, 3 + k] + sg * z[j, 3 + k]
    if walk != 0.0:
        for k in range(3):
            bias[b, k] = bias[b, k] + ka * z[j, 6 + k]
            bias[b, 3 + k] = bias[b, 3 + k] + kg * z[j, 9 + k]


@njit
def imu(X, out, mass, par, z, bias, f, w):
    """One IMU sample of N rows (``_imu_one`` each): X (N, 13), out (N, NOUT); mass (N,); par
    (sigma_a, sigma_g, walk, K_a sqrt(dt), K_g sqrt(dt)); z (N, 12) the draws (4, 3) of each
    row; bias (N, 6) (b_a, b_g) in place; f, w (N, 3) out."""
    for i in range(X.shape[0]):
        _imu_one(X, out, i, mass[i], par[0], par[1], par[2], par[3], par[4], z, bias, i, f, w, i)


@njit
def imu_rows(X, out, at, rows, mass, par, walk, k_a, k_g, dt, z, bias, f, w):
    """``imu`` of the rows ``at`` of X and out (K samples, K = len(at)) of the vehicles
    ``rows`` (their mass (N,), walk flags (N,) bool (the noise on) and biases (N, 6) rows),
    each with its own time since its last sample dt (K,): the random walks' K_a sqrt(dt),
    K_g sqrt(dt) of each (k_a, k_g the densities); z (K, 12), f, w (K, 3) out."""
    for j in range(at.shape[0]):
        b = rows[j]
        d = math.sqrt(dt[j])
        _imu_one(
            X,
            out,
            at[j],
            mass[b],
            par[0],
            par[1],
            1.0 if walk[b] else 0.0,
            k_a * d,
            k_g * d,
            z,
            bias,
            b,
            f,
            w,
            j,
        )


@njit
def imu_series(X, out, mass, par, k_a, k_g, ts, t_prev, first, period, z, bias, f, w):
    """Consecutive IMU samples of one vehicle at the times ts, each ``_imu_one`` in turn with
    the random-walk steps of its dt (the time since the one before: t_prev before the first;
    one period when ``first``), the bias carried on: X (k, 13) the states, out (k, NOUT) the
    loads at them, mass (1,), par the sensor's (sigma_a, sigma_g, walk, ., .), k_a, k_g the
    walks' densities, z (k, 12) the draws, bias (1, 6) in place, f and w (k, 3) out."""
    for j in range(X.shape[0]):
        dt = period if (first and j == 0) else ts[j] - (t_prev if j == 0 else ts[j - 1])
        d = math.sqrt(dt)
        _imu_one(X, out, j, mass[0], par[0], par[1], par[2], k_a * d, k_g * d, z, bias, 0, f, w, j)


@njit
def _dcm_column(q, k):
    """Column k of the body -> NED matrix of quaternion q (w first; frames.quat_to_dcm)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    if k == 0:
        return 1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y)
    if k == 1:
        return 2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x)
    return 2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)


@njit
def true_range(pos, quat, point, normal, mount, half_fov, max_incidence, r):
    """The range (N,) the beam sees from its mount (world.sensors.Range.true_range): the
    nearest return inside the cone to the plane (point, normal) of each row, +inf without
    one, -inf with the mount at or below the plane."""
    m0, m1, m2 = mount[0], mount[1], mount[2]
    for i in range(pos.shape[0]):
        q = quat[i]
        a0, a1, a2 = _dcm_column(q, 0)
        b0, b1, b2 = _dcm_column(q, 1)
        c0, c1, c2 = _dcm_column(q, 2)
        # the mount point: p + C m (the lever summed in index order)
        o0 = pos[i, 0] + ((a0 * m0 + b0 * m1) + c0 * m2)
        o1 = pos[i, 1] + ((a1 * m0 + b1 * m1) + c1 * m2)
        o2 = pos[i, 2] + ((a2 * m0 + b2 * m1) + c2 * m2)
        n0, n1, n2 = normal[i, 0], normal[i, 1], normal[i, 2]
        d0, d1, d2 = point[i, 0] - o0, point[i, 1] - o1, point[i, 2] - o2
        h = (d0 * n0 + d2 * n2) + d1 * n1  # along the normal
        cos_inc = (c0 * n0 + c2 * n2) + c1 * n1  # the beam axis (body +z) on the normal
        if cos_inc < -1.0:
            cos_inc = -1.0
        elif cos_inc > 1.0:
            cos_inc = 1.0
        inc = math.acos(cos_inc)
        edge = inc - half_fov
        if edge < 0.0:
            edge = 0.0
        cos_edge = math.cos(edge)
        if math.isfinite(h) and inc <= max_incidence and cos_edge > 0.0:
            r[i] = h / cos_edge if h > 0.0 else -math.inf
        else:
            r[i] = math.inf


@njit
def _range_value(v, noisy, bias, sigma, z, resolution, range_min, range_max):
    """One range with its errors and limits: v + bias + sigma z when ``noisy``, rounded
    (half to even) to ``resolution`` when > 0 and finite, +inf beyond range_max, -inf short
    of range_min (REP 117)."""
    if noisy:
        v = v + bias + sigma * z
    if resolution > 0.0 and math.isfinite(v):
        v = np.rint(v / resolution) * resolution
    if v > range_max:
        v = math.inf
    if v < range_min:
        v = -math.inf
    return v


@njit
def range_errors(r, noisy, bias, sigma, z, resolution, range_min, range_max):
    """The range's errors and limits in place (world.sensors.Range; ``_range_value`` of each
    row: r (N,), bias (N,), z (N, 1))."""
    for i in range(r.shape[0]):
        r[i] = _range_value(r[i], noisy, bias[i], sigma, z[i, 0], resolution, range_min, range_max)


@njit
def range_errors_rows(r, rows, noisy, bias, sigma, z, resolution, range_min, range_max):
    """``range_errors`` of K samples r (K,) of the vehicles ``rows`` (K,), each with its own
    noise flag noisy (N,) and bias (N,); z (K, 1)."""
    for j in range(r.shape[0]):
        b = rows[j]
        r[j] = _range_value(
            r[j], noisy[b], bias[b], sigma, z[j, 0], resolution, range_min, range_max
        )


@njit
def _canonical(q0, q1, q2, q3, dst):
    """frames.quat_canonical of one quaternion into dst (4,): unit, w >= 0."""
    nq = math.sqrt(((q0 * q0 + q1 * q1) + q2 * q2) + q3 * q3)
    q0, q1, q2, q3 = q0 / nq, q1 / nq, q2 / nq, q3 / nq
    if q0 < 0.0:
        q0, q1, q2, q3 = -q0, -q1, -q2, -q3
    dst[0], dst[1], dst[2], dst[3] = q0, q1, q2, q3


@njit
def _mul(a0, a1, a2, a3, b0, b1, b2, b3):
    """frames.quat_mul: the Hamilton product a b."""
    return (
        a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
        a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
        a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
        a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
    )


@njit
def deck_relative(pos, quat, spot, qd, pos_out, q_out):
    """The exact pose in the deck frame (world.sensors.DeckRelative.exact): position
    C_deck^T (p - spot) (N, 3) and the quaternion body -> deck, conj(q_deck) q canonical."""
    for i in range(pos.shape[0]):
        q = qd[i]
        d0, d1, d2 = pos[i, 0] - spot[i, 0], pos[i, 1] - spot[i, 1], pos[i, 2] - spot[i, 2]
        for k in range(3):
            c0, c1, c2 = _dcm_column(q, k)
            pos_out[i, k] = (c0 * d0 + c1 * d1) + c2 * d2
        b = quat[i]
        m = _mul(q[0], -q[1], -q[2], -q[3], b[0], b[1], b[2], b[3])
        _canonical(m[0], m[1], m[2], m[3], q_out[i])


@njit
def deck_errors(pos, q, e, white_sigma, att_sigma, z):
    """The deck-relative errors in place: pos += e + sigma_p z[0:3] (e the Gauss-Markov
    error), q <- canonical(q rotvec_quat(sigma_a z[3:6])) (frames.quat_from_rotvec)."""
    for i in range(pos.shape[0]):
        for j in range(3):
            pos[i, j] = pos[i, j] + e[i, j] + white_sigma * z[i, j]
        v0, v1, v2 = att_sigma * z[i, 3], att_sigma * z[i, 4], att_sigma * z[i, 5]
        a = math.sqrt((v0 * v0 + v1 * v1) + v2 * v2)
        s = math.sin(0.5 * a) / a if a > 1e-12 else 0.5
        c = math.cos(0.5 * a)
        qi = q[i]
        m = _mul(qi[0], qi[1], qi[2], qi[3], c, s * v0, s * v1, s * v2)
        _canonical(m[0], m[1], m[2], m[3], qi)


# --- WGS-84 geodetic <-> ECEF <-> local ENU, one row at a time -----------------------------
# Each row is explicit scalar arithmetic (no matrix product: numpy's (K, 3) @ (3, 3) goes
# through BLAS, whose paths for different K can give different last bits), so the result of
# a row does not depend on how many rows a call has; world.sensors' conversions call these.
DEG = 180.0 / math.pi  # rad -> deg (numpy's rad2deg factor)
RAD = math.pi / 180.0  # deg -> rad (numpy's deg2rad factor)


@njit
def _ecef_one(lat, lon, h, a, e2):
    """ECEF (x, y, z) m of geodetic latitude, longitude (rad) and ellipsoidal height h (m) on
    the ellipsoid (a, e2): N = a / sqrt(1 - e2 sin^2 lat) the prime-vertical radius of
    curvature, x = (N + h) cos lat cos lon, y = (N + h) cos lat sin lon, z = (N (1 - e2) + h)
    sin lat."""
    s = math.sin(lat)
    n = a / math.sqrt(1.0 - e2 * s * s)
    c = (n + h) * math.cos(lat)
    return c * math.cos(lon), c * math.sin(lon), (n * (1.0 - e2) + h) * s


@njit
def _geodetic_one(x, y, z, a, b, e2):
    """(lat rad, lon rad, h m) of ECEF (x, y, z) m: the exact closed form of Heikkinen (1982;
    Zhu, IEEE Trans. AES 30(3), 1994), each expression as the numpy one, left to right."""
    ep2 = (a * a - b * b) / (b * b)
    p = math.hypot(x, y)
    F = 54.0 * b * b * z * z
    G = p * p + (1.0 - e2) * z * z - e2 * (a * a - b * b)
    c = e2 * e2 * F * p * p / (G * G * G)
    s = np.cbrt(1.0 + c + math.sqrt(c * c + 2.0 * c))
    k = s + 1.0 + 1.0 / s
    P = F / (3.0 * k * k * G * G)
    Q = math.sqrt(1.0 + 2.0 * e2 * e2 * P)
    v = (
        0.5 * a * a * (1.0 + 1.0 / Q)
        - P * (1.0 - e2) * z * z / (Q * (1.0 + Q))
        - (0.5 * P * p * p)
    )
    if v < 0.0:  # (np.maximum(v, 0): a NaN stays)
        v = 0.0
    r0 = -P * e2 * p / (1.0 + Q) + math.sqrt(v)
    d = p - e2 * r0
    U = math.hypot(d, z)
    V = math.sqrt(d * d + (1.0 - e2) * z * z)
    z0 = b * b * z / (a * V)
    return math.atan2(z + ep2 * z0, p), math.atan2(y, x), U * (1.0 - b * b / (a * V))


@njit
def _to_enu(x, y, z, ecef0, R):
    """Local ENU components of ECEF (x, y, z) about the origin ecef0 (3,) with its ECEF -> ENU
    matrix R (3, 3): R (p - p0), each component's sum in index order."""
    d0, d1, d2 = x - ecef0[0], y - ecef0[1], z - ecef0[2]
    return (
        (d0 * R[0, 0] + d1 * R[0, 1]) + d2 * R[0, 2],
        (d0 * R[1, 0] + d1 * R[1, 1]) + d2 * R[1, 2],
        (d0 * R[2, 0] + d1 * R[2, 1]) + d2 * R[2, 2],
    )


@njit
def _to_ecef(e, n, u, ecef0, R):
    """ECEF of local ENU (e, n, u) about ecef0 with its ECEF -> ENU matrix R: p0 + R^T (e, n,
    u) (R is orthonormal), each component's sum in index order."""
    return (
        ecef0[0] + ((e * R[0, 0] + n * R[1, 0]) + u * R[2, 0]),
        ecef0[1] + ((e * R[0, 1] + n * R[1, 1]) + u * R[2, 1]),
        ecef0[2] + ((e * R[0, 2] + n * R[1, 2]) + u * R[2, 2]),
    )


@njit
def geodetic_to_ecef(llh, a, e2, xyz):
    """ECEF rows (M, 3) m of geodetic (lat rad, lon rad, h m) rows (M, 3) (``_ecef_one``)."""
    for i in range(llh.shape[0]):
        xyz[i, 0], xyz[i, 1], xyz[i, 2] = _ecef_one(llh[i, 0], llh[i, 1], llh[i, 2], a, e2)


@njit
def ecef_to_geodetic(xyz, a, b, e2, llh):
    """(lat rad, lon rad, h m) rows (M, 3) of ECEF rows (M, 3) m: Heikkinen's closed form
    (``_geodetic_one``, world.sensors.ecef_to_geodetic)."""
    for i in range(xyz.shape[0]):
        llh[i, 0], llh[i, 1], llh[i, 2] = _geodetic_one(xyz[i, 0], xyz[i, 1], xyz[i, 2], a, b, e2)


@njit
def ecef_to_enu(xyz, ecef0, R, enu):
    """Local ENU rows (M, 3) m about (ecef0, R) of ECEF rows (M, 3) (``_to_enu``)."""
    for i in range(xyz.shape[0]):
        enu[i, 0], enu[i, 1], enu[i, 2] = _to_enu(xyz[i, 0], xyz[i, 1], xyz[i, 2], ecef0, R)


@njit
def enu_to_ecef(enu, ecef0, R, xyz):
    """ECEF rows (M, 3) m of local ENU rows (M, 3) about (ecef0, R) (``_to_ecef``)."""
    for i in range(enu.shape[0]):
        xyz[i, 0], xyz[i, 1], xyz[i, 2] = _to_ecef(enu[i, 0], enu[i, 1], enu[i, 2], ecef0, R)


@njit
def enu_geodetic(v, ecef0, R, a, b, e2, to_enu, dst):
    """Rows (M, 3) about the origin (ecef0, R) converted either way into dst (M, 3): with
    ``to_enu`` geodetic (lat deg, lon deg, h m) rows to local ENU m (the degrees in radians,
    ``_ecef_one``, ``_to_enu``), else local ENU rows to geodetic (``_to_ecef``,
    ``_geodetic_one``, the radians in degrees).  (One kernel for both: the fix's samples and
    the conversion of its values back share one compiled signature.)"""
    for i in range(v.shape[0]):
        if to_enu:
            x, y, z = _ecef_one(v[i, 0] * RAD, v[i, 1] * RAD, v[i, 2], a, e2)
            dst[i, 0], dst[i, 1], dst[i, 2] = _to_enu(x, y, z, ecef0, R)
        else:
            x, y, z = _to_ecef(v[i, 0], v[i, 1], v[i, 2], ecef0, R)
            lat, lon, h = _geodetic_one(x, y, z, a, b, e2)
            dst[i, 0], dst[i, 1], dst[i, 2] = lat * DEG, lon * DEG, h


@njit
def draws_short(buf, pos, on, rows, count, need, keep):
    """The rows among ``rows`` whose noise is on (on (N,)) and whose buffered stream (buf
    (N, block), read from pos (N,)) holds fewer than ``count`` draws: their rest moved to the
    front of their buffer, their positions 0; their count m, and need[:m] the rows, keep[:m]
    the draws each kept (the new draws go after them)."""
    block = buf.shape[1]
    m = 0
    for j in range(rows.shape[0]):
        i = rows[j]
        p = pos[i]
        if on[i] and p + count > block:
            rest = block - p
            for c in range(rest):
                buf[i, c] = buf[i, p + c]
            pos[i] = 0
            need[m], keep[m] = i, rest
            m += 1
    return m


@njit
def scale_draws(buf, need, keep, scale):
    """The new draws of the rows ``need`` (after their first ``keep``) times each row's noise
    scale (N,), in place."""
    for j in range(need.shape[0]):
        i = need[j]
        s = scale[i]
        for c in range(keep[j], buf.shape[1]):
            buf[i, c] = buf[i, c] * s


@njit
def take_draws(buf, pos, on, rows, count, z):
    """The next ``count`` draws of each of ``rows`` into z (len(rows), count) from its
    buffered stream (buf (N, block), its read position pos (N,) moved on; every row's buffer
    already holds them): zeros, and the position left at 0, where its noise is off (on)."""
    for j in range(rows.shape[0]):
        i = rows[j]
        if on[i]:
            p = pos[i]
            for c in range(count):
                z[j, c] = buf[i, p + c]
            pos[i] = p + count
        else:
            for c in range(count):
                z[j, c] = 0.0
            pos[i] = 0


@njit
def tick_rows(k, last, rows, t, period, eps, due, dt):
    """The rows among ``rows`` due at their times t (t >= k period - eps, k (N,) the next
    sample's grid index): their count m, due[:m] their positions in rows and dt[:m] their
    time since the last sample (last (N,), nan: none yet: one period); their last sample
    times and grid indices moved on (world.sensors.Sensor._tick)."""
    m = 0
    for j in range(rows.shape[0]):
        i = rows[j]
        if t[j] >= k[i] * period - eps:
            due[m] = j
            dt[m] = period if math.isnan(last[i]) else t[j] - last[i]
            last[i] = t[j]
            k[i] = math.floor((t[j] + eps) / period) + 1
            m += 1
    return m


@njit
def keep_rows(due_t, stamp, value, head, rows, t, latency, values):
    """Hold the measurements values (K, W) of rows (K,) sampled at t (K,) in each row's next
    slot (head (N,) % cap): delivery time t + latency in due_t (N, cap), stamp (N, cap),
    value (N, cap, W); False (nothing held) when a row's next slot is still pending."""
    cap = due_t.shape[1]
    for j in range(rows.shape[0]):
        if math.isfinite(due_t[rows[j], head[rows[j]] % cap]):
            return False
    for j in range(rows.shape[0]):
        i = rows[j]
        s = head[i] % cap
        due_t[i, s] = t[j] + latency
        stamp[i, s] = t[j]
        for q in range(values.shape[1]):
            value[i, s, q] = values[j, q]
        head[i] += 1
    return True


@njit
def deliver_rows(due_t, stamp, value, rows, t, eps, has, stamps, values):
    """The latest measurement delivered by each row's time of ``rows`` (a row's pending:
    their delivery times due_t (N, cap), inf free, stamps (N, cap), values (N, cap, W)), the
    delivered let go (due_t inf): their count k, and into has[:k] the positions in rows of
    the rows that have one, stamps[:k] and values[:k] (k, W) theirs (the largest stamp among
    those due by t + eps; the first of equal ones)."""
    k = 0
    for j in range(rows.shape[0]):
        i = rows[j]
        late = t[j] + eps
        best = -1
        for c in range(due_t.shape[1]):
            if due_t[i, c] <= late:
                if best < 0 or stamp[i, c] > stamp[i, best]:
                    best = c
                due_t[i, c] = math.inf
        if best >= 0:
            has[k] = j
            stamps[k] = stamp[i, best]
            for q in range(value.shape[2]):
                values[k, q] = value[i, best, q]
            k += 1
    return k
