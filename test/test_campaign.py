"""Landing campaigns (campaign.py, envelope.py, `shroudfan-sim campaign` / `envelope`): the
grid and its dispersions, the independence of a landing from its batch, the same rows on an
embedded and on a real multi-process Dask cluster as flown in this process, a worker killed
mid-campaign, a resumed campaign, a refused change of inputs, and the envelope table and plot.

Cluster processes are started where the cluster is the subject: the program on its embedded
LocalCluster (once, complete; once, interrupted) and a real scheduler with two workers; the
campaign's client runs in this process when the program around it is not the subject, and the
resume of the interrupted campaign flies on an in-process cluster (its subject is which chunks
are flown)."""

import json
import logging
import math
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import yaml

from shroudfan_sim.scenarios import campaign as cmp
from shroudfan_sim.cli import main as cli
from shroudfan_sim.scenarios import envelope, landing
from shroudfan_sim.model.params import ParameterError

from campaign_util import finished_part, start_until_first_part, wait_first_part

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.dirname(sys.executable)
ENV = dict(os.environ, PYTHONPATH=ROOT)
# s of each landing of a campaign: the start of the approach only.  Its rows are the same at
# 1 s as at 3 s (no touchdown: NaN and zero figures, 'no touchdown within the scenario time'),
# so comparing rows is as strong; a chunk of two flies in about 0.4 s instead of 1 s, and the
# campaigns still run for seconds after their first part (the interrupt, the worker kill).
DURATION = 1.0
FLIGHT = 3.0  # s of the landings that test a landing's independence from its batch
# 2 sea states x 2 speeds x 1 direction x 3 seeds = 12 landings, 6 chunks of 2
GRID = ["--sea-states", "3,4", "--wod-speeds", "5:10:5", "--wod-directions", "-30"]
GRID += ["--seeds", "3", "--chunk", "2", "--seed", "7"]
N_LANDINGS, N_CHUNKS = 12, 6


def short_config(duration=FLIGHT):
    cfg = dict(landing.load_config())
    cfg["scenario.duration"] = duration
    return cfg


@pytest.fixture(scope="module")
def landing_file(tmp_path_factory):
    """config/landing.yaml with a short scenario (what --landing takes)."""
    with open(os.path.join(ROOT, "config", "landing.yaml"), encoding="utf-8") as f:
        tree = yaml.safe_load(f)
    tree["scenario"]["duration"]["value"] = DURATION
    path = tmp_path_factory.mktemp("landing") / "landing.yaml"
    path.write_text(yaml.safe_dump(tree), encoding="utf-8")
    return str(path)


def campaign_cmd(out, landing_file, *extra):
    return [sys.executable, "-m", "shroudfan_sim.cli.main", "campaign", *GRID] + [
        "--landing",
        landing_file,
        "--out",
        str(out),
        *extra,
    ]


def campaign_args(out, landing_file, *extra):
    """The arguments of ``campaign_cmd`` for cli.main (the command in this process)."""
    return ["campaign", *GRID, "--landing", landing_file, "--out", str(out), *extra]


