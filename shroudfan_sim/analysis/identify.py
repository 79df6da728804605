"""Identification of the hull's free parameters from tables of coefficients (paper, Eq. 10):
J = sum_k ((C_k)_data - C_k)^2 = min, staged as the paper does: out of ground effect first
(Eqs. aero_coeff, rotary1), then the ground-effect increments (Eqs. cforce_lagr,
cmoment_lagr, chi) with the out-of-ground values fixed.

Table (CSV, one row per condition; angles in degrees):
  alpha_deg, beta_x_deg, k, h_over_r (empty or inf: out of ground effect), roll_deg,
  pitch_deg, gamma_deg, optional p_hat, q_hat, r_hat (rates times D / (2 V_f)), and any of
  CX, CY, CZ, Cl, Cm, Cn (body axes of the paper, referred to 1/2 rho V_f^2 S (D)).
"""

from __future__ import annotations

import csv
import math
from array import array
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from ..io.files import NotUtf8, TooLarge, read_text
from ..model import params as prm
from ..model.ground import tau_of
from ..model.atmosphere import RHO0
from ..model.hull import hull_loads
from ..model.jit import njit_parallel, prange

REQUIRED = ("alpha_deg", "beta_x_deg", "k", "h_over_r", "roll_deg", "pitch_deg", "gamma_deg")
COEFFS = ("CX", "CY", "CZ", "Cl", "Cm", "Cn")
_CX, _CY, _CZ, _CL, _CM, _CN = (
    COEFFS.index(c) for c in COEFFS
)  # columns of the coefficient tables
RATES = ("p_hat", "q_hat", "r_hat")
W_D = 100.0  # m/s: the dimensional scale of the evaluation (coefficients do not depend on it
# beyond the V_reg regularisation, negligible at this scale)
RHO = RHO0  # kg/m^3: any density (the coefficients are referred to 1/2 rho V_f^2)

OGE_KEYS = [
    "hull.X1",
    "hull.X2",
    "hull.Z0",
    "hull.Z1",
    "hull.Z21",
    "hull.Z22",
    "hull.M1",
    "hull.M2",
]
ROTARY_KEYS = [
    f"hull.rotary.{n}[{i}]" for n in ("M11", "M33", "K11", "K12", "K33") for i in (0, 1)
]
GE_KEYS = [
    f"hull.ground.{c}[{m}][{n}]"
    for c in prm.GE_LETTER
    for m in range(3)
    for n in range(3)
    if not (c in prm.STRUCTURAL_ZEROS and m == 0)
] + [f"hull.ground.chi[{k}]" for k in range(4)]


# bounds where physics demands: the aerodynamic-centre shift zeta (Eq. chi) keeps the
# a.c. within about the rotor radius for unit-order increments
BOUNDS = {f"hull.ground.chi[{k}]": (-2.0, 2.0) for k in range(4)}


class TableError(ValueError):
    """A malformed identification table (names the column or row)."""


@dataclass
class Table:
    cond: np.ndarray  # (N, 7 + 3): the REQUIRED columns (radians converted) and rates
    data: dict  # coefficient name -> (N,) values
    ground: np.ndarray  # (N,) bool
    path: str = ""


# bounds of a physical table: a coefficient beyond COEFF_LIMIT (or a condition beyond its
# limit) is a unit or export error, not data, and would make the fit meaningless (RMS inf)
COEFF_LIMIT = 1e3
COND_LIMITS = {
    "alpha_deg": 360.0,
    "beta_x_deg": 360.0,
    "k": 1e3,
    "h_over_r": 1e6,
    "roll_deg": 360.0,
    "pitch_deg": 360.0,
    "gamma_deg": 360.0,
    "p_hat": 1e3,
    "q_hat": 1e3,
    "r_hat": 1e3,
}
MAX_ROWS = 1_000_000  # larger tables: subsample them first (time and memory grow with N)
MAX_BYTES = 256 * 2**20  # the file is read whole (bounded; never /dev/zero forever)


