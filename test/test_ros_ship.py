"""ship_node: real processes, real messages, each test on its
own ROS domain.  The node's messages are checked against world.ship at their stamps, and
sim_node rides the deck that ship_node publishes."""

import math
import time

import numpy as np
import pytest

from rosutil import Listener, diag_values, domain_id, node_and_listener, start_node, stamp, stop

pytest.importorskip("rclpy")
pytestmark = pytest.mark.ros

from geometry_msgs.msg import PoseStamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402

from shroudfan_sim.model import frames  # noqa: E402
from shroudfan_sim.world import deck_replay  # noqa: E402
from shroudfan_sim.world import ship as ship_mod  # noqa: E402

# the deck-pose rejection counters of sim_node's /diagnostics "inputs" status
DECK_REJECTIONS = (
    "bad_deck_quaternion",
    "deck_jump",
    "nonfinite_deck",
    "deck_stamp",
    "deck_stamp_jump",
    "deck_speed",
    "deck_frame",
    "deck_implausible",
)


def deck_rejections(vals):
    """{name: count} of the DECK_REJECTIONS in the values of a /diagnostics "inputs" status; a
    name the status lacks fails the test, naming it (a renamed counter is not read as 0)."""
    missing = [k for k in DECK_REJECTIONS if k not in vals]
    assert not missing, f"/diagnostics 'inputs' has no {missing} (its values: {sorted(vals)})"
    return {k: int(vals[k]) for k in DECK_REJECTIONS}


def test_deck_rejections_name_every_deck_refusal_counter():
    """DECK_REJECTIONS is each counter of sim.simcore.Counters (every one of them a value of
    /diagnostics "inputs") that refuses a deck pose: one with "deck" in its name that counts
    into total_rejected; and one missing from the diagnostics fails the lookup."""
    from dataclasses import fields

    from shroudfan_sim.sim.simcore import Counters

    refusals = set()
    for f in fields(Counters):
        c = Counters()
        setattr(c, f.name, 1)
        if "deck" in f.name and c.total_rejected() == 1:
            refusals.add(f.name)
    assert set(DECK_REJECTIONS) == refusals
    vals = {k: "0" for k in DECK_REJECTIONS}
    assert deck_rejections(vals) == dict.fromkeys(DECK_REJECTIONS, 0)
    del vals["deck_stamp_jump"]
    with pytest.raises(AssertionError, match="deck_stamp_jump"):
        deck_rejections(vals)


def model_ship(sea_state, speed, heading, wave_from_relative, seed, x, y):
    """The ship ship_node builds from these parameters (ENU heading and position)."""
    north, east, _ = frames.enu_to_ned((x, y, 0.0))
    return ship_mod.Ship(
        sea_state=sea_state,
        speed=speed,
        heading=frames.ned_heading_from_enu_yaw(heading),
        wave_from_relative=wave_from_relative,
        seed=seed,
        position=(north, east),
    )


def quat_wxyz(o):
    return np.array([o.w, o.x, o.y, o.z])


def dcm(o):
    """Rotation matrix (body -> world) of a geometry_msgs quaternion."""
    return np.array(frames.quat_to_dcm(quat_wxyz(o))).reshape(3, 3)


def drive_clock(lis, topics_min, sim_seconds, step=0.01, wall_timeout=30.0):
    """Publish /clock from the test (sim time = step * k) until ``sim_seconds`` of it have
    gone by and every topic in ``topics_min`` got its minimum of messages."""
    pub = lis.publisher(Clock, "/clock")
    # the node is up and hears the clock before sim time starts
    lis.spin_until(
        lambda: (
            pub.get_subscription_count() > 0
            and all(lis.node.count_publishers(t) > 0 for t in topics_min)
        ),
        wall_timeout,
    )
    lis.spin(0.3)
    k = 0
    t0 = time.monotonic()
    while time.monotonic() - t0 < wall_timeout:
        k += 1
        c = Clock()
        c.clock.sec, c.clock.nanosec = divmod(int(round(k * step * 1e9)), 1_000_000_000)
        pub.publish(c)
        lis.spin(0.005)
        if k * step >= sim_seconds and all(len(lis.msgs[t]) >= n for t, n in topics_min.items()):
            break
    return k * step


