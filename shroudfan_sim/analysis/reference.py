"""Independent reference models, used only to tune and to validate the flight model.

Closed forms from the literature the paper cites; nothing here is used by the simulator's
equations of motion.
"""

import math

import numpy as np

from ..model.atmosphere import RHO0


def cheeseman_bennett(z_over_r):
    """Cheeseman & Bennett (1957), image-source model: T/T_inf at constant power
    = 1 / (1 - (R / 4z)^2), valid for z/R > 0.25."""
    z = np.asarray(z_over_r, dtype=float)
    return 1.0 / (1.0 - (1.0 / (4.0 * z)) ** 2)


def hayden_power_ratio(z_over_r):
    """Hayden (1976) flight-test fit: P_IGE/P_OGE at constant thrust
    = 1 / (0.9926 + 0.03794 (2R/z)^2)."""
    z = np.asarray(z_over_r, dtype=float)
    return 1.0 / (0.9926 + 0.03794 * (2.0 / z) ** 2)


def hayden(z_over_r):
    """Hayden's fit as T/T_inf at constant power (ideal rotor, P ~ T^(3/2))."""
    return hayden_power_ratio(z_over_r) ** (-2.0 / 3.0)


def cheeseman_bennett_power_ratio(z_over_r):
    """Cheeseman & Bennett as P_IGE/P_OGE at constant thrust: 1 - (R/4z)^2."""
    z = np.asarray(z_over_r, dtype=float)
    return 1.0 - (1.0 / (4.0 * z)) ** 2


def ducted_fan_thrust_ratio(sigma_exit):
    """Ideal momentum theory: thrust of a ducted fan over that of an open rotor of the same
    disk area at the same power, (2 sigma)^(1/3), sigma = exit area / disk area."""
    return (2.0 * np.asarray(sigma_exit, dtype=float)) ** (1.0 / 3.0)


def ducted_fan_rotor_share(sigma_exit):
    """Ideal ducted fan in hover: rotor thrust / total thrust = 1 / (2 sigma)."""
    return 1.0 / (2.0 * np.asarray(sigma_exit, dtype=float))


def hover_induced_velocity(thrust, rho, disk_area):
    """Momentum theory of the open rotor in hover: w_i = sqrt(T / (2 rho A))."""
    return math.sqrt(thrust / (2.0 * rho * disk_area))


def jet_suckdown(h_over_dj, planform_area, jet_area, coefficient=0.015):
    """Single central lifting jet over a circular planform, hover lift loss in ground effect
    (the suckdown correlation of Wyatt's static tests, in the form quoted in V/STOL design
    practice): Delta L / T = -coefficient sqrt(S_p / A_j) (h / D_j)^-2.

    The coefficient 0.015 is the commonly quoted value; it was not rechecked against the
    original report (not available here)."""
    h = np.asarray(h_over_dj, dtype=float)
    return -coefficient * math.sqrt(planform_area / jet_area) * h**-2


# --- rigid vortex ring near a wall (the paper's Fig. 7 validation) ----------------------
def _biot_savart(points, nodes, dl, gamma, core=1e-3):
    """Velocity at ``points`` (M, 3) induced by straight elements (N) centred at ``nodes``
    with vectors ``dl`` and circulations ``gamma``: sum of Gamma/(4 pi) dl x r / |r|^3, with
    a small core to keep coincident points finite."""
    r = points[:, None, :] - nodes[None, :, :]
    d2 = np.einsum("mnk,mnk->mn", r, r) + core * core
    cr = np.cross(dl[None, :, :], r)
    return (
        np.einsum("n,mnk->mk", gamma, cr / (4.0 * math.pi * d2[..., None] ** 1.5))
        if np.ndim(gamma)
        else gamma / (4.0 * math.pi) * np.sum(cr / d2[..., None] ** 1.5, axis=1)
    )


def ring_axis_velocity(radius, gamma, z):
    """Closed form on the axis of a circular vortex ring: Gamma a^2 / (2 (a^2 + z^2)^(3/2))."""
    return (
        gamma
        * radius
        * radius
        / (2.0 * (radius * radius + np.asarray(z, dtype=float) ** 2) ** 1.5)
    )


