"""The command line under hostile or clumsy input: bounded sweeps, every
output checked before the computation and written atomically, bad files refused in one line
with exit code 2, never a traceback.  In-process (cli.main) so that they are fast; the
computations that must not start are replaced by a function that fails the test."""

import json
import math
import os
import resource
import subprocess
import sys

import numpy as np
import pytest

from shroudfan_sim.cli import args as cli_args
from shroudfan_sim.cli import main as cli
from shroudfan_sim.cli import model_commands
from shroudfan_sim.analysis import identify as idf

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")


def main(capsys, *argv):
    """cli.main as the console script runs it: (exit code, stdout, stderr)."""
    try:
        rc = cli.main(list(argv))
    except SystemExit as exc:  # argparse
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err


def _one_line_error(err, rc, *words):
    assert rc == 2, err
    assert "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert "error" in last
    for w in words:
        assert w in last, (w, last)


def _never(*a, **k):
    raise AssertionError("the computation started before the arguments were checked")


@pytest.fixture
def no_sweep(monkeypatch):
    from shroudfan_sim.model import trim

    monkeypatch.setattr(trim, "sweep", _never)


# --- sweep: bounded and non-empty ------------------------------------------------------------


def test_sweep_speed_count_bounded_in_a_subprocess_with_little_memory():
    """`sweep --speeds 0:1:1e-9` built a 1e9-element list first and was OOM-killed: run in a
    subprocess under a 1.5 GB address-space limit (so that a regression cannot hurt others)."""
    env = dict(os.environ, PYTHONPATH=ROOT)
    lim = 1536 * 2**20
    r = subprocess.run(
        [sys.executable, "-m", "shroudfan_sim.cli.main", "sweep", "--speeds", "0:1:1e-9"],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
        preexec_fn=lambda: resource.setrlimit(resource.RLIMIT_AS, (lim, lim)),
    )
    _one_line_error(r.stderr, r.returncode, "at most 10000")


@pytest.mark.parametrize(
    "speeds,msg",
    [
        ("5:0:1", "below START"),  # used to exit 0 having done nothing
        ("0:10:0", "STEP must be a finite number > 0"),
        ("0:10:-1", "STEP must be a finite number > 0"),
        ("0:10:nan", "STEP must be a finite number > 0"),
        ("0:10:inf", "STEP must be a finite number > 0"),
        ("0:nan:1", "speeds must be in [0, 60]"),
        ("0:10:1:2", "--speeds must be START:STOP"),
        ("", "--speeds must be START:STOP"),
        (",".join(["1"] * 10001), "at most 10000"),
    ],
)
def test_sweep_bad_speed_ranges(capsys, no_sweep, speeds, msg):
    rc, out, err = main(capsys, "sweep", "--speeds", speeds)
    _one_line_error(err, rc, msg)


def test_sweep_speed_range_is_inclusive_and_exact():
    assert cli_args.speed_list("0:10:5") == [0.0, 5.0, 10.0]
    assert cli_args.speed_list("3:3") == [3.0]
    assert (
        cli_args.speed_list("0:1:0.1")[-1] == pytest.approx(1.0)
        and len(cli_args.speed_list("0:1:0.1")) == 11
    )
    assert len(cli_args.speed_list("0:59.994:0.006")) == 10000  # the limit itself
    with pytest.raises(Exception, match="at most 10000"):
        cli_args.speed_list("0:60:0.006")  # 10001


def test_sweep_duplicate_heights_refused(capsys, no_sweep):
    # two equal heights share one key of the JSON: the second silently replaced the first
    rc, out, err = main(capsys, "sweep", "--h-over-r", "1,1.0")
    _one_line_error(err, rc, "given twice")


def test_sweep_total_trims_bounded(capsys, no_sweep):
    rc, out, err = main(capsys, "sweep", "--speeds", "0:50:0.01", "--h-over-r", "1,2,3")
    _one_line_error(err, rc, "at most 10000 trims")


@pytest.mark.parametrize("flag", ["--plot-trim", "--plot-root-locus"])
def test_sweep_bad_plot_path_checked_before_the_computation(capsys, no_sweep, tmp_path, flag):
    rc, out, err = main(capsys, "sweep", flag, str(tmp_path / "BADDIR" / "x.png"))
    _one_line_error(err, rc, flag, "does not exist")
    (tmp_path / "file").write_text("x")
    rc, out, err = main(capsys, "sweep", flag, str(tmp_path / "file" / "x.png"))
    _one_line_error(err, rc, flag)
    rc, out, err = main(capsys, "sweep", flag, str(tmp_path))
    _one_line_error(err, rc, "is a directory")
    rc, out, err = main(capsys, "sweep", flag, "/proc/x.png")
    _one_line_error(err, rc, "cannot write")


