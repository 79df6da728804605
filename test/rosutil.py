"""Helpers for the node tests: real processes, real messages, a private ROS domain."""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import time

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")


def domain_id(salt):
    """A ROS_DOMAIN_ID of this test process (so parallel runs do not cross-talk): under
    pytest-xdist each worker draws from its own block of 1-100 (worker gwK of N: block K of
    N), so two tests running at once on two workers never share a domain."""
    worker = os.environ.get("PYTEST_XDIST_WORKER", "")
    count = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1") or 1)
    k = int(worker[2:]) if worker.startswith("gw") and worker[2:].isdigit() else 0
    size = 100 // max(count, 1)
    return 1 + k * size + (os.getpid() * 7 + salt) % size


def node_env(domain, extra_env=None):
    """The environment of a process the tests start: its ROS domain (if given), this source
    tree, unbuffered output."""
    env = dict(os.environ, PYTHONPATH=ROOT, PYTHONUNBUFFERED="1")
    if domain is not None:
        env["ROS_DOMAIN_ID"] = str(domain)
    env.update(extra_env or {})
    return env


def node_cmd(module, params=(), ros_args=()):
    """``python -m shroudfan_sim.nodes.MODULE --ros-args -p k:=v ... ROS_ARGS``."""
    cmd = [sys.executable, "-m", f"shroudfan_sim.nodes.{module}"]
    if params or ros_args:
        cmd.append("--ros-args")
        for k, v in params:
            cmd += ["-p", f"{k}:={v}"]
        cmd += [str(a) for a in ros_args]
    return cmd


def start_node(module, domain, params=(), extra_env=None, ros_args=()):
    """A node as a process on ``domain`` (stdout and stderr together)."""
    return subprocess.Popen(
        node_cmd(module, params, ros_args),
        env=node_env(domain, extra_env),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def cli_cmd(*args):
    """``python -m shroudfan_sim.cli.main ARGS`` (the shroudfan-sim command of this tree)."""
    return [sys.executable, "-m", "shroudfan_sim.cli.main", *(str(a) for a in args)]


def start_cli(domain, *args):
    """``shroudfan-sim ARGS`` as a process on ``domain`` (stdout and stderr together)."""
    return subprocess.Popen(
        cli_cmd(*args),
        env=node_env(domain),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def run(cmd, domain=None, timeout=120):
    """Run ``cmd`` to its end (on ``domain``); its CompletedProcess (text output captured)."""
    return subprocess.run(
        cmd, env=node_env(domain), capture_output=True, text=True, timeout=timeout
    )


def alive(pid):
    """Whether process ``pid`` runs (a zombie does not)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[1].split()[0] != "Z"
    except OSError:
        return False


def stop(proc, timeout=10):
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.stdout.read() if proc.stdout else ""


@contextlib.contextmanager
def node_and_listener(module, domain, params=(), name="test_listener"):
    """A node process and an in-process listener on one domain, both cleaned up."""
    proc = start_node(module, domain, params)
    lis = Listener(domain, name)
    try:
        yield proc, lis
    finally:
        lis.close()
        stop(proc)


class Listener:
    """An in-process rclpy node recording what it hears."""

    def __init__(self, domain, name="test_listener"):
        import rclpy
        from rclpy.context import Context

        self.rclpy = rclpy
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node(name, context=self.ctx)
        from rclpy.executors import SingleThreadedExecutor

        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.msgs = {}

    def listen(self, msg_type, topic, qos=1000):
        """Keep every message of ``topic``: a reader that falls behind by more than its
        depth (KEEP_LAST) loses the oldest, and a test process starved by a loaded machine
        falls behind a node publishing at 100-400 Hz by hundreds (the tests that compare
        stamps or count messages want them all)."""
        self.msgs[topic] = []
        self.node.create_subscription(
            msg_type, topic, lambda m, t=topic: self.msgs[t].append(m), qos
        )

    def publisher(self, msg_type, topic):
        return self.node.create_publisher(msg_type, topic, 10)

    def spin(self, seconds):
        t0 = time.monotonic()
        while time.monotonic() - t0 < seconds:
            self.ex.spin_once(timeout_sec=0.01)

    def spin_until(self, cond, timeout=15.0):
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            self.ex.spin_once(timeout_sec=0.01)
            if cond():
                return True
        return False

    def call(self, srv_type, name, request, timeout=10.0):
        cli = self.node.create_client(srv_type, name)
        assert cli.wait_for_service(timeout_sec=timeout), f"service {name} not available"
        fut = cli.call_async(request)
        self.spin_until(fut.done, timeout)
        assert fut.done(), f"{name} did not answer"
        return fut.result()

    def close(self):
        self.ex.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.ctx)


def stamp(m):
    from shroudfan_sim.nodes.common import stamp_seconds  # the one conversion, as the nodes use it

    return stamp_seconds(m)


def diag_values(arr, suffix):
    for s in arr.status:
        if s.name.endswith(suffix):
            return {k.key: k.value for k in s.values}, s
    return None, None
