"""nodes/common.py: a failing callback is reported and stops the node with exit code 1 (it
used to be swallowed by the spinning thread); a clean shutdown stays silent (exit code 0).
Real rclpy nodes in this process, on a private domain."""

import sys
import textwrap

from rosutil import domain_id, run

SCRIPT = textwrap.dedent(
    """
    import sys
    import rclpy
    from shroudfan_sim.nodes.common import spin_until_shutdown

    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node("failing_callback_test")
    ticks = []

    def tick():
        ticks.append(1)
        if sys.argv[1] == "raise" and len(ticks) == 3:
            raise RuntimeError("deliberate failure in a timer callback")
        if sys.argv[1] == "stop" and len(ticks) == 3:
            rclpy.try_shutdown()

    node.create_timer(0.05, tick)
    sys.exit(spin_until_shutdown(node))
    """
)


def _run(mode, salt):
    return run([sys.executable, "-c", SCRIPT, mode], domain_id(salt), 60)


def test_a_raising_callback_is_logged_and_exits_non_zero():
    r = _run("raise", 71)
    assert r.returncode == 1, r.stdout + r.stderr
    out = r.stdout + r.stderr
    assert "a callback raised, the node stops" in out
    assert "RuntimeError: deliberate failure in a timer callback" in out  # the traceback


def test_a_clean_shutdown_exits_zero_quietly():
    r = _run("stop", 72)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "Traceback" not in r.stdout + r.stderr and "callback raised" not in r.stdout + r.stderr
