"""ArduPilot's JSON physics interface served by the virtual aircraft (SimCore), in lockstep.

ArduPilot SITL (``--model JSON``; libraries/SITL/SIM_JSON.cpp) sends one UDP servo packet per
physics frame to port 9002 + 10 I: little-endian ``HHI16H`` (magic 18458, frame rate in Hz,
frame count, 16 PWM values; 40 bytes) or ``HHI32H`` (magic 29569, 32 values; 72 bytes).  It
waits for the answer, one JSON object ended by a newline sent to the packet's source address;
after 1 s without one it sends the same frame again.

Lockstep (``Lockstep``): the bridge's physics frame is 1 / rate s (rate: SIM_RATE_HZ of the
parameter file); ArduPilot takes its time from the answers' ``timestamp`` and adapts the
packets' frame rate field to it (SIM_JSON.cpp: 1 / the timestamp step).  The frame count drives
time, t = (frame - first frame) / rate.  A packet of the next frame steps SimCore exactly one
physics step; a repeated frame (ArduPilot's resend after 1 s without an answer) is answered
with the same state and not stepped; a frame count that jumps ahead by n > 1 means n - 1
frames were lost: they are said (once a second at most) and counted, and the simulator steps n
frames with the last controls so its time stays the frame count's; a frame count that goes
back (ArduPilot restarted, e.g. after a parameter reboot) restarts the flight from its initial
state.

A repeated frame is answered only when it comes RESEND_GAP s or more after the last answer:
SITL sends a frame again when it has waited 1 s for the answer, so a copy read sooner crossed
the answer on its way (it was sent before the answer came); answering it too would put a
stale state in SITL's socket, read as the answer to its next frame (SIM_JSON.cpp reads one
datagram per frame), and every later answer would be one frame late.  Of the datagrams queued
when the bridge reads, only the newest is answered (the others are older copies).

The driver's lockstep (``Gate``): a flight driver that reads ArduPilot's MAVLink and the
simulator's state and sends commands (ardupilot/flight.py) stops the pair every ``tick`` s of
sim time: the bridge holds after the answer that reaches the gate's limit and reads no packet
until the driver releases it, and ArduPilot, waiting for the answer to its next packet, stands
still too.  The driver's commands are sent while both stand and so are taken at a sim time,
not at a wall time: a busy machine makes the flight slower, not different.

The JSON state (SIM_JSON.cpp's keys; axes body FRD, NED from home, the model's own axes, so
nothing is converted): ``timestamp`` (s, the frame time), ``imu.gyro`` (rad/s) and
``imu.accel_body`` (specific force, m/s^2: [0, 0, -9.81] at rest) from the IMU model
(world/sensors.py, sampled every frame), ``position`` (m NED from the start point, home),
``velocity`` (m/s NED), ``attitude`` (roll, pitch, yaw rad, 3-2-1 Euler), ``rng_1`` (m, the
laser range model to the ground or deck below: RANGE_NO_RETURN when it has no return),
``airspeed`` (m/s, the speed relative to the air at the vehicle)."""

from __future__ import annotations

import math
import socket
import struct
import sys
import threading
import time
from dataclasses import dataclass, field

import numpy as np

from ..model.atmosphere import G0
from ..model.frames import euler_from_quat, quat_to_dcm
from ..model.params import CONTROL_NAMES
from ..model.slots import ENV, GROUND, OUT, STATE
from ..world.sensors import SensorSuite
from .mixing import ControlMap

MAGIC_16, MAGIC_32 = 18458, 29569
PACKET_16, PACKET_32 = struct.Struct("<HHI16H"), struct.Struct("<HHI32H")
DEFAULT_RATE = 400.0  # Hz of physics frames without SIM_RATE_HZ in the parameter file
BASE_PORT = 9002  # SITL's JSON control port of instance 0 (+ 10 per -I)
RANGE_NO_RETURN = 99.0  # m sent as rng_1 when the range model has no return (beyond its max)
SAY_EVERY = 1.0  # s of wall time between two reports of lost frames
RESEND_GAP = 0.5  # s of wall time: a repeated frame read sooner after an answer crossed it

