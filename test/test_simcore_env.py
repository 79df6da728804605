"""Model-only runs with environment sources: SimCore takes the deck from a ship model and
the wind from a wind model (world/ship.py, world/wind.py), sampled every env_period."""

import math

import numpy as np
import pytest

from shroudfan_sim.model import trim as T
from shroudfan_sim.model.frames import enu_to_ned, ned_to_enu, quat_to_dcm
from shroudfan_sim.world.ship import Ship
from shroudfan_sim.model.slots import ENV, OUT, STATE
from shroudfan_sim.world.wind import Wind
from shroudfan_sim.sim.simcore import InitialCondition, SimCore

POS, VEL, QUAT = STATE.slice("position"), STATE.slice("velocity"), STATE.slice("quat")


def test_landed_on_a_ship_deck_in_sea_state_4_rides_it(vehicle):
    ship = Ship(sea_state=4, speed=5.0, heading=0.0, seed=3)
    spot = ship.spot(0.0)
    x, y, z = ned_to_enu(spot.position)
    ic = InitialCondition(mode="deck", x=x, y=y, heading=math.pi / 2, deck_height=z)
    c = SimCore(vehicle, initial=ic, command_timeout=0.0, ship=ship)
    assert c.set_deck(1.0, (0, 0, 0), (1, 0, 0, 0)) == [
        "deck pose ignored: the deck comes from the ship model"
    ]
    rel0 = None
    for k in range(20):  # 20 s on a deck heaving, rolling and pitching
        c.step(400)
        assert not c.diverged
        s = ship.spot(c.t)
        rel = c.X[0, POS] - s.position
        if k == 1:
            rel0 = rel.copy()  # after a second of settling
        assert c.OUT[0, OUT.I.contact_points] >= 4  # on its feet throughout
    assert np.linalg.norm((rel - rel0)[:2]) < 0.03  # rides the deck: no drift over it
    # and where it was put: it starts moving with the deck (no slide up to the ship's speed)
    assert np.linalg.norm(rel[:2]) < 0.03
    # the deck sampled every env_period, extrapolated with its rates in between
    assert c.E[0, ENV.slice("ground_point")] == pytest.approx(ship.spot(c.t).position, abs=1e-3)
    C = quat_to_dcm(c.X[0, QUAT])
    assert C @ c.X[0, VEL] == pytest.approx(ship.spot(c.t).velocity, abs=0.1)


def test_initial_hover_in_a_steady_wind_is_the_forward_flight_trim(vehicle):
    wind = Wind(speed=10.0, direction_from=0.0, turbulence=None)  # from the north
    ic = InitialCondition(h_over_r=20.0, heading=math.pi / 2)  # facing north, out of ground effect
    c = SimCore(vehicle, initial=ic, command_timeout=0.0, wind=wind)
    w = c.E[0, ENV.slice("wind")]
    assert w[0] < -5.0 and abs(w[1]) < 1e-9  # the air moves south
    fwd = T.trim(
        vehicle,
        T.TrimCondition(
            speed=float(np.linalg.norm(w)), altitude=20.0 * vehicle.params.R, h_over_r=20.0
        ),
    )
    assert c.u_trim == pytest.approx(fwd.controls, abs=1e-6)
    p0 = c.X[0, POS].copy()
    c.step(200)  # 0.5 s holding the trim: the hover holds in the wind
    assert np.linalg.norm(c.X[0, POS] - p0) < 0.05


def test_turbulence_reaches_the_environment_row_every_period(vehicle):
    wind = Wind(speed=8.0, direction_from=math.pi / 2, turbulence="dryden", seed=5)
    ic = InitialCondition(h_over_r=20.0, heading=math.pi / 2)
    c = SimCore(vehicle, initial=ic, command_timeout=0.0, wind=wind, env_period=0.01)
    seen = []
    for _ in range(100):
        c.step(4)  # one env period at 400 Hz
        seen.append(c.E[0, ENV.slice("wind")].copy())
    seen = np.array(seen)
    assert len({tuple(r) for r in seen}) == len(seen)  # a new sample every period
    assert 0.1 < np.std(seen[:, 1]) < 5.0  # gusty around the mean from the east
    assert np.mean(seen[:, 1]) < -3.0  # a wind from the east blows west (NED e < 0)
    c.reset()  # reset restarts the same turbulence
    again = []
    for _ in range(3):
        c.step(4)
        again.append(c.E[0, ENV.slice("wind")].copy())
    assert np.array(again) == pytest.approx(seen[:3])


