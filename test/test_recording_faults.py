"""Recordings against full disks and kills, as a busy machine meets them: sim_node's
record_bag and `shroudfan-sim record` with the disk full (a real tmpfs of a few MB when this
machine lets the test mount one, else a file-size limit: the write fails, EFBIG, where the
tmpfs gives ENOSPC), and both SIGKILLed early in a recording.  Every bag is read back with an
independent reader (rosbags) and no recover step.  (bench/bench_kills.py repeats the kills 20
times from 1 s to 60 s.)"""

import contextlib
import os
import resource
import signal
import subprocess
import threading
import time
from pathlib import Path

import pytest
import yaml
from rosutil import Listener, cli_cmd, domain_id, node_cmd, node_env

pytest.importorskip("rclpy")
pytestmark = pytest.mark.ros

from nav_msgs.msg import Odometry  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402

from shroudfan_sim.io.bag_file import message_count  # noqa: E402

SIM = [("real_time_factor", 1.0), ("initial.h_over_r", 4.0), ("command_timeout", 0.0)]


def read_bag(path):
    """({topic: [stamps ns]}, metadata) of a bag: every message deserialised, no recover."""
    from rosbags.highlevel import AnyReader

    got = {}
    with AnyReader([Path(path)]) as r:
        for c, t, raw in r.messages():
            r.deserialize(raw, c.msgtype)
            got.setdefault(c.topic, []).append(t)
    with open(os.path.join(path, "metadata.yaml")) as f:
        meta = yaml.safe_load(f)["rosbag2_bagfile_information"]
    return got, meta


def assert_agrees(path):
    """Rows and metadata.yaml agree, topic for topic; the {topic: [stamps]}."""
    got, meta = read_bag(path)
    counts = {
        t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]
    }
    assert {k: v for k, v in counts.items() if v} == {k: len(v) for k, v in got.items()}
    assert meta["message_count"] == sum(len(v) for v in got.values())
    return got


def writer_done(bag, timeout=30):
    """The bag's writer process has closed it (its reserve file is gone)."""
    t0 = time.monotonic()
    while os.path.exists(os.path.join(bag, ".reserve")) and time.monotonic() - t0 < timeout:
        time.sleep(0.05)
    return not os.path.exists(os.path.join(bag, ".reserve"))


class Output:
    """A process's output, read as it comes (a thread), with the time each line arrived."""

    def __init__(self, proc):
        self.lines = []
        self.proc = proc
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self):
        for line in self.proc.stdout:
            self.lines.append((time.monotonic(), line.rstrip("\n")))

    def wait_for(self, text, timeout):
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            hits = [t for t, line in self.lines if text in line]
            if hits:
                return hits[0]
            time.sleep(0.05)
        return None

    def text(self):
        self.thread.join(timeout=30)
        return "\n".join(line for _, line in self.lines)


def start(cmd, dom, preexec=None):
    proc = subprocess.Popen(
        cmd,
        env=node_env(dom),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        preexec_fn=preexec,
    )
    return proc, Output(proc)


def _file_size_limit(limit):
    def child():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write beyond it fails, EFBIG
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return child


@contextlib.contextmanager
def full_disk(tmp_path, size):
    """(a directory on a file system of ``size`` bytes, None), or (tmp_path, a preexec
    limiting every file a process writes to ``size``) where mounting is not allowed."""
    mnt = tmp_path / "disk"
    mnt.mkdir()
    r = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(mnt)],
        capture_output=True,
        text=True,
    )
    if r.returncode != 0:
        yield tmp_path, _file_size_limit(size)
        return
    try:
        yield mnt, None
    finally:
        subprocess.run(["umount", "-l", str(mnt)], capture_output=True)


def odom_flows(dom, n, timeout=30.0):
    """Whether ``n`` odom messages are heard on ``dom`` (after discovery) within timeout."""
    lis = Listener(dom, "disk_probe")
    lis.listen(Odometry, "odom")
    ok = lis.spin_until(lambda: len(lis.msgs["odom"]) >= n, timeout)
    lis.close()
    return ok


