"""Every subcommand of `shroudfan-sim --help` under a table of bad values per flag (NaN,
infinities, negative, huge, the wrong type, empty, a directory, the device /dev/zero, a corrupt
or unusable file where the flag takes one): each is exit code 2 with one line on stderr, no
traceback, naming the flag (and the file, when the value is one), and nothing on stdout.

In-process (cli.main): the value checks run before any work, and the work a command would
start (a landing, a campaign, ROS nodes, a fit, a sweep, the conformance checks) is replaced
by a function that fails the test, so a value that got through is a failure, not a long run.
A few cases run the real entry point in a subprocess to show that it behaves the same."""

import os
import re
import subprocess
import sys

import pytest

from shroudfan_sim.cli import main as cli

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
HUGE_INT = str(2**70)  # 1180591620717411303424
LONG_NUMBER = "9" * 5000  # more digits than int() converts, and a float that is inf

# what a command would start once its arguments are checked: none of it may run
_WORK = (
    "shroudfan_sim.scenarios.landing.fly_batch",
    "shroudfan_sim.scenarios.campaign.run",
    "shroudfan_sim.scenarios.demo.run",
    "shroudfan_sim.scenarios.warmup.warm",
    "shroudfan_sim.model.trim.sweep",
    "shroudfan_sim.analysis.identify.identify",
    "shroudfan_sim.analysis.validate.run",
    "shroudfan_sim.analysis.conformance.run",
    "shroudfan_sim.nodes.launcher.run",
    "shroudfan_sim.nodes.launcher.run_deck_landing",
    "shroudfan_sim.nodes.record.record",
    "shroudfan_sim.nodes.trim_client.request_trim",
    "shroudfan_sim.ardupilot.flight.circuit",
    "shroudfan_sim.ardupilot.deck.deck_landing",
    "shroudfan_sim.ardupilot.bridge.Bridge.serve",
)


def _never(*a, **k):
    raise AssertionError("the work started before the arguments were checked")