def _number(txt, row, col):
    try:
        v = float(txt)
    except ValueError:
        raise TableError(f"row {row}, column '{col}': not a number ({txt[:40]!r})") from None
    if not math.isfinite(v):
        raise TableError(f"row {row}, column '{col}': not finite ({txt[:40]!r})")
    return v


def _read_text(path):
    try:
        return read_text(path, MAX_BYTES).removeprefix("\ufeff")
    except OSError as exc:
        raise TableError(f"cannot read '{path}': {exc.strerror}") from None
    except TooLarge as exc:
        raise TableError(f"'{path}': {exc}; subsample the table") from None
    except NotUtf8 as exc:
        raise TableError(f"'{path}': {exc}; save the table as UTF-8 CSV") from None


def read_table(path) -> Table:
    import io

    text = _read_text(path)
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        header = next(reader, None)
        if header is None:
            raise TableError(f"'{path}': no data rows")
        names = [h.strip() for h in header]
        seen = set()
        for h in names:
            if h and h in seen:
                raise TableError(f"duplicate column '{h}' in the header")
            seen.add(h)
        col = {h: j for j, h in enumerate(names) if h}
        for c in REQUIRED:
            if c not in col:
                raise TableError(f"missing column '{c}'")
        present = [c for c in COEFFS if c in col]
        if not present:
            raise TableError("no coefficient column (any of " + ", ".join(COEFFS) + ")")
        wanted = [(c, col.get(c)) for c in REQUIRED + RATES] + [(c, col[c]) for c in present]
        values = array("d")  # flat, 8 bytes a number
        nrows = 0
        for fields in reader:
            if not fields or all(not x.strip() for x in fields):
                continue  # blank line
            i = reader.line_num  # row 1 is the header
            if len(fields) != len(names):
                raise TableError(f"row {i}: {len(fields)} fields, the header has {len(names)}")
            if nrows >= MAX_ROWS:
                raise TableError(f"'{path}': more than {MAX_ROWS} rows; subsample the table")
            vals = []
            for c, j in wanted:
                txt = fields[j].strip() if j is not None else ""
                if c == "h_over_r" and txt.lower() in ("", "inf", "oge"):
                    v = math.inf
                elif c in RATES and txt == "":
                    v = 0.0
                else:
                    v = _number(txt, i, c)
                    lim = COEFF_LIMIT if c in COEFFS else COND_LIMITS[c]
                    if abs(v) > lim:
                        raise TableError(
                            f"row {i}, column '{c}': {txt[:40]} is beyond the physical bound "
                            f"|{c}| <= {lim:g}"
                        )
                    if c == "h_over_r" and v <= 0:
                        raise TableError(f"row {i}, column 'h_over_r': must be > 0")
                    if c == "k" and v < 0:
                        raise TableError(f"row {i}, column 'k': must be >= 0")
                vals.append(v)
            values.extend(vals)
            nrows += 1
    except csv.Error as exc:
        raise TableError(f"'{path}', line {reader.line_num}: not a CSV table ({exc})") from None
    if not nrows:
        raise TableError(f"'{path}': no data rows")
    arr = np.frombuffer(values, dtype=float).reshape(nrows, len(wanted))
    nc = len(REQUIRED) + len(RATES)
    cond = np.ascontiguousarray(arr[:, :nc])
    data = {c: arr[:, nc + k].copy() for k, c in enumerate(present)}
    for j in (0, 1, 4, 5, 6):
        cond[:, j] = np.radians(cond[:, j])
    return Table(cond=cond, data=data, ground=np.isfinite(cond[:, 3]), path=str(path))


# rows the nonlinear solver sees at once; a larger stage is fitted on a fixed random subsample of
# this many rows, then refined by Gauss-Newton over all rows (evaluated in blocks of BLOCK_ROWS,
# so memory stays O(BLOCK_ROWS x parameters) whatever the table's length)
FIT_ROWS = 2000
BLOCK_ROWS = 4096


