"""ship_node: a ship in a seaway (or a recorded deck motion) as a ROS 2 node.

A thin adapter over ``world.ship.Ship`` (``world.deck_replay.DeckReplay`` when ``replay_csv`` is
set).  With ``lockstep`` (the default) it takes part in sim_node's lockstep (sim.lockstep): it
answers every odom of the vehicle, stamped t, with deck_pose, ship/odom and (with a wind) wind,
all stamped t and computed for t (the wind from that odom's position and velocity); a repeated
odom gets the same messages again, and an odom stamped 0 after later ones (sim_node's
~/reset) starts the motion and the turbulence again.  Without lockstep it publishes at
``rate_hz`` of sim time (it follows /clock: ``use_sim_time`` is true unless set false), stamped
with the sim time of the motion:

  pub deck_pose  geometry_msgs/PoseStamped  the landing spot in odom (ENU) and the deck
                                            attitude (FLU->ENU: x forward, z the deck normal
                                            pointing up), what sim_node's deck_pose takes
  pub ship/odom  nav_msgs/Odometry          the ship's c.g.: pose in odom (ENU), twist in the
                                            ship's body frame (FLU), child frame ship_frame
  pub wind       geometry_msgs/TwistStamped  with wind.speed > 0 or wind.turbulence: the wind
                                            at the vehicle (linear, m/s in odom ENU): the mean
                                            wind, turbulence and the ship's air-wake moving with
                                            it (world/wind.py), at the vehicle's position from
                                            odom -- sim_node takes it as its wind override
  pub /tf        tf2_msgs/TFMessage         odom -> ship_frame (ship/odom's pose) and
                                            odom -> deck (deck_pose), stamped as those
  sub odom       nav_msgs/Odometry          the vehicle (lockstep, or the wind on)

Stamps are the grid times k / rate_hz (k >= 1) of sim time: strictly increasing, at least
1 ms apart, never zero; if sim time jumps ahead by a few periods (up to MAX_CATCH_UP) the
missed grid times are published in order, beyond that only the latest, and if it goes back
(sim_node's ~/reset) the node starts again from there.
With ``use_sim_time:=false`` it runs on the wall clock: the motion's time is the time since
the start and the stamps are ROS (wall) time.

Parameters: PARAMETERS below (all read-only).  A bad value stops the start with a one-line
message naming the key (exit code 2).
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from ..model import frames
from ..model.slots import STATE
from ..world.ship import SHIP_DEFAULTS
from . import tf_frames
from .common import header_ns, ns_to_stamp, seconds_to_stamp, spin_until_shutdown, start_node
from .parameters import Spec, declare, spec_problem

MAX_CATCH_UP = 25  # missed periods published late, in order (more: the latest only)
SILENCE_WARN = 5.0  # s of wall time without the clock it follows before it says so
SILENCE_REPEAT = 30.0  # s between repeats of that
TURBULENCE = ("none", "dryden", "von_karman")


SPECS = {
    "sea_state": Spec(int, "WMO/NATO sea state code (0 calm .. 9)", 0, 9),
    "speed": Spec(float, "ship speed over ground along its heading, m/s", 0.0, 20.0),
    "heading": Spec(
        float,
        "ship heading as ENU yaw, rad (0: bow east, pi/2: north; as sim_node's initial.heading)",
        -2 * math.pi,
        2 * math.pi,
    ),
    "wave_from_relative": Spec(
        float,
        "direction the waves come from, rad off the bow, positive to starboard "
        "(0: head seas, pi/2: starboard beam seas)",
        -2 * math.pi,
        2 * math.pi,
    ),
    "seed": Spec(int, "seed of the random sea (same seed, same sea)", 0, 2**62),
    "position_x": Spec(float, "ship c.g. mean position at t = 0, m east (ENU)", -1e6, 1e6),
    "position_y": Spec(float, "ship c.g. mean position at t = 0, m north (ENU)", -1e6, 1e6),
    "replay_csv": Spec(
        str,
        "deck-motion CSV to replay (t, n, e, d, roll, pitch, yaw; "
        "world.deck_replay.write_deck_csv) instead of the ship model; empty: the model",
    ),
    "rate_hz": Spec(float, "publish rate of deck_pose and ship/odom in sim time, Hz", 1.0, 1000.0),
    "odom_frame": Spec(str, "frame id of the poses (ENU); sim_node's odom_frame"),
    "wind.speed": Spec(
        float, "mean wind at 10 m above the sea, m/s (0 and no turbulence: off)", 0.0, 80.0
    ),
    "wind.direction_from": Spec(
        float, "ENU yaw the wind blows from, rad (pi/2: from the north)", -2 * math.pi, 2 * math.pi
    ),
    "wind.turbulence": Spec(str, "none, dryden or von_karman (MIL-F-8785C)"),
    "wind.airwake": Spec(bool, "the ship's built-in hangar air-wake in the wind"),
    "wind.seed": Spec(int, "seed of the turbulence", 0, 2**62),
    "ship_frame": Spec(str, "frame id of the ship's body (FLU): ship/odom's child frame"),
    "lockstep": Spec(
        bool,
        "answer each vehicle odom (stamped t) with deck_pose, ship/odom and wind stamped t "
        "(false: publish at rate_hz of /clock)",
    ),
}
DEFAULTS = {
    **SHIP_DEFAULTS,  # sea state, speed, waves off the bow, seed: the default ship's
    "heading": math.pi / 2,
    "position_x": 0.0,
    "position_y": 0.0,
    "replay_csv": "",
    "rate_hz": 50.0,
    "odom_frame": "odom",
    "ship_frame": "ship",
    "wind.speed": 0.0,
    "wind.direction_from": math.pi / 2,
    "wind.turbulence": "none",
    "wind.airwake": True,
    "wind.seed": 0,
    "lockstep": True,
}


def check_value(name, value, _cfg=None):
    """A reason why ``value`` is not acceptable for ``name``, or None."""
    reason = spec_problem(name, SPECS[name], value)
    if reason is None and name in ("odom_frame", "ship_frame") and not value:
        reason = f"{name} must not be empty"
    if reason is None and name == "wind.turbulence" and value not in TURBULENCE:
        reason = f"{name} must be one of {', '.join(TURBULENCE)}, got {value!r}"
    return reason


def make_source(g):
    """The motion source of the parameters: a Ship, or a DeckReplay of ``replay_csv`` (whose
    c.g. is found from the recorded spot with the configured lever arm).  Raises ValueError
    naming the parameter."""
    from ..world import deck_replay
    from ..world import ship as ship_mod

    if g["replay_csv"]:
        try:
            return deck_replay.DeckReplay.from_csv(g["replay_csv"])
        except OSError as exc:
            raise ValueError(
                f"parameter 'replay_csv': cannot read '{g['replay_csv']}': {exc.strerror}"
            ) from None
        except (ValueError, UnicodeDecodeError) as exc:
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise ValueError(f"parameter 'replay_csv': {first}") from None
    north, east, _ = frames.enu_to_ned((g["position_x"], g["position_y"], 0.0))
    try:
        return ship_mod.Ship(
            sea_state=int(g["sea_state"]),
            speed=float(g["speed"]),
            heading=frames.ned_heading_from_enu_yaw(float(g["heading"])),
            wave_from_relative=float(g["wave_from_relative"]),
            seed=int(g["seed"]),
            position=(north, east),
        )
    except (ValueError, ship_mod.ParameterError) as exc:
        raise ValueError(f"ship model: {exc}") from None


def deck_pose_enu(spot):
    """(position ENU, quaternion FLU->ENU (w, x, y, z), w >= 0) of a DeckState of the spot:
    the deck frame's z axis is the deck normal pointing up (sim_node's deck_pose)."""
    q = frames.quat_ned_frd_to_enu_flu(np.asarray(spot.quat, dtype=float))
    return frames.ned_to_enu(spot.position), q


def odom_enu(cg):
    """(position ENU, quaternion FLU->ENU, linear velocity FLU, angular velocity FLU) of the
    c.g.'s DeckState (nav_msgs/Odometry: pose in odom, twist in the body frame)."""
    p, q = deck_pose_enu(cg)
    C = frames.quat_to_dcm(cg.quat)  # body FRD -> NED
    v_body = C.T @ np.asarray(cg.velocity, dtype=float)
    return p, q, frames.frd_to_flu(v_body), frames.frd_to_flu(cg.omega_body)


