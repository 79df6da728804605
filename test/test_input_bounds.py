"""Bounded work and validated inputs (issue 21): sensor error figures with physical upper
bounds and only finite sensor samples; rotor_inflow's k finite at idle; the deck-motion
replay's physical checks; parameters a node does not declare refused at start; the landing
duration bounded, the wind seed a whole number, a sensor faster than the integration rate
refused."""

import math
import subprocess
import time

import numpy as np
import pytest
import yaml

from rosutil import domain_id, start_node, stop

from shroudfan_sim.model import ground as gnd
from shroudfan_sim.model.schema import ParameterError, config_file
from shroudfan_sim.model.slots import OUT
from shroudfan_sim.model.vehicle import make_env, make_state
from shroudfan_sim.world import deck_replay as DR
from shroudfan_sim.world import sensors as sen


def _sensors_yaml(tmp_path, values):
    """A copy of config/sensors.yaml with the leaves ``values`` ({dotted key: value})."""
    with open(config_file("sensors.yaml"), encoding="utf-8") as f:
        tree = yaml.safe_load(f)
    for key, v in values.items():
        a, b = key.split(".")
        tree[a][b]["value"] = v
    p = tmp_path / "sensors.yaml"
    p.write_text(yaml.safe_dump(tree), encoding="utf-8")
    return p


# --- (a) sensor parameters: physical upper bounds, finite samples ---------------------------
NOISE_KEYS = [
    "imu.gyro_noise_density",
    "imu.accel_noise_density",
    "fix.horizontal_error",
    "fix.horizontal_noise",
]


@pytest.mark.parametrize("key", NOISE_KEYS)
def test_a_noise_of_1e308_is_refused_at_load_naming_the_key(tmp_path, key):
    # before: the file passed and 1202 of 1204 imu and 30 of 30 fix samples were non-finite
    p = _sensors_yaml(tmp_path, {key: 1e308})
    with pytest.raises(ParameterError) as exc:
        sen.load_config(p)
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith(f"'{key}': non-physical value"), msg


def test_every_error_figure_has_an_upper_bound():
    # each error figure, correlation time and mount component refuses 1e308
    for f in sen.SCHEMA:
        if f.key.endswith((".rate", ".latency", ".origin", ".field_of_view", ".max_incidence")):
            continue
        assert not f.check(1e308), f.key


def _largest_accepted(check):
    """The largest of a ladder of values from 1e308 down that ``check`` accepts."""
    for x in [1e308, 1e200, 1e100, 1e30, 1e12, 1e9, 1e6] + [10.0**k for k in range(5, -7, -1)]:
        if check(x):
            return x
    return 0.0


def _extreme_overrides(rng, top):
    """Overrides of every error figure of the sensors file: the largest value its schema
    accepts (``top``) or one drawn up to it, log-uniformly."""
    out = {}
    for f in sen.SCHEMA:
        key = f.key
        if key.endswith((".rate", ".latency", ".origin", ".range_min", ".range_max")):
            continue
        if key.endswith((".field_of_view", ".max_incidence")):
            continue
        hi = _largest_accepted(f.check)
        if f.shape == (3,):
            sign = rng.choice([-1.0, 1.0], 3)
            out[key] = (sign * (hi if top else hi * rng.uniform(0.0, 1.0, 3))).tolist()
            continue
        lo = hi * 1e-6
        v = hi if top else float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
        if key.endswith(".correlation_time"):
            v = max(v, 1e-3)
        out[key] = v
    return out


def _fly_suite(suite, n, seconds=2.0, rate=400.0):
    """Sample ``suite`` at ``rate`` for ``seconds`` with N vehicles hovering 5 m over a flat
    deck at a range of attitudes; every delivered measurement."""
    X = np.stack(
        [
            make_state(position_ned=(i, 0.0, -5.0), euler=(0.1 * i, -0.05 * i, 0.3 * i))
            for i in range(n)
        ]
    )
    out = np.zeros((n, OUT.N))
    out[:, OUT.slice("total_force")] = [0.0, 0.0, -9.8]
    E = np.tile(make_env(ground=gnd.flat(0.0)), (n, 1))
    spot, q = np.zeros((n, 3)), np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    got = {k: [] for k in sen.SENSOR_NAMES}
    for k in range(int(seconds * rate)):
        t = k / rate
        suite.sample(t, X, out, E, spot, q)
        for name, msgs in suite.pop(t).items():
            got[name] += msgs
    for name, msgs in suite.pop(seconds + 20.0).items():
        got[name] += msgs
    return got