@njit_parallel
def _coefficients_kernel(cond, P, D, out):
    for i in prange(cond.shape[0]):
        al = cond[i, 0]
        bx = cond[i, 1]
        k = cond[i, 2]
        ph = cond[i, 4]
        th = cond[i, 5]
        V = k * W_D
        u = V * math.cos(al) * math.cos(bx)
        v = V * math.cos(al) * math.sin(bx)
        w = V * math.sin(al)
        Vf = math.sqrt(u * u + v * v + W_D * W_D)
        scale = 2.0 * Vf / D
        res = hull_loads(
            u,
            v,
            w,
            cond[i, 7] * scale,
            cond[i, 8] * scale,
            cond[i, 9] * scale,
            W_D + w,
            -math.sin(th),
            math.sin(ph) * math.cos(th),
            math.cos(ph) * math.cos(th),
            tau_of(cond[i, 3]),
            V * math.sin(cond[i, 6]),
            RHO,
            P,
        )
        out[i, _CX] = res.CX
        out[i, _CY] = res.CY
        out[i, _CZ] = res.CZ
        out[i, _CL] = res.Cl
        out[i, _CM] = res.Cm
        out[i, _CN] = res.Cn


def model_coefficients(P, cond):
    """(N, 6) hull coefficients of the model at the table's conditions."""
    P = np.ascontiguousarray(P, dtype=float)
    cond = np.ascontiguousarray(cond, dtype=float)
    out = np.empty((len(cond), 6))
    if len(cond):
        _coefficients_kernel(cond, P, float(P[prm.PI.D]), out)
    return out


def _index(key):
    """Dotted key with optional [i][j] -> (dotted, index tuple)."""
    base, _, rest = key.partition("[")
    idx = tuple(int(x) for x in ("[" + rest).replace("]", "").split("[")[1:]) if rest else ()
    return base, idx


def _apply(params, keys, x):
    over = {}
    for key, val in zip(keys, x):
        base, idx = _index(key)
        cur = over.get(base)
        if cur is None:
            cur = np.array(params.values[base], dtype=float).copy()
        if idx:
            cur[idx] = val
        else:
            cur = np.float64(val)
        over[base] = cur
    return params.with_overrides(over)


def _value(params, key):
    base, idx = _index(key)
    v = np.asarray(params.values[base], dtype=float)
    return float(v[idx]) if idx else float(v)


@dataclass
class StageResult:
    name: str
    keys: list
    values: np.ndarray
    stderr: np.ndarray
    undetermined: list
    correlated: list
    rms: dict
    maxerr: dict
    rows: int
    fitted_rows: int = 0  # rows the nonlinear solver saw (a subsample of a large stage)
    prior: np.ndarray = None  # the values before the fit

    def combined(self):
        """Undetermined keys the fit moved: only a combination of them is determined (e.g. only
        K33 - K11), so their values are written with the others to keep that combination."""
        if self.prior is None:
            return []
        return [
            k
            for k, v, p0 in zip(self.keys, self.values, self.prior)
            if k in self.undetermined and v != p0
        ]


@dataclass
class Fit:
    params: prm.VehicleParams
    stages: list = field(default_factory=list)
    envelope: dict = field(default_factory=dict)


class _Progress:
    """At most one progress line a second (plus the forced ones) to a callback."""

    def __init__(self, cb, every=1.0):
        import time

        self.cb, self.every, self.clock, self.last = cb, every, time.monotonic, -math.inf

    def __call__(self, msg, force=False):
        if self.cb is None:
            return
        now = self.clock()
        if force or now - self.last >= self.every:
            self.last = now
            self.cb(msg)