def check_against(source, deck_msgs, odom_msgs, spot_lever, cg_lever):
    for m in deck_msgs:
        t = stamp(m)
        s = source.state(t, spot_lever)
        p = m.pose.position
        assert np.allclose([p.x, p.y, p.z], frames.ned_to_enu(s.position), atol=1e-6)
        C = dcm(m.pose.orientation)
        # z axis: the deck normal pointing up (model normal: into the deck, NED)
        assert np.allclose(C[:, 2], frames.ned_to_enu(-s.normal), atol=1e-6)
        # x axis: the ship's bow
        bow = np.array(frames.quat_to_dcm(s.quat)).reshape(3, 3)[:, 0]
        assert np.allclose(C[:, 0], frames.ned_to_enu(bow), atol=1e-6)
        assert m.header.frame_id == "odom"
    for m in odom_msgs:
        t = stamp(m)
        s = source.state(t, cg_lever)
        p = m.pose.pose.position
        assert np.allclose([p.x, p.y, p.z], frames.ned_to_enu(s.position), atol=1e-6)
        C = dcm(m.pose.pose.orientation)
        v = m.twist.twist.linear
        # twist in the ship's FLU body frame: back to the world it is the model's velocity
        assert np.allclose(C @ [v.x, v.y, v.z], frames.ned_to_enu(s.velocity), atol=1e-6)
        w = m.twist.twist.angular
        assert np.allclose([w.x, w.y, w.z], frames.frd_to_flu(s.omega_body), atol=1e-9)
        assert m.header.frame_id == "odom" and m.child_frame_id == "ship"


# --- 1: ship_node alone: rate, frames, and the model at the stamps -----------------------------
@pytest.mark.serial  # wall-clock timing
def test_ship_node_publishes_the_model_at_the_rate():
    dom = domain_id(610)
    p = dict(sea_state=5, speed=6.0, heading=0.3, wave_from_relative=0.5, seed=7, x=10.0, y=-20.0)
    params = [
        ("sea_state", p["sea_state"]),
        ("speed", p["speed"]),
        ("heading", p["heading"]),
        ("wave_from_relative", p["wave_from_relative"]),
        ("seed", p["seed"]),
        ("position_x", p["x"]),
        ("position_y", p["y"]),
        ("lockstep", False),  # on the /clock grid (the lockstep answers: below)
    ]
    with node_and_listener("ship_node", dom, params) as (proc, lis):
        lis.listen(PoseStamped, "deck_pose")
        lis.listen(Odometry, "ship/odom")
        span = drive_clock(lis, {"deck_pose": 60, "ship/odom": 60}, 3.0)
        assert proc.poll() is None, stop(proc)
    deck, odom = lis.msgs["deck_pose"], lis.msgs["ship/odom"]
    assert len(deck) >= 60 and len(odom) >= 60, (len(deck), len(odom), span)
    for msgs in (deck, odom):
        t = np.array([stamp(m) for m in msgs])
        assert np.all(t > 0) and np.all(np.diff(t) > 0)
        # stamps on the 50 Hz grid of sim time, one per period (none lost once discovery
        # is over)
        assert np.allclose(t * 50.0, np.round(t * 50.0), atol=1e-6)
        assert np.allclose(np.diff(t[t >= t[0] + 0.5]), 0.02, atol=1e-6), t
    ship = model_ship(**p)
    check_against(ship, deck, odom, ship.spot_lever, np.zeros(3))
    # the ship goes on its heading at its speed (ENU yaw 0.3), the spot 45 m aft of the c.g.
    v = odom[-1].twist.twist.linear
    assert abs(v.x - 6.0) < 1.0
    d = np.array([odom[-1].pose.pose.position.x, odom[-1].pose.pose.position.y]) - np.array(
        [deck[-1].pose.position.x, deck[-1].pose.position.y]
    )
    assert abs(np.linalg.norm(d) - 45.0) < 1.0
    assert abs(math.atan2(d[1], d[0]) - 0.3) < 0.05


