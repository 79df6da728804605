#!/usr/bin/env python3
"""Train a hover-hold policy with Stable-Baselines3's PPO on ShroudfanHover-v0 for a few
minutes and plot its learning curve (the optional extra: `pip install .[rl]`, pins in
requirements-rl.txt; docs/rl.md).

    python tools/train_hover.py [--minutes 4] [--envs 16] [--seed 0] [--observe state]
                                [--plot docs/rl_hover_learning.png] [--landing-report]

The N sub-environments are one rl.envs.HoverVectorEnv (one batch through the engine, not N
Python environments), handed to SB3 through a small VecEnv adapter (SAME_STEP autoreset:
SB3's own convention, the last observation in ``terminal_observation``).  Training stops at
the wall-clock budget.  Then the policy (deterministic) and two baselines, the zero action
(the open-loop trim, unstable) and uniform random actions, fly the same 10 seeded episodes
(rl.evaluate.hover_return); the plot shows the episode returns against env-steps with the
baselines.  --landing-report: the trained policy and the reference autopilot fly the
default landing case through rl.evaluate.fly_policy, the landing report of both.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from shroudfan_sim.rl import envs  # noqa: E402
from shroudfan_sim.rl.evaluate import ReferenceAutopilot, fly_policy, hover_return  # noqa: E402
from shroudfan_sim.scenarios import landing  # noqa: E402

try:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecEnv
except ImportError:  # pragma: no cover
    sys.exit("tools/train_hover.py needs the rl extra: pip install .[rl] (requirements-rl.txt)")


class BatchVecEnv(VecEnv):
    """SB3's VecEnv over a gymnasium VectorEnv of rl/ in SAME_STEP autoreset; it keeps the
    return and length of each finished episode (``episodes``: (env-steps so far, return,
    length))."""

    def __init__(self, venv):
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self.venv = venv
        self.ret = np.zeros(venv.num_envs)
        self.len = np.zeros(venv.num_envs, dtype=int)
        self.steps = 0
        self.episodes = []
        self._actions = None

    def reset(self):
        seed = self._seeds[0]
        obs, _ = self.venv.reset(seed=seed)
        self._reset_seeds()
        return obs

    def step_async(self, actions):
        self._actions = actions

    def step_wait(self):
        obs, rew, term, trunc, info = self.venv.step(self._actions)
        self.steps += self.num_envs
        self.ret += rew
        self.len += 1
        done = term | trunc
        infos = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(done):
            infos[i]["terminal_observation"] = info["final_obs"][i]
            infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
            infos[i]["episode"] = {"r": float(self.ret[i]), "l": int(self.len[i])}
            self.episodes.append((self.steps, float(self.ret[i]), int(self.len[i])))
            self.ret[i], self.len[i] = 0.0, 0
        return obs, rew.astype(np.float32), done, infos

    def close(self):
        self.venv.close()

    def get_attr(self, attr_name, indices=None):
        return [getattr(self.venv, attr_name)] * len(list(self._get_indices(indices)))

    def set_attr(self, attr_name, value, indices=None):
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name, *args, indices=None, **kwargs):
        return [getattr(self.venv, method_name)(*args, **kwargs)]

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * len(list(self._get_indices(indices)))


class WallClock(BaseCallback):
    """Stops the training once the budget (s) is spent."""

    def __init__(self, budget):
        super().__init__()
        self.budget, self.t0 = budget, time.perf_counter()

    def _on_step(self):
        return time.perf_counter() - self.t0 < self.budget


def evaluate(policy, observe, seeds):
    return [hover_return(policy, seed=s, observe=observe)[0] for s in seeds]


def plot(path, episodes, base, minutes, wall):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps, rets = np.array([e[0] for e in episodes]), np.array([e[1] for e in episodes])
    w = max(1, len(rets) // 40)
    smooth = np.convolve(rets, np.ones(w) / w, mode="valid")
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(steps, rets, ".", ms=2, alpha=0.3, color="tab:blue", label="episode return")
    ax.plot(steps[w - 1:], smooth, color="tab:blue", label=f"moving mean of {w}")
    for (name, vals), c in zip(base.items(), ("tab:green", "tab:red", "tab:gray")):
        ax.axhline(np.mean(vals), color=c, ls="--", label=f"{name}: {np.mean(vals):.0f}")
    ax.set_xlabel("env-steps (0.02 s each)")
    ax.set_ylabel("return (10 s episode, max ~500)")
    ax.set_title(f"PPO on ShroudfanHover-v0: {wall / 60:.1f} min on 2 shared cores")
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=4.0)
    ap.add_argument("--envs", type=int, default=16)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--observe", choices=("state", "sensors"), default="state")
    ap.add_argument("--plot", default="docs/rl_hover_learning.png")
    ap.add_argument("--landing-report", action="store_true")
    a = ap.parse_args(argv)
    torch.set_num_threads(1)  # the second core is the engine's
    venv = BatchVecEnv(envs.HoverVectorEnv(num_envs=a.envs, observe=a.observe,
                                           autoreset_mode="SameStep"))
    venv.seed(a.seed)
    model = PPO("MlpPolicy", venv, n_steps=128, batch_size=256, n_epochs=5, gamma=0.99,
                learning_rate=3e-4, seed=a.seed, verbose=0, device="cpu")
    t0 = time.perf_counter()
    model.learn(total_timesteps=10**9, callback=WallClock(60.0 * a.minutes))
    wall = time.perf_counter() - t0
    seeds = range(1000, 1010)

    def trained(obs):
        return model.predict(obs, deterministic=True)[0]

    rng = np.random.default_rng(0)
    base = {
        "trained (deterministic)": evaluate(trained, a.observe, seeds),
        "zero action (trim)": evaluate(lambda o: np.zeros(4), a.observe, seeds),
        "random actions": evaluate(lambda o: rng.uniform(-1, 1, 4), a.observe, seeds),
    }
    summary = {
        "wall_s": wall, "env_steps": venv.steps, "episodes": len(venv.episodes),
        "env_steps_per_s": venv.steps / wall,
        "first_100_mean_return": float(np.mean([e[1] for e in venv.episodes[:100]])),
        "last_100_mean_return": float(np.mean([e[1] for e in venv.episodes[-100:]])),
        **{f"eval {k}": float(np.mean(v)) for k, v in base.items()},
    }
    if a.plot:
        plot(a.plot, venv.episodes, base, a.minutes, wall)
        summary["plot"] = a.plot
    if a.landing_report:
        case = landing.LandingCase(sea_state=4, wod_speed=10.0, wod_direction=0.0, seed=0)
        mine, _ = fly_policy(trained, case, observe=a.observe)
        ref, _ = fly_policy(ReferenceAutopilot, case)
        summary["landing trained"] = {"passed": mine["passed"], "failed": mine["failed"]}
        summary["landing reference"] = {"passed": ref["passed"], "failed": ref["failed"]}
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
