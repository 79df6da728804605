"""Frames per second of the lockstep pair, ArduPilot SITL (arducopter-heli) and the bridge:
at --speedup 1 (real time: the frame rate itself) and as fast as the pair can go (--speedup
1000, a ceiling nobody reaches), for the shipped parameter file (200 Hz frames, 100 Hz loop)
and for a 400 Hz / 200 Hz variant; as fast as it can with the flight driver in the lockstep
too (flight.Session: it looks at MAVLink every 0.05 s of sim time while the pair stands); and
the bridge alone (packets made here, no SITL).  In every SITL run the vehicle sits on flat
ground while ArduPilot boots (EKF, GPS): the bridge's cost per frame does not depend on the
flight, SITL's hardly.  The machine's load is printed with the figures (the pair shares the
cores with whatever else runs).

    .venv/bin/python bench/bench_ardupilot.py [--seconds 15] [--instance 90]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path.insert(0, ROOT)

from shroudfan_sim.ardupilot import bridge as br  # noqa: E402
from shroudfan_sim.ardupilot.flight import Session, flat_ground_core  # noqa: E402
from shroudfan_sim.ardupilot.mixing import ControlMap  # noqa: E402
from shroudfan_sim.ardupilot.parm import default_parm_path, read_parm  # noqa: E402
from shroudfan_sim.ardupilot.sitl import sitl_binary  # noqa: E402
from shroudfan_sim.model.vehicle import Vehicle  # noqa: E402


def variant(rate, loop):
    """The shipped parameter file with SIM_RATE_HZ and SCHED_LOOP_RATE replaced."""
    lines = []
    for line in open(default_parm_path(), encoding="utf-8"):
        name = line.split()[0] if line.split() else ""
        if name == "SIM_RATE_HZ":
            line = f"SIM_RATE_HZ {rate:g}\n"
        elif name == "SCHED_LOOP_RATE":
            line = f"SCHED_LOOP_RATE {loop:g}\n"
        lines.append(line)
    fd, path = tempfile.mkstemp(suffix=".parm")
    with os.fdopen(fd, "w") as f:
        f.writelines(lines)
    return path


def pair(parm, speedup, seconds, instance, driver):
    """(frames per second of wall time, sim seconds per wall second) after a 3 s warm-up; with
    ``driver`` the flight driver is in the lockstep (it looks at MAVLink every 0.05 s of sim
    time while the pair stands: bridge.Gate), else the gate is open (the pair alone)."""
    with Session(flat_ground_core(), parm, instance=instance, speedup=speedup) as s:
        ms = s.mission
        if not driver:
            s.gate.open()

        def run(wall):
            end = time.perf_counter() + wall
            if driver:
                ms.wait(lambda: time.perf_counter() > end, wall + 60.0, "the bench")
            else:
                while time.perf_counter() < end:
                    ms.pump()
                    time.sleep(0.05)

        run(3.0)
        n0, t0, w0 = s.bridge.lock.counters.stepped, s.t(), time.perf_counter()
        run(seconds)
        n1, t1, w1 = s.bridge.lock.counters.stepped, s.t(), time.perf_counter()
    return (n1 - n0) / (w1 - w0), (t1 - t0) / (w1 - w0)


def bridge_alone(rate, seconds):
    b = br.Bridge(flat_ground_core(), parm=read_parm(), rate=rate, log=None)
    cm = ControlMap(read_parm(), Vehicle().params.control_limits)
    pwm = cm.pwm(0.0, 0.0, 0.54, 0.0)
    b.answer(br.encode(int(rate), 0, pwm))
    k, end = 1, time.perf_counter() + seconds
    w0 = time.perf_counter()
    while time.perf_counter() < end:
        for _ in range(200):
            # a 100 Hz loop sends each output twice: alternate two outputs per pair of frames
            b.answer(br.encode(int(rate), k, pwm if k % 4 < 2 else pwm + 1))
            k += 1
    return (k - 1) / (time.perf_counter() - w0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=15.0, help="wall seconds per figure")
    ap.add_argument("--instance", type=int, default=90, help="SITL instance (ports + 10 I)")
    a = ap.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"bridge alone, 200 Hz frames: {bridge_alone(200.0, a.seconds):.0f} frames/s")
    if not os.access(sitl_binary(), os.X_OK):
        print(f"no SITL binary at {sitl_binary()}: the pair is not measured")
        return 0
    for rate, loop in ((200.0, 100.0), (400.0, 200.0)):
        parm = variant(rate, loop)
        try:
            for speedup, driver in ((1.0, False), (1000.0, False), (1000.0, True)):
                fps, rtf = pair(parm, speedup, a.seconds, a.instance, driver)
                who = "pair + driver in the lockstep" if driver else "pair"
                print(f"{who}, {rate:g} Hz frames / {loop:g} Hz loop, --speedup {speedup:g}: "
                      f"{fps:.0f} frames/s, {rtf:.2f} x real time "
                      f"(load {os.getloadavg()[0]:.1f})", flush=True)
        finally:
            os.unlink(parm)
    return 0


if __name__ == "__main__":
    sys.exit(main())
