"""rl/: the Gymnasium environments over the batch engine.  Gymnasium's own checker on the
single environments, the vector environments against gymnasium.vector.SyncVectorEnv of N
single ones (Gymnasium's reference of the vector API: spaces, seeding, autoreset) bit for
bit, the hover trim held by a zero action, a landing judged by the landing report (the
reference autopilot flown through the environment lands as landing.fly lands it)."""

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env, data_equivalence
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from gymnasium.vector.utils import batch_space

import shroudfan_sim.rl as rl
from shroudfan_sim.rl import envs
from shroudfan_sim.rl.evaluate import ReferenceAutopilot, fly_policy
from shroudfan_sim.rl.flight import action_to_controls, controls_to_action
from shroudfan_sim.scenarios import landing

# short episodes, so that a few dozen steps see terminations, truncations and autoresets
SHORT = {
    rl.HOVER_ID: dict(max_time=0.3, perturbation=3.0),
    rl.LANDING_ID: dict(max_time=0.2, control_period=0.05, sea_states=(3, 5)),
}


def _checked(env_id, **kw):
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        env = gym.make(env_id, **kw)
        check_env(env.unwrapped, skip_render_check=True)
    return [str(w.message) for w in got]


@pytest.mark.parametrize("observe", ["sensors", "state"])
@pytest.mark.parametrize("env_id", [rl.HOVER_ID, rl.LANDING_ID])
def test_gymnasium_check_env_passes(env_id, observe):
    # gymnasium.make(id) then check_env on it (unwrapped: make's own checker wrappers off)
    msgs = _checked(env_id, observe=observe, **SHORT[env_id])
    # check_env raises on a failed check and warns on a doubtful one: none may be ours
    ours = [m for m in msgs if "render" not in m.lower()]
    assert not ours, ours


def test_check_env_fails_on_a_broken_env():
    # the checker is live: an environment whose reset ignores its seed is refused
    class Unseeded(envs.HoverEnv):
        def reset(self, *, seed=None, options=None):
            return super().reset(seed=None, options=options)

    with pytest.raises(AssertionError):
        check_env(Unseeded(**SHORT[rl.HOVER_ID]), skip_render_check=True)


@pytest.mark.parametrize("env_id", [rl.HOVER_ID, rl.LANDING_ID])
def test_make_vec_uses_the_batch_engine(env_id):
    vec = gym.make_vec(env_id, num_envs=3, **SHORT[env_id])
    assert isinstance(vec.unwrapped, envs.ShroudfanVectorEnv)
    assert vec.unwrapped.flight.n == 3  # one batch of three rows, not three environments
    assert vec.observation_space == batch_space(vec.single_observation_space, 3)
    assert vec.action_space == batch_space(vec.single_action_space, 3)
    assert vec.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, _ = vec.reset(seed=5)
    assert vec.observation_space.contains(obs)


def _same(a, b):
    """data_equivalence(exact=True) with NaN equal to NaN."""
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray):
        if a.shape != b.shape or a.dtype != b.dtype:
            return False
        if a.dtype == object:
            return all(_same(x, y) for x, y in zip(a, b))
        return np.array_equal(a, b, equal_nan=a.dtype.kind in "fc")
    return a == b or (a != a and b != b)


def _episodes(vec, steps, seed):
    """(obs, rewards, terminations, truncations, infos) of ``steps`` steps of random actions."""
    vec.action_space.seed(seed)
    out = [vec.reset(seed=[seed + 10 * i for i in range(vec.num_envs)])]
    for _ in range(steps):
        out.append(vec.step(vec.action_space.sample()))
    return out


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize("env_id", [rl.HOVER_ID, rl.LANDING_ID])
def test_vector_env_flies_the_episodes_of_single_envs(env_id, mode):
    n, steps = 3, 40 if env_id == rl.HOVER_ID else 11
    kw = SHORT[env_id]
    single = envs.HoverEnv if env_id == rl.HOVER_ID else envs.DeckLandingEnv
    ref = SyncVectorEnv([lambda: single(**kw) for _ in range(n)], autoreset_mode=mode)
    vec = gym.make_vec(env_id, num_envs=n, autoreset_mode=mode, **kw)
    a, b = _episodes(ref, steps, 7), _episodes(vec, steps, 7)
    ended = 0
    for k, (x, y) in enumerate(zip(a, b)):
        # observations, rewards, terminations, truncations bit for bit (Gymnasium's
        # data_equivalence); the infos too (the landing reports, the final observations of
        # SAME_STEP), NaN being equal to NaN (a report's figures before a touchdown)
        assert data_equivalence(x[:-1], y[:-1], exact=True), f"step {k}"
        assert _same(x[-1], y[-1]), f"step {k}"
        if k:
            ended += int(np.sum(x[2] | x[3]))
    assert ended >= 2  # autoresets happened within the run