@pytest.fixture
def no_work(monkeypatch):
    for target in _WORK:
        monkeypatch.setattr(target, _never)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Input files that cannot be used: binary, not YAML, YAML of the wrong shape, a
    landing file whose scenario lasts 1e9 s, an empty file; and a directory."""
    d = tmp_path_factory.mktemp("bad_inputs")
    (d / "binary.yaml").write_bytes(b"\x00\xff\xfe\x89PNG garbage")
    (d / "broken.yaml").write_text("a: [1, 2\n  b: }\n")
    (d / "wrong.yaml").write_text("- just\n- a list\n")
    (d / "empty.yaml").write_text("")
    (d / "latin1.csv").write_bytes("speed,alpha\n\xe9t\xe9,1\n".encode("latin-1"))
    (d / "broken.json").write_text('{"entries": [1, 2')
    (d / "wrong.json").write_text('{"no": "entries"}')
    with open(os.path.join(ROOT, "config", "landing.yaml"), encoding="utf-8") as f:
        text = f.read()
    assert "duration: {value: 60.0," in text
    (d / "long_landing.yaml").write_text(
        text.replace("duration: {value: 60.0,", "duration: {value: 1.0e+9,")
    )
    (d / "a_dir").mkdir()
    (d / "table.csv").write_text("not,a,table\n1,2,3\n")
    return d


# --- the table ----------------------------------------------------------------------------

NUMBERS = ("nan", "inf", "-inf", "-1e9", "1e308", LONG_NUMBER, "abc", "", "1,2")
COUNTS = ("-1", HUGE_INT, "1.5", "abc", "", "nan", LONG_NUMBER)
WIND_OVER_DECK = (
    "nan,0",
    "15,nan",
    "inf,0",
    "15,inf",
    "-5,30",
    "61,0",
    "15,1e308",
    "15,-181",
    "15,180.5",
    "15",
    "15,30,45",
    "abc,def",
    "",
    "60,0",  # a wind the vehicle cannot keep station in over the deck: no regulator
)
# (value, is a path: the message may name the file instead of the flag)
IN_FILES = ("", "{dir}", "/dev/zero", "{binary}", "{broken}", "{wrong}", "{empty}", "{missing}")
OUT_FILES = ("", "{dir}", "/dev/zero", "{missing}/x.png", "/proc/version")
OUT_DIRS = ("", "/dev/zero", "{binary}", "/proc/sys/x")
NEW_DIRS = ("", "{dir}", "/dev/zero", "{missing}/bag")


def _numbers(cmd, flag, values=NUMBERS, skip=()):
    return [(cmd, flag, v) for v in values if v not in skip]


def _cases():
    c = []
    loads = ("loads",)
    for flag in (
        "--speed",
        "--alpha-deg",
        "--beta-x-deg",
        "--h-over-r",
        "--roll-deg",
        "--pitch-deg",
        "--ground-inclination-deg",
        "--sink-rate",
        "--collective-deg",
        "--long-cyclic-deg",
        "--lat-cyclic-deg",
        "--diff-collective-deg",
    ):
        c += _numbers(loads, flag)
    c += [(loads, "--config", v) for v in IN_FILES]
    for cmd in ("trim", "modes", "trim-request"):
        c += _numbers((cmd,), "--speed")
        rest = (cmd, "--speed", "5")
        c += _numbers(rest, "--h-over-r", skip=("inf",))  # 'inf': out of ground effect
        c += _numbers(rest, "--ground-inclination-deg")
        c += _numbers(rest, "--flight-path-deg")
        if cmd != "trim-request":  # (trim_node has its own vehicle)
            c += [(rest, "--config", v) for v in IN_FILES]
    sweep = ("sweep",)
    speeds = tuple(v for v in NUMBERS if v != "1,2")  # (a list of two speeds)
    c += _numbers(sweep, "--speeds", speeds + ("0:1:1e-9", "5:0", "0:35:0", "0:1:2:3"))
    c += _numbers(sweep, "--h-over-r", ("nan", "-1", "-inf", "1e308", "abc", "", "1,1"))
    c += _numbers(sweep, "--ground-inclination-deg") + _numbers(sweep, "--flight-path-deg")
    c += [(sweep, "--config", v) for v in IN_FILES]
    c += [(sweep, f, v) for f in ("--plot-trim", "--plot-root-locus") for v in OUT_FILES]
    c += _numbers(("demo",), "--real-time-factor") + _numbers(("demo",), "--duration")
    c += [(("demo",), "--config", v) for v in IN_FILES]
    c += [(("warm",), "--list=yes", None), (("warm",), "--no-such-flag", None)]
    land = ("land",)
    c += _numbers(land, "--sea-state", COUNTS + ("9",))
    c += _numbers(land, "--wind-over-deck", WIND_OVER_DECK)
    c += _numbers(land, "--seed", COUNTS)
    c += _numbers(land, "--seeds", COUNTS + ("0", "1001"))
    c += [(("land", "--seed", str(2**31 - 1)), "--seeds", "2")]
    c += [(land, "--out", v) for v in OUT_DIRS]
    c += [(land, "--config", v) for v in IN_FILES]
    c += [(land, "--landing-config", v) for v in IN_FILES]
    for scenario in ("default", "deck-landing"):
        ros = ("ros", "--scenario", scenario)
        c += _numbers(ros, "--duration") + _numbers(ros, "--real-time-factor")
        c += _numbers(ros, "--wall-limit")
        c += [(ros, "--record-bag", v) for v in NEW_DIRS]
        c += [(ros, "--config", v) for v in IN_FILES]
    deck = ("ros", "--scenario", "deck-landing")
    c += [(("ros",), "--scenario", v) for v in ("", "nope")]
    c += _numbers(deck, "--sea-state", COUNTS + ("9",))
    c += _numbers(deck, "--wind-over-deck", WIND_OVER_DECK)
    c += _numbers(deck, "--seed", COUNTS)
    c += [(deck, "--out", v) for v in OUT_DIRS]
    c += [(("record",), "--out", v) for v in NEW_DIRS]
    c += _numbers(("record", "--out", "{missing}"), "--duration")
    c += [(("record", "--out", "{missing}"), "--storage", v) for v in ("", "zip")]
    bad_namespaces = ("1 bad", "a//b", "uav-1", "7up", "/ns/9", LONG_NUMBER)
    c += [(("record", "--out", "{missing}"), "--namespace", v) for v in bad_namespaces]
    identify = ("identify", "{table}", "--out", "{missing_out}")
    c += [(("identify", "{table}"), "--out", v) for v in OUT_FILES]
    c += [(identify, "--report", v) for v in OUT_FILES]
    c += [(identify, "--plot-dir", v) for v in OUT_DIRS]
    c += [(identify, "--config", v) for v in IN_FILES]
    c += [(("validate",), "--out", v) for v in OUT_DIRS]
    c += [(("validate", "--out", "{missing}"), "--config", v) for v in IN_FILES]
    conformance = ("conformance",)
    c += [(conformance, "--out", v) for v in OUT_DIRS]
    c += [(conformance, f, v) for f in ("--config", "--compare") for v in IN_FILES]
    c += [
        (conformance, "--baseline", v)
        for v in IN_FILES + ("{broken_json}", "{wrong_json}")
        if v not in ("{broken}", "{wrong}")
    ]
    campaign = ("campaign", "--out", "{missing}")
    c += _numbers(campaign, "--seeds", COUNTS + ("0",))
    c += _numbers(campaign, "--seed", COUNTS)
    c += _numbers(campaign, "--chunk", COUNTS + ("0",))
    c += _numbers(campaign, "--workers", COUNTS + ("0",))
    c += [(campaign, "--config", v) for v in IN_FILES]
    c += [(campaign, f, "") for f in ("--scheduler", "--dashboard")]  # not the default
    c += [(("campaign",), "--out", v) for v in OUT_DIRS]
    c += [(("envelope", "{missing}"), "--level", v) for v in NUMBERS + ("0", "1.5")]
    return c + _cases_of_the_grid_and_files() + _cases_of_ardupilot()


def _cases_of_ardupilot():
    """shroudfan-sim ardupilot bridge|fly|deck: the SITL instance, the parameter file, the
    physics rate, the vehicle, SITL's binary and speedup, the output directory."""
    c = []
    for action in ("bridge", "fly", "deck"):
        cmd = ("ardupilot", action)
        c += _numbers(cmd, "--instance", COUNTS + ("201",))
        c += _numbers(cmd, "--rate", NUMBERS + ("10",))
        c += [(cmd, "--parm", v) for v in IN_FILES]
        c += [(cmd, "--config", v) for v in IN_FILES]
        if action != "fly":
            c += _numbers(cmd, "--sea-state", COUNTS + ("9",))
        if action != "bridge":
            c += _numbers(cmd, "--speedup", NUMBERS + ("0",))
            c += [(cmd, "--sitl", v) for v in IN_FILES]
            c += [(cmd, "--out", v) for v in OUT_DIRS]
    c += [(("ardupilot", "bridge"), "--start", v) for v in ("", "sea")]
    c += _numbers(("ardupilot", "deck"), "--seed", COUNTS)
    c += [(("ardupilot",), "nope", None)]
    return c


