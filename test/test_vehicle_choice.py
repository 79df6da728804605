"""The vehicle of a deck landing is selectable wherever one flies: `shroudfan-sim land`,
`campaign` and `ros` take --config (default the paper vehicle, config/vehicle.yaml), both
launch files a vehicle_config argument, and the launcher and launch files give
vehicle_config to every node that builds a Vehicle.  A campaign records the vehicle (its file
and content hash, an overlay's including its base's) in campaign.json and in every row, its
workers fly that vehicle, and a resume with another vehicle is refused in one line."""

import ast
import json
import logging
import os
import shutil

import numpy as np
import pytest
import yaml

from shroudfan_sim.cli import main as cli
from shroudfan_sim.model import params as prm
from shroudfan_sim.model.vehicle import Vehicle
from shroudfan_sim.scenarios import campaign as cmp
from shroudfan_sim.scenarios import landing

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MEASURED = "vehicle_measured.yaml"
# one case that touches down: sea state 3, 5 m/s over the bow
CASE = ["--sea-state", "3", "--wind-over-deck", "5,0", "--seed", "0"]
GRID = ["--sea-states", "3", "--wod-speeds", "5", "--wod-directions", "0", "--seeds", "1"]


def _land(capsys, *extra):
    assert cli.main(["land", *CASE, "--json", *extra]) in (0, 1)
    (rep,) = json.loads(capsys.readouterr().out)
    return rep


def test_land_config_flies_the_selected_vehicle(capsys):
    paper = _land(capsys)
    measured = _land(capsys, "--config", MEASURED)
    assert paper["vehicle"] == "vehicle.yaml" and measured["vehicle"] == MEASURED
    assert paper["figures"]["touchdown"] and measured["figures"]["touchdown"]
    fp, fm = paper["figures"], measured["figures"]
    # the same case, another vehicle: another touchdown
    assert fp["touchdown_time_s"] != fm["touchdown_time_s"]
    assert fp["peak_gear_load_N"] != pytest.approx(fm["peak_gear_load_N"], rel=0.01)
    # the measured vehicle's landing is the one its file flies
    case = landing.LandingCase(sea_state=3, wod_speed=5.0, wod_direction=0.0, seed=0)
    (own,) = landing.fly_batch([case], Vehicle(prm.load(MEASURED)))
    assert own.report["figures"]["touchdown_time_s"] == fm["touchdown_time_s"]


@pytest.mark.parametrize(
    "command",
    [
        ["land", *CASE],
        ["campaign", *GRID, "--out", "{tmp}/out"],
        ["ros", "--scenario", "deck-landing"],
        ["ros"],
    ],
)
def test_a_wrong_config_path_is_one_line_and_exit_2(command, tmp_path, capsys):
    args = [a.replace("{tmp}", str(tmp_path)) for a in command]
    missing = str(tmp_path / "no_such_dir" / "vehicle.yaml")
    assert cli.main([*args, "--config", missing]) == 2
    cap = capsys.readouterr()
    assert cap.out == ""
    lines = cap.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"shroudfan-sim {args[0]}: error:")
    assert missing in lines[0]
    assert not os.path.exists(tmp_path / "out")  # nothing written, no cluster started


# --- campaigns -------------------------------------------------------------------------


def _in_process_client(scheduler, workers):
    """A Dask cluster of one worker thread in this process (as test_campaign's)."""
    from distributed import Client, LocalCluster

    cluster = LocalCluster(
        n_workers=1,
        threads_per_worker=1,
        processes=False,
        dashboard_address=":0",
        silence_logs=logging.ERROR,
    )
    return Client(cluster), cluster


def _grid_spec(**kw):
    """The campaign Spec of GRID (default dispersions and landing configuration)."""
    return cmp.Spec(
        sea_states=(3,),
        wod_speeds=(5.0,),
        wod_directions=(0.0,),
        seeds=1,
        dispersions=cmp.load_dispersions(),
        landing=landing.load_config(),
        **kw,
    )


def _campaign(out, *extra):
    return cli.main(["campaign", *GRID, "--no-progress", "--out", str(out), *extra])


