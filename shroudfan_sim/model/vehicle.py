"""User-facing Python API over the compiled kernels: build states and environments,
evaluate loads (one condition or a batch), integrate, and turn output rows into dicts."""

from __future__ import annotations

import math

import numpy as np

from . import dynamics
from . import ground as gnd
from .frames import dcm_from_quat, euler_from_quat, inclined_ground_normal, quat_from_euler
from .params import VehicleParams, free_rotor, load
from .slots import ENV, EULER_STATE, GROUND, OUT, STATE, flag_names  # noqa: F401 (flag_names re-exported)

OI = OUT.I


def make_env(
    ground=None,
    wind_ned=(0.0, 0.0, 0.0),
    altitude=0.0,
    force_body=(0.0, 0.0, 0.0),
    moment_body=(0.0, 0.0, 0.0),
):
    """Environment row (slots.ENV): wind (NED, m/s), ground plane (slots.GROUND; default
    none), the altitude of the NED origin above sea level (m) and an external disturbance
    force (N) and moment (N m) in body axes."""
    E = np.zeros(ENV.N)
    E[ENV.slice("wind")] = wind_ned
    E[ENV.slice("ground")] = gnd.none() if ground is None else ground
    E[ENV.I.altitude] = altitude
    E[ENV.slice("ext_force")] = force_body
    E[ENV.slice("ext_moment")] = moment_body
    return E


def make_state(
    position_ned=(0.0, 0.0, 0.0),
    velocity_body=(0.0, 0.0, 0.0),
    euler=(0.0, 0.0, 0.0),
    rates=(0.0, 0.0, 0.0),
):
    """13-state (slots.STATE): NED position, body velocity, 3-2-1 Euler angles -> quaternion,
    rates."""
    x = np.zeros(STATE.N)
    x[STATE.slice("position")] = position_ned
    x[STATE.slice("velocity")] = velocity_body
    x[STATE.slice("quat")] = quat_from_euler(*euler)
    x[STATE.slice("rates")] = rates
    return x


def euler_state_from_quat_state(x):
    """13-state (quaternion) to the paper's 12-state Euler form (slots.EULER_STATE)."""
    xe = np.zeros(EULER_STATE.N)
    xe[EULER_STATE.slice("velocity")] = x[STATE.slice("velocity")]
    xe[EULER_STATE.slice("euler")] = euler_from_quat(*x[STATE.slice("quat")])
    xe[EULER_STATE.slice("rates")] = x[STATE.slice("rates")]
    xe[EULER_STATE.slice("position")] = x[STATE.slice("position")]
    return xe


def condition(
    speed=0.0,
    alpha=0.0,
    beta_x=0.0,
    roll=0.0,
    pitch=0.0,
    heading=0.0,
    h_over_r=None,
    epsilon=0.0,
    sink_rate=None,
    rates=(0.0, 0.0, 0.0),
    R=None,
):
    """State and environment of the paper's aerodynamic condition.

    Body velocity (u, v, w) = V (cos a cos bx, cos a sin bx, sin a).  The ground, if
    h_over_r is given, is a plane inclined by epsilon about north (the paper's
    lambda = (0, sin eps, cos eps) in the inertial frame) at h = (h/R) R below the c.g.
    along its normal (R: the rotor radius, m, e.g. ``vehicle.params.R``; required in ground
    effect).  sink_rate (m/s, positive when the height decreases) sets
    V sin(gamma) = -sink_rate; by default the ground is fixed, so that hdot follows from
    the vehicle's own velocity.
    """
    ca, sa = math.cos(alpha), math.sin(alpha)
    vb = (speed * ca * math.cos(beta_x), speed * ca * math.sin(beta_x), speed * sa)
    x = make_state(velocity_body=vb, euler=(roll, pitch, heading), rates=rates)
    if h_over_r is None or not math.isfinite(h_over_r):
        return x, make_env()
    if R is None:
        raise TypeError("condition(): R (the rotor radius, m) is required in ground effect")
    n = inclined_ground_normal(epsilon)
    G = gnd.at_height(h_over_r * R, n)
    if sink_rate is not None:
        # give the plane the velocity that makes hdot = -sink_rate exactly
        C = np.array(dcm_from_quat(*x[STATE.slice("quat")])).reshape(3, 3)
        vned = C @ x[STATE.slice("velocity")]
        G[GROUND.slice("velocity")] = vned - sink_rate * n
    return x, make_env(G)