class _Problem:
    """Residuals and forward-difference Jacobians of one stage, by rows (in blocks)."""

    def __init__(self, params, keys, table, rows):
        self.params, self.keys = params, keys
        self.cols = list(table.data)
        self.cidx = [COEFFS.index(c) for c in self.cols]
        self.cond = np.ascontiguousarray(table.cond[rows])
        self.y = np.column_stack([table.data[c][rows] for c in self.cols])  # (n, ncols)
        self.n = len(self.cond)
        self.x0 = np.array([_value(params, k) for k in keys])
        self._slots = self._packed_slots()

    def _packed_slots(self):
        """P index of every key when P holds it as is (then P is built without re-validating
        the whole tree at every evaluation); None: go through params.with_overrides."""
        P0 = _apply(self.params, self.keys, self.x0).P
        slots = []
        for j in range(len(self.keys)):
            x = self.x0.copy()
            x[j] += 1e-3 * max(1.0, abs(x[j]))
            try:
                P1 = _apply(self.params, self.keys, x).P
            except prm.ParameterError:
                return None
            changed = np.flatnonzero(P1 != P0)
            if len(changed) != 1 or P1[changed[0]] != x[j]:
                return None
            slots.append(int(changed[0]))
        self._P0 = P0
        return np.array(slots, dtype=int)

    def packed(self, x):
        if self._slots is None:
            return _apply(self.params, self.keys, x).P
        P = self._P0.copy()
        P[self._slots] = x
        return P

    def coefficients(self, x, sel):
        return model_coefficients(self.packed(x), self.cond[sel])[:, self.cidx]

    def resid(self, x, sel):
        """Residuals of the rows sel, coefficient-major (all of the first coefficient, ...)."""
        return (self.coefficients(x, sel) - self.y[sel]).T.ravel()

    def jac(self, x, sel, which, h=1e-6):
        """Forward differences (as _jacobian) of resid(., sel) for the parameters `which`."""
        C0 = self.coefficients(x, sel)
        J = np.empty((C0.size, int(np.count_nonzero(which))))
        for col, i in enumerate(np.flatnonzero(which)):
            d = h * max(1.0, abs(x[i]))
            xi = x.copy()
            xi[i] += d
            J[:, col] = ((self.coefficients(xi, sel) - C0) / d).T.ravel()
        return C0, J

    def column_norms(self, x, which, say=None, what=""):
        """Norms of the Jacobian's columns over all rows (in blocks)."""
        ss = np.zeros(int(np.count_nonzero(which)))
        for b0 in range(0, self.n, BLOCK_ROWS):
            sel = slice(b0, min(b0 + BLOCK_ROWS, self.n))
            ss += np.sum(self.jac(x, sel, which)[1] ** 2, axis=0)
            if say:
                say(f"{what}: {sel.stop}/{self.n} rows")
        return np.sqrt(ss)

    def residual_stats(self, x):
        """Per-coefficient sum of squares and max |r| over all rows (in blocks)."""
        ss = np.zeros(len(self.cols))
        mx = np.zeros(len(self.cols))
        P = self.packed(x)
        for b0 in range(0, self.n, BLOCK_ROWS):
            sel = slice(b0, min(b0 + BLOCK_ROWS, self.n))
            r = model_coefficients(P, self.cond[sel])[:, self.cidx] - self.y[sel]
            ss += np.sum(r * r, axis=0)
            mx = np.maximum(mx, np.max(np.abs(r), axis=0))
        return ss, mx

    def accumulate(self, x, which, say=None, what=""):
        """Over all rows in blocks: R of the QR of [J r] (J^T J = R^T R, z = Q^T r), the
        squared-residual sum and the per-coefficient sum of squares and max |r|."""
        p = int(np.count_nonzero(which))
        Ra = np.zeros((0, p + 1))
        ss = np.zeros(len(self.cols))
        mx = np.zeros(len(self.cols))
        for b0 in range(0, self.n, BLOCK_ROWS):
            sel = slice(b0, min(b0 + BLOCK_ROWS, self.n))
            C0, J = self.jac(x, sel, which)
            r = C0 - self.y[sel]
            ss += np.sum(r * r, axis=0)
            mx = np.maximum(mx, np.max(np.abs(r), axis=0))
            Ra = np.linalg.qr(np.vstack([Ra, np.column_stack([J, r.T.ravel()])]), mode="r")
            if say:
                say(f"{what}: {sel.stop}/{self.n} rows")
        R = np.zeros((p, p))
        z = np.zeros(p)
        k = min(Ra.shape[0], p)
        R[:k] = Ra[:k, :p]
        z[:k] = Ra[:k, p]
        return R, z, float(ss.sum()), ss, mx


