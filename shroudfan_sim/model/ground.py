"""Ground or deck plane: height, normal in body axes (lambda), tau(h/R) and sink rate.

A plane is described in the inertial NED frame by the 12 slots of ``slots.GROUND``:
a point (point_n, point_e, point_d), the unit normal pointing *into* the ground (normal_*),
the velocity of the point (velocity_*) and the time derivative of the normal (normal_rate_*).
Flat ground at zero altitude is point (0, 0, 0), normal (0, 0, 1).  "Out of ground effect"
is a plane infinitely far below: the point's down
coordinate is +inf, which gives h = inf and tau = 0 exactly.
"""

import math

import numpy as np

from .jit import njit, njit_inline
from .slots import GROUND

GP = GROUND.I
NGROUND = GROUND.N


@njit_inline
def tau_of(h_over_r):
    """Ground-effect perturbative parameter tau = sqrt(1 + 4 (h/R)^2) - 2 h/R (nomenclature).

    Written as 1 / (sqrt(1 + 4x^2) + 2x), which is the same number without the cancellation
    at large h/R, tends to 1/(4 h/R) there and is exactly 0 for h/R = inf (1 / inf), with h/R
    < 0 taken as 0.  Branch-free (a select), so that a loop over blade elements vectorises.
    """
    x = 0.0 if h_over_r < 0.0 else h_over_r
    return 1.0 / (math.sqrt(1.0 + 4.0 * x * x) + 2.0 * x)


@njit
def plane_geometry(G, pn, pe, pd, vn, ve, vd):
    """Height of a point above the plane along the normal, and its time derivative.

    (pn, pe, pd): the point in NED; (vn, ve, vd): its inertial velocity.
    Returns (h, hdot); h = inf (hdot = 0) when the plane is at infinity.
    """
    gx, gy, gz = G[GP.point_n], G[GP.point_e], G[GP.point_d]
    nx, ny, nz = G[GP.normal_n], G[GP.normal_e], G[GP.normal_d]
    if not (math.isfinite(gx) and math.isfinite(gy) and math.isfinite(gz)):
        return math.inf, 0.0
    dx, dy, dz = gx - pn, gy - pe, gz - pd
    h = dx * nx + dy * ny + dz * nz
    hdot = (
        (G[GP.velocity_n] - vn) * nx
        + (G[GP.velocity_e] - ve) * ny
        + (G[GP.velocity_d] - vd) * nz
        + dx * G[GP.normal_rate_n]
        + dy * G[GP.normal_rate_e]
        + dz * G[GP.normal_rate_d]
    )
    return h, hdot


@njit
def is_present(G):
    """False for the plane at infinity (out of ground effect)."""
    return (
        math.isfinite(G[GP.point_n])
        and math.isfinite(G[GP.point_e])
        and math.isfinite(G[GP.point_d])
    )


def plane(point_ned, normal_ned, velocity_ned=(0.0, 0.0, 0.0), normal_rate=(0.0, 0.0, 0.0)):
    """The 12-slot plane from its four NED vectors (normal used as given)."""
    G = np.zeros(NGROUND)
    G[GROUND.slice("point")] = point_ned
    G[GROUND.slice("normal")] = normal_ned
    G[GROUND.slice("velocity")] = velocity_ned
    G[GROUND.slice("normal_rate")] = normal_rate
    return G


def flat(altitude=0.0):
    """Flat horizontal ground at a given altitude (m, up positive)."""
    return plane((0.0, 0.0, -altitude), (0.0, 0.0, 1.0))


def inclined(epsilon, point_ned=(0.0, 0.0, 0.0)):
    """Ground rotated by epsilon about the inertial x axis, normal (0, sin eps, cos eps)
    (paper)."""
    return plane(point_ned, (0.0, math.sin(epsilon), math.cos(epsilon)))


def none():
    """No ground: out of ground effect."""
    return plane((0.0, 0.0, math.inf), (0.0, 0.0, 1.0))


def deck(point_ned, normal_ned, velocity_ned=(0.0, 0.0, 0.0), normal_rate=(0.0, 0.0, 0.0)):
    """An arbitrary moving deck plane (normal is normalised; must point into the deck)."""
    n = np.asarray(normal_ned, dtype=float)
    nn = np.linalg.norm(n)
    if not np.isfinite(nn) or nn < 1e-9:
        raise ValueError("deck normal must be a finite non-zero vector")
    return plane(point_ned, n / nn, velocity_ned, normal_rate)


def at_height(h, normal_ned=(0.0, 0.0, 1.0), vehicle_ned=(0.0, 0.0, 0.0), sink_rate=0.0):
    """A plane at distance h below a vehicle point along the normal, approaching it at
    ``sink_rate`` (m/s, positive when the gap closes).  h = inf gives no ground."""
    if h is None or not math.isfinite(h):
        return none()
    n = np.asarray(normal_ned, dtype=float)
    n = n / np.linalg.norm(n)
    p = np.asarray(vehicle_ned, dtype=float) + h * n
    # the plane moving toward the vehicle (along -n) closes the gap, as a vehicle sinking would
    return plane(p, n, -sink_rate * n)
