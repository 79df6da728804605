"""The ROS interface as a ROS user meets it, its recordings and its trims:
bags, parameters through the parameter services, sim.yaml, namespaces, start-up errors,
divergence, kills.  Real processes, real messages."""

import json
import math
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from rosutil import (
    ROOT,
    Listener,
    alive,
    cli_cmd,
    domain_id,
    node_cmd,
    node_env,
    run,
    start_cli,
    start_node,
    stamp,
    stop,
)

pytest.importorskip("rclpy")
pytestmark = pytest.mark.ros

from nav_msgs.msg import Odometry  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from std_srvs.srv import SetBool, Trigger  # noqa: E402

from shroudfan_sim.nodes.sim_parameters import PARAMETERS  # noqa: E402

SIM_TOPICS = {"odom", "wrench", "wrench/hull", "wrench/rotors", "wrench/contact", "rotor_inflow"}


def read_bag(path):
    """{topic: [deserialised messages]} of every message of a bag, and its metadata text."""
    from pathlib import Path

    from rosbags.highlevel import AnyReader

    got = {}
    with AnyReader([Path(path)]) as r:
        for c, _, raw in r.messages():
            got.setdefault(c.topic, []).append(r.deserialize(raw, c.msgtype))
    return got, open(os.path.join(path, "metadata.yaml")).read()


def run_sim(dom, params, ns=None):
    return start_node("sim_node", dom, params, ros_args=["-r", f"__ns:={ns}"] if ns else ())


def wait_for_odom(dom, topic="odom", n=20, timeout=60):
    lis = Listener(dom, "bag_probe")
    lis.listen(Odometry, topic)
    ok = lis.spin_until(lambda: len(lis.msgs[topic]) >= n, timeout)
    lis.close()
    return ok


# --- 1, 2: bags of both paths, every message of every topic decodes, names qualified ----------
@pytest.mark.parametrize("storage,ns", [("sqlite3", None), ("mcap", "/uav1")])
def test_sim_node_bag_every_message_decodes(tmp_path, storage, ns):
    bag = tmp_path / "run"
    dom = domain_id(300 + len(storage))
    proc = run_sim(
        dom,
        [
            ("real_time_factor", 4.0),
            ("record_bag", str(bag)),
            ("record_storage", storage),
            ("initial.h_over_r", 4.0),
            ("command_timeout", 0.0),
        ],
        ns=ns,
    )
    try:
        assert wait_for_odom(dom, (ns or "") + "/odom" if ns else "odom", n=50)
    finally:
        proc.send_signal(signal.SIGINT)
        out = proc.communicate(timeout=30)[0]
    assert proc.returncode == 0 and "Traceback" not in out, out
    got, meta = read_bag(bag)
    prefix = ns or ""
    assert {prefix + "/" + t for t in SIM_TOPICS} | {"/clock", "/diagnostics"} <= set(got)
    assert all(t.startswith("/") for t in got)
    assert len(got[prefix + "/rotor_inflow"]) >= 50  # 580-byte blobs used to fail here
    inflow = got[prefix + "/rotor_inflow"][-1]
    assert len(inflow.name) == len(inflow.position) == 24 and inflow.name[5] == "h_over_r"
    assert got[prefix + "/odom"][-1].pose.pose.position.z == pytest.approx(2.2, abs=0.05)
    # under a namespace the body frame is prefixed (frame_prefix auto): uav1/base_link
    fp = prefix.lstrip("/") + "/" if ns else ""
    assert got[prefix + "/odom"][-1].child_frame_id == fp + "base_link"
    # TF, decoded as Jazzy's tf2_msgs/msg/TFMessage: odom -> base_link with every odom, the
    # sensor mounts once
    tf = got["/tf"]
    assert len(tf) == len(got[prefix + "/odom"])
    assert {(t.header.frame_id, t.child_frame_id) for m in tf for t in m.transforms} == {
        ("odom", fp + "base_link")
    }
    assert tf[-1].transforms[0].transform.translation.z == pytest.approx(
        got[prefix + "/odom"][-1].pose.pose.position.z
    )
    (static,) = got["/tf_static"]
    assert {t.child_frame_id for t in static.transforms} == {
        fp + f for f in ("imu_link", "range_link", "gps_link")
    }
    assert "ros_distro: jazzy" in meta


# kills and full disks: test_recording_faults.py


