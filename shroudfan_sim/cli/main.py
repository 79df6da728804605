"""``shroudfan-sim``: the paper's analyses from the command line, without ROS, and the
launchers of the ROS nodes.  The commands are in model_commands, landing_commands and
ros_commands; no ROS module is imported before a ROS command runs."""

from __future__ import annotations

import os
import sys

from ..model.params import ParameterError
from .ardupilot_commands import add_ardupilot
from .args import CliError, Parser
from .landing_commands import add_campaign, add_land
from .model_commands import (
    add_conformance,
    add_demo,
    add_identify,
    add_loads,
    add_trim,
    add_warm,
)
from .ros_commands import add_ros


def build_parser():
    ap = Parser(prog="shroudfan-sim", description="Shrouded-fan UAV flight model analyses.")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    add_loads(sub)
    add_trim(sub)
    add_demo(sub)
    add_warm(sub)
    add_land(sub)
    add_ros(sub)
    add_identify(sub)
    add_conformance(sub)
    add_campaign(sub)
    add_ardupilot(sub)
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
