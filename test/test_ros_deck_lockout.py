"""Issue 21, "No lock-out, ever", over ROS: sim_node fed deck poses on its topic, one stamped
sec = 2e9 among them, then a publisher restarting its clock from 0; /diagnostics counts the
stamp jumps and the re-acquisition, and no later pose is refused (before: every pose after
the 2e9 one was refused as reversed until ~/reset).  The rules themselves are tested without
ROS in test_deck_lockout.py.  And the stamps go to the rules in exact integer nanoseconds: at
a wall-clock stamp poses exactly 1 ms apart are all accepted, one 999,999 ns after the last is
refused as too close."""

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry

from rosutil import diag_values, domain_id, node_and_listener, stamp
from shroudfan_sim.sim.deck import DECK_MIN_INTERVAL_NS, DECK_REACQUIRE
from shroudfan_sim.sim.lockstep import NS, stamp_ns


def _pose(ns):
    p = PoseStamped()
    p.header.frame_id = "odom"
    p.header.stamp.sec, p.header.stamp.nanosec = divmod(int(ns), NS)
    p.pose.orientation.w = 1.0  # the flat deck at z = 0, where it starts
    return p


def test_stamps_far_in_the_future_or_restarted_lock_nothing_out_over_ros():
    params = [("command_timeout", 100.0), ("initial.h_over_r", 4.0)]
    with node_and_listener("sim_node", domain_id(21), params) as (proc, lis):
        lis.listen(Odometry, "odom")
        lis.listen(DiagnosticArray, "/diagnostics")
        assert lis.spin_until(lambda: lis.msgs["odom"] and lis.msgs["/diagnostics"], 40), (
            "sim_node did not publish"
        )
        pub = lis.publisher(PoseStamped, "deck_pose")
        assert lis.spin_until(lambda: pub.get_subscription_count() > 0, 10)
        period = 50_000_000  # 20 Hz, on sim_node's clock (the odom stamps)

        def feed(first_ns, n):
            for k in range(n):
                pub.publish(_pose(first_ns + k * period))
                lis.spin(period / NS)

        # from 3 s of sim time on, so that the restarted clock is more than DECK_STAMP_LEAD
        # behind (nearer, its poses are refused as reversed, deck_stamp, and re-acquire too)
        assert lis.spin_until(lambda: stamp(lis.msgs["odom"][-1]) > 3.0, 20)
        t0 = stamp_ns(stamp(lis.msgs["odom"][-1]))
        feed(t0, 10)
        pub.publish(_pose(2_000_000_000 * NS))  # sec = 2e9
        lis.spin(period / NS)
        t1 = stamp_ns(stamp(lis.msgs["odom"][-1]))
        feed(t1, 20)  # the publisher's clock goes on: all accepted
        feed(period, 20)  # restarted from 0 (stamps 0.05 s, 0.1 s, ...): re-acquired

        def counters():
            d, _ = diag_values(lis.msgs["/diagnostics"][-1], "inputs")
            return d

        n_diag = len(lis.msgs["/diagnostics"])
        assert lis.spin_until(lambda: len(lis.msgs["/diagnostics"]) > n_diag + 1, 10)
        d = counters()
        assert int(d["deck_stamp_jump"]) == 1 + DECK_REACQUIRE, d
        assert int(d["deck_reacquired"]) == 1, d
        assert int(d["deck_stamp"]) == 0 and int(d["deck_jump"]) == 0, d
        assert int(d["rejected_total"]) == 1 + DECK_REACQUIRE, d
        assert proc.poll() is None


def test_wall_clock_stamps_are_compared_in_exact_nanoseconds_over_ros():
    """sec = 1_766_000_000 (ROS wall time, where float seconds resolve 0.24 us): 50 poses
    exactly 1 ms apart are all taken, the next 999,999 ns after the last is refused as too
    close (before: it was taken, the stamps going over in float seconds with a 1 us
    tolerance)."""
    params = [("command_timeout", 100.0), ("initial.h_over_r", 4.0)]
    with node_and_listener("sim_node", domain_id(22), params) as (proc, lis):
        lis.listen(DiagnosticArray, "/diagnostics")
        assert lis.spin_until(lambda: lis.msgs["/diagnostics"], 40), "sim_node did not publish"
        pub = lis.publisher(PoseStamped, "deck_pose")
        assert lis.spin_until(lambda: pub.get_subscription_count() > 0, 10)
        base = 1_766_000_000 * NS
        for k in range(50):
            pub.publish(_pose(base + k * DECK_MIN_INTERVAL_NS))
            lis.spin(0.005)  # (one at a time: none dropped, none queued behind another)

        def counters():
            n = len(lis.msgs["/diagnostics"])
            assert lis.spin_until(lambda: len(lis.msgs["/diagnostics"]) > n + 1, 20)
            d, _ = diag_values(lis.msgs["/diagnostics"][-1], "inputs")
            return d

        d = counters()
        assert int(d["rejected_total"]) == 0, d
        pub.publish(_pose(base + 49 * DECK_MIN_INTERVAL_NS + DECK_MIN_INTERVAL_NS - 1))
        d = counters()
        assert int(d["deck_stamp"]) == 1 and int(d["rejected_total"]) == 1, d
        assert proc.poll() is None


def test_the_documented_command_line_deck_pose_and_wind_are_taken():
    """What docs/ros.md gives a user of `ros2 topic pub -r 10`: deck_pose and wind with
    `header: {stamp: now, frame_id: odom}` (the publishing node's clock, the wall clock) at
    10 Hz: every message accepted, the wind applied (an unstamped one is refused)."""
    import os
    import re
    import time

    from geometry_msgs.msg import TwistStamped

    from rosutil import ROOT

    with open(os.path.join(ROOT, "docs", "ros.md"), encoding="utf-8") as f:
        doc = f.read()
    for topic, kind in (("deck_pose", "PoseStamped"), ("wind", "TwistStamped")):
        assert re.search(
            rf"ros2 topic pub -r 10 /{topic} geometry_msgs/msg/{kind} "
            r"\"\{header: \{stamp: now, frame_id: odom\}",
            doc,
        ), f"docs/ros.md has no ros2 topic pub line for {topic}"
    params = [("command_timeout", 100.0), ("initial.h_over_r", 4.0)]
    with node_and_listener("sim_node", domain_id(22), params) as (proc, lis):
        lis.listen(DiagnosticArray, "/diagnostics")
        lis.listen(TwistStamped, "wind/applied")
        deck = lis.publisher(PoseStamped, "deck_pose")
        wind = lis.publisher(TwistStamped, "wind")
        assert lis.spin_until(
            lambda: deck.get_subscription_count() and wind.get_subscription_count(), 40
        )
        for _ in range(30):  # 3 s at 10 Hz, stamped now on the wall clock
            p = _pose(time.time_ns())
            w = TwistStamped()
            w.header.frame_id = "odom"
            w.header.stamp = p.header.stamp
            w.twist.linear.x = 5.0
            deck.publish(p)
            wind.publish(w)
            lis.spin(0.1)
        n = len(lis.msgs["/diagnostics"])
        assert lis.spin_until(lambda: len(lis.msgs["/diagnostics"]) > n + 1, 10)
        d, _ = diag_values(lis.msgs["/diagnostics"][-1], "inputs")
        assert int(d["rejected_total"]) == 0, d
        applied = [m.twist.linear.x for m in lis.msgs["wind/applied"]]
        assert applied.count(pytest.approx(5.0, abs=1e-6)) > 100, applied[-20:]