@pytest.mark.parametrize("trial", range(6))
def test_extreme_but_valid_sensor_values_give_only_finite_samples(trial):
    rng = np.random.default_rng(trial)
    over = _extreme_overrides(rng, top=trial < 2)
    n = 3
    suite = sen.SensorSuite(n=n, seed=trial, overrides=over, mass=1.0)
    got = _fly_suite(suite, n)
    for name, msgs in got.items():
        assert len(msgs) > 5, name
        for m in msgs:
            for a in m[1:]:
                a = np.asarray(a, dtype=float)
                if name == "range":  # REP 117: +-inf are readings (no return / too close)
                    assert not np.any(np.isnan(a)), (name, over)
                else:
                    assert np.all(np.isfinite(a)), (name, m, over)


def test_fix_origin_longitude_and_altitude_are_bounded(tmp_path):
    for origin, what in (([0.0, 1e308, 0.0], "longitude"), ([0.0, 0.0, 1e308], "altitude")):
        p = _sensors_yaml(tmp_path, {"fix.origin": origin})
        with pytest.raises(ParameterError, match=f"'fix.origin': {what}"):
            sen.load_config(p)


# --- (b) rotor_inflow's k ----------------------------------------------------------------
def test_rotor_inflow_k_is_finite_when_resting_at_idle(vehicle):
    from shroudfan_sim.nodes.sim_node import K_MAX, ROTOR_INFLOW_FIELDS, ROTOR_INFLOW_SLOTS
    from shroudfan_sim.nodes.sim_node import inflow_values
    from shroudfan_sim.sim.simcore import InitialCondition, SimCore

    core = SimCore(vehicle, initial=InitialCondition(mode="deck"), command_timeout=0.0)
    core.step(40)
    row = core.OUT[0][[OUT.index[s] for _, s in ROTOR_INFLOW_SLOTS]]
    k = ROTOR_INFLOW_FIELDS.index("k")
    # the model's k: +inf without a downwash (the idle rotors' w_D is <= 0)
    assert core.OUT[0][OUT.index["w_D"]] <= 0.0 and math.isinf(row[k])
    values = inflow_values(row)
    assert all(math.isfinite(v) for v in values)
    assert values[k] == K_MAX
    # in flight the model's k is published as it is
    air = SimCore(vehicle, command_timeout=0.0)
    air.step(4)
    row = air.OUT[0][[OUT.index[s] for _, s in ROTOR_INFLOW_SLOTS]]
    assert 0.0 <= row[k] < K_MAX and inflow_values(row)[k] == row[k]


# --- (c) the deck-motion replay ----------------------------------------------------------
def _replay_csv(tmp_path, rows, name="deck.csv"):
    p = tmp_path / name
    p.write_text(
        "# a deck record\nt,n,e,d,roll,pitch,yaw\n"
        + "".join(",".join(repr(float(x)) for x in r) + "\n" for r in rows),
        encoding="utf-8",
    )
    return p


def _rows(n=8, dt=0.1, speed=5.0):
    return [[i * dt, speed * i * dt, 0.0, -0.2 * math.sin(i), 0.05, 0.01, 0.3] for i in range(n)]


@pytest.mark.parametrize(
    "row,col,value,column",
    [
        (4, 1, 1e300, "n"),  # a position of 1e300 m
        (4, 3, 2e4, "d"),
        (5, 1, 1e6, "n, e, d"),  # a jump of 1e6 m in 0.1 s
        (3, 4, 1e6, "roll"),  # 1e6 rad of roll
        (3, 5, 1.0, "pitch"),
        (3, 6, 1e6, "yaw"),
    ],
)
def test_replay_rows_beyond_the_physical_bounds_are_refused_naming_file_line_column(
    tmp_path, row, col, value, column
):
    rows = _rows()
    rows[row][col] = value
    p = _replay_csv(tmp_path, rows)
    with pytest.raises(ValueError) as exc:
        DR.DeckReplay.from_csv(p)
    msg = str(exc.value)
    # the header is line 2, row i is line i + 3
    assert "\n" not in msg and msg.startswith(f"{p}: line {row + 3}, column {column}:"), msg


def test_a_plausible_replay_loads_and_a_byte_order_mark_is_skipped(tmp_path):
    rows = _rows(speed=25.0)  # 50 kn
    p = _replay_csv(tmp_path, rows)
    rp = DR.DeckReplay.from_csv(p)
    assert rp.t1 == pytest.approx(0.7)
    bom = tmp_path / "bom.csv"
    bom.write_bytes(b"\xef\xbb\xbf" + p.read_bytes()[len(b"# a deck record\n") :])
    assert DR.DeckReplay.from_csv(bom).spot(0.3).position == pytest.approx(rp.spot(0.3).position)