# -- a finite flight deck: the sea beyond its edges
GS = ENV.slice("ground")


def _deck_truth(t):
    """A flight deck 6 m above the sea moving north at 5 m/s and rising 0.2 m/s, rolled
    2 deg, its x axis north: (spot ENU, attitude quaternion FLU -> ENU)."""
    from shroudfan_sim.sim.simcore import deck_quaternion_enu

    return np.array([0.0, 5.0 * t, 6.0 + 0.2 * t]), deck_quaternion_enu(
        roll=math.radians(2.0), yaw=math.pi / 2
    )


@pytest.mark.parametrize("extent", [(12.0, 0.0, 6.85), None])
def test_beyond_a_finite_decks_edges_the_ground_is_the_sea(vehicle, extent):
    """Found flying the deck landing over ROS: sim_node's deck plane (from deck_pose) went on
    without end, so a vehicle that fell behind the ship came to rest 6 m above the sea on a
    deck that is not there ("no touchdown"), where the model-only landing (landing.fly_batch:
    the deck plane over the flight deck, the sea beyond its aft and side edges) says it came
    down in the sea.  With deck_extent (aft, fore, half width; 0: no edge) the ground beyond
    the edges is the sea at beyond_height; the deck plane moves on meanwhile and is the
    ground again over the deck.  Without it (the default) the plane has no edges."""
    ic = InitialCondition(mode="air", h_over_r=20.0, deck_height=6.0)
    c = SimCore(vehicle, initial=ic, command_timeout=0.0, deck_extent=extent)
    R = vehicle.params.R
    sea = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0] + [0.0] * 6)
    for where, over in [
        ((-20.0, 0.0), False),  # 20 m astern of the spot: 8 m beyond the aft edge
        ((-5.0, 3.0), True),  # over the flight deck
        ((0.0, 8.0), False),  # off the side (beyond 6.85 m)
        ((40.0, 0.0), True),  # far forward: no forward edge (the hangar's face is not one)
        ((-11.0, -6.0), True),  # just inside the aft edge and the side
    ]:
        for _ in range(25):  # 0.5 s: poses at 50 Hz, the vehicle held at `where` off the spot
            # the vehicle 3 m above the deck at (forward, starboard) off the spot (NED)
            c.X[0, POS] = enu_to_ned(_deck_truth(c.t)[0]) + np.array([where[0], where[1], -3.0])
            c.step(8)  # (0.02 s)
            assert c.set_deck(c.t, *_deck_truth(c.t), "odom", now=c.t) == []
        c.step(6)  # the deck moves on with its rates between poses, over the deck or beyond
        deck = c.deck_row()
        truth = enu_to_ned(_deck_truth(c.t)[0])
        assert np.allclose(deck[:3], truth, atol=1e-9), (where, deck[:3], truth)
        if extent is not None and not over:
            assert c.beyond_deck, where
            assert np.array_equal(c.E[0, GS], sea), where
            # the rotors see the sea: h over it, not over the deck 3 m below
            assert c.OUT[0, OUT.I.h_over_r] > (-c.X[0, POS][2] - 1.0) / R, where
        else:
            assert not c.beyond_deck, where
            assert np.allclose(c.E[0, GS][:3], truth, atol=1e-9), where
            assert c.OUT[0, OUT.I.h_over_r] < 4.0 / R, where


def test_an_air_start_inside_a_ships_deck_is_refused(vehicle):
    """A hover start counted from deck_height 0 over a ship whose deck stands above the sea
    would begin inside the deck and diverge in its first steps (371 m/s after 10 ms before
    this check): refused, naming the height it counts from; counted from the deck, it flies."""
    ship = Ship(sea_state=4, speed=5.0, heading=0.0, seed=3)
    x, y, z = ned_to_enu(ship.spot(0.0).position)
    with pytest.raises(ValueError, match="inside the ship's deck.*deck_height"):
        SimCore(vehicle, initial=InitialCondition(x=x, y=y, h_over_r=2.0), command_timeout=0.0,
                ship=ship)
    c = SimCore(vehicle, initial=InitialCondition(x=x, y=y, h_over_r=2.0, deck_height=z),
                command_timeout=0.0, ship=ship)
    c.step(400)
    assert not c.diverged
