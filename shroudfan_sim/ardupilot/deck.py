"""ArduPilot lands the vehicle on the moving deck, graded by the reference autopilot's landing
report (scenarios/landing_report.py's TouchdownMonitor, config/landing.yaml's limits).

The ship, its seaway and the wind are those of the reference landing's case (landing.
environment of a LandingCase: the frigate at 10 kn, the wind over the deck of its own speed
from ahead, i.e. calm air, with the air-wake and turbulence models).  The vehicle starts
resting on the landing spot, moving with the ship.  ArduPilot cannot land on a moving deck by
itself (its LAND mode holds a ground-fixed position; the ship landing support of ArduPilot is
for QuadPlanes), so the MAVLink driver is a ship-relative guidance: it sends GUIDED position
and velocity targets of the spot (the ship's own motion, what ship_node publishes) -- station
5 m over the spot, a descent at 0.5 m/s to a 1.5 m low hover, a final descent at 0.5 m/s into
the deck -- and disarms (the rotors to zero thrust) once the weight is on the gear
(touchdown.weight_on_wheels of config/landing.yaml).  ArduPilot closes every loop on its own
estimate (EKF3 from the simulated GPS, IMU, baro, the laser range).

Latitude and longitude of a NED offset from home use ArduPilot's flat-earth offset
(Location::offset: 1e-7 deg of latitude is 0.011131884502145034 m, longitude scaled by
cos(latitude))."""

from __future__ import annotations

import math

import numpy as np

from ..model.frames import enu_yaw_from_ned_heading, quat_to_dcm
from ..model.vehicle import Vehicle
from ..scenarios import landing
from ..scenarios.landing_report import TouchdownMonitor
from ..sim.engine import FlightDeck
from ..sim.simcore import InitialCondition, SimCore
from ..model.slots import OUT, STATE
from .flight import FlightError, Session
from .sitl import HOME

__all__ = ["DECK_COLUMNS", "DeckFlight", "FlightError", "deck_landing", "plot"]

LOCATION_SCALING = 0.011131884502145034  # m per 1e-7 deg of latitude (ArduPilot AP_Common)
SPOT_STEP = 0.05  # s between the precomputed spot samples (first-order in between)
DECK_COLUMNS = ("t", "north", "east", "down", "spot_north", "spot_east", "spot_down",
                "height_over_spot", "along_deck", "across_deck", "contact_force", "phase")
_POS = STATE.slice("position")


class DeckFlight:
    """The deck-landing world of one case: its ship and wind, the spot's motion, the SimCore
    factory for the bridge and the landing monitor fed every frame."""

    def __init__(self, vehicle=None, sea_state=3, seed=0, config=None, duration=600.0,
                 env_period=0.05):
        self.vehicle = vehicle if vehicle is not None else Vehicle()
        self.cfg = landing.load_config(config)
        speed = self.cfg["ship.speed"]
        self.case = landing.LandingCase(sea_state=int(sea_state), wod_speed=speed,
                                        wod_direction=0.0, seed=int(seed))
        self.times = np.arange(0.0, duration + SPOT_STEP, SPOT_STEP)
        self.env = landing.environment(self.case, self.cfg, self.times)
        self.ship = self.env.ship
        self.env_period = env_period
        self.deck = FlightDeck.of_ship(self.ship, landing.SEA_HEIGHT)
        self.monitor = None
        self.phase = landing.Phase.station
        self.history = []
        self._next = 0.0

    def spot(self, t):
        """(position, velocity, omega NED, deck matrix) of the spot at t (first order from the
        sample before t)."""
        s = self.env.spot
        k = min(int(t / SPOT_STEP), len(self.times) - 1)
        dt = t - self.times[k]
        return (s.position[k] + dt * s.velocity[k], s.velocity[k], s.omega_ned[k],
                quat_to_dcm(s.quat[k]))

    def make_core(self, rate, sensors):
        p0 = self.env.spot.position[0]
        ic = InitialCondition(mode="deck", x=float(p0[1]), y=float(p0[0]),
                              heading=enu_yaw_from_ned_heading(self.ship.heading),
                              deck_height=float(-p0[2]))
        self.monitor = None
        self.history = []
        self._next = 0.0
        return SimCore(self.vehicle, rate=rate, initial=ic, command_timeout=0.0,
                       ship=self.ship, wind=self.env.wind, env_period=self.env_period,
                       deck_extent=self.deck.extent, beyond_height=landing.SEA_HEIGHT,
                       sensors=sensors)

    def start_monitor(self):
        """The landing is judged from now on (the vehicle is off the deck)."""
        self.monitor = TouchdownMonitor(self.vehicle, 1, self.cfg)

    def on_frame(self, bridge):
        """Every stepped frame: the monitor (once started) and the 20 Hz record."""
        core = bridge.core
        t = core.t
        if self.monitor is None and t < self._next:
            return
        sp, sv, om, C = self.spot(t)
        X = core.X
        force = core.OUT[:, OUT.I.contact_normal_force]
        over = self.deck.over(X[:, _POS], sp[None], C[None])
        if self.monitor is not None and not self.monitor.done[0]:
            self.monitor.update(t, X, sp[None], sv[None], om[None], C[None], force,
                                np.ones(1, dtype=bool), np.array([int(self.phase)]), over)
        if t >= self._next:
            r = C.T @ (X[0, _POS] - sp)
            self.history.append((t, *X[0, _POS], *sp, -r[2], r[0], r[1], float(force[0]),
                                 int(self.phase)))
            self._next = t + 0.05 - 1e-9

    def home(self):
        """SITL's --home: the start point's latitude, longitude, AMSL altitude of the c.g. (the
        odom origin of config/sensors.yaml is the sea's NED origin), heading (deg)."""
        p0 = self.env.spot.position[0]
        lat, lon = offset_latlon(HOME[0], HOME[1], p0[0], p0[1])
        return (lat, lon, float(-p0[2]) + 0.195, math.degrees(self.ship.heading))


