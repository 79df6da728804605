"""``shroudfan-sim``: the paper's analyses from the command line, without ROS."""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
import tempfile

from ..io.jsonable import jsonable
from ..model.params import ParameterError
from ..model.slots import CONTROL_NAMES


MAX_SWEEP_POINTS = 10000  # speeds x heights of one sweep (each is a trim and a linearisation)
MAX_CONFIG_BYTES = 16 * 2**20


class CliError(Exception):
    """A user error: one line on stderr and exit code 2, nothing written."""


# --- files: checked before any computation, written atomically ---------------------------


def _probe_dir(d):
    """None if a file can be created in the existing directory d, else why not (a real
    attempt: permissions, read-only mounts, /proc and root all answer it truthfully)."""
    try:
        fd, tmp = tempfile.mkstemp(dir=d, prefix=".shroudfan-probe-")
    except OSError as exc:
        return exc.strerror or str(exc)
    os.close(fd)
    os.unlink(tmp)
    return None


def _require_writable(flag, path, d, what="cannot write in"):
    """A CliError naming the flag and path unless a file can be created in directory d."""
    why = _probe_dir(d)
    if why:
        raise CliError(f"{flag} '{path}': {what} '{d}': {why}")


def _existing_ancestor(path):
    d = path
    while not os.path.lexists(d):
        parent = os.path.dirname(d)
        if parent == d:
            break
        d = parent
    return d


def _check_out_file(flag, path):
    """The real path an output file will be renamed to; CliError if it cannot be written."""
    if not path:
        raise CliError(f"{flag}: empty path")
    real = os.path.realpath(path)
    if os.path.isdir(real):
        raise CliError(f"{flag} '{path}': is a directory")
    if os.path.lexists(real) and not os.path.isfile(real):
        raise CliError(f"{flag} '{path}': exists and is not a regular file")
    d = os.path.dirname(real)
    if not os.path.isdir(d):
        raise CliError(
            f"{flag} '{path}': directory '{os.path.dirname(path) or '.'}' does not exist"
        )
    _require_writable(flag, path, d)
    return real


def _check_out_dir(flag, path):
    """The real path of an output directory (created when the results are written)."""
    if not path:
        raise CliError(f"{flag}: empty path")
    real = os.path.realpath(path)
    d = real if os.path.lexists(real) else _existing_ancestor(real)
    if not os.path.isdir(d):
        raise CliError(f"{flag} '{path}': '{d}' is not a directory")
    _require_writable(flag, path, d)
    return real


def _check_new_dir(flag, path):
    """A directory that must not exist yet (a bag): its parent must be writable."""
    if not path:
        raise CliError(f"{flag}: empty path")
    if os.path.lexists(path):
        raise CliError(f"{flag} '{path}': already exists (a bag is written to a new directory)")
    parent = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(parent):
        raise CliError(f"{flag} '{path}': directory '{parent}' does not exist")
    _require_writable(flag, path, parent, "cannot create it in")


class _Staged:
    """Outputs written under temporary names next to their destinations and renamed into
    place together by commit(); on any failure (or without commit) they are removed, so a
    command leaves either all of its outputs or none (and never a half-written file)."""

    def __init__(self):
        self.files, self.dirs = [], []

    def file(self, dest):
        d, base = os.path.split(dest)
        fd, tmp = tempfile.mkstemp(
            dir=d, prefix=f".{base}.", suffix=".tmp" + os.path.splitext(base)[1]
        )
        os.close(fd)
        self.files.append((tmp, dest))
        return tmp

    def directory(self, dest):
        base = dest if os.path.isdir(dest) else _existing_ancestor(dest)
        tmp = tempfile.mkdtemp(dir=base, prefix=".shroudfan-tmp-")
        self.dirs.append((tmp, dest))
        return tmp

    def commit(self):
        umask = os.umask(0)
        os.umask(umask)
        for tmp, dest in self.files:
            os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600
            os.replace(tmp, dest)
        for tmp, dest in self.dirs:
            self._move_tree(tmp, dest)
        self.files, self.dirs = [], []

    @staticmethod
    def _move_tree(src, dest):
        os.makedirs(dest, exist_ok=True)
        for name in os.listdir(src):
            s, t = os.path.join(src, name), os.path.join(dest, name)
            if os.path.isdir(s) and not os.path.islink(s):
                _Staged._move_tree(s, t)
            else:
                os.replace(s, t)
        os.rmdir(src)

    def abort(self):
        import shutil

        for tmp, _ in self.files:
            try:
                os.unlink(tmp)
            except OSError:
                pass
        for tmp, _ in self.dirs:
            shutil.rmtree(tmp, ignore_errors=True)
        self.files, self.dirs = [], []

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.abort()
        return False


def _check_config(path):
    """A vehicle YAML given on the command line: a regular UTF-8 file of sane size."""
    if path is None or not os.path.exists(path) or os.path.isdir(path):
        return  # params.load names those
    if not os.path.isfile(path):
        raise CliError(f"vehicle file '{path}': not a regular file")
    try:
        with open(path, "rb") as f:
            raw = f.read(MAX_CONFIG_BYTES + 1)
    except OSError as exc:
        raise CliError(f"cannot read vehicle file '{path}': {exc.strerror}") from None
    if len(raw) > MAX_CONFIG_BYTES:
        raise CliError(f"vehicle file '{path}': larger than {MAX_CONFIG_BYTES // 2**20} MB")
    try:
        raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise CliError(
            f"vehicle file '{path}': not UTF-8 text (byte 0x{raw[exc.start]:02x} on line {line})"
        ) from None