_POS, _VEL, _QUAT, _RATES = (STATE.slice(g) for g in ("position", "velocity", "quat", "rates"))
_WIND = ENV.slice("wind")
_GPOINT, _GNORMAL = GROUND.slice("point"), GROUND.slice("normal")


def decode(data):
    """(frame rate Hz, frame count, PWM array) of a servo packet, or None if it is not one."""
    if len(data) == PACKET_16.size:
        fields = PACKET_16.unpack(data)
        magic = MAGIC_16
    elif len(data) == PACKET_32.size:
        fields = PACKET_32.unpack(data)
        magic = MAGIC_32
    else:
        return None
    if fields[0] != magic or fields[1] == 0:
        return None
    return fields[1], fields[2], fields[3:]


def encode(rate, frame, pwm):
    """A servo packet (the 16-channel form for up to 16 values, else 32), as SITL sends it."""
    pwm = [int(v + 0.5) for v in pwm]
    if len(pwm) <= 16:
        return PACKET_16.pack(MAGIC_16, rate, frame, *(pwm + [0] * (16 - len(pwm))))
    return PACKET_32.pack(MAGIC_32, rate, frame, *(pwm + [0] * (32 - len(pwm))))


@dataclass
class FrameCounters:
    packets: int = 0
    stepped: int = 0  # physics frames stepped
    repeated: int = 0  # packets of a frame already answered (answered again, not stepped)
    lost: int = 0  # frames skipped by the frame count (stepped with the last controls)
    restarts: int = 0  # the frame count went back (SITL restarted): the flight restarted
    bad_packets: int = 0  # datagrams that are not servo packets (ignored, no answer)
    crossed: int = 0  # repeated frames that crossed their answer (not answered again)
    superseded: int = 0  # queued datagrams a newer one replaced before they were read
    holds: int = 0  # times the bridge held for the driver (Gate)


@dataclass
class Lockstep:
    """The frame bookkeeping: how many physics frames a packet's frame count asks for."""

    counters: FrameCounters = field(default_factory=FrameCounters)
    first: int | None = None
    last: int | None = None
    rate: int | None = None

    def frames(self, rate, frame):
        """Frames to step for this packet: 0 (first or repeated), 1, n (n - 1 lost), or -1
        (restart: the caller restarts the flight, then this frame is its first)."""
        c = self.counters
        if self.last is None:
            self.first, self.last, self.rate = frame, frame, rate
            return 0
        self.rate = rate
        if frame < self.last:
            c.restarts += 1
            self.first, self.last = frame, frame
            return -1
        n = frame - self.last
        self.last = frame
        if n == 0:
            c.repeated += 1
        elif n > 1:
            c.lost += n - 1
        return n

    def time(self, dt):
        """The frame time (s) for physics frames of dt s."""
        return (self.last - self.first) * dt


class Gate:
    """The flight driver's lockstep with the bridge (see the module's text).  ``limit`` is the
    sim time the bridge holds at (inf: it runs free; ``engage`` holds it at its next answer);
    ``release`` lets it run ``tick`` s further; ``wait_held`` waits for the next hold."""

    def __init__(self, tick=0.05):
        self.tick = float(tick)
        self.limit = math.inf
        self.held = False
        self.t = 0.0  # the sim time of the last hold
        self._cv = threading.Condition()

    def engage(self):
        with self._cv:
            self.limit = -math.inf

    def open(self):
        """Run free from now on (the driver is done)."""
        with self._cv:
            self.limit, self.held = math.inf, False
            self._cv.notify_all()

    def release(self):
        with self._cv:
            if self.held:
                self.limit, self.held = self.t + self.tick, False
                self._cv.notify_all()

    def wait_held(self, timeout):
        with self._cv:
            return self._cv.wait_for(lambda: self.held, timeout)

    def reached(self, t, stop=None, poll=0.1):
        """The bridge answered the frame of sim time t: hold there while the driver acts, if
        t is at the limit (True if it held)."""
        with self._cv:
            if t < self.limit - 1e-9:
                return False
            self.held, self.t = True, t
            self._cv.notify_all()
            while self.held and not (stop is not None and stop()):
                self._cv.wait(poll)
            return True


