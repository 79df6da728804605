"""The deck-landing commands without ROS: land, campaign, envelope."""

from __future__ import annotations

import json
import os
import sys

from ..io.files import Staged
from ..io.jsonable import jsonable
from .args import (
    CliError,
    add_landing_case,
    axis,
    check_out_dir,
    check_out_file,
    config_input,
    count,
    finite,
    load_params,
)


def add_vehicle_config(p):
    """--config of the commands that fly a deck landing (land, campaign, ros)."""
    p.add_argument(
        "--config",
        default=None,
        metavar="YAML",
        help="vehicle YAML (default: the paper vehicle, config/vehicle.yaml; a bare name such "
        "as vehicle_measured.yaml is looked up in config/)",
    )


def add_campaign(sub):
    p = sub.add_parser(
        "campaign",
        help="fly a grid of deck landings (sea states x wind over the deck x seeds) on Dask",
        description="Each chunk of landings is one batch (landing.fly_batch) on a Dask worker: "
        "an embedded local cluster, or the cluster at --scheduler.  Rows are written chunk by "
        "chunk to OUT/parts; a rerun with the same --out and inputs flies only the missing "
        "chunks; OUT/landings.parquet is the merged table.",
    )
    p.add_argument(
        "--sea-states",
        type=axis("--sea-states", 0, 8, integer=True),  # land's 0-8 (campaign.SEA_STATES)
        default=[3, 4, 5],
        help="sea states 0-8, a comma list or START:STOP:STEP (default 3,4,5)",
    )
    p.add_argument(
        "--wod-speeds",
        type=axis("--wod-speeds", 0.0, 60.0),
        default=axis("--wod-speeds", 0.0, 60.0)("0:30:5"),
        help="m/s, START:STOP:STEP (inclusive) or a comma list (default 0:30:5)",
    )
    p.add_argument(
        "--wod-directions",
        type=axis("--wod-directions", -180.0, 180.0),
        default=axis("--wod-directions", -180.0, 180.0)("-90:90:15"),
        help="deg off the bow the wind comes from, + starboard (default -90:90:15)",
    )
    p.add_argument(
        "--seeds", type=count("--seeds", 1, 100000), default=20, help="landings per cell"
    )
    p.add_argument("--seed", type=count("--seed", 0, 2**31 - 1), default=0, help="campaign seed")
    p.add_argument(
        "--dispersions", default=None, metavar="FILE.yaml", help="default config/dispersions.yaml"
    )
    p.add_argument(
        "--landing", default=None, metavar="FILE.yaml", help="default config/landing.yaml"
    )
    add_vehicle_config(p)
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="a running Dask scheduler (tcp://host:8786); default an embedded local cluster",
    )
    p.add_argument(
        "--chunk",
        type=count("--chunk", 1, 4096),
        default=None,
        help="landings per batch (default: the campaign's own when OUT holds one, else 64)",
    )
    p.add_argument(
        "--workers",
        type=count("--workers", 1, 4096),
        default=None,
        help="processes of the embedded cluster (default: the cores)",
    )
    p.add_argument(
        "--max-landings",
        type=count("--max-landings", 1, 10**12),
        default=None,
        metavar="N",
        help="the largest grid flown (default 1000000): a larger one is refused before "
        "anything is built",
    )
    p.add_argument(
        "--dashboard",
        default=None,
        metavar="ADDRESS",
        help="serve the embedded cluster's Dask dashboard at ADDRESS (e.g. 127.0.0.1:8787); "
        "default none",
    )
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=_cmd_campaign)
    p = sub.add_parser(
        "envelope",
        help="landing success rate per wind-over-deck cell of a campaign (polar plot, table)",
    )
    p.add_argument("dir", metavar="DIR", help="a campaign's --out")
    p.add_argument("--plot", default=None, metavar="FILE.png")
    p.add_argument(
        "--level",
        type=finite("--level", 0.0, 1.0, lo_open=True),
        default=0.9,
        help="success rate of the limit contour (default 0.9)",
    )
    p.add_argument("--json", action="store_true", help="print the cells as one JSON document")
    p.add_argument(
        "--skip-bad",
        action="store_true",
        help="leave out a part file that fails its checks (a line each on stderr) instead of "
        "stopping at it",
    )
    p.set_defaults(func=_cmd_envelope)