class Vehicle:
    """The flight model of one vehicle type (parameters packed once)."""

    def __init__(self, params: VehicleParams | None = None, shrouded: bool = True):
        self.params = params if params is not None else load()
        self.shrouded = shrouded
        self.P = self.params.P.copy() if shrouded else free_rotor(self.params)

    def condition(self, **kw):
        """``condition(...)`` with this vehicle's rotor radius."""
        return condition(R=self.params.R, **kw)

    # -- single condition --------------------------------------------------------------
    def evaluate(self, x, controls, env):
        """Loads and state derivative of one vehicle (13-state form): (out_row, xdot)."""
        OUT, XD = self.evaluate_batch(
            np.atleast_2d(x), np.atleast_2d(controls), np.atleast_2d(env)
        )
        return OUT[0], XD[0]

    def loads(self, x, controls, env) -> dict:
        return outputs_to_dict(self.evaluate(x, controls, env)[0])

    # -- batches: leading dimension N ----------------------------------------------------
    def evaluate_batch(self, X, U, E):
        """Loads and derivatives of N vehicles in the 13-state (quaternion) form."""
        return self._evaluate(dynamics.evaluate_batch, X, U, E)

    def evaluate_euler_batch(self, X, U, E):
        """Paper's 12-state Euler form (u, v, w, phi, theta, psi, p, q, r, x, y, z)."""
        return self._evaluate(dynamics.evaluate_euler_batch, X, U, E)

    def _evaluate(self, kernel, X, U, E):
        X = np.ascontiguousarray(X, dtype=float)
        U = np.ascontiguousarray(np.broadcast_to(U, (X.shape[0], dynamics.NCTRL)), dtype=float)
        E = np.ascontiguousarray(np.broadcast_to(E, (X.shape[0], dynamics.NENV)), dtype=float)
        OUT = np.zeros((X.shape[0], dynamics.NOUT))
        XD = np.zeros_like(X)
        kernel(X, U, E, self.P, OUT, XD)
        return OUT, XD

    def step_batch(self, X, U, E, dt, nsteps=1):
        """Advance in place (X and E are modified: the deck moves with its rates)."""
        OUT = np.zeros((X.shape[0], dynamics.NOUT))
        dynamics.step_batch(X, U, E, self.P, float(dt), int(nsteps), OUT)
        return OUT

    def simulate(self, x0, controls, env, dt, duration):
        """Integrate one vehicle with held controls; returns (times, states (n+1, 13))."""
        n = int(round(duration / dt))
        X = np.array(x0, dtype=float).reshape(1, -1)
        U = np.array(controls, dtype=float).reshape(1, -1)
        E = np.array(env, dtype=float).reshape(1, -1)
        traj = np.zeros((n + 1, dynamics.NSTATE))
        traj[0] = X[0]
        OUT = np.zeros((1, dynamics.NOUT))
        for i in range(n):
            dynamics.step_batch(X, U, E, self.P, float(dt), 1, OUT)
            traj[i + 1] = X[0]
        return np.arange(n + 1) * dt, traj


def _f(o, name):
    return float(o[OI[name]])


def _v(o, group):
    return [float(v) for v in o[OUT.slice(group)]]


def outputs_to_dict(o) -> dict:
    """A nested dict (SI units, body axes of the paper) of one output row, read by slot name."""
    return {
        "k": _f(o, "k"),
        "tau": _f(o, "tau"),
        "h_over_r": _f(o, "h_over_r"),
        "height_m": _f(o, "height"),
        "hdot_mps": _f(o, "hdot"),
        "ground_normal_body": _v(o, "lambda"),
        "airspeed_mps": _f(o, "airspeed"),
        "alpha_rad": _f(o, "alpha"),
        "beta_x_rad": _f(o, "beta_x"),
        "w_D_mps": _f(o, "w_D"),
        "V_f_mps": _f(o, "V_f"),
        "density_kgpm3": _f(o, "density"),
        "hull": {
            "coefficients": {
                n: _f(o, "hull_coef_" + n) for n in ("CX", "CY", "CZ", "Cl", "Cm", "Cn")
            },
            "force_N": _v(o, "hull_force"),
            "moment_Nm": _v(o, "hull_moment"),
        },
        "rotors": {
            "CT": _f(o, "rot_CT"),
            "CQ": _f(o, "rot_CQ"),
            "lambda_i": _f(o, "rot_lambda_i"),
            "w_i_mps": _f(o, "rot_w_i"),
            "thrust_N": _f(o, "rot_thrust"),
            "torque_Nm": _f(o, "rot_torque"),
            "power_W": _f(o, "rot_power"),
            "force_N": _v(o, "rot_force"),
            "moment_Nm": _v(o, "rot_moment"),
            "image_strength": _f(o, "rot_image_strength"),
            "dynamic_ground_effect_dCT": _f(o, "rot_dCT_dynamic"),
            "max_blade_aoa_rad": _f(o, "rot_max_aoa"),
            "upper": _rotor_dict(o, "rot_upper_"),
            "lower": _rotor_dict(o, "rot_lower_"),
        },
        "total": {
            "force_N": _v(o, "total_force"),
            "moment_Nm": _v(o, "total_moment"),
        },
        "contact": {
            "force_N": _v(o, "contact_force"),
            "moment_Nm": _v(o, "contact_moment"),
            "points": int(o[OI.contact_points]),
            "normal_force_N": _f(o, "contact_normal_force"),
        },
        "flags": flag_names(o[OI.flags]),
    }


def _rotor_dict(o, prefix):
    return {
        "force_N": _v(o, prefix + "force"),
        "moment_Nm": _v(o, prefix + "moment"),
        "CT": _f(o, prefix + "CT"),
        "CQ": _f(o, prefix + "CQ"),
        "thrust_N": _f(o, prefix + "thrust"),
        "torque_Nm": _f(o, prefix + "torque"),
        "power_W": _f(o, prefix + "power"),
    }
