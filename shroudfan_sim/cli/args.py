"""The command line's argument types (numbers and lists checked as they are parsed), the
argument groups several commands share, and the checks of input and output paths made before
any computation."""

from __future__ import annotations

import argparse
import math
import os
import re
import tempfile

from ..io.files import TextFileError, existing_ancestor, read_text
from ..model.params import ParameterError


MAX_SWEEP_POINTS = 10000  # speeds x heights of one sweep (each is a trim and a linearisation)
MAX_CONFIG_BYTES = 16 * 2**20


class CliError(Exception):
    """A user error: one line on stderr and exit code 2, nothing written."""


MAX_SEED = 2**31 - 1  # --seed of land and ros: 0 .. MAX_SEED (the campaign's range)

# a value, not an option, though it starts with '-': numbers (exponents, inf, nan) joined by
# ':' or ',' such as '-180:180:1e-6', '-90,90' or '-inf' (argparse takes only plain negative
# numbers for values, and then only when no option looks like one)
_UNSIGNED = r"(?:(?:\d+\.?\d*|\.\d+)(?:e[+-]?\d+)?|inf(?:inity)?|nan)"
_NUMBERS = re.compile(rf"-{_UNSIGNED}(?:[:,][+-]?{_UNSIGNED})*", re.IGNORECASE)


class Parser(argparse.ArgumentParser):
    """argparse with the command line's two rules: a usage error is one line on stderr
    (exit code 2), and a value of numbers that starts with '-' is a value."""

    def error(self, message):
        words = " ".join(_shown(w, 120) for w in message.split())  # no 5000-digit value
        self.exit(2, f"{self.prog}: error: {words}\n")

    def _parse_optional(self, arg_string):
        if _NUMBERS.fullmatch(arg_string) and arg_string not in self._option_string_actions:
            return None  # a positional string: the value of the option before it
        return super()._parse_optional(arg_string)


# --- paths: checked before any computation -------------------------------------------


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


def check_out_file(flag, path):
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


def check_out_dir(flag, path):
    """The real path of an output directory (created when the results are written)."""
    if not path:
        raise CliError(f"{flag}: empty path")
    real = os.path.realpath(path)
    d = real if os.path.lexists(real) else existing_ancestor(real)
    if not os.path.isdir(d):
        raise CliError(f"{flag} '{path}': '{d}' is not a directory")
    _require_writable(flag, path, d)
    return real


def check_new_dir(flag, path):
    """A directory that must not exist yet (a bag): its parent must be writable."""
    if not path:
        raise CliError(f"{flag}: empty path")
    if os.path.lexists(path):
        raise CliError(f"{flag} '{path}': already exists (a bag is written to a new directory)")
    parent = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(parent):
        raise CliError(f"{flag} '{path}': directory '{parent}' does not exist")
    _require_writable(flag, path, parent, "cannot create it in")


def _check_config(path):
    """A vehicle YAML given on the command line: a regular UTF-8 file of sane size."""
    if path is None or not os.path.exists(path) or os.path.isdir(path):
        return  # params.load names those
    if not os.path.isfile(path):
        raise CliError(f"vehicle file '{path}': not a regular file")
    try:
        read_text(path, MAX_CONFIG_BYTES)
    except OSError as exc:
        raise CliError(f"cannot read vehicle file '{path}': {exc.strerror}") from None
    except TextFileError as exc:
        raise CliError(f"vehicle file '{path}': {exc}") from None


def file_message(flag, path, msg):
    """msg of a file given with flag, naming both (the path once)."""
    msg = " ".join(str(msg).split())
    return f"{flag}: {msg}" if f"'{path}'" in msg else f"{flag} '{path}': {msg}"


def config_input(flag, path, load, what, default):
    """load(path) of a YAML given with flag; None is the packaged file ``default`` (whose
    errors pass unchanged), '' is refused; a file that cannot be used is a CliError naming the
    flag and the file."""
    if path == "":
        raise CliError(f"{flag}: empty path")
    try:
        return load(path)
    except (ParameterError, CliError) as exc:
        if path is None:
            raise
        raise CliError(file_message(flag, path, exc)) from None
    except (ValueError, TypeError, KeyError, AttributeError, IndexError) as exc:
        why = f"not a valid {what} ({type(exc).__name__}: {exc})"
        raise CliError(file_message(flag, path or default, why)) from None


