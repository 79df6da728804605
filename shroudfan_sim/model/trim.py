"""Trim of straight flight in and out of ground effect, over flat or inclined ground.

Unknowns: roll, pitch and the four controls (delta_A, delta_B, delta_C, delta_P).  Given:
speed V, flight-path angle gamma, heading psi, height h/R (or out of ground effect) and
ground inclination epsilon (the ground rotated about the inertial x axis, paper's
lambda = (0, sin eps, cos eps)).  The inertial velocity V (cos g cos psi, cos g sin psi,
-sin g) fixes the body velocity for each attitude, and the six accelerations of Eqs.
(motion equations) with p = q = r = 0 must vanish: a square system, solved as a bounded
least-squares problem (controls inside their limits) with a Jacobian from one batched
evaluation, warm-started along sweeps.

A solution is a trim only if it is physically attainable: the hull rim and the landing
gear must clear the ground at that attitude and height (paper, Results: "at h/R = 1 the
peripheral parts of the airframe can touch the ground for certain pitch angles, thus the
trim results to be feasible in a more limited speed range"), the rotors must stay in the
normal working state, and the shaft power must not exceed the engines' 3 x 14 hp.
Otherwise the result names why (TrimResult.infeasible, one of OUTCOMES each) and says it
in words (TrimResult.reason); ``envelope_end`` reads a sweep's end and its cause.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace

import numpy as np
from scipy.optimize import brentq, least_squares

from . import dynamics
from . import ground as gnd
from .contact import contact_points
from .frames import euler_to_dcm, inclined_ground_normal
from .params import PI
from .slots import CONTROL_NAMES, CONTROLS, ENV, EULER_STATE, EULER_STATE_NAMES, OUT
from .vehicle import Vehicle, condition, flag_names, make_env, outputs_to_dict

OI = OUT.I
_COLLECTIVE = CONTROLS.I.collective
RESIDUAL_TOL = 1e-7  # m/s^2 and rad/s^2: an equilibrium to this accuracy
# the named outcomes of a trim that is not attainable (TrimResult.infeasible), in the order a
# result lists them: the ground stopping the attitude first (a solve that ends with the rim on
# the ground is stopped by it: the attitude it needs lies beyond the rim), then the
# equilibrium's own failure, then what makes an equilibrium unattainable
RIM_CONTACT = "rim_contact"
GEAR_CONTACT = "gear_contact"
CONTROL_LIMIT = "control_limit"
NO_CONVERGENCE = "no_convergence"
POWER_LIMIT = "power_limit"
ROTOR_STATE = "rotor_state"
OUTCOMES = {
    RIM_CONTACT: "the hull rim would touch the ground or deck at the trimmed attitude",
    GEAR_CONTACT: "a landing-gear foot would touch the ground or deck at the trimmed attitude",
    CONTROL_LIMIT: "no equilibrium inside the control limits",
    NO_CONVERGENCE: "no equilibrium found, the controls inside their limits",
    POWER_LIMIT: "more shaft power than the engines give",
    ROTOR_STATE: "the rotors outside the normal working state",
}
# m: a point this close to the plane is on it (a solve stopped by the ground ends with the rim
# at the surface, where the contact force begins, within millimetres: 0.000 m at h/R = 1)
CONTACT_TOL = 1e-3
# the u, v, w, p, q, r rows of the Euler-form derivative: the six accelerations
_ACC_ROWS = [*range(*EULER_STATE.spans["velocity"]), *range(*EULER_STATE.spans["rates"])]
_JAC_STEPS = np.full(6, 1e-6)  # central-difference steps of the Jacobian (rad)
# Newton's method (_newton), tried from each start before least_squares: at most this many
# iterations, steps halved down to NEWTON_MIN_STEP, done at a residual norm of NEWTON_POLISHED
# (m/s^2, rad/s^2; least_squares with xtol 1e-14 ends at 1e-16-1e-14)
NEWTON_ITERATIONS = 30
NEWTON_MIN_STEP = 1.0 / 64.0
NEWTON_POLISHED = 1e-13


@dataclass
class TrimCondition:
    speed: float = 0.0  # m/s
    h_over_r: float | None = None  # None or inf: out of ground effect
    epsilon: float = 0.0  # rad, ground inclination about the inertial x axis
    gamma: float = 0.0  # rad, flight-path angle (climb > 0)
    heading: float = 0.0  # rad
    altitude: float = 0.0  # m above sea level (ISA density)
    # m/s, steady wind velocity in NED (the air's motion over the ground or deck: a wind from
    # the north is (-W, 0, 0)); speed, gamma and heading stay those of the inertial velocity
    wind: tuple = (0.0, 0.0, 0.0)

    @property
    def in_ground_effect(self):
        return self.h_over_r is not None and math.isfinite(self.h_over_r)


@dataclass
class TrimResult:
    condition: TrimCondition
    converged: bool  # a physically attainable trim
    equilibrium_found: bool  # the equations of motion are satisfied
    reason: str
    controls: np.ndarray  # rad, (delta_A, delta_B, delta_C, delta_P)
    euler: np.ndarray  # rad, (phi, theta, psi)
    residual: float  # norm of the six accelerations
    power_W: float = math.nan
    power_available_W: float = math.nan
    k: float = math.nan
    lambda_i: float = math.nan
    hull_CL: float = math.nan
    hull_CD: float = math.nan
    hull_pitch_moment_Nm: float = math.nan
    clearance_m: float = math.inf  # lowest point of the vehicle (rim or foot) above the ground
    flags: list = field(default_factory=list)
    rim_clearance_m: float = math.inf  # lowest point of the hull rim above the ground
    gear_clearance_m: float = math.inf  # lowest landing-gear foot above the ground
    infeasible: list = field(default_factory=list)  # OUTCOMES names: why it is not a trim
    state: np.ndarray = None  # paper's 12-state Euler form at the trim
    env: np.ndarray = None
    loads: dict = None

    def to_dict(self):
        c = asdict(self.condition)
        d = {
            "condition": c,
            "converged": bool(self.converged),
            "equilibrium_found": bool(self.equilibrium_found),
            "reason": self.reason,
            "controls": dict(zip(CONTROL_NAMES, map(float, self.controls))),
            "attitude": {
                "roll": float(self.euler[0]),
                "pitch": float(self.euler[1]),
                "yaw": float(self.euler[2]),
            },
            "residual": float(self.residual),
            "power_W": float(self.power_W),
            "power_available_W": float(self.power_available_W),
            "k": float(self.k),
            "lambda_i": float(self.lambda_i),
            "hull": {
                "CL": float(self.hull_CL),
                "CD": float(self.hull_CD),
                "pitch_moment_Nm": float(self.hull_pitch_moment_Nm),
            },
            "clearance_m": float(self.clearance_m),
            "rim_clearance_m": float(self.rim_clearance_m),
            "gear_clearance_m": float(self.gear_clearance_m),
            "flags": list(self.flags),
            "infeasible": list(self.infeasible),
        }
        if self.state is not None:
            d["state"] = dict(zip(EULER_STATE_NAMES, map(float, self.state)))
        return d


def trim_environment(vehicle: Vehicle, cond: TrimCondition):
    """Environment of a trim: the vehicle at the NED origin, the ground plane (fixed) at
    h = (h/R) R below it along the inclined normal."""
    wind = tuple(float(w) for w in cond.wind)
    if not cond.in_ground_effect:
        return make_env(altitude=cond.altitude, wind_ned=wind)
    n = inclined_ground_normal(cond.epsilon)
    return make_env(
        gnd.at_height(cond.h_over_r * vehicle.params.R, n), altitude=cond.altitude, wind_ned=wind
    )


def trim_state(cond: TrimCondition, phi, theta):
    C = euler_to_dcm(phi, theta, cond.heading)
    cg, sg = math.cos(cond.gamma), math.sin(cond.gamma)
    v_ned = cond.speed * np.array([cg * math.cos(cond.heading), cg * math.sin(cond.heading), -sg])
    x = np.zeros(EULER_STATE.N)
    x[EULER_STATE.slice("velocity")] = C.T @ v_ned
    x[EULER_STATE.slice("euler")] = (phi, theta, cond.heading)
    return x


def clearances(vehicle: Vehicle, euler, h, normal_ned):
    """(rim, gear): the height above the ground plane of the lowest point of the hull's outer
    rim and of the lowest landing-gear foot at this attitude, the c.g. at h above the plane
    along its normal (m; inf out of ground effect).  The points are the simulator's contact
    points (contact.contact_points: the rim sampled where the contact kernels sample it), and
    a body point b lies at depth b . lambda - h with lambda = C^T n the plane normal in body
    axes (contact._clearance), so a trim reports the rim on the ground exactly when the
    simulator's rim would feel the deck."""
    if not math.isfinite(h):
        return math.inf, math.inf
    gear, rim = contact_points(vehicle.params.values)
    lam = euler_to_dcm(*euler).T @ np.asarray(normal_ned, dtype=float)
    return h - float(np.max(rim @ lam)), h - float(np.max(gear @ lam))


