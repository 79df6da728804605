"""``shroudfan-sim ardupilot``: ArduPilot SITL flies the vehicle over its JSON physics interface
(shroudfan_sim/ardupilot; docs/ardupilot.md).  No ROS."""

from __future__ import annotations

import json
import os
import sys

from .args import CliError, check_out_dir, count, finite, load_params


def add_ardupilot(sub):
    p = sub.add_parser(
        "ardupilot",
        help="ArduPilot SITL (arducopter-heli, coaxial dual heli) flies the vehicle over its "
        "JSON interface",
        description="The bridge answers ArduPilot's servo packets with the vehicle's state, one "
        "physics frame per packet (docs/ardupilot.md).",
    )
    s = p.add_subparsers(dest="ardupilot_command", metavar="ACTION")
    s.required = True
    b = s.add_parser(
        "bridge",
        help="serve the JSON physics port for a SITL you start yourself (until Ctrl-C)",
        description="Start SITL yourself: arducopter-heli --model JSON -I N --defaults "
        "config/ardupilot/shroudfan.parm; the bridge answers on UDP 9002 + 10 N.",
    )
    _common(b)
    b.add_argument("--start", choices=("ground", "deck"), default="ground",
                   help="resting on flat ground, or on the ship's deck moving in its seaway")
    b.add_argument("--sea-state", type=count("--sea-state", 0, 8), default=3,
                   help="the ship's sea state with --start deck (0-8, default 3)")
    b.set_defaults(func=_cmd_bridge)
    f = s.add_parser(
        "fly",
        help="start SITL and the bridge, fly the circuit over MAVLink and check it",
        description="Arm in GUIDED, take off to 3 m, hover 20 s, fly 10 m north, LAND; the "
        "figures come from the simulator's states.  Exit code 0 when the circuit passes.",
    )
    _common(f)
    _sitl(f)
    f.add_argument("--out", default=None, metavar="DIR",
                   help="write circuit.json and circuit.csv (the 50 Hz state history)")
    f.set_defaults(func=_cmd_fly)
    d = s.add_parser(
        "deck",
        help="start SITL and the bridge on the moving deck: take off, hold over the spot, land "
        "on it; the landing report of the reference autopilot's landings",
        description="Exit code 0 when the landing report passes (config/landing.yaml).",
    )
    _common(d)
    _sitl(d)
    d.add_argument("--sea-state", type=count("--sea-state", 0, 8), default=3,
                   help="sea state of the ship (0-8, default 3)")
    d.add_argument("--seed", type=count("--seed", 0, 2**31 - 1), default=0,
                   help="seed of the seaway and the sensor noise")
    d.add_argument("--out", default=None, metavar="DIR",
                   help="write deck_landing.json, deck_landing.csv and deck_landing.png")
    d.set_defaults(func=_cmd_deck)


def _common(p):
    p.add_argument("--instance", "-I", type=count("--instance", 0, 200), default=0,
                   help="SITL instance: UDP 9002 + 10 I, MAVLink TCP 5760 + 10 I")
    p.add_argument("--parm", default=None, metavar="PARM",
                   help="ArduPilot parameter file (default config/ardupilot/shroudfan.parm)")
    p.add_argument("--rate", type=finite("--rate", 50.0, 4000.0), default=None,
                   help="physics frames per second of sim time (default: the parameter file's "
                   "SIM_RATE_HZ)")
    p.add_argument("--config", default=None, metavar="YAML", help="vehicle YAML")
    p.add_argument("--json", action="store_true", help="print the result as one JSON document")


def _sitl(p):
    p.add_argument("--sitl", default=None, metavar="PATH",
                   help="arducopter-heli (default $SHROUDFAN_ARDUPILOT_SITL, else arducopter-heli "
                   "on the PATH, else ../shared/ardupilot/arducopter-heli)")
    p.add_argument("--speedup", type=finite("--speedup", 0.1, 1000.0), default=10.0,
                   help="SITL's --speedup: a ceiling, the lockstep pair runs as fast as it can")


def _parm(a):
    from ..ardupilot.parm import default_parm_path, read_parm
    from ..ardupilot.mixing import ControlMap
    from ..model.params import ParameterError

    if a.parm == "":
        raise CliError("--parm: empty path")
    path = a.parm or default_parm_path()
    try:
        parm = read_parm(path)
        ControlMap(parm, load_params(a.config).control_limits)
    except OSError as exc:
        raise CliError(f"--parm '{path}': {exc.strerror}") from None
    except ParameterError as exc:
        raise CliError(f"--parm '{path}': {exc}") from None
    return path, parm


