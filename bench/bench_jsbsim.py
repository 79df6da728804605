#!/usr/bin/env python3
"""The single vehicle and the trim side by side with JSBSim (issue 23, item 4), in one
process, interleaved, medians reported.  Prints figures; asserts nothing.

    python bench/bench_jsbsim.py [--quick] [--rounds N] [--steps N] [--json]

JSBSim comes from PyPI (requirements-bench.txt: ``pip install -r requirements-bench.txt``;
not part of ``make setup``), its aircraft and scripts from ``jsbsim.get_default_root_dir()``:

* one step per Python call: JSBSim's AH-1S helicopter flying its own flight test
  (``scripts/ah1s_flight_test.xml``: hover, then the climb to its maximum speed, dt 7.5 ms),
  one ``fdm.run()`` per call, against this simulator's single vehicle as a notebook drives
  it, one ``SimCore.step()`` per call (SimCore(Vehicle()) with its defaults: trimmed hover at
  h/R 4, 400 Hz, the command timeout and failsafe, no sensors);
* the trim: ``trim.trim`` at h/R 1 and 10, 11, 12, 13, 14 m/s (each from its own start, as
  ``shroudfan-sim trim --speed V --h-over-r 1`` asks it) against JSBSim's c172p full trim
  (``fdm.do_trim(1)`` at 3000 ft, 80-120 kt; only do_trim is timed, the initial condition
  and run_ic before it are not).

Each round times a block of JSBSim calls then the same block of ours; the figures are the
medians over the rounds (per call) of wall time, and of the process's CPU time beside them
(other jobs on a shared machine move it least), the ratio is JSBSim's time over ours (> 1:
ours faster).
JSBSim's script notices go to /dev/null while it runs.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from shroudfan_sim.model.trim import TrimCondition, trim  # noqa: E402
from shroudfan_sim.model.vehicle import Vehicle  # noqa: E402
from shroudfan_sim.sim.simcore import SimCore  # noqa: E402

TRIM_SPEEDS = (10.0, 11.0, 12.0, 13.0, 14.0)  # m/s, at h/R 1 (issue 23)
C172_SPEEDS = (80.0, 90.0, 100.0, 110.0, 120.0)  # kt, at 3000 ft
AH1S_SCRIPT = "scripts/ah1s_flight_test.xml"


@contextlib.contextmanager
def quiet_stdout():
    """File descriptor 1 to /dev/null (JSBSim's C++ prints there), Python's print too."""
    sys.stdout.flush()
    saved = os.dup(1)
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)
        os.close(null)


def _per_call(fn, n):
    """(wall s, CPU s of this process) per call of fn over n calls."""
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n, (time.process_time() - c0) / n


def step_rounds(rounds, steps):
    """((wall, CPU) s per fdm.run(), (wall, CPU) s per SimCore.step()) of each round."""
    import jsbsim

    fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
    fdm.set_debug_level(0)
    if not fdm.load_script(AH1S_SCRIPT):
        raise RuntimeError(f"JSBSim could not load {AH1S_SCRIPT}")
    fdm.run_ic()
    sim = SimCore(Vehicle())
    warm = max(200, steps // 4)  # the first calls (caches, the script's start) untimed
    _per_call(fdm.run, warm)
    _per_call(sim.step, warm)
    out = []
    for _ in range(rounds):
        a = _per_call(fdm.run, steps)
        b = _per_call(sim.step, steps)
        out.append((a, b))
    if sim.diverged:
        raise RuntimeError(f"our vehicle diverged: {sim.diverged_reason}")
    return out, fdm.get_delta_t(), sim.dt


def trim_rounds(rounds):
    """((wall, CPU) s per do_trim, (wall, CPU) s per trim) of each round, and whether every
    trim held."""
    import jsbsim

    fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
    fdm.set_debug_level(0)
    if not fdm.load_model("c172p"):
        raise RuntimeError("JSBSim could not load c172p")
    veh = Vehicle()
    conds = [TrimCondition(speed=v, h_over_r=1.0) for v in TRIM_SPEEDS]

    def jsb():
        t = c = 0.0
        for kt in C172_SPEEDS:
            fdm["ic/h-sl-ft"] = 3000.0
            fdm["ic/vc-kts"] = kt
            fdm["ic/gamma-deg"] = 0.0
            fdm.run_ic()
            fdm["propulsion/set-running"] = -1
            t0, c0 = time.perf_counter(), time.process_time()
            fdm.do_trim(1)  # (raises jsbsim.TrimFailureError if it fails)
            t += time.perf_counter() - t0
            c += time.process_time() - c0
        return t / len(C172_SPEEDS), c / len(C172_SPEEDS)

    def ours():
        t0, c0 = time.perf_counter(), time.process_time()
        ok = all(trim(veh, c).converged for c in conds)
        n = len(conds)
        return ((time.perf_counter() - t0) / n, (time.process_time() - c0) / n), ok

    jsb()
    ours()  # (the first trims compile nothing: the kernels come from the cache)
    out, held = [], True
    for _ in range(rounds):
        a = jsb()
        b, ok = ours()
        held = held and ok
        out.append((a, b))
    return out, held


def summary(rows):
    """Medians over the rounds of wall time (and, under "cpu", of this process's CPU time:
    the figure least moved by other jobs on the machine) and their ratio."""
    d = {}
    for key, k in (("wall", 0), ("cpu", 1)):
        a = statistics.median(r[0][k] for r in rows)
        b = statistics.median(r[1][k] for r in rows)
        d[key] = {"jsbsim_us": a * 1e6, "ours_us": b * 1e6, "ratio": a / b,
                  "round_ratios": [r[0][k] / r[1][k] for r in rows]}
    return {**d["wall"], "cpu": d["cpu"]}


def run(rounds, steps, trims):
    import jsbsim

    with quiet_stdout():
        st, dt_jsb, dt_ours = step_rounds(rounds, steps)
        tr, held = trim_rounds(trims)
    return {
        "jsbsim_version": jsbsim.__version__,
        "load_average": list(os.getloadavg()),
        "step": {**summary(st), "rounds": rounds, "steps_per_round": steps,
                 "jsbsim_dt_s": dt_jsb, "ours_dt_s": dt_ours},
        "trim": {**summary(tr), "rounds": trims, "all_converged": held},
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer rounds (a short run)")
    ap.add_argument("--rounds", type=int, default=None, help="interleaved rounds of steps")
    ap.add_argument("--steps", type=int, default=None, help="steps per round and simulator")
    ap.add_argument("--trim-rounds", type=int, default=None, help="rounds of 5 trims each")
    ap.add_argument("--json", action="store_true", help="one JSON object on stdout")
    a = ap.parse_args(argv)
    rounds = a.rounds or (5 if a.quick else 15)
    steps = a.steps or (1000 if a.quick else 3000)
    trims = a.trim_rounds or (5 if a.quick else 15)
    d = run(rounds, steps, trims)
    if a.json:
        print(json.dumps(d))
        return 0
    s, t = d["step"], d["trim"]
    print(f"JSBSim {d['jsbsim_version']}, load average "
          + " ".join(f"{x:.2f}" for x in d["load_average"]))
    print(f"one step per Python call ({rounds} interleaved rounds of {steps}; medians):")
    dj, do = s["jsbsim_dt_s"] * 1e3, s["ours_dt_s"] * 1e3
    print(f"  JSBSim ah1s fdm.run()     {s['jsbsim_us']:8.1f} us  (dt {dj:.2f} ms)")
    print(f"  SimCore.step()            {s['ours_us']:8.1f} us  (dt {do:.2f} ms)")
    print(f"  ratio JSBSim / ours       {s['ratio']:8.2f} x   (target >= 2; CPU time "
          f"{s['cpu']['ratio']:.2f} x)")
    print(f"trim ({trims} interleaved rounds of 5; medians per trim):")
    print(f"  JSBSim c172p do_trim(1)   {t['jsbsim_us'] / 1e3:8.2f} ms")
    print(f"  trim h/R 1, 10-14 m/s     {t['ours_us'] / 1e3:8.2f} ms"
          + ("" if t["all_converged"] else "  (NOT all converged)"))
    print(f"  ratio JSBSim / ours       {t['ratio']:8.2f} x   (target >= 2; CPU time "
          f"{t['cpu']['ratio']:.2f} x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
