"""ArduPilot's servo PWM -> the vehicle's four controls, through the swashplate geometry the
parameter file configures (the inverse of ArduPilot's mixer).

ArduPilot's dual-rotor heli (FRAME_CLASS 11, ``AP_MotorsHeli_Dual``, H_DUAL_MODE 2) mixes its
roll, pitch, yaw and collective outputs into two swashplates (libraries/AP_Motors/
AP_MotorsHeli_Dual.cpp, ``get_swashplate``): both take the same roll and pitch cyclic (with
H_YAW_SCALER 0) and the collective ``c_k = f * (COLk_MAX - COLk_MIN) / 1000 + (COLk_MIN - 1000)
/ 1000`` (f in 0..1) plus ``+-0.45 H_DCP_SCALER yaw`` (+ on swashplate 1).  Each swashplate
(AP_MotorsHeli_Swash.cpp) gives servo i the value ``v_i = 0.45 (R_i roll + P_i pitch) + C_i c``
(``+ 0.5`` on servos 1-2 of H1), ``R_i = s cos(a_i + 90 - phase)``, ``P_i = s cos(a_i - phase)``
for a servo at azimuth a_i (deg from the nose; H3_120: -60, 60, 180; H3_140: -45, 45 with
s = sqrt 2, 180; H4_90: -90, 90, 180, 0; H4_45: -45, 45, -135, 135; H3: H_SWn_H3_SVk_POS;
H1: roll, pitch and collective on servos 1, 2, 3), then ``out = 2 v - 1`` (asin-linearised
with H_SWn_LIN_SVO), ``pwm = 1500 + 500 out`` and the servo's trim and reversal
(SRV_Channels::set_output_pwm_trimmed: ``PWM = TRIM +- (pwm - 1500)``, within 1000-2000).

The bridge inverts each step: PWM -> out -> v, the 3x3 (or 4x3, least squares) mixer solved
for (roll, pitch, c), c -> f per swashplate, and f -> blade pitch through H_COL_ANG_MIN/MAX
(deg at f = 0 and 1).  The vehicle's controls (paper, de Divitiis; model/rotors.py) are then

    lateral_cyclic        = roll  / (H_CYC_MAX / 4500) * cyclic_limit_A
    longitudinal_cyclic   = pitch / (H_CYC_MAX / 4500) * cyclic_limit_B
    collective            = (theta_1 + theta_2) / 2
    differential_collective = (theta_1 - theta_2) / 2

with roll, pitch the mean of the two swashplates' (full ArduPilot cyclic, H_CYC_MAX, is the
vehicle's full cyclic of config/vehicle.yaml), theta_k the blade pitch of swashplate k;
swashplate 1 drives the rotor that delta_P > 0 pitches up, whose reaction yaws the vehicle
right (rotors.py), so ArduPilot's yaw right (+) is the model's delta_P > 0.  Signs: ArduPilot's
roll + is right wing down and pitch + nose up, as the model's delta_A > 0 and delta_B > 0.

The rotor speed control (H_RSC, servo 8, function 31) does not set the rotor speed: the model's
rotors turn at the governed speed of the vehicle file.  While its output (0 at SERVO8_MIN, 1
at SERVO8_MAX) is below half of H_RSC_SETPOINT (the rotors not yet run up, or stopped) the
collective is held at H_COL_ZERO_THRST (no rotor thrust), the differential collective at 0."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.params import CONTROL_NAMES
from ..model.schema import ParameterError

# ArduPilot's swashplate types (H_SW_TYPE, AP_MotorsHeli_Swash.h)
H3, H1, H3_140, H3_120, H4_90, H4_45 = range(6)
TYPE_NAMES = {H3: "H3", H1: "H1", H3_140: "H3_140", H3_120: "H3_120", H4_90: "H4_90",
              H4_45: "H4_45"}
RSC_CHANNEL = 8  # servo 8: the rotor speed control of a dual heli (get_motor_mask)
# ArduPilot's parameter defaults the bridge needs when a file omits them (AP_MotorsHeli*.cpp)
DEFAULTS = {
    "H_SW_TYPE": H3_120, "H_SW2_TYPE": H3_120, "H_SW_COL_DIR": 0, "H_SW2_COL_DIR": 0,
    "H_SW_LIN_SVO": 0, "H_SW2_LIN_SVO": 0, "H_SW_PHANG": 0.0, "H_SW2_PHANG": 0.0,
    "H_SW_H3_SV1_POS": -60.0, "H_SW_H3_SV2_POS": 60.0, "H_SW_H3_SV3_POS": 180.0,
    "H_SW2_H3_SV1_POS": -60.0, "H_SW2_H3_SV2_POS": 60.0, "H_SW2_H3_SV3_POS": 180.0,
    "H_COL_MIN": 1250.0, "H_COL_MAX": 1750.0, "H_COL2_MIN": 1250.0, "H_COL2_MAX": 1750.0,
    "H_COL_ANG_MIN": -10.0, "H_COL_ANG_MAX": 10.0, "H_COL_ZERO_THRST": 0.0,
    "H_CYC_MAX": 2500.0, "H_DUAL_MODE": 0, "H_YAW_SCALER": 1.0, "H_RSC_SETPOINT": 70.0,
    "FRAME_CLASS": 1, "SERVO8_MIN": 1100.0, "SERVO8_MAX": 1900.0,
}


def _servo_angles(kind, p, pre):
    """[(roll factor, pitch factor, collective factor, offset)] of a swashplate's servos."""
    phase = max(-30.0, min(30.0, p[pre + "PHANG"]))

    def ang(scale, a, c):
        r = scale * math.cos(math.radians(a + 90.0 - phase)) * 0.45
        return (r, scale * math.cos(math.radians(a - phase)) * 0.45, c, 0.0)

    if kind == H1:
        a, b = ang(1.0, -90.0, 0.0), ang(1.0, 0.0, 0.0)
        return [a[:3] + (0.5,), b[:3] + (0.5,), (0.0, 0.0, 1.0, 0.0)]
    if kind == H3:
        return [ang(1.0, p[f"{pre}H3_SV{k}_POS"], 1.0) for k in (1, 2, 3)]
    table = {
        H3_140: ((math.sqrt(2), -45.0), (math.sqrt(2), 45.0), (1.0, 180.0)),
        H3_120: ((1.0, -60.0), (1.0, 60.0), (1.0, 180.0)),
        H4_90: ((1.0, -90.0), (1.0, 90.0), (1.0, 180.0), (1.0, 0.0)),
        H4_45: ((1.0, -45.0), (1.0, 45.0), (1.0, -135.0), (1.0, 135.0)),
    }
    if kind not in table:
        raise ParameterError(f"{pre}TYPE = {kind}: not a swashplate type (0-5)")
    return [ang(s, a, 1.0) for s, a in table[kind]]