def rim_clearance(vehicle: Vehicle, euler, h, normal_ned):
    """Height above the ground plane of the lowest point of the vehicle - the hull's outer
    rim or a landing-gear foot - at this attitude, the c.g. at h above the plane (m)."""
    return min(clearances(vehicle, euler, h, normal_ned))


class _Problem:
    """Residual and batched Jacobian of the trim equations in z = (phi, theta, controls)."""

    def __init__(self, vehicle: Vehicle, cond: TrimCondition):
        self.veh = vehicle
        self.cond = cond
        self.env = trim_environment(vehicle, cond)
        self.E = np.ascontiguousarray(np.broadcast_to(self.env, (2 * len(_JAC_STEPS), ENV.N)))

    def states(self, Z):
        """The 12-states of the rows of Z (trim_state of each row's attitude: made once per
        distinct (phi, theta), the Jacobian's control steps share the attitude of z)."""
        Z = np.asarray(Z, dtype=float)
        X = np.empty((len(Z), EULER_STATE.N))
        made = {}
        for i, (phi, theta) in enumerate(Z[:, :2].tolist()):
            x = made.get((phi, theta))
            if x is None:
                x = made[(phi, theta)] = trim_state(self.cond, phi, theta)
            X[i] = x
        return X, Z[:, 2:6]

    def evaluate(self, Z):
        X, U = self.states(Z)
        OUT = np.zeros((len(X), dynamics.NOUT))
        XD = np.zeros_like(X)
        if len(X) > len(self.E):
            self.E = np.ascontiguousarray(np.broadcast_to(self.env, (len(X), ENV.N)))
        dynamics.evaluate_euler_batch(X, np.ascontiguousarray(U), self.E, self.veh.P, OUT, XD)
        return OUT, XD

    def fun(self, z):
        return self.evaluate(z[None])[1][0, _ACC_ROWS]

    def jac(self, z):
        h = _JAC_STEPS
        Z = np.vstack([z + np.diag(h), z - np.diag(h)])
        XD = self.evaluate(Z)[1][:, _ACC_ROWS]
        return ((XD[:6] - XD[6:]) / (2 * h)[:, None]).T

    def fun_jac(self, z):
        """fun(z) and jac(z) from one batched evaluation (the same rows, the same numbers)."""
        h = _JAC_STEPS
        XD = self.evaluate(np.vstack([z, z + np.diag(h), z - np.diag(h)]))[1][:, _ACC_ROWS]
        return XD[0], ((XD[1:7] - XD[7:]) / (2 * h)[:, None]).T


