"""Landing campaigns: a grid of sea states x winds over the deck x seeds flown on a Dask cluster.

The grid (sea states, wind-over-deck speeds and directions, ``seeds`` realisations of each
cell) becomes one LandingCase per landing, in the order sea state, speed, direction, seed
index; each landing's dispersions (start point, gust, sensor-noise scale; config/
dispersions.yaml) are drawn from a numpy Generator seeded by (campaign seed, landing index),
and its own seed (waves, turbulence, sensor noise) from (campaign seed, seed index): seed k
of every cell flies the same sea and air realisation (common random numbers, so cells differ
by their conditions rather than by their luck).

The landings are cut into chunks of ``chunk`` consecutive landings; each chunk is one
``landing.fly_batch`` call (the batch kernels fly its landings in lock-step) on a Dask worker.
Results depend only on the chunk's landings, so they are the same on any cluster.  As each
chunk comes back, its rows are written atomically (a temporary file in the same directory,
then os.replace) to ``OUT/parts/chunk-NNNNN.parquet``; ``OUT/campaign.json`` holds the inputs,
the grid and the chunking, so a rerun with the same OUT checks that its inputs match and flies
only the chunks without a part file.  At the end the parts are merged (in landing order) into
``OUT/landings.parquet``.

Every part carries what identifies it, in its parquet file's key-value metadata (``PART_KEY``):
the hash of the campaign's inputs, its chunk, its landings' indices, its row count and a
checksum of its rows (``rows_sha256``: every column's name, type, nulls and values).  A rerun
checks each part against them and against the grid (the rows' inputs columns are the chunk's
landings); a part that fails is set aside, renamed ``chunk-NNNNN.parquet.bad-<reason>`` and
kept for inspection, and its chunk is flown again, with one line saying so.  The merged table
carries the parts' checksums (``TABLE_KEY``) and is read back and checked against them after
it is written.  These files and their checks are campaign_files.py's (envelope.load checks a
campaign's files with them too).

The grid is counted before anything is built: a campaign of more than ``max_landings``
(``MAX_LANDINGS`` by default) is refused.

The vehicle is one of the inputs (``Spec.vehicle``, `shroudfan-sim campaign --config`; the
paper vehicle config/vehicle.yaml by default): its file's name and content hash are in
campaign.json and in every row, and the workers build it from the merged tree sent with each
chunk, so every worker flies the same vehicle whether or not it can read the file.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from ..io.files import atomic_write, leftovers, read_text
from ..model import params as prm
from ..model.params import ParameterError, config_file, read_yaml, validate_leaves
from ..model.schema import Field, nonneg, positive
from .campaign_files import (
    FORMAT,
    MERGED as MERGED,
    PART_KEY as PART_KEY,
    PARTS,
    TABLE_KEY as TABLE_KEY,
    BadFile,
    CampaignError,
    merge,
    part_path,
    read_checked,
    read_rows as read_rows,
    rows_sha256 as rows_sha256,
    set_aside,
    to_table as to_table,
    verify_part,
    verify_table as verify_table,
    write_part,
    write_table as write_table,
)

# landings per fly_batch call: a batch step's Python (the engine's checks, the world's calls)
# is shared by its vehicles: 0.128 s CPU per landing in chunks of 64 against 0.215 s in
# chunks of 16 (bench_landing --cpu 1, issue 23); a 64-landing batch holds ~90 MB of spot
# motion over the 60 s
DEFAULT_CHUNK = 64
RETRIES = 3  # a chunk whose worker raised is run again up to this many times
MANIFEST = "campaign.json"
MAX_MANIFEST_BYTES = 16 * 2**20  # a campaign.json is a few kB
# The largest grid flown without --max-landings: the client holds every landing of the grid
# (about 2.3 kB each: 1e6 landings are 2.3 GB and about a minute to draw) and the merged table
# (about 1 kB a row); 1e6 landings are also about 6 core-weeks at 0.25 landings/s a core.
MAX_LANDINGS = 1_000_000
SEA_STATES = (0, 8)  # the sea states a deck landing is flown in (`land`'s 0-8)

# the schema (model.schema.Field rows: dotted key, unit, shape, check) of config/dispersions.yaml
SCHEMA = [
    Field("dispersions.start_offset", "m", (3,), nonneg),
    Field("dispersions.gust", "m/s", (), nonneg),
    Field("dispersions.gust_duration", "s", (), positive),
    Field("dispersions.sensor_noise", "1", (), nonneg),
]


def load_dispersions(path=None) -> dict:
    """{dotted key: value} of a dispersions file (default config/dispersions.yaml), validated."""
    path = path or config_file("dispersions.yaml")
    tree = read_yaml(path, "dispersions file")
    if not isinstance(tree, dict):
        raise ParameterError("the dispersions file must be a mapping at its top level")
    return validate_leaves(tree, SCHEMA)


def parse_values(text, name, lo, hi, integer=False, limit=10000):
    """A grid axis: comma-separated items, each a number or START:STOP:STEP (STOP included
    when it falls on the grid); sorted, without repeats.  ValueError names the flag."""
    out = []
    for item in str(text).split(","):
        item = item.strip()
        try:
            nums = [float(x) for x in item.split(":")]
        except ValueError:
            raise ValueError(f"{name}: '{item}' is not a number or START:STOP:STEP") from None
        if len(nums) == 1:
            vals = nums
        elif len(nums) == 3:
            a, b, step = nums
            if not (math.isfinite(step) and step > 0):
                raise ValueError(f"{name}: STEP must be > 0 in '{item}'")
            if b < a:
                raise ValueError(f"{name}: STOP below START in '{item}'")
            count = math.floor((b - a) / step + 1e-9) + 1
            if len(out) + count > limit:
                raise ValueError(f"{name}: more than {limit} values")
            vals = [a + k * step for k in range(count)]
        else:
            raise ValueError(f"{name}: '{item}' is not a number or START:STOP:STEP")
        for v in vals:
            if not (math.isfinite(v) and lo <= v <= hi):
                raise ValueError(f"{name}: {v:g} outside [{lo:g}, {hi:g}]")
            if integer and v != round(v):
                raise ValueError(f"{name}: {v:g} is not an integer")
        out.extend(int(round(v)) if integer else round(v, 9) for v in vals)
    return sorted(set(out))


DEFAULT_VEHICLE = "vehicle.yaml"  # the paper vehicle, config/vehicle.yaml


def vehicle_sha256(path=None) -> str:
    """The content hash of a vehicle file (params.vehicle_path resolves ``path``; None: the
    packaged config/vehicle.yaml): sha256 of its bytes; for an overlay (``base:``) of its
    bytes and of its merged tree (params.read_tree: every leaf of its base chain), so that a
    change of a value, unit or source of its base changes it."""
    path = prm.vehicle_path(path)
    with open(path, "rb") as f:
        data = f.read()
    tree = read_yaml(path, "vehicle file")
    if not isinstance(tree, dict) or prm.OVERLAY_BASE not in tree:
        return hashlib.sha256(data).hexdigest()
    merged = json.dumps(prm.read_tree(path), sort_keys=True, default=str)
    return hashlib.sha256(data + b"\0merged " + merged.encode()).hexdigest()


@dataclass(frozen=True)
class VehicleChoice:
    """The vehicle a campaign flies: the file as it was selected (``name``), its content hash
    (vehicle_sha256) and its merged tree (params.read_tree), which a worker builds the Vehicle
    from."""

    name: str
    sha256: str
    tree: dict

    def vehicle(self):
        from ..model.vehicle import Vehicle

        return Vehicle(prm.from_tree(self.tree, self.name))


def vehicle_choice(path=None) -> VehicleChoice:
    """The VehicleChoice of a --config value (None or empty: config/vehicle.yaml); a
    ParameterError naming the file when it cannot be read or is not a valid vehicle file."""
    name = os.fspath(path) if path else DEFAULT_VEHICLE
    resolved = prm.vehicle_path(name)
    tree = prm.read_tree(resolved)
    prm.from_tree(tree, resolved)  # validated here, not first on a worker
    return VehicleChoice(name, vehicle_sha256(resolved), tree)


@dataclass(frozen=True)
class Spec:
    """What a campaign flies: everything its results depend on (and nothing else)."""

    sea_states: tuple
    wod_speeds: tuple
    wod_directions: tuple
    seeds: int = 20
    seed: int = 0  # the campaign seed
    chunk: int = DEFAULT_CHUNK
    dispersions: dict = field(default_factory=dict)  # load_dispersions()
    landing: dict = field(default_factory=dict)  # landing.load_config()
    vehicle: VehicleChoice = field(default_factory=vehicle_choice)

    def inputs(self) -> dict:
        """The inputs as JSON values (what campaign.json records and a rerun compares)."""
        return _plain(
            {
                "sea_states": list(self.sea_states),
                "wod_speeds": list(self.wod_speeds),
                "wod_directions": list(self.wod_directions),
                "seeds": self.seeds,
                "seed": self.seed,
                "chunk": self.chunk,
                "dispersions": dict(sorted(self.dispersions.items())),
                "landing": dict(sorted(self.landing.items())),
                "vehicle_sha256": self.vehicle.sha256,
            }
        )

    def inputs_sha256(self) -> str:
        return inputs_sha256(self.inputs())

    def count(self) -> int:
        """The landings of the grid, counted without building it."""
        return len(self.sea_states) * len(self.wod_speeds) * len(self.wod_directions) * self.seeds


def inputs_sha256(inputs) -> str:
    """The hash of a campaign's inputs (Spec.inputs(), or campaign.json's "inputs")."""
    return hashlib.sha256(json.dumps(inputs, sort_keys=True).encode()).hexdigest()


def check_spec(spec: Spec, max_landings=MAX_LANDINGS):
    """CampaignError unless ``spec`` can be flown: its sea states within SEA_STATES and its
    grid (counted, not built) at most ``max_landings`` landings."""
    lo, hi = SEA_STATES
    bad = [s for s in spec.sea_states if not lo <= s <= hi]
    if bad:
        raise CampaignError(f"sea state {bad[0]}: a deck landing is flown in sea states {lo}-{hi}")
    n = spec.count()
    if n > max_landings:
        raise CampaignError(
            f"{n:,} landings ({len(spec.sea_states)} sea states x {len(spec.wod_speeds)} speeds x "
            f"{len(spec.wod_directions)} directions x {spec.seeds} seeds): more than "
            f"{max_landings:,} (--max-landings N to fly more)"
        )
    if n == 0:
        raise CampaignError("an empty grid: no landings")


def _plain(obj):
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _plain(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def landing_seed(campaign_seed, seed_index):
    """The LandingCase seed of realisation ``seed_index`` of a campaign."""
    seq = np.random.SeedSequence([int(campaign_seed), int(seed_index)])
    return int(seq.generate_state(1, np.uint32)[0])


def draw_dispersions(disp, nominal_offset, min_up, campaign_seed, index):
    """(start_offset (aft, right, up) m, gust m/s, gust duration s, sensor-noise scale) of
    landing ``index``: always five standard normals from its own Generator."""
    rng = np.random.default_rng([int(campaign_seed), int(index)])
    z = rng.standard_normal(5)
    off = (
        np.asarray(nominal_offset, dtype=float)
        + np.asarray(disp["dispersions.start_offset"], dtype=float) * z[:3]
    )
    off[2] = max(off[2], min_up)
    gust = float(disp["dispersions.gust"]) * z[3]
    noise = math.exp(float(disp["dispersions.sensor_noise"]) * z[4])
    return (
        tuple(float(x) for x in off),
        gust,
        float(disp["dispersions.gust_duration"]),
        noise,
    )


@dataclass(frozen=True)
class Landing:
    """One landing of the grid: its place (index, chunk, seed index) and its LandingCase."""

    index: int
    chunk: int
    seed_index: int
    case: object  # landing.LandingCase


def landings(spec: Spec) -> list:
    """The grid x seeds as Landings, in the order sea state, speed, direction, seed index."""
    from .landing import LandingCase

    nominal = spec.landing["approach.start_offset"]
    min_up = float(spec.landing["descent.low_hover_height"])
    seeds = [landing_seed(spec.seed, s) for s in range(spec.seeds)]
    out = []
    for ss in spec.sea_states:
        for v in spec.wod_speeds:
            for d in spec.wod_directions:
                for s in range(spec.seeds):
                    i = len(out)
                    off, gust, gust_t, noise = draw_dispersions(
                        spec.dispersions, nominal, min_up, spec.seed, i
                    )
                    case = LandingCase(
                        sea_state=int(ss),
                        wod_speed=float(v),
                        wod_direction=float(d),
                        seed=seeds[s],
                        start_offset=off,
                        gust=gust,
                        gust_duration=gust_t,
                        sensor_noise=noise,
                    )
                    out.append(Landing(i, i // spec.chunk, s, case))
    return out


def chunks(spec: Spec):
    """{chunk id: [Landing, ...]} in landing order."""
    out = {}
    for ld in landings(spec):
        out.setdefault(ld.chunk, []).append(ld)
    return out


# --------------------------------------------------------------------------------------
# rows and part files

INPUT_COLUMNS = (
    "case",
    "chunk",
    "sea_state",
    "wod_speed",
    "wod_direction",
    "seed_index",
    "seed",
    "start_aft_m",
    "start_right_m",
    "start_up_m",
    "gust_mps",
    "gust_duration_s",
    "sensor_noise",
    "turbulence",
    "airwake",
    "vehicle",
    "vehicle_sha256",
)


def row(ld: Landing, report: dict, vehicle: VehicleChoice) -> dict:
    """One landing's row: its inputs (the vehicle's file and hash among them), outcome,
    failure reasons and every figure."""
    c = ld.case
    r = {
        "case": ld.index,
        "chunk": ld.chunk,
        "sea_state": c.sea_state,
        "wod_speed": c.wod_speed,
        "wod_direction": c.wod_direction,
        "seed_index": ld.seed_index,
        "seed": c.seed,
        "start_aft_m": c.start_offset[0],
        "start_right_m": c.start_offset[1],
        "start_up_m": c.start_offset[2],
        "gust_mps": c.gust,
        "gust_duration_s": c.gust_duration,
        "sensor_noise": c.sensor_noise,
        "turbulence": c.turbulence,
        "airwake": c.airwake,
        "vehicle": vehicle.name,
        "vehicle_sha256": vehicle.sha256,
        "passed": bool(report["passed"]),
        "failures": "; ".join(report["failures"]),
    }
    r.update(report["figures"])
    r["wall_s"] = float(report["wall_s"])
    return r


def fly_chunk(chunk_id, lds, landing_config, vehicle=None):
    """Run on a worker: fly one chunk's landings as one batch with ``vehicle`` (a
    VehicleChoice; None: config/vehicle.yaml); (chunk id, rows, wall s)."""
    from .landing import fly_batch

    vehicle = vehicle if vehicle is not None else vehicle_choice()
    t0 = time.perf_counter()
    results = fly_batch([ld.case for ld in lds], vehicle.vehicle(), config=landing_config)
    return (
        chunk_id,
        [row(ld, res.report, vehicle) for ld, res in zip(lds, results)],
        (time.perf_counter() - t0),
    )


# --------------------------------------------------------------------------------------
# the manifest: inputs checked on a rerun


def manifest(spec: Spec, n_landings, n_chunks, command=None) -> dict:
    return {
        "format": FORMAT,
        "vehicle": spec.vehicle.name,  # the file as selected (its hash is an input)
        "inputs": spec.inputs(),
        "inputs_sha256": spec.inputs_sha256(),  # in every part's identity
        "grid": {
            "order": "sea_state, wod_speed, wod_direction, seed_index",
            "cells": len(spec.sea_states) * len(spec.wod_speeds) * len(spec.wod_directions),
            "landings": n_landings,
        },
        "chunking": {"chunk": spec.chunk, "chunks": n_chunks, "parts": f"{PARTS}/chunk-NNNNN"},
        "command": command,
    }


def _differences(old, new, prefix=""):
    keys = sorted(set(old) | set(new))
    out = []
    for k in keys:
        a, b = old.get(k, "<missing>"), new.get(k, "<missing>")
        if isinstance(a, dict) and isinstance(b, dict):
            out += _differences(a, b, f"{prefix}{k}.")
        elif a != b:
            out.append(f"{prefix}{k}: {json.dumps(a)[:60]} there, {json.dumps(b)[:60]} now")
    return out


def prepare(spec: Spec, out, command=None, repair=False, log=None, max_landings=MAX_LANDINGS):
    """Create OUT (or check that its campaign.json has these inputs); {chunk: [Landing]} and
    the ids of the chunks already written (check_parts: a part that fails its checks is a
    BadFile, or with ``repair`` set aside and its chunk left to fly).  The grid is counted
    first (check_spec): nothing is built for one that cannot be flown."""
    check_spec(spec, max_landings)
    by_chunk = chunks(spec)
    n = sum(len(v) for v in by_chunk.values())
    doc = manifest(spec, n, len(by_chunk), command)
    path = os.path.join(out, MANIFEST)
    os.makedirs(os.path.join(out, PARTS), exist_ok=True)
    if os.path.exists(path):
        try:
            old = json.loads(read_text(path, MAX_MANIFEST_BYTES))
        except (OSError, ValueError) as exc:
            raise CampaignError(f"'{path}': not a campaign manifest ({exc})") from None
        if not isinstance(old, dict) or old.get("format") != FORMAT:
            raise CampaignError(f"'{path}': not a campaign manifest of this format")
        diff = _differences(old.get("inputs", {}), doc["inputs"])
        if any(d.startswith("vehicle_sha256:") for d in diff):
            diff = [
                f"vehicle: '{old.get('vehicle', DEFAULT_VEHICLE)}' there, "
                f"'{spec.vehicle.name}' now (another vehicle_sha256)"
                if d.startswith("vehicle_sha256:")
                else d
                for d in diff
            ]
        if diff:
            raise CampaignError(
                f"'{out}' holds a campaign of other inputs (use another --out): "
                + "; ".join(diff[:5])
                + (f"; and {len(diff) - 5} more" if len(diff) > 5 else "")
            )
        if "inputs_sha256" not in old:  # a campaign.json of before the parts' identities
            _write_manifest(path, {**old, "inputs_sha256": doc["inputs_sha256"]})
    else:
        _write_manifest(path, doc)
    for stale in leftovers(os.path.join(out, PARTS), "chunk-*"):
        os.unlink(stale)  # left by a client killed mid-write (never a finished part)
    done = check_parts(out, by_chunk, spec.inputs_sha256(), repair=repair, log=log)
    return by_chunk, done


def check_parts(out, by_chunk, inputs_hash, repair=False, log=None):
    """The ids of the chunks whose part file is there and passes every check (verify_part:
    this campaign's, this chunk's, its landings, its checksum).  A part that fails is a
    BadFile; with ``repair`` it is set aside (set_aside), one line to ``log`` says so, and its
    chunk is not among the ids (it is flown again)."""
    done = set()
    for cid, lds in by_chunk.items():
        p = part_path(out, cid)
        if not os.path.lexists(p):
            continue
        try:
            table, ident = read_checked(p)
            verify_part(p, table, ident, cid, inputs_hash, lds)
        except BadFile as bad:
            if not repair:
                raise
            _set_aside_and_say(bad, cid, log)
            continue
        done.add(cid)
    return done


def _set_aside_and_say(bad, cid, log):
    dest = set_aside(bad.path, bad.reason)
    _say(
        log,
        f"campaign: '{bad.path}': {bad.why}; set aside as {os.path.basename(dest)}, "
        f"chunk {cid} is flown again",
    )


def _say(log, line):
    if log is None:
        print(line, file=sys.stderr, flush=True)
    else:
        log(line)


def resumed_chunk(out):
    """The chunk of the campaign already in OUT (its campaign.json), None without one: a rerun
    that gives no --chunk resumes with the campaign's own (a default changed since it began
    would otherwise refuse it as a campaign of other inputs)."""
    try:
        doc = json.loads(read_text(os.path.join(out, MANIFEST), MAX_MANIFEST_BYTES))
        chunk = doc["inputs"]["chunk"]
    except (OSError, ValueError, TypeError, KeyError):
        return None  # (prepare says what is wrong with it)
    return chunk if isinstance(chunk, int) and not isinstance(chunk, bool) and chunk >= 1 else None


def _write_manifest(path, doc):
    try:
        atomic_write(path, lambda tmp: _write_json(tmp, doc))
    except OSError as exc:
        raise CampaignError(f"'{path}': cannot write it: {exc.strerror or exc}") from None


def _write_json(path, doc):
    with open(path, "w", encoding="utf-8") as f:
        json.dump(doc, f, indent=1, allow_nan=False)
        f.write("\n")


# --------------------------------------------------------------------------------------
# the cluster


class Progress:
    """landings done / total, rate and ETA on stderr: one line redrawn on a terminal, a line
    per finished chunk otherwise."""

    def __init__(self, total, done=0, stream=None):
        self.total, self.done, self.start_done = total, done, done
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.t0 = time.monotonic()

    def line(self):
        dt = time.monotonic() - self.t0
        new = self.done - self.start_done
        rate = new / dt if dt > 0 else 0.0
        left = self.total - self.done
        eta = f"{_duration(left / rate)}" if rate > 0 else "?"
        pct = 100.0 * self.done / self.total if self.total else 100.0
        return (
            f"campaign: {self.done}/{self.total} landings ({pct:.0f} %), "
            f"{rate:.2f} landings/s, ETA {eta}"
        )

    def update(self, n):
        self.done += n
        if self.tty:
            self.stream.write("\r" + self.line() + "\033[K")
        else:
            self.stream.write(self.line() + "\n")
        self.stream.flush()

    def close(self):
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


def _duration(s):
    s = int(round(s))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


def check_scheduler(address):
    """CampaignError unless ``address`` is a Dask scheduler address of a known protocol
    (tcp://host:port, tls://..., ...): checked before anything is written."""
    from distributed.comm.addressing import parse_address
    from distributed.comm.registry import get_backend

    try:
        get_backend(parse_address(str(address))[0])
    except (ValueError, TypeError) as exc:
        raise CampaignError(f"--scheduler '{address}': {' '.join(str(exc).split())}") from None


def dask_client(scheduler, workers, dashboard=None):
    """(client, cluster or None): a Client of the cluster at ``scheduler``, or of an embedded
    LocalCluster of ``workers`` processes (default: the cores), one thread each, with a
    dashboard only at the address ``dashboard`` asks for (none by default: the scheduler's
    HTTP server, which Dask always starts, then listens on a free port of 127.0.0.1 and
    serves no dashboard)."""
    import logging

    from distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout="30s"), None
        except (OSError, TimeoutError, ValueError) as exc:
            why = " ".join(str(exc).split()) or type(exc).__name__
            raise CampaignError(f"--scheduler '{scheduler}': cannot connect ({why})") from None
    cluster = LocalCluster(
        n_workers=workers or os.cpu_count() or 1,
        threads_per_worker=1,
        processes=True,
        dashboard_address=dashboard,  # None: no dashboard
        scheduler_kwargs=None if dashboard else {"dashboard_address": "127.0.0.1:0"},
        silence_logs=logging.ERROR,
        preload=[__name__],  # dask_setup below, in each worker process
    )
    return Client(cluster), cluster