def test_sweep_plots_written_atomically(capsys, tmp_path, monkeypatch):
    """A plot that fails leaves neither a partial nor a temporary file, and the other plot
    (already drawn) is not left behind either."""
    from shroudfan_sim.analysis import plots

    def bad_rl(rl, path):
        open(path, "w").write("partial")
        raise OSError(28, "No space left on device", path)

    monkeypatch.setattr(plots, "root_locus_figure", bad_rl)
    a, b = tmp_path / "trim.png", tmp_path / "rl.png"
    a.write_bytes(b"old")
    rc, out, err = main(
        capsys,
        "sweep",
        "--speeds",
        "0:5:5",
        "--h-over-r",
        "inf",
        "--plot-trim",
        str(a),
        "--plot-root-locus",
        str(b),
    )
    _one_line_error(err, rc, "No space left on device")
    assert a.read_bytes() == b"old" and not b.exists()
    assert sorted(os.listdir(tmp_path)) == ["trim.png"]


# --- vehicle files --------------------------------------------------------------------------


@pytest.fixture
def bad_configs(tmp_path):
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(bytes(range(256)) * 4)
    latin = tmp_path / "latin1.yaml"
    latin.write_bytes(
        open(os.path.join(ROOT, "config", "vehicle.yaml"), "rb")
        .read()
        .replace(b"source:", b"source: caf\xe9", 1)
    )
    tag = tmp_path / "tag.yaml"
    tag.write_text("!!python/object:os.system x\n")
    return {"binary": str(binary), "latin1": str(latin), "tag": str(tag), "device": "/dev/zero"}


@pytest.mark.parametrize(
    "which,msg",
    [
        ("binary", "not UTF-8"),
        ("latin1", "not UTF-8"),
        ("device", "not a regular file"),
        ("tag", "not valid YAML"),
    ],
)
@pytest.mark.parametrize(
    "cmd",
    [
        ["loads"],
        ["trim", "--speed", "5"],
        ["modes", "--speed", "5"],
        ["sweep"],
        ["demo"],
        ["validate", "--out", "OUT"],
        ["identify", "T.csv", "--out", "OUT.yaml"],
    ],
)
def test_bad_vehicle_file_one_line_exit_2(
    capsys, tmp_path, bad_configs, monkeypatch, which, msg, cmd
):
    from shroudfan_sim.analysis import validate

    monkeypatch.setattr(validate, "run", _never)
    monkeypatch.setattr(idf, "read_table", _never)
    cmd = [str(tmp_path / c) if c in ("OUT", "T.csv", "OUT.yaml") else c for c in cmd]
    rc, out, err = main(capsys, *cmd, "--config", bad_configs[which])
    _one_line_error(err, rc, msg)
    assert len(err.strip().splitlines()) == 1  # a multi-line YAML error on one line
    assert not (tmp_path / "OUT").exists() and not (tmp_path / "OUT.yaml").exists()


# --- validate, record, ros: outputs checked first --------------------------------------------


@pytest.fixture
def no_validate(monkeypatch):
    from shroudfan_sim.analysis import validate

    monkeypatch.setattr(validate, "run", _never)


def test_validate_unwritable_out(capsys, tmp_path, no_validate):
    rc, out, err = main(capsys, "validate", "--out", "/proc/x")
    _one_line_error(err, rc, "--out", "cannot write")
    f = tmp_path / "f"
    f.write_text("x")
    rc, out, err = main(capsys, "validate", "--out", str(f))
    _one_line_error(err, rc, "--out", "not a directory")
    rc, out, err = main(capsys, "validate", "--out", str(f / "sub"))
    _one_line_error(err, rc, "--out", "not a directory")


def test_validate_failure_leaves_no_partial_directory(capsys, tmp_path, monkeypatch):
    from shroudfan_sim.analysis import validate

    def half(out_dir, vehicle=None, plots=True):
        open(os.path.join(out_dir, "validation.json"), "w").write("{")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(validate, "run", half)
    out = tmp_path / "new" / "dir"
    rc, _, err = main(capsys, "validate", "--out", str(out))
    _one_line_error(err, rc, "No space left")
    assert os.listdir(tmp_path) == []  # neither the directory nor a temporary
    keep = tmp_path / "old"
    keep.mkdir()
    (keep / "validation.json").write_text("previous")
    rc, _, err = main(capsys, "validate", "--out", str(keep))
    assert (
        rc == 2
        and os.listdir(keep) == ["validation.json"]
        and (keep / "validation.json").read_text() == "previous"
    )


