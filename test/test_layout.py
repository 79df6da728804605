"""The package's architecture as rules read from its source: the top level holds packages,
imports point one way between the layers, ROS stays in the ROS adapters, and no file or
function outgrows what a reader can hold (ast only: nothing is imported or run)."""

import ast
import os

import pytest

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
PKG = "shroudfan_sim"
MAX_FILE_LINES = 800
MAX_FUNCTION_LINES = 120

# the layers, bottom up: a package may import its own layer or those below, never above
# (io: leaf utilities the model may use; model: the paper's physics; world: the environment
# and measurement models; sim/control: the aircraft without ROS and its controllers;
# scenarios/analysis/rl: flights, campaigns, checks and learning; cli/nodes: the two front
# ends)
LAYER = {
    "io": 0,
    "model": 1,
    "world": 2,
    "sim": 3,
    "control": 3,
    "scenarios": 4,
    "analysis": 4,
    "rl": 4,  # Gymnasium environments over sim/'s engine and scenarios/' landing
    "ardupilot": 4,  # ArduPilot SITL over JSON: sim/'s SimCore, scenarios/' landing report
    "cli": 5,
    "nodes": 5,
}
ROS_MODULES = {
    "rclpy",
    "rcl_interfaces",
    "builtin_interfaces",
    "std_msgs",
    "std_srvs",
    "geometry_msgs",
    "sensor_msgs",
    "nav_msgs",
    "rosgraph_msgs",
    "diagnostic_msgs",
    "tf2_msgs",
    "tf2_ros",
    "shroudfan_sim_interfaces",
    "launch",
    "launch_ros",
}
ROS_ALLOWED = ("nodes/", "cli/ros_commands.py")


def _sources():
    base = os.path.join(ROOT, PKG)
    out = []
    for d, dirs, files in os.walk(base):
        dirs[:] = sorted(x for x in dirs if x != "__pycache__")
        for f in sorted(files):
            if f.endswith(".py"):
                p = os.path.join(d, f)
                out.append((os.path.relpath(p, base).replace(os.sep, "/"), p))
    assert len(out) > 20, "the package sources were not found"
    return out


SOURCES = _sources()


def _module(rel):
    parts = rel[:-3].split("/")
    is_pkg = parts[-1] == "__init__"
    if is_pkg:
        parts = parts[:-1]
    return [PKG] + parts, is_pkg


def imports_of(rel, path):
    """[(absolute module, imported names, line)] of every import in the file (lazy ones in
    functions too), relative imports resolved."""
    tree = ast.parse(open(path, encoding="utf-8").read(), path)
    mod, is_pkg = _module(rel)
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, [], node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = mod if is_pkg else mod[:-1]
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            out.append((target, [a.name for a in node.names], node.lineno))
    return out


def _layer_of(rel):
    top = rel.split("/")[0]
    if top.endswith(".py"):
        return None  # __init__.py / __main__.py of the package
    assert top in LAYER, f"package directory {top}/ has no layer in test_layout.LAYER"
    return top


def test_top_level_holds_packages_only():
    base = os.path.join(ROOT, PKG)
    loose = sorted(
        f for f in os.listdir(base)
        if f.endswith(".py") and f not in ("__init__.py", "__main__.py")
    )
    assert not loose, f"modules at the top level of {PKG}: {loose}"
    for d in os.listdir(base):
        p = os.path.join(base, d)
        if os.path.isdir(p) and d != "__pycache__":
            assert os.path.exists(os.path.join(p, "__init__.py")), f"{d}/ is not a package"
            _layer_of(d + "/__init__.py")


def test_every_package_directory_has_a_layer():
    # the lookup fails for a directory the table does not know (checked here on purpose)
    with pytest.raises(AssertionError, match="has no layer"):
        _layer_of("no_such_layer/x.py")
    for rel, _ in SOURCES:
        _layer_of(rel)


