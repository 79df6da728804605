"""Rotations and frame conventions.

Inside the model: the paper's axes.  Body x forward, y right, z down (z_B is the rotor
axis); inertial frame north-east-down; Euler angles (phi, theta, psi) in the 3-2-1 order of
Etkin.  At the ROS boundary (REP 103): the world frame is ENU and the body frame FLU.  This
module is the only place where the two conventions meet.

Quaternions are (w, x, y, z), scalar first, and rotate body vectors into the inertial frame.
"""

import math

import numpy as np

from .jit import njit, njit_inline


@njit_inline
def add_wrench(X, Y, Z, L, M, N, fx, fy, fz, rx, ry, rz):
    """The force (X, Y, Z) and moment (L, M, N) sums with the force (fx, fy, fz) applied at
    r = (rx, ry, rz) added: F + f, M + r x f (the moment about the origin of r: the c.g.,
    the sums of Eq. (force_moment))."""
    return (
        X + fx,
        Y + fy,
        Z + fz,
        L + (ry * fz - rz * fy),
        M + (rz * fx - rx * fz),
        N + (rx * fy - ry * fx),
    )


@njit
def quat_from_euler(phi, theta, psi):
    """Body(FRD) -> NED attitude quaternion from the 3-2-1 Euler angles."""
    cr, sr = math.cos(0.5 * phi), math.sin(0.5 * phi)
    cp, sp = math.cos(0.5 * theta), math.sin(0.5 * theta)
    cy, sy = math.cos(0.5 * psi), math.sin(0.5 * psi)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


@njit
def euler_from_quat(q0, q1, q2, q3):
    """3-2-1 Euler angles of a body -> NED quaternion (theta clipped to +-pi/2 at the pole)."""
    phi = math.atan2(2.0 * (q0 * q1 + q2 * q3), 1.0 - 2.0 * (q1 * q1 + q2 * q2))
    s = 2.0 * (q0 * q2 - q3 * q1)
    s = 1.0 if s > 1.0 else (-1.0 if s < -1.0 else s)
    theta = math.asin(s)
    psi = math.atan2(2.0 * (q0 * q3 + q1 * q2), 1.0 - 2.0 * (q2 * q2 + q3 * q3))
    return phi, theta, psi


@njit
def dcm_from_quat(q0, q1, q2, q3):
    """Row-major 3x3 matrix C with v_ned = C v_body, as a flat 9-tuple."""
    return (
        1.0 - 2.0 * (q2 * q2 + q3 * q3),
        2.0 * (q1 * q2 - q0 * q3),
        2.0 * (q1 * q3 + q0 * q2),
        2.0 * (q1 * q2 + q0 * q3),
        1.0 - 2.0 * (q1 * q1 + q3 * q3),
        2.0 * (q2 * q3 - q0 * q1),
        2.0 * (q1 * q3 - q0 * q2),
        2.0 * (q2 * q3 + q0 * q1),
        1.0 - 2.0 * (q1 * q1 + q2 * q2),
    )


def euler_to_dcm(phi, theta, psi):
    """3x3 body -> NED matrix from Euler angles (the direction cosines of Eqs. motion
    equations)."""
    return np.array(dcm_from_quat(*quat_from_euler(phi, theta, psi))).reshape(3, 3)


def quat_to_dcm(q):
    return np.array(dcm_from_quat(*q)).reshape(3, 3)


def dcm_to_quat(C):
    """Quaternion (w, x, y, z), w >= 0, of a proper rotation matrix (Shepperd's method)."""
    C = np.asarray(C, dtype=float)
    tr = np.trace(C)
    k = int(np.argmax([tr, C[0, 0], C[1, 1], C[2, 2]]))
    if k == 0:
        w = 0.5 * math.sqrt(1.0 + tr)
        q = [
            w,
            (C[2, 1] - C[1, 2]) / (4 * w),
            (C[0, 2] - C[2, 0]) / (4 * w),
            (C[1, 0] - C[0, 1]) / (4 * w),
        ]
    elif k == 1:
        x = 0.5 * math.sqrt(1.0 + 2 * C[0, 0] - tr)
        q = [
            (C[2, 1] - C[1, 2]) / (4 * x),
            x,
            (C[0, 1] + C[1, 0]) / (4 * x),
            (C[0, 2] + C[2, 0]) / (4 * x),
        ]
    elif k == 2:
        y = 0.5 * math.sqrt(1.0 + 2 * C[1, 1] - tr)
        q = [
            (C[0, 2] - C[2, 0]) / (4 * y),
            (C[0, 1] + C[1, 0]) / (4 * y),
            y,
            (C[1, 2] + C[2, 1]) / (4 * y),
        ]
    else:
        z = 0.5 * math.sqrt(1.0 + 2 * C[2, 2] - tr)
        q = [
            (C[1, 0] - C[0, 1]) / (4 * z),
            (C[0, 2] + C[2, 0]) / (4 * z),
            (C[1, 2] + C[2, 1]) / (4 * z),
            z,
        ]
    q = np.array(q)
    if q[0] < 0:
        q = -q
    return q / np.linalg.norm(q)


# --- REP 103 boundary -------------------------------------------------------------------
NED_TO_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])  # also ENU -> NED
FRD_TO_FLU = np.diag([1.0, -1.0, -1.0])  # also FLU -> FRD


def ned_to_enu(v):
    """A vector (or stack of vectors, last axis 3) from NED to ENU components."""
    v = np.asarray(v, dtype=float)
    return v[..., [1, 0, 2]] * np.array([1.0, 1.0, -1.0])


enu_to_ned = ned_to_enu  # the map is its own inverse


def frd_to_flu(v):
    v = np.asarray(v, dtype=float)
    return v * np.array([1.0, -1.0, -1.0])