def _binary(a):
    from ..ardupilot.sitl import sitl_binary

    if a.sitl == "":
        raise CliError("--sitl: empty path")
    path = a.sitl or sitl_binary()
    if not os.path.isfile(path) or not os.access(path, os.X_OK):
        raise CliError(f"--sitl '{path}': no executable ArduPilot SITL there (build it: "
                       "docs/ardupilot.md; --sitl PATH, SHROUDFAN_ARDUPILOT_SITL or "
                       "arducopter-heli on the PATH)")
    return path


def _cmd_bridge(a):
    from ..ardupilot import deck as deck_mod
    from ..ardupilot.bridge import BASE_PORT, DEFAULT_RATE, Bridge
    from ..ardupilot.flight import flat_ground_core
    from ..model.vehicle import Vehicle

    _, parm = _parm(a)
    veh = Vehicle(load_params(a.config))
    make = (flat_ground_core(veh) if a.start == "ground"
            else deck_mod.DeckFlight(veh, sea_state=a.sea_state).make_core)
    br = Bridge(make, parm=parm, rate=a.rate or parm.get("SIM_RATE_HZ", DEFAULT_RATE))
    port = BASE_PORT + 10 * a.instance
    print(f"ardupilot bridge: answering ArduPilot's servo packets on UDP {port}", flush=True)
    try:
        br.serve(port)
    except KeyboardInterrupt:
        pass
    counters = vars(br.lock.counters)
    print(json.dumps(counters) if a.json else
          " ".join(f"{k}={v}" for k, v in counters.items()))
    return 0


def _write(out, name, res, hist, columns):
    import numpy as np

    os.makedirs(out, exist_ok=True)
    from ..io.files import atomic_write_text
    from ..io.jsonable import jsonable

    atomic_write_text(os.path.join(out, name + ".json"),
                      json.dumps(jsonable(res), indent=1, default=float) + "\n")
    header = ",".join(columns)
    np.savetxt(os.path.join(out, name + ".csv"), hist, delimiter=",", header=header,
               comments="", fmt="%.6g")


def _print(a, res, lines):
    if a.json:
        from ..io.jsonable import jsonable

        print(json.dumps(jsonable(res), indent=1, default=float))
    else:
        for line in lines:
            print(line)


def _run(a, fly, **kw):
    """Check the inputs (one-line errors), then fly: the result, or None when the flight
    could not go on (said on stderr)."""
    from ..ardupilot.flight import FlightError
    from ..model.vehicle import Vehicle

    path, _ = _parm(a)
    out = check_out_dir("--out", a.out) if a.out is not None else None
    binary = _binary(a)
    veh = Vehicle(load_params(a.config))
    say = None if a.json else (lambda text: print(text, file=sys.stderr, flush=True))
    try:
        res = fly(instance=a.instance, speedup=a.speedup, parm_path=path, binary=binary,
                  vehicle=veh, progress=say, rate=a.rate, **kw)
    except FlightError as exc:
        print(f"shroudfan-sim ardupilot {a.ardupilot_command}: the flight failed: {exc}",
              file=sys.stderr)
        return None, out
    return res, out


def _cmd_fly(a):
    from ..ardupilot import flight
    from ..ardupilot.bridge import Bridge

    res, out = _run(a, flight.circuit)
    if res is None:
        return 1
    hist = res.pop("history")
    if out is not None:
        _write(out, "circuit", res, hist, Bridge.HISTORY_COLUMNS)
    f = res["frames"]
    _print(a, res, [
        f"circuit {'PASSED' if res['passed'] else 'FAILED'}: hover {res['hover_duration_s']:.1f} s"
        f" at {res['hover_mean_height_m']:.2f} m, max error {res['hover_max_error_m']:.3f} m "
        f"(rms {res['hover_rms_error_m']:.3f}); landed {res['landing_position_error_m']:.2f} m "
        f"from the waypoint, touchdown sink {res['touchdown_sink_rate_mps']:.2f} m/s",
        f"frames {f['stepped']} stepped, {f['lost']} lost, {f['repeated']} repeated; "
        f"{res['sim_s']:.1f} s of sim time in {res['wall_s']:.1f} s wall",
    ])
    return 0 if res["passed"] else 1


def _cmd_deck(a):
    from ..ardupilot import deck as deck_mod
    from ..scenarios.landing import report_text

    res, out = _run(a, deck_mod.deck_landing, sea_state=a.sea_state, seed=a.seed)
    if res is None:
        return 1
    hist = res.pop("history")
    if out is not None:
        _write(out, "deck_landing", res, hist, deck_mod.DECK_COLUMNS)
        deck_mod.plot(hist, res, os.path.join(out, "deck_landing.png"))
    _print(a, res, [report_text(res["report"])])
    return 0 if res["report"]["passed"] else 1