def test_validate_writes_into_existing_and_new_directories(capsys, tmp_path, monkeypatch):
    from shroudfan_sim.analysis import validate

    def fake(out_dir, vehicle=None, plots=True):
        os.makedirs(out_dir, exist_ok=True)
        for n in ("validation.json", "validation.md", "a.png"):
            open(os.path.join(out_dir, n), "w").write(n)

    monkeypatch.setattr(validate, "run", fake)
    for out in (tmp_path / "a" / "b", tmp_path):
        rc, text, err = main(capsys, "validate", "--out", str(out), "--no-plots")
        assert rc == 0, err
        assert {"validation.json", "validation.md", "a.png"} <= set(os.listdir(out))
        assert "validation.md" in text
        assert not [n for n in os.listdir(out) if n.startswith(".")]


@pytest.fixture
def no_record(monkeypatch):
    from shroudfan_sim.nodes import launcher, record

    monkeypatch.setattr(record, "record", _never)
    monkeypatch.setattr(launcher, "run", _never)


def test_record_existing_out_refused_before_starting(capsys, tmp_path, no_record):
    rc, out, err = main(capsys, "record", "--out", str(tmp_path))
    _one_line_error(err, rc, "--out", "already exists")
    rc, out, err = main(capsys, "record", "--out", str(tmp_path / "no" / "bag"))
    _one_line_error(err, rc, "--out", "does not exist")
    rc, out, err = main(capsys, "record", "--out", "/proc/bag")
    _one_line_error(err, rc, "--out", "cannot create")


def test_ros_record_bag_existing_refused_before_starting(capsys, tmp_path, no_record):
    rc, out, err = main(capsys, "ros", "--record-bag", str(tmp_path))
    _one_line_error(err, rc, "--record-bag", "already exists")


# --- identify: outputs checked first, atomic, the input never overwritten --------------------


def _csv(path, n=40, seed=0, extra=None):
    rng = np.random.default_rng(seed)
    from shroudfan_sim.model import params as prm

    cond = np.column_stack(
        [
            rng.uniform(-30, 30, n),
            rng.uniform(-180, 180, n),
            rng.uniform(0, 2, n),
            np.full(n, math.inf),
            np.zeros((n, 3)),
            np.zeros((n, 3)),
        ]
    )
    rad = cond.copy()
    rad[:, [0, 1, 4, 5, 6]] = np.radians(rad[:, [0, 1, 4, 5, 6]])
    C = idf.model_coefficients(prm.load().P, rad)
    with open(path, "w") as f:
        f.write(",".join(idf.REQUIRED) + ",CX,CZ,Cm\n")
        for c, k in zip(cond, C):
            f.write(
                ",".join(f"{x:.6g}" for x in c[:3])
                + ",,"
                + ",".join(f"{x:.6g}" for x in c[4:7])
                + f",{k[0]:.8g},{k[2]:.8g},{k[4]:.8g}\n"
            )
    return str(path)


@pytest.mark.parametrize("which", ["--out", "--report"])
def test_identify_unwritable_output_checked_before_fitting(capsys, tmp_path, monkeypatch, which):
    # --report used to fail after the YAML was written (partial output)
    monkeypatch.setattr(idf, "identify", _never)
    table = _csv(tmp_path / "t.csv")
    out, rep = tmp_path / "fit.yaml", tmp_path / "rep.md"
    paths = {"--out": str(out), "--report": str(rep)}
    for bad in (str(tmp_path / "nodir" / "x"), "/proc/x.md", str(tmp_path)):
        paths[which] = bad
        rc, _, err = main(
            capsys, "identify", table, "--out", paths["--out"], "--report", paths["--report"]
        )
        _one_line_error(err, rc, which)
        assert sorted(os.listdir(tmp_path)) == ["t.csv"]


def test_identify_unwritable_plot_dir_checked_before_fitting(capsys, tmp_path, monkeypatch):
    monkeypatch.setattr(idf, "identify", _never)
    table = _csv(tmp_path / "t.csv")
    rc, _, err = main(
        capsys, "identify", table, "--out", str(tmp_path / "f.yaml"), "--plot-dir", "/proc/x"
    )
    _one_line_error(err, rc, "--plot-dir", "cannot write")
    rc, _, err = main(
        capsys, "identify", table, "--out", str(tmp_path / "f.yaml"), "--plot-dir", table
    )
    _one_line_error(err, rc, "--plot-dir", "not a directory")


