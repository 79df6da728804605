"""Campaign rows before and after the batch world of issue 23 (world/wind_batch.py, the ship
spot in blocks, the batch monitor and autopilot): the rows of a fixed small grid
(tools/record_campaign_rows.py: sea states 3 and 5, wind over the deck 5, 15 and 25 m/s from
-45 and 30 deg, the default dispersions; 12 landings) flown by the present code equal the
rows recorded from the code before it (commit 36dffa2, test/data/campaign_rows.json),
landing for landing and figure for figure, bit for bit: the batch world does the same
arithmetic as the per-vehicle world it replaces.

The fixture holds the landings as this machine's kernels flew them: a deliberate change of
the flight model's arithmetic (model/, sim/engine.py) changes them and is recorded again
with the script, its tolerance stated in its commit."""

import json
import math
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))

import record_campaign_rows as rec  # noqa: E402

FIXTURE = os.path.join(ROOT, "test", "data", "campaign_rows.json")


def _same(a, b):
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


def differences(before, after):
    """(case, column, before, after) of every value that is not the same (NaN = NaN)."""
    out = []
    for r0, r1 in zip(before, after):
        for k in sorted(set(r0) | set(r1)):
            if not _same(r0.get(k, "<missing>"), r1.get(k, "<missing>")):
                out.append((r0.get("case"), k, r0.get(k, "<missing>"), r1.get(k, "<missing>")))
    return out


@pytest.fixture(scope="module")
def rows_now():
    return json.loads(json.dumps(rec.rows()))  # as the fixture was written


def test_the_rows_are_those_recorded_before(rows_now):
    with open(FIXTURE, encoding="utf-8") as f:
        before = json.load(f)
    assert len(rows_now) == len(before) == 12
    diff = differences(before, rows_now)
    assert not diff, f"{len(diff)} values differ, the first: {diff[:5]}"


def test_the_comparison_sees_a_changed_figure(rows_now):
    """The check can fail: one figure moved by one ulp, one outcome flipped."""
    with open(FIXTURE, encoding="utf-8") as f:
        before = json.load(f)
    moved = [dict(r) for r in before]
    moved[3]["sink_rate_mps"] = math.nextafter(moved[3]["sink_rate_mps"], math.inf)
    moved[5]["passed"] = not moved[5]["passed"]
    got = {(c, k) for c, k, _, _ in differences(moved, rows_now)}
    assert got == {(3, "sink_rate_mps"), (5, "passed")}
