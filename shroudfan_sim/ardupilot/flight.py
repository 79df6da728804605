"""ArduPilot flies the virtual aircraft: SITL and the bridge started together, a flight driven
over MAVLink (pymavlink), its figures checked from the simulator's own states.

``circuit``: arm in GUIDED, rotor run-up (the RC8 motor interlock by RC override), take off to
3 m, hover 20 s, fly to a waypoint 10 m north, LAND there.  Every figure comes from the bridge's
record of SimCore's true state (Bridge.history: 50 Hz), not from ArduPilot's estimate.
``Mission`` is the MAVLink side, reused by the deck landing (ardupilot/deck.py).

In a ``Session`` the driver is part of the lockstep (bridge.Gate): it waits in ticks of sim
time (0.05 s), reading ArduPilot's MAVLink, judging its conditions and sending its commands
while SITL and the simulator stand still; its renewals (the RC override) and retries (arming)
go by sim time.  A flight at a speedup on a busy machine then takes longer in wall time and
flies the same (without it the commands came in wall time: at a speedup of 50 a driver delayed
0.2 s by the load came 10 s of sim time late, and ArduPilot had disarmed on the ground)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..model.vehicle import Vehicle
from ..sim.simcore import InitialCondition, SimCore
from .bridge import DEFAULT_RATE, Bridge
from .parm import default_parm_path, read_parm
from .sitl import HOME, BridgeThread, Sitl

IGNORE = 65535  # RC_CHANNELS_OVERRIDE: this channel not overridden (MAVLink 2)
RC_RENEW = 0.2  # s between two RC overrides (of the mission's clock: sim time in a Session)
ARM_RETRY = 1.0  # s between two arming attempts (the same clock)
FIRST_STATE_TIMEOUT = 600.0  # s of wall time for the first answer (a first run compiles)
TICK = 0.05  # s of sim time between two looks of the driver in a Session (the Gate's tick)
INTERLOCK_OFF, INTERLOCK_ON = 1000, 2000  # RC8 PWM: motor interlock (heli rotor run)


class FlightError(RuntimeError):
    """The flight could not go on (a step timed out, a participant died)."""


@dataclass
class Plan:
    takeoff_height: float = 3.0  # m above the start (ArduPilot's relative altitude)
    hover_time: float = 20.0  # s of sim time
    hover_settle: float = 4.0  # s after reaching the height before the hover window opens
    waypoint: tuple = (10.0, 0.0)  # m north, east of the start
    tolerance: float = 0.5  # m: the hover and waypoint hold criterion
    # the hover in ground effect at the waypoint before the landing: the c.g. 0.75 m over the
    # ground (h/R = 1.36 for the paper vehicle's R = 0.55 m; the feet 0.53 m over it)
    ige_height: float = 0.75
    ige_time: float = 8.0  # s of sim time (the first 3 s settling)


@dataclass
class Mission:
    """A MAVLink connection to SITL with the few commands a flight needs.  ``clock`` (s) times
    its renewals and retries, ``advance()`` lets the flight go on between two looks of ``wait``
    (a Session: the sim time and the next tick of the lockstep; alone: the wall clock and a
    short sleep)."""

    port: int
    check: object = None  # callable raising if a participant died
    texts: list = field(default_factory=list)
    rc8: int = INTERLOCK_OFF
    clock: object = time.monotonic
    advance: object = None

    def connect(self, timeout=60.0):
        """The TCP link, then ArduPilot's first heartbeat."""
        self.open(timeout)
        self.wait_heartbeat(timeout)
        return self

    def open(self, timeout=60.0):
        """The TCP link (SITL sends its first servo packet once it has one)."""
        from pymavlink import mavutil

        end = time.monotonic() + timeout
        while True:
            try:
                self.m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{self.port}",
                                                    source_system=255, autoreconnect=True)
                break
            except OSError:
                if self.check is not None:
                    self.check()
                if time.monotonic() > end:
                    raise FlightError(f"no MAVLink on TCP {self.port}")
                time.sleep(0.2)
        self.mavutil = mavutil
        self._last_rc = -math.inf
        return self

    def wait_heartbeat(self, timeout=60.0):
        # (in a Session SITL's first frame is held: the flight goes on from sim time 0 in the
        # lockstep's ticks, so its heartbeat comes at a sim time, not a wall time)
        self.wait(lambda: "HEARTBEAT" in self.m.messages, timeout, "ArduPilot's heartbeat")

    def pump(self):
        """Read what arrived (status texts kept) and renew the RC override."""
        while True:
            msg = self.m.recv_match(blocking=False)
            if msg is None:
                break
            if msg.get_type() == "STATUSTEXT":
                self.texts.append(msg.text)
        now = self.clock()
        if not 0.0 <= now - self._last_rc < RC_RENEW:  # (a restarted flight's clock goes back)
            ch = [IGNORE] * 7 + [self.rc8]
            self.m.mav.rc_channels_override_send(self.m.target_system, self.m.target_component,
                                                 *ch)
            self._last_rc = now

    def wait(self, cond, timeout, what):
        """Look at ``cond()`` (MAVLink read first) until it is true, the flight going on between
        two looks; a FlightError after ``timeout`` s of wall time (a guard against a stalled
        participant: the flight's own limits are in sim time)."""
        end = time.monotonic() + timeout
        while True:
            self.pump()
            if cond():
                return
            if self.check is not None:
                self.check()
            if time.monotonic() > end:
                raise FlightError(f"timed out after {timeout:g} s waiting for {what}; "
                                  f"ArduPilot said: {self.texts[-6:]}")
            if self.advance is not None:
                self.advance()
            else:
                time.sleep(0.02)

    def armed(self):
        hb = self.m.messages.get("HEARTBEAT")
        return hb is not None and bool(hb.base_mode & 128)

    def mode(self, name):
        self.m.set_mode(self.m.mode_mapping()[name])

    def arm(self, timeout):
        """GUIDED, interlock off, then arm (retried: the EKF needs its GPS first)."""
        last = [-math.inf]

        def try_arm():
            if self.armed():
                return True
            if not 0.0 <= self.clock() - last[0] < ARM_RETRY:
                self.mode("GUIDED")
                self.m.arducopter_arm()
                last[0] = self.clock()
            return False

        self.wait(try_arm, timeout, "ArduPilot to arm")

    def command(self, cmd, *params):
        p = list(params) + [0.0] * (7 - len(params))
        self.m.mav.command_long_send(self.m.target_system, self.m.target_component, cmd, 0,
                                     *p)

    def takeoff(self, height):
        self.command(self.mavutil.mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, height)

    def goto(self, north, east, down, vel=(0.0, 0.0, 0.0)):
        """A GUIDED position target (m, local NED from the EKF origin) with a velocity
        feed-forward (m/s)."""
        mav = self.mavutil.mavlink
        mask = 0b0000111111000000 | mav.POSITION_TARGET_TYPEMASK_YAW_IGNORE  # pos, vel only
        mask |= mav.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
        self.m.mav.set_position_target_local_ned_send(
            0, self.m.target_system, self.m.target_component, mav.MAV_FRAME_LOCAL_NED, mask,
            north, east, down, *vel, 0, 0, 0, 0, 0)

    def goto_global(self, lat, lon, alt, vel=(0.0, 0.0, 0.0)):
        """A GUIDED position target (deg, deg, m AMSL) with a velocity feed-forward (m/s NED)."""
        mav = self.mavutil.mavlink
        mask = 0b0000111111000000 | mav.POSITION_TARGET_TYPEMASK_YAW_IGNORE
        mask |= mav.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
        self.m.mav.set_position_target_global_int_send(
            0, self.m.target_system, self.m.target_component, mav.MAV_FRAME_GLOBAL_INT, mask,
            int(round(lat * 1e7)), int(round(lon * 1e7)), alt, *vel, 0, 0, 0, 0, 0)

    def disarm(self):
        """Disarm at once (forced: 21196), the rotor speed control to stop."""
        self.command(self.mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196)

    def close(self):
        try:
            self.m.close()
        except Exception:  # noqa: BLE001 - closing a dead link
            pass


