"""Time and peak memory of ``shroudfan-sim identify`` on a large table.

    .venv/bin/python bench/bench_identify.py [--rows 200000] [--src DIR] [--keep DIR]

Writes a synthetic table (half out of ground effect with rates, half in ground effect,
h/R 0.75-3, coefficients CX CY CZ Cl Cm from the default hull plus 1e-3 noise), then runs
``python -m shroudfan_sim.cli.main identify`` from ``--src`` (default: this checkout) as a child
process and prints its wall time and peak resident memory (the child's ru_maxrss).
``--src`` lets the same table be run against another tree (e.g. ``git archive`` of an older
commit) for a before/after comparison.
"""

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def write_table(path, rows, seed=0):
    sys.path.insert(0, ROOT)
    import numpy as np

    from shroudfan_sim.analysis import identify as idf
    from shroudfan_sim.model import params as prm

    rng = np.random.default_rng(seed)
    n_oge = rows // 2
    n_ge = rows - n_oge
    al = rng.uniform(-40, 40, rows)
    bx = rng.uniform(-180, 180, rows)
    k = rng.uniform(0, 2.5, rows)
    hr = np.concatenate([np.full(n_oge, math.inf), rng.uniform(0.75, 3.0, n_ge)])
    roll = np.concatenate([np.zeros(n_oge), rng.uniform(-15, 15, n_ge)])
    pitch = np.concatenate([np.zeros(n_oge), rng.uniform(-15, 15, n_ge)])
    gamma = np.concatenate([np.zeros(n_oge), rng.uniform(-10, 10, n_ge)])
    rates = np.concatenate([rng.uniform(-0.2, 0.2, (n_oge, 3)), np.zeros((n_ge, 3))])
    cond = np.column_stack([al, bx, k, hr, roll, pitch, gamma, rates])
    rad = cond.copy()
    rad[:, [0, 1, 4, 5, 6]] = np.radians(rad[:, [0, 1, 4, 5, 6]])
    C = idf.model_coefficients(prm.load(None).P, rad) + rng.normal(0.0, 1e-3, (rows, 6))
    names = list(idf.REQUIRED) + list(idf.RATES) + ["CX", "CY", "CZ", "Cl", "Cm"]
    with open(path, "w") as f:
        f.write(",".join(names) + "\n")
        for i in range(rows):
            c = cond[i]
            h = "" if not math.isfinite(c[3]) else f"{c[3]:.6g}"
            vals = [f"{c[0]:.6g}", f"{c[1]:.6g}", f"{c[2]:.6g}", h] + [f"{x:.6g}" for x in c[4:10]]
            vals += [f"{x:.8g}" for x in C[i, :5]]
            f.write(",".join(vals) + "\n")


def main():
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--rows", type=int, default=200000)
    ap.add_argument("--src", default=ROOT, help="source tree to run the CLI from (PYTHONPATH)")
    ap.add_argument(
        "--keep",
        default=None,
        metavar="DIR",
        help="write table and outputs here (default: a temp dir)",
    )
    ap.add_argument(
        "--table", default=None, help="reuse an existing table instead of generating one"
    )
    a = ap.parse_args()
    d = a.keep or tempfile.mkdtemp(prefix="bench_identify_")
    os.makedirs(d, exist_ok=True)
    table = a.table or os.path.join(d, f"table_{a.rows}.csv")
    if not a.table:
        t = time.perf_counter()
        write_table(table, a.rows)
        print(f"table: {a.rows} rows -> {table} ({time.perf_counter() - t:.1f} s)", flush=True)
    env = dict(os.environ, PYTHONPATH=os.path.abspath(a.src))
    cmd = [
        sys.executable,
        "-m",
        "shroudfan_sim.cli.main",
        "identify",
        table,
        "--out",
        os.path.join(d, "fit.yaml"),
        "--report",
        os.path.join(d, "report.md"),
    ]
    t = time.perf_counter()
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=None, text=True)
    out = proc.stdout.read()
    _, status, ru = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t
    rc = os.waitstatus_to_exitcode(status)
    rms = [ln for ln in out.splitlines() if ln.startswith("| C")]
    print("\n".join(rms))
    print(
        f"identify {a.rows} rows from {a.src}: exit {rc}, {wall:.1f} s wall, peak RSS "
        f"{ru.ru_maxrss / 1024:.0f} MB"
    )
    return rc


if __name__ == "__main__":
    sys.exit(main())
