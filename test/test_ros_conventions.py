"""ROS-boundary conversions, wire bytes, package metadata and the documented conventions
(no node processes)."""

import math
import os
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from rosutil import ROOT

from shroudfan_sim.model import frames
from shroudfan_sim.nodes import common
from shroudfan_sim.scenarios.scenario import sim_defaults


def test_odom_matrix_is_the_frames_conversion():
    rng = np.random.default_rng(1)
    A = common.odom_matrix()
    for _ in range(20):
        x = rng.normal(size=13)
        x[6:10] /= np.linalg.norm(x[6:10])
        y = A @ x
        q = np.r_[y[6], y[3:6]]
        q = q if q[0] >= 0 else -q
        assert np.allclose(y[0:3], frames.ned_to_enu(x[0:3]))
        assert np.allclose(q, frames.quat_ned_frd_to_enu_flu(x[6:10]))
        assert np.allclose(y[7:10], frames.frd_to_flu(x[3:6])) and np.allclose(
            y[10:13], frames.frd_to_flu(x[10:13])
        )


def test_heading_conversions_and_rep103_attitude():
    assert frames.ned_heading_from_enu_yaw(math.pi / 2) == pytest.approx(0.0, abs=1e-12)  # north
    assert frames.ned_heading_from_enu_yaw(0.0) == pytest.approx(math.pi / 2)  # east
    for yaw in (-2.0, 0.3, 1.0, 3.0):
        assert frames.enu_yaw_from_ned_heading(
            frames.ned_heading_from_enu_yaw(yaw)
        ) == pytest.approx(yaw)
    q, roll, pitch, yaw = common.rep103_attitude(0.1, -0.2, 0.0)  # right roll, nose down, north
    assert (
        roll == pytest.approx(0.1)
        and pitch == pytest.approx(0.2)
        and yaw == pytest.approx(math.pi / 2)
    )


def test_wire_messages_decode_with_rosbags_and_rclpy():
    pytest.importorskip("rclpy")
    from rclpy.serialization import deserialize_message
    from rosbags.typesys import Stores, get_typestore
    from sensor_msgs.msg import JointState

    from shroudfan_sim.nodes import wire
    from shroudfan_sim.nodes.sim_node import ROTOR_INFLOW_FIELDS

    ts = get_typestore(Stores.ROS2_JAZZY)
    b = wire.joint_state("base_link", ROTOR_INFLOW_FIELDS).pack(
        3, 7, [float(i) for i in range(24)]
    )
    m = ts.deserialize_cdr(b, "sensor_msgs/msg/JointState")
    assert (
        list(m.name) == list(ROTOR_INFLOW_FIELDS)
        and m.position[23] == 23.0
        and m.header.stamp.nanosec == 7
    )
    assert len(ts.serialize_cdr(m, "sensor_msgs/msg/JointState")) == len(b)
    assert list(deserialize_message(b, JointState).position) == [float(i) for i in range(24)]
    b = wire.odometry("odom", "base_link").pack(1, 2, range(7), range(6))
    o = ts.deserialize_cdr(b, "nav_msgs/msg/Odometry")
    assert o.pose.pose.orientation.w == 6.0 and o.twist.twist.angular.z == 5.0


def test_sim_yaml_is_for_any_node_and_holds_every_default():
    import yaml

    doc = yaml.safe_load(open(os.path.join(ROOT, "config", "sim.yaml")))
    assert list(doc) == ["/**"]
    from shroudfan_sim.nodes.sim_parameters import PARAMETERS, check_value

    d = sim_defaults()
    assert set(d) == set(PARAMETERS)
    assert all(check_value(k, v, d) is None for k, v in d.items())


def test_package_xml_and_license():
    root = ET.parse(os.path.join(ROOT, "package.xml")).getroot()
    deps = {e.text for e in root.findall("exec_depend")}
    assert {
        "python3-numba",
        "launch",
        "launch_ros",
        "ament_index_python",
        "rcl_interfaces",
    } <= deps
    lic = root.find("license").text
    text = open(os.path.join(ROOT, "LICENSE")).read()
    assert lic == "Apache-2.0" and "Apache License" in text and "Version 2.0" in text


def test_readme_conventions_match_the_model(vehicle):
    """The signs the README states: from a hover trim, a step of each control for 0.5 s."""
    from shroudfan_sim.sim.simcore import InitialCondition, SimCore

    readme = open(os.path.join(ROOT, "README.md")).read()
    assert "## Conventions" in readme and "0.55 m" in readme
    effects = {}
    for i, name in enumerate(
        ("lateral_cyclic", "longitudinal_cyclic", "collective", "differential_collective")
    ):
        c = SimCore(vehicle, initial=InitialCondition(h_over_r=20.0), command_timeout=0.0)
        c.set_controls([name], [c.u_trim[i] + 0.05])
        c.step(200)
        x = c.X[0]
        phi, theta, psi = frames.euler_from_quat(*x[6:10])
        effects[name] = (phi, theta, psi - math.pi / 2, -x[2])  # heading 0 (east) is psi = pi/2
    assert effects["lateral_cyclic"][0] > 0.01  # positive lateral cyclic: roll right
    assert effects["longitudinal_cyclic"][1] > 0.01  # positive longitudinal cyclic: nose up
    assert effects["collective"][3] > 20.0 * 0.55 + 0.05  # positive collective: climb
    assert (
        effects["differential_collective"][2] > 0.01
    )  # positive differential collective: yaw right
