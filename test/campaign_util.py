"""Helpers of the campaign tests (test_campaign.py, test_campaign_integrity.py): a campaign
program started as a terminal starts it, and the wait for its first part file."""

from __future__ import annotations

import os
import signal
import subprocess
import time

from shroudfan_sim.scenarios import campaign as cmp

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ENV = dict(os.environ, PYTHONPATH=ROOT)
FIRST_PART_TIMEOUT = 120.0  # s


def _interruptible():
    """In the child: SIGINT as a terminal gives it (a test run in the background, e.g. under
    CI or nohup, inherits SIGINT ignored, which would make Ctrl-C a no-op)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def finished_part(name):
    """A part file renamed into place (not its temporary, '.chunk-...')."""
    return name.startswith("chunk-") and name.endswith(".parquet")


def wait_first_part(out, running, what):
    """The parts directory of the campaign into ``out``, once its first part file is written
    (``running()`` must stay true meanwhile)."""
    parts = out / cmp.PARTS
    t0 = time.monotonic()
    while not (parts.is_dir() and any(finished_part(n) for n in os.listdir(parts))):
        assert running() and time.monotonic() - t0 < FIRST_PART_TIMEOUT, (
            f"{what} ended before its first part"
        )
        time.sleep(0.02)
    return parts


def start_until_first_part(cmd, out):
    """The campaign command ``cmd`` (argv) started in its own session (a terminal's process
    group), returned once its first part file in ``out`` is written: (process, parts
    directory).  If none comes, the process group is killed and its stderr shown."""
    p = subprocess.Popen(
        cmd,
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=_interruptible,
    )
    try:
        return p, wait_first_part(out, lambda: p.poll() is None, "the campaign process")
    except AssertionError as exc:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
        _, err = p.communicate(timeout=60)
        raise AssertionError(f"{exc}; its stderr: {err[-2000:]}") from None