def test_record_command_every_message_decodes(tmp_path):
    dom = domain_id(310)
    proc = run_sim(
        dom,
        [("real_time_factor", 1.0), ("initial.h_over_r", 4.0), ("command_timeout", 0.0)],
        ns="/uav1",
    )
    bag = tmp_path / "rec"
    try:
        assert wait_for_odom(dom, "/uav1/odom", n=5)
        r = run(cli_cmd("record", "--out", bag, "--duration", 4, "--namespace", "uav1"), dom)
        assert r.returncode == 0, r.stderr
    finally:
        stop(proc)
    got, meta = read_bag(bag)
    assert {"/uav1/" + t for t in SIM_TOPICS} | {"/clock"} <= set(got)
    # more than half a second of it, in order (a loaded CI machine recorded exactly 100 of
    # the 400 the 4 s asked for: the recorder's start-up and discovery take part of them)
    inflow = got["/uav1/rotor_inflow"]
    t = np.array([stamp(m) for m in inflow])
    assert len(inflow) > 50 and np.all(np.diff(t) > 0.005), (len(inflow), np.diff(t).min())
    assert "ros_distro: jazzy" in meta


def test_recorder_sigterm_and_sigint_exit_cleanly(tmp_path):
    dom = domain_id(330)
    for k, sig in enumerate((signal.SIGTERM, signal.SIGINT)):
        out = tmp_path / f"b{k}"
        p = start_cli(dom, "record", "--out", out, "--duration", 60)
        time.sleep(3.0)
        p.send_signal(sig)
        text = p.communicate(timeout=20)[0]
        assert p.returncode == 0 and "Traceback" not in text, text
        assert (out / "metadata.yaml").exists()


def test_recover_tool_on_a_torn_mcap(tmp_path):
    from shroudfan_sim.nodes import wire
    from shroudfan_sim.io.recorder import BagRecorder

    bag = tmp_path / "torn"
    b = BagRecorder(str(bag), storage="mcap")
    od = wire.odometry("odom", "base_link")
    for i in range(200):
        b.write_raw("/odom", "nav_msgs/msg/Odometry", od.pack(i, 0, range(7), range(6)), i * 10**7)
    b.flush()
    f = bag / "torn.mcap"
    with open(f, "ab") as fh:
        fh.write(b"\x06" + (10**6).to_bytes(8, "little") + b"partial")  # a chunk torn by a kill
    r = run([sys.executable, "-m", "shroudfan_sim.io.recorder", "recover", str(bag)], timeout=60)
    assert r.returncode == 0, r.stderr
    got, _ = read_bag(bag)
    assert len(got["/odom"]) == 200


# --- 3, 4, parameters through the parameter services ------------------------------------------
def _pv(value):
    from rcl_interfaces.msg import ParameterType, ParameterValue

    if isinstance(value, bool):
        return ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=value)
    if isinstance(value, int):
        return ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=value)
    if isinstance(value, float):
        return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
    return ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)


def set_param(lis, node, name, value):
    from rcl_interfaces.msg import Parameter
    from rcl_interfaces.srv import SetParameters

    r = lis.call(
        SetParameters,
        f"{node}/set_parameters",
        SetParameters.Request(parameters=[Parameter(name=name, value=_pv(value))]),
        timeout=20,
    )
    return r.results[0]


def get_params(lis, node, names):
    from rcl_interfaces.srv import GetParameters
    from rclpy.parameter import parameter_value_to_python

    r = lis.call(
        GetParameters,
        f"{node}/get_parameters",
        GetParameters.Request(names=list(names)),
        timeout=20,
    )
    return {n: parameter_value_to_python(v) for n, v in zip(names, r.values)}