def flat_ground_core(vehicle=None):
    """make_core of a flight from flat ground: resting on its feet, facing north."""
    veh = vehicle if vehicle is not None else Vehicle()

    def make_core(rate, sensors):
        return SimCore(veh, rate=rate, command_timeout=0.0, sensors=sensors,
                       initial=InitialCondition(mode="deck", heading=math.pi / 2))

    return make_core


class Session:
    """SITL and the bridge running together (a context: both ended on exit, SITL by PID)."""

    def __init__(self, make_core, parm_path=None, instance=0, speedup=10.0, binary=None,
                 rate=None, seed=0, home=HOME):
        self.parm_path = parm_path or default_parm_path()
        parm = read_parm(self.parm_path)
        rate = rate or parm.get("SIM_RATE_HZ", DEFAULT_RATE)
        self.bridge = Bridge(make_core, parm=parm, rate=rate, sensor_seed=seed)
        self.gate = self.bridge.gate
        self.gate.tick = TICK
        self.lift_off_tries = 0
        self.sitl = Sitl(self.parm_path, instance=instance, speedup=speedup, binary=binary,
                         home=home)
        self.thread = None
        self.mission = None

    def check(self):
        if self.sitl.proc.poll() is not None:
            raise FlightError(f"SITL ended (exit {self.sitl.proc.returncode}): "
                              f"{self.sitl.log_text(600)}")
        if self.thread.error is not None:
            raise FlightError(f"the bridge failed: {self.thread.error!r}")
        core = self.bridge.core
        if core is not None and core.diverged:
            raise FlightError(f"the simulation diverged: {core.diverged_reason}")

    def __enter__(self):
        self.wall0 = time.monotonic()
        self.gate.engage()  # the bridge holds at its first answer: the driver leads from t 0
        self.thread = BridgeThread(self.bridge, self.sitl.json_port).start()
        self.sitl.start()
        ms = Mission(self.sitl.mavlink_port, check=self.check, clock=self.t,
                     advance=self.advance)
        self.mission = ms.open()
        ms.wait(lambda: self.bridge.core is not None, FIRST_STATE_TIMEOUT,
                "the simulator's first state (a first run compiles its kernels: "
                "`shroudfan-sim warm` does it ahead)")
        ms.wait_heartbeat()
        return self

    def advance(self):
        """The next tick of the lockstep: the bridge released, and back when it holds again
        (or after 0.1 s of wall time, for the driver to check on the participants)."""
        self.gate.release()
        self.gate.wait_held(0.1)

    def __exit__(self, *exc):
        self.gate.open()
        if self.mission is not None:
            self.mission.close()
        self.sitl.stop()
        self.thread.stop()
        self.wall = time.monotonic() - self.wall0

    # the simulator's state, read by the driver between frames
    def t(self):
        return self.bridge.core.t if self.bridge.core is not None else 0.0

    def position(self):
        return self.bridge.core.X[0, 0:3].copy()

    def lift_off(self, height, climbed, tries=4):
        """Arm, run the rotors up and command the take-off to ``height`` until ``climbed()``
        (m) passes 0.3 m; the sim time it was armed at.  ArduPilot disarms by itself after
        DISARM_DELAY s of sim time armed on the ground; should the take-off find it disarmed
        (its pre-flight checks may still refuse a first arming), it is armed and sent again,
        ``tries`` times at most (in the lockstep one try is expected: ``lift_off_tries``)."""
        ms = self.mission
        for _ in range(tries):
            self.lift_off_tries += 1
            ms.rc8 = INTERLOCK_OFF
            ms.arm(120.0)
            t_armed = self.t()
            ms.rc8 = INTERLOCK_ON
            ms.wait(lambda: self.bridge.rsc >= 0.6 or not ms.armed(), 60.0, "the rotor run-up")
            t_end = self.t() + 2.5  # the run-up to complete
            ms.wait(lambda: self.t() >= t_end or not ms.armed(), 60.0, "the run-up")
            if not ms.armed():
                continue
            ms.takeoff(height)
            ms.wait(lambda: climbed() >= 0.3 or not ms.armed(), 60.0, "the lift-off")
            if ms.armed():
                return t_armed
        raise FlightError(f"no lift-off in {tries} tries; ArduPilot said: {ms.texts[-6:]}")

    def wait_sim(self, seconds, what=None):
        t_end = self.t() + seconds
        self.mission.wait(lambda: self.t() >= t_end, 30.0 + 5.0 * seconds,
                          what or f"{seconds:g} s of sim time")