@dataclass
class Swashplate:
    """One swashplate's servo channels (1-based), mixer and servo trims/reversals."""

    kind: int
    channels: tuple
    factors: np.ndarray  # (n, 3): roll, pitch, collective factor of each servo
    offsets: np.ndarray  # (n,)
    trims: np.ndarray
    reversed: np.ndarray  # (n,) +1 or -1
    col_reversed: bool
    linear: bool

    def __post_init__(self):
        self._solve = np.linalg.pinv(self.factors)  # exact inverse of a three-servo plate

    def forward(self, roll, pitch, coll):
        """PWM of the servos for (roll, pitch, swash collective c) (ArduPilot's mixer)."""
        if self.col_reversed:
            coll = 1.0 - coll
        out = 2.0 * (self.factors @ np.array([roll, pitch, coll]) + self.offsets) - 1.0
        if self.linear:
            out = np.arcsin(0.766044 * np.clip(out, -1.0, 1.0)) * 1.145916
        pwm = np.floor(1500.0 + 500.0 * out)
        return np.clip(self.trims + self.reversed * (pwm - 1500.0), 1000.0, 2000.0)

    def inverse(self, pwm):
        """(roll, pitch, c) from the servos' PWM (least squares for a four-servo plate)."""
        out = self.reversed * (np.asarray(pwm, dtype=float) - self.trims) / 500.0
        if self.linear:
            out = np.sin(out / 1.145916) / 0.766044
        v = 0.5 * (out + 1.0) - self.offsets
        roll, pitch, coll = self._solve @ v
        if self.col_reversed:
            coll = 1.0 - coll
        return float(roll), float(pitch), float(coll)


def swashplate(p, k):
    """Swashplate k (1 or 2) of parameters p: servos 1-3 (and 7 for H4) or 4-6 (and 8)."""
    pre = "H_SW_" if k == 1 else "H_SW2_"
    kind = int(p[pre + "TYPE"])
    rows = _servo_angles(kind, p, pre)
    chans = (1, 2, 3, 7) if k == 1 else (4, 5, 6, 8)
    chans = chans[: len(rows)]
    return Swashplate(
        kind=kind,
        channels=chans,
        factors=np.array([r[:3] for r in rows]),
        offsets=np.array([r[3] for r in rows]),
        trims=np.array([p.get(f"SERVO{c}_TRIM", 1500.0) for c in chans]),
        reversed=np.array([-1.0 if p.get(f"SERVO{c}_REVERSED", 0) else 1.0 for c in chans]),
        col_reversed=bool(p[pre + "COL_DIR"]),
        linear=bool(p[pre + "LIN_SVO"]),
    )