@pytest.mark.serial  # wall-clock timing: the sim rate at real-time factors 1 and 4
def test_sim_node_parameters_through_the_services():
    from rcl_interfaces.srv import DescribeParameters

    from shroudfan_sim.scenarios.scenario import sim_defaults

    dom = domain_id(340)
    proc = start_node(
        "sim_node",
        dom,
        [
            ("real_time_factor", 1),
            ("command_timeout", 0),  # integer literals
            ("rate_hz", 400),
        ],
    )
    lis = Listener(dom, "param_client")
    try:
        lis.listen(Odometry, "odom")
        assert lis.spin_until(lambda: len(lis.msgs["odom"]) > 5, 60), stop(proc)
        # described: a unit in the text, a range, read-only for the start-only ones
        names = list(PARAMETERS)
        d = lis.call(
            DescribeParameters,
            "/sim_node/describe_parameters",
            DescribeParameters.Request(names=names),
            timeout=20,
        ).descriptors
        desc = dict(zip(names, d))
        assert "Hz" in desc["rate_hz"].description and desc["rate_hz"].read_only
        assert desc["rate_hz"].floating_point_range[0].to_value == 4000.0
        assert (
            not desc["real_time_factor"].read_only
            and desc["real_time_factor"].floating_point_range
        )
        for n, s in PARAMETERS.items():
            assert desc[n].description and desc[n].read_only == (not s.live), n
        # the declared defaults are config/sim.yaml's (the ones not overridden here)
        file = sim_defaults()
        assert set(file) == set(PARAMETERS)
        vals = get_params(lis, "/sim_node", names)
        for n in names:
            if n not in ("real_time_factor", "command_timeout", "rate_hz"):
                assert vals[n] == file[n], n
        assert vals["rate_hz"] == 400.0 and isinstance(vals["rate_hz"], float)
        # invalid values refused, with a reason
        for name, value in (
            ("failsafe", "bogus"),
            ("real_time_factor", -1.0),
            ("rate_hz", 333.0),
            ("command_timeout", -1.0),
            ("initial.mode", "flying"),
            ("publish_rate_hz", 33.0),
            ("real_time_factor", "fast"),
            ("publish_rate_hz", 0.001),
        ):
            r = set_param(lis, "/sim_node", name, value)
            assert not r.successful and r.reason, (name, value)
        assert get_params(lis, "/sim_node", ["failsafe"])["failsafe"] == "hold_trim"
        # valid ones applied live; an INTEGER for a double
        # (ros2 param set /sim_node real_time_factor 4)

        def sim_rate(seconds=1.5):
            lis.msgs["odom"].clear()
            lis.spin(seconds)
            od = lis.msgs["odom"]
            return (stamp(od[-1]) - stamp(od[0])) / seconds

        assert sim_rate() == pytest.approx(1.0, abs=0.25)
        r = set_param(lis, "/sim_node", "real_time_factor", 4)
        assert r.successful, r.reason
        assert sim_rate() == pytest.approx(4.0, rel=0.25)
        assert set_param(lis, "/sim_node", "publish_rate_hz", 50).successful
        lis.msgs["odom"].clear()
        lis.spin(1.0)
        ts = [stamp(m) for m in lis.msgs["odom"]]
        # the last ten intervals at the new rate (the first messages heard may still be ones
        # published at 100 Hz before the change: a loaded CI run delivered such a pair 10 ms
        # apart after the clear)
        assert len(ts) > 12 and np.allclose(np.diff(ts[-11:]), 0.02, atol=1e-6), np.diff(ts)
        for name, value in (
            ("failsafe", "hold_last"),
            ("command_timeout", 2),
            ("lockstep", False),
            ("warn_throttle_s", 5),
        ):
            assert set_param(lis, "/sim_node", name, value).successful, name
        assert get_params(lis, "/sim_node", ["failsafe"])["failsafe"] == "hold_last"
        # ~/reset keeps the pause state
        assert lis.call(SetBool, "/sim_node/pause", SetBool.Request(data=True)).success
        r = lis.call(Trigger, "/sim_node/reset", Trigger.Request())
        assert r.success and "paused" in r.message
        lis.spin(0.3)
        lis.msgs["odom"].clear()
        lis.spin(1.2)
        assert (
            lis.msgs["odom"] and max(stamp(m) for m in lis.msgs["odom"]) < 0.05
        )  # paused at t = 0
    finally:
        lis.close()
        out = stop(proc)
    assert "Traceback" not in out