def load_params(path, flag="--config"):
    """The vehicle of a YAML given with flag (None: the packaged config/vehicle.yaml); a file
    that cannot be used is a CliError naming the flag and the file."""
    from ..model import params as prm

    def load(p):
        _check_config(p)
        return prm.load(p)

    return config_input(flag, path, load, "vehicle file", "config/vehicle.yaml")


def _shown(text, n=60):
    """A value as an error message shows it: at most n characters."""
    return text if len(text) <= n else f"{text[:n]}... ({len(text)} characters)"


def finite(name, lo=-math.inf, hi=math.inf, lo_open=False):
    def parse(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{name} must be a number, got '{_shown(text)}'"
            ) from None
        if not math.isfinite(v) or v < lo or v > hi or (lo_open and v <= lo):
            rng = f"({lo}, {hi}]" if lo_open else f"[{lo}, {hi}]"
            raise argparse.ArgumentTypeError(
                f"{name} must be finite and in {rng}, got {_shown(text)}"
            )
        return v

    return parse


def deg(name, limit):
    return finite(name, -limit, limit)


def hr_arg(text):
    t = text.strip().lower()
    if t in ("inf", "oge", "none"):
        return None
    v = finite("--h-over-r", 0.0, 1e6, lo_open=True)(text)
    return v


def speed_list(text):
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


def hr_list(text):
    items = text.split(",")
    if len(items) > MAX_SWEEP_POINTS:
        raise argparse.ArgumentTypeError(
            f"--h-over-r: {len(items)} heights; at most {MAX_SWEEP_POINTS}"
        )
    vals = [hr_arg(x) for x in items]
    keys = ["inf" if v is None else f"{v:g}" for v in vals]
    for i, k in enumerate(keys):
        if k in keys[:i]:
            raise argparse.ArgumentTypeError(f"--h-over-r: height {k} given twice")
    return vals


def add_trim_args(p, single=True):
    if single:
        p.add_argument(
            "--speed",
            type=finite("--speed", 0.0, 60.0),
            required=True,
            help="airspeed V, m/s (0-60)",
        )
        p.add_argument(
            "--h-over-r",
            type=hr_arg,
            default=None,
            help="height over rotor radius (omit or 'inf': out of ground effect)",
        )
    p.add_argument(
        "--ground-inclination-deg", type=deg("--ground-inclination-deg", 45.0), default=0.0
    )
    p.add_argument(
        "--flight-path-deg", type=deg("--flight-path-deg", 30.0), default=0.0, help="climb > 0"
    )
    p.add_argument("--config", default=None, help="vehicle YAML")
    p.add_argument("--json", action="store_true")


def axis(name, lo, hi, integer=False):
    def parse(text):
        from ..scenarios.campaign import parse_values

        try:
            return parse_values(text, name, lo, hi, integer=integer)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    return parse


def count(name, lo, hi):
    def parse(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{name} must be an integer, got '{_shown(text)}'"
            ) from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(
                f"{name} must be in [{lo}, {hi}], got {_shown(text.strip())}"
            )
        return v

    return parse


def wod(text):
    """'speed,direction': wind over the deck, m/s in [0, 60] and deg off the bow (+ starboard)
    in [-180, 180]."""
    try:
        spd, dr = (float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected SPEED,DIRECTION (m/s, deg off the bow), got '{_shown(text)}'"
        ) from None
    if not (math.isfinite(spd) and 0.0 <= spd <= 60.0):
        raise argparse.ArgumentTypeError(
            f"wind over deck '{_shown(text)}': speed must be finite and in [0, 60] m/s, "
            f"got {spd:.6g}"
        )
    if not (math.isfinite(dr) and -180.0 <= dr <= 180.0):
        raise argparse.ArgumentTypeError(
            f"wind over deck '{_shown(text)}': direction must be finite and in [-180, 180] "
            f"deg off the bow, got {dr:.6g}"
        )
    return spd, dr


def add_landing_case(p, what="", seed="seed"):
    """--sea-state, --wind-over-deck and --seed of a deck landing."""
    p.add_argument("--sea-state", type=int, choices=range(0, 9), default=4, metavar="0-8")
    p.add_argument(
        "--wind-over-deck",
        type=wod,
        default=(15.0, 30.0),
        metavar="SPEED,DIR",
        help=f"{what}m/s and deg off the bow, + starboard (default 15,30)",
    )
    p.add_argument(
        "--seed",
        type=count("--seed", 0, MAX_SEED),
        default=0,
        help=f"{what}{seed} (waves, turbulence, noise; 0 to {MAX_SEED})",
    )
