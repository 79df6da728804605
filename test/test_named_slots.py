"""Named slots everywhere: no bare numeric index into the output row, the rotor output, the
parameter array P, the environment row E or the ground plane outside the modules that
declare their layouts (model/slots.py, model/params.py).  The check is an AST scan of the
whole tree, and it is itself tested on snippets that must be flagged."""

import ast
import os

import numpy as np
import pytest

from shroudfan_sim.model import params as prm
from shroudfan_sim.model import slots

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
SCANNED = ("shroudfan_sim", "tools", "bench", "test")
SCHEMA_MODULES = {
    os.path.join("shroudfan_sim", "model", "slots.py"),
    os.path.join("shroudfan_sim", "model", "params.py"),
}

# variables that hold one row of a flat layout (output row, rotor output, P, E, ground plane)
ROW_NAMES = {"P", "G", "Es", "out", "o", "rot", "out_q", "out0", "out_sh", "out_fr", "out_h", "g"}
# variables that hold a batch of rows (leading dimension N): a literal is allowed as the row
# index only (``OUT[0]``, ``E[0, EI.altitude]``)
BATCH_NAMES = {"OUT", "E"}
# the enums of the layouts: ``OI.rot + 20`` is a bare offset from a named slot
ENUM_NAMES = {"OI", "RO", "R1", "EI", "GP", "PI", "SI", "XI", "CI", "I"}
# names of the positional layout that named slots replaced
OLD_NAMES = {
    "OUT_F",
    "OUT_HULL",
    "OUT_ROT",
    "OUT_HC",
    "OUT_AIR",
    "OUT_GND",
    "OUT_RHO",
    "OUT_FLAGS",
    "OUT_CONTACT",
    "ENV_WIND",
    "ENV_GROUND",
    "ENV_ALT",
    "ENV_EXT",
    "GE_BASE",
    "LAYOUT",
    "FLAG_NAMES",
    "NSTATE_EULER",
}


def _base_name(node):
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        return node.attr
    return None


def _is_int(node):
    return isinstance(node, ast.Constant) and type(node.value) is int


def _has_literal_offset(node):
    """An int literal, alone or as a term of a sum (``12 + 20``, ``r + 24``, ``-1``)."""
    if _is_int(node):
        return True
    if isinstance(node, ast.UnaryOp):
        return _has_literal_offset(node.operand)
    if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub)):
        return _has_literal_offset(node.left) or _has_literal_offset(node.right)
    return False


def _literal_index(node):
    """An index with a literal offset, or a slice with such a bound."""
    if isinstance(node, ast.Slice):
        return any(b is not None and _has_literal_offset(b) for b in (node.lower, node.upper))
    return _has_literal_offset(node)


def _mentions_enum(node):
    for sub in ast.walk(node):
        if isinstance(sub, ast.Attribute) and _base_name(sub.value) in ENUM_NAMES:
            return True
        if isinstance(sub, ast.Name) and (
            sub.id.startswith("I_") or sub.id.startswith("OUT_") or sub.id.startswith("ENV_")
        ):
            return True
    return False


def _batch_row(e, n):
    """The leading index of a batch array: a row number in a 2-D index, row 0, or a slice of
    rows ``i:i + 1`` (not a slice starting at a literal)."""
    if isinstance(e, ast.Slice):
        return e.lower is not None and not _is_int(e.lower)
    return n > 1 or (_is_int(e) and e.value == 0)


def scan(source, filename="<snippet>"):
    """The offending lines of a module: [(line, description)]."""
    tree = ast.parse(source, filename)
    bad = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Name) and node.id in OLD_NAMES:
            bad.append((node.lineno, f"positional layout name {node.id}"))
        if (
            isinstance(node, ast.Name)
            and len(node.id) > 2
            and node.id[:2] == "I_"
            and node.id[2:].isupper()
        ):
            bad.append((node.lineno, f"packed-index constant {node.id} (use params.PI)"))
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.BitAnd):
            for a, b in ((node.left, node.right), (node.right, node.left)):
                if _is_int(a) and any(
                    "flag" in (_base_name(s) or "").lower() for s in ast.walk(b)
                ):
                    bad.append((node.lineno, "flag bit as a number (use slots.FLAG)"))
        if not isinstance(node, ast.Subscript):
            continue
        idx = node.slice
        elems = list(idx.elts) if isinstance(idx, ast.Tuple) else [idx]
        name = _base_name(node.value)
        for k, e in enumerate(elems):
            for sub in ast.walk(e):
                if (
                    isinstance(sub, ast.BinOp)
                    and isinstance(sub.op, (ast.Add, ast.Sub))
                    and (
                        (_is_int(sub.left) and _mentions_enum(sub.right))
                        or (_is_int(sub.right) and _mentions_enum(sub.left))
                    )
                ):
                    bad.append((node.lineno, "numeric offset from a named slot"))
            if name in ROW_NAMES and _literal_index(e):
                bad.append((node.lineno, f"numeric index into {name}"))
            if (
                name in BATCH_NAMES
                and _literal_index(e)
                and not (k == 0 and _batch_row(e, len(elems)))
            ):
                bad.append((node.lineno, f"numeric index into {name}"))
    return bad


