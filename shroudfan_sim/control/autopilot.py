"""A reference autopilot for the virtual aircraft (pure Python, no ROS).

Linear-quadratic regulator designed on the model's own linearisation about a trim: the
hover out of ground effect (HoverLQR) or any steady condition (TrimLQR: e.g. station-keeping
over a ship's deck, moving with the ship in the wind over the deck), with the collective
feed-forward scheduled on the hover trim at the current height (ground effect changes it by
about 10 % at h/R = 1).  It tracks a position / velocity / heading reference and is what the
demo scenario, the deck landing and the example ROS autopilot fly with.  It is an example
controller, not part of the flight model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_continuous_are

from ..model import stability, trim
from ..model.jit import njit
from ..model.slots import CONTROLS, EULER_STATE, STATE

# state weights (u, v, w, phi, theta, psi, p, q, r, x, y, z) and control weights
_Q = np.diag([1.0, 1.0, 2.0, 20.0, 20.0, 5.0, 2.0, 2.0, 2.0, 0.6, 0.6, 3.0])
_R = np.diag([200.0, 200.0, 300.0, 200.0])
_MAX_POS_ERR = 6.0  # m: the set-point seen by the regulator is at most this far away
_HEIGHTS_OVER_R = (0.6, 0.8, 1.0, 1.5, 2.0, 3.0, 5.0, 10.0)
_VEL, _QUAT, _RATES, _POS = (STATE.slice(g) for g in ("velocity", "quat", "rates", "position"))


class TrimLQR:
    """LQR about the trim of ``condition`` (a trim.TrimCondition out of ground effect).

    The regulated state is the paper's 12-state Euler form; its velocity deviation is the
    body-axis inertial velocity minus that of the reference velocity seen from the trim
    attitude (so a reference moving with a ship is tracked without error), its heading
    deviation is taken from the reference heading."""

    def __init__(
        self,
        vehicle,
        condition=None,
        heights_over_r=_HEIGHTS_OVER_R,
        integral_weights=None,
        position_weights=None,
    ):
        self.vehicle = vehicle
        cond = trim.TrimCondition(0.0) if condition is None else condition
        tr = trim.trim(vehicle, cond)
        if not tr.converged:
            raise ValueError(f"no trim for the autopilot's design condition: {tr.reason}")
        lin = stability.linearise(vehicle, tr)
        A, B, Q = lin.A, lin.B, _Q.copy()
        if position_weights is not None:
            Q[9:12, 9:12] = np.diag(position_weights)
        if integral_weights is not None:
            # integral action on the position error (LQI): three more states, d/dt = x, y, z
            A = np.zeros((15, 15))
            A[:12, :12] = lin.A
            A[12:, 9:12] = np.eye(3)
            B = np.vstack([lin.B, np.zeros((3, 4))])
            Q = np.diag([*np.diag(Q), *integral_weights])
        P = solve_continuous_are(A, B, Q, _R)
        K = np.linalg.solve(_R, B.T @ P)
        self.K = K[:, :12]
        self.Ki = K[:, 12:] if integral_weights is not None else np.zeros((4, 3))
        self.u_trim = tr.controls.copy()
        self.euler_trim = tr.state[EULER_STATE.slice("euler")].copy()
        self.condition = cond
        # collective feed-forward against height (hover trims in ground effect)
        self._hr = np.array(heights_over_r, dtype=float)
        self._coll = np.array([trim.hover(vehicle, h).collective for h in self._hr])
        self._coll_oge = trim.hover(vehicle, None).collective
        self.limits = vehicle.params.control_limits
        self.R = vehicle.params.R

    def track(self, x13, target_ned, velocity_ned=(0.0, 0.0, 0.0), target_yaw=0.0, h_over_r=None):
        """Controls (rad) for the 13-state x (quaternion form) toward a NED position moving
        with ``velocity_ned`` and a NED heading."""
        return track_batch(
            Gains.stack([self]),
            np.asarray(x13, dtype=float)[None],
            np.asarray(target_ned, dtype=float)[None],
            np.asarray(velocity_ned, dtype=float)[None],
            np.array([target_yaw], dtype=float),
            np.array([np.nan if h_over_r is None else h_over_r], dtype=float),
        )[0]


@dataclass
class Gains:
    """The regulators of N vehicles stacked (one TrimLQR each, possibly the same one)."""

    K: np.ndarray  # (N, 4, 12)
    Ki: np.ndarray  # (N, 4, 3) on the integral of the position error (zero: none)
    u_trim: np.ndarray  # (N, 4)
    euler_trim: np.ndarray  # (N, 3)
    hr: np.ndarray  # (M,) heights over R of the collective feed-forward table
    dcoll: np.ndarray  # (M,) hover collective at hr minus out of ground effect
    limits: np.ndarray  # (4, 2)

    @classmethod
    def stack(cls, regulators):
        r0 = regulators[0]
        return cls(
            np.stack([r.K for r in regulators]),
            np.stack([r.Ki for r in regulators]),
            np.stack([r.u_trim for r in regulators]),
            np.stack([r.euler_trim for r in regulators]),
            r0._hr,
            r0._coll - r0._coll_oge,
            r0.limits,
        )


def track_batch(g: Gains, X, target_ned, velocity_ned, target_yaw, h_over_r, integral=None):
    """TrimLQR.track for N vehicles at once (arrays with a leading vehicle axis; h_over_r
    NaN or beyond the table: no ground-effect feed-forward; ``integral``: (N, 3) integral of
    the position deviation x - x_ref, m s, for regulators with integral action)."""
    dx = np.empty((len(X), 12))
    track_dx(
        np.ascontiguousarray(X, dtype=float),
        np.ascontiguousarray(target_ned, dtype=float),
        np.ascontiguousarray(velocity_ned, dtype=float),
        np.ascontiguousarray(target_yaw, dtype=float),
        np.ascontiguousarray(g.euler_trim, dtype=float),
        dx,
    )
    u = g.u_trim - np.einsum("nij,nj->ni", g.K, dx)
    if integral is not None:
        u -= np.einsum("nij,nj->ni", g.Ki, integral)
    hr = np.where(np.isfinite(h_over_r), h_over_r, np.inf)
    ff = np.where(hr < g.hr[-1], np.interp(np.minimum(hr, g.hr[-1]), g.hr, g.dcoll), 0.0)
    u[:, CONTROLS.I.collective] += ff
    return np.clip(u, g.limits[:, 0], g.limits[:, 1])


_Q0, _V0, _W0, _P0 = (STATE.slice(g).start for g in ("quat", "velocity", "rates", "position"))


@njit
def track_dx(X, target, vel, yaw, euler_trim, dx):
    """The regulated state deviations of track_batch (velocity, Euler angles from the trim
    with the heading from the reference, rates, position error limited to _MAX_POS_ERR),
    compiled: numpy's operations in numpy's order (frames.quat_to_dcm_batch and
    euler_from_dcm_batch, np.linalg.norm, frames.euler_to_dcm_batch, the einsum over the
    reference velocity), so the same bits."""
    for n in range(X.shape[0]):
        x = X[n]
        w, qx, qy, qz = x[_Q0], x[_Q0 + 1], x[_Q0 + 2], x[_Q0 + 3]
        c00 = 1.0 - 2.0 * (qy * qy + qz * qz)
        c10 = 2.0 * (qx * qy + w * qz)
        c20 = 2.0 * (qx * qz - w * qy)
        c21 = 2.0 * (qy * qz + w * qx)
        c22 = 1.0 - 2.0 * (qx * qx + qy * qy)
        phi = math.atan2(c21, c22)
        s = -c20
        theta = math.asin(-1.0 if s < -1.0 else (1.0 if s > 1.0 else s))
        psi = math.atan2(c10, c00)
        e0, e1, e2 = target[n, 0] - x[_P0], target[n, 1] - x[_P0 + 1], target[n, 2] - x[_P0 + 2]
        norm = math.sqrt((e0 * e0 + e1 * e1) + e2 * e2)
        big = norm if not norm < 1e-12 else 1e-12  # np.maximum (NaN kept)
        f = _MAX_POS_ERR / big
        f = f if not f > 1.0 else 1.0  # np.minimum (NaN kept)
        e0, e1, e2 = e0 * f, e1 * f, e2 * f
        dpsi = (psi - yaw[n] + math.pi) % (2 * math.pi) - math.pi
        cf, sf = math.cos(euler_trim[n, 0]), math.sin(euler_trim[n, 0])
        ct, st = math.cos(euler_trim[n, 1]), math.sin(euler_trim[n, 1])
        cp, sp = math.cos(yaw[n]), math.sin(yaw[n])
        Ct = np.empty((3, 3))
        Ct[0, 0] = ct * cp
        Ct[0, 1] = sf * st * cp - cf * sp
        Ct[0, 2] = cf * st * cp + sf * sp
        Ct[1, 0] = ct * sp
        Ct[1, 1] = sf * st * sp + cf * cp
        Ct[1, 2] = cf * st * sp - sf * cp
        Ct[2, 0] = -st
        Ct[2, 1] = sf * ct
        Ct[2, 2] = cf * ct
        v0, v1, v2 = vel[n, 0], vel[n, 1], vel[n, 2]
        for i in range(3):
            dx[n, i] = x[_V0 + i] - ((Ct[0, i] * v0 + Ct[1, i] * v1) + Ct[2, i] * v2)
            dx[n, 6 + i] = x[_W0 + i]
        dx[n, 3] = phi - euler_trim[n, 0]
        dx[n, 4] = theta - euler_trim[n, 1]
        dx[n, 5] = dpsi
        dx[n, 9], dx[n, 10], dx[n, 11] = -e0, -e1, -e2


class HoverLQR(TrimLQR):
    """TrimLQR about the hover out of ground effect, tracking a fixed set-point."""

    def __init__(self, vehicle, heights_over_r=_HEIGHTS_OVER_R):
        super().__init__(vehicle, None, heights_over_r)

    def command(self, x13, target_ned, target_yaw=0.0, h_over_r=None):
        """Controls (rad) for the 13-state x (quaternion form) toward a NED set-point."""
        return self.track(x13, target_ned, (0.0, 0.0, 0.0), target_yaw, h_over_r)