@pytest.mark.serial  # wall-clock timing
def test_ship_node_replays_a_csv_and_runs_on_wall_time(tmp_path):
    ship = model_ship(3, 4.0, 1.0, 0.0, 2, 0.0, 0.0)
    t = np.arange(0.0, 6.0, 0.05)
    path = tmp_path / "deck.csv"
    deck_replay.write_deck_csv(path, ship.spot(t))
    replay = deck_replay.DeckReplay.from_csv(path)
    lever = -np.asarray(ship_mod.default_config()["deck.spot"], dtype=float)
    dom = domain_id(611)
    params = [("replay_csv", str(path)), ("rate_hz", 100), ("lockstep", False)]
    with node_and_listener("ship_node", dom, params) as (proc, lis):
        lis.listen(PoseStamped, "deck_pose")
        lis.listen(Odometry, "ship/odom")
        drive_clock(lis, {"deck_pose": 50, "ship/odom": 50}, 2.0)
        assert proc.poll() is None, stop(proc)
    deck = lis.msgs["deck_pose"]
    t = np.array([stamp(m) for m in deck])
    assert np.allclose(np.diff(t[t >= t[0] + 0.5]), 0.01, atol=1e-6), t
    check_against(replay, deck, lis.msgs["ship/odom"], np.zeros(3), lever)
    # the replay reproduces the model's spot (spline of a 20 Hz record)
    for m in deck:
        s = ship.spot(stamp(m))
        p = m.pose.position
        assert np.allclose([p.x, p.y, p.z], frames.ned_to_enu(s.position), atol=2e-3)

    # wall time: ~rate_hz messages per second without any /clock
    dom = domain_id(612)
    params = [("use_sim_time", "false"), ("rate_hz", 50), ("lockstep", False)]
    with node_and_listener("ship_node", dom, params) as (proc, lis):
        lis.listen(PoseStamped, "deck_pose")
        assert lis.spin_until(lambda: len(lis.msgs["deck_pose"]) > 5, 20)
        n0 = len(lis.msgs["deck_pose"])
        lis.spin(2.0)
        n = len(lis.msgs["deck_pose"]) - n0
    assert 70 <= n <= 130, n
    t = np.array([stamp(m) for m in lis.msgs["deck_pose"]])
    assert np.all(np.diff(t) > 1e-3) and t[0] > 1e9  # ROS (wall) time stamps


# --- 1b: in lockstep ship_node answers each odom of the vehicle, stamped as it -----------------
def test_ship_node_answers_each_vehicle_odom_with_its_deck_and_wind_stamped_as_it():
    """deck_pose, ship/odom and wind stamped exactly as the odom they answer, the wind of the
    model at that odom's position and velocity (the same sequence of calls as a fresh Wind),
    a repeated odom answered with the same messages (not a second turbulence step), an odom
    stamped 0 after later ones (a reset) answered as the first was."""
    from geometry_msgs.msg import TwistStamped

    from shroudfan_sim.model.slots import STATE
    from shroudfan_sim.nodes.common import odom_to_state
    from shroudfan_sim.world.wind import Wind

    dom = domain_id(613)
    p = dict(sea_state=4, speed=5.0, heading=1.2, wave_from_relative=0.4, seed=3, x=0.0, y=0.0)
    params = [(k, v) for k, v in p.items() if k not in ("x", "y")]
    params += [("wind.speed", 12.0), ("wind.turbulence", "dryden"), ("wind.seed", 5)]
    with node_and_listener("ship_node", dom, params) as (proc, lis):
        for topic, kind in (
            ("deck_pose", PoseStamped),
            ("ship/odom", Odometry),
            ("wind", TwistStamped),
        ):
            lis.listen(kind, topic)
        pub = lis.publisher(Odometry, "odom")
        assert lis.spin_until(lambda: pub.get_subscription_count() > 0, 30), stop(proc)
        lis.spin(0.5)
        sent = []

        def send(k, t):
            o = Odometry()
            o.header.stamp.sec, o.header.stamp.nanosec = divmod(int(round(t * 1e9)), 10**9)
            o.header.frame_id = "odom"
            o.pose.pose.position.x, o.pose.pose.position.y = -30.0 + 0.5 * k, 2.0 * k
            o.pose.pose.position.z = 8.0 - 0.1 * k
            o.pose.pose.orientation.w = 1.0
            o.twist.twist.linear.x = 3.0
            pub.publish(o)
            sent.append(o)
            n = len(sent)
            assert lis.spin_until(lambda: len(lis.msgs["wind"]) >= n, 20), (k, stop(proc))

        for k in range(12):
            send(k, 0.005 * k)
        send(11, 0.055)  # the same state again
        send(0, 0.0)  # a reset: the first state again
        assert proc.poll() is None
    deck, odom, wind = lis.msgs["deck_pose"], lis.msgs["ship/odom"], lis.msgs["wind"]
    assert len(deck) == len(odom) == len(wind) == 14
    for got in (deck, odom, wind):
        assert [(m.header.stamp.sec, m.header.stamp.nanosec) for m in got] == [
            (o.header.stamp.sec, o.header.stamp.nanosec) for o in sent
        ]
    ship = model_ship(**p)
    check_against(ship, deck, odom, ship.spot_lever, np.zeros(3))
    model = Wind(
        speed=12.0,
        direction_from=frames.ned_heading_from_enu_yaw(math.pi / 2),
        turbulence="dryden",
        ship=ship,
        airwake="builtin",
        seed=5,
    )
    for o, w in zip(sent[:12], wind[:12]):
        x = odom_to_state(o)
        C = frames.quat_to_dcm(x[STATE.slice("quat")])
        want = frames.ned_to_enu(
            model.velocity(stamp(o), x[STATE.slice("position")], C @ x[STATE.slice("velocity")])
        )
        got = [w.twist.linear.x, w.twist.linear.y, w.twist.linear.z]
        assert np.array_equal(got, [float(a) for a in want]), (stamp(o), got, want)
    assert wind[12].twist.linear == wind[11].twist.linear  # the repeat: the same answer
    assert wind[13].twist.linear == wind[0].twist.linear  # after the reset: as the first
    assert len({w.twist.linear.x for w in wind[:12]}) > 6  # turbulent, not a constant