def _cases_of_the_grid_and_files():
    """The campaign's grids (scenarios.campaign.parse_values), its dispersion and landing
    files, the envelope's directory and plot, the identification table."""
    c = []
    campaign = ("campaign", "--out", "{missing}")
    for flag in ("--sea-states", "--wod-speeds", "--wod-directions"):
        grid = tuple(v for v in NUMBERS if v != "1,2")  # (a grid of two values)
        c += _numbers(campaign, flag, grid + ("0:1:1e-9", "5:0", "1,,2"))
    c += [(campaign, f, v) for f in ("--dispersions", "--landing") for v in IN_FILES]
    c += [(("envelope",), "{missing}", None), (("envelope",), "/dev/zero", None)]
    c += [(("envelope",), "{binary}", None), (("envelope",), "", None)]
    c += [(("envelope", "{dir}"), "--plot", v) for v in OUT_FILES]
    identify = ("identify", "--out", "{missing_out}")
    c += [(identify, v, None) for v in IN_FILES + ("{latin1}", "{table}")]
    return c


CASES = _cases()


def _fill(text, files):
    if text is None:
        return None
    return text.format(
        dir=files / "a_dir",
        binary=files / "binary.yaml",
        broken=files / "broken.yaml",
        wrong=files / "wrong.yaml",
        empty=files / "empty.yaml",
        missing=files / "missing",
        missing_out=files / "missing.yaml",
        table=files / "table.csv",
        latin1=files / "latin1.csv",
        broken_json=files / "broken.json",
        wrong_json=files / "wrong.json",
    )


def _one_line_naming(rc, out, err, *names):
    """Exit code 2, one line on stderr naming one of names, nothing on stdout."""
    assert rc == 2, (rc, out, err)
    assert "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    line = lines[0]
    assert line.startswith("shroudfan-sim") and ": error: " in line, line
    assert len(line) < 600, line
    assert any(n and n in line for n in names), (names, line)
    assert out == "", out


def _run(capsys, argv):
    try:
        rc = cli.main(argv)
    except SystemExit as exc:  # argparse
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err


def _id(case):
    cmd, flag, value = case
    shown = value if value is None or len(value) < 24 else value[:20] + "..."
    return " ".join(cmd[:1] + cmd[1:3] + (flag, repr(shown) if value is not None else ""))


def test_the_table_covers_every_subcommand(capsys):
    """Every COMMAND `shroudfan-sim --help` lists has cases in the table."""
    rc, out, _ = _run(capsys, ["--help"])
    assert rc == 0
    listed = set(re.findall(r"^    (\S+)", out.split("COMMAND\n", 1)[1], re.MULTILINE))
    assert len(listed) >= 15 and "land" in listed and "trim-request" in listed, listed
    assert {cmd[0] for cmd, _, _ in CASES} == listed