def _cmd_campaign(a):
    from ..scenarios import campaign as cmp

    for flag, address in (("--scheduler", a.scheduler), ("--dashboard", a.dashboard)):
        if address is not None and not address.strip():  # (not the default: omit the flag)
            raise CliError(f"{flag}: empty address")
    if a.scheduler is not None and a.workers is not None:
        raise CliError("--workers: the embedded cluster's size; not with --scheduler")
    if a.scheduler is not None and a.dashboard is not None:
        raise CliError("--dashboard: the embedded cluster's; a --scheduler serves its own")
    out = check_out_dir("--out", a.out)
    load_params(a.config)  # a file that cannot be used: one line, before any cluster
    spec = cmp.Spec(
        sea_states=tuple(a.sea_states),
        wod_speeds=tuple(a.wod_speeds),
        wod_directions=tuple(a.wod_directions),
        seeds=a.seeds,
        seed=a.seed,
        chunk=a.chunk or cmp.resumed_chunk(out) or cmp.DEFAULT_CHUNK,
        dispersions=config_input(
            "--dispersions",
            a.dispersions,
            cmp.load_dispersions,
            "dispersions file",
            "config/dispersions.yaml",
        ),
        landing=landing_config(a.landing, "--landing"),
        vehicle=cmp.vehicle_choice(a.config),
    )
    try:
        s = cmp.run(
            spec,
            out,
            scheduler=a.scheduler,
            workers=a.workers,
            command=" ".join(["shroudfan-sim"] + sys.argv[1:]),
            progress=not a.no_progress,
            max_landings=a.max_landings or cmp.MAX_LANDINGS,
            dashboard=a.dashboard,
        )
    except cmp.CampaignError as exc:
        raise CliError(str(exc)) from None
    rate = s.flown_landings / s.wall_s if s.flown else 0.0
    print(
        f"{s.landings} landings in {s.chunks} chunks ({s.flown} flown now, {s.skipped} "
        f"already done) in {s.wall_s:.1f} s" + (f", {rate:.2f} landings/s" if s.flown else "")
    )
    print(f"passed {s.passed}/{s.landings}; {s.merged}")
    return 0


def _cmd_envelope(a):
    from ..scenarios import envelope as env

    plot = check_out_file("--plot", a.plot) if a.plot is not None else None
    try:
        rows, complete = env.load(
            a.dir, skip_bad=a.skip_bad, log=lambda line: print(line, file=sys.stderr)
        )
    except env.EnvelopeError as exc:
        raise CliError(str(exc)) from None
    except OSError as exc:
        raise CliError(f"DIR '{a.dir}': {exc.strerror or exc}") from None
    envs = env.envelopes(rows)
    if plot:
        with Staged() as st:
            env.plot(envs, st.file(plot), level=a.level)
            st.commit()
    if a.json:
        doc = {
            "complete": complete,
            "level": a.level,
            "sea_states": [
                {
                    "sea_state": ss,
                    "wod_speeds": e.speeds.tolist(),
                    "wod_directions": e.directions.tolist(),
                    "flown": e.flown.tolist(),
                    "passed": e.passed.tolist(),
                    "rate": e.rate.tolist(),
                }
                for ss, e in envs.items()
            ],
        }
        print(json.dumps(jsonable(doc)))
    else:
        if not complete:
            print(f"(campaign not complete: {len(rows)} landings so far)")
        print(env.table(envs, a.level), end="")
    return 0