def test_vector_seeding_and_partial_reset():
    vec = gym.make_vec(rl.HOVER_ID, num_envs=4, **SHORT[rl.HOVER_ID])
    o1, _ = vec.reset(seed=3)
    o2, _ = vec.reset(seed=3)
    assert data_equivalence(o1, o2, exact=True)
    o3, _ = vec.reset(seed=[3, 4, 5, 6])  # int seed s gives s + i, as SyncVectorEnv
    assert data_equivalence(o1, o3, exact=True)
    single = envs.HoverEnv(**SHORT[rl.HOVER_ID])
    for i in range(4):  # each row is the single env of its seed
        assert data_equivalence(single.reset(seed=3 + i)[0], o1[i], exact=True)
    X = vec.unwrapped.flight.X.copy()
    o4, _ = vec.reset(seed=[9, 9, 9, 9], options={"reset_mask": np.array([0, 1, 0, 0], bool)})
    after = vec.unwrapped.flight.X
    assert np.array_equal(after[[0, 2, 3]], X[[0, 2, 3]]) and not np.array_equal(after[1], X[1])
    assert not np.array_equal(o4[1], o1[1]) and np.array_equal(o4[0], o1[0])


def test_actions_map_the_limits_about_the_trim():
    lo, hi = np.array([-1.0, -2.0, 0.0, -1.0]), np.array([1.0, 2.0, 1.0, 1.0])
    trim = np.array([[0.5, 0.0, 0.2, -0.5]])
    assert np.array_equal(action_to_controls(np.zeros((1, 4)), trim, lo, hi), trim)
    assert np.array_equal(action_to_controls(np.ones((1, 4)), trim, lo, hi)[0], hi)
    assert np.array_equal(action_to_controls(-np.ones((1, 4)), trim, lo, hi)[0], lo)
    a = np.array([[0.25, -0.5, 0.75, -1.0]])
    back = controls_to_action(action_to_controls(a, trim, lo, hi), trim, lo, hi)
    assert np.allclose(back, a, rtol=0, atol=1e-15)


def test_zero_action_holds_the_hover_trim_in_ground_effect():
    env = envs.HoverEnv(perturbation=0.0, observe="state", max_time=2.0)
    env.reset(seed=0)
    f = env.unwrapped.flight
    x0 = f.X[0].copy()
    total = 0.0
    for _ in range(50):  # 1 s: the trim is unstable with a ~7 s period, not within 1 s
        obs, r, term, trunc, _ = env.step(np.zeros(4, np.float32))
        total += r
        assert not term
    dx = f.X[0, 0:3] - x0[0:3]
    assert np.max(np.abs(dx)) < 0.01, dx  # within 1 cm of the trim point
    assert abs(obs[13] - 1.0) < 0.02  # h/R still 1 (OUT.h_over_r)
    assert total > 0.99 * 50  # reward ~ ALIVE per step
    # and the action is what moves it: full collective climbs, flat pitch drops to the
    # ground (a termination with the crash penalty)
    env.reset(seed=0)
    for _ in range(25):
        env.step(np.array([0, 0, 1, 0], np.float32))
    assert f.X[0, 2] < x0[2] - 0.3
    env.reset(seed=0)
    for k in range(100):
        _, r, term, _, _ = env.step(np.array([0, 0, -1, 0], np.float32))
        if term:
            break
    assert term and r < envs.HoverFlight.CRASH + 1.0 and k < 50


