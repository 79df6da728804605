"""What every node needs: the ROS-side conversions (each in one place, all built on
shroudfan_sim.model.frames), parameter defaults from config/sim.yaml, and spinning until
shutdown, cleanly."""

from __future__ import annotations

import os
import sys
import threading

import numpy as np

from ..model import frames


# --- time ------------------------------------------------------------------------------------
def stamp_seconds(stamp):
    """Seconds of a builtin_interfaces/Time, or of a message's header.stamp."""
    header = getattr(stamp, "header", None)
    if header is not None:
        stamp = header.stamp
    return stamp.sec + 1e-9 * stamp.nanosec


def seconds_to_stamp(t):
    """(sec, nanosec) of a time in seconds (rounded to the nanosecond)."""
    return ns_to_stamp(round(t * 1e9))


def ns_to_stamp(t_ns):
    """(sec, nanosec) of a time in integer nanoseconds."""
    return divmod(int(t_ns), 1_000_000_000)


def header_ns(msg):
    """A message's header.stamp in integer nanoseconds (what the lockstep pairs by)."""
    s = msg.header.stamp
    return s.sec * 1_000_000_000 + s.nanosec


# --- REP 103 boundary --------------------------------------------------------------------------
# C_enu_flu = NED_TO_ENU C_ned_frd FRD_TO_FLU, i.e. q' = q_N q q_F: a fixed linear map of q,
# whose columns are the images of the unit quaternions
_QMAP = frames.quat_mul(
    frames.quat_mul(frames.dcm_to_quat(frames.NED_TO_ENU)[None], np.eye(4)),
    frames.dcm_to_quat(frames.FRD_TO_FLU)[None],
).T


def odom_matrix():
    """The 13 x 13 matrix taking the model state (position NED, velocity FRD, quaternion
    body->NED (w, x, y, z), rates FRD) to (position ENU, quaternion FLU->ENU in ROS order
    (x, y, z, w) up to sign, velocity FLU, rates FLU): what nav_msgs/Odometry carries.  The
    same conversion as frames.ned_to_enu / frd_to_flu / quat_ned_frd_to_enu_flu, as one
    product (a test checks it against them)."""
    A = np.zeros((13, 13))
    A[0:3, 0:3] = frames.NED_TO_ENU
    order = [1, 2, 3, 0]  # (w, x, y, z) -> (x, y, z, w)
    A[3:7, 6:10] = _QMAP[order]
    A[7:10, 3:6] = frames.FRD_TO_FLU
    A[10:13, 10:13] = frames.FRD_TO_FLU
    return A


def odom_to_state(msg):
    """nav_msgs/Odometry (ENU pose, FLU twist) -> the model's 13-element state (NED, FRD)."""
    p = msg.pose.pose.position
    o = msg.pose.pose.orientation
    v, w = msg.twist.twist.linear, msg.twist.twist.angular
    x = np.zeros(13)
    x[0:3] = frames.enu_to_ned([p.x, p.y, p.z])
    x[3:6] = frames.flu_to_frd([v.x, v.y, v.z])
    x[6:10] = frames.quat_enu_flu_to_ned_frd([o.w, o.x, o.y, o.z])
    x[10:13] = frames.flu_to_frd([w.x, w.y, w.z])
    return x


def rep103_attitude(phi, theta, psi):
    """(quaternion FLU->ENU (w, x, y, z), roll, pitch, yaw) of the paper's Euler angles:
    REP 103 roll about forward, pitch about left (positive nose down), yaw about up from east."""
    q = frames.quat_ned_frd_to_enu_flu(np.array(frames.quat_from_euler(phi, theta, psi)))
    # the Z-Y-X angles of the FLU->ENU rotation (same formulas as for FRD->NED)
    roll, pitch, yaw = frames.euler_from_quat(*q)
    return q, roll, pitch, yaw


# --- parameters ------------------------------------------------------------------------------
def params_files_in(args):
    """The --params-file arguments of a command line (for error messages)."""
    args = list(args or [])
    return [args[i + 1] for i, a in enumerate(args[:-1]) if a == "--params-file"]


def check_params_files(args):
    """A one-line problem with a --params-file (missing, unreadable, not YAML, not a mapping,
    not the ROS layout), or None.  rcl would otherwise fail inside rclpy.init."""
    import yaml

    for path in params_files_in(args):
        try:
            with open(path, encoding="utf-8") as f:
                doc = yaml.safe_load(f)
        except OSError as exc:
            return f"parameters file '{path}': {exc.strerror}"
        except UnicodeDecodeError:
            return f"parameters file '{path}': not a text (UTF-8) file"
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f" (line {mark.line + 1})" if mark is not None else ""
            return f"parameters file '{path}': not valid YAML{where}"
        if not isinstance(doc, dict) or not all(
            isinstance(v, dict) and "ros__parameters" in v for v in doc.values()
        ):
            return (
                f"parameters file '{path}': expected "
                "'<node name or /**>: ros__parameters: {...}' "
                "at the top level"
            )
    return None