def _truncated_svd(R):
    U, sv, Vt = np.linalg.svd(R, full_matrices=False)
    tol = sv[0] * 1e-9 if sv.size else 0.0
    return U, sv, Vt, int(np.sum(sv > tol))


def _uncertainty(R, s2, keys_s, undetermined):
    """Standard errors of the fitted parameters (residual variance s2, R the triangular
    factor of J), the pairs correlated beyond 0.95, and the SVD's right singular vectors Vt
    and rank.  Along the directions the data does not determine (the null space of J) the
    largest parameters join ``undetermined`` (in place) with an infinite standard error."""
    _, sv, Vt, rank = _truncated_svd(R)
    inv = (Vt[:rank].T / sv[:rank] ** 2) @ Vt[:rank]
    stderr = np.sqrt(np.maximum(np.diag(inv) * s2, 0.0))
    for v in Vt[rank:]:
        for i in np.argsort(-np.abs(v))[:2]:
            if abs(v[i]) > 0.3 and keys_s[i] not in undetermined:
                undetermined.append(keys_s[i])
                stderr[i] = math.inf
    d = np.sqrt(np.maximum(np.diag(inv), 1e-300))
    corr = inv / np.outer(d, d)
    correlated = [
        (keys_s[i], keys_s[j], float(corr[i, j]))
        for i in range(len(keys_s))
        for j in range(i + 1, len(keys_s))
        if abs(corr[i, j]) > 0.95 and np.isfinite(stderr[i]) and np.isfinite(stderr[j])
    ]
    return stderr, correlated, Vt, rank


