"""Gymnasium environments over rl/tasks.py: ``HoverEnv`` / ``DeckLandingEnv`` (gymnasium.Env,
one vehicle) and ``HoverVectorEnv`` / ``DeckLandingVectorEnv`` (gymnasium.vector.VectorEnv:
N vehicles stepped at once, one vectorised engine call per integration step, not N Python
environments).  A single environment is the batch of one.

Seeding (as gymnasium.vector.SyncVectorEnv over N single environments): ``reset(seed=s)`` of
a single env seeds its Generator with gymnasium.utils.seeding.np_random(s); the vector env's
``reset(seed=s)`` seeds sub-environment i with s + i, ``reset(seed=[s0, s1, ...])`` with s_i;
every episode's world (ship, wind, sensor noise, start) is drawn from the sub-environment's
Generator, so a vector env of N seeds flies the episodes of N single envs with those seeds.

Autoreset (gymnasium.vector.AutoresetMode, Gymnasium 1.x): NEXT_STEP by default -- the step
after a sub-environment's termination or truncation resets it (its action ignored, reward
0, terminated and truncated False, its reset observation); SAME_STEP -- reset in the same
step, the last observation and info in ``final_obs`` / ``final_info``; DISABLED -- the caller
resets with ``reset(options={"reset_mask": mask})``.  The vector env's ``metadata
["autoreset_mode"]`` says which.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .tasks import HoverFlight, LandingFlight


def _spaces(flight):
    obs = spaces.Box(*flight.bounds, (flight.obs_n,), np.float32)
    act = spaces.Box(-1.0, 1.0, (4,), np.float32)
    return obs, act


class ShroudfanEnv(gym.Env):
    """One vehicle of a task (the batch of one)."""

    metadata = {"render_modes": []}
    flight_type = None

    def __init__(self, **kwargs):
        self.flight = self.flight_type(1, parallel=False, **kwargs)
        self.observation_space, self.action_space = _spaces(self.flight)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.flight.seed_row(0, rng=self.np_random)
        return self.flight.reset_rows([0], options)[0], {}

    def step(self, action):
        obs, rew, term, trunc, infos = self.flight.step_rows([0], np.asarray(action)[None])
        return obs[0], float(rew[0]), bool(term[0]), bool(trunc[0]), infos[0] or {}


class ShroudfanVectorEnv(VectorEnv):
    """N vehicles of a task in one batch."""

    flight_type = None

    def __init__(self, num_envs=1, autoreset_mode=AutoresetMode.NEXT_STEP, **kwargs):
        self.num_envs = int(num_envs)
        self.flight = self.flight_type(self.num_envs, **kwargs)
        self.single_observation_space, self.single_action_space = _spaces(self.flight)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.autoreset_mode = AutoresetMode(autoreset_mode)
        self.metadata = {"autoreset_mode": self.autoreset_mode, "render_modes": []}
        self._obs = np.zeros((self.num_envs, self.flight.obs_n), np.float32)
        self._autoreset = np.zeros(self.num_envs, dtype=bool)

    def reset(self, *, seed=None, options=None):
        n = self.num_envs
        if seed is None:
            seed = [None] * n
        elif isinstance(seed, (int, np.integer)):
            seed = [int(seed) + i for i in range(n)]
        if len(seed) != n:
            raise ValueError(f"{len(seed)} seeds for {n} sub-environments")
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is not None:
            mask = np.asarray(mask)
            if mask.shape != (n,) or mask.dtype != np.bool_ or not mask.any():
                raise ValueError("options['reset_mask']: a bool array (num_envs,), any True")
            rows = np.flatnonzero(mask)
        else:
            rows = np.arange(n)
        for i in rows:
            self.flight.seed_row(int(i), seed[i])
        self._obs[rows] = self.flight.reset_rows(rows, options)
        self._autoreset[rows] = False
        return self._obs.copy(), {}

    def step(self, actions):
        n = self.num_envs
        actions = np.asarray(actions).reshape(n, 4)
        rew = np.zeros(n)
        term = np.zeros(n, dtype=bool)
        trunc = np.zeros(n, dtype=bool)
        infos = {}
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            resetting = self._autoreset.copy()
        else:
            if self.autoreset_mode == AutoresetMode.DISABLED and self._autoreset.any():
                raise RuntimeError("autoreset disabled: reset the ended sub-environments first")
            resetting = np.zeros(n, dtype=bool)
        live = np.flatnonzero(~resetting)
        row_info = {}  # the rows whose step has an info
        if live.size:
            obs, r, te, tr, info = self.flight.step_rows(live, actions[live])
            self._obs[live], rew[live], term[live], trunc[live] = obs, r, te, tr
            row_info = {int(live[j]): x for j, x in enumerate(info) if x}
        ended = term | trunc
        same = self.autoreset_mode == AutoresetMode.SAME_STEP
        told = set(row_info) | (set(live[ended[live]].tolist()) if same else set())
        for i in sorted(told):  # (in row order, as a loop over the live rows adds them)
            if same and ended[i]:  # (SyncVectorEnv: the step's info in final_info only)
                final = {"final_obs": self._obs[i].copy(), "final_info": row_info.get(i) or {}}
                infos = self._add_info(infos, final, i)
            else:
                infos = self._add_info(infos, row_info[i], i)
        rows = np.flatnonzero(resetting | (ended if same else False))
        if rows.size:
            self._obs[rows] = self.flight.reset_rows(rows)
        self._autoreset = np.zeros(n, dtype=bool) if same else ended
        return self._obs.copy(), rew, term, trunc, infos


class HoverEnv(ShroudfanEnv):
    flight_type = HoverFlight


class DeckLandingEnv(ShroudfanEnv):
    flight_type = LandingFlight


class HoverVectorEnv(ShroudfanVectorEnv):
    flight_type = HoverFlight


class DeckLandingVectorEnv(ShroudfanVectorEnv):
    flight_type = LandingFlight