@pytest.mark.parametrize("case", CASES, ids=[_id(c) for c in CASES])
def test_a_bad_value_is_one_line_and_exit_2(case, files, no_work, capsys):
    cmd, flag, value = case
    flag = _fill(flag, files)
    argv = [_fill(x, files) for x in cmd] + [flag]
    if value is not None:
        argv.append(_fill(value, files))
    rc, out, err = _run(capsys, argv)
    if value is None and not flag.startswith("-"):  # a positional path, named as given
        names = [f"'{flag}'"]
    else:
        names = [flag.split("=")[0]]
    if value and os.sep in _fill(value, files):
        names.append(_fill(value, files))  # a file: the line names the flag and the file
    _one_line_naming(rc, out, err, *names)
    assert all(n in err for n in names), (names, err)


# --- the findings of issue 21, with their messages ---------------------------------------------


@pytest.mark.parametrize(
    "argv, words",
    [
        (["land", "--seed", "-1"], ["--seed", "[0, 2147483647]", "-1"]),
        (["land", "--seed", HUGE_INT], ["--seed", HUGE_INT]),
        (["land", "--wind-over-deck", "60,0"], ["--wind-over-deck 60,0", "station"]),
        (["ros", "--scenario", "deck-landing", "--seed", "-1"], ["--seed"]),
        (["ros", "--scenario", "deck-landing", "--wind-over-deck", "60,0"], ["station"]),
        (["land", "--wind-over-deck", "15,1e308"], ["direction", "[-180, 180]"]),
        (["land", "--wind-over-deck", "15,nan"], ["direction", "got nan"]),
        (["land", "--wind-over-deck", "nan,0"], ["speed", "got nan"]),
        (["land", "--seed", "2147483647", "--seeds", "2"], ["--seeds 2", "last seed"]),
    ],
)
def test_the_findings(argv, words, no_work, capsys):
    rc, out, err = _run(capsys, argv)
    _one_line_naming(rc, out, err, words[0])
    for w in words:
        assert w in err, (w, err)


def test_the_direction_message_does_not_say_speed(no_work, capsys):
    rc, out, err = _run(capsys, ["land", "--wind-over-deck", "15,nan"])
    assert "speed" not in err.split("'15,nan'")[1], err


def test_a_landing_lasting_1e9_s_is_refused_naming_the_file(files, no_work, capsys):
    path = str(files / "long_landing.yaml")
    rc, out, err = _run(capsys, ["land", "--landing-config", path])
    _one_line_naming(rc, out, err, "--landing-config")
    assert path in err and "scenario.duration" in err, err


class _Reached(Exception):
    pass


@pytest.mark.parametrize(
    "value, directions",
    [
        ("-180:180:15", [-180.0 + 15.0 * i for i in range(25)]),
        ("-90,90", [-90.0, 90.0]),
        ("-30", [-30.0]),
        ("-1e1:1e1:5", [-10.0, -5.0, 0.0, 5.0, 10.0]),
    ],
)
def test_a_negative_grid_is_a_value_not_an_option(value, directions, files, monkeypatch):
    """`--wod-directions -180:180:15` as given, exponents too (argparse took
    '-180:180:1e-6' for an option: 'expected one argument'); the grid reaches the campaign."""
    seen = []

    def run(spec, *a, **k):
        seen.append(list(spec.wod_directions))
        raise _Reached

    monkeypatch.setattr("shroudfan_sim.scenarios.campaign.run", run)
    argv = ["campaign", "--wod-directions", value, "--out", str(files / "missing")]
    with pytest.raises(_Reached):
        cli.main(argv)
    assert seen[0] == pytest.approx(directions)


def test_an_option_after_a_flag_is_still_an_option(capsys):
    """Only numbers are taken as values: '--seed --json' is a --seed without its value."""
    rc, out, err = _run(capsys, ["land", "--seed", "--json"])
    _one_line_naming(rc, out, err, "--seed")
    assert "expected one argument" in err


# --- the real entry point -----------------------------------------------------------------

SUBPROCESS_CASES = [
    (["land", "--seed", "-1"], "--seed"),
    (["land", "--wind-over-deck", "15,nan"], "direction"),
    (["land", "--wind-over-deck", "60,0", "--seeds", "1"], "--wind-over-deck"),
    (["ros", "--scenario", "deck-landing", "--wind-over-deck", "60,0"], "--wind-over-deck"),
    (["campaign", "--wod-directions", "-180:180:1e-6", "--out", "/nonexistent/x"], "--wod"),
    (["loads", "--config", "/dev/zero"], "/dev/zero"),
]


@pytest.mark.parametrize("argv, name", SUBPROCESS_CASES, ids=[a[0] for a, _ in SUBPROCESS_CASES])
def test_the_program_says_the_same(argv, name):
    env = dict(os.environ, PYTHONPATH=ROOT)
    p = subprocess.run(
        [sys.executable, "-m", "shroudfan_sim.cli.main", *argv],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
        cwd=ROOT,
    )
    _one_line_naming(p.returncode, p.stdout, p.stderr, name)
