"""The command line without ROS: importing it, building its parser and running a model
command import neither rclpy nor any shroudfan_sim.nodes module (a fresh interpreter, so
that nothing another test imported counts)."""

import json
import os
import subprocess
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")

PROBE = r"""
import contextlib, io, json, sys
from shroudfan_sim.cli import main as cli
cli.build_parser()
buf = io.StringIO()
with contextlib.redirect_stdout(buf):
    rc = cli.main(["loads", "--json"])
ros = sorted(m for m in sys.modules
             if m == "rclpy" or m.startswith("rclpy.") or m.startswith("shroudfan_sim.nodes"))
print(json.dumps({"rc": rc, "loads": json.loads(buf.getvalue()), "ros": ros}))
"""


def test_model_command_imports_no_ros():
    r = subprocess.run(
        [sys.executable, "-c", PROBE],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout.strip().splitlines()[-1])
    assert doc["rc"] == 0 and "rotors" in doc["loads"]
    assert doc["ros"] == []