flu_to_frd = frd_to_flu


def quat_frd_to_flu(q):
    """A rotation between two FRD frames (quaternion w, x, y, z) expressed between the same
    two frames in FLU axes: FRD_TO_FLU C FRD_TO_FLU, i.e. the y and z parts negated (a
    frame relative to another, e.g. the body relative to the deck, at the ROS boundary)."""
    return np.asarray(q, dtype=float) * np.array([1.0, 1.0, -1.0, -1.0])


quat_flu_to_frd = quat_frd_to_flu


def tilt_from_dcm(C):
    """The angle (rad, 0 to pi) between a frame's z axis and the inertial z axis, of its
    (..., 3, 3) frame -> inertial matrices: a deck's tilt from the horizontal."""
    return np.arccos(np.clip(np.asarray(C, dtype=float)[..., 2, 2], -1.0, 1.0))


def quat_ned_frd_to_enu_flu(q):
    """Attitude body(FRD)->NED quaternion to the ROS body(FLU)->ENU quaternion."""
    return dcm_to_quat(NED_TO_ENU @ quat_to_dcm(q) @ FRD_TO_FLU)


# Both axis maps are involutions, so the same conjugation converts back.
quat_enu_flu_to_ned_frd = quat_ned_frd_to_enu_flu


def ned_heading_from_enu_yaw(yaw):
    """The paper's heading psi (NED: from north towards east) of a REP 103 ENU yaw (from
    east towards north): psi = pi/2 - yaw, wrapped to (-pi, pi]."""
    d = enu_to_ned([math.cos(yaw), math.sin(yaw), 0.0])
    return math.atan2(d[1], d[0])


def enu_yaw_from_ned_heading(psi):
    """The REP 103 ENU yaw of the paper's NED heading psi (the inverse of the above)."""
    d = ned_to_enu([math.cos(psi), math.sin(psi), 0.0])
    return math.atan2(d[1], d[0])


def ground_normal_body(phi, theta, psi, n_ned=(0.0, 0.0, 1.0)):
    """lambda: the ground normal (pointing into the ground) in body axes.

    For flat ground this is the paper's
    lambda = (-sin theta, sin phi cos theta, cos phi cos theta).
    """
    return euler_to_dcm(phi, theta, psi).T @ np.asarray(n_ned, dtype=float)


def inclined_ground_normal(epsilon):
    """Normal of a ground plane rotated by epsilon about the inertial x (north) axis:
    the paper's lambda = (0, sin epsilon, cos epsilon)."""
    return np.array([0.0, math.sin(epsilon), math.cos(epsilon)])


def quat_to_dcm_batch(Q):
    """(N, 3, 3) body -> NED matrices of N quaternions (N, 4), w first (numpy, vectorised)."""
    Q = np.asarray(Q, dtype=float)
    w, x, y, z = Q[..., 0], Q[..., 1], Q[..., 2], Q[..., 3]
    C = np.empty(Q.shape[:-1] + (3, 3))
    C[..., 0, 0] = 1.0 - 2.0 * (y * y + z * z)
    C[..., 0, 1] = 2.0 * (x * y - w * z)
    C[..., 0, 2] = 2.0 * (x * z + w * y)
    C[..., 1, 0] = 2.0 * (x * y + w * z)
    C[..., 1, 1] = 1.0 - 2.0 * (x * x + z * z)
    C[..., 1, 2] = 2.0 * (y * z - w * x)
    C[..., 2, 0] = 2.0 * (x * z - w * y)
    C[..., 2, 1] = 2.0 * (y * z + w * x)
    C[..., 2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return C


def euler_from_dcm_batch(C):
    """(N, 3) 3-2-1 Euler angles (phi, theta, psi) of (N, 3, 3) body -> NED matrices."""
    C = np.asarray(C, dtype=float)
    phi = np.arctan2(C[..., 2, 1], C[..., 2, 2])
    theta = np.arcsin(np.clip(-C[..., 2, 0], -1.0, 1.0))
    psi = np.arctan2(C[..., 1, 0], C[..., 0, 0])
    return np.stack([phi, theta, psi], axis=-1)


def euler_to_dcm_batch(phi, theta, psi):
    """(N, 3, 3) body -> NED matrices of 3-2-1 Euler angles (arrays of N)."""
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    C = np.empty(np.shape(cf) + (3, 3))
    C[..., 0, 0] = ct * cp
    C[..., 0, 1] = sf * st * cp - cf * sp
    C[..., 0, 2] = cf * st * cp + sf * sp
    C[..., 1, 0] = ct * sp
    C[..., 1, 1] = sf * st * sp + cf * cp
    C[..., 1, 2] = cf * st * sp - sf * cp
    C[..., 2, 0] = -st
    C[..., 2, 1] = sf * ct
    C[..., 2, 2] = cf * ct
    return C


# --- vectorised quaternion algebra ((..., 4) arrays, w first; the sensors, the deck frame) --
def quat_mul(a, b):
    """Hamilton product a b of (..., 4) quaternions (the rotation b, then a)."""
    aw, ax, ay, az = (a[..., i] for i in range(4))
    bw, bx, by, bz = (b[..., i] for i in range(4))
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        -1,
    )


def quat_conj(q):
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_from_rotvec(v):
    """(..., 4) quaternions of (..., 3) rotation vectors (axis x angle)."""
    a = np.linalg.norm(v, axis=-1, keepdims=True)
    s = np.where(a > 1e-12, np.sin(0.5 * a) / np.where(a > 1e-12, a, 1.0), 0.5)
    return np.concatenate([np.cos(0.5 * a), s * v], axis=-1)


def quat_canonical(q):
    """Unit quaternions with w >= 0."""
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0.0, -q, q)