class Bridge:
    """One vehicle served to ArduPilot: ``answer(packet bytes)`` -> the JSON line (bytes) or
    None.  ``make_core(rate, sensors)`` builds the SimCore of a flight at that rate with those
    sensors (world/sensors.py: the IMU sampled every frame, the laser range)."""

    def __init__(self, make_core, control_map=None, parm=None, rate=DEFAULT_RATE, sensor_seed=0,
                 record_every=0.02, on_frame=None, log=sys.stderr):
        self.make_core = make_core
        self.rate = float(rate)
        self.parm = parm or {}
        self._map = control_map
        self.seed = sensor_seed
        self.record_every = record_every
        self.on_frame = on_frame  # called with the bridge after every stepped frame
        self.log = log
        self.lock = Lockstep()
        self.core = None
        self.history = []
        self._last_line = None
        self._said = 0.0
        self._said_lost = 0
        self.rsc = 0.0
        self.controls = np.zeros(4)
        self.measurements = {}  # the sensor samples delivered at the last frame
        self.gate = Gate()  # runs free until a driver engages it
        self.clock = time.monotonic  # wall clock of the resend rule (RESEND_GAP)
        self._answered_at = -math.inf

    # -- the flight ----------------------------------------------------------------------
    def _start(self, rate):
        over = {"imu.rate": float(rate), "imu.latency": 0.0}
        sensors = SensorSuite(n=1, seed=self.seed, overrides=over,
                              enabled={"fix": False, "deck_relative": False},
                              step_rate=float(rate))
        self.core = self.make_core(float(rate), sensors)
        if self._map is None:  # the mapping takes the cyclic limits of the vehicle flown
            self._map = ControlMap(self.parm, self.core.limits)
        self.home = self.core.X[0, _POS].copy()  # the start point: JSON positions from it
        self.range = RANGE_NO_RETURN
        self._imu = (np.array([0.0, 0.0, -G0]), np.zeros(3))
        self._pop()
        self.history = []
        self._next_record = 0.0
        self._record()

    def _pop(self):
        """The IMU and range measurements delivered by now (SimCore samples them on their
        schedule: the IMU every frame, the range at its own rate)."""
        got = self.core.pop_sensors()
        self.measurements = got  # (a ROS participant publishes them: nodes/ardupilot_node)
        for _stamp, f, w in got.get("imu", ()):
            self._imu = (f[0], w[0])
        for _stamp, r in got.get("range", ()):
            r = float(r[0])
            self.range = r if math.isfinite(r) else (0.0 if r < 0 else RANGE_NO_RETURN)

    def _record(self):
        c = self.core
        x = c.X[0]
        phi, theta, psi = euler_from_quat(*x[_QUAT])
        C = quat_to_dcm(x[_QUAT])
        g = c.deck_row()
        height = float(np.dot(g[_GPOINT] - x[_POS], g[_GNORMAL]))  # c.g. above the ground
        self.history.append(
            (c.t, *x[_POS], *(C @ x[_VEL]), phi, theta, psi, *c.U, self.rsc, height,
             float(c.OUT[0, OUT.I.contact_normal_force]))
        )
        self._next_record = c.t + self.record_every - 1e-9

    def state_line(self):
        """The JSON answer of the present state (bytes, newline-terminated)."""
        c = self.core
        x = c.X[0]
        C = quat_to_dcm(x[_QUAT])
        v_ned = C @ x[_VEL]
        phi, theta, psi = euler_from_quat(*x[_QUAT])
        air = float(np.linalg.norm(v_ned - c.E[0, _WIND]))
        f, w = self._imu
        p = x[_POS] - self.home
        s = (
            f'{{"timestamp":{self.lock.time(self.core.dt):.6f},'
            f'"imu":{{"gyro":[{w[0]:.7g},{w[1]:.7g},{w[2]:.7g}],'
            f'"accel_body":[{f[0]:.7g},{f[1]:.7g},{f[2]:.7g}]}},'
            f'"position":[{p[0]:.6f},{p[1]:.6f},{p[2]:.6f}],'
            f'"velocity":[{v_ned[0]:.6g},{v_ned[1]:.6g},{v_ned[2]:.6g}],'
            f'"attitude":[{phi:.7g},{theta:.7g},{psi:.7g}],'
            f'"rng_1":{self.range:.3f},"airspeed":{air:.4g}}}\n'
        )
        return s.encode()

    def answer(self, data):
        """The JSON line answering one datagram (None: not a servo packet)."""
        pkt = decode(data)
        c = self.lock.counters
        if pkt is None:
            c.bad_packets += 1
            return None
        rate, frame, pwm = pkt
        c.packets += 1
        n = self.lock.frames(rate, frame)
        if n < 0 or self.core is None:
            if n < 0:
                self._say(f"frame count went back (frame {frame}): ArduPilot restarted, so "
                          "does the flight")
            self._start(self.rate)
            return self._answered(self.state_line())
        if n == 0:
            if self.clock() - self._answered_at < RESEND_GAP:
                c.crossed += 1  # sent before our answer came: answering again would lag SITL
                return None
            return self._answered(self._last_line)
        if n > 1:
            self._say_lost()
        self.controls, self.rsc = self._map.controls(pwm)
        core = self.core
        core.set_controls(CONTROL_NAMES, self.controls)
        for _ in range(n):
            core.step(1)
            self._pop()
            c.stepped += 1
            if core.t >= self._next_record:
                self._record()
            if self.on_frame is not None:
                self.on_frame(self)
        return self._answered(self.state_line())

    def _answered(self, line):
        self._last_line = line
        self._answered_at = self.clock()
        return line

    def _say(self, text):
        if self.log is not None:
            print(f"ardupilot bridge: {text}", file=self.log, flush=True)

    def _say_lost(self):
        now = time.monotonic()
        if now - self._said >= SAY_EVERY:
            lost = self.lock.counters.lost
            self._say(f"{lost - self._said_lost} frame(s) lost (frame count skipped; "
                      f"{lost} in all), stepped with the last controls")
            self._said, self._said_lost = now, lost

    # -- the UDP server --------------------------------------------------------------------
    def serve(self, port=BASE_PORT, host="127.0.0.1", stop=None, timeout=0.2):
        """Answer servo packets on UDP ``port`` until ``stop()`` is true (or forever)."""
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind((host, port))
        sock.settimeout(timeout)
        try:
            while stop is None or not stop():
                try:
                    data, addr = sock.recvfrom(256)
                except socket.timeout:
                    continue
                data, addr = self._newest(sock, data, addr, timeout)
                line = self.answer(data)
                if line is not None:
                    sock.sendto(line, addr)
                    if self.gate.reached(self.core.t, stop):
                        self.lock.counters.holds += 1
        finally:
            sock.close()

    def _newest(self, sock, data, addr, timeout):
        """The newest of the datagrams queued (older copies of a frame SITL sent again while
        the bridge held or was slow are superseded)."""
        sock.settimeout(0.0)
        try:
            while True:
                try:
                    data, addr = sock.recvfrom(256)
                except BlockingIOError:
                    return data, addr
                self.lock.counters.superseded += 1
        finally:
            sock.settimeout(timeout)

    HISTORY_COLUMNS = (
        "t", "north", "east", "down", "v_north", "v_east", "v_down", "roll", "pitch", "yaw",
        *CONTROL_NAMES, "rsc", "height", "contact_force",
    )

    def history_array(self):
        return np.array(self.history, dtype=float).reshape(-1, len(self.HISTORY_COLUMNS))
