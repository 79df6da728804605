"""Ship air-wake models in the ship frame (FRD from the ship's c.g.), for wind.Wind: the
perturbation of the relative wind and the added turbulence intensity behind the hangar.

``HangarWake``, a built-in engineering model of the flow behind a frigate's hangar (a
three-dimensional backward-facing step: velocity deficit in a recirculation zone bounded by a
spreading shear layer that reattaches on the deck, downwash behind the hangar, raised
turbulence in the shear layer, recovery downstream; config/ship.yaml 'airwake', sources
there), or ``GriddedAirWake``, a CFD/wind-tunnel data set on a ship-fixed grid (trilinear
interpolation; formats in its docstring).  Both scale with the wind over deck; wind.Wind
moves them with the ship's mean track and heading.

Limits: the built-in wake is a steady mean field plus Gaussian turbulence (no periodic
vortex shedding, no ship-motion-induced wake), valid for winds over deck within about 60 deg
of the bow and faded to zero at 90 deg.
"""

from __future__ import annotations

import math

import numpy as np

from ..io.files import read_lines
from . import ship as shipmod

# bytes: the largest gridded air-wake CSV read (a CFD grid of 10^6 points is about 100 MB of
# text; larger grids belong in .npz)
CSV_LIMIT = 256 * 2**20


class HangarWake:
    """Built-in engineering air-wake behind the hangar, in the ship frame (FRD from the c.g.).

    Coordinates in hangar heights H: xi = (x_h - x)/H aft of the hangar face, zeta = height
    above the flight deck / H, eta = lateral offset from the wake centreline / H (the wake is
    carried to leeward: centreline -xi tan(alpha) for a wind over deck from alpha, + starboard).
      shear layer (separating horizontally at the roof edge, its centre descending to half
        the hangar height where the flow reattaches on the deck, xi = Lr, and staying there
        as the wake recovers): zeta_s = 1 - (min(xi, Lr)/Lr)^2 / 2; vorticity thickness
        delta = delta0 + c xi (single-stream mixing layer, Brown & Roshko 1974), so that by
        reattachment the layer reaches the deck;
      inside it (tanh profile of the mixing layer): F = (1 - tanh(2 (zeta - zeta_s)/delta)) / 2;
      across: S = (1 + tanh(2 (b - |eta|)/e)) / 2, b = half width / H;
      deficit D(xi) = D0 (xi <= Lr), D0 exp(-(xi - Lr)/L_rec) after (recovery);
      mean perturbation: -D F S V_rel (horizontal, along the relative wind), downwash
        w = W0 U (xi/Lr) e^(1 - xi/Lr) exp(-((zeta - zeta_s)/(delta + 0.5))^2) S;
      turbulence sigma/U = TI S R(xi) max(exp(-((zeta - zeta_s)/delta)^2), 0.6 F) per component;
    all times cos^2(alpha) (0 beyond max_relative_angle).  Parameters and sources:
    config/ship.yaml 'airwake' and 'deck'.
    """

    def __init__(self, config=None):
        c = shipmod.config_of(config)
        self.H = c["deck.hangar_height"]
        self.xh = c["deck.hangar_face"]
        self.z_deck = float(c["deck.spot"][2])
        self.b = 0.5 * c["deck.hangar_width"] / self.H
        self.Lr = c["airwake.recirculation_length"]
        self.D0 = c["airwake.velocity_deficit"]
        self.Lrec = c["airwake.recovery_length"]
        self.W0 = c["airwake.downwash"]
        self.TI = c["airwake.turbulence_intensity"]
        self.spread = c["airwake.shear_layer_spreading"]
        self.delta0 = c["airwake.initial_thickness"]
        self.edge = c["airwake.edge_width"]
        self.max_angle = c["airwake.max_relative_angle"]
        self.scale_length = c["airwake.scale_length"] * self.H

    def perturbation(self, r_ship, vrel_ship):
        """(dv (..., 3), sigma (..., 3)): mean velocity perturbation and added turbulence
        intensity (m/s), ship frame, at points r_ship (ship FRD from the c.g., m) for the
        free relative wind vrel_ship (air velocity relative to the ship, ship frame, m/s)."""
        r = np.asarray(r_ship, dtype=float)
        v = np.asarray(vrel_ship, dtype=float)
        if r.ndim == 1:
            return self._perturbation_point(r, v)
        vh = np.array([v[0], v[1], 0.0])
        U = math.hypot(v[0], v[1])
        zero = np.zeros(r.shape)
        if U < 1e-9:
            return zero, zero
        alpha = math.atan2(-v[1], -v[0])  # direction the relative wind comes from
        if abs(alpha) >= self.max_angle:
            return zero, zero
        fade = math.cos(alpha) ** 2
        xi = (self.xh - r[..., 0]) / self.H
        zeta = (self.z_deck - r[..., 2]) / self.H
        eta = r[..., 1] / self.H + xi * math.tan(max(min(alpha, 1.0472), -1.0472))
        behind = xi >= 0.0
        xi_p = np.maximum(xi, 0.0)
        zs = 1.0 - 0.5 * (np.minimum(xi_p, self.Lr) / self.Lr) ** 2
        delta = self.delta0 + self.spread * xi_p
        F = 0.5 * (1.0 - np.tanh(2.0 * (zeta - zs) / delta))
        S = 0.5 * (1.0 + np.tanh(2.0 * (self.b - np.abs(eta)) / self.edge))
        R = np.where(xi_p <= self.Lr, 1.0, np.exp(-(xi_p - self.Lr) / self.Lrec))
        D = self.D0 * R
        k = fade * behind * S
        dv = -(D * F * k)[..., None] * vh
        g = (xi_p / self.Lr) * np.exp(1.0 - xi_p / self.Lr)
        dv[..., 2] = (
            dv[..., 2] + self.W0 * U * g * np.exp(-(((zeta - zs) / (delta + 0.5)) ** 2)) * k
        )
        ti = self.TI * R * np.maximum(np.exp(-(((zeta - zs) / delta) ** 2)), 0.6 * F) * k
        sigma = np.repeat((U * ti)[..., None], 3, axis=-1)
        return dv, sigma

    def _perturbation_point(self, r, v):
        """perturbation() at one point with float arithmetic (same equations; per-step path)."""
        U = math.hypot(v[0], v[1])
        if U < 1e-9:
            return np.zeros(3), np.zeros(3)
        alpha = math.atan2(-v[1], -v[0])
        if abs(alpha) >= self.max_angle:
            return np.zeros(3), np.zeros(3)
        xi = (self.xh - r[0]) / self.H
        if xi < 0.0:
            return np.zeros(3), np.zeros(3)
        zeta = (self.z_deck - r[2]) / self.H
        eta = r[1] / self.H + xi * math.tan(max(min(alpha, 1.0472), -1.0472))
        zs = 1.0 - 0.5 * (min(xi, self.Lr) / self.Lr) ** 2
        delta = self.delta0 + self.spread * xi
        F = 0.5 * (1.0 - math.tanh(2.0 * (zeta - zs) / delta))
        S = 0.5 * (1.0 + math.tanh(2.0 * (self.b - abs(eta)) / self.edge))
        R = 1.0 if xi <= self.Lr else math.exp(-(xi - self.Lr) / self.Lrec)
        k = math.cos(alpha) ** 2 * S
        a = self.D0 * R * F * k
        g = (xi / self.Lr) * math.exp(1.0 - xi / self.Lr)
        w = self.W0 * U * g * math.exp(-(((zeta - zs) / (delta + 0.5)) ** 2)) * k
        ti = self.TI * R * max(math.exp(-(((zeta - zs) / delta) ** 2)), 0.6 * F) * k
        return np.array([-a * v[0], -a * v[1], w]), np.full(3, U * ti)


