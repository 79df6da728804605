"""sim.engine: the one stepper of SimCore, landing.fly_batch and demo.fly.  The same case
flown by each caller's use of it gives the same states bit for bit; each caller reaches the
compiled kernel through it alone, with rate-limited and clamped actuators, and a divergence
is detected and its non-finite state put back."""

import sys

import numpy as np
import pytest

from shroudfan_sim.model import dynamics
from shroudfan_sim.model.params import CONTROL_NAMES
from shroudfan_sim.scenarios import demo, landing
from shroudfan_sim.sim.engine import Engine, FlightDeck
from shroudfan_sim.sim.simcore import InitialCondition, SimCore

STEPS = 120  # 0.3 s at 400 Hz: the actuators move for 0.05 s of it


def _hover(vehicle):
    return SimCore(vehicle, initial=InitialCondition(h_over_r=4.0), command_timeout=0.0)


def _command(c):
    """A step of every control from the trim (collective 0.05 rad: 20 steps at 1 rad/s)."""
    return c.u_trim + np.array([0.02, -0.03, 0.05, 0.01])


def test_the_same_case_through_the_three_callers_is_the_same_bit_for_bit(vehicle):
    c = _hover(vehicle)
    X0, U0, E0 = c.X.copy(), c.U.copy(), c.E.copy()
    cmd = _command(c)
    # SimCore (N = 1): rate-limited single steps, then the compiled multi-step calls
    assert c.set_controls(list(CONTROL_NAMES), cmd) == []
    assert c.step(STEPS) == STEPS
    # fly_batch's use: N identical rows, one step per call
    n = 3
    engine = Engine(vehicle, c.dt, c.P)
    X, U, E = np.tile(X0, (n, 1)), np.tile(U0, (n, 1)), np.tile(E0, (n, 1))
    OUT, U_cmd = np.zeros((n, dynamics.NOUT)), np.tile(cmd, (n, 1))
    # demo.fly's use: N = 1, one step per call
    x, u, e, out = X0.copy(), U0[None].copy(), E0.copy(), np.zeros((1, dynamics.NOUT))
    for _ in range(STEPS):
        engine.step(X, U, U_cmd, E, OUT, 1)
        engine.step(x, u, cmd[None], e, out, 1)
    for i in range(n):
        assert np.array_equal(X[i], c.X[0]) and np.array_equal(U[i], c.U)
        assert np.array_equal(OUT[i], c.OUT[0])
    assert np.array_equal(x, c.X) and np.array_equal(out, c.OUT)
    assert not np.array_equal(c.X, X0)  # (it moved)


class _Spy:
    """dynamics.step_batch wrapped: who called it, with which actuator positions, how many
    steps; optionally a NaN put into row 0's state after call ``poison``."""

    def __init__(self, monkeypatch, poison=None):
        self.kernel = dynamics.step_batch
        self.calls = []
        self.poison = poison
        monkeypatch.setattr(dynamics, "step_batch", self)

    def __call__(self, X, U, E, P, dt, nsteps, OUT):
        self.calls.append((sys._getframe(1).f_globals["__name__"], U.copy(), nsteps, len(X)))
        self.kernel(X, U, E, P, dt, nsteps, OUT)
        if len(self.calls) == self.poison:
            X[0, 0] = np.nan

    def check(self, vehicle, dt, steps=None):
        """Every call from the engine; the actuators rate-limited and within their limits
        (and the rate limit reached once at least); the steps taken."""
        assert {who for who, *_ in self.calls} == {"shroudfan_sim.sim.engine"}
        lim = vehicle.params.control_limits
        rate = np.asarray(vehicle.params.values["controls.rate_limit"]) * dt
        prev, at_limit = None, False
        for _, U, _, _ in self.calls:
            assert np.all(U >= lim[:, 0]) and np.all(U <= lim[:, 1])
            if prev is not None and prev.shape == U.shape:
                du = np.abs(U - prev)
                assert np.all(du <= rate * (1 + 1e-9)), du
                at_limit |= bool(np.any(du >= rate * (1 - 1e-9)))
            prev = U
        assert at_limit
        if steps is not None:
            assert sum(k * n for _, _, k, n in self.calls) == steps