def test_a_campaign_records_and_flies_its_vehicle_and_refuses_another(
    tmp_path, monkeypatch, capsys
):
    monkeypatch.setattr(cmp, "dask_client", _in_process_client)
    paper_out, measured_out = tmp_path / "paper", tmp_path / "measured"
    assert _campaign(paper_out) in (0, 1)
    assert _campaign(measured_out, "--config", MEASURED) in (0, 1)
    capsys.readouterr()
    (rp,) = cmp.read_rows(str(paper_out / cmp.MERGED))
    (rm,) = cmp.read_rows(str(measured_out / cmp.MERGED))
    # the rows and the manifests name the vehicle and its content hash
    assert (rp["vehicle"], rm["vehicle"]) == ("vehicle.yaml", MEASURED)
    assert rp["vehicle_sha256"] == cmp.vehicle_sha256(None)
    assert rm["vehicle_sha256"] == cmp.vehicle_sha256(MEASURED) != rp["vehicle_sha256"]
    for out, r in ((paper_out, rp), (measured_out, rm)):
        m = json.loads((out / cmp.MANIFEST).read_text())
        assert m["vehicle"] == r["vehicle"]
        assert m["inputs"]["vehicle_sha256"] == r["vehicle_sha256"]
    # the worker flew the selected vehicle: the row is that vehicle's landing
    (ld,) = cmp.landings(_grid_spec())
    for r, path in ((rp, None), (rm, MEASURED)):
        (own,) = landing.fly_batch([ld.case], Vehicle(prm.load(path)))
        assert r["touchdown_time_s"] == own.report["figures"]["touchdown_time_s"]
    assert rp["touchdown"] and rm["touchdown"]
    assert rp["touchdown_time_s"] != rm["touchdown_time_s"]
    # a resume with the other vehicle is refused, in one line, the manifest untouched
    manifest = (measured_out / cmp.MANIFEST).read_bytes()
    assert _campaign(measured_out) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "holds a campaign of other inputs" in err[0]
    assert f"vehicle: '{MEASURED}' there, 'vehicle.yaml' now" in err[0]
    assert (measured_out / cmp.MANIFEST).read_bytes() == manifest
    # and with the same vehicle it flies nothing again
    assert _campaign(measured_out, "--config", MEASURED) in (0, 1)
    assert "(0 flown now, 1 already done)" in capsys.readouterr().out


def test_a_worker_builds_the_vehicle_from_the_choice_alone(tmp_path):
    """A worker gets the merged tree (a VehicleChoice through pickle), not a path: the
    vehicle is the file's even where the file is gone."""
    import pickle

    shutil.copy(os.path.join(ROOT, "config", "vehicle.yaml"), tmp_path / "vehicle.yaml")
    shutil.copy(os.path.join(ROOT, "config", MEASURED), tmp_path / MEASURED)
    choice = cmp.vehicle_choice(str(tmp_path / MEASURED))
    for name in ("vehicle.yaml", MEASURED):
        os.unlink(tmp_path / name)
    v = pickle.loads(pickle.dumps(choice)).vehicle()
    assert np.array_equal(v.P, Vehicle(prm.load(MEASURED)).P)
    assert not np.array_equal(v.P, Vehicle().P)


def test_an_overlays_hash_covers_its_base(tmp_path):
    base, overlay = tmp_path / "vehicle.yaml", tmp_path / MEASURED
    shutil.copy(os.path.join(ROOT, "config", "vehicle.yaml"), base)
    shutil.copy(os.path.join(ROOT, "config", MEASURED), overlay)
    # the overlay's base is the copy beside it
    assert cmp.vehicle_sha256(str(overlay)) == cmp.vehicle_sha256(MEASURED)
    assert cmp.vehicle_sha256(str(base)) == cmp.vehicle_sha256(None)
    spec = _grid_spec(vehicle=cmp.vehicle_choice(str(overlay)))
    out = str(tmp_path / "out")
    cmp.prepare(spec, out)
    before = cmp.vehicle_sha256(str(overlay))
    # a value of the base changed, the overlay's file untouched
    tree = yaml.safe_load(base.read_text(encoding="utf-8"))
    tree["mass"]["weight"]["value"] = float(tree["mass"]["weight"]["value"]) + 1.0
    base.write_text(yaml.safe_dump(tree), encoding="utf-8")
    assert cmp.vehicle_sha256(str(overlay)) != before
    changed = cmp.Spec(**{**spec.__dict__, "vehicle": cmp.vehicle_choice(str(overlay))})
    with pytest.raises(cmp.CampaignError, match="another vehicle_sha256"):
        cmp.prepare(changed, out)


# --- the launcher and the launch files -------------------------------------------------


def _takes_vehicle_config():
    """The executables whose node reads vehicle_config (from the node modules' source)."""
    d = os.path.join(ROOT, "shroudfan_sim", "nodes")
    with open(os.path.join(ROOT, "setup.py"), encoding="utf-8") as f:
        setup = f.read()
    out = set()
    for exe in ("sim_node", "trim_node", "autopilot_node", "ship_node", "landing_referee"):
        module = setup.split(f'"{exe} = shroudfan_sim.nodes.')[1].split(":")[0]
        with open(os.path.join(d, f"{module}.py"), encoding="utf-8") as f:
            src = f.read()
        if '"vehicle_config"' in src or "declare_vehicle(node)" in src:
            out.add(exe)
    return out


def test_the_nodes_that_build_a_vehicle_read_vehicle_config():
    assert _takes_vehicle_config() == {
        "sim_node",
        "trim_node",
        "autopilot_node",
        "landing_referee",
    }


def _executable(cmd):
    return cmd[cmd.index("-m") + 1].rsplit(".", 1)[1]