def _newton(prob: _Problem, z0, lo, hi):
    """Newton's method on the square system of the six accelerations from z0, each step
    halved until the residual norm falls, the trial point and its Jacobian in one batched
    evaluation: (z, residual norm) once the norm is below NEWTON_POLISHED (or stops falling
    below RESIDUAL_TOL), None when a step would leave the bounds (strictly inside them),
    meets a singular Jacobian or finds no equilibrium in NEWTON_ITERATIONS."""
    z = z0
    r, J = prob.fun_jac(z)
    nr = float(np.linalg.norm(r))
    for _ in range(NEWTON_ITERATIONS):
        if nr < NEWTON_POLISHED:
            return z, nr
        try:
            dz = np.linalg.solve(J, -r)
        except np.linalg.LinAlgError:
            return None
        t = 1.0
        while True:
            zt = z + t * dz
            if not (np.all(zt > lo) and np.all(zt < hi)):  # (NaN fails too)
                return None
            rt, Jt = prob.fun_jac(zt)
            nt = float(np.linalg.norm(rt))
            if nt < nr:
                break
            t *= 0.5
            if t < NEWTON_MIN_STEP:  # no descent: the round-off floor, or no root near
                return (z, nr) if nr < RESIDUAL_TOL else None
        z, r, J, nr = zt, rt, Jt, nt
    return (z, nr) if nr < RESIDUAL_TOL else None


def _guess(vehicle: Vehicle, cond: TrimCondition):
    ht = hover(vehicle, cond.h_over_r if cond.in_ground_effect else None)
    c = ht.collective if ht.converged else 0.5 * sum(vehicle.params.control_limits[_COLLECTIVE])
    # pitch nose-down into the wind: a rough drag/weight balance
    th = -math.atan(0.0012 * cond.speed**2)
    return np.array([0.0, th, 0.0, 0.0, c, 0.0])