def test_binary_and_latin1_replays_name_the_file(tmp_path):
    binary = tmp_path / "deck.bin"
    binary.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(ValueError, match=rf"^{binary}: not UTF-8 text"):
        DR.DeckReplay.from_csv(binary)
    nul = tmp_path / "nul.csv"
    nul.write_bytes(b"t,n,e,d,roll,pitch,yaw\n" + b"\x00" * 64 + b"\n")
    with pytest.raises(ValueError, match=rf"^{nul}: line 2"):
        DR.DeckReplay.from_csv(nul)
    latin = tmp_path / "latin.csv"
    latin.write_bytes(b"t,n,e,d,roll,pitch,yaw # d\xe9but\n0,0,0,0,0,0,0\n")
    with pytest.raises(ValueError, match=rf"^{latin}: not UTF-8"):
        DR.DeckReplay.from_csv(latin)


def _refusal(module, params=(), ros_args=(), timeout=60):
    proc = start_node(module, domain_id(740), params, ros_args=ros_args)
    t0 = time.monotonic()
    try:
        rc = proc.wait(timeout=timeout)
    finally:
        out = stop(proc)
    lines = [ln for ln in out.splitlines() if ln.startswith(f"{module}: refusing to start")]
    return rc, lines, out, time.monotonic() - t0


def test_ship_node_refuses_a_replay_beyond_the_bounds_and_dev_zero(tmp_path):
    rows = _rows()
    rows[3][4] = 1e6
    p = _replay_csv(tmp_path, rows)
    rc, lines, out, _ = _refusal("ship_node", [("replay_csv", p)])
    assert rc == 2 and len(lines) == 1, out
    assert f"{p}: line 6, column roll" in lines[0], out
    rc, lines, out, took = _refusal("ship_node", [("replay_csv", "/dev/zero")])
    assert rc == 2 and len(lines) == 1 and "/dev/zero: larger than 64 MB" in lines[0], out
    assert took < 30.0


# --- (d) parameters a node does not declare ---------------------------------------------
def test_sim_node_refuses_a_misspelt_parameter_suggesting_the_name():
    # before: rate_hzz was ignored and the node ran at its default rate
    rc, lines, out, _ = _refusal("sim_node", [("rate_hzz", 400)])
    assert rc == 2 and len(lines) == 1, out
    assert "unknown parameter 'rate_hzz'" in lines[0] and "'rate_hz'" in lines[0], out
    assert "Traceback" not in out


@pytest.mark.parametrize(
    "module,name,typo,suggested",
    [
        ("trim_node", "trim_node", "vehicle_confg", "vehicle_config"),  # worker threads
        ("referee_node", "landing_referee", "duratio", "duration"),  # spun by spin_once
        ("autopilot_node", "autopilot_node", "status_period", "status_period_s"),
    ],
)
def test_every_node_refuses_a_misspelt_parameter(module, name, typo, suggested):
    proc = start_node(module, domain_id(745), [(typo, 1)])
    try:
        rc = proc.wait(timeout=60)
    finally:
        out = stop(proc)
    lines = [ln for ln in out.splitlines() if ln.startswith(f"{name}: refusing to start")]
    assert rc == 2 and len(lines) == 1, out
    assert f"'{typo}'" in lines[0] and f"'{suggested}'" in lines[0], out


def test_ship_node_refuses_a_misspelt_key_under_the_wildcard_of_a_params_file(tmp_path):
    f = tmp_path / "ship.yaml"
    f.write_text("/**:\n  ros__parameters:\n    sea_stat: 5\n    speed: 6.0\n")
    rc, lines, out, _ = _refusal("ship_node", ros_args=["--params-file", f])
    assert rc == 2 and len(lines) == 1, out
    assert "unknown parameter 'sea_stat'" in lines[0] and "'sea_state'" in lines[0], out


def _runs(module, params=(), ros_args=(), seconds=8.0, until=None):
    """Whether the node still runs ``seconds`` after its start (or once a line containing
    ``until`` is out, waiting up to 90 s for it), and its output."""
    import threading

    proc = start_node(module, domain_id(750), params, ros_args=ros_args)
    lines, seen = [], threading.Event()

    def read():
        for ln in proc.stdout:
            lines.append(ln)
            if until is not None and until in ln:
                seen.set()

    th = threading.Thread(target=read, daemon=True)
    th.start()
    try:
        if until is None:
            time.sleep(seconds)
        else:
            deadline = time.monotonic() + 90.0
            while not seen.is_set() and proc.poll() is None and time.monotonic() < deadline:
                seen.wait(0.1)
            time.sleep(1.0)  # a refusal at the first spin would come now
        alive = proc.poll() is None
    finally:
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        th.join(timeout=5.0)
    return alive, "".join(lines)


