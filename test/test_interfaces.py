"""The interface packages `make setup` builds into the venv (tools/build_interfaces.py):
tf2_msgs is the distribution's type on the wire (its RIHS01 hash), both import in a plain venv
process without sourcing anything, and a TFMessage crosses processes."""

import os
import subprocess
import sys

import pytest

from rosutil import ROOT, Listener, domain_id

pytestmark = pytest.mark.ros


def _wire_hash(msg_type, salt):
    """The type name and RIHS01 hash rmw announces for a publisher of ``msg_type``, and the
    hash of Jazzy's tf2_msgs/msg/TFMessage in rosbags' type store."""
    from rosbags.typesys import Stores, get_typestore

    real = get_typestore(Stores.ROS2_JAZZY).hash_rihs01("tf2_msgs/msg/TFMessage")
    lis = Listener(domain_id(salt))
    try:
        lis.node.create_publisher(msg_type, "hash_probe", 1)
        (info,) = lis.node.get_publishers_info_by_topic("hash_probe")
    finally:
        lis.close()
    return info.topic_type, str(info.topic_type_hash), real


def test_tfmessage_is_the_distributions_type():
    from tf2_msgs.msg import TFMessage

    name, built, real = _wire_hash(TFMessage, 601)
    assert name == "tf2_msgs/msg/TFMessage"
    assert built == real == (
        "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087"
    )


def test_the_hash_check_can_fail():
    """A type with other fields has another hash: the comparison above is not vacuous."""
    from geometry_msgs.msg import TransformStamped

    _, other, real = _wire_hash(TransformStamped, 602)
    assert other.startswith("RIHS01_") and other != real


def test_interfaces_import_in_a_plain_venv_process():
    """No AMENT_PREFIX_PATH, no LD_LIBRARY_PATH, no sourced set-up: the venv's interpreter
    finds the built libraries (the prefix is the venv's root, on the wheels' library path)."""
    env = {k: v for k, v in os.environ.items() if k not in (
        "AMENT_PREFIX_PATH", "LD_LIBRARY_PATH", "_ROS_WHEELS_BOOTSTRAP_COMPLETE", "PYTHONPATH"
    )}
    code = (
        "from tf2_msgs.msg import TFMessage\n"
        "from shroudfan_sim_interfaces.srv import Trim\n"
        "from rclpy.serialization import serialize_message as s, deserialize_message as d\n"
        "r = Trim.Request(speed=10.0, h_over_r=1.0, with_modes=True)\n"
        "assert d(s(r), Trim.Request) == r\n"
        "a = Trim.Response(feasible=True, reason='', power=1.5, mode_names=['heave'])\n"
        "assert d(s(a), Trim.Response) == a\n"
        "print(TFMessage.__module__, Trim.Request.__module__)\n"
    )
    r = subprocess.run(
        [sys.executable, "-c", code], env=env, cwd="/", capture_output=True, text=True,
        timeout=60,
    )
    assert r.returncode == 0, r.stderr
    assert "tf2_msgs.msg" in r.stdout and "shroudfan_sim_interfaces.srv" in r.stdout


def test_a_tfmessage_crosses_processes():
    from tf2_msgs.msg import TFMessage

    dom = domain_id(603)
    code = (
        "import rclpy, time\n"
        "from tf2_msgs.msg import TFMessage\n"
        "from geometry_msgs.msg import TransformStamped\n"
        "rclpy.init(); n = rclpy.create_node('tf_probe_pub')\n"
        "p = n.create_publisher(TFMessage, 'tf_probe', 10)\n"
        "t = TransformStamped(); t.header.frame_id = 'odom'; t.child_frame_id = 'base_link'\n"
        "t.transform.translation.z = 2.5\n"
        "for _ in range(600):\n"
        "    p.publish(TFMessage(transforms=[t])); time.sleep(0.05)\n"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", code],
        env=dict(os.environ, ROS_DOMAIN_ID=str(dom), PYTHONPATH=ROOT),
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )
    lis = Listener(dom)
    try:
        lis.listen(TFMessage, "tf_probe")
        assert lis.spin_until(lambda: lis.msgs["tf_probe"], timeout=20)
    finally:
        lis.close()
        proc.kill()
        proc.communicate()
    (t,) = lis.msgs["tf_probe"][0].transforms
    assert (t.header.frame_id, t.child_frame_id) == ("odom", "base_link")
    assert t.transform.translation.z == 2.5