class ShipNode:
    """Holds the rclpy node; construction raises ValueError naming a bad parameter."""

    def __init__(self, node):
        import rclpy.qos as qos
        from geometry_msgs.msg import PoseStamped
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock

        from ..world import ship as ship_mod

        self.node = node
        g = declare(node, SPECS, DEFAULTS, check_value)
        self.cfg = g
        self.source = make_source(g)
        if isinstance(self.source, ship_mod.Ship):
            self.spot_lever = self.source.spot_lever
            self.cg_lever = np.zeros(3)
        else:  # a record of the spot: the c.g. is at minus the configured lever arm
            self.spot_lever = np.zeros(3)
            self.cg_lever = -np.asarray(ship_mod.default_config()["deck.spot"], dtype=float)
        # the first evaluation loads the compiled frame conversions (numba cache, ~0.4 s):
        # done here, not in the first clock callback, so no poses are skipped at the start
        deck_pose_enu(self.source.state(0.0, self.spot_lever))
        odom_enu(self.source.state(0.0, self.cg_lever))
        self.period = 1.0 / float(g["rate_hz"])
        self.rate = float(g["rate_hz"])
        self.last_k = 0
        self.PoseStamped, self.Odometry = PoseStamped, Odometry
        q = qos.QoSProfile(depth=10)
        self.pub_deck = node.create_publisher(PoseStamped, "deck_pose", q)
        self.pub_odom = node.create_publisher(Odometry, "ship/odom", q)
        self.pub_tf = tf_frames.tf_publisher(node)  # odom -> ship, odom -> deck
        self.wind = self._make_wind(g)
        self.vehicle = None  # (position NED, velocity NED) of the vehicle from odom
        self.lockstep = bool(g["lockstep"])
        self.answered = None  # (stamp ns, the messages) of the last odom answered (lockstep)
        if self.wind is not None:
            from geometry_msgs.msg import TwistStamped

            self.TwistStamped = TwistStamped
            self.pub_wind = node.create_publisher(TwistStamped, "wind", q)
            self._wind_t = -math.inf
        if self.wind is not None or self.lockstep:
            node.create_subscription(Odometry, "odom", self._on_vehicle_odom, q)
        self.sim_time = bool(node.get_parameter("use_sim_time").value)
        self._silent_since = time.monotonic()  # None once the clock it follows is heard
        self._silence_said = None  # the quiet time of the last warning
        if self.lockstep or self.sim_time:
            from rclpy.clock import Clock as RclClock, ClockType

            steady = RclClock(clock_type=ClockType.STEADY_TIME)
            self._silence_timer = node.create_timer(1.0, self._check_silence, clock=steady)
        if self.lockstep:
            pass  # the vehicle's odom is the clock
        elif self.sim_time:
            node.create_subscription(Clock, "/clock", self._on_clock, q)
        else:
            self.t0 = self._wall_now()
            node.create_timer(self.period, self._on_wall_timer)

    def _make_wind(self, g):
        """The wind at the vehicle (world.wind.Wind with this ship), or None when off."""
        from ..world import ship as ship_mod
        from ..world.wind import Wind

        if g["wind.speed"] <= 0.0 and g["wind.turbulence"] == "none":
            return None
        ship = self.source if isinstance(self.source, ship_mod.Ship) else None
        return Wind(
            speed=float(g["wind.speed"]),
            direction_from=frames.ned_heading_from_enu_yaw(float(g["wind.direction_from"]))
            % (2.0 * math.pi),
            turbulence=None if g["wind.turbulence"] == "none" else g["wind.turbulence"],
            ship=ship,
            airwake="builtin" if g["wind.airwake"] else None,
            seed=int(g["wind.seed"]),
        )

    def _check_silence(self):
        """Waiting for the clock it follows (the vehicle's odom in lockstep, /clock with
        use_sim_time) says so after SILENCE_WARN s of wall time, and every SILENCE_REPEAT s."""
        if self._silent_since is None:
            self.node.destroy_timer(self._silence_timer)
            return
        quiet = time.monotonic() - self._silent_since
        said = self._silence_said
        if quiet < SILENCE_WARN or (said is not None and quiet - said < SILENCE_REPEAT):
            return
        self._silence_said = quiet
        what = (
            "no odom from the vehicle (lockstep: ship_node answers each odom, nothing before "
            "the first): start sim_node"
            if self.lockstep
            else "no /clock (use_sim_time is true): start sim_node, or set use_sim_time:=false "
            "to run on the wall clock"
        )
        self.node.get_logger().warning(f"waiting {quiet:.0f} s: {what}")

    def _heard(self):
        if self._silent_since is not None:
            if self._silence_said is not None:
                self.node.get_logger().info("the clock it follows is heard: publishing")
            self._silent_since = None

    def _on_vehicle_odom(self, m):
        from .common import odom_to_state

        x = odom_to_state(m)
        C = frames.quat_to_dcm(x[STATE.slice("quat")])
        self.vehicle = (x[STATE.slice("position")].copy(), C @ x[STATE.slice("velocity")])
        if self.lockstep:
            self._heard()
            self._answer(header_ns(m))

    def _answer(self, t_ns):
        """The lockstep answer to the vehicle's odom stamped ``t_ns`` (ns): the messages of
        that time, made once (a repeat gets the same ones again)."""
        if self.answered is not None:
            last, msgs = self.answered
            if t_ns == last:
                for pub, msg in msgs:
                    pub.publish(msg)
                return
            if t_ns < last and t_ns != 0:
                return  # a late copy of a state answered already
        t = t_ns * 1e-9
        self.answered = (t_ns, self.publish(t, ns_to_stamp(t_ns)))

    def _publish_wind(self, t, sec, nsec):
        """The wind message at the vehicle at time t (None before the vehicle's first odom)."""
        if self.vehicle is None:
            return None
        if t < self._wind_t:  # sim time went back (a reset): the turbulence starts again
            self.wind.reset()
        self._wind_t = t
        p, v = self.vehicle
        w = frames.ned_to_enu(self.wind.velocity(t, p, v))
        m = self.TwistStamped()
        m.header.stamp.sec, m.header.stamp.nanosec = sec, nsec
        m.header.frame_id = self.cfg["odom_frame"]
        m.twist.linear.x, m.twist.linear.y, m.twist.linear.z = (float(a) for a in w)
        self.pub_wind.publish(m)
        return m

    def _wall_now(self):
        return self.node.get_clock().now().nanoseconds * 1e-9

    # -- time -----------------------------------------------------------------------------
    def _on_clock(self, msg):
        self._heard()
        t = msg.clock.sec + 1e-9 * msg.clock.nanosec
        k = int(math.floor(t * self.rate + 1e-6))
        if k < self.last_k:  # sim time went back (a reset): start again from there
            self.last_k = 0
        if k <= self.last_k:
            return
        # a few periods missed (a busy executor, a fast simulation): published in order, so
        # that the deck's receiver measures consistent rates; a longer gap: the latest only
        first = self.last_k + 1 if 0 < k - self.last_k <= MAX_CATCH_UP else k
        self.last_k = k
        for j in range(first, k + 1):
            tj = j / self.rate
            self.publish(tj, tj)

    def _on_wall_timer(self):
        now = self._wall_now()
        t = now - self.t0
        if t > 0.0:
            self.publish(t, now)

    # -- messages ---------------------------------------------------------------------------
    def publish(self, t, stamp):
        """deck_pose, ship/odom (and the wind) of the motion at time t, stamped ``stamp`` (s,
        or (sec, nsec) as it is); returns [(publisher, message)] of what it published."""
        spot = self.source.state(t, self.spot_lever)
        cg = self.source.state(t, self.cg_lever)
        sec, nsec = stamp if isinstance(stamp, tuple) else seconds_to_stamp(stamp)
        frame = self.cfg["odom_frame"]

        m = self.PoseStamped()
        m.header.stamp.sec, m.header.stamp.nanosec = sec, nsec
        m.header.frame_id = frame
        p, q = deck_pose_enu(spot)
        _set_pose(m.pose, p, q)
        self.pub_deck.publish(m)

        o = self.Odometry()
        o.header.stamp.sec, o.header.stamp.nanosec = sec, nsec
        o.header.frame_id = frame
        o.child_frame_id = self.cfg["ship_frame"]
        p, q, v, w = odom_enu(cg)
        _set_pose(o.pose.pose, p, q)
        tw = o.twist.twist
        tw.linear.x, tw.linear.y, tw.linear.z = (float(a) for a in v)
        tw.angular.x, tw.angular.y, tw.angular.z = (float(a) for a in w)
        self.pub_odom.publish(o)
        children = [(o.child_frame_id, o.pose.pose), (tf_frames.DECK_FRAME, m.pose)]
        tf = tf_frames.from_poses(o.header, children)
        self.pub_tf.publish(tf)
        sent = [(self.pub_deck, m), (self.pub_odom, o), (self.pub_tf, tf)]
        if self.wind is not None:
            w = self._publish_wind(t, sec, nsec)
            if w is not None:
                sent.append((self.pub_wind, w))
        return sent


