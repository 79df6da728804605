"""The ArduPilot bridge (shroudfan_sim/ardupilot): the servo packets, the PWM -> controls
mapping against ArduPilot's mixer, the lockstep frame bookkeeping, the JSON state; and the real
SITL binary (../shared/ardupilot/arducopter-heli or $SHROUDFAN_ARDUPILOT_SITL) flying the
circuit, checked from the simulator's states."""

import json
import math
import os
import time

import numpy as np
import pytest

from shroudfan_sim.ardupilot import bridge as br
from shroudfan_sim.ardupilot import mixing
from shroudfan_sim.ardupilot.flight import Plan, circuit, flat_ground_core
from shroudfan_sim.ardupilot.parm import read_parm
from shroudfan_sim.ardupilot.sitl import ENV_BINARY, sitl_binary
from shroudfan_sim.model.schema import ParameterError

PARM = read_parm()


def test_packet_forms():
    pwm = list(range(1000, 1016))
    rate, frame, got = br.decode(br.encode(400, 7, pwm))
    assert (rate, frame, list(got)) == (400, 7, pwm)
    data = br.encode(400, 8, list(range(1000, 1032)))
    assert len(data) == 72
    assert list(br.decode(data)[2]) == list(range(1000, 1032))
    assert br.decode(b"\x00" * 40) is None  # wrong magic
    assert br.decode(br.encode(400, 7, pwm)[:-1]) is None  # wrong length


@pytest.mark.parametrize("kind", [mixing.H3_120, mixing.H1, mixing.H3_140, mixing.H3])
@pytest.mark.parametrize("flip", [False, True])
def test_swashplate_inverse_is_ardupilots_mixer(kind, flip):
    p = dict(mixing.DEFAULTS, H_SW_TYPE=kind, H_SW_PHANG=7.0, H_SW_COL_DIR=int(flip),
             H_SW_H3_SV1_POS=-70.0, SERVO1_TRIM=1520.0, SERVO3_REVERSED=int(flip))
    sw = mixing.swashplate(p, 1)
    for roll, pitch, coll in [(0.0, 0.0, 0.5), (0.3, -0.2, 0.6), (-0.25, 0.2, 0.4)]:
        got = sw.inverse(sw.forward(roll, pitch, coll))
        # PWM is whole microseconds (ArduPilot truncates): 1 us in 500 of the servo's half throw
        assert np.allclose(got, (roll, pitch, coll), atol=0.006), (got, roll, pitch, coll)


def test_controls_of_the_parameter_file():
    veh_limits = np.array([[-0.26, 0.26], [-0.26, 0.26], [-0.035, 0.45], [-0.087, 0.087]])
    cm = mixing.ControlMap(PARM, veh_limits)
    cyc = PARM["H_CYC_MAX"] / 4500.0
    dcp = PARM["H_DCP_SCALER"]
    lo, hi = math.radians(PARM["H_COL_ANG_MIN"]), math.radians(PARM["H_COL_ANG_MAX"])
    throw = (PARM["H_COL_MAX"] - PARM["H_COL_MIN"]) / 1000.0
    for roll, pitch, f, yaw in [(0, 0, 0.54, 0), (0.5, -0.3, 0.6, 0.4), (-0.2, 0.7, 0.3, -1.0)]:
        u, rsc = cm.controls(cm.pwm(roll * cyc, pitch * cyc, f, yaw * cyc))
        dtheta = 0.45 * dcp * yaw * cyc / throw * (hi - lo)  # each rotor's change
        want = [roll * 0.26, pitch * 0.26, lo + f * (hi - lo), dtheta]
        assert np.allclose(u, want, atol=0.004), (u, want)
        assert rsc == pytest.approx(PARM["H_RSC_SETPOINT"] / 100.0)
    # full yaw is the vehicle's full differential collective (the file's H_DCP_SCALER reason)
    u, _ = cm.controls(cm.pwm(0, 0, 0.54, cyc))
    assert u[3] == pytest.approx(0.087, abs=0.003)
    # rotors not run up: no thrust, whatever the swashplates say
    pwm = cm.pwm(0.0, 0.0, 0.9, 0.0)
    pwm[mixing.RSC_CHANNEL - 1] = 1100
    u, rsc = cm.controls(pwm)
    assert rsc == 0.0 and u[2] == pytest.approx(math.radians(PARM["H_COL_ZERO_THRST"]))


