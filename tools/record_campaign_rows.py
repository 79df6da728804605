#!/usr/bin/env python3
"""Record the rows of a fixed small campaign grid (test/test_campaign_rows.py compares the
present code's rows with them, landing for landing).

    python tools/record_campaign_rows.py [--out test/data/campaign_rows.json]

The grid (GRID below: sea states 3 and 5, wind over the deck 5, 15 and 25 m/s from -45 and
30 deg, one seed a cell, campaign seed 11, the default dispersions and landing, the paper
vehicle): 12 landings, each flown to its end (settled, ditched or the 60 s), in chunks of
CHUNK, in this process (campaign.fly_chunk, no cluster).  The rows are written without
``wall_s`` (a time, not a result), floats as JSON numbers (exact: Python's repr round-trips)
and NaN as NaN.  The fixture of the repository was written by this script from commit
36dffa2 (the code before the batch world of issue 23), so the test compares against the
landings as they were flown then.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path.insert(0, ROOT)

from shroudfan_sim.scenarios import campaign as cmp  # noqa: E402
from shroudfan_sim.scenarios import landing  # noqa: E402

GRID = dict(sea_states=(3, 5), wod_speeds=(5.0, 15.0, 25.0), wod_directions=(-45.0, 30.0))
SEEDS, SEED, CHUNK = 1, 11, 4
OUT = os.path.join(ROOT, "test", "data", "campaign_rows.json")


def spec():
    """The campaign of the fixture."""
    return cmp.Spec(
        **GRID,
        seeds=SEEDS,
        seed=SEED,
        chunk=CHUNK,
        dispersions=cmp.load_dispersions(),
        landing=landing.load_config(),
    )


def rows(sp=None):
    """The grid's rows in landing order, without wall_s."""
    sp = sp or spec()
    out = []
    for cid, lds in sorted(cmp.chunks(sp).items()):
        _, rs, _ = cmp.fly_chunk(cid, lds, sp.landing, sp.vehicle)
        for r in rs:
            r.pop("wall_s")
            out.append(r)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=OUT)
    a = ap.parse_args(argv)
    rs = rows()
    with open(a.out, "w", encoding="utf-8") as f:
        json.dump(rs, f, indent=0)
        f.write("\n")
    print(f"{len(rs)} rows -> {a.out}")


if __name__ == "__main__":
    main()