def circuit(plan=Plan(), instance=0, speedup=10.0, parm_path=None, binary=None, vehicle=None,
            progress=None, rate=None):
    """Fly the circuit; a dict of its figures (from the simulator's states), the history and
    the counters."""
    say = progress or (lambda text: None)
    vehicle = vehicle if vehicle is not None else Vehicle()
    with Session(flat_ground_core(vehicle), parm_path, instance, speedup, binary, rate) as s:
        ms = s.mission
        start = s.position()
        say(f"SITL connected; arming (sim t {s.t():.1f} s)")
        climb = lambda: start[2] - s.position()[2]  # noqa: E731 - c.g. rise (m)
        t_armed = s.lift_off(plan.takeoff_height, climb)
        say(f"armed at {t_armed:.1f} s, lifted off; take-off to {plan.takeoff_height:g} m")
        ms.wait(lambda: climb() >= plan.takeoff_height - 0.3, 120.0, "the take-off height")
        t_up = s.t()
        s.wait_sim(plan.hover_settle, "the hover to settle")
        t_hover = s.t()
        s.wait_sim(plan.hover_time, "the hover")
        t_hover_end = s.t()
        n, e = plan.waypoint
        say(f"hovered {plan.hover_time:g} s; to the waypoint {n:g} m N, {e:g} m E")
        down = -(plan.takeoff_height)
        ms.goto(n, e, down)
        at_wp = lambda: np.hypot(*(s.position()[:2] - start[:2] - (n, e))) < plan.tolerance  # noqa: E731
        ms.wait(at_wp, 120.0, "the waypoint")
        t_wp = s.t()
        s.wait_sim(3.0, "the hold at the waypoint")
        rest = -start[2]  # the c.g. over the flat ground (deck_height 0) at rest
        ms.goto(n, e, -(plan.ige_height - rest))  # ArduPilot's origin: the start c.g.
        ms.wait(lambda: -s.position()[2] < plan.ige_height + 0.25, 60.0,
                "the descent into ground effect")
        t_ige = s.t()
        s.wait_sim(plan.ige_time, "the hover in ground effect")
        t_ige_end = s.t()
        ms.mode("LAND")
        t_land = s.t()
        say(f"at the waypoint at {t_wp:.1f} s; LAND")
        ms.wait(lambda: not ms.armed(), 240.0, "the landing and disarm")
        t_disarm = s.t()
        s.wait_sim(1.0)
    hist = s.bridge.history_array()
    res = judge_circuit(hist, start, plan, dict(
        t_armed=t_armed, t_up=t_up, t_hover=t_hover, t_hover_end=t_hover_end, t_wp=t_wp,
        t_ige=t_ige, t_ige_end=t_ige_end, t_land=t_land, t_disarm=t_disarm), vehicle.params.R)
    res["frames"] = vars(s.bridge.lock.counters).copy()
    res["lift_off_tries"] = s.lift_off_tries
    res["sitl"] = {"pid": s.sitl.proc.pid, "exit_code": s.sitl.proc.returncode}
    res["wall_s"] = s.wall
    res["sim_s"] = float(hist[-1, 0])
    res["speedup"] = speedup
    res["ardupilot_texts"] = ms.texts[-40:]
    res["history"] = hist
    return res