def trim(vehicle: Vehicle, cond: TrimCondition, guess=None, _continuation=True) -> TrimResult:
    """Trim one condition; ``guess`` (phi, theta, dA, dB, dC, dP) warm-starts the solve.
    Without a guess, a failed direct solve is retried by continuation from hover."""
    prob = _Problem(vehicle, cond)
    lim = vehicle.params.control_limits
    lo = np.array([-1.4, -1.4, *lim[:, 0]])
    hi = np.array([1.4, 1.4, *lim[:, 1]])
    starts = [np.asarray(guess, dtype=float)] if guess is not None else []
    starts.append(_guess(vehicle, cond))
    best = None
    for z0 in starts:
        z0 = np.clip(z0, lo + 1e-9, hi - 1e-9)
        # Newton first (a few batched evaluations); its equilibrium is taken only when it is
        # an attainable trim, else least_squares solves from the same start as it always did
        quick = _newton(prob, z0, lo, hi)
        if quick is not None:
            found = _result(vehicle, prob, cond, *quick, lo, hi)
            if found.converged:
                return found
        sol = least_squares(
            prob.fun,
            z0,
            jac=prob.jac,
            bounds=(lo, hi),
            x_scale="jac",
            xtol=1e-14,
            ftol=1e-14,
            gtol=1e-14,
            max_nfev=200,
        )
        r = float(np.linalg.norm(sol.fun))
        if best is None:
            best = (sol.x, r)  # without an equilibrium, report the first start's end
        if r < RESIDUAL_TOL:  # (the warm start: continuity along a sweep)
            best = (sol.x, r)
            break
    z, res = best
    if res >= RESIDUAL_TOL and guess is None and cond.speed > 4.0 and _continuation:
        # continuation from hover along the same condition, warm-starting each step
        g = None
        for V in np.linspace(0.0, cond.speed, int(math.ceil(cond.speed / 4.0)) + 1)[:-1]:
            step = trim(
                vehicle,
                replace(cond, speed=float(V)),
                g,
                _continuation=False,
            )
            if step.equilibrium_found:
                g = np.array([*step.euler[:2], *step.controls])
        if g is not None:
            return trim(vehicle, cond, g, _continuation=False)
    return _result(vehicle, prob, cond, z, res, lo, hi)


def _result(vehicle, prob, cond, z, res, lo, hi):
    OUT, _ = prob.evaluate(z[None])
    out = OUT[0]
    x12 = trim_state(cond, z[0], z[1])
    loads = outputs_to_dict(out)
    euler = np.array([z[0], z[1], cond.heading])
    n = inclined_ground_normal(cond.epsilon)
    h = cond.h_over_r * vehicle.params.R if cond.in_ground_effect else math.inf
    rim_clear, gear_clear = clearances(vehicle, euler, h, n)
    p_av = vehicle.params.power_available
    power = out[OI.rot_power]
    flags = flag_names(out[OI.flags])
    CL, CD, Mh = _hull_wind_coefficients(vehicle, out, euler, cond)
    equilibrium = res < RESIDUAL_TOL
    at_limit = [
        CONTROL_NAMES[i - 2] + (" at max" if z[i] > hi[i] - 1e-7 else " at min")
        for i in range(2, 6)
        if z[i] > hi[i] - 1e-7 or z[i] < lo[i] + 1e-7
    ]
    why = {}  # outcome name -> its words, in the order of OUTCOMES
    attitude = f"at pitch {math.degrees(z[1]):.1f} deg, roll {math.degrees(z[0]):.1f} deg"
    if rim_clear <= CONTACT_TOL:
        why[RIM_CONTACT] = (
            f"the rim would touch: the hull rim {rim_clear:+.3f} m from the ground {attitude}"
        )
    if gear_clear <= CONTACT_TOL:
        why[GEAR_CONTACT] = (
            f"a landing-gear foot would touch: the lowest foot {gear_clear:+.3f} m from the "
            f"ground {attitude}"
        )
    if not equilibrium:
        if at_limit:
            why[CONTROL_LIMIT] = "controls at their limits (" + ", ".join(at_limit) + ")"
        else:
            why[NO_CONVERGENCE] = f"no equilibrium found (residual {res:.2e})"
    if power > p_av:
        why[POWER_LIMIT] = (
            f"required power {power / 1000:.1f} kW above the {p_av / 1000:.1f} kW available "
            "(3 x 14 hp)"
        )
    if "outside_normal_working_state" in flags or "vortex_ring_state" in flags:
        why[ROTOR_STATE] = (
            "outside the normal working state of the rotors ("
            + ", ".join(
                f for f in flags if f in ("outside_normal_working_state", "vortex_ring_state")
            )
            + ")"
        )
    converged = equilibrium and not why
    if converged and at_limit:
        reason = "trimmed with " + ", ".join(at_limit)
    else:
        reason = "; ".join(why.values())
    return TrimResult(
        condition=cond,
        converged=converged,
        equilibrium_found=equilibrium,
        reason=reason,
        controls=z[2:6].copy(),
        euler=euler,
        residual=res,
        power_W=power,
        power_available_W=p_av,
        k=out[OI.k],
        lambda_i=out[OI.rot_lambda_i],
        hull_CL=CL,
        hull_CD=CD,
        hull_pitch_moment_Nm=out[OI.hull_moment_M],
        clearance_m=min(rim_clear, gear_clear),
        flags=flags,
        rim_clearance_m=rim_clear,
        gear_clearance_m=gear_clear,
        infeasible=list(why),
        state=x12,
        env=prob.env,
        loads=loads,
    )