# --- a full disk stops the recording, never the simulation -----------------------------------
@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_a_full_disk_stops_sim_nodes_recording_not_the_simulation(tmp_path, storage):
    dom = domain_id(700 + len(storage))
    with full_disk(tmp_path, 3 << 20) as (disk, preexec):
        bag = disk / "run"
        params = SIM + [("record_bag", str(bag)), ("record_storage", storage)]
        params[0] = ("real_time_factor", 4.0)
        proc, out = start(node_cmd("sim_node", params), dom, preexec)
        try:
            assert out.wait_for("recording stopped", 90), out.text()
            assert odom_flows(dom, 100)  # the simulation goes on
            assert proc.poll() is None
        finally:
            proc.send_signal(signal.SIGINT)
            proc.wait(timeout=30)
        text = out.text()
        assert proc.returncode == 0 and "Traceback" not in text, text
        (line,) = [x for x in text.splitlines() if "recording stopped" in x]
        assert str(bag) in line and "the simulation goes on" in line, line
        got = assert_agrees(bag)  # sqlite3 rows, mcap records and metadata.yaml agree
        assert len(got["/odom"]) > 100
        assert not (bag / ".reserve").exists()


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_a_full_disk_ends_record_with_one_line(tmp_path, storage):
    dom = domain_id(710 + len(storage))
    sim, _ = start(node_cmd("sim_node", SIM[:1] + [("real_time_factor", 4.0)] + SIM[1:]), dom)
    try:
        with full_disk(tmp_path, 2 << 20) as (disk, preexec):
            bag = disk / "rec"
            rec, out = start(
                cli_cmd("record", "--out", bag, "--duration", 120, "--storage", storage),
                dom,
                preexec,
            )
            rec.wait(timeout=150)
            text = out.text()
            assert rec.returncode == 1 and "Traceback" not in text, text
            stops = [x for x in text.splitlines() if "recording stopped" in x]
            assert len(stops) == 1 and str(bag) in stops[0], text
            got = assert_agrees(bag)
            assert len(got["/odom"]) > 50
    finally:
        sim.terminate()
        sim.wait(timeout=30)


# --- kills: every bag opens, without a recover step, and ends at the kill ---------------------
MARGIN = 0.5  # s: the lag of the test's own /clock subscription behind sim_node


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
@pytest.mark.parametrize("after", [1.0, 3.0])
def test_sigkilled_recordings_open_and_end_at_the_kill(tmp_path, storage, after):
    """sim_node (record_bag, sim time) and `record` (wall time) SIGKILLed ``after`` s into
    their recordings: the bags open with rosbags as they are, rows agree with metadata, and
    each ends within 0.5 s of the kill (+ MARGIN for the sim-time bag: the kill's sim time is
    the last /clock this test heard)."""
    dom = domain_id(720 + len(storage) + int(after))
    bag, rec_bag = tmp_path / "sim", tmp_path / "rec"
    params = SIM + [("record_bag", str(bag)), ("record_storage", storage)]
    sim, _ = start(node_cmd("sim_node", params), dom)
    lis = Listener(dom, "kill_probe")
    lis.listen(Clock, "/clock")
    rec = None
    try:
        assert lis.spin_until(lambda: len(lis.msgs["/clock"]) > 5, 60)
        rec, _ = start(
            cli_cmd("record", "--out", rec_bag, "--duration", 120, "--storage", storage), dom
        )
        # the recorder hears its first messages (its bag grows past the empty one)
        t0 = time.monotonic()
        while time.monotonic() - t0 < 60:
            lis.spin(0.1)
            got = message_count(rec_bag)
            if got:
                break
        lis.spin(after)
        clock = lis.msgs["/clock"][-1].clock
        for p in (sim, rec):
            p.kill()
        wall_kill = time.time_ns()
        sim_kill = clock.sec * 10**9 + clock.nanosec
    finally:
        lis.close()
        for p in (sim, rec):
            if p is not None:
                p.kill()
                p.wait(timeout=30)
    for path, end in ((bag, sim_kill - int(MARGIN * 1e9)), (rec_bag, wall_kill)):
        assert writer_done(path), path
        got = assert_agrees(path)
        last = max(t for v in got.values() for t in v)
        assert last >= end - 500_000_000, (path, (end - last) / 1e9)
        odom = got[next(t for t in got if t.endswith("/odom"))]
        assert all(b > a for a, b in zip(odom, odom[1:]))


# --- a recorder that hears nothing says so -------------------------------------------------
def test_a_silent_recording_with_publishers_says_so(tmp_path):
    """A publisher on a recorded topic, no message for 5 s: one warning line."""
    dom = domain_id(730)
    lis = Listener(dom, "mute_publisher")
    lis.publisher(Odometry, "/quiet/odom")  # advertised, never published
    spin = threading.Thread(target=lis.spin, args=(22.0,), daemon=True)
    spin.start()
    try:
        r = subprocess.run(
            # 5 s of silence after a start that takes seconds on a loaded machine
            cli_cmd("record", "--out", tmp_path / "q", "--duration", 15, "--namespace", "quiet"),
            env=node_env(dom),
            capture_output=True,
            text=True,
            timeout=60,
        )
    finally:
        spin.join()
        lis.close()
    assert r.returncode == 0, r.stderr
    (line,) = [x for x in r.stderr.splitlines() if "nothing heard" in x]
    assert "/quiet/odom" in line and "publishers" in line, r.stderr