def _load_params(path):
    from ..model import params as prm

    _check_config(path)
    try:
        return prm.load(path)
    except ParameterError:
        raise
    except (ValueError, TypeError, KeyError, AttributeError, IndexError) as exc:
        raise CliError(
            f"vehicle file '{path}': not a valid vehicle file ({type(exc).__name__}: {exc})"
        ) from None


def _finite(name, lo=-math.inf, hi=math.inf, lo_open=False):
    def parse(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got '{text}'") from None
        if not math.isfinite(v) or v < lo or v > hi or (lo_open and v <= lo):
            rng = f"({lo}, {hi}]" if lo_open else f"[{lo}, {hi}]"
            raise argparse.ArgumentTypeError(f"{name} must be finite and in {rng}, got {text}")
        return v

    return parse


def _deg(name, limit):
    return _finite(name, -limit, limit)


def _add_loads(sub):
    p = sub.add_parser(
        "loads",
        help="evaluate hull and rotor loads at one condition",
        description="Hull and rotor loads (paper body axes: x forward, y right, z down) "
        "at one aerodynamic condition, in or out of ground effect.",
    )
    p.add_argument(
        "--speed", type=_finite("--speed", 0.0, 60.0), default=0.0, help="airspeed V, m/s"
    )
    p.add_argument(
        "--alpha-deg",
        type=_deg("--alpha-deg", 90.0),
        default=0.0,
        help="aerodynamic angle alpha (sin alpha = w/V), deg",
    )
    p.add_argument(
        "--beta-x-deg",
        type=_deg("--beta-x-deg", 180.0),
        default=0.0,
        help="aerodynamic angle beta_x (tan beta_x = v/u), deg",
    )
    p.add_argument(
        "--h-over-r",
        type=_finite("--h-over-r", 0.0, 1e6, lo_open=True),
        default=None,
        help="height of the c.g. over the rotor radius; omit for out of ground effect",
    )
    p.add_argument("--roll-deg", type=_deg("--roll-deg", 180.0), default=0.0)
    p.add_argument("--pitch-deg", type=_deg("--pitch-deg", 90.0), default=0.0)
    p.add_argument(
        "--ground-inclination-deg",
        type=_deg("--ground-inclination-deg", 60.0),
        default=0.0,
        help="ground rotated by epsilon about the inertial x axis, deg",
    )
    p.add_argument(
        "--sink-rate",
        type=_finite("--sink-rate", -30.0, 30.0),
        default=None,
        help="rate at which the height decreases, m/s (positive down); default: fixed ground",
    )
    p.add_argument(
        "--collective-deg",
        type=_deg("--collective-deg", 45.0),
        default=None,
        help="collective delta_C at 0.75 R, deg (default: the hover trim collective)",
    )
    p.add_argument("--long-cyclic-deg", type=_deg("--long-cyclic-deg", 30.0), default=0.0)
    p.add_argument("--lat-cyclic-deg", type=_deg("--lat-cyclic-deg", 30.0), default=0.0)
    p.add_argument("--diff-collective-deg", type=_deg("--diff-collective-deg", 30.0), default=0.0)
    p.add_argument(
        "--no-shroud", action="store_true", help="the same rotors without the shroud (free rotors)"
    )
    p.add_argument(
        "--config", default=None, help="vehicle YAML (default: the packaged config/vehicle.yaml)"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_loads)


def _cmd_loads(a):
    from ..model import trim
    from ..model.vehicle import Vehicle, condition

    params = _load_params(a.config)
    veh = Vehicle(params, shrouded=not a.no_shroud)
    r = math.radians
    if a.collective_deg is None:
        ht = trim.hover(Vehicle(params), None)
        collective = ht.collective if ht.converged else 0.2
    else:
        collective = r(a.collective_deg)
    controls = [r(a.lat_cyclic_deg), r(a.long_cyclic_deg), collective, r(a.diff_collective_deg)]
    x, E = condition(
        speed=a.speed,
        alpha=r(a.alpha_deg),
        beta_x=r(a.beta_x_deg),
        roll=r(a.roll_deg),
        pitch=r(a.pitch_deg),
        h_over_r=a.h_over_r,
        epsilon=r(a.ground_inclination_deg),
        sink_rate=a.sink_rate,
        R=params.R,
    )
    d = veh.loads(x, controls, E)
    d["controls_rad"] = dict(zip(CONTROL_NAMES, controls))
    d["shrouded"] = not a.no_shroud
    d["out_of_ground_effect"] = not math.isfinite(d["h_over_r"])
    if a.json:
        print(json.dumps(jsonable(d)))
        return 0
    h = d["hull"]
    ro = d["rotors"]
    hr = (
        "out of ground effect"
        if not math.isfinite(d["h_over_r"])
        else f"h/R = {d['h_over_r']:.3f}, tau = {d['tau']:.4f}"
    )
    print(
        f"condition: V = {d['airspeed_mps']:.2f} m/s, alpha = "
        f"{math.degrees(d['alpha_rad']):.2f} deg, "
        f"beta_x = {math.degrees(d['beta_x_rad']):.2f} deg, {hr}, k = {d['k']:.4f}"
    )
    print("controls (rad): " + ", ".join(f"{k} {v:.4f}" for k, v in d["controls_rad"].items()))
    print("hull coefficients: " + ", ".join(f"{k} {v:+.5f}" for k, v in h["coefficients"].items()))
    print(
        f"hull force  [X Y Z] N   : {_vec(h['force_N'])}    moment [L M N] N m: "
        f"{_vec(h['moment_Nm'])}"
    )
    print(
        f"rotors: CT {ro['CT']:.6f}  CQ {ro['CQ']:.7f}  lambda_i {ro['lambda_i']:.5f}  w_i "
        f"{ro['w_i_mps']:.3f} m/s  "
        f"thrust {ro['thrust_N']:.1f} N  torque {ro['torque_Nm']:.2f} N m  power "
        f"{ro['power_W'] / 1000:.3f} kW"
    )
    print(
        f"rotor force [X Y Z] N   : {_vec(ro['force_N'])}    moment [L M N] N m: "
        f"{_vec(ro['moment_Nm'])}"
    )
    print(f"flags: {', '.join(d['flags']) or 'none'}")
    return 0


def _vec(v):
    return "[" + " ".join(f"{x:+10.3f}" for x in v) + "]"


def _hr_arg(text):
    t = text.strip().lower()
    if t in ("inf", "oge", "none"):
        return None
    v = _finite("--h-over-r", 0.0, 1e6, lo_open=True)(text)
    return v


def _speed_list(text):
    """'0:35:1' (inclusive), or a comma list '0,5,10'; at most MAX_SWEEP_POINTS speeds, counted
    before any list is built."""
    form = f"--speeds must be START:STOP[:STEP] or a comma list, got '{text[:60]}'"
    try:
        if ":" in text:
            parts = text.split(":")
            if len(parts) > 3:
                raise ValueError
            a, b, *c = (float(x) for x in parts)
            step = c[0] if c else 1.0
        else:
            vals = [float(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(form) from None
    if ":" in text:
        for name, v in (("START", a), ("STOP", b)):
            if not (math.isfinite(v) and 0.0 <= v <= 60.0):
                raise argparse.ArgumentTypeError(
                    f"speeds must be in [0, 60] m/s, got {name} = {v:g}"
                )
        if not (math.isfinite(step) and step > 0):
            raise argparse.ArgumentTypeError(
                f"--speeds: STEP must be a finite number > 0, got {step:g}"
            )
        if b < a:
            raise argparse.ArgumentTypeError(
                f"--speeds: STOP ({b:g}) is below START ({a:g}): no speed to sweep"
            )
        n = math.floor((b - a) / step + 0.5) + 1
        if n > MAX_SWEEP_POINTS:
            raise argparse.ArgumentTypeError(
                f"--speeds '{text}' gives {n:.3g} speeds; at most {MAX_SWEEP_POINTS} "
                f"(use a larger STEP)"
            )
        vals = [a + i * step for i in range(n)]
    elif len(vals) > MAX_SWEEP_POINTS:
        raise argparse.ArgumentTypeError(
            f"--speeds: {len(vals)} speeds; at most {MAX_SWEEP_POINTS}"
        )
    for v in vals:
        if not (math.isfinite(v) and 0.0 <= v <= 60.0):
            raise argparse.ArgumentTypeError(f"speeds must be in [0, 60] m/s, got {v:g}")
    return [float(v) for v in vals]


def _hr_list(text):
    items = text.split(",")
    if len(items) > MAX_SWEEP_POINTS:
        raise argparse.ArgumentTypeError(
            f"--h-over-r: {len(items)} heights; at most {MAX_SWEEP_POINTS}"
        )
    vals = [_hr_arg(x) for x in items]
    keys = ["inf" if v is None else f"{v:g}" for v in vals]
    for i, k in enumerate(keys):
        if k in keys[:i]:
            raise argparse.ArgumentTypeError(f"--h-over-r: height {k} given twice")
    return vals


def _add_trim_args(p, single=True):
    if single:
        p.add_argument(
            "--speed",
            type=_finite("--speed", 0.0, 60.0),
            required=True,
            help="airspeed V, m/s (0-60)",
        )
        p.add_argument(
            "--h-over-r",
            type=_hr_arg,
            default=None,
            help="height over rotor radius (omit or 'inf': out of ground effect)",
        )
    p.add_argument(
        "--ground-inclination-deg", type=_deg("--ground-inclination-deg", 45.0), default=0.0
    )
    p.add_argument(
        "--flight-path-deg", type=_deg("--flight-path-deg", 30.0), default=0.0, help="climb > 0"
    )
    p.add_argument("--config", default=None, help="vehicle YAML")
    p.add_argument("--json", action="store_true")


def _add_trim(sub):
    p = sub.add_parser(
        "trim",
        help="trim of straight flight",
        description="Trim of straight flight in or out of ground effect.",
    )
    _add_trim_args(p)
    p.set_defaults(func=_cmd_trim)
    p = sub.add_parser("modes", help="linearisation and named modes at a trim")
    _add_trim_args(p)
    p.set_defaults(func=_cmd_modes)
    p = sub.add_parser("sweep", help="trims and root locus along a speed sweep (Figs. 11-13)")
    p.add_argument(
        "--speeds",
        type=_speed_list,
        default=_speed_list("0:35:1"),
        help="START:STOP[:STEP] m/s (inclusive) or a list",
    )
    p.add_argument(
        "--h-over-r",
        type=_hr_list,
        default=[1.0, 2.0, 3.0, None],
        help="comma list, 'inf' for out of ground effect",
    )
    _add_trim_args(p, single=False)
    p.add_argument("--plot-trim", default=None, metavar="FILE.png", help="draw the Fig. 11 panels")
    p.add_argument(
        "--plot-root-locus", default=None, metavar="FILE.png", help="draw the Fig. 13 root loci"
    )
    p.set_defaults(func=_cmd_sweep)


def _condition(a, speed=None, hr="unset"):
    from ..model.trim import TrimCondition

    return TrimCondition(
        speed=a.speed if speed is None else speed,
        h_over_r=(a.h_over_r if hr == "unset" else hr),
        epsilon=math.radians(a.ground_inclination_deg),
        gamma=math.radians(a.flight_path_deg),
    )


def _vehicle(a):
    from ..model.vehicle import Vehicle

    return Vehicle(_load_params(a.config))


def _print_trim(d):
    c = d["controls"]
    print(
        f"trim V = {d['condition']['speed']:.2f} m/s, h/R = {d['condition']['h_over_r']}, "
        f"epsilon = {math.degrees(d['condition']['epsilon']):.1f} deg, gamma = "
        f"{math.degrees(d['condition']['gamma']):.1f} deg"
    )
    print(f"  converged: {d['converged']}" + (f"  ({d['reason']})" if d["reason"] else ""))
    print("  controls (rad): " + ", ".join(f"{k} {v:+.4f}" for k, v in c.items()))
    print(
        f"  attitude (deg): roll {math.degrees(d['attitude']['roll']):+.2f}, pitch "
        f"{math.degrees(d['attitude']['pitch']):+.2f}"
    )
    print(
        f"  power {d['power_W'] / 1000:.2f} kW (available {d['power_available_W'] / 1000:.2f} "
        f"kW), k {d['k']:.3f}, "
        f"lambda_i {d['lambda_i']:.4f}"
    )
    print(
        f"  hull CL {d['hull']['CL']:.4f}, CD {d['hull']['CD']:.4f}, pitching moment "
        f"{d['hull']['pitch_moment_Nm']:.1f} N m; "
        f"residual {d['residual']:.1e}"
    )


def _cmd_trim(a):
    from ..model.trim import trim

    d = trim(_vehicle(a), _condition(a)).to_dict()
    if a.json:
        print(json.dumps(jsonable(d)))
    else:
        _print_trim(d)
    return 0 if d["converged"] else 1


def _cmd_modes(a):
    from ..model import stability
    from ..model.trim import trim

    veh = _vehicle(a)
    tr = trim(veh, _condition(a))
    d = {"trim": tr.to_dict(), **stability.modes_dict(veh, tr)}
    if a.json:
        print(json.dumps(jsonable(d)))
    else:
        _print_trim(d["trim"])
        for m in d["modes"]:
            re, im = m["eigenvalue"]
            print(
                f"  {m['name']:8s} {re:+8.4f} {im:+8.4f}j  "
                f"{'stable' if m['stable'] else 'UNSTABLE'}"
            )
    return 0 if tr.converged else 1


def _cmd_sweep(a):
    import time

    from ..model import stability
    from ..model.trim import sweep

    if len(a.speeds) * len(a.h_over_r) > MAX_SWEEP_POINTS:
        raise CliError(
            f"{len(a.speeds)} speeds x {len(a.h_over_r)} heights: at most {MAX_SWEEP_POINTS} "
            "trims a sweep"
        )
    plot_trim = _check_out_file("--plot-trim", a.plot_trim) if a.plot_trim else None
    plot_rl = (
        _check_out_file("--plot-root-locus", a.plot_root_locus) if a.plot_root_locus else None
    )
    if plot_trim and plot_trim == plot_rl:
        raise CliError("--plot-trim and --plot-root-locus name the same file")
    veh = _vehicle(a)
    t0 = time.perf_counter()
    out = {"speeds": a.speeds, "h_over_r": a.h_over_r, "trims": {}, "root_locus": {}}
    results = {}
    for hr in a.h_over_r:
        key = "inf" if hr is None else f"{hr:g}"
        trims = sweep(
            veh,
            a.speeds,
            h_over_r=hr,
            epsilon=math.radians(a.ground_inclination_deg),
            gamma=math.radians(a.flight_path_deg),
        )
        rl = stability.root_locus(veh, trims)
        results[key] = (trims, rl)
        out["trims"][key] = [t.to_dict() for t in trims]
        out["root_locus"][key] = {
            "analysed_states": rl["kept"],
            "branches": [
                {
                    "eigenvalues": [
                        None if v is None else [v.real, v.imag] for v in b["eigenvalues"]
                    ],
                    "names": b["names"],
                }
                for b in rl["branches"]
            ],
        }
    out["elapsed_s"] = time.perf_counter() - t0
    if plot_trim or plot_rl:
        from ..analysis import plots

        with _Staged() as st:
            if plot_trim:
                plots.trim_figure(
                    a.speeds, {k: v[0] for k, v in results.items()}, st.file(plot_trim)
                )
            if plot_rl:
                plots.root_locus_figure({k: v[1] for k, v in results.items()}, st.file(plot_rl))
            st.commit()
    if a.json:
        print(json.dumps(jsonable(out)))
    else:
        for key, (trims, _) in results.items():
            ok = [t.condition.speed for t in trims if t.converged]
            rng = f"{min(ok):g}-{max(ok):g} m/s" if ok else "none"
            print(f"h/R = {key}: {len(ok)}/{len(trims)} trims feasible ({rng})")
            for t in trims:
                if not t.converged:
                    print(f"   V = {t.condition.speed:g}: {t.reason}")
                    break
        print(
            f"sweep of {len(a.speeds)} speeds x {len(a.h_over_r)} heights in "
            f"{out['elapsed_s']:.2f} s"
        )
    return 0


def _add_demo(sub):
    p = sub.add_parser(
        "demo", help="fly the default scenario with the reference autopilot (no ROS)"
    )
    p.add_argument(
        "--real-time-factor",
        type=_finite("--real-time-factor", 0.0, 1000.0),
        default=4.0,
        help="1 = wall clock, 0 = as fast as possible (default 4)",
    )
    p.add_argument(
        "--duration",
        type=_finite("--duration", 1.0, 3600.0),
        default=40.0,
        help="s of sim time (default 40: the whole scenario)",
    )
    p.add_argument("--config", default=None)
    p.set_defaults(func=_cmd_demo)


def _cmd_demo(a):
    from ..scenarios import demo

    return demo.run(
        _load_params(a.config), duration=a.duration, real_time_factor=a.real_time_factor
    )


def _add_ros(sub):
    p = sub.add_parser(
        "ros",
        help="start sim_node, trim_node and the example autopilot (pip-only launcher)",
        description="Starts the nodes as processes (what launch/sim.launch.py does in a ROS "
        "install) and prints a status line from the simulator's topics.",
    )
    p.add_argument(
        "--duration",
        type=_finite("--duration", 1.0, 86400.0),
        default=None,
        help="s of sim time (the run ends when odom's stamp has advanced that far; default "
        "42: the whole demo course, or the deck landing's scenario.duration)",
    )
    p.add_argument(
        "--real-time-factor", type=_finite("--real-time-factor", 0.0, 100.0), default=1.0
    )
    p.add_argument("--no-autopilot", action="store_true")
    p.add_argument(
        "--record-bag",
        default="",
        metavar="DIR",
        help="record a rosbag2 of the simulator's topics",
    )
    p.add_argument(
        "--scenario",
        choices=("default", "deck-landing"),
        default="default",
        help="default: the demo course; deck-landing: ship_node + sim_node + the autopilot's "
        "deck landing, with its landing report (exit code 1 when it fails its limits)",
    )
    _add_landing_case(p, "deck landing: ")
    p.add_argument("--out", default=None, metavar="DIR", help="deck landing: report and plot")
    p.set_defaults(func=_cmd_ros)
    p = sub.add_parser(
        "record", help="record the simulator's topics to a rosbag2 (rosbags writer)"
    )
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument(
        "--duration", type=_finite("--duration", 0.1, 86400.0), default=10.0, help="s of wall time"
    )
    p.add_argument("--storage", choices=("sqlite3", "mcap"), default="sqlite3")
    p.add_argument("--namespace", default="", help="namespace of sim_node's topics")
    p.set_defaults(func=_cmd_record)
    p = sub.add_parser("trim-request", help="ask a running trim_node for a trim (client helper)")
    _add_trim_args(p)
    p.add_argument("--modes", action="store_true")
    p.set_defaults(func=_cmd_trim_request)


def _cmd_ros(a):
    from ..nodes import launcher

    if a.record_bag:
        _check_new_dir("--record-bag", a.record_bag)
    if a.scenario == "deck-landing":
        from ..scenarios.landing import LandingCase

        out = _check_out_dir("--out", a.out) if a.out else None
        spd, dr = a.wind_over_deck
        case = LandingCase(sea_state=a.sea_state, wod_speed=spd, wod_direction=dr, seed=a.seed)
        return launcher.run_deck_landing(
            case,
            real_time_factor=a.real_time_factor,
            record_bag=a.record_bag,
            out_dir=out,
            duration=a.duration,
        )
    return launcher.run(
        duration=42.0 if a.duration is None else a.duration,
        real_time_factor=a.real_time_factor,
        autopilot=not a.no_autopilot,
        record_bag=a.record_bag,
    )


def _cmd_record(a):
    from ..nodes import record

    _check_new_dir("--out", a.out)
    n = record.record(a.out, a.duration, storage=a.storage, namespace=a.namespace)
    print(f"recorded {n} messages to {a.out}")
    return 0


def _cmd_trim_request(a):
    import rclpy

    from ..nodes.trim_client import request_trim

    rclpy.init()
    node = rclpy.create_node("trim_request_cli")
    try:
        d = request_trim(
            node,
            a.speed,
            a.h_over_r,
            math.radians(a.ground_inclination_deg),
            math.radians(a.flight_path_deg),
            with_modes=a.modes,
        )
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    print(json.dumps(d) if a.json else json.dumps(d, indent=1))
    return 0 if d.get("converged") else 1


def _add_identify(sub):
    p = sub.add_parser(
        "identify", help="fit the hull's free parameters to a table of coefficients (Eq. 10)"
    )
    p.add_argument("table", metavar="DATA.csv")
    p.add_argument(
        "--out", required=True, metavar="FITTED.yaml", help="override file for config/vehicle.yaml"
    )
    p.add_argument("--report", default=None, metavar="REPORT.md")
    p.add_argument("--plot-dir", default=None, metavar="DIR", help="model vs data plots")
    p.add_argument("--config", default=None, help="prior vehicle YAML")
    p.set_defaults(func=_cmd_identify)
    p = sub.add_parser("validate", help="model versus the reference models (tables and plots)")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--config", default=None)
    p.add_argument("--no-plots", action="store_true")
    p.set_defaults(func=_cmd_validate)


def _cmd_identify(a):
    import yaml

    from ..analysis import identify as idf

    # every output checked before reading or fitting anything (a fit can take minutes)
    out = _check_out_file("--out", a.out)
    report = _check_out_file("--report", a.report) if a.report else None
    plot_dir = _check_out_dir("--plot-dir", a.plot_dir) if a.plot_dir else None
    src = os.path.realpath(a.table)
    for flag, path in (("--out", out), ("--report", report)):
        if path == src:
            raise CliError(f"{flag} '{a.table}' is the input table")
    if report and report == out:
        raise CliError("--out and --report name the same file")
    params = _load_params(a.config)

    def progress(msg):
        print(f"identify: {msg}", file=sys.stderr, flush=True)

    try:
        table = idf.read_table(a.table)
        progress(
            f"{len(table.cond)} rows ({int(table.ground.sum())} in ground effect), "
            f"coefficients {', '.join(table.data)}"
        )
        fit = idf.identify(table, params, progress=progress)
    except idf.TableError as exc:
        print(f"shroudfan-sim identify: error: {exc}; nothing written", file=sys.stderr)
        return 2
    name = os.path.basename(a.table)
    tree = idf.override_tree(fit, name)
    rep = idf.report_markdown(fit, name)
    with _Staged() as st:
        with open(st.file(out), "w", encoding="utf-8") as f:
            f.write(f"# shroudfan_sim parameters identified from {name}\n")
            f.write("# use: shroudfan_sim.model.params.load(vehicle_yaml, override=this_file)\n")
            yaml.safe_dump(tree, f, sort_keys=False, width=200)
        if report:
            with open(st.file(report), "w", encoding="utf-8") as f:
                f.write(rep)
        if plot_dir:
            from ..analysis import plots

            plots.identification_figure(table, fit, st.directory(plot_dir))
        st.commit()
    print(rep)
    return 0


def _cmd_validate(a):
    from ..analysis import validate
    from ..model.vehicle import Vehicle

    out = _check_out_dir("--out", a.out)
    veh = Vehicle(_load_params(a.config))
    with _Staged() as st:
        validate.run(st.directory(out), veh, plots=not a.no_plots)
        st.commit()
    with open(os.path.join(out, "validation.md"), encoding="utf-8") as f:
        print(f.read())
    return 0


def _add_conformance(sub):
    p = sub.add_parser(
        "conformance",
        help="every stated result of the paper evaluated on the model (holds / departs)",
    )
    p.add_argument("--json", action="store_true", help="print the report as one JSON document")
    p.add_argument(
        "--out", default=None, metavar="DIR", help="write conformance.md, .json and plots there"
    )
    p.add_argument("--config", default=None, help="vehicle YAML (default config/vehicle.yaml)")
    p.add_argument(
        "--baseline",
        default=None,
        metavar="JSON",
        help="an earlier conformance.json: its verdicts and numbers shown beside the new ones",
    )
    p.add_argument("--no-plots", action="store_true")
    p.set_defaults(func=_cmd_conformance)


def _cmd_conformance(a):
    from ..analysis import conformance as conf

    out = _check_out_dir("--out", a.out) if a.out else None
    baseline = None
    if a.baseline:
        try:
            with open(a.baseline, encoding="utf-8") as f:
                baseline = json.load(f)
            if not isinstance(baseline, dict) or not isinstance(baseline.get("entries"), list):
                raise ValueError("no 'entries' list")
        except OSError as exc:
            raise CliError(f"--baseline '{a.baseline}': {exc.strerror}") from None
        except ValueError as exc:
            raise CliError(f"--baseline '{a.baseline}': not a conformance JSON ({exc})") from None
    params = _load_params(a.config)
    entries, ctx = conf.run(params)
    doc = conf.to_json(entries)
    if out:
        with _Staged() as st:
            d = st.directory(out)
            with open(os.path.join(d, "conformance.json"), "w", encoding="utf-8") as f:
                json.dump(jsonable(doc), f, indent=1)
            with open(os.path.join(d, "conformance.md"), "w", encoding="utf-8") as f:
                f.write(conf.markdown(entries, baseline))
            if not a.no_plots:
                conf.plots(ctx, d)
            st.commit()
    if a.json:
        print(json.dumps(jsonable(doc)))
    else:
        for e in entries:
            print(f"{e.verdict:8s} {e.id:34s} {e.reason}")
        s = doc["summary"]
        print(f"{s['hold']} of {s['statements']} statements hold")
    return 0


def _axis(name, lo, hi, integer=False):
    def parse(text):
        from ..scenarios.campaign import parse_values

        try:
            return parse_values(text, name, lo, hi, integer=integer)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    return parse


def _count(name, lo, hi):
    def parse(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer, got '{text}'") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{name} must be in [{lo}, {hi}], got {v}")
        return v

    return parse


def _add_campaign(sub):
    p = sub.add_parser(
        "campaign",
        help="fly a grid of deck landings (sea states x wind over the deck x seeds) on Dask",
        description="Each chunk of landings is one batch (landing.fly_batch) on a Dask worker: "
        "an embedded local cluster, or the cluster at --scheduler.  Rows are written chunk by "
        "chunk to OUT/parts; a rerun with the same --out and inputs flies only the missing "
        "chunks; OUT/landings.parquet is the merged table.",
    )
    p.add_argument(
        "--sea-states", type=_axis("--sea-states", 0, 9, integer=True), default=[3, 4, 5]
    )
    p.add_argument(
        "--wod-speeds",
        type=_axis("--wod-speeds", 0.0, 60.0),
        default=_axis("--wod-speeds", 0.0, 60.0)("0:30:5"),
        help="m/s, START:STOP:STEP (inclusive) or a comma list (default 0:30:5)",
    )
    p.add_argument(
        "--wod-directions",
        type=_axis("--wod-directions", -180.0, 180.0),
        default=_axis("--wod-directions", -180.0, 180.0)("-90:90:15"),
        help="deg off the bow the wind comes from, + starboard (default -90:90:15)",
    )
    # values such as '-90:90:15' or '-30,30' are values, not options (argparse takes only
    # plain negative numbers for values)
    p._negative_number_matcher = re.compile(r"^-\.?\d[\d.:,-]*$")
    p.add_argument(
        "--seeds", type=_count("--seeds", 1, 100000), default=20, help="landings per cell"
    )
    p.add_argument("--seed", type=_count("--seed", 0, 2**31 - 1), default=0, help="campaign seed")
    p.add_argument(
        "--dispersions", default=None, metavar="FILE.yaml", help="default config/dispersions.yaml"
    )
    p.add_argument(
        "--landing", default=None, metavar="FILE.yaml", help="default config/landing.yaml"
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="a running Dask scheduler (tcp://host:8786); default an embedded local cluster",
    )
    p.add_argument(
        "--chunk",
        type=_count("--chunk", 1, 4096),
        default=None,
        help="landings per batch (default 16)",
    )
    p.add_argument(
        "--workers",
        type=_count("--workers", 1, 4096),
        default=None,
        help="processes of the embedded cluster (default: the cores)",
    )
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=_cmd_campaign)
    p = sub.add_parser(
        "envelope",
        help="landing success rate per wind-over-deck cell of a campaign (polar plot, table)",
    )
    p.add_argument("dir", metavar="DIR", help="a campaign's --out")
    p.add_argument("--plot", default=None, metavar="FILE.png")
    p.add_argument(
        "--level",
        type=_finite("--level", 0.0, 1.0, lo_open=True),
        default=0.9,
        help="success rate of the limit contour (default 0.9)",
    )
    p.add_argument("--json", action="store_true", help="print the cells as one JSON document")
    p.set_defaults(func=_cmd_envelope)


def _cmd_campaign(a):
    from ..scenarios import campaign as cmp
    from ..scenarios import landing

    if a.scheduler is not None and a.workers is not None:
        raise CliError("--workers: the embedded cluster's size; not with --scheduler")
    out = _check_out_dir("--out", a.out)
    spec = cmp.Spec(
        sea_states=tuple(a.sea_states),
        wod_speeds=tuple(a.wod_speeds),
        wod_directions=tuple(a.wod_directions),
        seeds=a.seeds,
        seed=a.seed,
        chunk=a.chunk or cmp.DEFAULT_CHUNK,
        dispersions=cmp.load_dispersions(a.dispersions),
        landing=landing.load_config(a.landing),
    )
    try:
        s = cmp.run(
            spec,
            out,
            scheduler=a.scheduler,
            workers=a.workers,
            command=" ".join(["shroudfan-sim"] + sys.argv[1:]),
            progress=not a.no_progress,
        )
    except cmp.CampaignError as exc:
        raise CliError(str(exc)) from None
    rate = s.flown_landings / s.wall_s if s.flown else 0.0
    print(
        f"{s.landings} landings in {s.chunks} chunks ({s.flown} flown now, {s.skipped} "
        f"already done) in {s.wall_s:.1f} s" + (f", {rate:.2f} landings/s" if s.flown else "")
    )
    print(f"passed {s.passed}/{s.landings}; {s.merged}")
    return 0


def _cmd_envelope(a):
    from ..scenarios import envelope as env

    plot = _check_out_file("--plot", a.plot) if a.plot else None
    try:
        rows, complete = env.load(a.dir)
    except OSError as exc:
        raise CliError(f"DIR '{a.dir}': {exc.strerror or exc}") from None
    envs = env.envelopes(rows)
    if plot:
        with _Staged() as st:
            env.plot(envs, st.file(plot), level=a.level)
            st.commit()
    if a.json:
        doc = {
            "complete": complete,
            "level": a.level,
            "sea_states": [
                {
                    "sea_state": ss,
                    "wod_speeds": e.speeds.tolist(),
                    "wod_directions": e.directions.tolist(),
                    "flown": e.flown.tolist(),
                    "passed": e.passed.tolist(),
                    "rate": e.rate.tolist(),
                }
                for ss, e in envs.items()
            ],
        }
        print(json.dumps(jsonable(doc)))
    else:
        if not complete:
            print(f"(campaign not complete: {len(rows)} landings so far)")
        print(env.table(envs, a.level), end="")
    return 0


def _wod(text):
    """'speed,direction': wind over the deck, m/s and deg off the bow (+ starboard)."""
    try:
        spd, dr = (float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected SPEED,DIRECTION (m/s, deg off the bow), got {text!r}"
        ) from None
    if not (math.isfinite(spd) and math.isfinite(dr) and 0.0 <= spd <= 60.0):
        raise argparse.ArgumentTypeError(f"wind over deck {text!r}: speed in [0, 60] m/s")
    return spd, dr


def _add_landing_case(p, what="", seed="seed"):
    """--sea-state, --wind-over-deck and --seed of a deck landing."""
    p.add_argument("--sea-state", type=int, choices=range(0, 9), default=4, metavar="0-8")
    p.add_argument(
        "--wind-over-deck",
        type=_wod,
        default=(15.0, 30.0),
        metavar="SPEED,DIR",
        help=f"{what}m/s and deg off the bow, + starboard (default 15,30)",
    )
    p.add_argument("--seed", type=int, default=0, help=f"{what}{seed} (waves, turbulence, noise)")


def _add_land(sub):
    p = sub.add_parser(
        "land",
        help="fly the deck-landing scenario on the model (no ROS) and print its landing report",
        description="A frigate at 10 kn in the given sea state, the wind over the deck with "
        "turbulence and the hangar air-wake; the reference autopilot approaches, keeps station "
        "over the spot with deck_relative, waits for a quiescent deck and lands.  Exit code 0 "
        "when every landing passes its limits (config/landing.yaml), 1 otherwise.",
    )
    _add_landing_case(p, "", "first seed")
    p.add_argument("--seeds", type=int, default=1, help="landings, seeds seed .. seed+N-1")
    p.add_argument("--out", default=None, metavar="DIR", help="write the report JSON and plots")
    p.add_argument("--json", action="store_true", help="print the reports as one JSON document")
    p.add_argument("--landing-config", default=None, help="landing YAML (config/landing.yaml)")
    p.set_defaults(func=_cmd_land)


def _cmd_land(a):
    from ..scenarios import landing

    if not 1 <= a.seeds <= 1000:
        raise CliError("--seeds: between 1 and 1000")
    out = _check_out_dir("--out", a.out) if a.out else None
    cfg = landing.load_config(a.landing_config)
    spd, dr = a.wind_over_deck
    cases = [
        landing.LandingCase(sea_state=a.sea_state, wod_speed=spd, wod_direction=dr, seed=s)
        for s in range(a.seed, a.seed + a.seeds)
    ]
    results = landing.fly_batch(cases, config=cfg, record=out is not None)
    reports = [r.report for r in results]
    if a.json:
        print(json.dumps(jsonable(reports)))
    else:
        for r in reports:
            print(landing.report_text(r))
    if out is not None:
        from ..analysis import plots

        with _Staged() as st:
            d = st.directory(out)
            with open(os.path.join(d, "landing_report.json"), "w", encoding="utf-8") as f:
                json.dump(jsonable(reports), f, indent=1)
            for r in results:
                name = f"landing_ss{a.sea_state}_seed{r.case.seed}.png"
                landing.write_history_csv(os.path.join(d, name.replace(".png", ".csv")), r.history)
                title = (
                    f"deck landing, sea state {a.sea_state}, wind over deck {spd:g} m/s "
                    f"from {dr:g} deg, seed {r.case.seed}"
                )
                plots.landing_figure(r.history, r.report, os.path.join(d, name), title)
            st.commit()
        print(f"report and plots written to {out}")
    return 0 if all(r["passed"] for r in reports) else 1


def build_parser():
    ap = argparse.ArgumentParser(
        prog="shroudfan-sim", description="Shrouded-fan UAV flight model analyses."
    )
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    _add_loads(sub)
    _add_trim(sub)
    _add_demo(sub)
    _add_land(sub)
    _add_ros(sub)
    _add_identify(sub)
    _add_conformance(sub)
    _add_campaign(sub)
    return ap


def _one_line(msg):
    return " ".join(str(msg).split())


def main(argv=None):
    ap = build_parser()
    args = ap.parse_args(argv)
    prog = f"shroudfan-sim {args.command}"
    try:
        return args.func(args)
    except (ParameterError, CliError) as exc:
        print(f"{prog}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `shroudfan-sim sweep | head -1`
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass
        return 1
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:  # a file that went away or filled up mid-write
        where = f" '{exc.filename}'" if getattr(exc, "filename", None) else ""
        print(f"{prog}: error:{where} {exc.strerror or _one_line(exc)}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