def _hull_wind_coefficients(vehicle, out, euler, cond):
    """Hull lift and drag coefficients referred to (1/2) rho V_f^2 S, in the vertical plane of
    the air-relative velocity (lift up, drag against it; in still air at V = 0 lift is
    vertical)."""
    C = euler_to_dcm(*euler)
    F = C @ out[OUT.slice("hull_force")]
    cg, sg = math.cos(cond.gamma), math.sin(cond.gamma)
    v_air = cond.speed * np.array(
        [cg * math.cos(cond.heading), cg * math.sin(cond.heading), -sg]
    ) - np.asarray(cond.wind, dtype=float)
    va = float(np.linalg.norm(v_air))
    vhat = v_air / va if va > 1e-9 else np.array([1.0, 0.0, 0.0])
    up = np.array([0.0, 0.0, -1.0])
    lift_dir = up - (up @ vhat) * vhat
    lift_dir /= np.linalg.norm(lift_dir)
    qd = 0.5 * out[OI.density] * out[OI.V_f] ** 2 * vehicle.P[PI.S]
    drag = -(F @ vhat) if va > 1e-9 else 0.0
    return float(F @ lift_dir / qd), float(drag / qd), float(out[OI.hull_moment_M])


def sweep(vehicle: Vehicle, speeds, h_over_r=None, epsilon=0.0, gamma=0.0, heading=0.0):
    """Trims along a speed sweep, each warm-started from the previous equilibrium."""
    results = []
    guess = None
    for V in speeds:
        cond = TrimCondition(
            speed=float(V), h_over_r=h_over_r, epsilon=epsilon, gamma=gamma, heading=heading
        )
        res = trim(vehicle, cond, guess)
        if res.equilibrium_found:
            guess = np.array([*res.euler[:2], *res.controls])
        results.append(res)
    return results


@dataclass
class EnvelopeEnd:
    """Where a speed sweep's envelope ends and why: ``last_speed`` the highest speed up to
    which every trim from the sweep's first speed is attainable (None: not even the first),
    ``next_speed`` the first one that is not (None: the whole sweep trims), ``causes`` its
    OUTCOMES names (the first is the cause, in the order of OUTCOMES) and ``reason`` its
    words; the pitch and the rim's clearance at the last
    attainable trim."""

    last_speed: float | None
    next_speed: float | None
    causes: list
    reason: str
    last_pitch_deg: float = math.nan
    last_rim_clearance_m: float = math.nan

    @property
    def cause(self):
        return self.causes[0] if self.causes else None

    def to_dict(self):
        return {
            "last_speed_mps": self.last_speed,
            "next_speed_mps": self.next_speed,
            "cause": self.cause,
            "causes": list(self.causes),
            "reason": self.reason,
            "last_pitch_deg": float(self.last_pitch_deg),
            "last_rim_clearance_m": float(self.last_rim_clearance_m),
        }

    def text(self):
        if self.next_speed is None:
            return f"trims to the end of the sweep ({self.last_speed:g} m/s)"
        head = (
            "no trim at the first speed"
            if self.last_speed is None
            else f"ends after {self.last_speed:g} m/s (pitch {self.last_pitch_deg:.1f} deg, "
            f"rim {self.last_rim_clearance_m:.3f} m above the ground)"
        )
        return f"{head}; at {self.next_speed:g} m/s: {self.cause}: {self.reason}"