def test_a_landing_judged_as_the_landing_report_judges_it():
    # the reference autopilot flown through the environment lands as landing.fly lands it:
    # the same world (ship, wind, sensor noise, start), the same monitor, the same report
    case = landing.LandingCase(sea_state=3, wod_speed=5.0, wod_direction=20.0, seed=11,
                               start_offset=(6.0, 1.0, 3.5))
    want = landing.fly(case, record=False).report
    got, ret = fly_policy(ReferenceAutopilot, case)
    assert got["inputs"] == want["inputs"]
    assert got["passed"] and want["passed"] and got["failed"] == want["failed"] == []
    for key, value in want["figures"].items():
        if isinstance(value, float) and math.isfinite(value):
            assert got["figures"][key] == pytest.approx(value, rel=1e-3, abs=1e-4), key
        else:
            assert _same(got["figures"][key], value), key
    assert ret > envs.LandingFlight.PASS  # the terminal bonus of a passed landing
    # a drop from the low hover onto the deck with the collective at its lower limit is
    # judged a failed landing (sink rate beyond 14 CFR 27.725's limit) and ends the episode
    drop = landing.LandingCase(sea_state=0, wod_speed=0.0, seed=1, start_offset=(0.0, 0.0, 1.5),
                               turbulence="none", airwake="none")
    rep, ret = fly_policy(lambda obs: np.array([0.0, 0.0, -1.0, 0.0]), drop, max_time=5.0)
    assert not rep["passed"] and "sink_rate" in rep["failed"] and rep["figures"]["touchdown"]
    assert rep["figures"]["sink_rate_mps"] > rep["limits"]["sink_rate"]
    assert ret < envs.LandingFlight.FAIL + 50.0


def test_the_parallel_kernel_flies_the_same_episodes():
    # N >= 64 spreads the rows over the cores (dynamics.step_batch_parallel): the same
    # episodes as the serial kernel of a single env, bit for bit
    kw = dict(SHORT[rl.HOVER_ID], observe="state")
    a = envs.HoverVectorEnv(num_envs=3, parallel=True, **kw)
    b = envs.HoverVectorEnv(num_envs=3, parallel=False, **kw)
    assert a.flight.engine.parallel and not b.flight.engine.parallel
    for x, y in zip(_episodes(a, 20, 3), _episodes(b, 20, 3)):
        assert data_equivalence(x[:-1], y[:-1], exact=True)


def test_rows_reset_at_their_own_times_fly_their_single_envs():
    # rows reset together (several in one call) and apart (reset_mask), so that their spot
    # motion chunks (LandingFlight.CHUNK control steps each, here 6) fall due at different
    # steps and together: each row bit for bit the single env of its seed, stepped the same
    class Chunked(envs.LandingFlight):
        CHUNK = 6  # (open loop the episodes last 30-60 steps: chunks of 6 fall due often)

    class Vec(envs.DeckLandingVectorEnv):
        flight_type = Chunked

    class One(envs.DeckLandingEnv):
        flight_type = Chunked

    kw = dict(max_time=30.0, control_period=0.05, sea_states=(3, 5))
    n, steps = 3, 40
    vec = Vec(num_envs=n, **kw)
    singles = [One(**kw) for _ in range(n)]
    seeds = [11, 12, 13]
    vec.reset(seed=seeds)
    obs = [s.reset(seed=seeds[i])[0] for i, s in enumerate(singles)]
    later = {3: [1], 10: [0, 2]}  # step -> rows reset then (new seeds): 7 steps apart, a
    # chunk (CHUNK + 1 steps) apart, so that rows of different episode steps fall due together
    rng = np.random.default_rng(0)
    refresh = []  # (step, row) of each chunk computed after a row's first
    ended = np.zeros(n, bool)
    for k in range(steps):
        if k in later:
            mask = np.zeros(n, bool)
            mask[later[k]] = True
            ended[later[k]] = False
            new = [100 + 10 * k + i for i in range(n)]
            o, _ = vec.reset(seed=new, options={"reset_mask": mask})
            for i in later[k]:
                obs[i] = singles[i].reset(seed=new[i])[0]
                assert np.array_equal(o[i], obs[i]), (k, i)
        a = rng.uniform(-0.01, 0.01, (n, 4)).astype(np.float32)
        k0_before = vec.flight.k0.copy()
        o, r, te, tr, _ = vec.step(a)
        for i, s in enumerate(singles):
            if ended[i]:  # NEXT_STEP: the vector env resets the row (its own Generator on)
                oi, ri, tei, tri = s.reset()[0], 0.0, False, False
            else:
                oi, ri, tei, tri, _ = s.step(a[i])
            same = np.array_equal(o[i], oi) and r[i] == ri
            assert same and te[i] == tei and tr[i] == tri, (k, i)
        ended = te | tr
        for i in np.flatnonzero(vec.flight.k0 != k0_before):
            if vec.flight.k0[i] > 0:
                refresh.append((k, int(i)))
    # chunks fell due at different steps, and for more than one row at some step
    steps_of = [k for k, _ in refresh]
    assert len(set(steps_of)) >= 3 and len(steps_of) > len(set(steps_of)), refresh