# --- 2: sim_node resting on the deck rides it ----------------------------------------------------
def test_sim_node_rides_the_deck_of_ship_node():
    dom = domain_id(620)
    heading, speed = math.pi / 2, 3.0  # north at 3 m/s
    p = dict(sea_state=3, speed=speed, heading=heading, wave_from_relative=0.6, seed=11)
    # the c.g. 45 m north of the origin: the spot (45 m aft) starts near (0, 0)
    ship = model_ship(**p, x=0.0, y=45.0)
    s0 = ship.spot(0.0)
    e0, n0, _ = frames.ned_to_enu(s0.position)
    # the initial flat deck at the highest the spot gets in the first seconds, so that the
    # first pose never puts the deck above the feet (sim_node refuses that: deck_implausible)
    top = float(np.max(frames.ned_to_enu(ship.spot(np.linspace(0.0, 4.0, 401)).position)[:, 2]))
    ship_proc = start_node(
        "ship_node",
        dom,
        [(k, v) for k, v in p.items()] + [("position_x", 0.0), ("position_y", 45.0)],
    )
    sim_proc = start_node(
        "sim_node",
        dom,
        [
            ("initial.mode", "deck"),
            ("initial.x", float(e0)),
            ("initial.y", float(n0)),
            ("initial.heading", heading),
            ("initial.deck_height", top + 0.005),
            ("real_time_factor", 2.0),
            ("command_timeout", 0.0),
            # in lockstep with ship_node's deck: each period from t with the deck of t (no
            # controls: the vehicle rests on the deck with the trim held)
            ("lockstep", True),
            ("lockstep_inputs", "deck_pose"),
        ],
    )
    from diagnostic_msgs.msg import DiagnosticArray

    lis = Listener(dom)
    try:
        lis.listen(Odometry, "odom")
        lis.listen(PoseStamped, "deck_pose")
        lis.listen(DiagnosticArray, "/diagnostics")
        ok = lis.spin_until(
            lambda: lis.msgs["odom"] and stamp(lis.msgs["odom"][-1]) >= 12.0, timeout=60
        )
        last = stamp(lis.msgs["odom"][-1]) if lis.msgs["odom"] else None
        assert ok, (last, stop(sim_proc)[-2000:] + stop(ship_proc)[-2000:])
        lis.spin(1.2)  # one more /diagnostics
        assert sim_proc.poll() is None and ship_proc.poll() is None
    finally:
        lis.close()
        out_sim, out_ship = stop(sim_proc), stop(ship_proc)
    assert len(lis.msgs["deck_pose"]) > 200, out_ship[-2000:]
    # one pose per state, stamped as its odom: the deck of t for the period from t (from the
    # first odom the listener heard: discovery of each topic takes its own moment; to the
    # last: a pose sent for the period the listener stopped in has its odom after it)
    odom_stamps = {stamp(m) for m in lis.msgs["odom"]}
    heard, last = min(odom_stamps), max(odom_stamps)
    poses = {stamp(m) for m in lis.msgs["deck_pose"] if heard <= stamp(m) <= last}
    assert len(poses) > 200 and poses <= odom_stamps, sorted(poses - odom_stamps)[:5]

    # sim_node accepted the poses: no deck rejection after the first second
    counts = []
    for arr in lis.msgs["/diagnostics"]:
        vals, _ = diag_values(arr, "inputs")
        if vals is not None:
            counts.append((stamp(arr), deck_rejections(vals)))
    after = [c for t, c in counts if t >= 1.0]
    assert len(after) >= 2, counts
    assert after[0] == after[-1], (counts, out_sim[-2000:])
    assert after[-1]["deck_implausible"] == 0 and after[-1]["deck_jump"] == 0, (counts, out_sim)

    # the vehicle rides the deck: constant position in the deck frame, the spot's velocity
    rel, dv, vel = [], [], []
    for m in lis.msgs["odom"]:
        t = stamp(m)
        if t < 3.0:
            continue  # the first seconds: the vehicle, at rest, is taken up to the ship's speed
        s = ship.spot(t)
        C = np.array(frames.quat_to_dcm(s.quat)).reshape(3, 3)  # deck FRD -> NED
        pp = m.pose.pose.position
        rel.append(C.T @ (frames.enu_to_ned([pp.x, pp.y, pp.z]) - s.position))
        v = m.twist.twist.linear
        v_enu = dcm(m.pose.pose.orientation) @ [v.x, v.y, v.z]
        vel.append(v_enu)
        dv.append(v_enu - frames.ned_to_enu(s.velocity))
    rel, dv, vel = np.array(rel), np.array(dv), np.array(vel)
    assert len(rel) > 300
    spread = np.ptp(rel, axis=0)
    # within a few mm all along: every period integrates with the deck pose of its start
    # (free-running, the poses arrived late under load and the vehicle slid 1.2-1.8 m over
    # the deck until the deck tracker held late poses at the last rates)
    assert np.all(spread < 0.1), (spread, rel[0], rel[-1])
    # at the spot: the vehicle starts resting where the spot is at t = 0, and the ship's
    # first pose is that of t = 0 (lockstep), so it does not slide aft while the ship moves
    # on (free-running, discovery and load delayed the first pose 0.2-0.5 s: U t behind)
    assert np.linalg.norm(rel[0][:2]) < 0.3, rel[0]
    print(f"vehicle in the deck frame (FRD from the spot): {rel[0]} m, spread {spread} m")
    assert -1.0 < rel[0][2] < 0.0, rel[0]  # above the deck (FRD z down)
    assert np.sqrt(np.mean(np.sum(dv**2, axis=1))) < 0.15, dv
    assert abs(np.mean(vel[:, 1]) - speed) < 0.2 and abs(np.mean(vel[:, 0])) < 0.2