def _stage(name, params, keys, table, rows, progress=None):
    say = progress if progress is not None else _Progress(None)
    prob = _Problem(params, keys, table, rows)
    cols, n, x0 = prob.cols, prob.n, prob.x0
    say(f"{name}: {n} rows, {len(cols)} coefficients, {len(keys)} parameters", force=True)
    # parameters the data cannot see: a zero column of the Jacobian at the start (all rows;
    # the column norms of J are those of R)
    norms = prob.column_norms(x0, np.ones(len(keys), bool), say, f"{name}: sensitivities")
    seen = norms > 1e-10 * max(1.0, float(np.linalg.norm(norms)))
    keys_s = [k for k, s in zip(keys, seen) if s]
    undetermined = [k for k, s in zip(keys, seen) if not s]
    if len(keys_s) == 0:
        raise TableError(f"{name}: the table does not determine any parameter")
    ny = n * len(cols)
    if ny < len(keys_s):
        raise TableError(f"{name}: {ny} data values for {len(keys_s)} parameters: too few rows")

    def expand(xs):
        x = x0.copy()
        x[seen] = xs
        return x

    fit_rows = n
    if n > FIT_ROWS:
        sub = np.sort(np.random.default_rng(0).choice(n, FIT_ROWS, replace=False))
        fit_rows = FIT_ROWS
    else:
        sub = slice(None)
    iteration = [0]

    def resid_s(xs):
        return prob.resid(expand(xs), sub)

    def jac_s(xs):
        iteration[0] += 1
        say(
            f"{name}: iteration {iteration[0]}"
            + (f" on a {fit_rows}-row subsample" if fit_rows < n else "")
        )
        return prob.jac(expand(xs), sub, seen)[1]

    lo = np.array([BOUNDS.get(k, (-np.inf, np.inf))[0] for k in keys_s])
    hi = np.array([BOUNDS.get(k, (-np.inf, np.inf))[1] for k in keys_s])
    xs0 = np.clip(x0[seen], lo, hi)
    bounded = bool(np.isfinite(lo).any() or np.isfinite(hi).any())
    nfit = fit_rows * len(cols)
    method = "trf" if (bounded or nfit <= len(xs0)) else "lm"
    sol = least_squares(
        resid_s,
        xs0,
        jac=jac_s,
        method=method,
        bounds=(lo, hi) if method == "trf" else (-np.inf, np.inf),
        xtol=1e-14,
        ftol=1e-14,
        gtol=1e-14,
        max_nfev=200 * (len(xs0) + 1),
    )
    xs = sol.x
    R, z, cost, ss, mx = prob.accumulate(expand(xs), seen, say, f"{name}: residuals")
    if fit_rows < n:
        # all rows: Gauss-Newton from the subsample's optimum (the coefficients are linear in
        # every parameter but chi: one step, usually), each step kept only if it lowers J,
        # until the linear model predicts no further decrease
        passes = 0
        while passes < 12:
            U, sv, Vt, rank = _truncated_svd(R)
            w = (U[:, :rank].T @ z) / sv[:rank]
            if float(np.sum((w * sv[:rank]) ** 2)) <= 1e-9 * cost:
                break  # stationary: the linear model gains nothing
            step = Vt[:rank].T @ w
            for frac in (1.0, 0.5, 0.25, 0.125):  # backtracking where chi's nonlinearity bites
                passes += 1
                xn = np.clip(xs - frac * step, lo, hi)
                new = prob.accumulate(
                    expand(xn), seen, say, f"{name}: Gauss-Newton pass {passes} on all rows"
                )
                if new[2] < cost:
                    break
            else:
                break
            xs, (R, z, cost, ss, mx) = xn, new
    s2 = cost / max(ny - len(xs), 1)
    stderr, correlated, Vt, rank = _uncertainty(R, s2, keys_s, undetermined)
    if rank < len(xs):
        # no move along directions the data cannot see (the solver may wander along them):
        # their component is the prior's, kept only if the fit is no worse for it
        Vn = Vt[rank:]
        xp = np.clip(xs - Vn.T @ (Vn @ (xs - xs0)), lo, hi)
        ssp, mxp = prob.residual_stats(expand(xp))
        if float(ssp.sum()) <= cost * (1.0 + 1e-9) + 1e-300:
            xs, ss, mx = xp, ssp, mxp
    x = expand(xs)
    rms = {c: float(np.sqrt(ss[k] / n)) for k, c in enumerate(cols)}
    mxe = {c: float(mx[k]) for k, c in enumerate(cols)}
    if not (np.all(np.isfinite(x)) and all(math.isfinite(v) for v in rms.values())):
        raise TableError(
            f"{name}: the fit did not converge to finite values (check the table's units)"
        )
    se = np.full(len(keys), math.nan)
    se[seen] = stderr
    say(f"{name}: done, RMS " + ", ".join(f"{c} {v:.2e}" for c, v in rms.items()), force=True)
    return _apply(params, keys, x), StageResult(
        name,
        keys,
        x,
        se,
        undetermined,
        correlated,
        rms,
        mxe,
        int(n),
        fitted_rows=int(fit_rows),
        prior=x0,
    )


def identify(table: Table, params: prm.VehicleParams, progress=None) -> Fit:
    """Fit the stages; progress(msg) (optional) gets a line now and then on long fits."""
    say = _Progress(progress)
    fit = Fit(params=params)
    c = table.cond
    fit.envelope = {
        "alpha_deg": [float(np.degrees(c[:, 0].min())), float(np.degrees(c[:, 0].max()))],
        "k": [float(c[:, 2].min()), float(c[:, 2].max())],
        "h_over_r": (
            [float(c[table.ground, 3].min()), float(c[table.ground, 3].max())]
            if table.ground.any()
            else None
        ),
        "roll_deg": [float(np.degrees(c[:, 4].min())), float(np.degrees(c[:, 4].max()))],
        "pitch_deg": [float(np.degrees(c[:, 5].min())), float(np.degrees(c[:, 5].max()))],
        "gamma_deg": [float(np.degrees(c[:, 6].min())), float(np.degrees(c[:, 6].max()))],
        "rows": int(len(c)),
    }
    oge = ~table.ground
    has_rates = np.any(c[:, 7:10] != 0.0)
    p = params
    if oge.any():
        keys = OGE_KEYS + (ROTARY_KEYS if has_rates else [])
        p, st = _stage("out of ground effect", p, keys, table, oge, say)
        fit.stages.append(st)
    if table.ground.any():
        p, st = _stage("ground effect", p, GE_KEYS, table, table.ground, say)
        fit.stages.append(st)
    fit.params = p
    return fit


