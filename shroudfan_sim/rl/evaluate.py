"""A policy flown through the landing report: ``fly_policy`` flies one deck landing (a
LandingCase, as ``shroudfan-sim land`` and the campaign fly them) with a policy in
DeckLandingEnv and returns the landing report of scenarios/landing_report.py, the same
report landing.fly gives the reference autopilot.  ``ReferenceAutopilot`` is that autopilot
(control/deck_autopilot.py, the one of the episode: landing.start_batch builds it) as a
policy of the environment: it reads what landing.fly_batch gives it (its state, the
deck_relative measurement, the ship's deck motion, weight on wheels, h/R) from the
environment's rows -- privileged, a baseline and a check that the environment flies the
campaign's landing.  ``hover_return`` flies a policy in HoverEnv.  No ROS here."""

from __future__ import annotations

import numpy as np

from ..model.frames import quat_to_dcm_batch
from ..model.slots import OUT, STATE
from ..world.sensors import SENSOR_NAMES
from .envs import DeckLandingEnv, HoverEnv
from .flight import controls_to_action

_POS = STATE.slice("position")
_DECK_REL = slice(11, 14)  # flight.SENSOR_OBS: deck_relative.position
_DECK_REL_STAMP = SENSOR_NAMES.index("deck_relative")


class ReferenceAutopilot:
    """The episode's reference autopilot as a policy of ``env`` (a DeckLandingEnv with
    ``observe="sensors"``): ``policy(obs)`` -> the normalised action of its command."""

    def __init__(self, env):
        self.flight = env.unwrapped.flight
        if self.flight.observe != "sensors":
            raise ValueError("the reference autopilot reads the deck_relative sensor")
        self.rel_ned = None
        self.last = None  # the stamp of the deck_relative measurement in use
        self.latency = float(self.flight.sensor_values["deck_relative.latency"])

    def __call__(self, obs):
        f = self.flight
        ap = f.autopilots[0]
        k = int(f.k[0])
        X = f.X[:1]
        stamp = f.stamp[0, _DECK_REL_STAMP]
        t = k / f.control_rate
        if stamp == stamp and stamp != self.last and t + 1e-9 >= stamp + self.latency:
            # a measurement delivered by now (the start's, delivered at the reset, once its
            # latency has passed, as fly_batch sees it): to NED with the deck attitude of now
            self.last = stamp
            self.rel_ned = np.einsum(
                "nij,nj->ni", quat_to_dcm_batch(f.spot_quat[:1]), f.held[:1, _DECK_REL]
            )
        rel = self.rel_ned if self.rel_ned is not None else X[:, _POS] - f.spot_pos[:1]
        wow = np.atleast_1d(f.OUT[0, OUT.I.contact_normal_force]) > (
            f.cfg["touchdown.weight_on_wheels"] * f.vehicle.params.values["mass.weight"]
        )
        hr = np.atleast_1d(f.OUT[0, OUT.I.h_over_r]) if k > 0 else np.full(1, np.nan)
        j = k - int(f.k0[0])  # in the row's chunk of spot motion
        u = ap.command(
            t, X, rel, f.spot_vel[:1].copy(), f.tilt[:1, j].copy(), f.yaw[:1, j].copy(), wow, hr
        )
        return controls_to_action(u, f.u_trim[:1], f.lo, f.hi)[0]


def fly_policy(policy, case=None, seed=0, **env_kwargs):
    """Fly one landing with ``policy`` (obs -> action, or a callable of the environment:
    ``policy(env)`` returns the obs -> action callable, as ReferenceAutopilot) in
    DeckLandingEnv(**env_kwargs) with ``case`` (a landing.LandingCase; None: drawn from
    ``seed``); the landing report (landing_report.TouchdownMonitor.report, with its
    inputs) and the return (sum of the rewards)."""
    kw = {"control_period": 0.01, "max_time": 60.0, **env_kwargs}
    env = DeckLandingEnv(**kw)
    obs, _ = env.reset(seed=seed, options={"case": case} if case is not None else None)
    act = policy(env) if isinstance(policy, type) else policy
    total = 0.0
    while True:
        obs, r, term, trunc, info = env.step(act(obs))
        total += r
        if term or trunc:
            return info["report"], total


def hover_return(policy, seed=0, **env_kwargs):
    """The return and the number of steps of one HoverEnv episode flown by ``policy``."""
    env = HoverEnv(**env_kwargs)
    obs, _ = env.reset(seed=seed)
    total, steps = 0.0, 0
    while True:
        obs, r, term, trunc, _ = env.step(policy(obs))
        total += r
        steps += 1
        if term or trunc:
            return total, steps
