#!/usr/bin/env python3
"""sim_node figures: real-time factor reached with real_time_factor 0 at 400 Hz and one
subscriber, CPU use at real time, and the topic rates a subscriber measures; and, in one
process without DDS, the CPU time of one publish period of SimNode (integration, sensor
sampling, messages) with the sensors on and off, best of ``--runs``, with ``--profile`` the
cProfile of that loop: SimNode._advance with nobody subscribed, the node's whole loop
(SimNode.run) with odom taken as subscribed as in the ROS run (odom built and handed to
rclpy, which has no reader to send it to: the ROS run's period less the DDS delivery), and
every message built.  Prints figures with the load average beside them; asserts nothing.

    python bench/bench_node.py [--seconds 10] [--runs 3] [--profile] [--only inproc|ros]

The as-fast-as-possible figure is measured with one subscriber to odom taking the
serialised messages (raw=True: a Python subscriber that deserialises every message cannot
take more than a few thousand messages a second and would be the thing measured), the stamp
read from the CDR bytes; the node's own figure comes from its /diagnostics.  The real-time
run listens to odom, rotor_inflow, /clock and /diagnostics as messages.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import struct
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "test"))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from rosutil import Listener, start_node, stamp, stop  # noqa: E402

PERIODS = 2000  # publish periods (20 s of sim time) per in-process run


def only_odom(sim, pub):  # publishers an in-process run takes as subscribed: the ROS run's
    return pub is sim.pub_odom


def every(sim, pub):
    return True


def load_average():
    return "load average " + " ".join(f"{v:.2f}" for v in os.getloadavg())


def in_process(sensors, runs, profile=False, subscribed=None, loop=False):
    """Best CPU seconds of one publish period of SimNode._advance (real_time_factor 0, no
    subscriber: nothing goes on the wire; ``subscribed(sim, publisher)``: the publishers taken
    as subscribed, whose messages are built and handed to rclpy, which has no DDS reader to
    send them to; ``loop``: the periods of the node's own loop, SimNode.run, around
    _advance) over ``runs`` runs of PERIODS periods; with ``profile`` the cProfile of one
    more run, printed."""
    import cProfile
    import itertools
    import pstats

    import rclpy
    from rclpy.parameter import Parameter

    from shroudfan_sim.nodes.sim_node import SimNode

    rclpy.init()
    try:
        over = [Parameter("real_time_factor", value=0.0), Parameter("command_timeout", value=0.0),
                Parameter("initial.h_over_r", value=4.0)]
        if not sensors:
            over.append(Parameter("sensors.enabled", value=False))
        node = rclpy.create_node("bench_sim_node", parameter_overrides=over)
        sim = SimNode(node)
        if subscribed is not None:
            sim.refresh_matched(force=True)
            sim.set_matched({p: subscribed(sim, p) for p in sim._matched})
            sim._matched_at = math.inf  # not looked at again

        def periods(n):
            if loop:
                turns = itertools.count()
                sim.run(lambda: next(turns) >= n)
            else:
                for _ in range(n):
                    sim._advance()

        periods(200)  # compiled, warm
        best = math.inf
        for _ in range(runs):
            c0 = time.process_time()
            periods(PERIODS)
            best = min(best, (time.process_time() - c0) / PERIODS)
        if profile:
            pr = cProfile.Profile()
            pr.enable()
            periods(PERIODS)
            pr.disable()
            pstats.Stats(pr).sort_stats("tottime").print_stats(18)
        node.destroy_node()
        return best
    finally:
        rclpy.try_shutdown()


def cpu_seconds(pid):
    with open(f"/proc/{pid}/stat") as f:
        parts = f.read().rsplit(")", 1)[1].split()
    tick = os.sysconf("SC_CLK_TCK")
    return (int(parts[11]) + int(parts[12])) / tick


def node_rtf(diag):
    for s in diag.status:
        if s.name.endswith("integrator"):
            return dict((k.key, k.value) for k in s.values).get("real_time_factor_measured")
    return None


def run_fast(seconds, dom, extra=()):
    from diagnostic_msgs.msg import DiagnosticArray
    from nav_msgs.msg import Odometry

    proc = start_node(
        "sim_node",
        dom,
        [("real_time_factor", 0.0), ("command_timeout", 0.0), ("initial.h_over_r", 4.0)]
        + list(extra),
    )
    lis = Listener(dom, "bench_listener")
    got = []
    try:
        lis.node.create_subscription(Odometry, "odom", got.append, 50, raw=True)
        lis.listen(DiagnosticArray, "/diagnostics")
        lis.spin_until(lambda: len(got) > 5, 60)
        got.clear()
        c0, w0 = cpu_seconds(proc.pid), time.monotonic()
        lis.spin(seconds)
        c1, w1 = cpu_seconds(proc.pid), time.monotonic()
        t = (
            [s + 1e-9 * n for s, n in (struct.unpack_from("<iI", b, 4) for b in (got[0], got[-1]))]
            if got
            else [0, 0]
        )
        diag = lis.msgs["/diagnostics"][-1] if lis.msgs["/diagnostics"] else None
        return (
            (t[1] - t[0]) / (w1 - w0),
            (c1 - c0) / (w1 - w0),
            len(got) / (w1 - w0),
            node_rtf(diag) if diag else None,
        )
    finally:
        lis.close()
        stop(proc)


# the deck landing's sim_node environment: a 15 m/s wind with Dryden turbulence, the sensors
# (on by default) and the flight deck's edges with the sea beyond
WIND_DECK = [
    ("wind.speed", 15.0),
    ("wind.turbulence", "dryden"),
    ("deck.aft_length", 12.0),
    ("deck.half_width", 6.85),
]


def run_real_time(seconds, dom, extra=()):
    from diagnostic_msgs.msg import DiagnosticArray
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Imu, JointState

    proc = start_node(
        "sim_node",
        dom,
        [("real_time_factor", 1.0), ("command_timeout", 0.0), ("initial.h_over_r", 4.0)]
        + list(extra),
    )
    lis = Listener(dom, "bench_listener")
    try:
        for t, ty in (
            ("odom", Odometry),
            ("rotor_inflow", JointState),
            ("/clock", Clock),
            ("/diagnostics", DiagnosticArray),
            ("imu", Imu),
        ):
            lis.listen(ty, t)
        lis.spin_until(lambda: len(lis.msgs["odom"]) > 5, 60)
        for v in lis.msgs.values():
            v.clear()
        c0, w0 = cpu_seconds(proc.pid), time.monotonic()
        lis.spin(seconds)
        c1, w1 = cpu_seconds(proc.pid), time.monotonic()
        od = lis.msgs["odom"]
        sim_dt = stamp(od[-1]) - stamp(od[0]) if len(od) > 1 else 0.0
        rates = {k: len(v) / (w1 - w0) for k, v in lis.msgs.items()}
        diag = lis.msgs["/diagnostics"][-1] if lis.msgs["/diagnostics"] else None
        return sim_dt / (w1 - w0), (c1 - c0) / (w1 - w0), rates, node_rtf(diag) if diag else None
    finally:
        lis.close()
        stop(proc)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--json", action="store_true", help="a JSON line of the fast runs' figures")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--only", choices=("inproc", "ros"))
    a = ap.parse_args(argv)
    inproc = {}  # case -> CPU s per period (in the --json line beside the ROS figures)
    if a.only != "ros":
        print(f"in one process, no DDS, 400 Hz RK4, 100 Hz publish period ({load_average()}):")
        odom = "odom taken as subscribed, the node's loop (SimNode.run; no DDS reader)"
        for what, sensors, subscribed, loop in (
            ("sensors on (the default)", True, None, False),
            ("sensors off", False, None, False),
            (f"sensors on, {odom}", True, only_odom, True),
            (f"sensors off, {odom}", False, only_odom, True),
            ("sensors on, every message built and published (no DDS reader)", True, every, False),
        ):
            per = in_process(sensors, a.runs, a.profile and subscribed is not every, subscribed,
                             loop)
            inproc[what] = {"cpu_s_per_period": per, "sim_s_per_cpu_s": 0.01 / per,
                            "load_average": list(os.getloadavg())}
            print(
                f"  {what}: {1e6 * per:.1f} us CPU per period = {0.01 / per:.1f} sim s per "
                f"CPU s (best of {a.runs} x {PERIODS} periods)", flush=True
            )
        if a.only == "inproc":
            if a.json:
                print(json.dumps({"inproc": inproc}), flush=True)
            return
    dom = 90 + os.getpid() % 9
    fast = []  # the real_time_factor 0 runs (--json: bench/bench_all.py reads the line)
    print(load_average())
    for what, extra in (
        ("sensors on (the default)", ()),
        ("sensors off", [("sensors.enabled", False)]),
    ):
        rtf, cpu, rate, nrtf = run_fast(a.seconds, dom, extra)
        fast.append({"case": what, "sim_s_per_wall_s": rtf, "cpu": cpu, "node_figure": nrtf,
                     "load_average": list(os.getloadavg())})
        print(
            "real_time_factor 0 (as fast as possible), 400 Hz RK4, publishing at 100 Hz sim "
            f"time, one subscriber, {what}:"
        )
        print(
            f"  sim seconds per wall second seen by the subscriber: {rtf:.1f} "
            f"(node's own figure {nrtf}); "
            f"CPU {100 * cpu:.0f} % of one core; odom received {rate:.0f} per wall second"
        )
    if a.json:
        print(json.dumps({"fast": fast, "inproc": inproc}), flush=True)
    for what, extra in (
        ("sensors on (the default)", ()),
        ("sensors on, 15 m/s wind with Dryden turbulence, a finite deck", WIND_DECK),
    ):
        rtf, cpu, rates, nrtf = run_real_time(a.seconds, dom, extra)
        print(f"real_time_factor 1, {what}:")
        print(
            f"  achieved real-time factor {rtf:.3f} (node {nrtf}); "
            f"CPU {100 * cpu:.1f} % of one core"
        )
        print("  topic rates, Hz: " + ", ".join(f"{k} {v:.1f}" for k, v in rates.items()))
    print(load_average())


if __name__ == "__main__":
    main()