def override_tree(fit: Fit, source: str) -> dict:
    """The fitted leaves as a vehicle.yaml-shaped tree ({value, unit, source})."""
    tree = {}
    for st in fit.stages:
        combined = st.combined()
        bases = sorted(
            {_index(k)[0] for k in st.keys if k not in st.undetermined or k in combined}
        )
        for base in bases:
            node = tree
            parts = base.split(".")
            for part in parts[:-1]:
                node = node.setdefault(part, {})
            unit = next(u for k, u, *_ in prm.SCHEMA if k == base)
            val = np.asarray(fit.params.values[base], dtype=float)
            node[parts[-1]] = {
                "value": val.tolist() if val.ndim else float(val),
                "unit": unit,
                "source": f"fitted by shroudfan-sim identify ({st.name}) to {source}, "
                f"RMS " + ", ".join(f"{c} {v:.2e}" for c, v in st.rms.items()),
            }
    tree.update(_envelope_leaves(fit, source))  # the sim flags conditions outside the data
    return tree


def _envelope_leaves(fit, source):
    e = fit.envelope
    src = f"range of the data of shroudfan-sim identify ({source})"
    return {
        "envelope": {
            "identified_k_max": {"value": max(e["k"][1], 1e-3), "unit": "1", "source": src},
            "identified_alpha": {
                "value": [math.radians(e["alpha_deg"][0]), math.radians(e["alpha_deg"][1])],
                "unit": "rad",
                "source": src,
            },
        }
    }


def report_markdown(fit: Fit, source: str) -> str:
    lines = [f"# Identification report: {source}", "", "## Envelope covered by the data", ""]
    for k, v in fit.envelope.items():
        lines.append(f"- {k}: {v}")
    for st in fit.stages:
        lines += ["", f"## Stage: {st.name} ({st.rows} rows)", ""]
        if 0 < st.fitted_rows < st.rows:
            lines += [
                f"Fitted on a random subsample of {st.fitted_rows} of the {st.rows} rows (seed "
                "0), then "
                "refined by Gauss-Newton on all rows; RMS, max and standard errors are over "
                "all rows.",
                "",
            ]
        lines += ["| coefficient | RMS | max |", "|---|---|---|"]
        lines += [f"| {c} | {st.rms[c]:.3e} | {st.maxerr[c]:.3e} |" for c in st.rms]
        lines += ["", "| parameter | value | standard error |", "|---|---|---|"]
        for k, v, s in zip(st.keys, st.values, st.stderr):
            if k in st.undetermined:
                continue
            lines.append(f"| {k} | {v:.6g} | {s:.2e} |")
        combined = st.combined()
        alone = [k for k in st.undetermined if k not in combined]
        if alone:
            lines += [
                "",
                "Not determined by the data (left at their prior values): " + ", ".join(alone),
            ]
        if combined:
            lines += [
                "",
                "Determined only in combination with each other (the fitted combination is "
                "written; "
                "the individual values are arbitrary): " + ", ".join(combined),
            ]
        if st.correlated:
            lines += [
                "",
                "Strongly correlated pairs (|rho| > 0.95): "
                + "; ".join(f"{a} ~ {b} ({r:+.3f})" for a, b, r in st.correlated),
            ]
    return "\n".join(lines) + "\n"
