"""sim_node's main loop in this process, with real rclpy nodes: the stop event of
spin_in_background is set when the node's context shuts down (the loop asks it alone, not
rclpy.ok() every period), and a publish period puts on the wire what is subscribed, each
topic as soon as its first subscriber is seen, with the one stamp of the period."""

import struct
import threading
import time

import pytest
from rosutil import Listener, domain_id

pytest.importorskip("rclpy")


def _context(dom):
    import rclpy

    ctx = rclpy.Context()
    rclpy.init(
        context=ctx, domain_id=dom, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO
    )
    return ctx


def _in_thread(fn):
    """fn() in a thread that is not the main one (spin_in_background installs its SIGTERM
    and SIGINT handlers only from the main thread: pytest's are left alone)."""
    got = []
    th = threading.Thread(target=lambda: got.append(fn()))
    th.start()
    th.join(10.0)
    assert got, "fn did not return within 10 s"
    return got.pop()


def test_the_stop_event_is_set_when_the_context_shuts_down():
    """(found: sim_node's loop asked stop.is_set() or not rclpy.ok() every publish period,
    rclpy.ok() taking two locks each time; the stop event now carries the shutdown)"""
    import rclpy

    from shroudfan_sim.nodes.common import spin_in_background

    ctx = _context(domain_id(1401))
    node = rclpy.create_node("stop_on_shutdown", context=ctx)
    ex, th, stop = _in_thread(lambda: spin_in_background(node))
    try:
        time.sleep(0.2)
        assert not stop.is_set()  # spinning, nothing asked it to stop
        rclpy.shutdown(context=ctx)
        assert stop.is_set() and stop.error is None
    finally:
        ex.shutdown()
        th.join(timeout=2.0)
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def _stamp_ns(data):
    sec, nsec = struct.unpack_from("<iI", data, 4)
    return sec * 1_000_000_000 + nsec


def test_a_period_publishes_the_subscribed_topics_as_their_subscribers_come():
    """SimNode.run as fast as possible, a listener subscribed to wrench/rotors alone, then to
    /clock and wind/applied too: each topic's messages come once it has a subscriber (the
    matched publishers are looked up every 0.2 s, what a period publishes follows them), the
    period's messages carry one stamp (the wrench's the clock's) and sim time moves on."""
    import rclpy
    from geometry_msgs.msg import TwistStamped, WrenchStamped
    from rclpy.parameter import Parameter
    from rosgraph_msgs.msg import Clock

    from shroudfan_sim.nodes.sim_node import SimNode

    dom = domain_id(1402)
    ctx = _context(dom)
    over = [Parameter("real_time_factor", value=0.0), Parameter("command_timeout", value=0.0),
            Parameter("initial.h_over_r", value=4.0)]
    node = rclpy.create_node("sim_node", context=ctx, parameter_overrides=over)
    sim = SimNode(node)
    lis = Listener(dom)
    done = threading.Event()
    # the loop as sim_node's main runs it, slowed to 1 ms of wall time a period so that the
    # listener (Python, a message at a time) keeps up
    loop = threading.Thread(target=sim.run, args=(lambda: done.wait(0.001),))
    got = {"wrench/rotors": [], "/clock": [], "wind/applied": []}
    try:
        lis.node.create_subscription(
            WrenchStamped, "wrench/rotors", got["wrench/rotors"].append, 100, raw=True
        )
        loop.start()
        assert lis.spin_until(lambda: len(got["wrench/rotors"]) > 20, 30)
        assert not sim._matched[sim.pub_clock] and not sim._matched[sim.pub_wind]
        lis.node.create_subscription(Clock, "/clock", got["/clock"].append, 100, raw=True)
        lis.node.create_subscription(
            TwistStamped, "wind/applied", got["wind/applied"].append, 100, raw=True
        )
        assert lis.spin_until(lambda: len(got["/clock"]) > 20 and len(got["wind/applied"]) > 20,
                              30)
        n = len(got["wrench/rotors"])
        lis.spin(0.3)
        assert len(got["wrench/rotors"]) > n  # still coming
    finally:
        done.set()
        loop.join(10.0)
        lis.close()
        sim.close()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    assert not loop.is_alive()
    wrench = [_stamp_ns(d) for d in got["wrench/rotors"]]
    clock = {_stamp_ns(d) for d in got["/clock"]}
    wind = {_stamp_ns(d) for d in got["wind/applied"]}
    assert wrench == sorted(wrench) and len(set(wrench)) == len(wrench)
    period_ns = 10_000_000  # 100 Hz
    assert all(w % period_ns == 0 for w in wrench)
    both = clock & set(wrench)
    assert len(both) > 10 and len(wind & set(wrench)) > 10  # one stamp per period