def _set_pose(pose, p, q):
    pose.position.x, pose.position.y, pose.position.z = (float(a) for a in p)
    o = pose.orientation
    o.w, o.x, o.y, o.z = (float(a) for a in q)


def _use_sim_time(node):
    """Sim time unless use_sim_time is given on the command line."""
    from rclpy.parameter import Parameter

    if "use_sim_time" not in getattr(node, "_parameter_overrides", {}):
        node.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, True)])


def main(args=None):
    started = start_node("ship_node", ShipNode, args, before=_use_sim_time)
    if isinstance(started, int):
        return started
    node, ship = started
    g = ship.cfg
    what = (
        f"replaying {g['replay_csv']}"
        if g["replay_csv"]
        else (
            f"sea state {g['sea_state']}, {g['speed']:g} m/s on ENU yaw {g['heading']:g} rad, "
            f"seed {g['seed']}"
        )
    )
    node.get_logger().info(
        f"ship_node running: {what}; "
        + (
            "lockstep: answers each vehicle odom with deck_pose, ship/odom"
            + (" and wind" if ship.wind is not None else "")
            + " (nothing before the first odom)"
            if ship.lockstep
            else f"deck_pose and ship/odom at {g['rate_hz']:g} Hz of "
            + ("sim time (/clock)" if ship.sim_time else "wall time")
        )
    )
    return spin_until_shutdown(node)


if __name__ == "__main__":
    sys.exit(main())