def test_trim_node_parameters_and_concurrent_solve_condition():
    from rcl_interfaces.msg import Parameter
    from rcl_interfaces.srv import DescribeParameters, SetParametersAtomically

    from shroudfan_sim.nodes.trim_client import request_trim

    dom = domain_id(350)
    proc = start_node("trim_node", dom, [("speed", 5)])  # an integer literal at start
    lis = Listener(dom, "trim_param_client")
    try:
        assert lis.node.create_client(Trigger, "/trim_node/solve").wait_for_service(
            timeout_sec=60
        ), stop(proc)
        r = set_param(lis, "/trim_node", "speed", 10)  # ros2 param set /trim_node speed 10
        assert r.successful, r.reason
        for name, value in (
            ("speed", 61.0),
            ("speed", float("nan")),
            ("ground_inclination", 3.0),
            ("flight_path", 1e9),
            ("heading", float("inf")),
        ):
            r = set_param(lis, "/trim_node", name, value)
            assert not r.successful and name in r.reason
        d = lis.call(
            DescribeParameters,
            "/trim_node/describe_parameters",
            DescribeParameters.Request(names=["speed", "heading"]),
            timeout=20,
        ).descriptors
        assert "m/s" in d[0].description and "ENU" in d[1].description
        # the condition carried by the request: refused values named in the JSON reason
        for name, value in (
            ("speed", float("nan")),
            ("ground_inclination", 3.0),
            ("flight_path", 1e9),
            ("bogus", 1.0),
        ):
            req = SetParametersAtomically.Request(
                parameters=[Parameter(name=name, value=_pv(value))]
            )
            res = lis.call(
                SetParametersAtomically, "/trim_node/solve_condition", req, timeout=30
            ).result
            assert not res.successful and name in json.loads(res.reason)["reason"]
            # as `ros2 service call` prints it (repr), still JSON (a ' was printed \')
            assert name in json.loads(repr(res.reason)[1:-1])["reason"]
        # heading is ENU yaw: facing north at 10 m/s is NED heading 0;
        # nose down is REP 103 pitch > 0
        t = request_trim(
            lis.node, speed=10.0, h_over_r=1.0, heading=math.pi / 2, executor=lis.ex, timeout=60
        )
        assert t["converged"] and t["condition"]["heading"] == pytest.approx(0.0, abs=1e-9)
        assert t["rep103"]["yaw"] == pytest.approx(math.pi / 2, abs=1e-6)
        assert t["attitude"]["pitch"] < 0 < t["rep103"]["pitch"] and "paper" in t["paper_axes"]
    finally:
        lis.close()
    # 4 concurrent clients, 100 requests, each checking that it got its own condition
    results = []

    def client(k):
        c = Listener(dom, f"trim_client_{k}")
        try:
            for i in range(25):
                v = float(k * 7 + i % 20)
                try:
                    d = request_trim(c.node, speed=v, h_over_r=2.0, executor=c.ex, timeout=60)
                    results.append(d["request"]["speed"] == v and d["condition"]["speed"] == v)
                except Exception as exc:  # noqa: BLE001 - counted as a failure
                    results.append(repr(exc))
        finally:
            c.close()

    threads = [threading.Thread(target=client, args=(k,)) for k in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join(timeout=300)
    out = stop(proc)
    assert len(results) == 100 and all(r is True for r in results), [
        r for r in results if r is not True
    ][:3]
    assert "Traceback" not in out
    print(f"concurrent trim requests: {sum(r is True for r in results)}/100 succeeded")


# --- 3: namespaced start, defaults from the file ----------------------------------------------
def test_params_file_applies_under_a_namespace(tmp_path):
    src = open(os.path.join(ROOT, "config", "sim.yaml")).read()
    f = tmp_path / "sim.yaml"
    f.write_text(
        src.replace("h_over_r: 5.4545", "h_over_r: 8").replace(
            "real_time_factor: 1.0", "real_time_factor: 2"
        )
    )
    dom = domain_id(360)
    proc = start_node("sim_node", dom, ros_args=["--params-file", f, "-r", "__ns:=/uav1"])
    lis = Listener(dom)
    try:
        lis.listen(Odometry, "/uav1/odom")
        assert lis.spin_until(lambda: len(lis.msgs["/uav1/odom"]) > 5, 60)
        assert lis.msgs["/uav1/odom"][-1].pose.pose.position.z == pytest.approx(8 * 0.55, abs=0.02)
        assert get_params(lis, "/uav1/sim_node", ["real_time_factor"])["real_time_factor"] == 2.0
    finally:
        lis.close()
        out = stop(proc)
    assert "Traceback" not in out


# --- 7: after a divergence /clock runs on, odom is not repeated as news -----------------------
def test_divergence_keeps_the_clock_running(tmp_path):
    src = open(os.path.join(ROOT, "config", "vehicle.yaml")).read()
    cfg = tmp_path / "vehicle.yaml"
    cfg.write_text(src.replace("rate_max: {value: 6.0", "rate_max: {value: 0.02"))
    from sensor_msgs.msg import JointState

    dom = domain_id(370)
    proc = start_node(
        "sim_node",
        dom,
        [
            ("vehicle_config", str(cfg)),
            ("real_time_factor", 1.0),
            ("command_timeout", 0.0),
            ("initial.h_over_r", 6.0),
        ],
    )
    lis = Listener(dom)
    try:
        lis.listen(Odometry, "odom")
        lis.listen(Clock, "/clock")
        pub = lis.publisher(JointState, "controls")
        assert lis.spin_until(lambda: len(lis.msgs["odom"]) > 0, 60)
        js = JointState(name=["longitudinal_cyclic"], position=[0.26])
        pub.publish(js)
        frozen = lambda: (
            len(lis.msgs["odom"]) > 2
            and stamp(lis.msgs["odom"][-1]) == stamp(lis.msgs["odom"][-2])
        )  # noqa
        lis.spin(3.0)
        n = len(lis.msgs["odom"])
        t_odom = stamp(lis.msgs["odom"][-1])
        lis.msgs["/clock"].clear()
        lis.spin(1.5)
        if (
            len(lis.msgs["odom"]) - n > 100
        ):  # not diverged with this vehicle file: nothing to check
            pytest.skip("the vehicle did not diverge")
        assert len(lis.msgs["odom"]) == n and not frozen()  # no repeats of the frozen state
        clocks = [c.clock.sec + 1e-9 * c.clock.nanosec for c in lis.msgs["/clock"]]
        assert clocks and clocks[-1] > t_odom + 1.0  # sim time goes on
    finally:
        lis.close()
        stop(proc)


# --- 8: start-up errors: exit 2, one line naming the key or file, no traceback ----------------
def _start(args, dom, timeout=60):
    p = run(node_cmd("sim_node", ros_args=args), dom, timeout)
    return p.returncode, p.stdout + p.stderr


def test_startup_errors_exit_2_naming_the_cause(tmp_path):
    bad_yaml = tmp_path / "bad.yaml"
    bad_yaml.write_text("/**:\n  ros__parameters:\n    rate_hz: [400\n")
    text_for_double = tmp_path / "text.yaml"
    text_for_double.write_text("/**:\n  ros__parameters:\n    rate_hz: fast\n")
    binary = tmp_path / "vehicle.bin"
    binary.write_bytes(bytes(range(256)) * 4)
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    cases = [
        (["--params-file", str(bad_yaml)], "bad.yaml"),
        (["--params-file", str(tmp_path / "missing.yaml")], "missing.yaml"),
        (["--params-file", str(text_for_double)], "rate_hz"),
        (["-p", f"record_bag:={ro}/bag"], "record_bag" if os.geteuid() == 0 else f"{ro}"),
        (["-p", f"vehicle_config:={binary}"], "vehicle.bin"),
        (["-p", "initial.x:=.nan"], "initial.x"),
        (["-p", "initial.x:=.inf"], "initial.x"),
        (["-p", "rate_hz:=1000000000.0"], "rate_hz"),
        (["-p", "failsafe:=bogus"], "failsafe"),
    ]
    if os.geteuid() == 0:  # root writes anywhere: an impossible path instead
        cases[3] = (["-p", "record_bag:=/proc/nope/bag"], "/proc/nope")
    dom = domain_id(380)
    for args, key in cases:
        rc, out = _start(args, dom)
        assert rc == 2 and key in out and "Traceback" not in out, (args, rc, out)
        assert len([ln for ln in out.splitlines() if "refusing" in ln]) >= 1


def test_integer_parameters_file_starts(tmp_path):
    f = tmp_path / "int.yaml"
    f.write_text(
        "/**:\n  ros__parameters:\n    rate_hz: 400\n    real_time_factor: 2\n"
        "    initial:\n      h_over_r: 4\n"
    )
    dom = domain_id(390)
    proc = start_node("sim_node", dom, ros_args=["--params-file", f])
    try:
        assert wait_for_odom(dom, n=5)
    finally:
        out = stop(proc)
    assert "Traceback" not in out


# --- interruptible pacing ----------------------------------------------------
@pytest.mark.serial  # wall-clock timing
def test_sigterm_is_served_at_once_with_slow_pacing():
    dom = domain_id(395)
    proc = start_node(
        "sim_node",
        dom,
        [
            ("rate_hz", 400.0),
            ("publish_rate_hz", 1.0),
            ("real_time_factor", 0.01),
            ("command_timeout", 0.0),
        ],
    )
    lis = Listener(dom, "pacing_probe")
    try:
        assert lis.node.create_client(SetBool, "/sim_node/pause").wait_for_service(timeout_sec=60)
        lis.close()
        time.sleep(1.0)  # inside a 100 s pacing wait
        t0 = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)
        assert time.monotonic() - t0 < 20.0  # one pacing wait here is 100 s
        assert proc.returncode == 0
    finally:
        stop(proc)


