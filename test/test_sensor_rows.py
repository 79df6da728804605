"""world.sensor_rows.SensorRows: N vehicles' sensors, each row on its own clock, measure bit
for bit what each row's own one-vehicle world.sensors.SensorSuite measures -- the same seeds
and noise scales (0 included), rows that start and restart at their own times, sampled at
their own control steps, the latest delivery of each sensor at each row's time."""

import numpy as np
import pytest

from shroudfan_sim.model.frames import quat_from_euler
from shroudfan_sim.model.slots import ENV, GROUND, OUT, STATE
from shroudfan_sim.world import sensors as sen
from shroudfan_sim.world.sensor_rows import SensorRows

MASS = 11.0


def _inputs(rng, n):
    """Plausible per-row inputs: a state near a low hover over a tilted deck, loads."""
    X = np.zeros((n, STATE.N))
    X[:, STATE.slice("position")] = rng.normal(0.0, 2.0, (n, 3)) + [0.0, 0.0, -1.5]
    X[:, STATE.slice("velocity")] = rng.normal(0.0, 1.0, (n, 3))
    for i in range(n):
        X[i, STATE.slice("quat")] = quat_from_euler(*rng.normal(0.0, 0.1, 3))
    X[:, STATE.slice("rates")] = rng.normal(0.0, 0.3, (n, 3))
    OUT_ = np.zeros((n, OUT.N))
    OUT_[:, OUT.slice("total_force")] = rng.normal([0.0, 0.0, -MASS * 9.8], 3.0, (n, 3))
    E = np.zeros((n, ENV.N))
    g = np.zeros((n, GROUND.N))
    g[:, GROUND.slice("point")] = rng.normal(0.0, 0.1, (n, 3))
    nrm = np.tile([0.0, 0.0, -1.0], (n, 1)) + rng.normal(0.0, 0.05, (n, 3))
    g[:, GROUND.slice("normal")] = nrm / np.linalg.norm(nrm, axis=1)[:, None]
    E[:, ENV.slice("ground")] = g
    spot = rng.normal(0.0, 0.5, (n, 3))
    quat = np.array([quat_from_euler(*rng.normal(0.0, 0.05, 3)) for _ in range(n)])
    return X, OUT_, E, spot, quat


def _flat(name, m):
    """A SensorSuite measurement (stamp, arrays...) as SensorRows keeps its values."""
    if name == "fix":
        return np.array([m[1][0], m[2][0], m[3][0]])
    return np.concatenate([np.asarray(a).reshape(-1) for a in m[1:]])


@pytest.mark.parametrize("period", [0.02, 0.0025])
def test_rows_measure_as_their_own_suites(period):
    values = sen.load_config(None)
    n = 5
    seeds = [3, 7, 7, 11, 0]
    scales = [1.0, 0.5, 1.0, 0.0, 2.0]
    start = [0, 3, 7, 1, 12]  # the global step at which each row starts
    restart = {2: 40, 0: 55}  # and starts again (a new episode, another seed)
    rows = SensorRows(values, n, MASS, period)
    suites = [None] * n
    k = np.zeros(n, dtype=np.int64)
    rng = np.random.default_rng(5)
    late = max(float(values[f"{s}.latency"]) for s in sen.SENSOR_NAMES)
    compared = dict.fromkeys(sen.SENSOR_NAMES, 0)
    for step in range(90):
        X, OUT_, E, spot, quat = _inputs(rng, n)
        first = []
        for i in range(n):
            if step == start[i] or step == restart.get(i):
                seed = seeds[i] + (100 if step == restart.get(i) else 0)
                rows.reset_row(i, seed, scales[i])
                suites[i] = sen.SensorSuite(values, n=1, seed=seed, noise=np.array([scales[i]]),
                                            mass=MASS)
                k[i] = 0
                first.append(i)
        live = np.array([i for i in range(n) if suites[i] is not None], dtype=np.int64)
        if not len(live):
            continue
        t = k[live] * period
        rows.sample(live, t, X[live], OUT_[live], E[live], spot[live], quat[live])
        when = t + np.where(np.isin(live, first), late, 0.0)
        got = rows.deliver(live, when)
        for j, i in enumerate(live):
            sl = slice(i, i + 1)
            suites[i].sample(t[j], X[sl], OUT_[sl], E[sl], spot[sl], quat[sl])
            want = suites[i].pop(when[j])
            for name in sen.SENSOR_NAMES:
                pos, stamps, vals = got[name]
                mine = np.flatnonzero(pos == j)
                if not want[name]:
                    assert not len(mine), (name, i, step)
                    continue
                assert len(mine) == 1, (name, i, step)
                m = want[name][-1]
                assert stamps[mine[0]] == m[0]
                assert np.array_equal(vals[mine[0]], _flat(name, m), equal_nan=True), (
                    name, i, step, vals[mine[0]], _flat(name, m))
                compared[name] += 1
        k[live] += 1
    assert all(v > 5 for v in compared.values()), compared


def test_a_row_without_noise_measures_the_truth():
    values = sen.load_config(None)
    rows = SensorRows(values, 2, MASS, 0.02)
    rows.reset_row(0, 1, 0.0)
    rows.reset_row(1, 1, 1.0)
    X, OUT_, E, spot, quat = (np.repeat(a[:1], 2, axis=0)  # (two rows alike)
                              for a in _inputs(np.random.default_rng(1), 2))
    rows.sample(np.arange(2), np.zeros(2), X, OUT_, E, spot, quat)
    got = rows.deliver(np.arange(2), np.full(2, 1.0))
    pos, _, v = got["imu"]
    assert list(pos) == [0, 1]
    assert np.array_equal(v[0, :3], OUT_[0, OUT.slice("total_force")] / MASS)
    assert not np.array_equal(v[0], v[1])  # the noisy twin
    with pytest.raises(ValueError, match="noise"):
        rows.reset_row(0, 1, -1.0)
