"""Campaign integrity and bounds (campaign.py, envelope.py; issue 21): a damaged, swapped or
foreign part file is set aside and its chunk flown again, so the merged table is the
uninterrupted run's; the merged table is checked against its parts; `envelope` names a file
it cannot use in one line; a grid is counted before anything is built; the scheduler
address, the sea states and a failed write are one line; the embedded cluster serves no
dashboard unless asked and stops within seconds on Ctrl-C.

The campaigns are 3 landings of 1 s (no touchdown: their rows are as comparable as longer
ones) in 3 chunks, the smallest grid with a first, a middle and a last chunk; the reference
run and the reruns fly on a Dask cluster in this process (their subject is which chunks are
flown and which rows merged); the interrupt and the full disk are the program in its own
process."""

import json
import logging
import math
import os
import resource
import shutil
import signal
import subprocess
import sys
import time

import pyarrow.parquet as pq
import pytest
import yaml

from shroudfan_sim.cli import main as cli
from shroudfan_sim.scenarios import campaign as cmp
from shroudfan_sim.scenarios import envelope, landing

from campaign_util import start_until_first_part

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ENV = dict(os.environ, PYTHONPATH=ROOT)
GRID = ["--sea-states", "3", "--wod-speeds", "5", "--wod-directions", "0", "--seeds", "3"]
GRID += ["--chunk", "1", "--seed", "7", "--no-progress"]
N_CHUNKS = 3


def _landing_file(d, duration):
    with open(os.path.join(ROOT, "config", "landing.yaml"), encoding="utf-8") as f:
        tree = yaml.safe_load(f)
    tree["scenario"]["duration"]["value"] = duration
    path = d / f"landing-{duration:g}s.yaml"
    path.write_text(yaml.safe_dump(tree), encoding="utf-8")
    return str(path)


@pytest.fixture(scope="module")
def landing_file(tmp_path_factory):
    return _landing_file(tmp_path_factory.mktemp("landing"), 1.0)


def _in_process_client(scheduler, workers):
    """A Dask cluster of one worker thread in this process for dask_client (the futures,
    keys and as_completed of any cluster, no worker process to start)."""
    from distributed import Client, LocalCluster

    assert scheduler is None
    cluster = LocalCluster(
        n_workers=1,
        threads_per_worker=1,
        processes=False,
        dashboard_address=None,
        scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
        silence_logs=logging.ERROR,
    )
    return Client(cluster), cluster


def args(out, landing_file, *extra):
    return ["campaign", *GRID, "--landing", landing_file, "--out", str(out), *extra]


def rows_of(path):
    """The rows of a parquet file without the wall-clock column, NaN made comparable."""
    return [
        {
            k: ("nan" if isinstance(v, float) and math.isnan(v) else v)
            for k, v in r.items()
            if k != "wall_s"
        }
        for r in cmp.read_rows(str(path))
    ]


@pytest.fixture(scope="module")
def reference(tmp_path_factory, landing_file):
    """The uninterrupted campaign: its directory and merged rows."""
    out = tmp_path_factory.mktemp("reference")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(cmp, "dask_client", _in_process_client)
        assert cli.main(args(out, landing_file)) == 0
    assert sorted(os.listdir(out / cmp.PARTS)) == [
        f"chunk-{c:05d}.parquet" for c in range(N_CHUNKS)
    ]
    return out, rows_of(out / cmp.MERGED)


def copy_of(reference, dest, merged=False):
    """The reference's campaign.json and parts (and its merged table) in ``dest``."""
    src = reference[0]
    os.makedirs(dest / cmp.PARTS)
    shutil.copy(src / cmp.MANIFEST, dest / cmp.MANIFEST)
    for name in os.listdir(src / cmp.PARTS):
        shutil.copy(src / cmp.PARTS / name, dest / cmp.PARTS / name)
    if merged:
        shutil.copy(src / cmp.MERGED, dest / cmp.MERGED)
    return dest


def part(out, c):
    return out / cmp.PARTS / f"chunk-{c:05d}.parquet"


# --- the damage a part can come to ------------------------------------------------------


def swap(out):
    shutil.copy(part(out, 1), part(out, 2))  # another chunk's part under chunk 2's name


def flip_bytes(out):
    p = part(out, 2)
    data = bytearray(p.read_bytes())
    mid = len(data) // 2
    data[mid : mid + 16] = bytes(b ^ 0xFF for b in data[mid : mid + 16])
    p.write_bytes(bytes(data))


