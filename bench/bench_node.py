#!/usr/bin/env python3
"""sim_node figures: real-time factor reached with real_time_factor 0 at 400 Hz and one
subscriber, CPU use at real time, and the topic rates a subscriber measures.  Prints
figures; asserts nothing.

    python bench/bench_node.py [--seconds 10]

The as-fast-as-possible figure is measured with one subscriber to odom taking the
serialised messages (raw=True: a Python subscriber that deserialises every message cannot
take more than a few thousand messages a second and would be the thing measured), the stamp
read from the CDR bytes; the node's own figure comes from its /diagnostics.  The real-time
run listens to odom, rotor_inflow, /clock and /diagnostics as messages.
"""

from __future__ import annotations

import argparse
import json
import os
import struct
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "test"))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from rosutil import Listener, start_node, stamp, stop  # noqa: E402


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
    a = ap.parse_args(argv)
    dom = 90 + os.getpid() % 9
    fast = []  # the real_time_factor 0 runs (--json: bench/bench_all.py reads the line)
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
        print(json.dumps({"fast": fast}), flush=True)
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


if __name__ == "__main__":
    main()