def test_control_map_refuses_other_frames():
    with pytest.raises(ParameterError, match="FRAME_CLASS 11"):
        mixing.ControlMap(dict(PARM, H_DUAL_MODE=0), np.zeros((4, 2)))
    with pytest.raises(ParameterError, match="servo 8"):
        mixing.ControlMap(dict(PARM, H_SW2_TYPE=mixing.H4_90), np.zeros((4, 2)))


def test_lockstep_counts_repeated_and_lost_frames():
    ls = br.Lockstep()
    assert ls.frames(400, 100) == 0
    assert ls.frames(400, 101) == 1
    assert ls.frames(400, 101) == 0 and ls.counters.repeated == 1
    assert ls.frames(400, 105) == 4 and ls.counters.lost == 3
    assert ls.time(0.005) == pytest.approx(0.025)  # the frame count drives time
    assert ls.frames(380, 106) == 1  # ArduPilot's adapted rate field changes nothing
    assert ls.frames(400, 3) == -1 and ls.counters.restarts == 1  # SITL restarted


def _bridge():
    log = []

    class Log:
        def write(self, text):
            log.append(text)

        def flush(self):
            pass

    b = br.Bridge(flat_ground_core(), parm=PARM, rate=200.0, log=Log())
    return b, log


def test_bridge_steps_one_frame_per_packet_and_answers_json():
    b, log = _bridge()
    cm = mixing.ControlMap(PARM, np.array([[-0.26, 0.26]] * 2 + [[-0.035, 0.45], [-0.087, 0.087]]))
    idle = cm.pwm(0.0, 0.0, 0.08, 0.0)
    first = json.loads(b.answer(br.encode(200, 50, idle)))
    assert first["timestamp"] == 0.0 and b.core.steps == 0
    for k in range(51, 451):
        line = b.answer(br.encode(200, k, idle))
    assert b.core.steps == 400 and b.lock.counters.stepped == 400
    s = json.loads(line)
    assert s["timestamp"] == pytest.approx(2.0)
    assert set(s) >= {"imu", "position", "velocity", "attitude", "rng_1", "airspeed"}
    # at rest on its feet: the specific force is -g along body z (FRD), NED from home ~ 0
    assert np.allclose(s["imu"]["accel_body"], [0, 0, -9.80665], atol=0.05)
    assert np.allclose(s["position"], 0.0, atol=0.01)
    # the laser 0.10 m below the c.g., the c.g. 0.195 m over the ground: 0.10 m (1 cm steps)
    assert s["rng_1"] == pytest.approx(0.10, abs=0.04)
    # a repeat read at once crossed the answer (SITL sent it before the answer came): not
    # answered again, which would hand SITL a stale state for its next frame; a repeat
    # RESEND_GAP s after the answer (the answer was lost) is answered alike; neither stepped
    assert b.answer(br.encode(200, 450, idle)) is None and b.lock.counters.crossed == 1
    now = b.clock()
    b.clock = lambda: now + br.RESEND_GAP
    assert b.answer(br.encode(200, 450, idle)) == line and b.core.steps == 400
    # a jump is stepped, counted and said
    b.answer(br.encode(200, 455, idle))
    assert b.core.steps == 405 and b.lock.counters.lost == 4
    assert any("4 frame(s) lost" in text for text in log)
    assert b.answer(b"not a packet") is None and b.lock.counters.bad_packets == 1
    # the 32-channel form steps alike
    json.loads(b.answer(br.encode(200, 456, list(idle) + [1500] * 16)))
    assert b.core.steps == 406
    # SITL restarted (frame count back): a new flight from its start
    b.answer(br.encode(200, 2, idle))
    assert b.core.steps == 0 and b.lock.counters.restarts == 1