def truncate(out):
    p = part(out, 2)
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])


def empty(out):
    part(out, 2).write_bytes(b"")


def change_a_value(out):
    """A valid parquet file with the part's own identity, one value of one row changed (a
    column the grid does not check: only the checksum can tell)."""
    p = part(out, 2)
    t = pq.read_table(p)
    i = t.column_names.index("start_aft_m")
    col = t.column(i).to_pylist()
    col[0] += 0.25
    pq.write_table(
        t.set_column(i, t.field(i), [col]).replace_schema_metadata(t.schema.metadata), p
    )


def other_campaign(out):
    """The part's rows with the identity of a campaign of other inputs."""
    p = part(out, 2)
    t = pq.read_table(p)
    ident = json.loads(t.schema.metadata[cmp.PART_KEY])
    ident["inputs_sha256"] = "0" * 64
    pq.write_table(t.replace_schema_metadata({cmp.PART_KEY: json.dumps(ident)}), p)


DAMAGE = {
    "swapped": (swap, "other-chunk"),
    "flipped": (flip_bytes, None),  # unreadable or a checksum, wherever the bytes fall
    "truncated": (truncate, "unreadable"),
    "emptied": (empty, "empty"),
    "changed": (change_a_value, "checksum"),
    "foreign": (other_campaign, "other-campaign"),
}


@pytest.mark.parametrize("what", sorted(DAMAGE))
def test_a_damaged_part_is_set_aside_and_flown_again(
    what, reference, landing_file, tmp_path, monkeypatch, capsys
):
    monkeypatch.setattr(cmp, "dask_client", _in_process_client)
    out = copy_of(reference, tmp_path / "out")
    damage, reason = DAMAGE[what]
    damage(out)
    assert cli.main(args(out, landing_file)) == 0
    captured = capsys.readouterr()
    assert rows_of(out / cmp.MERGED) == reference[1]
    assert f"({1} flown now, {N_CHUNKS - 1} already done)" in captured.out
    said = [line for line in captured.err.splitlines() if "set aside" in line]
    assert len(said) == 1 and "chunk-00002.parquet" in said[0], captured.err
    assert said[0].endswith("chunk 2 is flown again")
    (bad,) = [n for n in os.listdir(out / cmp.PARTS) if ".bad-" in n]
    assert bad.startswith("chunk-00002.parquet.bad-")
    if reason:
        assert bad == f"chunk-00002.parquet.bad-{reason}"

    # the new part has the reference's identity (its checksum covers wall_s: its own), and
    # a rerun flies nothing
    def identity(p):
        ident = json.loads(pq.read_schema(p).metadata[cmp.PART_KEY])
        ident.pop("rows_sha256")
        return ident

    assert identity(part(out, 2)) == identity(part(reference[0], 2))
    assert cli.main(args(out, landing_file)) == 0
    assert f"(0 flown now, {N_CHUNKS} already done)" in capsys.readouterr().out


def test_a_part_damaged_during_the_run_is_found_by_the_merge_and_flown_again(
    reference, landing_file, tmp_path, monkeypatch, capsys
):
    monkeypatch.setattr(cmp, "dask_client", _in_process_client)
    out = copy_of(reference, tmp_path / "out")
    part(out, 2).unlink()  # a chunk left to fly
    merges = []

    def merge_after_damage(*a):
        if not merges:
            part(out, 0).write_bytes(b"")  # while chunk 2 was flying
        merges.append(a)
        return real_merge(*a)

    real_merge = cmp.merge
    monkeypatch.setattr(cmp, "merge", merge_after_damage)
    assert cli.main(args(out, landing_file)) == 0
    captured = capsys.readouterr()
    assert len(merges) == 2 and rows_of(out / cmp.MERGED) == reference[1]
    assert "(2 flown now, 2 already done)" in captured.out
    (said,) = [line for line in captured.err.splitlines() if "set aside" in line]
    assert "chunk-00000.parquet': an empty file" in said and "chunk 0 is flown again" in said
    assert (out / cmp.PARTS / "chunk-00000.parquet.bad-empty").exists()


