"""tools/tune_vehicle.py's whole-set fit: its parameter mapping and search
steps on the real vehicle file (the search itself, a few minutes on a cluster, is a tool
run, not a test)."""

import importlib.util
import os

import numpy as np
import pytest

from shroudfan_sim.model import params as prm

ROOT = os.path.join(os.path.dirname(__file__), "..")


@pytest.fixture(scope="module")
def tune():
    spec = importlib.util.spec_from_file_location(
        "tune_vehicle", os.path.join(ROOT, "tools", "tune_vehicle.py")
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_whole_set_point_maps_back_to_the_files_values(tune):
    p = prm.load()
    x = tune.whole_start(p)
    assert list(x) == [k for k, _, _ in tune.WHOLE]
    ov = tune.whole_overrides(x)
    assert set(ov) == {k for k in x if k != "ground_pitch_stiffness"} | {"hull.ground.R"}
    for k, v in ov.items():
        assert np.allclose(np.asarray(p.values[k], dtype=float), np.asarray(v)), k
    # every name is a key of the vehicle file: the overrides load (a wrong name raises)
    q = p.with_overrides({**ov, "hull.M1": 2.0 * x["hull.M1"]})
    assert q.values["hull.M1"] == pytest.approx(2.0 * x["hull.M1"])


def test_neighbours_stay_in_bounds_and_move_one_parameter(tune):
    x = tune.whole_start(prm.load())
    x["hull.X2"] = -0.35  # at its lower bound: no step beyond it
    steps = [s for _, s, _ in tune.WHOLE]
    nb = tune._neighbours(x, steps)
    bounds = {k: b for k, _, b in tune.WHOLE}
    assert ("hull.X2", +1) not in [(k, s) for k, s, _ in nb]  # x * 1.25 is below -0.35
    assert len(nb) == 2 * len(tune.WHOLE) - 1
    for k, _, y in nb:
        lo, hi = bounds[k]
        assert lo <= y[k] <= hi and y[k] != x[k]
        assert [n for n in x if y[n] != x[n]] == [k]


def test_tradeoff_rows_name_what_each_move_gains_and_loses(tune):
    x = {"hull.M1": 1.0}
    best = (["a", "b"], {"a": "ra", "b": "rb", "c": "rc"}, 0.5)
    last = [
        (
            "hull.M1",
            +1,
            {"hull.M1": 1.25},
            (["a", "c"], {"a": "ra", "b": "lost b", "c": "got c"}, 0.4),
        )
    ]
    rows = tune.tradeoff_lines(x, best, last)
    assert rows[2].startswith("| hull.M1 + | 1.25 (from 1) | 2 ")
    assert "`c` (got c)" in rows[2] and "`b` (lost b)" in rows[2]
    assert tune._score(last[0][3]) > tune._score(best)  # as many hold, smaller residual


def test_conflicts_name_the_best_point_holding_each_departing_entry(tune):
    x = {"hull.M1": 1.0, "hull.M2": 2.0}
    reasons = {"a": "ra", "b": "rb", "c": "rc", "d": "rd"}
    best = (["a", "b"], reasons, 0.1)
    history = [
        (x, best),
        ({"hull.M1": 1.5, "hull.M2": 2.0}, (["a", "c"], reasons, 0.2)),
        ({"hull.M1": 1.0, "hull.M2": 3.0}, (["c"], reasons, 0.0)),
    ]
    rows = tune.conflict_lines(x, best, history)
    by = {r.split("`")[1]: r for r in rows[2:]}
    assert set(by) == {"c", "d"}  # the entries departing at the point
    # c: held at two points, the one holding more entries is named, and what it loses (b)
    assert "| 2 | hull.M1 1 -> 1.5 | `b` (rb) |" in by["c"]
    assert "none of the 3 points" in by["d"]
