"""The ROS-install path: colcon build of the package and of its interface package in a
scratch workspace (as docs/ros.md tells a ROS user: the repository in src/, `--base-paths src
src/shroudfan_sim/interfaces`), the layout `ros2 run` relies on, and the installed
executables started and heard from, with the workspace's interfaces."""

import glob
import os
import shutil
import subprocess
import sys

import pytest

from rosutil import Listener, domain_id

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import build_interfaces  # noqa: E402  (the CMake arguments a build over the wheels needs)

VENV = sys.prefix
COLCON = shutil.which("colcon") or os.path.join(os.path.dirname(sys.executable), "colcon")

pytestmark = [
    pytest.mark.skipif(not os.path.exists(COLCON), reason="colcon not installed"),
    pytest.mark.ros,
    pytest.mark.slow,
    pytest.mark.xdist_group("colcon_workspace"),  # one worker builds the workspace, once
]


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    ws = tmp_path_factory.mktemp("ws")
    src = ws / "src" / "shroudfan_sim"
    src.mkdir(parents=True)
    for name in ("package.xml", "setup.py", "setup.cfg", "README.md", "LICENSE"):
        shutil.copy(os.path.join(ROOT, name), src / name)
    for d in ("resource", "config", "launch", "shroudfan_sim", "interfaces"):
        shutil.copytree(
            os.path.join(ROOT, d), src / d, ignore=shutil.ignore_patterns("__pycache__")
        )
    env = dict(
        os.environ,
        PATH=os.path.dirname(sys.executable) + os.pathsep + os.environ.get("PATH", ""),
        AMENT_PREFIX_PATH=VENV,
        CMAKE_PREFIX_PATH=VENV,
    )
    paths = ["--base-paths", "src", "src/shroudfan_sim/interfaces"]
    listed = subprocess.run(
        [COLCON, "list", *paths], cwd=ws, env=env, capture_output=True, text=True, check=True
    )
    plain = subprocess.run(
        [COLCON, "list"], cwd=ws, env=env, capture_output=True, text=True, check=True
    )
    r = subprocess.run(
        [COLCON, "build", *paths, "--packages-select", "shroudfan_sim_interfaces",
         "shroudfan_sim", "--cmake-args", *build_interfaces.cmake_args()],
        cwd=ws,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    seeded = _seed_kernel_cache(ws)
    yield ws, listed.stdout, plain.stdout
    for d in seeded:
        shutil.rmtree(d, ignore_errors=True)


def _seed_kernel_cache(ws):
    """The installed copy's numba cache entries, copied from those of the other copies of the
    package: this tree (which the node tests before this module ran) and the venv's (which
    `make setup` warmed) (scenarios.warmup.seed_cache).

    numba keys its on-disk cache by the source file's directory and validates each entry by a
    hash of the source file's bytes, so the installed copy (the same files at another path)
    would compile every kernel the node uses again: over a minute, nearly all of this
    module's time, for code the other tests compile and run.  With the entries at the
    installed paths the installed sim_node loads them; an installed file that differs from
    the copy's fails numba's hash check and is compiled, as without the seeding.  What these
    tests check (the layout `ros2 run` relies on, the installed executable running from the
    installed files) is unchanged.  Without numba or its cache directory nothing is copied
    and the kernels compile.  Returns the installed copy's new cache directories, for removal
    (its scratch path is never used again)."""
    from shroudfan_sim.scenarios import warmup

    site = next((ws / "install" / "shroudfan_sim").glob("lib/python3*/site-packages"))
    installed = site / "shroudfan_sim"
    made = [d for d in warmup.kernel_cache_dirs(installed).values() if not os.path.exists(d)]
    copies = [os.path.join(ROOT, "shroudfan_sim")]
    copies += glob.glob(os.path.join(VENV, "lib", "python3*", "site-packages", "shroudfan_sim"))
    for copy in copies:
        warmup.seed_cache(copy, installed)
    return made


def test_colcon_sees_an_ament_python_package(workspace):
    _, listed, _ = workspace
    assert (
        "shroudfan_sim" in listed and "(ros.ament_python)" in listed
    )  # package.xml passed catkin_pkg


def test_colcon_sees_the_interfaces_with_the_documented_base_paths(workspace):
    """colcon does not descend into a package's directory: a plain `colcon build` finds the
    root package alone, the documented --base-paths both; the pip set-up's tf2_msgs copy is
    never found (interfaces/pip_only/COLCON_IGNORE), so a ROS install uses the
    distribution's."""
    _, listed, plain = workspace
    names = {line.split()[0]: line for line in listed.splitlines() if line.strip()}
    assert set(names) == {"shroudfan_sim", "shroudfan_sim_interfaces"}, listed
    assert "(ros.ament_cmake)" in names["shroudfan_sim_interfaces"]
    assert [line.split()[0] for line in plain.splitlines() if line.strip()] == ["shroudfan_sim"]
    assert "tf2_msgs" not in listed


def _ws_env(ws, dom=None):
    """The environment `source install/setup.bash` would give (the two packages' prefixes
    before the venv's; the interfaces' libraries on the library path)."""
    inst = ws / "install"
    site = next((inst / "shroudfan_sim").glob("lib/python3*/site-packages"))
    isite = next((inst / "shroudfan_sim_interfaces").glob("lib/python3*/site-packages"))
    env = dict(
        os.environ,
        AMENT_PREFIX_PATH=os.pathsep.join(
            [str(inst / "shroudfan_sim"), str(inst / "shroudfan_sim_interfaces"), VENV]
        ),
        PYTHONPATH=f"{site}{os.pathsep}{isite}",
        LD_LIBRARY_PATH=os.pathsep.join(
            [str(inst / "shroudfan_sim_interfaces" / "lib"), os.environ.get("LD_LIBRARY_PATH", "")]
        ),
    )
    if dom is not None:
        env["ROS_DOMAIN_ID"] = str(dom)
    return env


def test_the_workspace_interfaces_are_the_ones_imported(workspace):
    ws, _, _ = workspace
    inst = ws / "install" / "shroudfan_sim_interfaces"
    assert (inst / "share" / "shroudfan_sim_interfaces" / "srv" / "Trim.srv").is_file()
    assert (
        inst / "share" / "ament_index" / "resource_index" / "rosidl_interfaces"
        / "shroudfan_sim_interfaces"
    ).is_file()
    code = (
        "import shroudfan_sim_interfaces.srv as s; from shroudfan_sim_interfaces.srv import Trim;"
        "Trim.Request(speed=10.0, h_over_r=1.0); print(s.__file__)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], env=_ws_env(ws), capture_output=True, text=True,
        timeout=60,
    )
    assert out.returncode == 0, out.stderr
    assert str(inst) in out.stdout


def test_install_layout_for_ros2_run(workspace):
    ws, _, _ = workspace
    inst = ws / "install" / "shroudfan_sim"
    for exe in ("sim_node", "trim_node", "autopilot_node", "ship_node", "landing_referee"):
        p = inst / "lib" / "shroudfan_sim" / exe
        assert p.is_file() and os.access(p, os.X_OK)
    assert (
        inst / "share" / "ament_index" / "resource_index" / "packages" / "shroudfan_sim"
    ).is_file()
    assert (inst / "share" / "shroudfan_sim" / "package.xml").is_file()
    assert (inst / "share" / "shroudfan_sim" / "config" / "vehicle.yaml").is_file()
    for launch in ("sim.launch.py", "deck_landing.launch.py"):
        assert (inst / "share" / "shroudfan_sim" / "launch" / launch).is_file()
    env = dict(os.environ, AMENT_PREFIX_PATH=f"{inst}{os.pathsep}{VENV}")
    code = (
        "from ament_index_python.packages import get_package_prefix, "
        "get_package_share_directory as s;"
        "print(get_package_prefix('shroudfan_sim')); print(s('shroudfan_sim'))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    ).stdout
    assert out.split() == [str(inst), str(inst / "share" / "shroudfan_sim")]


def _start_installed(ws, exe, env):
    """The workspace's installed executable ``exe`` (what `ros2 run shroudfan_sim exe` runs)."""
    return subprocess.Popen(
        [str(ws / "install" / "shroudfan_sim" / "lib" / "shroudfan_sim" / exe)],
        env=env,
        cwd=str(ws),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def test_installed_sim_node_runs(workspace):
    from nav_msgs.msg import Odometry

    ws, _, _ = workspace
    inst = ws / "install" / "shroudfan_sim"
    site = next(inst.glob("lib/python3*/site-packages"))
    dom = domain_id(995)
    env = dict(
        os.environ,
        AMENT_PREFIX_PATH=f"{inst}{os.pathsep}{VENV}",
        PYTHONPATH=str(site),
        ROS_DOMAIN_ID=str(dom),
    )
    proc = _start_installed(ws, "sim_node", env)
    lis = Listener(dom)
    try:
        lis.listen(Odometry, "odom")
        ok = lis.spin_until(lambda: len(lis.msgs["odom"]) > 10, timeout=120)
        assert ok, "the installed sim_node did not publish odom"
    finally:
        lis.close()
        proc.terminate()
        out = proc.communicate(timeout=20)[0]
    assert "sim_node running" in out
    # it ran the installed copy, with the installed vehicle file
    assert (
        str(site)
        in subprocess.run(
            [sys.executable, "-c", "import shroudfan_sim; print(shroudfan_sim.__file__)"],
            env=env,
            cwd=str(ws),
            capture_output=True,
            text=True,
        ).stdout
    )


def test_installed_trim_node_serves_the_typed_trim(workspace):
    """The installed trim_node, with the workspace's shroudfan_sim_interfaces, answers ~/trim
    (what `ros2 service call /trim_node/trim shroudfan_sim_interfaces/srv/Trim` does)."""
    from shroudfan_sim_interfaces.srv import Trim

    ws, _, _ = workspace
    dom = domain_id(996)
    proc = _start_installed(ws, "trim_node", _ws_env(ws, dom))
    lis = Listener(dom)
    try:
        r = lis.call(Trim, "/trim_node/trim", Trim.Request(speed=10.0, h_over_r=1.0), 120)
    finally:
        lis.close()
        proc.terminate()
        out = proc.communicate(timeout=20)[0]
    assert r.feasible and r.power > 0 and r.collective > 0, r
    assert "is not served" not in out and "Traceback" not in out, out