class GriddedAirWake:
    """A ship air-wake data set on a ship-fixed rectilinear grid, trilinear interpolation.

    Grid: 1-D ascending x, y, z (m, ship FRD from the ship's c.g.); on it the relative air
    velocity (u, v, w) / U_ref (air velocity relative to the ship, ship frame, normalised by
    the free-stream wind over deck, so it includes the free stream: ~(-1, 0, 0) far ahead in
    a head wind) and optionally the turbulence sigma_u, sigma_v, sigma_w / U_ref generated by
    the ship (CFD with a steady inflow; added to the free-air turbulence).  ``azimuth``: the
    relative wind direction of the data (rad off the bow, + starboard); a file holds one.

    NPZ: arrays x (nx), y (ny), z (nz), u, v, w (nx, ny, nz), optional sigma_u, sigma_v,
    sigma_w (nx, ny, nz) and azimuth (scalar).  CSV: header x,y,z,u,v,w[,sigma_u,sigma_v,
    sigma_w], one row per grid node in any order (the full grid), optional comment line
    '# azimuth_deg: <deg>'.  Outside the grid the perturbation is zero: the grid must reach
    where the wake has recovered.
    """

    def __init__(self, x, y, z, vel, sigma=None, azimuth=0.0, source="arrays"):
        self.axes = [np.asarray(a, dtype=float) for a in (x, y, z)]
        for name, a in zip("xyz", self.axes):
            if a.ndim != 1 or len(a) < 2 or np.any(np.diff(a) <= 0):
                raise ValueError(
                    f"{source}: grid axis {name} must be 1-D, >= 2 points, strictly increasing"
                )
        shape = tuple(len(a) for a in self.axes)
        self.vel = np.asarray(vel, dtype=float)
        if self.vel.shape != shape + (3,):
            raise ValueError(
                f"{source}: velocity must have shape {shape + (3,)}, got {self.vel.shape}"
            )
        self.sigma = np.zeros(shape + (3,)) if sigma is None else np.asarray(sigma, dtype=float)
        if self.sigma.shape != shape + (3,):
            raise ValueError(
                f"{source}: sigma must have shape {shape + (3,)}, got {self.sigma.shape}"
            )
        if not (np.all(np.isfinite(self.vel)) and np.all(np.isfinite(self.sigma))):
            raise ValueError(f"{source}: non-finite values")
        self.azimuth = float(azimuth)
        self.source = source
        self.free = np.array([-math.cos(self.azimuth), -math.sin(self.azimuth), 0.0])

    @classmethod
    def load(cls, path):
        p = str(path)
        if p.endswith(".npz"):
            with np.load(p) as f:
                try:
                    vel = np.stack([f["u"], f["v"], f["w"]], axis=-1)
                    sig = (
                        np.stack([f["sigma_u"], f["sigma_v"], f["sigma_w"]], axis=-1)
                        if "sigma_u" in f
                        else None
                    )
                    return cls(
                        f["x"],
                        f["y"],
                        f["z"],
                        vel,
                        sig,
                        float(f["azimuth"]) if "azimuth" in f else 0.0,
                        p,
                    )
                except KeyError as exc:
                    raise ValueError(f"{p}: missing array {exc}") from None
        return cls._load_csv(p)

    @classmethod
    def _load_csv(cls, path):
        azimuth, header, rows = 0.0, None, []
        for lineno, line in enumerate(read_lines(path, CSV_LIMIT), 1):
            s = line.strip()
            if not s:
                continue
            if s.startswith("#"):
                if "azimuth_deg" in s:
                    azimuth = math.radians(float(s.split(":", 1)[1]))
                continue
            cells = [c.strip() for c in s.split(",")]
            if header is None:
                header = cells
                need = ["x", "y", "z", "u", "v", "w"]
                miss = [c for c in need if c not in header]
                if miss:
                    raise ValueError(f"{path}: missing column(s) {', '.join(miss)}")
                cols = need + [c for c in ("sigma_u", "sigma_v", "sigma_w") if c in header]
                idx = [header.index(c) for c in cols]
                continue
            try:
                rows.append([float(cells[i]) for i in idx])
            except (ValueError, IndexError):
                raise ValueError(f"{path}: line {lineno}: expected numbers") from None
        a = np.array(rows, dtype=float)
        axes = [np.unique(a[:, i]) for i in range(3)]
        shape = tuple(len(ax) for ax in axes)
        if len(a) != shape[0] * shape[1] * shape[2]:
            raise ValueError(f"{path}: {len(a)} rows do not fill a {shape} grid")
        ijk = [np.searchsorted(axes[i], a[:, i]) for i in range(3)]
        vel = np.full(shape + (3,), np.nan)
        vel[ijk[0], ijk[1], ijk[2]] = a[:, 3:6]
        sig = None
        if a.shape[1] == 9:
            sig = np.full(shape + (3,), np.nan)
            sig[ijk[0], ijk[1], ijk[2]] = a[:, 6:9]
        if np.isnan(vel).any():
            raise ValueError(f"{path}: duplicate grid nodes (the grid is incomplete)")
        return cls(*axes, vel, sig, azimuth, path)

    def save_npz(self, path):
        np.savez(
            path,
            x=self.axes[0],
            y=self.axes[1],
            z=self.axes[2],
            u=self.vel[..., 0],
            v=self.vel[..., 1],
            w=self.vel[..., 2],
            sigma_u=self.sigma[..., 0],
            sigma_v=self.sigma[..., 1],
            sigma_w=self.sigma[..., 2],
            azimuth=self.azimuth,
        )

    def interpolate(self, r_ship):
        """(vel/U (..., 3), sigma/U (..., 3), inside (...)) by trilinear interpolation."""
        r = np.asarray(r_ship, dtype=float)
        inside = np.ones(r.shape[:-1], dtype=bool)
        idx, wts = [], []
        for i, ax in enumerate(self.axes):
            q = r[..., i]
            inside &= (q >= ax[0]) & (q <= ax[-1])
            j = np.clip(np.searchsorted(ax, q, side="right") - 1, 0, len(ax) - 2)
            w = np.clip((q - ax[j]) / (ax[j + 1] - ax[j]), 0.0, 1.0)
            idx.append(j)
            wts.append(w)
        vel = np.zeros(r.shape[:-1] + (3,))
        sig = np.zeros(r.shape[:-1] + (3,))
        for di in (0, 1):
            wi = wts[0] if di else 1.0 - wts[0]
            for dj in (0, 1):
                wj = wts[1] if dj else 1.0 - wts[1]
                for dk in (0, 1):
                    wk = wts[2] if dk else 1.0 - wts[2]
                    w = (wi * wj * wk)[..., None]
                    vel += w * self.vel[idx[0] + di, idx[1] + dj, idx[2] + dk]
                    sig += w * self.sigma[idx[0] + di, idx[1] + dj, idx[2] + dk]
        return vel, sig, inside

    def perturbation(self, r_ship, vrel_ship):
        """As HangarWake.perturbation: U (vel_file - free_file) and U sigma_file inside the
        grid."""
        v = np.asarray(vrel_ship, dtype=float)
        U = math.hypot(v[0], v[1])
        vel, sig, inside = self.interpolate(r_ship)
        m = inside[..., None]
        return np.where(m, U * (vel - self.free), 0.0), np.where(m, U * sig, 0.0)
