"""Recorded deck motion: the deck-motion CSV (``CSV_COLUMNS``: t, n, e, d, roll, pitch, yaw;
``write_deck_csv``) and its replay (``DeckReplay``), which interpolates the record by cubic
splines and differentiates the interpolant for the velocities; it has the same
``spot``/``ground_plane`` interface as ship.Ship.

Conventions: NED inertial, deck frame FRD, 3-2-1 Euler angles, SI units and radians.
"""

from __future__ import annotations

import csv

import numpy as np

from ..io.files import read_lines
from .deck_state import DeckState, kinematics

CSV_COLUMNS = ("t", "n", "e", "d", "roll", "pitch", "yaw")
# the largest deck-motion CSV read (bytes): ~450 000 rows, over an hour at 100 Hz
CSV_LIMIT = 64 * 2**20


def write_deck_csv(path, state: DeckState):
    """Write a deck-motion record: columns t [s], n, e, d [m, NED], roll, pitch, yaw [rad,
    3-2-1 Euler angles of the deck frame (FRD) -> NED].  '#' lines are comments."""
    t = np.atleast_1d(state.t)
    p = np.atleast_2d(state.position)
    e = np.atleast_2d(state.euler)
    with open(path, "w", newline="", encoding="utf-8") as f:
        f.write(
            "# shroudfan_sim deck motion: t [s], n e d [m, NED], "
            "roll pitch yaw [rad, 3-2-1, deck FRD -> NED]\n"
        )
        w = csv.writer(f)
        w.writerow(CSV_COLUMNS)
        for i in range(len(t)):
            w.writerow(
                [repr(float(t[i]))]
                + [repr(float(x)) for x in p[i]]
                + [repr(float(x)) for x in e[i]]
            )


class DeckReplay:
    """Replay of a recorded deck motion (t, position NED, Euler angles) by C2 cubic
    splines (not-a-knot) of the position and of the unwrapped angles; velocities,
    accelerations and angular rates are the derivatives of the interpolant, so they are
    consistent with the positions.  Outside the record the motion is held at its end
    (zero rates) when ``hold`` is true, else a ValueError names the range."""

    def __init__(self, t, position, euler, hold=True, source="arrays"):
        from scipy.interpolate import CubicSpline

        t = np.asarray(t, dtype=float)
        position = np.asarray(position, dtype=float)
        euler = np.asarray(euler, dtype=float)
        if t.ndim != 1 or len(t) < 4:
            raise ValueError(f"{source}: need at least 4 samples, got {t.size}")
        if position.shape != (len(t), 3) or euler.shape != (len(t), 3):
            raise ValueError(f"{source}: position and attitude must be (N, 3) with N = {len(t)}")
        if not (
            np.all(np.isfinite(t)) and np.all(np.isfinite(position)) and np.all(np.isfinite(euler))
        ):
            bad = int(
                np.argmax(
                    ~(
                        np.isfinite(t)
                        & np.all(np.isfinite(position), 1)
                        & np.all(np.isfinite(euler), 1)
                    )
                )
            )
            raise ValueError(f"{source}: non-finite value in row {bad + 1}")
        if np.any(np.diff(t) <= 0):
            bad = int(np.argmax(np.diff(t) <= 0))
            raise ValueError(f"{source}: time must increase strictly (row {bad + 2})")
        ang = euler.copy()
        ang[:, 0] = np.unwrap(ang[:, 0])
        ang[:, 2] = np.unwrap(ang[:, 2])
        self.t0, self.t1 = float(t[0]), float(t[-1])
        self.hold = hold
        self._p = CubicSpline(t, position, axis=0)
        self._e = CubicSpline(t, ang, axis=0)
        self.source = source

    @classmethod
    def from_csv(cls, path, hold=True):
        """Read a deck-motion CSV (header t,n,e,d,roll,pitch,yaw; '#' comment lines) of at
        most CSV_LIMIT bytes: a ValueError naming the file when it is larger, not UTF-8 or
        malformed, OSError when it cannot be read."""
        rows, header = [], None
        for lineno, line in enumerate(read_lines(path, CSV_LIMIT), 1):
            s = line.strip()
            if not s or s.startswith("#"):
                continue
            cells = [c.strip() for c in s.split(",")]
            if header is None:
                header = cells
                missing = [c for c in CSV_COLUMNS if c not in header]
                if missing:
                    raise ValueError(f"{path}: missing column(s) {', '.join(missing)}")
                idx = [header.index(c) for c in CSV_COLUMNS]
                continue
            try:
                rows.append([float(cells[i]) for i in idx])
            except (ValueError, IndexError):
                raise ValueError(
                    f"{path}: line {lineno}: expected numbers in columns "
                    f"{', '.join(CSV_COLUMNS)}"
                ) from None
        if header is None:
            raise ValueError(f"{path}: empty file")
        a = np.array(rows, dtype=float).reshape(-1, 7)
        return cls(a[:, 0], a[:, 1:4], a[:, 4:7], hold=hold, source=str(path))

    def _clip(self, t):
        t = np.asarray(t, dtype=float)
        if self.hold:
            inside = (t >= self.t0) & (t <= self.t1)
            return np.clip(t, self.t0, self.t1), inside
        if np.any((t < self.t0 - 1e-9) | (t > self.t1 + 1e-9)):
            raise ValueError(f"{self.source}: t outside the record [{self.t0}, {self.t1}] s")
        return t, np.ones(t.shape, dtype=bool)

    def state(self, t, lever=(0.0, 0.0, 0.0)) -> DeckState:
        tc, inside = self._clip(t)
        m = inside[..., None].astype(float)
        pos, vel, acc = self._p(tc), self._p(tc, 1) * m, self._p(tc, 2) * m
        e, ed, edd = self._e(tc), self._e(tc, 1) * m, self._e(tc, 2) * m
        return kinematics(np.asarray(t, dtype=float), pos, vel, acc, e, ed, edd, lever)

    def spot(self, t) -> DeckState:
        """The recorded point's motion (the record is the landing spot's)."""
        return self.state(t)

    def ground_plane(self, t) -> np.ndarray:
        return self.spot(t).ground_plane()