# --- a recording carries every topic --------------------------------------------------------
def test_recordings_carry_every_topic_and_the_inputs(tmp_path):
    """The launcher's nodes (sim_node with record_bag, trim_node, the autopilot) and
    `record` beside them: `record` holds every topic that had a publisher, sim_node's bag
    every topic sim_node publishes and its input /controls; every message decodes."""
    from shroudfan_sim.nodes import record

    dom = domain_id(740)
    sim_bag, rec_bag = tmp_path / "sim", tmp_path / "rec"
    lis = Listener(dom, "topic_probe")
    rec, _ = start(cli_cmd("record", "--out", rec_bag, "--duration", 120), dom)
    ros, ros_out = start(cli_cmd("ros", "--duration", 8, "--record-bag", sim_bag), dom)
    heard, sim_pubs = {}, set()  # topic: messages the probe heard (its own subscriptions)
    try:
        t0 = time.monotonic()
        while ros.poll() is None and time.monotonic() - t0 < 150:
            lis.spin(0.5)
            for name, types in lis.node.get_topic_names_and_types():
                if name in heard or name in ("/rosout", "/parameter_events"):
                    continue
                if not lis.node.count_publishers(name):
                    continue
                heard[name] = []
                lis.node.create_subscription(
                    record._msg_class(types[0]),
                    name,
                    lambda m, n=name: heard[n].append(m),
                    record.subscription_qos(lis.node.get_publishers_info_by_topic(name)),
                    raw=True,
                )
            try:
                sim_pubs |= {
                    n for n, _ in lis.node.get_publisher_names_and_types_by_node("sim_node", "/")
                }
            except Exception:  # noqa: BLE001 - sim_node not discovered yet, or gone
                pass
        assert ros.wait(timeout=30) == 0, ros_out.text()
    finally:
        lis.close()
        rec.send_signal(signal.SIGINT)
        rec.wait(timeout=30)
        if ros.poll() is None:
            ros.kill()
    sim_pubs -= {"/rosout", "/parameter_events"}
    published = {n for n, m in heard.items() if m}
    assert {"/imu", "/range", "/fix", "/wind/applied", "/controls", "/odom"} <= published
    got_rec = assert_agrees(rec_bag)
    assert published <= set(got_rec), published - set(got_rec)
    got_sim = assert_agrees(sim_bag)
    assert sim_pubs | {"/controls"} <= set(got_sim), (sim_pubs | {"/controls"}) - set(got_sim)
    assert len(got_sim["/controls"]) > 100


def test_a_topic_named_before_its_publisher_is_heard_with_the_publishers_qos():
    """Found by a suite run: `record --topics all` beside the main job recorded no /tf_static.
    Its name was in the graph (a subscriber's) before its latched publisher was, so record
    subscribed volatile and best effort and never heard the one message.  Now a name without a
    publisher waits; once the publisher is seen, the subscription takes its QoS (transient
    local) and the latched message comes."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    from shroudfan_sim.nodes import record

    dom = domain_id(746)
    early, pub_side, rec = Listener(dom, "early_sub"), Listener(dom, "latched_pub"), None
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    written = []

    class Writes:  # what the bag writer is handed (the writer itself: the tests above)
        def write_raw(self, topic, msgtype, data, stamp):
            written.append(topic)

    try:
        early.node.create_subscription(String, "/latched", lambda m: None, latched)
        rec = Listener(dom, "recorder")
        topics = record._Topics(rec.node, Writes(), "", "all", log=lambda text: None)
        assert rec.spin_until(
            lambda: "/latched" in dict(rec.node.get_topic_names_and_types()), 30
        )
        topics.discover()
        assert "/latched" not in topics.subs  # no publisher yet: no subscription
        p = pub_side.node.create_publisher(String, "/latched", latched)
        p.publish(String(data="the one message"))
        assert rec.spin_until(
            lambda: rec.node.count_publishers("/latched") > 0 and bool(topics.discover() or 1)
            and "/latched" in topics.subs and "/latched" in written, 30
        ), (sorted(topics.subs), written)
    finally:
        for side in (early, pub_side, rec):
            if side is not None:
                side.close()