def run_campaign(out, landing_file, *extra, timeout=300):
    r = subprocess.run(
        campaign_cmd(out, landing_file, *extra),
        env=ENV,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert r.returncode == 0, r.stderr
    return r


def rows_of(out):
    """The merged rows without the wall-clock column, NaN made comparable."""
    rows = cmp.read_rows(os.path.join(out, cmp.MERGED))
    return [_comparable(r) for r in rows]


def _comparable(r):
    return {
        k: ("nan" if isinstance(v, float) and math.isnan(v) else v)
        for k, v in r.items()
        if k != "wall_s"
    }


def parts_stat(out):
    d = os.path.join(out, cmp.PARTS)
    return {
        p: (os.stat(os.path.join(d, p)).st_ino, os.stat(os.path.join(d, p)).st_mtime_ns)
        for p in sorted(os.listdir(d))
    }


# --- the grid and its dispersions -------------------------------------------------------


def test_grid_axes_inclusive_ranges_and_lists():
    assert cmp.parse_values("0:30:5", "s", 0, 60) == [0, 5, 10, 15, 20, 25, 30]
    dirs = cmp.parse_values("-90:90:15", "d", -180, 180)
    assert len(dirs) == 13 and dirs[0] == -90 and dirs[-1] == 90
    assert cmp.parse_values("0:1:0.1", "s", 0, 60)[-1] == 1.0  # stop kept despite rounding
    assert cmp.parse_values("5,3,4,4", "ss", 0, 9, integer=True) == [3, 4, 5]
    assert cmp.parse_values("0:10:5,30", "s", 0, 60) == [0, 5, 10, 30]
    for bad in ("a", "1:2", "5:0:1", "0:10:0", "70", "3.5"):
        with pytest.raises(ValueError):
            cmp.parse_values(bad, "--x", 0, 60, integer=bad == "3.5")


def spec(**kw):
    base = dict(
        sea_states=(3, 4),
        wod_speeds=(0.0, 10.0),
        wod_directions=(-30.0, 0.0, 30.0),
        seeds=4,
        seed=1,
        chunk=5,
        dispersions=cmp.load_dispersions(),
        landing=landing.load_config(),
    )
    base.update(kw)
    return cmp.Spec(**base)


def test_cases_order_chunks_seeds_and_reproducible_dispersions():
    s = spec()
    lds = cmp.landings(s)
    assert len(lds) == 2 * 2 * 3 * 4
    assert [ld.index for ld in lds] == list(range(48))
    assert [ld.chunk for ld in lds] == [i // 5 for i in range(48)]
    c = lds[4 * 3 + 4 + 2].case  # sea state 3, speed 10, direction 0, seed index 2
    assert (c.sea_state, c.wod_speed, c.wod_direction) == (3, 10.0, 0.0)
    # seed k is the same realisation in every cell; the dispersions differ per landing
    assert len({ld.case.seed for ld in lds if ld.seed_index == 2}) == 1
    assert len({ld.case.seed for ld in lds}) == 4
    assert len({ld.case.start_offset for ld in lds}) == 48
    assert cmp.landings(s) == lds  # drawn from (campaign seed, index): reproducible
    other = cmp.landings(spec(seed=2))
    assert all(a.case != b.case for a, b in zip(lds, other))
    # the draws of a landing do not depend on the grid around it (its index alone)
    assert cmp.landings(spec(chunk=3))[17].case == lds[17].case
    offs = np.array([ld.case.start_offset for ld in lds])
    nominal = np.asarray(s.landing["approach.start_offset"])
    assert np.all(offs[:, 2] >= s.landing["descent.low_hover_height"])
    assert np.all(np.abs(offs - nominal) < 5.0 * np.array([2.0, 1.0, 0.5]) + 1e-9)
    assert all(ld.case.sensor_noise > 0 for ld in lds)
    assert len({np.sign(ld.case.gust) for ld in lds}) == 2  # gusts from both sides


def test_zero_spread_gives_the_nominal_landing():
    disp = dict(cmp.load_dispersions())
    disp["dispersions.start_offset"] = np.zeros(3)
    disp["dispersions.gust"] = 0.0
    disp["dispersions.sensor_noise"] = 0.0
    s = spec(dispersions=disp)
    for ld in cmp.landings(s):
        assert ld.case.start_offset == tuple(s.landing["approach.start_offset"])
        assert ld.case.gust == 0.0 and ld.case.sensor_noise == 1.0


def test_dispersions_file_validated(tmp_path):
    with open(os.path.join(ROOT, "config", "dispersions.yaml"), encoding="utf-8") as f:
        tree = yaml.safe_load(f)
    tree["dispersions"]["gust"]["unit"] = "kn"
    p = tmp_path / "d.yaml"
    p.write_text(yaml.safe_dump(tree), encoding="utf-8")
    with pytest.raises(ParameterError, match="dispersions.gust"):
        cmp.load_dispersions(str(p))
    tree["dispersions"]["gust"]["unit"] = "m/s"
    tree["dispersions"]["start_offset"]["value"] = [1.0, -1.0, 0.0]
    p.write_text(yaml.safe_dump(tree), encoding="utf-8")
    with pytest.raises(ParameterError, match="dispersions.start_offset"):
        cmp.load_dispersions(str(p))


# --- a landing does not depend on its batch ----------------------------------------------


def _same_report(a, b):
    strip = lambda r: json.dumps({k: v for k, v in r.items() if k != "wall_s"}, sort_keys=True)
    return strip(a) == strip(b)


def _same_history(a, b):
    return all(np.array_equal(a[k], b[k], equal_nan=True) for k in a)


A = landing.LandingCase(
    sea_state=4,
    wod_speed=10.0,
    wod_direction=20.0,
    seed=3,
    start_offset=(8.0, 1.0, 4.0),
    gust=1.0,
    sensor_noise=1.3,
)


def test_a_landing_alone_and_in_a_batch_of_others_fly_identically():
    cfg = short_config()
    others = [
        landing.LandingCase(sea_state=2, wod_speed=5.0, wod_direction=-20.0, seed=1),
        landing.LandingCase(sea_state=5, wod_speed=20.0, wod_direction=60.0, seed=9, gust=2.0),
    ]
    alone = landing.fly_batch([A], config=cfg, record=True)[0]
    inside = landing.fly_batch([others[0], A, others[1]], config=cfg, record=True)[1]
    assert _same_report(alone.report, inside.report)
    assert _same_history(alone.history, inside.history)
    assert inside.history["t"].size > 100


def test_a_landing_beside_a_near_identical_one_flies_as_alone():
    cfg = short_config()
    twin = landing.LandingCase(
        sea_state=4, wod_speed=10.0, wod_direction=20.0, seed=5, start_offset=(8.0, 1.0, 4.002)
    )
    alone = landing.fly_batch([A], config=cfg, record=True)[0]
    inside = landing.fly_batch([twin, A], config=cfg, record=True)[1]
    assert _same_history(alone.history, inside.history)


# --- campaigns on Dask clusters ---------------------------------------------------------


def _in_process_client(scheduler, workers):
    """cmp.dask_client's stand-in for the tests whose subject is not the cluster: a Dask
    cluster of one worker thread in this process (no worker processes to start, the kernels
    already loaded), the same futures, keys, retries and as_completed as any cluster."""
    from distributed import Client, LocalCluster

    assert scheduler is None, "the in-process cluster stands in for the embedded one only"
    cluster = LocalCluster(
        n_workers=1,
        threads_per_worker=1,
        processes=False,
        dashboard_address=":0",  # not 8787, which another cluster may hold
        silence_logs=logging.ERROR,
    )
    return Client(cluster), cluster


@pytest.fixture
def in_process(monkeypatch):
    monkeypatch.setattr(cmp, "dask_client", _in_process_client)


@pytest.fixture(scope="module")
def embedded(tmp_path_factory, landing_file):
    """The campaign on the embedded LocalCluster (2 processes): the reference rows."""
    out = tmp_path_factory.mktemp("embedded")
    r = run_campaign(out, landing_file, "--workers", "2")
    return out, r


def _grid_spec(landing_file):
    """The campaign Spec of GRID (the command line's grid) with this landing file."""
    return cmp.Spec(
        sea_states=(3, 4),
        wod_speeds=(5.0, 10.0),
        wod_directions=(-30.0,),
        seeds=3,
        seed=7,
        chunk=2,
        dispersions=cmp.load_dispersions(),
        landing=landing.load_config(landing_file),
    )


def _flown_here(landing_file):
    """The rows of GRID flown chunk by chunk in this process (cmp.fly_chunk, the function a
    worker runs), in landing order, as rows_of gives them."""
    s = _grid_spec(landing_file)
    rows = []
    for c, lds in sorted(cmp.chunks(s).items()):
        cid, chunk_rows, _ = cmp.fly_chunk(c, lds, s.landing)
        assert cid == c
        rows += [_comparable(r) for r in chunk_rows]
    return rows


@pytest.mark.slow  # starts a Dask cluster
def test_embedded_cluster_campaign(embedded, landing_file):
    out, r = embedded
    rows = rows_of(out)
    # the cluster's rows are those of the same chunks flown in this process
    assert rows == _flown_here(landing_file)
    assert [x["case"] for x in rows] == list(range(N_LANDINGS))
    assert [x["chunk"] for x in rows] == [i // 2 for i in range(N_LANDINGS)]
    assert sorted(os.listdir(os.path.join(out, cmp.PARTS))) == [
        f"chunk-{c:05d}.parquet" for c in range(N_CHUNKS)
    ]
    assert f"{N_LANDINGS} landings in {N_CHUNKS} chunks ({N_CHUNKS} flown now" in r.stdout
    first = rows[0]
    assert set(landing.TouchdownMonitor.FIELDS) <= set(first)
    assert {"passed", "failures", "seed", "sea_state", "wod_speed", "start_up_m"} <= set(first)
    # each row is the landing's own: its inputs round-trip to the grid's LandingCase
    m = json.loads((out / cmp.MANIFEST).read_text())
    assert m["grid"]["landings"] == N_LANDINGS and m["chunking"]["chunks"] == N_CHUNKS
    assert m["inputs"]["landing"]["scenario.duration"] == DURATION
    assert rows[5]["seed"] == cmp.landing_seed(7, 2)
    assert all(x["failures"] == "no touchdown within the scenario time" for x in rows)
    assert "landings/s, ETA" in r.stderr  # the progress line
    # the part files hold exactly the merged rows
    parts = []
    for c in range(N_CHUNKS):
        parts += [_comparable(x) for x in cmp.read_rows(cmp.part_path(str(out), c))]
    assert parts == rows


def _free_port_address(sched_file, timeout=60.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if os.path.exists(sched_file):
            try:
                with open(sched_file, encoding="utf-8") as f:
                    return json.load(f)["address"]
            except (ValueError, KeyError):
                pass
        time.sleep(0.1)
    raise AssertionError("the dask scheduler did not start")


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """`dask scheduler` and two `dask worker` processes on localhost (the venv's bin)."""
    d = tmp_path_factory.mktemp("cluster")
    sched_file = str(d / "scheduler.json")
    procs = []

    def start(args, name):
        log = open(d / f"{name}.log", "w")
        p = subprocess.Popen(
            args,
            env=ENV,
            cwd=str(d),
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        procs.append(p)
        return p

    start(
        [
            os.path.join(BIN, "dask"),
            "scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            "0",
            "--no-dashboard",
            "--scheduler-file",
            sched_file,
        ],
        "scheduler",
    )
    address = _free_port_address(sched_file)
    workers = [
        start(
            [
                os.path.join(BIN, "dask"),
                "worker",
                address,
                "--nthreads",
                "1",
                "--nworkers",
                "1",
                "--no-dashboard",
                "--name",
                f"w{i}",
                "--local-directory",
                str(d / f"w{i}"),
            ],
            f"worker{i}",
        )
        for i in range(2)
    ]
    from distributed import Client

    with Client(address, timeout="30s") as c:
        c.wait_for_workers(2, timeout=60)
    yield address, workers
    for p in reversed(procs):
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGTERM)
    for p in procs:
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()


# The campaign's client runs in this process (cli.main: the command without its interpreter
# start, which test_embedded_cluster_campaign runs as a program); the cluster is the real one.


@pytest.mark.slow  # starts a Dask cluster
def test_real_cluster_gives_the_embedded_rows(embedded, cluster, landing_file, tmp_path, capsys):
    address, _ = cluster
    assert cli.main(campaign_args(tmp_path, landing_file, "--scheduler", address)) == 0
    assert f"({N_CHUNKS} flown now, 0 already done)" in capsys.readouterr().out
    assert rows_of(tmp_path) == rows_of(embedded[0])


@pytest.mark.slow  # starts a Dask cluster
def test_worker_killed_mid_campaign_loses_no_row(
    embedded, cluster, landing_file, tmp_path, capsys
):
    address, workers = cluster
    rc = []
    args = campaign_args(tmp_path, landing_file, "--scheduler", address)
    client = threading.Thread(target=lambda: rc.append(cli.main(args)), daemon=True)
    client.start()
    parts = wait_first_part(tmp_path, client.is_alive, "the campaign")
    os.killpg(workers[0].pid, signal.SIGKILL)  # the worker and its nanny, mid-campaign
    written = [n for n in os.listdir(parts) if finished_part(n)]
    assert len(written) < N_CHUNKS
    client.join(timeout=240)
    assert not client.is_alive() and rc == [0], capsys.readouterr().err
    workers[0].wait()
    assert rows_of(tmp_path) == rows_of(embedded[0])


# --- resuming, refusing ------------------------------------------------------------------


@pytest.mark.slow  # starts a Dask cluster
def test_interrupted_campaign_resumes_without_flying_a_chunk_again(
    embedded, landing_file, tmp_path, capsys, in_process
):
    # one worker process: the same preload and cancel as any number (two, the
    # embedded test's), one process fewer to start and to stop on the 2-core CI machine
    p, parts = start_until_first_part(
        campaign_cmd(tmp_path, landing_file, "--workers", "1"), tmp_path
    )
    os.killpg(p.pid, signal.SIGINT)  # Ctrl-C: to the campaign and its cluster's processes
    out, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    assert err.rstrip().endswith("shroudfan-sim campaign: interrupted")
    assert "KeyboardInterrupt" not in err, err  # the cluster's workers leave it to us
    names = sorted(os.listdir(parts))
    assert names and all(finished_part(n) for n in names)
    assert len(names) < N_CHUNKS  # interrupted, with finished parts only
    assert not (tmp_path / cmp.MERGED).exists()
    before = parts_stat(tmp_path)
    # the parts so far are an envelope of their own already
    rows, complete = envelope.load(str(tmp_path))
    assert not complete and len(rows) == 2 * len(names)
    # the resume is cmp.run's bookkeeping (the parts there, the chunks still to fly), not the
    # cluster's: the command in this process, its chunks on the in-process cluster
    capsys.readouterr()
    assert cli.main(campaign_args(tmp_path, landing_file)) == 0
    done = len(before)
    assert f"({N_CHUNKS - done} flown now, {done} already done)" in capsys.readouterr().out
    after = parts_stat(tmp_path)
    assert {k: after[k] for k in before} == before  # not written again
    assert rows_of(tmp_path) == rows_of(embedded[0])
    # a third run flies nothing
    assert cli.main(campaign_args(tmp_path, landing_file)) == 0
    assert f"(0 flown now, {N_CHUNKS} already done)" in capsys.readouterr().out
    assert parts_stat(tmp_path) == after


def test_changed_inputs_with_the_same_out_refused(tmp_path, landing_file, capsys):
    s = _grid_spec(landing_file)
    by_chunk, done = cmp.prepare(s, str(tmp_path))
    assert len(by_chunk) == N_CHUNKS and done == set()
    manifest = (tmp_path / cmp.MANIFEST).read_bytes()
    base = GRID + ["--landing", landing_file, "--out", str(tmp_path)]
    for flag, value in (("--seeds", "4"), ("--seed", "8"), ("--chunk", "3")):
        args = list(base)
        args[args.index(flag) + 1] = value
        assert cli.main(["campaign", *args]) == 2
        err = capsys.readouterr().err
        assert "holds a campaign of other inputs" in err and flag.strip("-") in err
    # without --chunk a rerun takes the campaign's own (64 is the default since issue 23,
    # 16 before: a campaign begun before would otherwise be refused for its chunk)
    args = [a for i, a in enumerate(base) if "--chunk" not in base[max(i - 1, 0) : i + 1]]
    args[args.index("--seeds") + 1] = "4"
    assert cmp.resumed_chunk(str(tmp_path)) == 2 != cmp.DEFAULT_CHUNK
    assert cli.main(["campaign", *args]) == 2
    err = capsys.readouterr().err
    assert "holds a campaign of other inputs" in err and "seeds" in err and "chunk" not in err
    assert cmp.resumed_chunk(str(tmp_path / "none")) is None
    assert (
        cli.main(["campaign", *base, "--landing", os.path.join(ROOT, "config", "landing.yaml")])
        == 2
    )
    assert "scenario.duration" in capsys.readouterr().err
    assert (tmp_path / cmp.MANIFEST).read_bytes() == manifest
    assert os.listdir(tmp_path / cmp.PARTS) == []
    # a damaged part file is named, not flown over
    (tmp_path / cmp.PARTS / "chunk-00001.parquet").write_bytes(b"not parquet")
    with pytest.raises(cmp.CampaignError, match="chunk-00001"):
        cmp.prepare(s, str(tmp_path))


# --- the envelope ------------------------------------------------------------------------


def _envelope_rows():
    """Sea states 3 and 5, speeds 0-20 m/s, directions -60..60 deg, 10 landings a cell; the
    passes fall with the speed and the crosswind (and more so in sea state 5)."""
    rows = []
    for ss in (3, 5):
        for v in (0.0, 10.0, 20.0):
            for d in (-60.0, 0.0, 60.0):
                n_pass = max(0, 10 - int(v / 10) * (2 if ss == 5 else 1) * (1 + abs(d) // 60))
                for k in range(10):
                    rows.append(
                        {
                            "sea_state": ss,
                            "wod_speed": v,
                            "wod_direction": d,
                            "seed_index": k,
                            "passed": k < n_pass,
                            "failures": "" if k < n_pass else "bounce",
                        }
                    )
    return rows


def test_envelope_table_and_plot(tmp_path, capsys):
    rows = _envelope_rows()
    cmp.write_table(rows, str(tmp_path / cmp.MERGED))
    envs = envelope.envelopes(cmp.read_rows(str(tmp_path / cmp.MERGED)))
    assert sorted(envs) == [3, 5]
    e5 = envs[5]
    assert e5.speeds.tolist() == [0.0, 10.0, 20.0] and e5.directions.tolist() == [-60, 0, 60]
    np.testing.assert_array_equal(e5.flown, 10)
    np.testing.assert_allclose(e5.rate, [[1.0, 1.0, 1.0], [0.6, 0.8, 0.6], [0.2, 0.6, 0.2]])
    png = tmp_path / "envelope.png"
    assert cli.main(["envelope", str(tmp_path), "--plot", str(png), "--level", "0.7"]) == 0
    text = capsys.readouterr().out
    assert "sea state 3: success rate per cell (75/90 landings passed; * below 0.7)" in text
    lines = text.splitlines()
    i = lines.index("sea state 5: success rate per cell (60/90 landings passed; * below 0.7)")
    assert lines[i + 3].split() == ["10", "0.60*", "0.80", "0.60*"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20000
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []
    assert cli.main(["envelope", str(tmp_path), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["complete"] and doc["sea_states"][0]["rate"][2] == [0.6, 0.8, 0.6]


@pytest.mark.slow  # starts a Dask cluster
def test_envelope_of_a_real_campaign(embedded, tmp_path, capsys):
    png = tmp_path / "e.png"
    assert cli.main(["envelope", str(embedded[0]), "--plot", str(png)]) == 0
    text = capsys.readouterr().out
    assert "sea state 4: success rate per cell (0/6 landings passed" in text
    assert png.stat().st_size > 10000
    assert cli.main(["envelope", str(tmp_path / "none")]) == 2
    assert "no landings.parquet and no part files" in capsys.readouterr().err
