"""The default scenario, defined once.

Its start is what sim_node starts from: the ``initial.*`` values of config/sim.yaml (the
file that is also the one source of sim_node's parameter defaults).  Its course is a list of
way-points relative to that start: climb from the start height to 10 m, fly 30 m along the
start heading, descend into ground effect to h/R = 1 over the deck and hover there.  The
model-only demo (demo.py), the example autopilot node and the launcher all fly this course.
No ROS here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import yaml

from ..model.frames import enu_to_ned, ned_heading_from_enu_yaw
from ..model.params import ParameterError, config_file

# (time s, distance along the start heading m, to its right m, height over the deck: m or
# ("R", h/R), yaw relative to the start heading deg); the first height is the start's own
COURSE = [
    (0.0, 0.0, 0.0, None, 0.0),
    (6.0, 0.0, 0.0, 10.0, 0.0),
    (20.0, 30.0, 0.0, 10.0, 0.0),
    (30.0, 30.0, 0.0, ("R", 1.0), 0.0),
    (40.0, 30.0, 0.0, ("R", 1.0), 0.0),
]
DURATION = COURSE[-1][0]  # s


def sim_defaults(name="sim.yaml") -> dict:
    """{dotted name: value} of the `/**: ros__parameters:` section of config/<name>."""
    path = config_file(name)
    try:
        with open(path, encoding="utf-8") as f:
            doc = yaml.safe_load(f)
        section = doc["/**"]["ros__parameters"]
    except (OSError, yaml.YAMLError, KeyError, TypeError) as exc:
        raise ParameterError(f"{path}: no '/**: ros__parameters:' section ({exc})") from None
    out = {}

    def walk(prefix, d):
        for k, v in d.items():
            if isinstance(v, dict):
                walk(f"{prefix}{k}.", v)
            else:
                out[f"{prefix}{k}"] = v

    walk("", section)
    return out


@dataclass(frozen=True)
class Start:
    """The scenario's start in the model's frames: c.g. position NED (m), NED heading psi
    (rad), the deck's down coordinate (m) and the rotor radius the course's h/R use (m)."""

    position_ned: tuple
    heading: float
    deck_down: float
    R: float

    @classmethod
    def from_defaults(cls, R, defaults=None):
        d = sim_defaults() if defaults is None else defaults
        deck_up = float(d["initial.deck_height"])
        height = float(d["initial.h_over_r"]) * R
        north, east, _ = enu_to_ned((float(d["initial.x"]), float(d["initial.y"]), 0.0))
        psi = ned_heading_from_enu_yaw(float(d["initial.heading"]))
        return cls((north, east, -(deck_up + height)), psi, -deck_up, R)


def setpoint(t, start: Start):
    """(target c.g. position NED, target NED heading) of the course at sim time t."""
    ts = [w[0] for w in COURSE]
    h0 = start.deck_down - start.position_ned[2]  # the start height over the deck

    def height(h):
        if h is None:
            return h0
        if isinstance(h, tuple):
            return h[1] * start.R
        return h

    cols = np.array([(w[1], w[2], height(w[3]), w[4]) for w in COURSE])
    along, right, h, yaw = (np.interp(t, ts, cols[:, i]) for i in range(4))
    c, s = math.cos(start.heading), math.sin(start.heading)
    north = start.position_ned[0] + along * c - right * s
    east = start.position_ned[1] + along * s + right * c
    return np.array([north, east, start.deck_down - h]), start.heading + math.radians(yaw)