def test_correct_params_files_and_ros_parameters_still_start(tmp_path):
    # config/sim.yaml under /** holds every sim_node parameter; use_sim_time and a QoS
    # override are ROS's own
    alive, out = _runs(
        "sim_node",
        [("use_sim_time", "false"), ("qos_overrides./odom.publisher.depth", 5)],
        ros_args=["--params-file", config_file("sim.yaml")],
        until="sim_node running",
    )
    assert alive and "refusing" not in out and "sim_node running" in out, out


def test_the_autopilot_declares_its_landing_parameters_after_start_and_is_judged_after():
    # the deck-landing scenario declares landing.* once start_node has returned: a correct
    # name is accepted, a misspelt one refused all the same
    params = [("scenario", "deck-landing"), ("landing.seed", 3), ("rate_hz", 400.0)]
    alive, out = _runs("autopilot_node", params)
    assert alive and "refusing" not in out, out
    rc, lines, out, _ = _refusal("autopilot_node", params + [("landing.sead", 3)])
    assert rc == 2 and len(lines) == 1, out
    assert "'landing.sead'" in lines[0] and "'landing.seed'" in lines[0], out


# --- (e) the landing duration, the wind seed, sensor rates --------------------------------
def test_landing_duration_beyond_an_hour_is_refused_naming_the_key():
    from shroudfan_sim.scenarios import landing

    with open(config_file("landing.yaml"), encoding="utf-8") as f:
        tree = yaml.safe_load(f)
    assert landing.load_config_tree(tree)["scenario.duration"] == 60.0
    tree["scenario"]["duration"]["value"] = 1e9  # tried to allocate 745 GiB
    with pytest.raises(ParameterError, match=r"^'scenario.duration': non-physical value"):
        landing.load_config_tree(tree)
    tree["scenario"]["duration"]["value"] = landing.SCENARIO_DURATION_MAX
    landing.load_config_tree(tree)


def test_a_fractional_wind_seed_is_refused_naming_the_key():
    from shroudfan_sim.world.wind import Turbulence, Wind

    for seed in (0.5, -1, math.inf, "3"):
        with pytest.raises(ValueError, match="'wind.seed' must be a whole number"):
            Wind(speed=5.0, turbulence="dryden", seed=seed)
    with pytest.raises(ValueError, match="'wind.seed'"):
        Turbulence("dryden", seed=2.5)
    assert Wind(speed=5.0, turbulence="dryden", seed=3.0).seed == 3


def test_sim_node_refuses_a_fractional_wind_seed():
    rc, lines, out, _ = _refusal("sim_node", [("wind.seed", 0.5)])
    assert rc == 2 and len(lines) == 1 and "'wind.seed'" in lines[0], out


def test_a_sensor_faster_than_the_integration_rate_is_refused_naming_its_rate():
    from shroudfan_sim.scenarios.sim_setup import sensor_suite

    with open(config_file("sim.yaml"), encoding="utf-8") as f:
        tree = yaml.safe_load(f)["/**"]["ros__parameters"]

    def flat(d, prefix=""):
        out = {}
        for k, v in d.items():
            out.update(flat(v, f"{prefix}{k}.") if isinstance(v, dict) else {prefix + k: v})
        return out

    g = flat(tree)
    assert sensor_suite(g) is not None
    g["rate_hz"] = 100.0  # the IMU reads at 200 Hz: before, it sampled at 100 Hz silently
    with pytest.raises(ValueError, match=r"'imu.rate': 200 Hz is above the integration rate 100"):
        sensor_suite(g)
    g["sensors.imu"] = False
    assert sensor_suite(g) is not None


# --- (e) a parameter of the wrong type: one line naming the types ---------------------------
@pytest.mark.parametrize(
    "value,given,expected",
    [
        (1, "given 1 (an integer)", "expected a bool (true or false)"),
        ("fast", "given fast (a string)", "expected a number"),
    ],
)
def test_a_wrong_type_at_start_is_one_line_naming_the_types(value, given, expected):
    """`-p lockstep:=1` printed the parameter's description, twice (a FATAL log line and the
    refusal): one line now, the given value and type and the expected type."""
    name = "lockstep" if value == 1 else "rate_hz"
    rc, lines, out, _ = _refusal("sim_node", [(name, value)])
    assert rc == 2 and len(lines) == 1, out
    assert f"parameter '{name}' has the wrong type: {given}, {expected}" in lines[0], out
    assert out.count("refusing to start") == 1 and "Traceback" not in out, out