def stop_workers(cluster, timeout=1.0):
    """Stop the worker processes of an embedded cluster at once (an interrupt): each is asked
    to close and killed after ``timeout`` s, instead of the 4 s a worker busy in a chunk
    otherwise gets; the nannies are closed, so none starts a worker again."""
    import asyncio

    async def stop():
        await asyncio.gather(
            *(w.close(timeout=timeout) for w in list(cluster.workers.values())),
            return_exceptions=True,
        )

    try:
        cluster.sync(stop, callback_timeout=4 * timeout + 2)
    except Exception:  # the cluster's close after it stops what is left
        pass


def dask_setup(worker):
    """Preload of the embedded cluster's worker processes: a Ctrl-C at the terminal reaches
    the whole process group; the campaign process handles it (cancels, closes the cluster,
    which stops these workers), so the workers ignore it instead of dying with a traceback.
    Their scheduler is in the campaign process: a heartbeat that finds it gone is that
    process closing the cluster, not an error to print."""
    import logging
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    logging.getLogger("distributed.worker").addFilter(
        lambda rec: "during heartbeat" not in rec.getMessage()
    )


@dataclass
class Summary:
    out: str
    landings: int
    chunks: int
    flown: int  # chunks flown by this run
    flown_landings: int
    skipped: int  # chunks whose part file was already there
    wall_s: float
    worker_wall_s: float  # sum of the chunks' fly_batch times
    passed: int
    merged: str


