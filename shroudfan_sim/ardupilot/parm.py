"""ArduPilot parameter files (``NAME VALUE`` a line, ``#`` comments; the format of
ArduPilot's Tools/autotest/default_params/*.parm and of MAVProxy's ``param save``)."""

from __future__ import annotations

import math
import os

from ..io.files import read_lines
from ..model.schema import ParameterError, config_file

DEFAULT_PARM = os.path.join("ardupilot", "shroudfan.parm")
PARM_LIMIT = 2**20  # bytes: ArduPilot's full parameter list saved is about 40 kB


def default_parm_path():
    """config/ardupilot/shroudfan.parm (source tree or install)."""
    return config_file(DEFAULT_PARM)


def read_parm(path=None) -> dict:
    """{NAME: float} of a .parm file (default: config/ardupilot/shroudfan.parm); a line that is
    not ``NAME VALUE`` (a comma also separates them, as MAVProxy writes) is a ParameterError
    naming the file and line; one larger than PARM_LIMIT or not UTF-8 is a ParameterError
    too, one that cannot be read an OSError."""
    path = path or default_parm_path()
    out = {}
    try:
        lines = read_lines(path, PARM_LIMIT)
    except ValueError as exc:
        raise ParameterError(str(exc)) from None
    for n, line in enumerate(lines, 1):
        text = line.split("#", 1)[0].replace(",", " ").split()
        if not text:
            continue
        if len(text) != 2:
            raise ParameterError(f"{path}:{n}: expected 'NAME VALUE', got "
                                 f"{line.strip()[:60]!r}")
        try:
            value = float(text[1])
        except ValueError:
            raise ParameterError(f"{path}:{n}: {text[0][:40]} is not a number: "
                                 f"{text[1][:40]!r}")
        if not math.isfinite(value):
            raise ParameterError(f"{path}:{n}: {text[0][:40]} is not finite")
        out[text[0].upper()] = value
    return out
