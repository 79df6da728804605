#!/usr/bin/env python3
"""Every figure of issue 23 in one table, with the machine's load average beside each
(`make bench`).  Runs the bench scripts as subprocesses, each with ``--json``, reads the
JSON line each prints, and prints the table; asserts nothing (a failed script is a row
saying so, and the exit code is 1).

    python bench/bench_all.py [--quick] [--only jsbsim,batch,node,campaign]

  jsbsim    bench_jsbsim.py: one step per Python call against JSBSim's ah1s, the trim
            against JSBSim's c172p (interleaved, medians; needs requirements-bench.txt)
  batch     bench_batch.py --only rigid: the batch kernels' vehicle-steps/s on one core and
            on all cores (N = 1, 16, 64, 256: the best N is shown) and the rigid-body batch
  node      bench_node.py: sim_node at real_time_factor 0 with the sensors on and off (the
            ROS figures: one subscriber, DDS)
  campaign  bench_landing.py --campaign: landings/s of a campaign on the embedded cluster
            (147 cells x 2 seeds; --quick: 1 seed)

--quick: shorter runs of each (about 4 min on two quiet cores instead of about 10).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
PARTS = ("jsbsim", "batch", "node", "campaign")


def commands(quick):
    """{part: argument list of its bench script}."""
    return {
        "jsbsim": ["bench_jsbsim.py", "--json"] + (["--quick"] if quick else []),
        "batch": ["bench_batch.py", "--only", "rigid", "--json"] + (["--quick"] if quick else []),
        "node": ["bench_node.py", "--json", "--seconds", "3" if quick else "10"],
        "campaign": ["bench_landing.py", "--campaign", "1" if quick else "2", "--json"],
    }


def run(args):
    """Run one bench script: (its JSON object or None, seconds, load averages before and
    after, the last lines of its output when it failed)."""
    before = os.getloadavg()
    t0 = time.perf_counter()
    p = subprocess.run(
        [sys.executable, os.path.join(HERE, args[0]), *args[1:]],
        capture_output=True,
        text=True,
    )
    wall = time.perf_counter() - t0
    after = os.getloadavg()
    found = None
    for line in p.stdout.splitlines():
        if line.startswith("{"):
            try:
                found = json.loads(line)
            except ValueError:
                continue
    tail = "" if p.returncode == 0 and found is not None else _tail(p)
    return found, wall, before, after, tail


def _tail(p):
    lines = (p.stderr or p.stdout or "").strip().splitlines()
    return f"exit {p.returncode}: " + (lines[-1] if lines else "no output")


def _k(x):
    return f"{x / 1e3:,.0f}k" if x < 1e6 else f"{x / 1e6:.2f}M"


def rows_of(part, d):
    """(figure, value, target) rows of one part's JSON."""
    if part == "jsbsim":
        s, t = d["step"], d["trim"]
        return [
            (
                "single vehicle, one SimCore.step() per Python call / JSBSim ah1s fdm.run()",
                f"{s['ratio']:.2f}x (ours {s['ours_us']:.1f} us, JSBSim {s['jsbsim_us']:.1f} us;"
                f" CPU time {s['cpu']['ratio']:.2f}x)",
                ">= 2x",
            ),
            (
                "trim h/R 1, 10-14 m/s / JSBSim c172p do_trim",
                f"{t['ratio']:.2f}x (ours {t['ours_us'] / 1e3:.2f} ms, JSBSim "
                f"{t['jsbsim_us'] / 1e3:.2f} ms; CPU time {t['cpu']['ratio']:.2f}x)",
                ">= 2x",
            ),
        ]
    if part == "batch":
        th = d["throughput"]
        one = max(th, key=lambda r: r["one_core"])
        two = max(th, key=lambda r: r["all_cores"])
        out = [
            ("batch kernels, vehicle-steps/s, one core", f"{_k(one['one_core'])} (N {one['n']})",
             "-"),
            (f"batch kernels, vehicle-steps/s, {d['cores']} cores",
             f"{_k(two['all_cores'])} (N {two['n']})", ">= 500k"),
        ]
        rb = d.get("rigid")
        if rb:
            same = next(r for r in th if r["n"] == rb["n"])
            out.append((
                f"rigid-body RK4 batch N {rb['n']}: one core, {d['cores']} cores",
                f"{_k(rb['one_core'])}, {_k(rb['all_cores'])}; full model 1/"
                f"{rb['one_core'] / same['one_core']:.0f}, 1/"
                f"{rb['all_cores'] / same['all_cores']:.0f}",
                "-",
            ))
        return out
    if part == "node":
        return [
            (f"sim_node real_time_factor 0, 400 Hz, {f['case']}",
             f"{f['sim_s_per_wall_s']:.1f} sim s / wall s (CPU {100 * f['cpu']:.0f} %)",
             ">= 100" if "on" in f["case"] else "-")
            for f in d["fast"]
        ]
    if part == "campaign":
        c = d["campaign"]
        return [(
            f"campaign, embedded cluster ({c['workers']} workers, {c['landings']} landings)",
            f"{c['landings_per_s']:.2f} landings/s ({c['wall_s']:.0f} s)",
            ">= 10",
        )]
    raise ValueError(part)


def table(results):
    """The printed table: figure | value | target | load average (1-min, before -> after)."""
    lines = []
    for part, (d, wall, before, after, tail) in results.items():
        load = f"{before[0]:.2f} -> {after[0]:.2f}"
        rows = [(f"{part}: FAILED", tail, "")] if d is None else rows_of(part, d)
        for fig, val, target in rows:
            lines.append((fig, val, target, load))
    w = [max(len(r[i]) for r in lines + [("figure", "value", "target", "load 1-min")])
         for i in range(4)]
    head = ("figure", "value", "target", "load 1-min")
    out = [" | ".join(h.ljust(w[i]) for i, h in enumerate(head)),
           "-+-".join("-" * x for x in w)]
    out += [" | ".join(c.ljust(w[i]) for i, c in enumerate(r)) for r in lines]
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="short runs of every part")
    ap.add_argument("--only", default=",".join(PARTS), help="comma list of " + ", ".join(PARTS))
    a = ap.parse_args(argv)
    parts = [p for p in a.only.split(",") if p]
    bad = [p for p in parts if p not in PARTS]
    if bad:
        ap.error(f"unknown part(s) {', '.join(bad)} (known: {', '.join(PARTS)})")
    cmds = commands(a.quick)
    results = {}
    t0 = time.perf_counter()
    for p in parts:
        print(f"[bench_all] {p}: {' '.join(cmds[p])} ...", file=sys.stderr, flush=True)
        results[p] = run(cmds[p])
        print(f"[bench_all] {p}: {results[p][1]:.0f} s", file=sys.stderr, flush=True)
    print(f"issue 23 figures ({'quick' if a.quick else 'full'} run, {os.cpu_count()} cores, "
          f"{time.perf_counter() - t0:.0f} s; load average now "
          + " ".join(f"{x:.2f}" for x in os.getloadavg()) + ")")
    print(table(results))
    return 0 if all(r[0] is not None for r in results.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
