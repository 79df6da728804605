"""The kill table: sim_node (recording with record_bag, sim-time stamps) and
`shroudfan-sim record` (wall-time stamps) SIGKILLed together at 20 times from 1 s to 60 s
into their recordings, for both storages.  Each bag is opened as it is (rosbags, no recover
step), its rows are compared with its metadata.yaml, and the time between its last message
and the kill is printed (the sim-time bag's kill time is the last /clock this script heard,
which lags the simulation by up to its spin period: a margin of 0.05 s).

    .venv/bin/python bench/bench_kills.py [--times 20] [--storage sqlite3 mcap]
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from shroudfan_sim.io.bag_file import message_count  # noqa: E402

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
DOMAIN = 91


def _env():
    return dict(os.environ, PYTHONPATH=ROOT, ROS_DOMAIN_ID=str(DOMAIN), PYTHONUNBUFFERED="1")


def _spawn(args):
    return subprocess.Popen(
        [sys.executable, "-m", *args],
        env=_env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


def examine(bag):
    """(opens, rows agree with metadata, messages, last stamp ns) of a killed bag."""
    from rosbags.highlevel import AnyReader

    t0 = time.monotonic()
    while os.path.exists(os.path.join(bag, ".reserve")) and time.monotonic() - t0 < 30:
        time.sleep(0.05)  # the writer process is closing it
    try:
        counts, last = {}, 0
        with AnyReader([Path(bag)]) as r:
            for c, t, raw in r.messages():
                r.deserialize(raw, c.msgtype)
                counts[c.topic] = counts.get(c.topic, 0) + 1
                last = max(last, t)
        with open(os.path.join(bag, "metadata.yaml")) as f:
            meta = yaml.safe_load(f)["rosbag2_bagfile_information"]
    except Exception as exc:  # noqa: BLE001 - the table says what failed
        return False, False, 0, f"{type(exc).__name__}: {exc}"[:60]
    listed = {
        t["topic_metadata"]["name"]: t["message_count"]
        for t in meta["topics_with_message_count"]
        if t["message_count"]
    }
    return True, listed == counts, sum(counts.values()), last


def one_kill(storage, after, workdir):
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rosgraph_msgs.msg import Clock

    sim_bag, rec_bag = os.path.join(workdir, "sim"), os.path.join(workdir, "rec")
    sim = _spawn(
        [
            "shroudfan_sim.nodes.sim_node",
            "--ros-args",
            "-p", "real_time_factor:=1.0",
            "-p", "initial.h_over_r:=4.0",
            "-p", "command_timeout:=0.0",
            "-p", f"record_bag:={sim_bag}",
            "-p", f"record_storage:={storage}",
        ]
    )  # fmt: skip
    ctx = Context()
    rclpy.init(context=ctx, domain_id=DOMAIN)
    node = rclpy.create_node("kill_clock", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    clocks = []
    node.create_subscription(Clock, "/clock", lambda m: clocks.append(m.clock), 50)
    rec = None
    try:
        t0 = time.monotonic()
        while len(clocks) < 5 and time.monotonic() - t0 < 60:
            ex.spin_once(timeout_sec=0.05)
        rec = _spawn(
            [
                "shroudfan_sim.cli.main", "record", "--out", rec_bag,
                "--duration", "600", "--storage", storage,
            ]
        )  # fmt: skip
        while message_count(rec_bag) == 0 and time.monotonic() - t0 < 120:
            ex.spin_once(timeout_sec=0.05)  # the recording begins with its first messages
        t_start = time.monotonic()
        while time.monotonic() - t_start < after:
            ex.spin_once(timeout_sec=0.02)
        c = clocks[-1]
        sim.send_signal(signal.SIGKILL)
        rec.send_signal(signal.SIGKILL)
        wall_kill = time.time_ns()
        sim_kill = c.sec * 10**9 + c.nanosec
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        for p in (sim, rec):
            if p is not None:
                p.kill()
                p.wait()
    rows = []
    for name, bag, kill in (("sim_node", sim_bag, sim_kill), ("record", rec_bag, wall_kill)):
        opens, agrees, n, last = examine(bag)
        lost = (kill - last) / 1e9 if opens and n else float("nan")
        rows.append((name, opens, agrees, n, lost, last if not opens else ""))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--times", type=int, default=20)
    ap.add_argument("--storage", nargs="+", default=["sqlite3", "mcap"])
    a = ap.parse_args()
    times = np.geomspace(1.0, 60.0, a.times)
    at = ", ".join(f"{t:.1f}" for t in times)
    print(f"load average {os.getloadavg()[0]:.2f}; kills at {at} s into the recordings")
    print(
        f"{'storage':8} {'kill s':>6}  {'bag':8} {'opens':>5} {'agrees':>6} {'msgs':>7} "
        f"{'end→kill s':>10}"
    )
    worst = {}
    for storage in a.storage:
        for after in times:
            with tempfile.TemporaryDirectory() as d:
                for name, opens, agrees, n, lost, why in one_kill(storage, after, d):
                    print(
                        f"{storage:8} {after:6.1f}  {name:8} {opens!s:>5} {agrees!s:>6} "
                        f"{n:7d} {lost:10.3f} {why}",
                        flush=True,
                    )
                    k = (storage, name)
                    ok = opens and agrees and n > 0
                    w = worst.setdefault(k, [0, 0, 0.0])
                    w[0] += ok
                    w[1] += 1
                    w[2] = max(w[2], lost if ok else float("inf"))
    print()
    for (storage, name), (ok, total, lost) in worst.items():
        print(
            f"{storage:8} {name:8}: {ok}/{total} open, agree and hold messages; the last "
            f"message at most {lost:.3f} s before the kill"
        )


if __name__ == "__main__":
    main()
