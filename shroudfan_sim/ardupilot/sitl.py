"""The ArduPilot SITL process (``arducopter-heli --model JSON``) and its ports, started and
ended by PID; the bridge served beside it in a thread.

The binary is $SHROUDFAN_ARDUPILOT_SITL, else arducopter-heli on the PATH, else
../shared/ardupilot/arducopter-heli beside the repository (ArduPilot's ``./waf configure
--board sitl && ./waf heli`` builds it as build/sitl/bin/arducopter-heli).  Instance I (``-I``)
moves every port by 10 I: MAVLink TCP 5760 + 10 I, the JSON servo packets to UDP 9002 + 10 I.
SITL runs in a fresh directory (its eeprom.bin, logs), so the parameter file's values are the
defaults it boots with; after a parameter reboot it may ignore SIGTERM: ``stop`` sends
SIGKILL when SIGTERM has not ended it within a second."""

from __future__ import annotations

import atexit
import os
import shutil
import signal
import subprocess
import tempfile
import threading

from .bridge import BASE_PORT, Bridge

ENV_BINARY = "SHROUDFAN_ARDUPILOT_SITL"
BINARY_NAME = "arducopter-heli"
MAVLINK_BASE_PORT = 5760
# the odom origin of config/sensors.yaml (fix.origin): lat, lon (deg), alt (m), heading (deg)
HOME = (38.2861, -76.4117, 0.0, 0.0)


def default_binary():
    here = os.path.dirname(os.path.abspath(__file__))
    return os.path.normpath(
        os.path.join(here, "..", "..", "..", "shared", "ardupilot", BINARY_NAME)
    )


def sitl_binary():
    """The SITL binary to run: $SHROUDFAN_ARDUPILOT_SITL, else ``arducopter-heli`` on the
    PATH, else ../shared/ardupilot/arducopter-heli beside the repository (a source checkout;
    an installed copy of the package has no such neighbour)."""
    return os.environ.get(ENV_BINARY) or shutil.which(BINARY_NAME) or default_binary()


class Sitl:
    """``arducopter-heli`` started with the parameter file as its defaults."""

    def __init__(self, parm_path, instance=0, speedup=1.0, binary=None, home=HOME,
                 workdir=None, log_path=None):
        self.binary = binary or sitl_binary()
        if not os.access(self.binary, os.X_OK):
            raise FileNotFoundError(f"no ArduPilot SITL binary at {self.binary} "
                                    f"(set {ENV_BINARY})")
        self.parm_path = os.path.abspath(parm_path)
        self.instance = int(instance)
        self.speedup = float(speedup)
        self.home = home
        self._own_dir = workdir is None
        self.workdir = workdir or tempfile.mkdtemp(prefix="shroudfan-sitl-")
        self.log_path = log_path or os.path.join(self.workdir, "sitl.log")
        self.proc = None

    @property
    def json_port(self):
        return BASE_PORT + 10 * self.instance

    @property
    def mavlink_port(self):
        return MAVLINK_BASE_PORT + 10 * self.instance

    def start(self):
        home = ",".join(f"{v:g}" for v in self.home)
        cmd = [self.binary, "--model", "JSON", "--speedup", f"{self.speedup:g}",
               "-I", str(self.instance), "--home", home, "--defaults", self.parm_path]
        self._log = open(self.log_path, "wb")
        self.proc = subprocess.Popen(cmd, cwd=self.workdir, stdout=self._log,
                                     stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        atexit.register(self.stop)  # an interpreter that exits without stop() ends it too
        return self

    def stop(self):
        """End SITL by its PID: SIGTERM, then SIGKILL after a second (again: nothing)."""
        p = self.proc
        if p is not None and p.poll() is None:
            p.send_signal(signal.SIGTERM)
            try:
                p.wait(1.0)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(5.0)
        if getattr(self, "_log", None) is not None:
            self._log.close()
            self._log = None
        atexit.unregister(self.stop)
        if self._own_dir:
            keep = os.environ.get("SHROUDFAN_KEEP_SITL_DIR")
            if not keep:
                shutil.rmtree(self.workdir, ignore_errors=True)

    def log_text(self, tail=4000):
        try:
            with open(self.log_path, "rb") as f:
                return f.read().decode(errors="replace")[-tail:]
        except OSError:
            return ""

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()


class BridgeThread:
    """The bridge serving SITL's JSON port in a daemon thread until ``stop``."""

    def __init__(self, bridge: Bridge, port):
        self.bridge = bridge
        self.port = port
        self._stop = threading.Event()
        self.error = None
        self.thread = threading.Thread(target=self._run, name="ardupilot-bridge", daemon=True)

    def _run(self):
        try:
            self.bridge.serve(self.port, stop=self._stop.is_set)
        except Exception as exc:  # noqa: BLE001 - reported to the flight driver
            self.error = exc

    def start(self):
        self.thread.start()
        return self

    def stop(self):
        self._stop.set()
        self.thread.join(5.0)

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()
