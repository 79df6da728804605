"""The default scenario (scenario.py: from config/sim.yaml's start, a hover at 3 m, climb to
10 m, fly 30 m north, descend into ground effect to h/R = 1 and hover there) flown by the
reference autopilot on the model alone, without ROS, with a status line.  The aircraft is
stepped by sim.engine (actuator rate limits and clamp, divergence), as SimCore and the
deck landings are; its actuators start at the autopilot's first command."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from . import scenario
from ..control.autopilot import HoverLQR
from ..model.slots import OUT as OUT_ROW, STATE
from ..model import ground as gnd
from ..model.frames import euler_from_quat
from ..model.vehicle import Vehicle, flag_names, make_env, make_state
from ..sim.engine import Engine
from ..sim.pacing import Pacer

OI = OUT_ROW.I
SI = STATE.I


@dataclass
class Flight:
    """Summary of one flight of the scenario."""

    exit_code: int  # 0: flown to the end; 1: the state diverged
    duration_s: float  # sim time flown
    final_position_error_m: float  # distance to the last set-point at the end
    final_height_m: float  # c.g. height above the ground at the end
    final_h_over_r: float
    max_tilt_deg: float  # largest roll or pitch on the way
    wall_s: float


def run(*args, **kwargs):
    """Fly the scenario (the arguments of ``fly``) with a status line; the exit code (0
    flown, 1 diverged)."""
    return fly(*args, **kwargs).exit_code


def fly(
    params=None,
    duration=scenario.DURATION,
    rate=400.0,
    control_rate=100.0,
    real_time_factor=4.0,
    out=print,
) -> Flight:
    """Fly the scenario with the reference autopilot (HoverLQR on the model's own
    linearisation) and return its summary."""
    veh = Vehicle(params) if params is not None else Vehicle()
    ap = HoverLQR(veh)
    start = scenario.Start.from_defaults(veh.params.R)
    dt = 1.0 / rate
    sub = int(round(rate / control_rate))
    X = make_state(position_ned=start.position_ned, euler=(0.0, 0.0, start.heading))[None].copy()
    E = make_env(gnd.flat(-start.deck_down))[None].copy()
    OUT = np.zeros((1, OUT_ROW.N))
    engine = Engine(veh, dt)
    U_cmd = np.zeros((1, 4))
    U = None  # the actuator positions
    n = int(round(duration * rate))
    t_wall0 = time.perf_counter()
    pacer = Pacer(real_time_factor)
    out(
        f"shroudfan_sim demo: default vehicle, {rate:.0f} Hz integration, "
        f"autopilot at {control_rate:.0f} Hz, "
        f"real-time factor {real_time_factor:g} (0 = as fast as possible)"
    )
    hr = None
    max_tilt = 0.0
    for k in range(n):
        t = k * dt
        if k % sub == 0:
            tgt, yaw = scenario.setpoint(t, start)
            U_cmd[0] = ap.command(X[0], tgt, yaw, hr)
            if U is None:
                U = np.clip(U_cmd, engine.u_lo, engine.u_hi)
        _, health = engine.step(X, U, U_cmd, E, OUT, 1)
        hr = OUT[0, OI.h_over_r]
        if health.diverged[0]:
            out(f"t = {t:6.2f} s: the state diverged ({engine.reason(health)}); stopping")
            return Flight(
                1, t, math.nan, math.nan, math.nan, math.nan, time.perf_counter() - t_wall0
            )
        phi, th, psi = euler_from_quat(*X[0, STATE.slice("quat")])
        max_tilt = max(max_tilt, abs(phi), abs(th))
        if k % int(rate / 2) == 0:
            h = start.deck_down - X[0, SI.position_d]  # over the deck
            wall = time.perf_counter() - t_wall0
            rtf = (t + dt) / wall if wall > 0 else math.inf
            flags = ",".join(flag_names(OUT[0, OI.flags])) or "-"
            out(
                f"t {t:5.1f} s | north {X[0, SI.position_n]:6.2f} m  height {h:6.2f} m  "
                f"h/R {h / veh.params.R:6.2f} | "
                f"roll {math.degrees(phi):+5.1f} pitch {math.degrees(th):+5.1f} "
                f"yaw {math.degrees(psi):+6.1f} deg | "
                f"speed {np.linalg.norm(X[0, STATE.slice('velocity')]):5.2f} m/s | "
                f"power {OUT[0, OI.rot_power] / 1000:5.2f} kW | "
                f"RTF {rtf:7.1f} | {flags}"
            )
        if (k + 1) % sub == 0:  # paced once per control period
            pacer.wait((k + 1) * dt, sub * dt)
    tgt, _ = scenario.setpoint(duration, start)
    err = np.linalg.norm(X[0, STATE.slice("position")] - tgt)
    out(
        f"done: {duration:.0f} s flown, final position error {err:.3f} m, "
        f"height {start.deck_down - X[0, SI.position_d]:.3f} m"
    )
    return Flight(
        0,
        n * dt,
        float(err),
        float(start.deck_down - X[0, SI.position_d]),
        float(OUT[0, OI.h_over_r]),
        math.degrees(max_tilt),
        time.perf_counter() - t_wall0,
    )
