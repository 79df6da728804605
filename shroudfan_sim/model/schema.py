"""Configuration schemas: the rows that validate the ``{value, unit, source}`` leaves of the
config/ files, the checks they name, dotted-key access and the file look-up.

A schema is a list of :class:`Field` rows ``Field(key, unit, shape, check)``; a check is a
:class:`Check` (a predicate on one float plus the phrase an error message gives for it):
``positive``, ``nonneg``, ``finite``, ``fraction``, ``sense``, ``within(lo, hi)``,
``open_interval(lo, hi)``, ``interval(lo, hi, ends)``, ``integer_at_least(n)``.
:func:`validate_leaves` reads a tree with a schema; a missing key, a wrong type, unit or
shape or a value failing its check raises :class:`ParameterError` naming the dotted key.
The vehicle file (params.py), config/ship.yaml, config/sensors.yaml, config/landing.yaml and
config/dispersions.yaml are all read this way.
"""

from __future__ import annotations

import copy
import math
import os
import sys
from collections import namedtuple
from dataclasses import dataclass
from typing import Callable

import numpy as np
import yaml

from ..io.files import NotUtf8, TooLarge, read_text


class ParameterError(ValueError):
    """A vehicle or node parameter is missing, mistyped or non-physical (message names the key)."""


@dataclass(frozen=True)
class Check:
    """A check of one component of a leaf: ``test(x)`` on a float, ``what`` the phrase of
    the error message (``must be <what>``)."""

    test: Callable[[float], bool]
    what: str

    def __call__(self, x):
        return self.test(x)


def _num(x):
    return "pi" if x == math.pi else f"{x:g}"


def interval(lo, hi, ends="[]", what=None):
    """lo <= x <= hi, with '(' or ')' in ``ends`` for an open end ("(]": lo < x <= hi)."""
    lo_open, hi_open = ends[0] == "(", ends[1] == ")"

    def test(x):
        return (lo < x if lo_open else lo <= x) and (x < hi if hi_open else x <= hi)

    return Check(test, what or f"in {ends[0]}{_num(lo)}, {_num(hi)}{ends[1]}")


def within(lo, hi, what=None):
    """The closed interval lo <= x <= hi."""
    return interval(lo, hi, "[]", what)


def open_interval(lo, hi, what=None):
    """The open interval lo < x < hi."""
    return interval(lo, hi, "()", what)


def integer_at_least(n):
    """An integer value >= n (a count)."""
    return Check(lambda x: x >= n and float(x).is_integer(), f"integer >= {n}")


positive = Check(lambda x: x > 0.0, "> 0")
nonneg = Check(lambda x: x >= 0.0, ">= 0")
finite = Check(math.isfinite, "finite")
fraction = interval(0.0, 1.0, "(]")
sense = Check(lambda x: x in (-1.0, 1.0), "+1 or -1")


class Field(namedtuple("Field", "key unit shape check what")):
    """One row of a schema: the dotted YAML key of a leaf, its unit, its shape (() a
    number, (n,) a list, (n, m) a table), the Check every component passes and the phrase
    of that check (default: the check's own).  A plain 5-tuple in this order is read alike."""

    __slots__ = ()

    def __new__(cls, key, unit, shape=(), check=finite, what=None):
        return super().__new__(cls, key, unit, tuple(shape), check, what or check.what)


def get_dotted(tree, dotted):
    """The node of a nested dict at a dotted key ('a.b.c'); a ParameterError if absent."""
    node = tree
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            raise ParameterError(f"missing key '{dotted}'")
        node = node[part]
    return node


def set_dotted(tree, dotted, value):
    """Set the ``value`` of the ``{value, unit, source}`` leaf at a dotted key."""
    parts = dotted.split(".")
    node = tree
    for part in parts[:-1]:
        node = node[part]
    node[parts[-1]]["value"] = value