def _files():
    for top in SCANNED:
        for dirpath, _, names in os.walk(os.path.join(ROOT, top)):
            for n in names:
                if n.endswith(".py"):
                    path = os.path.join(dirpath, n)
                    yield os.path.relpath(path, ROOT), path


@pytest.mark.parametrize(
    "snippet",
    [
        "o[12 + 20]",
        "x = out[r + 24]",
        "out[OI.rot + 20]",
        "P[PI.g_img + 1]",
        "v = o[18]",
        "E[ENV_GROUND]",
        "OUT[0, 33]",
        "g[3:6]",
        "flags = int(o[OI.flags]) & 8",
        "P[I_SHROUDED]",
        "G[0]",
        "c.OUT[0, OUT_CONTACT + 6]",
        "self.E[0, 3:15]",
        "E[15]",
        "E[3:15]",
    ],
)
def test_the_scanner_flags_bare_indices(snippet):
    assert scan(snippet), snippet


@pytest.mark.parametrize(
    "snippet",
    [
        "o[OI.rot_thrust]",
        "OUT[0, OI.flags]",
        "E[0, EI.altitude]",
        "OUT[0]",
        "x[i + 1]",
        "P[PI.gear + 3 * i]",
        "o[OUT.slice('hull_force')]",
        "flag_names(o[OI.flags])",
        "int(o[OI.flags]) & FLAG.blade_stall",
        "E[i:i + 1]",
        "X[i:i + 1]",
    ],
)
def test_the_scanner_accepts_named_slots(snippet):
    assert scan(snippet) == [], snippet


def test_no_bare_index_outside_the_schema_modules():
    files = list(_files())
    assert len(files) > 40  # the scan really walked the tree
    found, named = [], 0
    for rel, path in files:
        if rel in SCHEMA_MODULES:
            continue
        with open(path, encoding="utf-8") as f:
            src = f.read()
        named += src.count("OI.") + src.count("RO.") + src.count("PI.")
        found += [f"{rel}:{line}: {what}" for line, what in scan(src, rel)]
    assert named > 100  # and met the named slots it is meant to check
    assert not found, "\n".join(found)


def test_rotor_steps_are_short():
    """rotor_system is split into named steps (rotors.py, the blade-element passes in
    blades.py), none longer than about 80 lines."""
    funcs = {}
    for name in ("rotors.py", "blades.py"):
        with open(os.path.join(ROOT, "shroudfan_sim", "model", name), encoding="utf-8") as f:
            tree = ast.parse(f.read())
        funcs.update(
            {
                n.name: n.end_lineno - n.lineno + 1
                for n in tree.body
                if isinstance(n, ast.FunctionDef)
            }
        )
    for step in (
        "inflow_environment",
        "blade_polynomial",
        "solve_regime",
        "loads",
        "write_outputs",
        "rotor_system",
    ):
        assert step in funcs, step
    assert max(funcs.values()) <= 80, funcs


def test_layouts_are_consistent():
    """Offsets generated from the declarations: contiguous, unique, every slot named once."""
    for lay in (
        slots.GROUND,
        slots.ENV,
        slots.STATE,
        slots.EULER_STATE,
        slots.ROTOR_OUT,
        slots.OUT,
        prm.PACKED,
    ):
        assert [int(lay.I[n]) for n in lay.names()] == list(range(lay.N))
        assert all(lay.unit(n) for n in lay.names())  # every slot states its unit
        for g, (a, b) in lay.spans.items():
            assert 0 <= a < b <= lay.N and int(lay.I[g]) == a
    assert slots.OUT.slice("rot") == slice(slots.OUT.I.rot, slots.OUT.I.rot + slots.ROTOR_OUT.N)
    assert slots.ENV.slice("ground").stop - slots.ENV.slice("ground").start == slots.GROUND.N
    with pytest.raises(KeyError, match="no group 'nope'"):
        slots.OUT.slice("nope")


def test_parameter_table_generates_schema_and_packing(params):
    """Every YAML leaf has a row; every packed slot holds its row's derivation."""
    keys = [p.key for p in prm.PARAMETERS if p.key]
    assert len(keys) == len(set(keys)) == len(prm.SCHEMA)
    v = params.values
    assert params.P[prm.PI.R] == pytest.approx(0.5 * v["geometry.rotor_diameter"])
    assert params.P[prm.PI.sigma] == pytest.approx(
        v["rotor.blades_per_rotor"] * v["rotor.chord"] / (np.pi * params.P[prm.PI.R])
    )
    assert np.array_equal(params.P[prm.PACKED.slice("gear")], np.ravel(v["contact.gear_points"]))
    assert prm.hull_ge(params.P, prm.PI.ge_G, 1, 1) == v["hull.ground.G"][1][0]
    assert prm.hull_ge(params.P, prm.PI.ge_R, 1, 2) == v["hull.ground.R"][1][1]
    for p in prm.PARAMETERS:
        if p.packed is not None:
            assert p.packed in prm.PACKED.index or p.packed in prm.PACKED.spans, p.packed
