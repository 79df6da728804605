"""trim_node's typed service ~/trim (shroudfan_sim_interfaces/srv/Trim) called by a real rclpy
client with named fields: a feasible and an infeasible condition, a refused one, each agreeing
with the parameter-service answer (~/solve_condition's JSON) of the same node."""

import json
import math

import pytest

from rosutil import Listener, domain_id, start_node, stop

pytestmark = pytest.mark.ros


@pytest.fixture(scope="module")
def trim_graph():
    dom = domain_id(611)
    proc = start_node("trim_node", dom)
    lis = Listener(dom, "trim_service_client")
    try:
        yield lis
    finally:
        lis.close()
        out = stop(proc)
        assert "Traceback" not in out, out


def _typed(lis, **fields):
    from shroudfan_sim_interfaces.srv import Trim

    return lis.call(Trim, "/trim_node/trim", Trim.Request(**fields), timeout=60)


def _json(lis, **cond):
    """~/solve_condition's answer (successful, the JSON) for the same condition."""
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParametersAtomically

    req = SetParametersAtomically.Request()
    for k, v in cond.items():
        if isinstance(v, bool):
            pv = ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=v)
        else:
            pv = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(v))
        req.parameters.append(Parameter(name=k, value=pv))
    r = lis.call(SetParametersAtomically, "/trim_node/solve_condition", req, timeout=60)
    return r.result.successful, json.loads(r.result.reason)


def test_a_feasible_trim_in_named_fields(trim_graph):
    lis = trim_graph
    r = _typed(lis, speed=10.0, h_over_r=1.0, with_modes=True)
    ok, d = _json(lis, speed=10.0, h_over_r=1.0, with_modes=True)
    assert r.feasible and ok and r.reason == ""
    for name, v in d["controls"].items():
        assert getattr(r, name) == pytest.approx(v, abs=1e-12), name
    rep = d["rep103"]
    assert (r.roll, r.pitch, r.yaw) == pytest.approx((rep["roll"], rep["pitch"], rep["yaw"]))
    o = r.orientation
    assert (o.w, o.x, o.y, o.z) == pytest.approx(tuple(rep["orientation_wxyz"]))
    # REP 103: at 10 m/s the vehicle flies nose down, a positive pitch about base_link's left
    assert 0.05 < r.pitch < 0.15 and abs(r.yaw) < 1e-9
    assert math.isclose(o.w**2 + o.x**2 + o.y**2 + o.z**2, 1.0, rel_tol=1e-9)
    assert r.power == pytest.approx(d["power_W"]) and 5e3 < r.power < r.power_available
    assert r.k == pytest.approx(d["k"])
    assert r.lift_coefficient == pytest.approx(d["hull"]["CL"])
    assert list(r.mode_names) == [m["name"] for m in d["modes"]]
    assert list(r.eigenvalues_real) == pytest.approx([m["eigenvalue"][0] for m in d["modes"]])
    assert list(r.eigenvalues_imag) == pytest.approx([m["eigenvalue"][1] for m in d["modes"]])
    n, m = len(r.state_names), len(r.control_names)
    assert (n, m) == (12, 4) and len(r.a) == n * n and len(r.b) == n * m
    assert list(r.a[:n]) == pytest.approx(d["A"][0])  # row-major
    assert list(r.b[-m:]) == pytest.approx(d["B"][-1])


def test_modes_only_when_asked(trim_graph):
    r = _typed(trim_graph, speed=10.0, h_over_r=1.0)
    assert r.feasible and not r.mode_names and not r.a and not r.eigenvalues_real


def test_an_infeasible_trim_names_its_reason(trim_graph):
    lis = trim_graph
    cond = dict(speed=60.0, flight_path=0.5)
    r = _typed(lis, **cond)
    ok, d = _json(lis, **cond)
    assert not r.feasible and not ok
    assert r.reason == d["reason"] and "collective at max" in r.reason


def test_a_refused_condition_names_the_field(trim_graph):
    r = _typed(trim_graph, speed=100.0, h_over_r=1.0)
    assert not r.feasible and "speed" in r.reason and r.power == 0.0