def envelope_end(results) -> EnvelopeEnd:
    """The end of the envelope of a sweep's results (in the sweep's speed order)."""
    last = None
    for r in results:
        if not r.converged:
            return EnvelopeEnd(
                None if last is None else last.condition.speed,
                r.condition.speed,
                list(r.infeasible),
                r.reason,
                math.nan if last is None else math.degrees(last.euler[1]),
                math.nan if last is None else last.rim_clearance_m,
            )
        last = r
    if last is None:
        return EnvelopeEnd(None, None, [], "empty sweep")
    return EnvelopeEnd(
        last.condition.speed,
        None,
        [],
        "",
        math.degrees(last.euler[1]),
        last.rim_clearance_m,
    )


# --- hover helpers (level attitude, vertical balance by the collective alone) -----------
@dataclass
class HoverTrim:
    converged: bool
    collective: float
    power_W: float
    rotor_thrust_N: float
    hull_lift_N: float
    lambda_i: float
    reason: str = ""


class _Vertical:
    """vertical_force of one vehicle at one condition as a function of the collective: the
    state and environment made once, each call one compiled evaluation (the same numbers
    as Vehicle.evaluate of the same rows)."""

    def __init__(self, vehicle: Vehicle, h_over_r=None, speed_axial=0.0):
        x, E = condition(
            speed=abs(speed_axial),
            alpha=-np.sign(speed_axial) * np.pi / 2 if speed_axial else 0.0,
            h_over_r=h_over_r,
            R=vehicle.params.R,
        )
        self.X, self.E, self.P = x[None].copy(), E[None].copy(), vehicle.P
        self.U = np.zeros((1, CONTROLS.N))
        self.XD = np.zeros_like(self.X)

    def __call__(self, collective):
        """(upward force N, output row)."""
        self.U[0, _COLLECTIVE] = collective
        OUT = np.zeros((1, dynamics.NOUT))
        dynamics.evaluate_batch(self.X, self.U, self.E, self.P, OUT, self.XD)
        return -OUT[0, OI.total_force_Z], OUT[0]


def vertical_force(vehicle: Vehicle, collective, h_over_r=None, speed_axial=0.0):
    """Upward force (N) of hull + rotors at level attitude; speed_axial > 0 climbs."""
    return _Vertical(vehicle, h_over_r, speed_axial)(collective)


def hover(vehicle: Vehicle, h_over_r=None, weight=None) -> HoverTrim:
    """Collective that balances the weight in hover (level attitude, V = 0)."""
    W = vehicle.params.values["mass.weight"] if weight is None else weight
    lo, hi = vehicle.params.control_limits[_COLLECTIVE]
    vertical = _Vertical(vehicle, h_over_r)
    f = lambda c: vertical(c)[0] - W  # noqa: E731
    flo, fhi = f(lo), f(hi)
    if flo > 0 or fhi < 0:
        return HoverTrim(
            False,
            float("nan"),
            float("nan"),
            float("nan"),
            float("nan"),
            float("nan"),
            "collective at its limit: the weight cannot be balanced",
        )
    c = brentq(f, lo, hi, xtol=1e-12)
    _, out = vertical(c)
    return HoverTrim(
        True, c, out[OI.rot_power], out[OI.rot_thrust], -out[OI.hull_force_Z], out[OI.rot_lambda_i]
    )


def collective_for_power(vehicle: Vehicle, power, h_over_r=None):
    """Collective at which the rotors absorb ``power`` (W) in hover at level attitude."""
    lo, hi = vehicle.params.control_limits[_COLLECTIVE]
    lo = max(lo, 0.0)
    vertical = _Vertical(vehicle, h_over_r)

    def f(c):
        return vertical(c)[1][OI.rot_power] - power

    return brentq(f, lo, hi, xtol=1e-12)


def thrust_ratio_equal_power(vehicle: Vehicle, h_over_r, collective=0.20):
    """Rotor thrust T(h)/T_inf at the power the rotors absorb out of ground effect at
    ``collective`` (the form of Cheeseman-Bennett and of the flight tests of Fig. 9a)."""
    _, out = vertical_force(vehicle, collective, None)
    p_ref, t_ref = out[OI.rot_power], out[OI.rot_thrust]
    c = collective_for_power(vehicle, p_ref, h_over_r)
    _, out_h = vertical_force(vehicle, c, h_over_r)
    return out_h[OI.rot_thrust] / t_ref