def test_parts_and_merged_table_carry_their_identity(reference):
    out, rows = reference
    m = json.loads((out / cmp.MANIFEST).read_text())
    assert m["inputs_sha256"] == cmp.inputs_sha256(m["inputs"])
    shas = []
    for c in range(N_CHUNKS):
        t = pq.read_table(part(out, c))
        ident = json.loads(t.schema.metadata[cmp.PART_KEY])
        assert ident["inputs_sha256"] == m["inputs_sha256"] and ident["chunk"] == c
        assert ident["landings"] == [c] and ident["rows"] == 1
        assert ident["rows_sha256"] == cmp.rows_sha256(t)[0]
        shas.append(ident["rows_sha256"])
    t = pq.read_table(out / cmp.MERGED)
    ident = json.loads(t.schema.metadata[cmp.TABLE_KEY])
    assert ident["parts_sha256"] == shas and ident["chunk_rows"] == [1] * N_CHUNKS
    assert cmp.rows_sha256(t, [(0, 1), (1, 2), (2, 3)]) == shas
    # a changed value, a row moved or a column renamed changes the checksum
    base = cmp.rows_sha256(t)[0]
    assert cmp.rows_sha256(t.slice(1).take([1, 0]).append_column("x", [[1, 2]]))[0] != base
    assert cmp.rows_sha256(t.rename_columns(["a", *t.column_names[1:]]))[0] != base


def test_the_api_without_repair_names_a_bad_part(reference, landing_file, tmp_path):
    out = copy_of(reference, tmp_path / "out")
    swap(out)
    spec = cmp.Spec(
        sea_states=(3,),
        wod_speeds=(5.0,),
        wod_directions=(0.0,),
        seeds=3,
        seed=7,
        chunk=1,
        dispersions=cmp.load_dispersions(),
        landing=landing.load_config(landing_file),
    )
    with pytest.raises(cmp.BadFile, match="chunk-00002.parquet': the part of chunk 1"):
        cmp.prepare(spec, str(out))
    assert part(out, 2).exists()  # not set aside without repair
    # a part damaged after the check is found by the merge, with its chunk
    by_chunk = cmp.chunks(spec)
    (out / cmp.PARTS / "chunk-00002.parquet").unlink()
    shutil.copy(part(reference[0], 2), part(out, 2))
    truncate(out)
    with pytest.raises(cmp.BadFile) as e:
        cmp.merge(str(out), by_chunk, spec.inputs_sha256())
    assert e.value.chunk == 2 and e.value.reason == "unreadable"
    assert not (out / cmp.MERGED).exists()


# --- envelope: one line naming the file it cannot use -----------------------------------


def _garbage_table(out):
    (out / cmp.MERGED).write_bytes(b"PAR1 garbage, not a table")
    return out / cmp.MERGED


def _no_sea_state(out):
    t = pq.read_table(out / cmp.MERGED)
    pq.write_table(t.drop(["sea_state"]), out / cmp.MERGED)
    return out / cmp.MERGED


def _no_rows(out):
    t = pq.read_table(out / cmp.MERGED)
    pq.write_table(t.slice(0, 0), out / cmp.MERGED)
    return out / cmp.MERGED


def _changed_table(out):
    t = pq.read_table(out / cmp.MERGED)
    i = t.column_names.index("passed")
    flipped = [not v for v in t.column(i).to_pylist()]
    pq.write_table(
        t.set_column(i, t.field(i), [flipped]).replace_schema_metadata(t.schema.metadata),
        out / cmp.MERGED,
    )
    return out / cmp.MERGED


def _table_of_swapped_parts(out):
    """A merged table whose part of chunk 2 is another's now: they do not agree."""
    swap(out)
    return out / cmp.MERGED


def _part_only(damage):
    def make(out):
        (out / cmp.MERGED).unlink()
        damage(out)
        return part(out, 2)

    return make


def _garbage_part(out):
    part(out, 2).write_bytes(os.urandom(3000))


ENVELOPE_BAD = {
    "garbage table": (_garbage_table, "not a readable parquet file"),
    "table without sea_state": (_no_sea_state, "no column 'sea_state'"),
    "table of 0 rows": (_no_rows, "0 rows"),
    "table changed": (_changed_table, "the rows of chunk 0 do not match their checksum"),
    "table of other parts": (_table_of_swapped_parts, "are not those of its part file"),
    "truncated part": (_part_only(truncate), "not a readable parquet file"),
    "empty part": (_part_only(empty), "an empty file"),
    "garbage part": (_part_only(_garbage_part), "not a readable parquet file"),
    "swapped part": (_part_only(swap), "the part of chunk 1, not of chunk 2"),
}