class _Peer:
    """SITL's side of the JSON protocol (SIM_JSON.cpp): one servo packet per frame, the next
    once the answer came, the same again after ``resend`` s without one; every answer's
    timestamp is kept."""

    def __init__(self, port, rate=200, resend=0.1):
        import socket
        import threading

        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.settimeout(resend)
        self.port, self.rate, self.stamps, self.resent = port, rate, [], 0
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        cm = mixing.ControlMap(PARM, np.array([[-0.26, 0.26]] * 2 + [[-0.035, 0.45],
                                                                    [-0.087, 0.087]]))
        self.pwm = cm.pwm(0.0, 0.0, 0.08, 0.0)

    def _run(self):
        import socket

        frame = 0
        while not self.stop.is_set():
            self.sock.sendto(br.encode(self.rate, frame, self.pwm), ("127.0.0.1", self.port))
            while not self.stop.is_set():
                try:
                    data = self.sock.recv(4096)
                except socket.timeout:
                    self.resent += 1
                    self.sock.sendto(br.encode(self.rate, frame, self.pwm),
                                     ("127.0.0.1", self.port))
                    continue
                self.stamps.append(json.loads(data)["timestamp"])
                break
            frame += 1

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.stop.set()
        self.thread.join(5.0)
        self.sock.close()


def _free_udp_port():
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_driver_acts_at_a_sim_time_whatever_its_wall_delay():
    """The driver's lockstep (bridge.Gate): the bridge holds every tick of sim time until the
    driver releases it, so a driver slowed by a busy machine (here: random sleeps of up to
    40 ms between its looks, at a peer running as fast as it can) still sees the state and
    acts at the tick it asked for; while it holds, the peer's resent copies are superseded and
    answered once: every answer the peer reads is a new frame's (no stale state)."""
    import random

    from shroudfan_sim.ardupilot.sitl import BridgeThread

    b = br.Bridge(flat_ground_core(), parm=PARM, rate=200.0, log=None)
    b.gate.tick = 0.05
    b.gate.engage()
    port = _free_udp_port()
    rng = random.Random(7)
    seen = []
    with BridgeThread(b, port), _Peer(port, resend=0.25) as peer:
        # the first hold comes after the first SimCore is built: 0.5 s here, a first run's
        # compiling longer (flight.FIRST_STATE_TIMEOUT's reason; the suite's workers took 30 s
        # when they missed the kernels `make setup` warmed for the pip install: conftest.py)
        assert b.gate.wait_held(600.0), "the bridge did not hold"
        for target in (0.5, 1.0, 1.25):
            while True:
                assert b.gate.wait_held(30.0), "the bridge did not hold"
                if b.core.t >= target - 1e-9:
                    break
                time.sleep(rng.uniform(0.0, 0.04))  # the load
                b.gate.release()
            seen.append(round(b.core.t, 9))
        # a hold longer than the peer's resend period: its copies queue and are superseded
        time.sleep(0.8)
        resent = peer.resent
        b.gate.release()
        assert b.gate.wait_held(30.0)
        b.gate.open()
        time.sleep(0.2)
    assert seen == [0.5, 1.0, 1.25]  # (without the gate the look came later: a wall delay)
    steps = np.diff(peer.stamps)
    assert np.allclose(steps, 1.0 / 200.0), steps[np.abs(steps - 0.005) > 1e-9]
    assert resent >= 2 and b.lock.counters.superseded >= 2
    assert b.lock.counters.holds >= 3


def _instance():
    """A SITL instance of its own per pytest-xdist worker (ports 5760/9002 + 10 I)."""
    worker = os.environ.get("PYTEST_XDIST_WORKER", "gw0")
    return 70 + int("".join(c for c in worker if c.isdigit()) or 0)