# --- the launcher takes its children with it ---------------------------------
def _children(pid):
    out = subprocess.run(
        ["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True, text=True
    ).stdout
    return [int(x) for x in out.split()]


@pytest.mark.slow
def test_sigkilled_launcher_takes_its_nodes_along():
    dom = domain_id(398)
    p = start_cli(dom, "ros", "--no-autopilot", "--duration", 600)
    try:
        t0 = time.monotonic()
        kids = []
        while time.monotonic() - t0 < 30 and len(kids) < 2:
            kids = _children(p.pid)
            time.sleep(0.2)
        assert len(kids) == 2
        time.sleep(3.0)
        p.kill()
        p.wait()
        t0 = time.monotonic()
        while time.monotonic() - t0 < 20 and any(alive(k) for k in kids):
            time.sleep(0.2)
        assert not any(alive(k) for k in kids)
    finally:
        for k in _children(p.pid):
            os.kill(k, signal.SIGKILL)


# The node side of a launcher's death, many times over.  A node whose launcher is SIGKILLed
# gets a burst of SIGTERMs (PR_SET_PDEATHSIG fires again each time the dying launcher hands it
# on to another of its threads).  The stop handler set a threading.Event, whose lock a second
# SIGTERM found held by the first handler in the same thread: the node hung for good (the
# test above failed so on a CI run; 5 of 20 nodes hung here with a 64-thread launcher).
_STOPPABLE_NODE = """
import sys
import rclpy
from shroudfan_sim.nodes.common import spin_until_shutdown
rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
node = rclpy.create_node("stoppable")
print("ready", flush=True)
sys.exit(spin_until_shutdown(node))
"""
_LAUNCHER_WITH_THREADS = """
import os, signal, sys, threading
from shroudfan_sim.nodes.launcher import _spawn
hold = threading.Event()
for _ in range(64):
    threading.Thread(target=hold.wait, daemon=True).start()
kids = [_spawn([sys.executable, "-c", sys.argv[1]]) for _ in range(4)]
print(" ".join(str(k.pid) for k in kids), flush=True)
sys.stdin.readline()
os.kill(os.getpid(), signal.SIGKILL)
"""


@pytest.mark.slow
def test_nodes_end_on_the_burst_of_sigterms_of_a_killed_launcher():
    env = node_env(domain_id(397))
    hung = 0
    for _ in range(5):
        launcher = subprocess.Popen(
            [sys.executable, "-c", _LAUNCHER_WITH_THREADS, _STOPPABLE_NODE],
            env=env,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        kids = [int(k) for k in launcher.stdout.readline().split()]
        try:
            assert len(kids) == 4
            ready = 0  # the four write to one pipe: their lines can interleave
            while ready < len(kids):
                line = launcher.stdout.readline()
                assert line, "a node ended before it was ready"
                ready += line.count("ready")
            launcher.stdin.write("\n")
            launcher.stdin.flush()
            launcher.wait(timeout=10)
            t0 = time.monotonic()
            while time.monotonic() - t0 < 10 and any(alive(k) for k in kids):
                time.sleep(0.1)
            hung += sum(alive(k) for k in kids)
        finally:
            for k in kids:
                if alive(k):
                    os.kill(k, signal.SIGKILL)
    assert hung == 0


# --- 6: `make run` shows the whole scenario: the launcher's duration is sim time --------------
@pytest.mark.slow
def test_launcher_runs_to_the_end_in_sim_time():
    dom = domain_id(399)
    r = run(cli_cmd("ros", "--no-autopilot", "--duration", 4, "--real-time-factor", 2), dom, 240)
    assert r.returncode == 0, r.stdout + r.stderr
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith("t ")]
    assert lines and float(lines[-1].split()[1]) >= 3.0, r.stdout
    assert "Traceback" not in r.stdout + r.stderr
