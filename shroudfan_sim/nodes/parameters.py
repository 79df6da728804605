"""ROS parameters of the nodes, declared the same way in each: a ``Spec`` per parameter
(type, description with the unit, range or choices, live or read-only), its descriptor
(what `ros2 param describe` shows), the value check that refuses a bad value with a reason,
integer literals accepted for doubles, and ``declare`` putting it together at start."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Spec:
    kind: type  # float, int, bool, str
    description: str  # with the unit
    lo: float | None = None  # range (floats and ints)
    hi: float | None = None
    live: bool = False  # applied at run time; else read-only
    choices: tuple = ()  # strings


def spec_problem(name, spec, value):
    """A reason why ``value`` does not fit ``spec`` (type, finiteness, range, choices), or
    None.  Node-specific checks (empty frame ids, consistency between values) come on top."""
    if spec.kind in (float, int):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return f"{name} must be a number ({spec.description}), got {value!r}"
        if spec.kind is int and not isinstance(value, int):
            return f"{name} must be an integer ({spec.description}), got {value!r}"
        v = float(value)
        if not math.isfinite(v):
            return f"{name} must be finite, got {value!r}"
        if v < spec.lo or v > spec.hi:
            return f"{name} must be in [{spec.lo:g}, {spec.hi:g}] ({spec.description}), got {v:g}"
    elif spec.kind is bool:
        if not isinstance(value, bool):
            return f"{name} must be true or false, got {value!r}"
    elif spec.kind is str:
        if not isinstance(value, str):
            return f"{name} must be a string, got {value!r}"
        if spec.choices and value not in spec.choices:
            return f"{name} must be one of {', '.join(spec.choices)}, got '{value}'"
    return None


def descriptor(name, s):
    """The ParameterDescriptor of a Spec: description, unit, range, read-only flag."""
    from rcl_interfaces.msg import (
        FloatingPointRange,
        IntegerRange,
        ParameterDescriptor,
        ParameterType,
    )

    types = {
        float: ParameterType.PARAMETER_DOUBLE,
        bool: ParameterType.PARAMETER_BOOL,
        str: ParameterType.PARAMETER_STRING,
        int: ParameterType.PARAMETER_INTEGER,
    }
    text = s.description + (f"; one of {', '.join(s.choices)}" if s.choices else "")
    text += "; live" if s.live else "; read-only (start only)"
    d = ParameterDescriptor(name=name, type=types[s.kind], description=text, read_only=not s.live)
    if s.kind is float:
        d.floating_point_range = [
            FloatingPointRange(from_value=float(s.lo), to_value=float(s.hi), step=0.0)
        ]
        d.additional_constraints = "integer values are accepted and converted"
    elif s.kind is int and s.lo is not None:
        d.integer_range = [IntegerRange(from_value=int(s.lo), to_value=int(s.hi), step=1)]
    return d


def doubles_as_floats(node, specs):
    """Integer literals for double parameters, at start (overrides: `-p rate_hz:=400`, a params
    file with `rate_hz: 400`) and at run time (a pre-set callback, as `ros2 param set x 2` sends
    an INTEGER), become doubles before rclpy checks the declared type."""
    from rclpy.parameter import Parameter

    doubles = {n for n, s in specs.items() if s.kind is float}
    overrides = getattr(node, "_parameter_overrides", {})
    for n in doubles:
        p = overrides.get(n)
        if p is not None and p.type_ == Parameter.Type.INTEGER:
            overrides[n] = Parameter(n, Parameter.Type.DOUBLE, float(p.value))

    def pre_set(params):
        return [
            Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
            if p.name in doubles and p.type_ == Parameter.Type.INTEGER
            else p
            for p in params
        ]

    node.add_pre_set_parameters_callback(pre_set)


_TYPE_WORDS = {
    "BOOL": "a bool (true or false)",
    "INTEGER": "an integer",
    "DOUBLE": "a number",
    "STRING": "a string",
    "BYTE_ARRAY": "a byte array",
    "BOOL_ARRAY": "a list of bools",
    "INTEGER_ARRAY": "a list of integers",
    "DOUBLE_ARRAY": "a list of numbers",
    "STRING_ARRAY": "a list of strings",
}


def wrong_type(exc):
    """'given 1 (an integer), expected a bool (true or false)' from rclpy's
    InvalidParameterTypeException ("Trying to set parameter 'x' to '1' of type 'INTEGER',
    expecting type 'BOOL'")."""
    import re

    m = re.search(r"to '(.*)' of type '(\w+)', expecting type '(\w+)'", str(exc), re.S)
    if m is None:
        return str(exc).split("\n")[0]
    value, given, expected = m.groups()
    value = value if len(value) <= 40 else value[:37] + "..."
    words = _TYPE_WORDS.get
    return f"given {value} ({words(given, given.lower())}), expected {words(expected, expected)}"


def declare(node, specs, defaults, check):
    """Declare every parameter with its descriptor and default; returns {name: value}.  Raises
    ValueError naming the first bad one (type, range or consistency: ``check(name, value,
    values)`` gives the reason)."""
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

    doubles_as_floats(node, specs)
    g = {}
    for name, spec in specs.items():
        default = float(defaults[name]) if spec.kind is float else defaults[name]
        try:
            node.declare_parameter(name, default, descriptor(name, spec))
        except InvalidParameterTypeException as exc:
            raise ValueError(f"parameter '{name}' has the wrong type: {wrong_type(exc)}") from None
        except InvalidParameterValueException as exc:
            raise ValueError(f"parameter '{name}': {exc}".split("\n")[0]) from None
        g[name] = node.get_parameter(name).value
    for name, v in g.items():
        reason = check(name, v, g)
        if reason:
            raise ValueError(f"parameter '{name}': {reason}")
    return g