# --- start-up ----------------------------------------------------------------------------------
# parameters ROS itself reads on every node, declared or not: sim time, the type-description
# service, and the QoS overrides of publishers and subscriptions (qos_overrides.<topic>...)
ROS_PARAMETERS = ("use_sim_time", "start_type_description_service")
ROS_PARAMETER_PREFIXES = ("qos_overrides.",)


def undeclared_parameter(node):
    """A one-line problem naming a parameter given to ``node`` (``-p`` or a --params-file
    section for it or /**) that it does not declare, with the closest declared names; None
    when there is none.  rclpy keeps the overrides rcl parsed for the node in
    ``Node._parameter_overrides`` (the dict declare_parameter reads them from): it has no
    public accessor, so a missing attribute is an error, not a pass."""
    import difflib

    overrides = node._parameter_overrides
    extra = sorted(
        n
        for n in overrides
        if not node.has_parameter(n)
        and n not in ROS_PARAMETERS
        and not n.startswith(ROS_PARAMETER_PREFIXES)
    )
    if not extra:
        return None
    declared = sorted(node.list_parameters([], 0).names)
    close = difflib.get_close_matches(extra[0], declared, n=3, cutoff=0.6)
    hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
    more = f" (and {', '.join(extra[1:])})" if len(extra) > 1 else ""
    return f"unknown parameter '{extra[0]}'{more}: the node does not declare it{hint}"


def _first_line(exc):
    text = str(exc).strip().strip("'\"") if isinstance(exc, KeyError) else str(exc).strip()
    return text.splitlines()[0] if text else ""


def load_vehicle(path):
    """The Vehicle of a vehicle_config parameter (empty: the packaged file); a ValueError of
    one line naming the file when it cannot be used (what start_node reports)."""
    from ..model import params as prm
    from ..model.vehicle import Vehicle

    try:
        return Vehicle(prm.load(path or None))
    except prm.ParameterError as exc:
        raise ValueError(f"vehicle configuration: {exc}") from None
    except Exception as exc:  # noqa: BLE001 - a malformed file the schema did not name
        raise ValueError(
            f"vehicle configuration '{path}': {_first_line(exc) or type(exc).__name__}"
        ) from None


def _check_parameters_at_first_spin(node, name):
    """A node's main may declare more parameters after start_node (the autopilot declares the
    landing.* ones of its deck-landing scenario), so a name still undeclared when ``make``
    returns is judged when the node starts spinning: spin_in_background looks first, and a
    one-shot timer on the steady clock for a node spun otherwise (spin_once).  A name still
    undeclared then ends the process at once (os._exit: other threads of the node would keep
    it alive): one line on stderr, exit code 2, before any callback of the node has run
    (spin_in_background) or in its first spin (the timer)."""
    from rclpy.clock import Clock, ClockType

    def first_spin():
        node.destroy_timer(timer)
        node._start_parameter_check = None
        problem = undeclared_parameter(node)
        if problem:
            print(f"{name}: refusing to start: {problem}", file=sys.stderr, flush=True)
            os._exit(2)

    timer = node.create_timer(0.0, first_spin, clock=Clock(clock_type=ClockType.STEADY_TIME))
    node._start_parameter_check = (name, timer)


def _first_spin_check(node):
    """The deferred parameter check of start_node, before a node spins: exit code 2 after
    one line on stderr when a given parameter is still undeclared."""
    import rclpy

    pending = getattr(node, "_start_parameter_check", None)
    if pending is None:
        return
    name, timer = pending
    node._start_parameter_check = None
    node.destroy_timer(timer)
    problem = undeclared_parameter(node)
    if problem:
        print(f"{name}: refusing to start: {problem}", file=sys.stderr, flush=True)
        node.destroy_node()
        rclpy.try_shutdown()
        sys.stdout.flush()
        os._exit(2)  # not SystemExit: a node's worker threads (trim_node's) would hold it