def with_values(tree, overrides):
    """A deep copy of ``tree`` with the leaves of ``overrides`` ({dotted key: value in the
    file's unit}) replaced; an unknown key raises a ParameterError naming it."""
    tree = copy.deepcopy(tree)
    for key, value in overrides.items():
        get_dotted(tree, key)
        set_dotted(tree, key, value.tolist() if isinstance(value, np.ndarray) else value)
    return tree


def _as_array(key, raw, shape):
    def bad(msg):
        return ParameterError(f"'{key}': {msg}")

    if shape == ():
        if isinstance(raw, bool) or not isinstance(raw, (int, float)):
            raise bad(f"expected a number, got {type(raw).__name__}")
        return np.float64(raw)
    try:
        arr = np.array(raw, dtype=float)
    except (TypeError, ValueError):
        raise bad(f"expected a numeric table of shape {shape}") from None
    if arr.shape != shape:
        raise bad(f"expected shape {shape}, got {arr.shape}")
    return arr


def validate_leaves(tree, schema):
    """{dotted key: value} of the ``{value, unit, source}`` leaves a schema names (Field
    rows): each present, with its unit and a source, of its shape, finite and passing its
    check; a ParameterError names the key otherwise."""
    values = {}
    for key, unit, shape, check, what in schema:
        leaf = get_dotted(tree, key)
        if not isinstance(leaf, dict) or "value" not in leaf:
            raise ParameterError(f"'{key}': expected a mapping with 'value', 'unit' and 'source'")
        for need in ("unit", "source"):
            if need not in leaf or not str(leaf[need]).strip():
                raise ParameterError(f"'{key}': missing '{need}'")
        if str(leaf["unit"]).strip() != unit:
            raise ParameterError(f"'{key}': unit must be '{unit}', got '{leaf['unit']}'")
        arr = _as_array(key, leaf["value"], shape)
        flat = np.atleast_1d(arr).ravel()
        if not np.all(np.isfinite(flat)):
            raise ParameterError(f"'{key}': value must be finite")
        if not all(check(float(x)) for x in flat):
            raise ParameterError(f"'{key}': non-physical value {leaf['value']!r} (must be {what})")
        values[key] = arr
    return values


def config_file(name: str) -> str:
    """config/<name> of the source tree, of the ROS install (ament share directory) or of a
    pip install (sys.prefix/share), in that order."""
    here = os.path.dirname(os.path.abspath(__file__))
    candidates = [os.path.join(here, "..", "..", "config", name)]
    try:  # installed as a ROS package
        from ament_index_python.packages import get_package_share_directory

        candidates.append(
            os.path.join(get_package_share_directory("shroudfan_sim"), "config", name)
        )
    except Exception:  # noqa: BLE001 - ament index absent or package not installed there
        pass
    # pip install: data_files land in <prefix>/share/shroudfan_sim
    candidates.append(os.path.join(sys.prefix, "share", "shroudfan_sim", "config", name))
    for c in candidates:
        if os.path.isfile(c):
            return os.path.normpath(c)
    raise ParameterError(f"config/{name} not found next to the package nor in its share directory")


# the largest configuration file read (bytes); the packaged ones are under 20 kB
YAML_LIMIT = 2**20


def read_yaml(path, what):
    """The parsed YAML of a configuration file of at most YAML_LIMIT bytes; a one-line
    ParameterError naming ``what`` and the path when it cannot be read, is larger, is not
    UTF-8 or cannot be parsed (every config/ file is read with it)."""
    try:
        return yaml.safe_load(read_text(path, YAML_LIMIT))
    except OSError as exc:
        raise ParameterError(f"cannot read {what} '{path}': {exc.strerror}") from None
    except NotUtf8:
        raise ParameterError(f"{what} '{path}': not a text (UTF-8) YAML file") from None
    except TooLarge as exc:
        raise ParameterError(f"{what} '{path}': {exc}") from None
    except yaml.YAMLError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ParameterError(f"{what} '{path}' is not valid YAML: {first}") from None


def require_mapping(tree, what):
    """A ParameterError unless the parsed file is a mapping at its top level."""
    if not isinstance(tree, dict):
        raise ParameterError(f"the {what} must be a mapping at its top level")