@pytest.mark.slow
def test_sitl_flies_the_circuit():
    """The real arducopter-heli arms, takes off to 3 m, hovers 20 s within 0.5 m, flies 10 m
    and lands, every figure from the simulator's states; SITL ended by its PID.  It runs in
    the parallel part of the suite, beside the busy workers: the driver is in the lockstep
    (bridge.Gate), so the load slows the flight and does not change it (before, with its
    commands in wall time, it failed to climb there in two suite runs of three)."""
    binary = sitl_binary()
    if not os.access(binary, os.X_OK):
        pytest.skip(f"no ArduPilot SITL binary at {binary} (set {ENV_BINARY})")
    plan = Plan()
    res = circuit(plan, instance=_instance(), speedup=50.0)
    detail = {k: v for k, v in res.items() if k != "history"}
    assert res["passed"], detail
    assert abs(res["hover_mean_height_m"] - 3.0) < 0.5, detail
    assert res["hover_max_error_m"] < 0.5 and res["hover_duration_s"] >= 20.0 - 0.1, detail
    assert res["ige_hover_max_error_m"] < 0.5 and res["ige_hover_h_over_r"] < 2.0, detail
    assert res["landing_position_error_m"] < 1.0 and res["landed"], detail
    hist = res["history"]
    north = hist[:, br.Bridge.HISTORY_COLUMNS.index("north")]
    assert north.max() > 9.5, detail
    f = res["frames"]
    assert f["stepped"] > 0.9 * res["sim_s"] * 200 and f["lost"] == 0, detail
    # the driver looked every tick (holds) and armed and lifted off at its first try
    assert f["holds"] > 0.9 * res["sim_s"] / 0.05 and res["lift_off_tries"] == 1, detail
    assert res["sitl"]["exit_code"] is not None, detail  # ended and reaped
    with pytest.raises(ProcessLookupError):
        os.kill(res["sitl"]["pid"], 0)


def test_the_sitl_binary_is_found_as_a_user_has_it(tmp_path, monkeypatch):
    """$SHROUDFAN_ARDUPILOT_SITL first, then arducopter-heli on the PATH (an installed package
    has no ../shared beside it), then the source checkout's neighbour."""
    from shroudfan_sim.ardupilot import sitl

    exe = tmp_path / "bin" / "arducopter-heli"
    exe.parent.mkdir()
    exe.write_text("#!/bin/sh\n")
    exe.chmod(0o755)
    monkeypatch.delenv(ENV_BINARY, raising=False)
    monkeypatch.setenv("PATH", str(exe.parent))
    assert sitl_binary() == str(exe)
    monkeypatch.setenv(ENV_BINARY, "/opt/ap/arducopter-heli")
    assert sitl_binary() == "/opt/ap/arducopter-heli"
    monkeypatch.delenv(ENV_BINARY)
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    assert sitl_binary() == sitl.default_binary()


def test_cli_errors_are_one_line(tmp_path, capsys):
    from shroudfan_sim.cli.main import main

    assert main(["ardupilot", "fly", "--sitl", str(tmp_path / "none")]) == 2
    err = capsys.readouterr().err.strip()
    assert "no executable ArduPilot SITL" in err and len(err.splitlines()) == 1
    bad = tmp_path / "bad.parm"
    bad.write_text("FRAME_CLASS 6\nH_DUAL_MODE 2\n")
    assert main(["ardupilot", "fly", "--parm", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert "FRAME_CLASS 11" in err and len(err.splitlines()) == 1
    bad.write_text("FRAME_CLASS eleven\n")
    assert main(["ardupilot", "deck", "--parm", str(bad)]) == 2
    assert "not a number" in capsys.readouterr().err


def test_deck_start_rides_the_ship():
    """The bridge on the moving deck: the vehicle rests on the spot and moves with the ship
    (NED from home: 10 kn north), the range sees the deck under it."""
    from shroudfan_sim.ardupilot.deck import DECK_COLUMNS, DeckFlight

    world = DeckFlight(sea_state=3, seed=0, duration=30.0)
    b = br.Bridge(world.make_core, parm=PARM, rate=200.0, log=None)
    b.on_frame = world.on_frame
    cm = mixing.ControlMap(PARM, world.vehicle.params.control_limits)
    idle = cm.pwm(0.0, 0.0, 0.08, 0.0)
    for k in range(0, 401):
        line = b.answer(br.encode(200, k, idle))
    s = json.loads(line)
    speed = world.cfg["ship.speed"]
    assert s["velocity"][0] == pytest.approx(speed, abs=0.3)
    assert s["position"][0] == pytest.approx(2.0 * speed, abs=0.6)
    assert s["rng_1"] == pytest.approx(0.10, abs=0.05)
    # the 20 Hz record: the c.g. stays on the spot, the feet on the deck
    h = np.array(world.history)
    rel = h[:, [DECK_COLUMNS.index(k) for k in ("height_over_spot", "along_deck", "across_deck")]]
    assert np.all(np.abs(rel - rel[0]) < 0.05) and rel[0, 0] == pytest.approx(0.195, abs=0.02)