def test_identify_refuses_to_overwrite_its_input(capsys, tmp_path, monkeypatch):
    monkeypatch.setattr(idf, "identify", _never)
    table = _csv(tmp_path / "t.csv")
    before = open(table).read()
    for args in (
        ["--out", table],
        ["--out", str(tmp_path / "f.yaml"), "--report", table],
        ["--out", str(tmp_path / "same"), "--report", str(tmp_path / "same")],
    ):
        rc, _, err = main(capsys, "identify", table, *args)
        _one_line_error(err, rc)
    assert open(table).read() == before and sorted(os.listdir(tmp_path)) == ["t.csv"]


def test_identify_outputs_are_atomic(capsys, tmp_path, monkeypatch):
    """A failure while writing the outputs (here the plot) leaves the previous files as they
    were and no temporary behind; a success replaces them all, with the usual permissions."""
    from shroudfan_sim.analysis import plots

    table = _csv(tmp_path / "t.csv")
    out, rep = tmp_path / "fit.yaml", tmp_path / "rep.md"
    out.write_text("previous fit")

    def bad_plot(table, fit, out_dir):
        os.makedirs(out_dir, exist_ok=True)
        open(os.path.join(out_dir, "identification.png"), "w").write("half")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(plots, "identification_figure", bad_plot)
    rc, _, err = main(
        capsys,
        "identify",
        table,
        "--out",
        str(out),
        "--report",
        str(rep),
        "--plot-dir",
        str(tmp_path / "plots"),
    )
    _one_line_error(err, rc, "No space left")
    assert out.read_text() == "previous fit" and not rep.exists()
    assert sorted(os.listdir(tmp_path)) == ["fit.yaml", "t.csv"]
    monkeypatch.undo()
    rc, text, err = main(capsys, "identify", table, "--out", str(out), "--report", str(rep))
    assert rc == 0, err
    assert "hull:" in out.read_text() and "RMS" in rep.read_text()
    umask = os.umask(0)
    os.umask(umask)
    assert (os.stat(out).st_mode & 0o777) == (0o666 & ~umask)
    assert sorted(os.listdir(tmp_path)) == ["fit.yaml", "rep.md", "t.csv"]
    assert "identify: " in err  # progress on stderr


@pytest.mark.parametrize(
    "content,msg",
    [
        (b"\x00\x01\x02\xff\xfe" * 100, "not UTF-8"),
        (
            (
                "alpha_deg,beta_x_deg,k,h_over_r,roll_deg,pitch_deg,gamma_deg,CZ\n"
                "0,0,0,,0,0,0,-0.3 \xb0\n"
            ).encode("latin-1"),
            "not UTF-8 text (byte 0xb0 on line 2)",
        ),
        (
            b"alpha_deg,beta_x_deg,k,h_over_r,roll_deg,pitch_deg,gamma_deg,CZ\n0,0,0,,0,0\x00,0,-0.3\n",
            "column 'pitch_deg'",
        ),
        (
            b"alpha_deg,beta_x_deg,k,h_over_r,roll_deg,pitch_deg,gamma_deg,CZ,CZ\n0,0,0,,0,0,0,-0.3,999\n",
            "duplicate column 'CZ'",
        ),
        (
            b"alpha_deg,beta_x_deg,k,h_over_r,roll_deg,pitch_deg,gamma_deg,CZ\n0,0,0,,0,0,0,1e308\n",
            "row 2, column 'CZ'",
        ),
    ],
)
def test_identify_bad_tables_one_line_exit_2(capsys, tmp_path, content, msg):
    p = tmp_path / "t.csv"
    p.write_bytes(content)
    out = tmp_path / "fit.yaml"
    rc, _, err = main(capsys, "identify", str(p), "--out", str(out))
    _one_line_error(err, rc, msg, "nothing written")
    assert not out.exists()


def test_main_one_line_on_broken_pipe_and_interrupt(capsys, monkeypatch):
    def pipe(a):
        raise BrokenPipeError(32, "Broken pipe")  # `shroudfan-sim ... | head -1`

    def intr(a):
        raise KeyboardInterrupt

    for fn, code in ((pipe, 1), (intr, 130)):
        monkeypatch.setattr(model_commands, "_cmd_loads", fn)
        rc, out, err = main(capsys, "loads")
        assert rc == code and "Traceback" not in err
    monkeypatch.setattr(sys, "stdout", sys.__stdout__)


def test_sweep_still_works_end_to_end(capsys, tmp_path):
    a = tmp_path / "t.png"
    rc, out, err = main(
        capsys, "sweep", "--speeds", "0:5:5", "--h-over-r", "inf", "--json", "--plot-trim", str(a)
    )
    assert rc == 0, err
    assert json.loads(out)["speeds"] == [0.0, 5.0] and a.stat().st_size > 10000
    assert sorted(os.listdir(tmp_path)) == ["t.png"]