def run(
    spec: Spec,
    out,
    scheduler=None,
    workers=None,
    command=None,
    progress=True,
    max_landings=MAX_LANDINGS,
    dashboard=None,
    log=None,
):
    """Fly the chunks of ``spec`` not yet in ``out`` on the cluster; merge; a Summary.  The
    grid is counted and the scheduler's address checked before anything is built or written;
    a part set aside (check_parts, or found bad by the merge) is flown again, up to RETRIES
    times."""
    check_spec(spec, max_landings)
    if scheduler:
        check_scheduler(scheduler)
    by_chunk, done = prepare(spec, out, command, repair=True, log=log, max_landings=max_landings)
    n = sum(len(v) for v in by_chunk.values())
    ihash = spec.inputs_sha256()
    skipped = len(done)
    flown = set()
    t0 = time.perf_counter()
    worker_wall = 0.0
    for attempt in range(RETRIES + 1):
        todo = [c for c in sorted(by_chunk) if c not in done]
        if todo:
            worker_wall += _fly(
                spec, out, by_chunk, todo, done, scheduler, workers, dashboard, progress, attempt
            )
            done.update(todo)
            flown.update(todo)
        try:
            merged, table = merge(out, by_chunk, ihash)
            break
        except BadFile as bad:
            cid = getattr(bad, "chunk", None)
            if cid is None or attempt == RETRIES:
                raise
            _set_aside_and_say(bad, cid, log)
            done.discard(cid)
    passed = int(sum(table.column("passed").to_pylist()))
    return Summary(
        out=out,
        landings=n,
        chunks=len(by_chunk),
        flown=len(flown),
        flown_landings=sum(len(by_chunk[c]) for c in flown),
        skipped=skipped,
        wall_s=time.perf_counter() - t0,
        worker_wall_s=worker_wall,
        passed=passed,
        merged=merged,
    )