def start_node(name, make, args=None, before=None):
    """What every node's main does first: check the parameters files, rclpy.init,
    create_node(name), ``before(node)`` if given, then ``make(node)``.  Returns (node, the
    object ``make`` built), or the exit code 2 after one line on stderr naming the problem
    (a ValueError or KeyError from ``make`` names the parameter or file), never a traceback.
    A parameter given that the node does not declare (a misspelt name) is refused the same
    way, with the closest declared names (undeclared_parameter; judged once the node has
    declared all it will, at its first spin: _check_parameters_at_first_spin)."""
    import rclpy

    def fail(text):
        print(f"{name}: refusing to start: {text}", file=sys.stderr, flush=True)
        return 2

    argv = sys.argv if args is None else args
    problem = check_params_files(argv)
    if problem:
        return fail(problem)
    try:
        rclpy.init(args=args, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    except Exception as exc:  # noqa: BLE001 - rcl's argument or parameters-file errors
        files = params_files_in(argv)
        return fail(
            f"bad ROS arguments"
            f"{' or parameters file ' + ', '.join(files) if files else ''}: "
            f"{_first_line(exc) or type(exc).__name__}"
        )
    node = None
    try:
        node = rclpy.create_node(name)
        if before is not None:
            before(node)
        made = make(node)
        if undeclared_parameter(node):
            _check_parameters_at_first_spin(node, name)
        return node, made
    except Exception as exc:  # noqa: BLE001 - one line, exit 2
        if isinstance(exc, (ValueError, KeyError)):
            text = _first_line(exc) or type(exc).__name__
        else:
            text = f"{type(exc).__name__}: {_first_line(exc)}"
        if node is not None:  # the one line is fail()'s (a log line too printed it twice)
            node.destroy_node()
        rclpy.try_shutdown()
        return fail(text)


# --- processes ---------------------------------------------------------------------------------
def spin_until_shutdown(node):
    """Spin ``node`` until SIGINT/SIGTERM or shutdown, then destroy it and shut rclpy down.
    Returns the exit code: 0, or 1 when a callback raised (spin_in_background)."""
    import rclpy

    ex, th, stop = spin_in_background(node)
    try:
        while not stop.wait(0.1):
            if not rclpy.ok(context=node.context) or not th.is_alive():
                break
    finally:
        ex.shutdown()
        th.join(timeout=2.0)
        node.destroy_node()
        rclpy.try_shutdown()
    return 1 if stop.error is not None else 0


class StopEvent:
    """A main loop's stop request, set by a thread (set()) or by SIGINT/SIGTERM
    (install_stop_handlers); is_set() and wait() as threading.Event's.

    A signal handler must not take a lock: threading.Event.set() does, and a second signal
    that lands while the first handler holds it runs the handler again in the same thread,
    which then waits for that lock forever.  A node whose launcher is SIGKILLed gets such a
    burst: PR_SET_PDEATHSIG fires again each time the dying launcher hands the node on to
    another of its threads.  So a signal only sets a flag here, and wait() looks at it every
    ``POLL`` s."""

    POLL = 0.05

    def __init__(self):
        self._event = threading.Event()
        self._signalled = False
        self.error = None

    def set(self):
        self._event.set()

    def set_from_signal(self, *_):
        self._signalled = True  # no lock: re-entrant

    def is_set(self):
        return self._signalled or self._event.is_set()

    def wait(self, timeout=None):
        """True once set; False when ``timeout`` s pass first."""
        import time

        end = None if timeout is None else time.monotonic() + timeout
        while not self.is_set():
            left = self.POLL if end is None else min(self.POLL, end - time.monotonic())
            if left <= 0:
                return False
            self._event.wait(left)
        return True


def install_stop_handlers(stop):
    """SIGTERM and SIGINT set ``stop`` (a StopEvent) instead of raising."""
    import signal

    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGTERM, signal.SIGINT):
            signal.signal(sig, stop.set_from_signal)


def spin_in_background(node):
    """Spin a node's callbacks in a daemon thread; returns (executor, thread, stop event).
    SIGTERM and SIGINT set the stop event, so that the caller's main loop ends cleanly (a bag
    being recorded is closed), and so does the shutdown of the node's context: a loop need not
    ask rclpy.ok() (two locks and a context manager; sim_node asked it every publish period,
    a few microseconds of each).  A callback that raises is not swallowed: it is logged with
    its traceback (FATAL), ``stop.error`` keeps the exception and the stop event is set, so
    that the node ends with exit code 1."""
    from rclpy.executors import SingleThreadedExecutor

    import rclpy
    from rclpy.executors import ExternalShutdownException

    _first_spin_check(node)
    stop = StopEvent()
    ex = SingleThreadedExecutor(context=node.context)
    ex.add_node(node)

    def spin():
        try:
            ex.spin()
        except ExternalShutdownException:
            pass
        except Exception as exc:  # noqa: BLE001 - reported, then the node stops
            if stop.is_set() or not rclpy.ok(context=node.context):
                return  # the context was shut down under us at exit
            # a callback raised: say so with its traceback and stop the node (exit code 1)
            import traceback

            stop.error = exc
            node.get_logger().fatal(
                "a callback raised, the node stops: "
                + "".join(traceback.format_exception(exc)).rstrip()
            )
            stop.set()

    node.context.on_shutdown(stop.set)  # (at once if it is shut down already)
    th = threading.Thread(target=spin, daemon=True)
    th.start()
    install_stop_handlers(stop)
    return ex, th, stop


def set_parent_death_signal(parent=None):
    """preexec_fn of a child process: SIGTERM when the parent dies, whatever kills it (Linux).
    ``parent``: the pid of the process that forked it; a parent that died before the prctl
    (it takes effect only from then on) gets the child SIGTERM at once."""
    import ctypes
    import signal

    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        pass
    os.setpgrp()  # its own process group: no terminal SIGINT
    if parent is not None and os.getppid() != parent:
        os.kill(os.getpid(), signal.SIGTERM)


def parent_death_preexec():
    """The preexec_fn of a child of this process: set_parent_death_signal with this pid."""
    parent = os.getpid()
    return lambda: set_parent_death_signal(parent)
