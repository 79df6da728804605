"""Build the interface packages of the pip set-up into the virtual environment (`make setup`).

The PyPI ROS 2 Jazzy wheels carry rclpy and the common interfaces but no tf2_msgs; they do
carry ament_cmake, the rosidl generators and the type supports.  This script builds, with
CMake and the C compiler, two ament_cmake + rosidl packages kept in the repository:

* interfaces/pip_only/tf2_msgs: TFMessage only, defined as the distribution's (the same
  RIHS01 type hash, so the type on the wire is the real one).  Skipped when another prefix
  of AMENT_PREFIX_PATH already has tf2_msgs (a sourced ROS distribution provides it).
* interfaces/shroudfan_sim_interfaces: the project's typed services (srv/Trim.srv).

and installs them with the prefix = the virtual environment's root, where the wheels keep
theirs: the libraries go to <venv>/lib (which the wheels' start-up hook,
ros_wheels_bootstrapper.pth, puts on LD_LIBRARY_PATH of every venv Python process), the
Python packages to <venv>/lib/python3.X/site-packages and the ament index entries to
<venv>/share/ament_index: `import tf2_msgs.msg` works in the venv without sourcing anything.

    .venv/bin/python tools/build_interfaces.py [--prefix DIR] [--build-dir DIR] [--only NAME]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
PIP_ONLY = os.path.join(ROOT, "interfaces", "pip_only")
# CMAKE_PROJECT_INCLUDE: the wheels export their Python targets with include directories of
# the machine that built them; the fix-up drops the missing ones (read the file)
FIXUP = os.path.join(PIP_ONLY, "wheel_fixup.cmake")
PACKAGES = {
    "tf2_msgs": os.path.join(PIP_ONLY, "tf2_msgs"),
    "shroudfan_sim_interfaces": os.path.join(ROOT, "interfaces", "shroudfan_sim_interfaces"),
}


def cmake_args():
    """The CMake cache entries of a pip set-up build (also what colcon needs over the wheels:
    test/test_ros_install.py passes them with --cmake-args)."""
    return [
        f"-DCMAKE_PROJECT_INCLUDE={FIXUP}",
        f"-DPython3_EXECUTABLE={sys.executable}",
        "-DBUILD_TESTING=OFF",
        "-DCMAKE_BUILD_TYPE=Release",
    ]


def build_env(prefix):
    env = dict(os.environ)
    old = [p for p in env.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    env["AMENT_PREFIX_PATH"] = os.pathsep.join([prefix] + [p for p in old if p != prefix])
    old = [p for p in env.get("CMAKE_PREFIX_PATH", "").split(os.pathsep) if p]
    env["CMAKE_PREFIX_PATH"] = os.pathsep.join([prefix] + [p for p in old if p != prefix])
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")
    return env


def provided_elsewhere(name, prefix):
    """A prefix of AMENT_PREFIX_PATH other than ``prefix`` that has package ``name``."""
    for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if p and os.path.realpath(p) != os.path.realpath(prefix):
            marker = os.path.join(p, "share", "ament_index", "resource_index", "packages", name)
            if os.path.exists(marker):
                return p
    return None


def build(name, prefix, build_dir, jobs):
    src = PACKAGES[name]
    bdir = os.path.join(build_dir, name)
    env = build_env(prefix)
    log = os.path.join(build_dir, f"{name}.log")
    os.makedirs(bdir, exist_ok=True)
    steps = [
        ["cmake", "-S", src, "-B", bdir, f"-DCMAKE_INSTALL_PREFIX={prefix}"]
        + cmake_args(),
        ["cmake", "--build", bdir, "-j", str(jobs)],
        ["cmake", "--install", bdir],
    ]
    failed = None
    with open(log, "w", encoding="utf-8") as out:
        for cmd in steps:
            out.write("$ " + " ".join(cmd) + "\n")
            out.flush()
            if subprocess.run(cmd, env=env, stdout=out, stderr=subprocess.STDOUT).returncode:
                failed = " ".join(cmd[:2])
                break
    if failed:
        with open(log, encoding="utf-8") as f:
            sys.stderr.write(f.read()[-6000:])
        raise SystemExit(f"build_interfaces: {name} failed at {failed}; the log: {log}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--prefix", default=sys.prefix, help="install prefix (the venv's root)")
    ap.add_argument("--build-dir", default=os.path.join(ROOT, "build", "interfaces"))
    ap.add_argument("--only", choices=sorted(PACKAGES), action="append")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args(argv)
    if shutil.which("cmake") is None:
        raise SystemExit("build_interfaces: cmake is not installed (apt-get install cmake g++)")
    prefix = os.path.abspath(a.prefix)
    for name in a.only or PACKAGES:
        elsewhere = provided_elsewhere(name, prefix) if name == "tf2_msgs" else None
        if elsewhere:
            print(f"build_interfaces: {name} comes from {elsewhere}: not built")
            continue
        t0 = time.monotonic()
        build(name, prefix, os.path.abspath(a.build_dir), a.jobs)
        print(f"build_interfaces: {name} installed in {prefix} ({time.monotonic() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