def _fly(spec, out, by_chunk, todo, done, scheduler, workers, dashboard, progress, attempt):
    """Fly the chunks ``todo`` on a cluster, each part written as it comes back; the sum of
    their fly_batch times.  An interrupt stops the embedded cluster's workers at once (the
    parts written so far are kept)."""
    n = sum(len(v) for v in by_chunk.values())
    bar = Progress(n, sum(len(by_chunk[c]) for c in done)) if progress else None
    ihash = spec.inputs_sha256()
    token = ihash[:12] + (f"-{attempt}" if attempt else "")
    worker_wall = 0.0
    # dask_client(scheduler, workers): a dashboard only when one is asked for
    kw = {"dashboard": dashboard} if dashboard else {}
    client, cluster = dask_client(scheduler, workers, **kw)
    futures, chunk_of = [], {}
    try:
        from distributed import as_completed

        for c in todo:
            futures.append(
                client.submit(
                    fly_chunk,
                    c,
                    by_chunk[c],
                    spec.landing,
                    spec.vehicle,
                    key=f"landing-chunk-{token}-{c:05d}",
                    retries=RETRIES,
                    pure=False,
                )
            )
            chunk_of[futures[-1].key] = c
        for fut in as_completed(futures):
            try:
                cid, rows, wall = fut.result()
            except Exception as exc:  # retries spent, or its workers kept dying
                raise CampaignError(
                    f"chunk {chunk_of[fut.key]} failed ({type(exc).__name__}: {exc}); "
                    "the chunks written so far are kept (rerun to resume)"
                ) from None
            try:
                write_part(out, cid, by_chunk[cid], rows, ihash)
            except CampaignError as exc:
                raise CampaignError(
                    f"{exc}; the chunks written so far are kept (rerun to resume)"
                ) from None
            worker_wall += wall
            fut.release()
            if bar:
                bar.update(len(rows))
    except BaseException as exc:
        if cluster is not None and isinstance(exc, KeyboardInterrupt):
            stop_workers(cluster)
        else:
            client.cancel(futures)
        raise
    finally:
        if bar:
            bar.close()
        client.close()
        if cluster is not None:
            cluster.close()
    return worker_wall