# --- 3: a bad parameter stops the start, naming it -----------------------------------------------
@pytest.mark.parametrize(
    "key,value",
    [
        ("sea_state", 12),
        ("sea_state", 2.5),
        ("speed", 25.0),
        ("heading", "nan"),
        ("replay_csv", "/nonexistent/deck.csv"),
        ("rate_hz", 0.5),
    ],
)
def test_ship_node_bad_parameter_exits_2_naming_it(key, value):
    proc = start_node("ship_node", domain_id(630), [(key, value)])
    try:
        rc = proc.wait(timeout=30)
    finally:
        out = stop(proc)
    assert rc == 2, out
    lines = [ln for ln in out.splitlines() if ln.startswith("ship_node: refusing to start")]
    assert len(lines) == 1 and key in lines[0], out


@pytest.mark.parametrize(
    "params,expect",
    [([], "no odom from the vehicle"), ([("lockstep", False)], "no /clock (use_sim_time")],
)
def test_ship_node_alone_says_what_it_waits_for(params, expect):
    """ship_node started alone waited for its clock in silence (the vehicle's odom in
    lockstep, /clock with use_sim_time): after 5 s it says so (again every 30 s), and says
    when the clock is heard."""
    import threading

    dom = domain_id(460 + len(params))
    proc = start_node("ship_node", dom, params)
    lines = []
    reader = threading.Thread(target=lambda: lines.extend(proc.stdout), daemon=True)
    reader.start()
    lis = Listener(dom, "late_clock")

    def said(text, timeout):
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout and not any(text in x for x in lines):
            lis.spin(0.1)
        return any(text in x for x in lines)

    try:
        assert said(expect, 60), lines
        kind, topic = (Clock, "/clock") if params else (Odometry, "odom")
        pub = lis.publisher(kind, topic)
        for k in range(1, 200):  # 20 s at most (discovery on a loaded machine)
            m = kind()
            if params:
                m.clock.nanosec = k * 20_000_000
            else:
                m.header.stamp.nanosec = k * 20_000_000
                m.pose.pose.orientation.w = 1.0
            pub.publish(m)
            if said("the clock it follows is heard", 0.1):
                break
        assert said("the clock it follows is heard", 20), lines
    finally:
        lis.close()
        proc.terminate()
        proc.wait(timeout=30)
        reader.join(timeout=10)
    waits = [x for x in lines if "waiting" in x and expect in x]
    assert waits and all("waiting 5 s" in x or "waiting 3" in x for x in waits), lines