@pytest.mark.parametrize("what", sorted(ENVELOPE_BAD))
def test_envelope_names_a_bad_file_in_one_line(what, reference, tmp_path, capsys):
    out = copy_of(reference, tmp_path / "out", merged=True)
    make, why = ENVELOPE_BAD[what]
    bad = make(out)
    assert cli.main(["envelope", str(out)]) == 2
    captured = capsys.readouterr()
    err = captured.err.splitlines()
    assert len(err) == 1 and captured.out == "", captured
    assert err[0].startswith("shroudfan-sim envelope: error: ")
    assert f"'{bad}'" in err[0] and why in err[0], err[0]


def test_envelope_skip_bad_leaves_a_bad_part_out(reference, tmp_path, capsys):
    out = copy_of(reference, tmp_path / "out")
    truncate(out)
    assert cli.main(["envelope", str(out), "--skip-bad", "--json"]) == 0
    captured = capsys.readouterr()
    doc = json.loads(captured.out)
    assert not doc["complete"] and doc["sea_states"][0]["flown"] == [[2]]
    (line,) = captured.err.splitlines()
    assert f"'{part(out, 2)}'" in line and "skipped (--skip-bad)" in line
    # a bad merged table is left for the parts (all good here: the whole campaign)
    out = copy_of(reference, tmp_path / "out2", merged=True)
    _changed_table(out)
    assert cli.main(["envelope", str(out), "--skip-bad", "--json"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["sea_states"][0]["flown"] == [[3]]
    assert "landings.parquet'" in captured.err and "the part files read instead" in captured.err


def test_envelope_of_the_reference_is_verified_silently(reference, capsys):
    assert cli.main(["envelope", str(reference[0])]) == 0
    captured = capsys.readouterr()
    assert captured.err == "" and "sea state 3: success rate per cell" in captured.out
    rows, complete = envelope.load(str(reference[0]))
    assert complete and len(rows) == N_CHUNKS


# --- bounds: counted before anything is built -------------------------------------------


def test_a_grid_of_22_million_landings_is_refused_at_once(tmp_path):
    out = tmp_path / "big"
    cmd = [sys.executable, "-m", "shroudfan_sim.cli.main", "campaign", "--sea-states", "4"]
    cmd += ["--wod-speeds", "0:60:1", "--wod-directions=-180:180:1", "--seeds", "1000"]
    cmd += ["--out", str(out)]
    t0 = time.monotonic()
    r = subprocess.run(cmd, env=ENV, capture_output=True, text=True, timeout=60)
    wall = time.monotonic() - t0
    assert r.returncode == 2, r.stderr
    (line,) = r.stderr.splitlines()
    assert "22,021,000 landings" in line and "more than 1,000,000" in line, line
    assert "--max-landings" in line and not out.exists()
    assert wall < 10.0  # the interpreter's start and imports: the check itself is immediate
    spec = cmp.Spec(
        sea_states=(4,),
        wod_speeds=tuple(range(61)),
        wod_directions=tuple(range(-180, 181)),
        seeds=1000,
    )
    t0 = time.monotonic()
    with pytest.raises(cmp.CampaignError, match="22,021,000 landings"):
        cmp.prepare(spec, str(tmp_path / "api"))
    assert time.monotonic() - t0 < 1.0 and not (tmp_path / "api").exists()


def test_max_landings_sets_the_limit(landing_file, tmp_path, capsys):
    assert cli.main(args(tmp_path / "o", landing_file, "--max-landings", "2")) == 2
    err = capsys.readouterr().err
    assert "3 landings" in err and "more than 2 " in err and not (tmp_path / "o").exists()


def test_sea_states_stop_where_land_stops(landing_file, tmp_path, capsys):
    grid = [a if a != "3" else "9" for a in args(tmp_path / "o", landing_file)]
    with pytest.raises(SystemExit) as e:
        cli.main(grid)
    assert e.value.code == 2
    assert "9 outside [0, 8]" in capsys.readouterr().err
    with pytest.raises(SystemExit):  # land's own limit, the same
        cli.main(["land", "--sea-state", "9"])
    spec = cmp.Spec(sea_states=(9,), wod_speeds=(5.0,), wod_directions=(0.0,), seeds=1)
    with pytest.raises(cmp.CampaignError, match="sea state 9: .* sea states 0-8"):
        cmp.check_spec(spec)
    assert not (tmp_path / "o").exists()


def test_an_unknown_scheduler_is_one_line(landing_file, tmp_path, capsys):
    assert cli.main(args(tmp_path / "o", landing_file, "--scheduler", "foo://bar")) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert "--scheduler 'foo://bar'" in line and "unknown address scheme 'foo'" in line
    assert not (tmp_path / "o").exists()  # checked before anything is written


def _file_size_limit(limit):
    def child():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write beyond it fails, EFBIG
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return child


def test_a_write_that_fails_names_its_file(reference, landing_file, tmp_path):
    """The merge of a finished campaign's parts, with files limited to 4 kB (the disk full
    as far as the table is concerned): one line naming the table."""
    out = copy_of(reference, tmp_path / "out")
    r = subprocess.run(
        [sys.executable, "-m", "shroudfan_sim.cli.main", *args(out, landing_file)],
        env=ENV,
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=_file_size_limit(4096),
    )
    assert r.returncode == 2, r.stderr
    (line,) = r.stderr.splitlines()
    assert f"'{out / cmp.MERGED}': cannot write it" in line and "too large" in line, line
    assert not (out / cmp.MERGED).exists()
    assert [n for n in os.listdir(out) if n.startswith(".")] == []  # its temporary removed


# --- the embedded cluster: no dashboard unless asked, a prompt Ctrl-C ---------------------


# run in a process of its own: a dashboard started earlier in a process (another test's
# cluster) leaves its routes served by the next scheduler's HTTP server there
_DASHBOARD_PROBE = """
import json, sys, urllib.error, urllib.request, warnings
from shroudfan_sim.scenarios import campaign as cmp

def get(http, path):
    try:
        with urllib.request.urlopen(f"http://{http.address}:{http.port}{path}", timeout=10) as r:
            return r.status
    except urllib.error.HTTPError as exc:
        return exc.code

if __name__ == "__main__":
    kw = {"dashboard": sys.argv[1]} if len(sys.argv) > 1 else {}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        client, cluster = cmp.dask_client(None, 1, **kw)
    http = cluster.scheduler.http_server
    doc = {"address": http.address, "port": http.port, "health": get(http, "/health"),
           "status": get(http, "/status"), "warnings": [str(w.message) for w in caught]}
    client.close()
    cluster.close()
    print(json.dumps(doc))
"""


def _probe(tmp_path, *dashboard):
    script = tmp_path / "probe.py"
    script.write_text(_DASHBOARD_PROBE, encoding="utf-8")
    r = subprocess.run(
        [sys.executable, str(script), *dashboard],
        env=ENV,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.splitlines()[-1])


@pytest.mark.slow  # starts a Dask cluster
def test_the_embedded_cluster_serves_a_dashboard_only_when_asked(tmp_path):
    doc = _probe(tmp_path)
    assert doc["address"] == "127.0.0.1" and doc["port"] != 8787, doc
    assert doc["health"] == 200 and doc["status"] == 404, doc  # no dashboard there
    assert not any("8787" in w for w in doc["warnings"]), doc  # nor a try for its port
    asked = _probe(tmp_path, "127.0.0.1:0")
    assert asked["status"] == 200, asked


@pytest.mark.slow  # starts a Dask cluster
def test_ctrl_c_stops_a_busy_campaign_within_seconds(tmp_path):
    """Ctrl-C (SIGINT to the process group) while a worker flies a chunk of 30 s landings
    (several seconds of work): the campaign ends within 3 s, the parts so far kept."""
    long_landing = _landing_file(tmp_path, 30.0)
    out = tmp_path / "out"
    p, parts = start_until_first_part(
        [sys.executable, "-m", "shroudfan_sim.cli.main", "campaign", "--sea-states", "3"]
        + ["--wod-speeds", "5", "--wod-directions", "0", "--seeds", "4", "--chunk", "1"]
        + ["--landing", long_landing, "--out", str(out), "--workers", "1", "--no-progress"],
        out,
    )
    time.sleep(0.5)  # the next chunk under way on the worker
    t1 = time.monotonic()
    os.killpg(p.pid, signal.SIGINT)
    _, err = p.communicate(timeout=60)
    wall = time.monotonic() - t1
    assert p.returncode == 130, err
    assert err.rstrip().endswith("shroudfan-sim campaign: interrupted") and "Traceback" not in err
    names = sorted(os.listdir(parts))
    assert names and all(n.startswith("chunk-") and n.endswith(".parquet") for n in names)
    assert len(names) < 4 and not (out / cmp.MERGED).exists()
    assert wall < 3.0, f"{wall:.1f} s from Ctrl-C to the end"