def _beyond(cmd, k, period=3):
    """Commands far beyond the control limits, alternating every ``period`` commands."""
    return np.asarray(cmd) + (1.0 if (k // period) % 2 == 0 else -1.0)


def test_simcore_steps_through_the_engine(vehicle, monkeypatch):
    c = _hover(vehicle)
    spy = _Spy(monkeypatch)
    c.set_controls(["collective"], [1.0])  # clamped to its limit
    c.step(40)
    c.set_controls(["collective"], [-1.0])
    c.step(40)
    spy.check(vehicle, c.dt, steps=80)


def test_demo_steps_through_the_engine(vehicle, params, monkeypatch):
    real = demo.HoverLQR

    class Wild(real):
        k = 0

        def command(self, *a, **kw):
            Wild.k += 1
            return _beyond(super().command(*a, **kw), Wild.k)

    monkeypatch.setattr(demo, "HoverLQR", Wild)
    spy = _Spy(monkeypatch)
    f = demo.fly(params, duration=0.5, real_time_factor=0.0, out=lambda s: None)
    assert f.exit_code == 0
    spy.check(vehicle, 1 / 400.0, steps=200)


def _short(duration=0.3):
    cfg = dict(landing.load_config())
    cfg["scenario.duration"] = duration
    return cfg


CASES = [landing.LandingCase(seed=0), landing.LandingCase(sea_state=3, seed=1)]


def test_fly_batch_steps_through_the_engine(vehicle, monkeypatch):
    real = landing.DeckLandingAutopilot.command
    calls = [0]

    def wild(self, *a, **kw):
        calls[0] += 1
        return _beyond(real(self, *a, **kw), calls[0], period=100)  # to the upper limits

    monkeypatch.setattr(landing.DeckLandingAutopilot, "command", wild)
    spy = _Spy(monkeypatch)
    res = landing.fly_batch(CASES, vehicle=vehicle, config=_short())
    assert not any(r.report["figures"]["diverged"] for r in res)
    spy.check(vehicle, 1 / 400.0, steps=2 * 120)


def test_a_divergence_is_detected_and_its_state_put_back(vehicle, params, monkeypatch):
    # SimCore: diverged, the last finite state kept
    c = _hover(vehicle)
    c.set_controls(["collective"], [c.u_trim[2] + 0.01])
    c.step(10)
    before = c.X.copy()
    _Spy(monkeypatch, poison=1)
    c.step(10)
    assert c.diverged and c.diverged_reason == "non-finite state"
    assert np.array_equal(c.X, before)
    monkeypatch.undo()
    # fly_batch: the poisoned landing (row 0) diverged, its history finite; the other flies on
    _Spy(monkeypatch, poison=5)  # (the 2nd control step: 4 sub-steps each)
    res = landing.fly_batch(CASES, vehicle=vehicle, config=_short(), record=True)
    assert res[0].report["figures"]["diverged"] and not res[1].report["figures"]["diverged"]
    assert len(res[0].history["t"]) == 2 and len(res[1].history["t"]) == 30
    assert np.all(np.isfinite(res[0].history["height_m"]))
    monkeypatch.undo()
    # demo: stops with the exit code of a divergence
    _Spy(monkeypatch, poison=7)
    lines = []
    assert demo.fly(params, duration=0.5, real_time_factor=0.0, out=lines.append).exit_code == 1
    assert any("diverged (non-finite state)" in s for s in lines)


def test_flight_deck_edges():
    deck = FlightDeck.from_extent((12.0, 0.0, 6.85), sea_height=0.0)
    assert deck.fore == np.inf
    C = np.tile(np.eye(3), (4, 1, 1))
    pos = np.array([[-12.5, 0, 0], [-11.0, -6.0, 0], [40.0, 0, 0], [0.0, 7.0, 0]])
    assert deck.over(pos, np.zeros((4, 3)), C).tolist() == [False, True, True, False]
    assert FlightDeck.from_extent((0.0, 0.0, 0.0)) is None
    with pytest.raises(ValueError, match="deck_extent"):
        FlightDeck.from_extent((1.0, float("nan"), 1.0))


def test_ship_flight_deck_edges_follow_the_ship_centreline():
    """A spot off the ship's centreline: the side edges stay where the deck is (deck.width
    about the centreline), not about the spot; the aft edge is deck.aft_edge."""
    from shroudfan_sim.world.ship import Ship

    on = Ship()
    lever = on.spot_lever.copy()
    lever[1] = 2.0  # 2 m to starboard of the centreline
    off = Ship(spot=lever)
    cfg = off.config
    half = 0.5 * float(cfg["deck.width"])
    deck = FlightDeck.of_ship(off)
    C = np.tile(np.eye(3), (4, 1, 1))
    # positions in the deck frame from the spot: just inside/outside each side edge, and
    # just inside/outside the aft edge
    aft = float(lever[0]) - float(cfg["deck.aft_edge"])
    pos = np.array(
        [
            [0.0, half - 2.0 - 0.1, 0.0],  # inside the starboard edge
            [0.0, -half - 2.0 + 0.1, 0.0],  # inside the port edge (4 m further from the spot)
            [0.0, half - 2.0 + 0.1, 0.0],  # beyond the starboard edge
            [-aft - 0.1, 0.0, 0.0],  # beyond the aft edge
        ]
    )
    assert deck.over(pos, np.zeros((4, 3)), C).tolist() == [True, True, False, False]
    assert FlightDeck.of_ship(on).centreline_offset == 0.0


def test_a_clamp_warning_is_one_short_line_however_large_the_value(vehicle):
    """A command of 1e308 rad is clamped with a warning of a few dozen characters (it printed
    the value's 309 digits in full: a 1.5 kB line)."""
    from shroudfan_sim.sim.simcore import InitialCondition, SimCore

    c = SimCore(vehicle, initial=InitialCondition(mode="deck"), command_timeout=0.0)
    problems = c.set_controls(["collective"], [1e308])
    assert problems and "clamped" in problems[0] and "1e+308" in problems[0]
    assert len(problems[0]) < 80, problems[0]


def test_the_health_of_a_batch_is_each_rows_own(vehicle):
    # Engine.check of N rows (dynamics.check_batch) gives each row what the one-row check
    # gives it: finite or not (state, total loads), its speed and rate bit for bit, absurd
    # speeds and rates diverged, the non-finite rows put back from X_good, the others kept
    from shroudfan_sim.model.slots import OUT, STATE

    eng = Engine(vehicle, 1 / 400.0)
    rng = np.random.default_rng(4)
    X = rng.standard_normal((7, STATE.N)) * 3.0
    OUTS = rng.standard_normal((7, OUT.N))
    X[1, STATE.I.quat_x] = np.nan
    OUTS[2, OUT.I.total_moment_M] = np.inf
    X[3, STATE.I.velocity_u] = 2.0 * eng.speed_absurd
    X[4, STATE.I.rates_r] = -2.0 * eng.rate_absurd
    X[5, STATE.I.velocity_w] = 1e200  # its square overflows: an infinite speed
    good = rng.standard_normal((7, STATE.N))
    Xb, Ob = X.copy(), OUTS.copy()
    h = eng.check(Xb, Ob, good)
    for i in range(7):
        Xi, Oi = X[i : i + 1].copy(), OUTS[i : i + 1].copy()
        hi = eng.check(Xi, Oi, good[i : i + 1])
        assert h.finite[i] == hi.finite[0] and h.diverged[i] == hi.diverged[0], i
        assert h.speed[i] == hi.speed[0] and h.rate[i] == hi.rate[0], i
        assert np.array_equal(Xb[i], Xi[0], equal_nan=True), i
        assert np.array_equal(Ob[i], Oi[0], equal_nan=True), i
    assert list(h.finite) == [True, False, False, True, True, True, True]
    assert list(h.diverged) == [False, True, True, True, True, True, False]
    assert np.array_equal(Xb[[1, 2]], good[[1, 2]]) and np.all(Ob[[1, 2]][:, :6] == 0.0)
    assert np.array_equal(Xb[[0, 3, 4, 5, 6]], X[[0, 3, 4, 5, 6]])
