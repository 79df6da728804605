#!/usr/bin/env python3
"""Cost of a deck landing flown in a batch (landing.fly_batch).  Prints figures; asserts
nothing (machines are noisy).

    python bench/bench_landing.py [--sizes 1,16,32,64] [--rounds 1] [--profile 32]
                                  [--duration S] [--campaign SEEDS] [--workers 2] [--chunk C]

Cases: the default scenario (config/landing.yaml, LandingCase defaults: wind over the deck
from 30 deg to starboard, no dispersions) across sea states 3, 4, 5 and wind-over-deck
speeds 0, 5, ..., 30 m/s, landing i of a batch in sea state 3 + i % 3 at speed
5 ((i // 3) % 7) with seed i, so every batch size flies the same kind of mix.

Figures:
  1. wall time per landing (s) of one fly_batch call of N landings, N in --sizes, one core
     (the whole call: building the ships and winds, designing the regulators (cached per
     process, designed before the timing), flying, the reports), best of --rounds;
  2. with --profile N: a cProfile breakdown of one N-landing batch by function (own time and
     cumulative time of the 25 costliest functions, and the share of the compiled kernel
     dynamics.step_batch);
  3. with --campaign SEEDS: landings/s of a campaign (campaign.run, the embedded LocalCluster
     of --workers processes, chunks of --chunk) over sea states 3, 4, 5, wind over the deck
     0-30 m/s every 5 and -90-90 deg every 30 (147 cells, the full campaign's mix of
     speeds), SEEDS seeds a cell, into a temporary directory: wall time (cluster start
     included), landings/s, the workers' mean fly_batch s per landing, the load average,
     and the worker processes' CPU time per landing (their rusage once they have ended);
  4. with --cpu SEEDS: the same campaign's chunks flown one after the other in this process
     (campaign.fly_chunk, as a worker does; run it with OPENBLAS_NUM_THREADS=1, as Dask's
     workers are), wall and CPU seconds per landing (CPU time: what a busy machine does not
     inflate) and the landings/s two such cores would give.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import pstats
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from shroudfan_sim.scenarios import landing  # noqa: E402

SPEEDS = (0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0)


def cases(n):
    return [
        landing.LandingCase(sea_state=3 + i % 3, wod_speed=SPEEDS[(i // 3) % 7], seed=i)
        for i in range(n)
    ]


def config(duration):
    cfg = dict(landing.load_config())
    if duration:
        cfg["scenario.duration"] = float(duration)
    return cfg


def warm(cfg, n):
    """Compile the kernels and design the regulators of the first n cases (cached)."""
    short = dict(cfg, **{"scenario.duration": 0.05})
    landing.fly_batch(cases(n), config=short)


def per_landing(cfg, n, rounds):
    best, steps = float("inf"), float("nan")
    for _ in range(rounds):
        t0 = time.perf_counter()
        res = landing.fly_batch(cases(n), config=cfg)
        best = min(best, time.perf_counter() - t0)
        steps = np.nanmax([r.report["figures"]["touchdown_time_s"] for r in res] + [np.nan])
    passed = sum(r.report["passed"] for r in res)
    return best / n, passed, steps


def profile(cfg, n, top=25):
    prof = cProfile.Profile()
    t0 = time.perf_counter()
    prof.enable()
    landing.fly_batch(cases(n), config=cfg)
    prof.disable()
    wall = time.perf_counter() - t0
    s = io.StringIO()
    st = pstats.Stats(prof, stream=s)
    total = st.total_tt
    kernel = sum(v[2] for k, v in st.stats.items() if k[2] == "step_batch")
    print(
        f"\nprofile of one {n}-landing batch: {wall:.1f} s wall under the profiler "
        f"({wall / n:.3f} s per landing), profiled total {total:.1f} s, "
        f"dynamics.step_batch {kernel:.1f} s ({100 * kernel / total:.0f} %)"
    )
    st.sort_stats("tottime").print_stats(top)
    lines = s.getvalue().splitlines()
    start = next(i for i, x in enumerate(lines) if x.strip().startswith("ncalls"))
    for x in lines[start : start + top + 1]:
        print(x)


def campaign_spec(seeds, chunk, duration):
    from shroudfan_sim.scenarios import campaign as cmp

    return cmp.Spec(
        sea_states=(3, 4, 5),
        wod_speeds=SPEEDS,
        wod_directions=(-90.0, -60.0, -30.0, 0.0, 30.0, 60.0, 90.0),
        seeds=seeds,
        chunk=chunk,
        dispersions=cmp.load_dispersions(),
        landing=config(duration),
    )


def campaign(seeds, workers, chunk, duration):
    """Fly the bench campaign on the embedded cluster; print its figures."""
    import tempfile

    from shroudfan_sim.scenarios import campaign as cmp

    import resource

    spec = campaign_spec(seeds, chunk, duration)
    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    with tempfile.TemporaryDirectory() as out:
        s = cmp.run(spec, out, workers=workers, progress=False)
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)  # the worker processes, ended
    cpu = (c1.ru_utime + c1.ru_stime) - (c0.ru_utime + c0.ru_stime)
    print(
        f"\ncampaign: {s.landings} landings in {s.chunks} chunks of {chunk}, {workers} workers: "
        f"{s.wall_s:.1f} s wall, {s.landings / s.wall_s:.2f} landings/s, "
        f"fly_batch {s.worker_wall_s / s.landings:.3f} s per landing (worker mean), "
        f"{s.passed} passed; load average {os.getloadavg()[0]:.2f}"
    )
    if cpu > 0:
        print(
            f"the workers' CPU time: {cpu / s.landings:.3f} s per landing (start and compile "
            f"included; {workers} such cores: {workers * s.landings / cpu:.2f} landings/s)"
        )
    return {
        "landings": s.landings,
        "wall_s": s.wall_s,
        "landings_per_s": s.landings / s.wall_s,
        "workers": workers,
        "passed": s.passed,
        "load_average": list(os.getloadavg()),
    }


def campaign_cpu(seeds, chunk, duration):
    """The bench campaign's chunks in this process: wall and CPU s per landing."""
    from shroudfan_sim.scenarios import campaign as cmp

    spec = campaign_spec(seeds, chunk, duration)
    by_chunk = cmp.chunks(spec)
    first = by_chunk[min(by_chunk)]
    cmp.fly_chunk(-1, first[:1], dict(spec.landing, **{"scenario.duration": 0.05}), spec.vehicle)
    n, wall, cpu = 0, 0.0, 0.0
    for cid, lds in sorted(by_chunk.items()):
        t0, c0 = time.perf_counter(), time.process_time()
        cmp.fly_chunk(cid, lds, spec.landing, spec.vehicle)
        wall += time.perf_counter() - t0
        cpu += time.process_time() - c0
        n += len(lds)
    print(
        f"\ncampaign chunks in this process: {n} landings in chunks of {chunk}: "
        f"{wall / n:.3f} s wall, {cpu / n:.3f} s CPU per landing "
        f"(two such cores: {2 * n / cpu:.2f} landings/s); load average {os.getloadavg()[0]:.2f}"
    )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", default="1,16,32,64", help="batch sizes (comma list)")
    ap.add_argument("--rounds", type=int, default=1, help="runs per size (best taken)")
    ap.add_argument("--profile", type=int, default=32, help="profile a batch of N (0: none)")
    ap.add_argument("--duration", type=float, default=0.0, help="scenario length (0: config)")
    ap.add_argument("--campaign", type=int, default=0, help="campaign of N seeds a cell")
    ap.add_argument("--workers", type=int, default=2, help="campaign worker processes")
    ap.add_argument("--chunk", type=int, default=0, help="campaign chunk (0: the default)")
    ap.add_argument("--json", action="store_true", help="end with the campaign's figures as JSON")
    ap.add_argument("--cpu", type=int, default=0, help="campaign chunks in process, N seeds")
    a = ap.parse_args(argv)
    if a.cpu:
        from shroudfan_sim.scenarios.campaign import DEFAULT_CHUNK

        campaign_cpu(a.cpu, a.chunk or DEFAULT_CHUNK, a.duration)
        return
    if a.campaign:
        from shroudfan_sim.scenarios.campaign import DEFAULT_CHUNK

        d = campaign(a.campaign, a.workers, a.chunk or DEFAULT_CHUNK, a.duration)
        if a.json:  # (one line, the last: bench/bench_all.py reads it)
            print(json.dumps({"campaign": d}))
        return
    cfg = config(a.duration)
    sizes = [int(x) for x in a.sizes.split(",") if x]
    warm(cfg, max(sizes + [a.profile]))
    print(f"scenario {cfg['scenario.duration']:g} s, {cfg['scenario.rate']:g} Hz integration")
    print("   N   s/landing  passed  latest touchdown (s)")
    for n in sizes:
        c, passed, t_last = per_landing(cfg, n, a.rounds)
        print(f"{n:4d}  {c:9.3f}  {passed:3d}/{n:<3d} {t_last:8.1f}")
    if a.profile:
        profile(cfg, a.profile)


if __name__ == "__main__":
    main()