def _col(name):
    return Bridge.HISTORY_COLUMNS.index(name)


def judge_circuit(hist, start, plan, times, R):
    """The circuit's figures from the recorded true states."""
    t = hist[:, 0]
    pos = hist[:, 1:4]
    rel = pos - start
    hover_pt = np.array([0.0, 0.0, -plan.takeoff_height])
    win = (t >= times["t_hover"]) & (t <= times["t_hover_end"])
    hover_err = np.linalg.norm(rel[win] - hover_pt, axis=1)
    wp = np.array([plan.waypoint[0], plan.waypoint[1]])
    ige = (t >= times["t_ige"] + 3.0) & (t <= times["t_ige_end"])
    ige_err = np.linalg.norm(pos[ige] - (wp[0] + start[0], wp[1] + start[1], -plan.ige_height),
                             axis=1)
    landed = t >= times["t_disarm"]
    end = rel[-1]
    touch = np.flatnonzero((t > times["t_land"]) & (hist[:, _col("contact_force")] > 0.0))
    sink = float(hist[touch[0], _col("v_down")]) if touch.size else math.nan
    climb = -rel[:, 2]
    res = {
        "times": times,
        "max_climb_m": float(np.max(climb)),
        "hover_mean_height_m": float(np.mean(climb[win])) if win.any() else math.nan,
        "hover_max_error_m": float(np.max(hover_err)) if win.any() else math.nan,
        "hover_rms_error_m": float(np.sqrt(np.mean(hover_err**2))) if win.any() else math.nan,
        "hover_duration_s": float(t[win][-1] - t[win][0]) if win.any() else 0.0,
        "ige_hover_h_over_r": float(np.mean(-pos[ige, 2])) / R if ige.any() else math.nan,
        "ige_hover_max_error_m": float(np.max(ige_err)) if ige.any() else math.nan,
        "landing_position_error_m": float(np.hypot(*(end[:2] - wp))),
        "landed_height_m": float(-end[2]),
        "touchdown_sink_rate_mps": sink,
        "landed": bool(landed.any() and hist[-1, _col("contact_force")] > 0.0),
        "max_tilt_deg": float(np.degrees(np.max(np.hypot(hist[:, _col("roll")],
                                                         hist[:, _col("pitch")])))),
    }
    res["passed"] = bool(
        abs(res["hover_mean_height_m"] - plan.takeoff_height) < plan.tolerance
        and res["hover_max_error_m"] < plan.tolerance
        and res["hover_duration_s"] >= plan.hover_time - 0.1
        and res["ige_hover_max_error_m"] < plan.tolerance
        and res["landing_position_error_m"] < 1.0
        and res["landed"]
    )
    return res

