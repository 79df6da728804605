"""trim_node: trim points (and optionally A, B and named eigenvalues) on request.

A condition is
    speed (m/s, 0-60), h_over_r (0: out of ground effect; else 0 < h/R <= 1e6),
    ground_inclination (rad, |.| <= pi/4), flight_path (rad, climb > 0, |.| <= pi/6),
    heading (rad, ENU yaw as sim_node's initial.heading: 0 east, pi/2 north), with_modes (bool)
and there are three ways to ask:

* typed, one call: ``~/trim`` (shroudfan_sim_interfaces/srv/Trim): the request's named fields
  are the condition (unset: 0, false), the response's the result: feasible, reason, the four
  controls (rad), roll/pitch/yaw (REP 103, rad) and the same attitude as a quaternion, power
  (W), k, the hull's coefficients and moment, and with_modes the eigenvalues (real and
  imaginary parts, 1/s) with their mode names and A, B row-major.  Served when the interface
  package is installed (``make setup`` builds it; in a ROS install it is the second package
  of the repository).
* race-free, one call, standard interfaces only: ``~/solve_condition``
  (rcl_interfaces/srv/SetParametersAtomically): the request's ``parameters`` carry the
  condition (any subset; the rest take the defaults above: 0, false), the reply's
  ``result.successful`` says whether a feasible trim exists and ``result.reason`` holds the
  result as JSON (a refused condition: successful false and a JSON whose ``reason`` names
  the value).  Concurrent clients cannot interfere.
* the node's parameters (same names, same limits, validated when set), set atomically with
  the parameter service, then ``~/solve`` (std_srvs/Trigger): success = a feasible trim,
  message = the JSON.  Another client may change the parameters in between; the JSON's
  ``request`` echoes the condition solved.

The JSON: ``request`` (the condition as asked, heading ENU), ``rep103`` (attitude in ROS
conventions: roll about forward, pitch about left (positive nose down), yaw ENU, and the
FLU->ENU quaternion (w, x, y, z)), ``controls`` (rad; signs in the README's Conventions),
``power_W``, ``k``, ``hull``, ``converged``/``reason``, and in the paper's axes (body x forward,
y right, z down; NED; labelled by ``paper_axes``): ``attitude``, ``condition`` (heading psi
from north), ``state``, ``A``, ``B``, ``modes``.  The same JSON is published, latched, on
``~/result`` (std_msgs/String) and the trim controls on ``~/controls`` (sensor_msgs/JointState).

From the command line (ROS install):
  ros2 service call /trim_node/trim shroudfan_sim_interfaces/srv/Trim \\
    "{speed: 10.0, h_over_r: 1.0}"
  ros2 service call /trim_node/solve_condition rcl_interfaces/srv/SetParametersAtomically \\
    "{parameters: [{name: speed, value: {type: 3, double_value: 10.0}},
                   {name: h_over_r, value: {type: 3, double_value: 1.0}}]}"
pip-only: shroudfan-sim trim-request --speed 10 --h-over-r 1 [--modes]
"""

from __future__ import annotations

import json
import math
import sys

from ..io.jsonable import jsonable
from ..model.frames import ned_heading_from_enu_yaw
from .common import load_vehicle, rep103_attitude
from .parameters import Spec, declare, spec_problem

PAPER_AXES = (
    "attitude, condition, state, A, B and modes are in the paper's axes: body x forward, y right, "
    "z down, inertial north-east-down (heading psi from north); rep103 and request are ENU/FLU"
)


SPECS = {
    "vehicle_config": Spec(
        str,
        "vehicle YAML file (empty: the packaged config/vehicle.yaml; a bare name such as "
        "vehicle_measured.yaml is looked up in config/)",
    ),
    "speed": Spec(float, "airspeed V, m/s", 0.0, 60.0, live=True),
    "h_over_r": Spec(
        float,
        "c.g. height over the ground / rotor radius R = 0.55 m (0: out of ground effect)",
        0.0,
        1e6,
        live=True,
    ),
    "ground_inclination": Spec(
        float,
        "ground inclination epsilon about north, rad",
        -math.pi / 4,
        math.pi / 4,
        live=True,
    ),
    "flight_path": Spec(
        float, "flight-path angle gamma, rad (climb > 0)", -math.pi / 6, math.pi / 6, live=True
    ),
    "heading": Spec(
        float,
        "heading as ENU yaw, rad (0: east, pi/2: north)",
        -2 * math.pi,
        2 * math.pi,
        live=True,
    ),
    "with_modes": Spec(bool, "add A, B and the named eigenvalues", live=True),
}
DEFAULTS = {
    "vehicle_config": "",
    "speed": 0.0,
    "h_over_r": 0.0,
    "ground_inclination": 0.0,
    "flight_path": 0.0,
    "heading": 0.0,
    "with_modes": False,
}
CONDITION = ("speed", "h_over_r", "ground_inclination", "flight_path", "heading", "with_modes")


