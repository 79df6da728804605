#!/usr/bin/env python3
"""The model-only and the ROS deck landing of the same cases side by side (issue 22, item 5),
and sim.launch.py ship:=true flown by its deck-landing autopilot (item 4).  Prints figures;
asserts nothing (a landing over ROS takes a minute or two of wall time each).

    python bench/bench_landing_paths.py [--cases 5:25:0,5:30:0] [--seed 0] [--ship-start]

Per case (sea state:wind over the deck m/s:from deg): each path's failure names, touchdown
time, turn-over time, position error, tilt at contact, peak gear load, and the largest
height difference of their histories before the touchdown and after it.  The two are the
same model on the same time base (the ROS referee judges sim_node's odom at 100 Hz, the
model-only monitor every 400 Hz step near the deck: events up to 10 ms apart).
--ship-start: sim.launch.py ship:=true's nodes with the autopilot (start 3 m above the
spot) in lockstep to t = 30 s: the vehicle's place against the deck_pose spot, its height
over the deck and its contact force then.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "test"))

from shroudfan_sim.scenarios import landing  # noqa: E402


def ros_landing(case, out, domain):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONPATH=ROOT)
    cmd = [sys.executable, "-m", "shroudfan_sim.cli.main", "ros", "--scenario", "deck-landing"]
    cmd += ["--sea-state", str(case.sea_state), "--seed", str(case.seed)]
    cmd += ["--wind-over-deck", f"{case.wod_speed:g},{case.wod_direction:g}"]
    cmd += ["--real-time-factor", "0", "--out", out]
    rc = subprocess.run(cmd, env=env, capture_output=True, text=True).returncode
    rep = json.load(open(os.path.join(out, "landing_report.json"), encoding="utf-8"))
    with open(os.path.join(out, "landing_ros.csv"), encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    hist = {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}
    return rc, rep, hist


def line(name, rep):
    # (a JSON report holds null for a figure never set: no touchdown, no turn-over)
    f = {k: (float("nan") if v is None else v) for k, v in rep["figures"].items()}
    return (
        f"  {name:10s} failed {','.join(rep['failed']) or '-'}\n"
        f"  {'':10s} touchdown {f['touchdown_time_s']:.3f} s  turned over "
        f"{f['inverted_time_s']:.3f} s  position error "
        f"{f['position_error_m']:.3f} m  tilt {f['tilt_deg']:.1f} deg  peak load "
        f"{f['peak_load_factor']:.2f} W  largest tilt on the deck "
        f"{f['max_tilt_on_deck_deg']:.1f} deg"
    )


def compare(case, domain):
    model = landing.fly(case, record=True)
    with tempfile.TemporaryDirectory() as d:
        rc, rep, h = ros_landing(case, d, domain)
    print(
        f"sea state {case.sea_state}, {case.wod_speed:g} m/s from {case.wod_direction:g} deg, "
        f"seed {case.seed} (ros exit code {rc})"
    )
    print(line("model-only", model.report))
    print(line("ros", rep))
    hm = model.history
    td = min(model.report["figures"]["touchdown_time_s"], rep["figures"]["touchdown_time_s"])
    for name, sel in (("before", h["t"] < td - 0.05), ("after", h["t"] >= td)):
        sel &= h["t"] <= hm["t"][-1]
        if np.any(sel):
            d = np.abs(h["height_m"][sel] - np.interp(h["t"][sel], hm["t"], hm["height_m"]))
            print(f"  height difference {name} the touchdown: largest {d.max():.3f} m")


def ship_start(domain):
    from test_ros_ship_start import fly_to, on_or_over_the_deck

    odom, deck, wrench = fly_to(domain, 30.0)
    p, d = odom.pose.pose.position, deck.pose.position
    height, force = on_or_over_the_deck(odom, deck, wrench)
    print(
        f"sim.launch.py ship:=true at t = 30 s: odom ({p.x:.2f}, {p.y:.2f}, {p.z:.2f}) m, "
        f"deck_pose spot ({d.x:.2f}, {d.y:.2f}, {d.z:.2f}) m, c.g. {height:.3f} m over the "
        f"deck, contact {force:.0f} N"
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", default="5:25:0,5:30:0")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--ship-start", action="store_true")
    a = ap.parse_args()
    for k, c in enumerate(a.cases.split(",")):
        ss, w, d = c.split(":")
        case = landing.LandingCase(
            sea_state=int(ss), wod_speed=float(w), wod_direction=float(d), seed=a.seed
        )
        compare(case, 110 + k)  # (outside the tests' domains, 1-100)
    if a.ship_start:
        ship_start(120)


if __name__ == "__main__":
    main()