def add_land(sub):
    p = sub.add_parser(
        "land",
        help="fly the deck-landing scenario on the model (no ROS) and print its landing report",
        description="A frigate at 10 kn in the given sea state, the wind over the deck with "
        "turbulence and the hangar air-wake; the reference autopilot approaches, keeps station "
        "over the spot with deck_relative, waits for a quiescent deck and lands.  Exit code 0 "
        "when every landing passes its limits (config/landing.yaml), 1 otherwise.",
    )
    add_landing_case(p, "", "first seed")
    p.add_argument(
        "--seeds",
        type=count("--seeds", 1, 1000),
        default=1,
        help="landings, seeds seed .. seed+N-1 (1 to 1000)",
    )
    p.add_argument("--out", default=None, metavar="DIR", help="write the report JSON and plots")
    p.add_argument("--json", action="store_true", help="print the reports as one JSON document")
    p.add_argument("--landing-config", default=None, help="landing YAML (config/landing.yaml)")
    add_vehicle_config(p)
    p.set_defaults(func=_cmd_land)


def landing_config(path, flag="--landing-config"):
    """The landing YAML of ``flag`` (None: config/landing.yaml), validated; a file that cannot
    be used is a CliError naming the flag and the file."""
    from ..scenarios import landing

    return config_input(flag, path, landing.load_config, "landing file", "config/landing.yaml")


def check_landing_case(case, vehicle, cfg):
    """CliError naming --wind-over-deck unless the autopilot has a regulator for the case's
    station keeping over the deck (the trim in the mean wind there: none at 60 m/s, for
    instance); the design is cached, so the landing flown after it does not repeat it."""
    import numpy as np

    from ..scenarios import landing

    ev = landing.environment(case, cfg, np.zeros(1))
    start = landing.start_of(case, ev, cfg, vehicle.params.R)
    try:
        landing.regulator(vehicle, start.condition, cfg)
    except ValueError as exc:
        raise CliError(
            f"--wind-over-deck {case.wod_speed:g},{case.wod_direction:g}: the vehicle cannot "
            f"keep station over the deck in this wind ({exc})"
        ) from None


def _cmd_land(a):
    from ..model.vehicle import Vehicle
    from ..scenarios import landing
    from ..scenarios.campaign import DEFAULT_VEHICLE
    from .args import MAX_SEED

    if a.seed + a.seeds - 1 > MAX_SEED:
        raise CliError(f"--seed {a.seed} --seeds {a.seeds}: the last seed is above {MAX_SEED}")
    out = check_out_dir("--out", a.out) if a.out is not None else None
    vehicle = Vehicle(load_params(a.config))
    cfg = landing_config(a.landing_config)
    spd, dr = a.wind_over_deck
    cases = [
        landing.LandingCase(sea_state=a.sea_state, wod_speed=spd, wod_direction=dr, seed=s)
        for s in range(a.seed, a.seed + a.seeds)
    ]
    check_landing_case(cases[0], vehicle, cfg)  # the same design condition for every seed
    results = landing.fly_batch(cases, vehicle, config=cfg, record=out is not None)
    reports = [r.report for r in results]
    for r in reports:
        r["vehicle"] = a.config or DEFAULT_VEHICLE
    if a.json:
        print(json.dumps(jsonable(reports)))
    else:
        if a.config:
            print(f"vehicle: {a.config}")
        for r in reports:
            print(landing.report_text(r))
    if out is not None:
        from ..analysis import plots

        with Staged() as st:
            d = st.directory(out)
            with open(os.path.join(d, "landing_report.json"), "w", encoding="utf-8") as f:
                json.dump(jsonable(reports), f, indent=1)
            for r in results:
                name = f"landing_ss{a.sea_state}_seed{r.case.seed}.png"
                landing.write_history_csv(os.path.join(d, name.replace(".png", ".csv")), r.history)
                title = (
                    f"deck landing{f' ({a.config})' if a.config else ''}, sea state "
                    f"{a.sea_state}, wind over deck {spd:g} m/s "
                    f"from {dr:g} deg, seed {r.case.seed}"
                )
                plots.landing_figure(r.history, r.report, os.path.join(d, name), title)
            st.commit()
        print(f"report and plots written to {out}")
    return 0 if all(r["passed"] for r in reports) else 1
