"""The per-sample arithmetic of the IMU, the laser range and the deck-relative pose
(world.sensors) as compiled kernels over the N vehicle rows (model.jit: numba, or the same
scalar Python without it): one call per sample instead of some thirty small numpy
operations (sim_node samples the IMU twice a publish period).

Each kernel does the arithmetic of the numpy expressions it replaces in the same order, so
the results are the same bit for bit (test_sensors checks it against the numpy forms): a
sum of three products as numpy's einsum ``ij,ij->i`` forms it, (a0 b0 + a2 b2) + a1 b1; a
``nji,nj->ni`` product and a norm as plain sums in index order.  One exception: the range
mount's lever C m is summed in index order, where numpy's ``C @ m`` calls BLAS (OpenBLAS
fuses it as fma(C2 m2, fma(C0 m0, C1 m1)) on this machine, another order on another CPU):
the two differ by at most an ulp of the lever (1e-17 m for the 0.1 m mount), far below the
range's 1 cm resolution.  The noise comes in as draws (z); the sensors own the streams.
"""

from __future__ import annotations

import math

import numpy as np

from ..model.jit import njit
from ..model.slots import OUT, STATE

_FORCE = OUT.spans["total_force"][0]  # the first of the output row's total force (X, Y, Z)
_RATES = STATE.spans["rates"][0]  # the first of the state's body rates (p, q, r)


@njit
def _imu_one(X, out, i, m, sa, sg, walk, ka, kg, z, bias, b, f, w):
    """One IMU sample of row i (X, out, z, f, w) with bias row b: f = F / m + b_a + sigma_a
    z0 (F the output row's total force, which excludes gravity), w = omega + b_g + sigma_g z1
    (the state's body rates), FRD; then, when ``walk`` is not 0 (the noise on), the bias
    random walks b_a += K_a sqrt(dt) z2, b_g += K_g sqrt(dt) z3 (ka, kg: K sqrt(dt))."""
    for j in range(3):
        f[i, j] = out[i, _FORCE + j] / m + bias[b, j] + sa * z[i, j]
        w[i, j] = X[i, _RATES + j] + bias[b, 3 + j] + sg * z[i, 3 + j]
    if walk != 0.0:
        for j in range(3):
            bias[b, j] = bias[b, j] + ka * z[i, 6 + j]
            bias[b, 3 + j] = bias[b, 3 + j] + kg * z[i, 9 + j]


@njit
def imu(X, out, mass, par, z, bias, f, w):
    """One IMU sample of N rows (``_imu_one`` each): X (N, 13), out (N, NOUT); mass (N,); par
    (sigma_a, sigma_g, walk, K_a sqrt(dt), K_g sqrt(dt)); z (N, 12) the draws (4, 3) of each
    row; bias (N, 6) (b_a, b_g) in place; f, w (N, 3) out."""
    for i in range(X.shape[0]):
        _imu_one(X, out, i, mass[i], par[0], par[1], par[2], par[3], par[4], z, bias, i, f, w)


@njit
def imu_rows(X, out, mass, par, k_a, k_g, dt, z, bias, f, w):
    """``imu`` of N rows each with its own time since its last sample, dt (N,): the random
    walks' K_a sqrt(dt), K_g sqrt(dt) of each (k_a, k_g the densities)."""
    for i in range(X.shape[0]):
        d = math.sqrt(dt[i])
        _imu_one(X, out, i, mass[i], par[0], par[1], par[2], k_a * d, k_g * d, z, bias, i, f,
                 w)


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
        _imu_one(X, out, j, mass[0], par[0], par[1], par[2], k_a * d, k_g * d, z, bias, 0, f,
                 w)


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
def range_errors(r, noisy, bias, sigma, z, resolution, range_min, range_max):
    """The range's errors and limits in place (world.sensors.Range): r + bias + sigma z when
    ``noisy``, rounded (half to even) to ``resolution`` when > 0 and finite, +inf beyond
    range_max, -inf short of range_min (REP 117)."""
    for i in range(r.shape[0]):
        v = r[i]
        if noisy:
            v = v + bias[i] + sigma * z[i, 0]
        if resolution > 0.0 and math.isfinite(v):
            v = np.rint(v / resolution) * resolution
        if v > range_max:
            v = math.inf
        if v < range_min:
            v = -math.inf
        r[i] = v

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


@njit
def ecef_to_geodetic(xyz, a, b, e2, llh):
    """(lat rad, lon rad, h m) rows (M, 3) of ECEF rows (M, 3) m: Heikkinen's closed form
    (world.sensors.ecef_to_geodetic), each expression as the numpy one, left to right."""
    ep2 = (a * a - b * b) / (b * b)
    for i in range(xyz.shape[0]):
        x, y, z = xyz[i, 0], xyz[i, 1], xyz[i, 2]
        p = math.hypot(x, y)
        F = 54.0 * b * b * z * z
        G = p * p + (1.0 - e2) * z * z - e2 * (a * a - b * b)
        c = e2 * e2 * F * p * p / (G * G * G)
        s = np.cbrt(1.0 + c + math.sqrt(c * c + 2.0 * c))
        k = s + 1.0 + 1.0 / s
        P = F / (3.0 * k * k * G * G)
        Q = math.sqrt(1.0 + 2.0 * e2 * e2 * P)
        v = 0.5 * a * a * (1.0 + 1.0 / Q) - P * (1.0 - e2) * z * z / (Q * (1.0 + Q)) - (
            0.5 * P * p * p
        )
        if v < 0.0:  # (np.maximum(v, 0): a NaN stays)
            v = 0.0
        r0 = -P * e2 * p / (1.0 + Q) + math.sqrt(v)
        d = p - e2 * r0
        U = math.hypot(d, z)
        V = math.sqrt(d * d + (1.0 - e2) * z * z)
        z0 = b * b * z / (a * V)
        llh[i, 0] = math.atan2(z + ep2 * z0, p)
        llh[i, 1] = math.atan2(y, x)
        llh[i, 2] = U * (1.0 - b * b / (a * V))
