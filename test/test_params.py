import copy

import numpy as np
import pytest
import yaml

from shroudfan_sim.model import params as prm


def _tree():
    with open(prm.default_config_path(), encoding="utf-8") as f:
        return yaml.safe_load(f)


def test_default_loads_and_packs(params):
    assert params.P.shape == (prm.NPARAM,)
    assert np.all(np.isfinite(params.P))
    assert params.R == pytest.approx(0.55)
    assert params.omega == pytest.approx(3000 * 2 * np.pi / 60)
    assert params.mass == pytest.approx(800 / 9.80665)


def test_every_leaf_states_unit_and_source():
    def walk(node, path):
        if isinstance(node, dict) and "value" in node:
            assert str(node.get("unit", "")).strip(), f"{path}: no unit"
            assert len(str(node.get("source", "")).strip()) > 5, f"{path}: no source"
            return 1
        return sum(walk(v, f"{path}.{k}") for k, v in node.items())

    n = walk(_tree(), "")
    assert n == len(prm.SCHEMA)  # no leaf outside the schema, none missing


def test_table1_values(params):
    v = params.values
    assert v["geometry.overall_diameter"] == 1.9
    assert v["geometry.rotor_diameter"] == 1.1
    assert v["geometry.hub_diameter"] == 0.25
    assert v["mass.weight"] == 800.0
    assert v["propulsion.rotor_speed"] == 3000.0
    assert params.power_available == pytest.approx(3 * 14 * 745.7 * 0.95, rel=1e-3)


@pytest.mark.parametrize("key", ["mass.Ix", "hull.ground.G", "rotor.chord", "controls.collective"])
def test_missing_key_is_named(key):
    tree = _tree()
    node = tree
    parts = key.split(".")
    for p in parts[:-1]:
        node = node[p]
    del node[parts[-1]]
    with pytest.raises(prm.ParameterError, match=key.replace(".", r"\.")):
        prm.from_tree(tree)


@pytest.mark.parametrize(
    "key,value,what",
    [
        ("mass.weight", "heavy", "number"),
        ("mass.weight", -5.0, "non-physical"),
        ("rotor.lift_slope", 12.0, "non-physical"),
        ("hull.ground.R", [[0, 1], [0, 0]], "shape"),
        ("rotor_ground.image_strength", [1.0, float("nan"), 0.0], "finite"),
        ("rotor.blades_per_rotor", 2.5, "non-physical"),
        ("controls.collective", [0.3, 0.1], "min < max"),
        ("hull.ground.A", [[1, 0, 0], [0, 0, 0], [0, 0, 0]], "structural zero"),
    ],
)
def test_bad_values_are_named(key, value, what):
    tree = _tree()
    node = tree
    for p in key.split(".")[:-1]:
        node = node[p]
    node[key.split(".")[-1]]["value"] = value
    with pytest.raises(prm.ParameterError) as exc:
        prm.from_tree(tree)
    assert key in str(exc.value) and what in str(exc.value)


def test_wrong_unit_is_named():
    tree = _tree()
    tree["geometry"]["rotor_diameter"]["unit"] = "ft"
    with pytest.raises(prm.ParameterError, match=r"geometry\.rotor_diameter.*unit"):
        prm.from_tree(tree)


def test_unreadable_and_invalid_files(tmp_path):
    with pytest.raises(prm.ParameterError, match="cannot read"):
        prm.load(str(tmp_path / "nope.yaml"))
    bad = tmp_path / "bad.yaml"
    bad.write_text("geometry: [1, 2\n")
    with pytest.raises(prm.ParameterError, match="not valid YAML"):
        prm.load(str(bad))


def test_overrides_revalidate(params):
    p2 = params.with_overrides({"mass.weight": 700.0})
    assert p2.mass == pytest.approx(700 / 9.80665)
    assert params.mass == pytest.approx(800 / 9.80665)
    with pytest.raises(prm.ParameterError, match="mass.weight"):
        params.with_overrides({"mass.weight": 0.0})
    tree = copy.deepcopy(params.tree)
    assert prm.from_tree(tree).P.tolist() == params.P.tolist()


def test_schema_checks_name_their_range():
    """The public checks carry the phrase of their error; a Field takes its check's phrase,
    reads like the (key, unit, shape, check, what) tuple it is and validates alike."""
    from shroudfan_sim.model import schema as sch

    assert sch.within(0.0, 2.0).what == "in [0, 2]"
    assert sch.open_interval(0.0, 0.6).what == "in (0, 0.6)"
    assert sch.interval(0.0, np.pi, "(]").what == "in (0, pi]"
    assert sch.fraction(1.0) and not sch.fraction(0.0)
    assert sch.interval(0.0, 0.5, "[)")(0.0) and not sch.interval(0.0, 0.5, "[)")(0.5)
    assert sch.integer_at_least(8)(8.0) and not sch.integer_at_least(8)(8.5)
    f = sch.Field("a.b", "m", (2,), sch.positive)
    key, unit, shape, check, what = f
    assert (key, unit, shape, what) == ("a.b", "m", (2,), "> 0") and check is sch.positive
    tree = {"a": {"b": {"value": [1.0, 2.0], "unit": "m", "source": "test"}}}
    assert np.array_equal(sch.validate_leaves(tree, [f])["a.b"], [1.0, 2.0])
    bad = sch.with_values(tree, {"a.b": np.array([1.0, -2.0])})
    assert tree["a"]["b"]["value"] == [1.0, 2.0]  # the original is left alone
    with pytest.raises(sch.ParameterError, match=r"'a\.b': non-physical .* \(must be > 0\)"):
        sch.validate_leaves(bad, [f])
    with pytest.raises(sch.ParameterError, match=r"missing key 'a\.c'"):
        sch.with_values(tree, {"a.c": 1.0})


def test_a_yaml_larger_than_the_bound_is_refused(tmp_path):
    # a well-formed file padded past 1 MB with a comment: refused before it is parsed
    p = tmp_path / "big.yaml"
    p.write_text("mass: {}\n# " + "x" * 2**20 + "\n", encoding="utf-8")
    with pytest.raises(prm.ParameterError) as exc:
        prm.load(str(p))
    assert str(exc.value) == f"vehicle file '{p}': larger than 1 MB"
