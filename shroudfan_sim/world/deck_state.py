"""Motion of a ship-fixed point: the rigid-body kinematics that turn a reference point's
motion and 3-2-1 Euler angles (with their derivatives) into the position, velocity,
acceleration, attitude, body rates and deck plane of a point at a lever arm (``DeckState``),
for the RAO ship (ship.Ship) and the recorded deck motion (deck_replay.DeckReplay).

Conventions: NED inertial, body FRD, 3-2-1 Euler angles, SI units and radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.frames import euler_to_dcm_batch
from ..model.jit import njit
from ..model.slots import GROUND, NED, Layout, group

_EULER = ("phi", "theta", "psi")
# the motion of a body's reference point and its 3-2-1 Euler angles, a row per time: what
# kinematics_rows takes (kinematics' base_* and e, ed, edd)
BODY = Layout(
    "body motion",
    [
        group("position", "m", NED, "of the reference point, NED"),
        group("velocity", "m/s", NED),
        group("acceleration", "m/s^2", NED),
        group("euler", "rad", _EULER, "3-2-1 Euler angles, body -> NED"),
        group("euler_rate", "rad/s", _EULER),
        group("euler_accel", "rad/s^2", _EULER),
    ],
)
# a DeckState's arrays side by side, a row per time (kinematics_rows)
POINT = Layout(
    "deck point",
    [
        group("position", "m", NED),
        group("velocity", "m/s", NED),
        group("acceleration", "m/s^2", NED),
        group("euler", "rad", _EULER),
        group("euler_rate", "rad/s", _EULER),
        group("quat", "1", ("w", "x", "y", "z"), "body -> NED"),
        group("omega_body", "rad/s", ("p", "q", "r")),
        group("omega_ned", "rad/s", NED),
        group("normal", "1", NED, "into the deck"),
        group("normal_rate", "1/s", NED),
    ],
)


def _quat(phi, theta, psi):
    """(..., 4) body -> NED quaternions (w, x, y, z) of 3-2-1 Euler angles
    (frames.quat_from_euler)."""
    cr, sr = np.cos(0.5 * phi), np.sin(0.5 * phi)
    cp, sp = np.cos(0.5 * theta), np.sin(0.5 * theta)
    cy, sy = np.cos(0.5 * psi), np.sin(0.5 * psi)
    return np.stack(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ],
        axis=-1,
    )


def _body_rates(e, ed, edd):
    """Body rates (p, q, r) and their derivatives from Euler angles, rates and accelerations
    (Etkin, Dynamics of Atmospheric Flight, eq. 4.4,4: p = phi' - psi' sin theta, ...)."""
    phi, th = e[..., 0], e[..., 1]
    cf, sf, ct, st = np.cos(phi), np.sin(phi), np.cos(th), np.sin(th)
    last_first = (np.moveaxis(ed, -1, 0), np.moveaxis(edd, -1, 0))  # unpack as (phi, th, psi)
    p, q, r, pd, qd, rd = _rates(*last_first, cf, sf, ct, st)
    return np.stack([p, q, r], -1), np.stack([pd, qd, rd], -1)


def _rates(ed, edd, cf, sf, ct, st):
    """(p, q, r, p', q', r') from the Euler rates ed, accelerations edd and cos/sin of roll
    and pitch (floats or arrays alike)."""
    fd, td, sd = ed
    fdd, tdd, sdd = edd
    p = fd - sd * st
    q = td * cf + sd * sf * ct
    r = -td * sf + sd * cf * ct
    pd = fdd - sdd * st - sd * td * ct
    qd = tdd * cf - td * fd * sf + sdd * sf * ct + sd * fd * cf * ct - sd * td * sf * st
    rd = -tdd * sf - td * fd * cf + sdd * cf * ct - sd * fd * sf * ct - sd * td * cf * st
    return p, q, r, pd, qd, rd


def _cross(a, b):
    """np.cross of (..., 3) vectors (broadcast), its very operations (a1 b2 - a2 b1, ...: the
    same bits) without its axis handling: a third of its time on a chunk of 51 times."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], -1)


def _rot(R, v):
    """R @ v over leading dimensions."""
    return np.einsum("...ij,...j->...i", R, v)


@dataclass
class DeckState:
    """Motion of a ship-fixed point (the landing spot or the c.g.) at the times t.

    Arrays have a leading time dimension (none for scalar t).  position/velocity/acceleration
    in NED (m, m/s, m/s^2); euler (phi, theta, psi) and quat (w, x, y, z) of the deck frame
    (ship FRD) -> NED; omega_body (p, q, r) body rates, omega_ned the same in NED; normal: the
    deck normal pointing into the deck (the deck frame's z axis), normal_rate its derivative.
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    euler: np.ndarray
    euler_rate: np.ndarray
    quat: np.ndarray
    omega_body: np.ndarray
    omega_ned: np.ndarray
    normal: np.ndarray
    normal_rate: np.ndarray

    def ground_plane(self) -> np.ndarray:
        """The 12 slots of slots.GROUND ((N, 12) for N times): the deck plane through this
        point."""
        out = np.empty(np.shape(self.t) + (GROUND.N,))
        out[..., GROUND.slice("point")] = self.position
        out[..., GROUND.slice("normal")] = self.normal
        out[..., GROUND.slice("velocity")] = self.velocity
        out[..., GROUND.slice("normal_rate")] = self.normal_rate
        return out


def kinematics(t, base_pos, base_vel, base_acc, e, ed, edd, lever):
    """DeckState of the point ``lever`` (body FRD) of a body whose reference point moves as
    base_* (NED) with Euler angles e and their derivatives (rigid-body kinematics:
    v = v0 + R (w x r), a = a0 + R (w' x r + w x (w x r)))."""
    R = euler_to_dcm_batch(e[..., 0], e[..., 1], e[..., 2])
    w, wd = _body_rates(e, ed, edd)
    r = np.broadcast_to(np.asarray(lever, dtype=float), w.shape)
    wxr = _cross(w, r)
    pos = base_pos + _rot(R, r)
    vel = base_vel + _rot(R, wxr)
    acc = base_acc + _rot(R, _cross(wd, r) + _cross(w, wxr))
    ez = np.zeros_like(w)
    ez[..., 2] = 1.0
    normal = R[..., :, 2]
    normal_rate = _rot(R, _cross(w, ez))  # d/dt (R e_z) = R (w x e_z)
    return DeckState(
        t=t,
        position=pos,
        velocity=vel,
        acceleration=acc,
        euler=e,
        euler_rate=ed,
        quat=_quat(e[..., 0], e[..., 1], e[..., 2]),
        omega_body=w,
        omega_ned=_rot(R, w),
        normal=normal,
        normal_rate=normal_rate,
    )


_rates_kernel = njit(_rates)  # (the same equations, compiled for kinematics_rows)
_B_POS, _B_VEL, _B_ACC = (BODY.spans[n][0] for n in ("position", "velocity", "acceleration"))
_B_E, _B_ED, _B_EDD = (BODY.spans[n][0] for n in ("euler", "euler_rate", "euler_accel"))
_P_POS, _P_VEL, _P_ACC, _P_E, _P_ED, _P_Q, _P_WB, _P_WN, _P_N, _P_ND = (
    POINT.spans[f.name][0] for f in POINT.fields
)


@njit
def _point_rows(Bd, r, D):
    """kinematics' equations row by row in scalar arithmetic: the body motion rows Bd
    (T, BODY.N) and the lever r (3,) (body FRD) -> the point's rows D (T, POINT.N)."""
    x, y, z = r[0], r[1], r[2]
    for j in range(Bd.shape[0]):
        phi, th, psi = Bd[j, _B_E], Bd[j, _B_E + 1], Bd[j, _B_E + 2]
        cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(th), math.sin(th)
        cp, sp = math.cos(psi), math.sin(psi)
        R00, R01, R02 = ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp
        R10, R11, R12 = ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp
        R20, R21, R22 = -st, sf * ct, cf * ct
        ed = (Bd[j, _B_ED], Bd[j, _B_ED + 1], Bd[j, _B_ED + 2])
        edd = (Bd[j, _B_EDD], Bd[j, _B_EDD + 1], Bd[j, _B_EDD + 2])
        p, q, rr, pd, qd, rd = _rates_kernel(ed, edd, cf, sf, ct, st)
        # w x r, w x (w x r), w' x r
        a0, a1, a2 = q * z - rr * y, rr * x - p * z, p * y - q * x
        b0, b1, b2 = q * a2 - rr * a1, rr * a0 - p * a2, p * a1 - q * a0
        c0, c1, c2 = qd * z - rd * y, rd * x - pd * z, pd * y - qd * x
        v0, v1, v2 = c0 + b0, c1 + b1, c2 + b2
        D[j, _P_POS] = Bd[j, _B_POS] + (R00 * x + R01 * y + R02 * z)
        D[j, _P_POS + 1] = Bd[j, _B_POS + 1] + (R10 * x + R11 * y + R12 * z)
        D[j, _P_POS + 2] = Bd[j, _B_POS + 2] + (R20 * x + R21 * y + R22 * z)
        D[j, _P_VEL] = Bd[j, _B_VEL] + (R00 * a0 + R01 * a1 + R02 * a2)
        D[j, _P_VEL + 1] = Bd[j, _B_VEL + 1] + (R10 * a0 + R11 * a1 + R12 * a2)
        D[j, _P_VEL + 2] = Bd[j, _B_VEL + 2] + (R20 * a0 + R21 * a1 + R22 * a2)
        D[j, _P_ACC] = Bd[j, _B_ACC] + (R00 * v0 + R01 * v1 + R02 * v2)
        D[j, _P_ACC + 1] = Bd[j, _B_ACC + 1] + (R10 * v0 + R11 * v1 + R12 * v2)
        D[j, _P_ACC + 2] = Bd[j, _B_ACC + 2] + (R20 * v0 + R21 * v1 + R22 * v2)
        for k in range(3):
            D[j, _P_E + k] = Bd[j, _B_E + k]
            D[j, _P_ED + k] = Bd[j, _B_ED + k]
        # the quaternion of the Euler angles (_quat)
        cr, sr = math.cos(0.5 * phi), math.sin(0.5 * phi)
        cq, sq = math.cos(0.5 * th), math.sin(0.5 * th)
        cy, sy = math.cos(0.5 * psi), math.sin(0.5 * psi)
        D[j, _P_Q] = cr * cq * cy + sr * sq * sy
        D[j, _P_Q + 1] = sr * cq * cy - cr * sq * sy
        D[j, _P_Q + 2] = cr * sq * cy + sr * cq * sy
        D[j, _P_Q + 3] = cr * cq * sy - sr * sq * cy
        D[j, _P_WB], D[j, _P_WB + 1], D[j, _P_WB + 2] = p, q, rr
        D[j, _P_WN] = R00 * p + R01 * q + R02 * rr
        D[j, _P_WN + 1] = R10 * p + R11 * q + R12 * rr
        D[j, _P_WN + 2] = R20 * p + R21 * q + R22 * rr
        D[j, _P_N], D[j, _P_N + 1], D[j, _P_N + 2] = R02, R12, R22
        D[j, _P_ND] = R00 * q + R01 * -p + R02 * 0.0  # R (w x e_z)
        D[j, _P_ND + 1] = R10 * q + R11 * -p + R12 * 0.0
        D[j, _P_ND + 2] = R20 * q + R21 * -p + R22 * 0.0


def kinematics_rows(t, Bd, lever) -> DeckState:
    """kinematics for T times at once from the body motion rows Bd (T, BODY.N), compiled
    (model.jit): its equations a row at a time (to rounding those of the broadcast numpy
    form, at a fraction of its cost for a chunk of 51 times or for one time).  The
    DeckState's arrays are views of one (T, POINT.N) array."""
    D = np.empty((Bd.shape[0], POINT.N))
    _point_rows(Bd, np.array(lever, dtype=float), D)  # (a writable copy: one signature)
    return DeckState(t=t, **{f.name: D[:, POINT.slice(f.name)] for f in POINT.fields})