def vortex_ring_ground_increments(
    h_over_r, pitch, R=0.55, ring_radius=0.75, w_i=15.0, S=None, D=1.9, rho=RHO0, n=240
):
    """Ground-effect increments of the hull modelled as a rigid vortex ring (paper, Fig. 7).

    The ring passes through the centres of the hull cross-sections (radius ring_radius),
    its circulation Gamma = -2 a w_i makes the induced velocity at its centre w_i down the
    rotor axis, and the wall is the mirror-image ring (reflected geometry, opposite
    circulation).  The force on each element is Kutta-Joukowski, rho v_image x Gamma dl,
    with v_image from Biot-Savart.  The c.g. (ring centre) is h = (h/R) R above the wall,
    the ring pitched by ``pitch`` (nose up > 0).  Returns (dCX, dCZ, dCm) in the paper's
    body axes, referred to (1/2) rho w_i^2 S and (1/2) rho w_i^2 S D (hover: V_f = w_i).
    """
    S = math.pi * D * D / 4.0 if S is None else S
    h = h_over_r * R
    phi = (np.arange(n) + 0.5) * 2.0 * math.pi / n
    ct, st = math.cos(pitch), math.sin(pitch)
    # body axes in the wall frame (x forward, y left, z up): nose up tilts x_b upward
    xb = np.array([ct, 0.0, st])
    yb = np.array([0.0, -1.0, 0.0])  # body y (right)
    zb = np.array([st, 0.0, -ct])  # body z (down)
    # ring in the body x-y plane, counter-clockwise seen from above (body -z)
    loc = ring_radius * (np.outer(np.cos(phi), xb) + np.outer(np.sin(phi), -yb))
    tang = (
        ring_radius
        * (2.0 * math.pi / n)
        * (np.outer(-np.sin(phi), xb) + np.outer(np.cos(phi), -yb))
    )
    c = np.array([0.0, 0.0, h])
    nodes = c + loc
    gamma = -2.0 * ring_radius * w_i  # induced velocity at the centre: w_i along z_b
    refl = np.array([1.0, 1.0, -1.0])
    img_nodes = nodes * refl
    img_dl = tang * refl
    v = _biot_savart(nodes, img_nodes, img_dl, -gamma)
    dF = rho * gamma * np.cross(v, tang)
    F = dF.sum(axis=0)
    M = np.cross(loc, dF).sum(axis=0)
    q = 0.5 * rho * w_i * w_i * S
    return float(F @ xb / q), float(F @ zb / q), float(M @ yb / (q * D))


# --- unsteady actuator disk in dynamic ground effect (the paper's Fig. 10e) -------------
def _disk_image_kernel(h_over_r, n=24):
    """I(h) = (1/A^2) int_disk int_image-disk 4h / (rho^2 + 4h^2)^(3/2) dA dA' (R = 1), by
    Gauss-Legendre quadrature in radius and equal steps in azimuth on both disks."""
    x, w = np.polynomial.legendre.leggauss(n)
    r = 0.5 * (x + 1.0)
    wr = 0.5 * w * r  # radial weight times the Jacobian r dr
    phi = (np.arange(2 * n) + 0.5) * math.pi / n
    wp = math.pi / n
    px = (r[:, None] * np.cos(phi)[None, :]).ravel()
    py = (r[:, None] * np.sin(phi)[None, :]).ravel()
    pw = (wr[:, None] * wp * np.ones_like(phi)[None, :]).ravel()
    h2 = 2.0 * h_over_r
    dx = px[:, None] - px[None, :]
    dy = py[:, None] - py[None, :]
    k = 2.0 * h2 / (dx * dx + dy * dy + h2 * h2) ** 1.5
    A = math.pi
    return float(pw @ k @ pw) / (A * A)


def dynamic_ground_effect_thrust(h_over_r, sink_rate, w_d, *, R, rho=RHO0):
    """Thrust increment (N) of an actuator disk sinking toward the ground at ``sink_rate``
    (m/s, > 0 down): the disk and its image are uniform source sheets of strength w_D (the
    rotor's through-flow), and the unsteady Bernoulli term Delta p = -rho dphi/dt of the
    image potential, averaged over the disk, acts on it.  Far from the ground it tends to
    rho pi R^2 (R^2 / 8 h^2) w_D V_sink, the point-source form the flight model uses."""
    A = math.pi * R * R
    # dphi/dh averaged over the disk = (w_D / 4 pi) pi I(h/R) (lengths in R: I is dimensionless)
    dphi_dh = w_d / (4.0 * math.pi) * math.pi * _disk_image_kernel(h_over_r)
    return rho * A * dphi_dh * sink_rate