def fill_trim_response(response, d):
    """The Trim response (shroudfan_sim_interfaces/srv/Trim) of a result dict of ``solve``
    (or of a refused condition: converged false and a reason).  Fields the result lacks keep
    their zero defaults; ``feasible`` says whether the numbers are a trim."""
    from ..model.params import CONTROL_NAMES

    response.feasible = bool(d.get("converged"))
    response.reason = str(d.get("reason") or "")
    for name in CONTROL_NAMES:
        setattr(response, name, float(d.get("controls", {}).get(name, 0.0)))
    rep = d.get("rep103")
    if rep:
        response.roll, response.pitch, response.yaw = rep["roll"], rep["pitch"], rep["yaw"]
        o = response.orientation
        o.w, o.x, o.y, o.z = (float(v) for v in rep["orientation_wxyz"])
    response.power = float(d.get("power_W", 0.0))
    response.power_available = float(d.get("power_available_W", 0.0))
    response.k = float(d.get("k", 0.0))
    hull = d.get("hull", {})
    response.lift_coefficient = float(hull.get("CL", 0.0))
    response.drag_coefficient = float(hull.get("CD", 0.0))
    response.hull_pitch_moment = float(hull.get("pitch_moment_Nm", 0.0))
    modes = d.get("modes", [])
    response.mode_names = [str(m["name"]) for m in modes]
    response.eigenvalues_real = [float(m["eigenvalue"][0]) for m in modes]
    response.eigenvalues_imag = [float(m["eigenvalue"][1]) for m in modes]
    if "A" in d:
        response.state_names = [str(n) for n in d["state_names"]]
        response.control_names = [str(n) for n in d["control_names"]]
        response.a = [float(v) for row in d["A"] for v in row]
        response.b = [float(v) for row in d["B"] for v in row]
    return response


def check_condition_value(name, value, _cfg=None):
    """A reason why ``value`` is not acceptable for condition ``name``, or None."""
    return spec_problem(name, SPECS[name], value)


def solve(vehicle, speed, h_over_r, ground_inclination, flight_path, heading, with_modes):
    """The result dict: trim at this condition (heading: ENU yaw), and modes when asked."""
    from ..model import stability
    from ..model import trim as trim_mod

    hr = (
        None
        if (h_over_r is None or not math.isfinite(h_over_r) or h_over_r <= 0)
        else float(h_over_r)
    )
    psi = ned_heading_from_enu_yaw(float(heading))
    cond = trim_mod.TrimCondition(
        speed=float(speed),
        h_over_r=hr,
        epsilon=float(ground_inclination),
        gamma=float(flight_path),
        heading=psi,
    )
    tr = trim_mod.trim(vehicle, cond)
    d = tr.to_dict()
    d["paper_axes"] = PAPER_AXES
    if "attitude" in d:
        a = d["attitude"]
        q, roll, pitch, yaw = rep103_attitude(a["roll"], a["pitch"], a["yaw"])
        d["rep103"] = {
            "roll": float(roll),
            "pitch": float(pitch),
            "yaw": float(yaw),
            "orientation_wxyz": [float(v) for v in q],
        }
    if with_modes and tr.equilibrium_found:
        d.update(stability.modes_dict(vehicle, tr))
    return d


