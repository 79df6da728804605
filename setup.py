"""ament_python package shroudfan_sim (also installable with pip)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "shroudfan_sim"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml", "LICENSE"]),
        ("share/" + PACKAGE + "/config", glob("config/*.yaml")),
        ("share/" + PACKAGE + "/config/ardupilot", glob("config/ardupilot/*.parm")),
        ("share/" + PACKAGE + "/launch", glob("launch/*.launch.py")),
    ],
    install_requires=["setuptools", "numpy", "scipy", "pyyaml", "numba", "gymnasium"],
    # rl: tools/train_hover.py's learner (pins: requirements-rl.txt)
    extras_require={
        "ardupilot": ["pymavlink"],
        "plots": ["matplotlib"],
        "bags": ["rosbags"],
        "rl": ["stable-baselines3", "torch", "matplotlib"],
    },
    zip_safe=True,
    maintainer="shroudfan_sim maintainers",
    maintainer_email="maintainers@shroudfan-sim.org",
    description=(
        "Virtual aircraft of a shrouded-fan UAV in and out of ground effect (ROS 2 Jazzy)."
    ),
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "shroudfan-sim = shroudfan_sim.cli.main:main",
            "sim_node = shroudfan_sim.nodes.sim_node:main",
            "trim_node = shroudfan_sim.nodes.trim_node:main",
            "autopilot_node = shroudfan_sim.nodes.autopilot_node:main",
            "ship_node = shroudfan_sim.nodes.ship_node:main",
            "landing_referee = shroudfan_sim.nodes.referee_node:main",
            "ardupilot_node = shroudfan_sim.nodes.ardupilot_node:main",
        ],
    },
)