class ControlMap:
    """PWM of ArduPilot's servo outputs -> the vehicle's controls (rad, CONTROL_NAMES order)."""

    def __init__(self, parm, control_limits):
        p = dict(DEFAULTS)
        p.update(parm)
        if int(p["FRAME_CLASS"]) != 11 or int(p["H_DUAL_MODE"]) != 2:
            raise ParameterError(
                "the bridge flies ArduPilot's coaxial dual heli: FRAME_CLASS 11 with "
                f"H_DUAL_MODE 2 (got FRAME_CLASS {p['FRAME_CLASS']:g}, "
                f"H_DUAL_MODE {p['H_DUAL_MODE']:g})"
            )
        for k in (1, 2):
            if int(p["H_SW_TYPE" if k == 1 else "H_SW2_TYPE"]) in (H4_90, H4_45):
                raise ParameterError("four-servo swashplates use servo 8, the rotor speed "
                                     "control of a dual heli: choose an H3 or H1 type")
        self.p = p
        self.swash = (swashplate(p, 1), swashplate(p, 2))
        self.col_range = [
            (p["H_COL_MIN"], p["H_COL_MAX"]), (p["H_COL2_MIN"], p["H_COL2_MAX"])
        ]
        for lo, hi in self.col_range:
            if not hi > lo:
                raise ParameterError(f"collective PWM range {lo:g}-{hi:g}: MAX must exceed MIN")
        self.ang = (math.radians(p["H_COL_ANG_MIN"]), math.radians(p["H_COL_ANG_MAX"]))
        self.cyc_max = p["H_CYC_MAX"] / 4500.0
        self.zero_thrust = math.radians(p["H_COL_ZERO_THRST"])
        self.rsc_running = 0.5 * p["H_RSC_SETPOINT"] / 100.0
        self.rsc_range = (p["SERVO8_MIN"], p["SERVO8_MAX"])
        lim = np.asarray(control_limits, dtype=float)
        self.cyclic_limit = (float(lim[0, 1]), float(lim[1, 1]))
        self.names = CONTROL_NAMES

    def _fraction(self, c, k):
        lo, hi = self.col_range[k]
        return (c - (lo - 1000.0) / 1000.0) / ((hi - lo) / 1000.0)

    def controls(self, pwm):
        """The four controls (rad) and the rotor speed control's output (0..1) from the
        servo PWM array (index 0 = servo 1)."""
        key = bytes(np.asarray(pwm, dtype=np.uint16))
        if key != getattr(self, "_key", None):  # (a 200 Hz loop sends each output twice)
            self._key, self._last = key, self._controls(np.asarray(pwm, dtype=float))
        u, rsc = self._last
        return u.copy(), rsc

    def _controls(self, pwm):
        rp, theta = [], []
        for k, sw in enumerate(self.swash):
            roll, pitch, c = sw.inverse(pwm[[ch - 1 for ch in sw.channels]])
            rp.append((roll, pitch))
            f = self._fraction(c, k)
            theta.append(self.ang[0] + f * (self.ang[1] - self.ang[0]))
        roll = 0.5 * (rp[0][0] + rp[1][0])
        pitch = 0.5 * (rp[0][1] + rp[1][1])
        lo, hi = self.rsc_range
        rsc = (pwm[RSC_CHANNEL - 1] - lo) / (hi - lo)
        u = np.array([
            roll / self.cyc_max * self.cyclic_limit[0],
            pitch / self.cyc_max * self.cyclic_limit[1],
            0.5 * (theta[0] + theta[1]),
            0.5 * (theta[0] - theta[1]),
        ])
        if rsc < self.rsc_running:
            u[2], u[3] = self.zero_thrust, 0.0
        return u, rsc

    def pwm(self, roll, pitch, collective, yaw, dcp=None):
        """ArduPilot's servo PWM (16) of its outputs (roll, pitch, yaw in -1..1 with the cyclic
        limit H_CYC_MAX / 4500, collective f in 0..1) and a running rotor: the forward mixer
        (AP_MotorsHeli_Dual::move_actuators with H_YAW_SCALER 0), for tests and checks."""
        dcp = self.p.get("H_DCP_SCALER", 0.25) if dcp is None else dcp
        pwm = np.full(16, 1500.0)
        for k, sw in enumerate(self.swash):
            lo, hi = self.col_range[k]
            c = collective * (hi - lo) / 1000.0 + (lo - 1000.0) / 1000.0
            c += (0.45 if k == 0 else -0.45) * dcp * yaw
            pwm[[ch - 1 for ch in sw.channels]] = sw.forward(roll, pitch, c)
        lo, hi = self.rsc_range
        pwm[RSC_CHANNEL - 1] = lo + (hi - lo) * self.p["H_RSC_SETPOINT"] / 100.0
        return pwm