class TrimNode:
    def __init__(self, node):
        import rclpy.qos as qos
        from rcl_interfaces.srv import SetParametersAtomically
        from sensor_msgs.msg import JointState
        from std_msgs.msg import String
        from std_srvs.srv import Trigger

        from ..model import trim as trim_mod

        self.node = node
        g = declare(node, SPECS, DEFAULTS, check_condition_value)
        self.vehicle = load_vehicle(g["vehicle_config"])
        latched = qos.QoSProfile(
            depth=1,
            durability=qos.DurabilityPolicy.TRANSIENT_LOCAL,
            reliability=qos.ReliabilityPolicy.RELIABLE,
        )
        self.pub_result = node.create_publisher(String, "~/result", latched)
        self.pub_controls = node.create_publisher(JointState, "~/controls", latched)
        self.String, self.JointState = String, JointState
        node.add_on_set_parameters_callback(self._on_set_parameters)
        node.create_service(Trigger, "~/solve", self._on_solve)
        node.create_service(SetParametersAtomically, "~/solve_condition", self._on_solve_condition)
        try:
            from shroudfan_sim_interfaces.srv import Trim
        except ImportError:  # a ROS install that did not build the interface package
            node.get_logger().warning(
                "shroudfan_sim_interfaces is not installed: ~/trim is not served (build it: "
                "colcon build --base-paths src src/shroudfan_sim/interfaces)"
            )
        else:
            node.create_service(Trim, "~/trim", self._on_trim)
        trim_mod.trim(self.vehicle, trim_mod.TrimCondition(0.0))  # compile before the first call

    def _on_set_parameters(self, params):
        from rcl_interfaces.msg import SetParametersResult

        for p in params:
            if p.name in SPECS:
                reason = check_condition_value(p.name, p.value)
                if reason:
                    return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _answer(self, cond):
        """The JSON text, the feasibility and the result dict of one (validated) condition."""
        from ..model.params import CONTROL_NAMES

        try:
            d = solve(self.vehicle, **cond)
        except Exception as exc:  # noqa: BLE001 - a request must never kill the node
            d = {"converged": False, "reason": f"error: {exc}"}
        d["request"] = cond
        text = json_text(d)
        self.pub_result.publish(self.String(data=text))
        if "controls" in d:
            js = self.JointState()
            js.header.stamp = self.node.get_clock().now().to_msg()
            js.name = list(CONTROL_NAMES)
            js.position = [float(d["controls"][n]) for n in CONTROL_NAMES]
            self.pub_controls.publish(js)
        return text, bool(d.get("converged")), d

    def _on_solve(self, request, response):
        cond = {k: self.node.get_parameter(k).value for k in CONDITION}
        cond = {k: (float(v) if SPECS[k].kind is float else v) for k, v in cond.items()}
        response.message, response.success, _ = self._answer(cond)
        return response

    def _on_trim(self, request, response):
        cond = {k: getattr(request, k) for k in CONDITION}
        cond = {k: (float(v) if SPECS[k].kind is float else bool(v)) for k, v in cond.items()}
        problems = [r for r in (check_condition_value(k, v) for k, v in cond.items()) if r]
        if problems:
            return fill_trim_response(
                response, {"converged": False, "reason": "; ".join(problems)}
            )
        return fill_trim_response(response, self._answer(cond)[2])

    def _on_solve_condition(self, request, response):
        from rclpy.parameter import Parameter

        cond = {k: DEFAULTS[k] for k in CONDITION}
        problems = []
        for pm in request.parameters:
            if pm.name not in CONDITION:
                problems.append(f"unknown condition '{pm.name}' (known: {', '.join(CONDITION)})")
                continue
            try:
                v = Parameter.from_parameter_msg(pm).value
            except Exception:  # noqa: BLE001 - a malformed value message
                problems.append(f"{pm.name}: unreadable value")
                continue
            if SPECS[pm.name].kind is float and isinstance(v, int) and not isinstance(v, bool):
                v = float(v)
            reason = check_condition_value(pm.name, v)
            if reason:
                problems.append(reason)
            else:
                cond[pm.name] = v
        if problems:
            response.result.successful = False
            response.result.reason = json_text(
                {"converged": False, "reason": "; ".join(problems), "request": cond}
            )
            return response
        response.result.reason, response.result.successful, _ = self._answer(cond)
        return response


def json_text(d):
    """The JSON of an answer with every ' written \\u0027: `ros2 service call` prints the
    reply's strings in Python's repr, which escapes a ' as \\', so a copied reply with one
    was not valid JSON."""
    return json.dumps(jsonable(d)).replace("'", "\\u0027")


def main(args=None):
    from .common import spin_until_shutdown, start_node

    started = start_node("trim_node", TrimNode, args)
    if isinstance(started, int):
        return started
    node, _ = started
    node.get_logger().info(
        "trim_node ready: call ~/trim, ~/solve_condition, or set parameters and call ~/solve"
    )
    return spin_until_shutdown(node)


if __name__ == "__main__":
    sys.exit(main())