def test_imports_point_down_the_layers():
    bad = []
    for rel, path in SOURCES:
        here = _layer_of(rel)
        if here is None:
            continue
        for target, names, line in imports_of(rel, path):
            parts = target.split(".")
            if parts[0] != PKG or len(parts) < 2:
                continue
            there = parts[1]
            if there not in LAYER:
                continue  # (a name imported from the package's __init__)
            if LAYER[there] > LAYER[here]:
                bad.append(f"{rel}:{line} ({here}) imports {target} ({there})")
            if here == "cli" and there == "nodes" and rel != "cli/ros_commands.py":
                bad.append(f"{rel}:{line} imports {target}: only cli/ros_commands.py may")
    assert not bad, "imports against the layers:\n" + "\n".join(bad)


def test_the_checker_sees_an_upward_import(tmp_path):
    # imports_of resolves relative imports: a model module importing the scenarios is found
    p = tmp_path / "x.py"
    p.write_text("from ..scenarios import landing\n\ndef f():\n    from ...nodes import a\n")
    got = imports_of("model/x.py", str(p))
    assert got[0][0] == f"{PKG}.scenarios" and got[0][1] == ["landing"]
    assert got[1][0].endswith(".nodes") or got[1][0] == "nodes"


def test_ros_only_in_the_ros_adapters():
    bad = []
    for rel, path in SOURCES:
        if rel.startswith(ROS_ALLOWED):
            continue
        for target, _, line in imports_of(rel, path):
            if target.split(".")[0] in ROS_MODULES:
                bad.append(f"{rel}:{line} imports {target}")
    assert not bad, "ROS imported outside nodes/ and cli/ros_commands.py:\n" + "\n".join(bad)


def test_no_private_names_across_modules():
    bad = []
    for rel, path in SOURCES:
        mod = ".".join(_module(rel)[0])
        for target, names, line in imports_of(rel, path):
            if not target.startswith(PKG) or target == mod:
                continue
            priv = [n for n in names if n.startswith("_") and not n.startswith("__")]
            if priv:
                bad.append(f"{rel}:{line} imports {priv} from {target}")
    assert not bad, "private names imported from another module:\n" + "\n".join(bad)


def test_no_file_or_function_too_long():
    bad = []
    for rel, path in SOURCES:
        text = open(path, encoding="utf-8").read()
        n = text.count("\n")
        if n > MAX_FILE_LINES:
            bad.append(f"{rel}: {n} lines (at most {MAX_FILE_LINES})")
        for node in ast.walk(ast.parse(text, path)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                span = node.end_lineno - node.lineno + 1
                if span > MAX_FUNCTION_LINES:
                    bad.append(f"{rel}:{node.lineno} {node.name}: {span} lines")
    assert not bad, "too long:\n" + "\n".join(bad)


def _module_aliases(rel, path):
    """{local name: module} of the package's modules this file imports as modules."""
    base = os.path.join(ROOT, PKG)
    out = {}
    tree = ast.parse(open(path, encoding="utf-8").read(), path)
    mod = ".".join(_module(rel)[0])
    for target, names, _ in imports_of(rel, path):
        if not target.startswith(PKG):
            continue
        for node in ast.walk(tree):
            if not isinstance(node, ast.ImportFrom):
                continue
            for a in node.names:
                if a.name in names:
                    sub = os.path.join(base, *target.split(".")[1:], a.name)
                    if os.path.exists(sub + ".py") or os.path.isdir(sub):
                        full = f"{target}.{a.name}"
                        if full != mod:
                            out[a.asname or a.name] = full
    return out


def test_no_private_attributes_of_other_modules():
    bad = []
    for rel, path in SOURCES:
        aliases = _module_aliases(rel, path)
        tree = ast.parse(open(path, encoding="utf-8").read(), path)
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id in aliases
                and node.attr.startswith("_")
                and not node.attr.startswith("__")
            ):
                bad.append(f"{rel}:{node.lineno} {node.value.id}.{node.attr}")
    assert not bad, "private names of another module used:\n" + "\n".join(bad)


def test_the_alias_finder_knows_a_module(tmp_path):
    p = tmp_path / "x.py"
    p.write_text("from ..model import params as prm\nprm._X\n")
    assert _module_aliases("analysis/x.py", str(p)) == {"prm": f"{PKG}.model.params"}
