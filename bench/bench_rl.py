#!/usr/bin/env python3
"""Throughput of rl/'s vector environments: env-steps per second (one env-step = one
sub-environment advanced by one control period).  Prints figures; asserts nothing.

    python bench/bench_rl.py [--sizes 1,64,1024] [--seconds 10] [--task landing|hover]
                             [--observe sensors|state] [--control-period 0.02]
                             [--actions random|zero] [--profile N]

The landing task's world is on: ShroudfanDeckLanding-v0's defaults (sea state 4, wind over
the deck 10 m/s from ahead with Dryden turbulence and the hangar's air-wake, the campaign's
dispersions, the sensor models), a control period of 0.02 s = 8 integration steps of
400 Hz RK4.  Actions: uniform random in [-1, 1] (gymnasium's action_space.sample), so the
sub-environments end and autoreset at their own times and the reset cost is in the figure.

Figures per N: the time of the first reset (every sub-environment builds its ship, wind,
sensors and start), then env-steps/s over about --seconds of stepping, measured by
gymnasium.utils.performance.benchmark_vector_step (which counts the NEXT_STEP autoreset
steps as no env-steps).  ``--actions zero``: the zero action (each row's trim, open loop)
instead, so that the episodes last seconds, not a fraction of one, and the figure is the
stepping's more than the resets' (the same counting).  --profile N: a cProfile of N
sub-environments' steps by function.  --split N: N sub-environments stepped for --seconds
with the compiled RK4 (dynamics.step_batch_parallel) timed apart: its microseconds per
env-step and the rest's.  --kernel N: the kernel alone on the rows of N sub-environments
after 30 steps of the actions (8 RK4 steps of each, fresh copies, best of 3): its
vehicle-steps/s and the share of rows with blade sections past alpha_lin (the post-stall
solve: rotors.solve_regime_newton).
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
from gymnasium.utils.performance import benchmark_vector_step  # noqa: E402

import shroudfan_sim.rl as rl  # noqa: E402
from shroudfan_sim.model import dynamics  # noqa: E402
from shroudfan_sim.model.params import PI  # noqa: E402
from shroudfan_sim.model.slots import OUT  # noqa: E402


def make(task, n, observe, period):
    env_id = rl.LANDING_ID if task == "landing" else rl.HOVER_ID
    return gym.make_vec(env_id, num_envs=n, observe=observe, control_period=period)


def throughput(task, n, seconds, observe, period, actions="random"):
    vec = make(task, n, observe, period)
    t0 = time.perf_counter()
    vec.reset(seed=0)
    t_reset = time.perf_counter() - t0
    if actions == "zero":
        rate = zero_action_steps(vec, seconds)
    else:
        rate = benchmark_vector_step(vec, target_duration=seconds, seed=0)
    vec.close()
    return t_reset, rate


def zero_action_steps(vec, seconds):
    """benchmark_vector_step's count (NEXT_STEP autoreset steps are no env-steps) with the
    zero action."""
    zero = np.zeros(vec.action_space.shape, dtype=np.float32)
    vec.step(zero)
    steps, done = 0, np.zeros(vec.num_envs, dtype=bool)
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        _, _, term, trunc, _ = vec.step(zero)
        steps += vec.num_envs - int(np.count_nonzero(done))
        done = term | trunc
    return steps / (time.perf_counter() - start)


def profile(task, n, observe, period, steps=20):
    vec = make(task, n, observe, period)
    vec.reset(seed=0)
    vec.action_space.seed(0)
    vec.step(vec.action_space.sample())
    prof = cProfile.Profile()
    prof.enable()
    t0 = time.perf_counter()
    for _ in range(steps):
        vec.step(vec.action_space.sample())
    wall = time.perf_counter() - t0
    prof.disable()
    s = io.StringIO()
    pstats.Stats(prof, stream=s).sort_stats("tottime").print_stats(25)
    print(f"profile: {steps} steps of N = {n}: {wall:.2f} s, {steps * n / wall:,.0f} "
          "env-steps/s under the profiler")
    print(s.getvalue())


def _actions(vec, actions):
    a = vec.action_space.sample()
    return np.zeros_like(a) if actions == "zero" else a


def split(task, n, seconds, observe, period, actions):
    """Microseconds per env-step in the compiled RK4 and in the rest (module notes)."""
    spent = [0.0]
    kernel = dynamics.step_batch_parallel

    def timed(*args):
        t0 = time.perf_counter()
        kernel(*args)
        spent[0] += time.perf_counter() - t0

    vec = make(task, n, observe, period)
    vec.reset(seed=0)
    vec.action_space.seed(0)
    for _ in range(5):
        vec.step(_actions(vec, actions))
    dynamics.step_batch_parallel = timed  # (engine looks it up at each call)
    try:
        steps, done = 0, np.zeros(n, dtype=bool)
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            _, _, term, trunc, _ = vec.step(_actions(vec, actions))
            steps += n - int(np.count_nonzero(done))  # (benchmark_vector_step's counting)
            done = term | trunc
        wall = time.perf_counter() - t0
    finally:
        dynamics.step_batch_parallel = kernel
    print(f"split, N = {n}: {steps / wall:,.0f} env-steps/s; the compiled RK4 "
          f"{spent[0] / steps * 1e6:.1f} us per env-step ({spent[0] / wall:.0%} of the wall "
          f"time), the rest {(wall - spent[0]) / steps * 1e6:.1f} us")


def kernel_on_task_rows(task, n, observe, period, actions):
    """The kernel's vehicle-steps/s on the rows of the running task (module notes)."""
    vec = make(task, n, observe, period)
    vec.reset(seed=0)
    vec.action_space.seed(0)
    for _ in range(30):
        vec.step(_actions(vec, actions))
    f = vec.unwrapped.flight
    P = f.vehicle.P
    stalled = float(np.mean(f.OUT[:, OUT.I.rot_max_aoa] > P[PI.a_lin]))
    best = np.inf
    for _ in range(3):
        X, E, out = f.X.copy(), f.E.copy(), f.OUT.copy()
        t0 = time.perf_counter()
        dynamics.step_batch_parallel(X, f.U.copy(), E, P, f.engine.dt, f.sub, out,
                                     dynamics.parallel_blocks(n))
        best = min(best, time.perf_counter() - t0)
    print(f"kernel on the task's rows, N = {n}, actions {actions}: "
          f"{n * f.sub / best:,.0f} vehicle-steps/s, {stalled:.0%} of the rows with stalled "
          f"blade sections: at most {n / best:,.0f} env-steps/s from the physics")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="1,64,1024")
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--task", choices=("landing", "hover"), default="landing")
    ap.add_argument("--observe", choices=("sensors", "state"), default="sensors")
    ap.add_argument("--control-period", type=float, default=0.02)
    ap.add_argument("--actions", choices=("random", "zero"), default="random")
    ap.add_argument("--profile", type=int, default=0)
    ap.add_argument("--split", type=int, default=0)
    ap.add_argument("--kernel", type=int, default=0)
    a = ap.parse_args(argv)
    print(f"task {a.task}, observe {a.observe}, control period {a.control_period:g} s, "
          f"actions {a.actions}, {os.cpu_count()} cores (load average "
          + " ".join(f"{v:.2f}" for v in os.getloadavg()) + ")")
    print(f"{'N':>6} {'first reset s':>14} {'env-steps/s':>12}")
    for n in (int(x) for x in a.sizes.split(",") if x):
        t_reset, rate = throughput(a.task, n, a.seconds, a.observe, a.control_period, a.actions)
        print(f"{n:>6} {t_reset:>14.2f} {rate:>12,.0f}", flush=True)
    if a.profile:
        profile(a.task, a.profile, a.observe, a.control_period)
    if a.split:
        split(a.task, a.split, a.seconds, a.observe, a.control_period, a.actions)
    if a.kernel:
        kernel_on_task_rows(a.task, a.kernel, a.observe, a.control_period, a.actions)


if __name__ == "__main__":
    main()
