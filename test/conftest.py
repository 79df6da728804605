import inspect
import os
import sys
import sysconfig

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
sys.path.insert(0, ROOT)

from shroudfan_sim.model import params as prm  # noqa: E402
from shroudfan_sim.model.vehicle import Vehicle  # noqa: E402

# Markers (registered in setup.cfg, --strict-markers), given here by what a test does so that
# a new test cannot forget them: `ros` for every test of a module that starts ROS nodes or
# processes (it uses test/rosutil.py or rclpy), `slow` for tests that run the program in a
# subprocess (the interpreter, numba's cache and the CLI start each time) or carry an
# explicit @pytest.mark.slow.  `make test-fast` runs -m "not ros and not slow".
_ROS_WORDS = ("rosutil", "import rclpy", "from rclpy")


def _source(obj):
    try:
        return inspect.getsource(obj)
    except (OSError, TypeError):
        return ""


def pytest_configure(config):
    """The suite runs the source tree's shroudfan_sim (sys.path above), `make setup` warmed the
    copy pip installed (`shroudfan-sim warm`), and numba keys its cache by the source file's
    directory: each worker's first SimCore compiled its kernels again (~30 s, the first tests
    of test_ardupilot.py in every CI run).  The tree takes the installed copy's entries it has
    none of (scenarios.warmup.seed_cache), once, before pytest-xdist starts its workers."""
    if hasattr(config, "workerinput"):  # an xdist worker: the controller did it
        return
    from shroudfan_sim.scenarios import warmup

    installed = os.path.join(sysconfig.get_path("purelib"), "shroudfan_sim")
    tree = os.path.join(ROOT, "shroudfan_sim")
    if os.path.isdir(installed) and not os.path.samefile(installed, tree):
        warmup.seed_cache(installed, tree)


def pytest_collection_modifyitems(config, items):
    module_src = {}
    for item in items:
        mod = item.module
        if mod not in module_src:
            module_src[mod] = _source(mod)
        if any(w in module_src[mod] for w in _ROS_WORDS):
            item.add_marker(pytest.mark.ros)
        fn = _source(getattr(item, "function", None))
        if "subprocess." in fn or (
            "subprocess" in module_src[mod] and _calls_module_runner(fn, module_src[mod])
        ):
            item.add_marker(pytest.mark.slow)


def _calls_module_runner(fn_src, mod_src):
    """The test calls a helper of its module that runs a subprocess (e.g. test_cli's run())."""
    import re

    helpers = re.findall(
        r"^def (\w+)\(.*?\):\n(?:(?:    .*)?\n)*?    .*subprocess\.", mod_src, re.M
    )
    return any(re.search(rf"\b{h}\(", fn_src) for h in helpers)


@pytest.fixture(scope="session")
def params():
    return prm.load()


@pytest.fixture(scope="session")
def vehicle(params):
    return Vehicle(params)


@pytest.fixture(scope="session")
def free_vehicle(params):
    return Vehicle(params, shrouded=False)