def offset_latlon(lat, lon, north, east):
    """Latitude, longitude (deg) of a point north, east (m) of (lat, lon): Location::offset."""
    dlat = north / LOCATION_SCALING * 1e-7
    scale = max(math.cos(math.radians(lat + 0.5 * dlat)), 0.01)
    return lat + dlat, lon + east / LOCATION_SCALING * 1e-7 / scale


def _target(ms, world, home_ned, home_ll, t, height, climb=0.0):
    """A GUIDED target ``height`` m over the spot at sim time t, moving with it."""
    sp, sv, _, _ = world.spot(t)
    rel = sp - home_ned
    lat, lon = offset_latlon(home_ll[0], home_ll[1], rel[0], rel[1])
    alt = home_ll[2] - (sp[2] - home_ned[2]) + height  # above the start c.g.'s AMSL height
    ms.goto_global(lat, lon, alt, (sv[0], sv[1], sv[2] - climb))


def _track(s, world, home_ned, home_ll, seconds, height_of, what, until=None):
    """Send spot-relative targets every 0.05 s of sim time for ``seconds`` (or until
    ``until()``, a FlightError if it is not true by then); ``height_of(dt)`` gives (height
    over the spot, climb rate) dt s in."""
    ms = s.mission
    t0 = s.t()
    last = [-1.0]

    def step():
        t = s.t()
        if t - last[0] >= 0.05:
            h, climb = height_of(t - t0)
            _target(ms, world, home_ned, home_ll, t, h, climb)
            last[0] = t
        return (until is not None and until()) or t - t0 >= seconds

    ms.wait(step, 40.0 + 5.0 * seconds, what)
    if until is not None and not until():
        raise FlightError(f"{what}: not reached in {seconds:g} s of sim time")