def test_the_launcher_gives_every_node_the_vehicle():
    from shroudfan_sim.nodes import launcher

    takes = _takes_vehicle_config()
    path = prm.vehicle_path(MEASURED)
    cmds = launcher.default_commands(vehicle_config=path)
    assert {_executable(c) for c in cmds} == {"sim_node", "trim_node", "autopilot_node"}
    for c in cmds:
        assert (f"vehicle_config:={path}" in c) == (_executable(c) in takes), c
    # the default: none is given one (each node's default is config/vehicle.yaml)
    assert not any("vehicle_config" in a for c in launcher.default_commands() for a in c)

    # the deck landing: sim_node, autopilot_node and the referee, not ship_node
    from shroudfan_sim.nodes import deck_landing as dl

    case = landing.LandingCase(sea_state=3, wod_speed=5, seed=2)
    _, args, _ = launcher.deck_landing_arguments(
        case, Vehicle(prm.load(path)), vehicle_config=path
    )
    assert set(args) == {"ship_node", "sim_node", "autopilot_node", "landing_referee"}
    for exe, a in args.items():
        assert (f"vehicle_config:={path}" in a) == (exe in takes), exe
    nodes = dl.launch_nodes(case, 0.0, "", "", vehicle_config=path)
    for n in nodes:
        given = {k: v for p in n["parameters"] if isinstance(p, dict) for k, v in p.items()}
        assert (given.get("vehicle_config") == path) == (n["executable"] in takes)
    with pytest.raises(ValueError, match="no_such_vehicle.yaml"):
        dl.launch_nodes(case, vehicle_config="no_such_vehicle.yaml")


def _parse(name):
    with open(os.path.join(ROOT, "launch", name), encoding="utf-8") as f:
        return ast.parse(f.read())


def _declared(tree):
    return {
        c.args[0].value
        for c in ast.walk(tree)
        if isinstance(c, ast.Call)
        and getattr(c.func, "id", "") == "DeclareLaunchArgument"
        and c.args
        and isinstance(c.args[0], ast.Constant)  # (not the start arguments' comprehension)
    }


def test_the_launch_files_take_vehicle_config():
    takes = _takes_vehicle_config()
    sim = _parse("sim.launch.py")
    assert "vehicle_config" in _declared(sim)
    # the nodes are launcher.sim_launch_nodes', given the argument
    (call,) = [
        c
        for c in ast.walk(sim)
        if isinstance(c, ast.Call) and ast.unparse(c.func) == "launcher.sim_launch_nodes"
    ]
    kw = {k.arg: ast.unparse(k.value) for k in call.keywords}
    assert kw["vehicle_config"] == "arg('vehicle_config')"
    from shroudfan_sim.nodes import launcher

    path = prm.vehicle_path(MEASURED)
    seen = set()
    for ship in (False, True):
        for n in launcher.sim_launch_nodes(ship=ship, vehicle_config=path):
            given = {k: v for p in n["parameters"] if isinstance(p, dict) for k, v in p.items()}
            seen.add(n["executable"])
            assert (given.get("vehicle_config") == path) == (n["executable"] in takes)
    assert takes - {"landing_referee"} <= seen
    deck = _parse("deck_landing.launch.py")
    assert "vehicle_config" in _declared(deck)
    (call,) = [
        c
        for c in ast.walk(deck)
        if isinstance(c, ast.Call) and ast.unparse(c.func) == "dl.launch_nodes"
    ]
    kw = {k.arg: ast.unparse(k.value) for k in call.keywords}
    assert kw["vehicle_config"] == "arg('vehicle_config')"


@pytest.mark.ros
def test_the_referee_and_autopilot_read_vehicle_config():
    """deck_landing.declare_vehicle, what autopilot_node and landing_referee declare it with:
    sim_node's description, the file's vehicle, a bad file one line naming it."""
    rclpy = pytest.importorskip("rclpy")
    Parameter = pytest.importorskip("rclpy.parameter").Parameter

    from shroudfan_sim.nodes import deck_landing as dl
    from shroudfan_sim.nodes.sim_parameters import PARAMETERS

    rclpy.init(args=[])
    try:
        for value, ref in ((MEASURED, prm.load(MEASURED)), ("", prm.load())):
            node = rclpy.create_node(
                "vehicle_choice_test",
                parameter_overrides=[Parameter("vehicle_config", value=value)],
            )
            try:
                v = dl.declare_vehicle(node)
                assert np.array_equal(v.P, Vehicle(ref).P)
                d = node.describe_parameter("vehicle_config")
                assert d.description.startswith(PARAMETERS["vehicle_config"].description)
                assert d.read_only
            finally:
                node.destroy_node()
        node = rclpy.create_node(
            "vehicle_choice_test",
            parameter_overrides=[Parameter("vehicle_config", value="no_such_vehicle.yaml")],
        )
        try:
            with pytest.raises(ValueError, match="no_such_vehicle.yaml"):
                dl.declare_vehicle(node)
        finally:
            node.destroy_node()
    finally:
        rclpy.try_shutdown()