def deck_landing(sea_state=3, seed=0, instance=0, speedup=10.0, parm_path=None, binary=None,
                 vehicle=None, progress=None, rate=None, station=5.0, low_hover=1.5,
                 rate_down=0.5):
    """Fly the deck landing; a dict with the landing report, the flight's times and counters
    and its 20 Hz history (DECK_COLUMNS)."""
    say = progress or (lambda text: None)
    world = DeckFlight(vehicle, sea_state=sea_state, seed=seed)
    home = world.home()
    W = world.vehicle.params.values["mass.weight"]
    wow = world.cfg["touchdown.weight_on_wheels"] * W
    session = Session(world.make_core, parm_path, instance, speedup, binary, rate, seed,
                      home=home)
    session.bridge.on_frame = world.on_frame
    times = {}
    with session as s:
        ms = s.mission
        home_ned = s.bridge.home.copy()
        say(f"SITL connected; the vehicle rides the deck in sea state {sea_state}; arming")
        core = s.bridge.core

        def height():
            sp, _, _, C = world.spot(core.t)
            return -(C.T @ (core.X[0, _POS] - sp))[2]

        force = lambda: core.OUT[0, OUT.I.contact_normal_force]  # noqa: E731
        rest = height()
        times["armed"] = s.lift_off(station, lambda: height() - rest)
        # ArduPilot's take-off holds a ground-fixed position while the deck moves on under
        # it: the spot-following targets begin as soon as the feet are 0.3 m clear (a target
        # sent before the lift-off would cancel the take-off)
        ms.wait(lambda: force() == 0.0 and height() > rest + 0.3, 60.0,
                "the lift-off from the deck")
        times["lift_off"] = s.t()
        world.start_monitor()  # the landing is judged from now on
        say(f"off the deck at {times['lift_off']:.1f} s; station {station:g} m over the spot")
        h0 = height()
        up = max((station - h0) / 1.0, 0.1)
        _track(s, world, home_ned, home, up + 12.0,
               lambda dt: (min(h0 + dt * 1.0, station), 1.0 if dt < up else 0.0), "station")
        times["descent"] = s.t()
        world.phase = landing.Phase.descent
        down = (station - low_hover) / rate_down
        _track(s, world, home_ned, home, down + 4.0,
               lambda dt: (max(station - rate_down * dt, low_hover),
                           -rate_down if dt < down else 0.0), "the low hover")
        times["touchdown_phase"] = s.t()
        world.phase = landing.Phase.touchdown
        say(f"low hover; final descent at {times['touchdown_phase']:.1f} s")
        on = lambda: core.OUT[0, OUT.I.contact_normal_force] > wow  # noqa: E731
        _track(s, world, home_ned, home, 30.0,
               lambda dt: (low_hover - rate_down * dt, -rate_down), "the touchdown", until=on)
        times["weight_on_wheels"] = s.t()
        world.phase = landing.Phase.on_deck
        ms.disarm()
        mon = world.monitor
        ms.wait(lambda: mon.done[0], 60.0, "the landing to settle")
        times["settled"] = s.t()
    report = world.monitor.report(0)
    report["inputs"] = world.case.inputs()
    return {
        "report": report,
        "times": times,
        "frames": vars(s.bridge.lock.counters).copy(),
        "sitl": {"pid": s.sitl.proc.pid, "exit_code": s.sitl.proc.returncode},
        "wall_s": s.wall,
        "sim_s": s.t(),
        "speedup": speedup,
        "ardupilot_texts": ms.texts[-30:],
        "history": np.array(world.history, dtype=float).reshape(-1, len(DECK_COLUMNS)),
    }


def plot(hist, res, path):
    """Height over the spot and the position relative to it against time, the phases marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = {k: i for i, k in enumerate(DECK_COLUMNS)}
    t = hist[:, c["t"]]
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    ax[0].plot(t, hist[:, c["height_over_spot"]], label="c.g. over the spot (deck frame)")
    ax[0].plot(t, -(hist[:, c["spot_down"]] - hist[0, c["spot_down"]]), label="spot heave")
    ax[0].set_ylabel("m")
    ax[1].plot(t, hist[:, c["along_deck"]], label="along the deck (+ fwd)")
    ax[1].plot(t, hist[:, c["across_deck"]], label="across (+ stbd)")
    ax[1].set_ylabel("m from the spot")
    ax[2].plot(t, hist[:, c["contact_force"]], label="gear normal force")
    ax[2].set_ylabel("N")
    ax[2].set_xlabel("sim time (s)")
    for name, tt in res["times"].items():
        for a in ax:
            a.axvline(tt, color="0.7", lw=0.8)
        ax[0].annotate(name, (tt, ax[0].get_ylim()[1]), rotation=90, va="top", fontsize=7)
    for a in ax:
        a.legend(fontsize=8, loc="best")
        a.grid(alpha=0.3)
    rep = res["report"]
    verdict = "passed" if rep["passed"] else "failed: " + ", ".join(rep["failed"])
    ax[0].set_title(f"ArduPilot deck landing, sea state {rep['inputs']['sea_state']}, seed "
                    f"{rep['inputs']['seed']}: {verdict}")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
