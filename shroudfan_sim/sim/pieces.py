"""The pieces SimCore.step cuts its integration into (``Pieces``, a part of
sim.simcore.SimCore): each piece ends at the next possible command timeout, deck rate
change, environment sample or sensor sample.  Where the cuts are IMU samples alone (the IMU
at 200 Hz cuts each 10 ms publish period of 400 Hz steps in two), the pieces are one engine
call (dynamics.step_sampled) that records the state and the loads at each sample, and the
IMU measures them in one call (Imu.sample_series): the same steps, samples, draws and
diagnostics, bit for bit, as a call per piece (test_simcore_sampling).

Pure model code: no ROS here.
"""

from __future__ import annotations

import math

import numpy as np

from ..model import dynamics
from ..model.slots import STATE


class Pieces:
    """SimCore.step's pieces and its runs of IMU samples (on SimCore's attributes: engine,
    sensors, X, U, U_cmd, E, OUT, steps, t, dt, the command timeout, the deck, the
    environment and sensor schedules)."""

    # the IMU's samples taken inside the integration call (step's _imu_run); False: a call
    # per sample, as before (the same results: test_simcore_sampling)
    fuse_samples = True

    def _piece(self, t, k, kd, sensor_next):
        """At most k steps from t, cut at the next possible command timeout, the deck's rate
        change (kd steps; None: none held), the next environment sample and sensor_next."""
        if self.command_timeout > 0 and not self.in_failsafe:
            left = self.command_timeout - (t - self.last_command_t)
            k = max(1, min(k, int(left / self.dt) + 1))
        if kd is not None:
            k = min(k, kd)
        if self._env_sources():
            k = min(k, self._steps_to(self._env_next, t))
        if sensor_next < math.inf:
            k = min(k, self._steps_to(sensor_next, t))
        return k

    def _steps_to(self, t_next, t):
        """Steps from t up to t_next (at least one)."""
        return max(1, int(math.ceil((t_next - t) / self.dt - 1e-9)))

    def _env_sources(self):
        return (
            self.ship is not None
            or self.wind is not None
            or self._wind_override is not None
            or self.flight_deck is not None
        )

    def _imu_run(self, k, left):
        """When the piece of k steps from t ends at a sample of the IMU and the actuators
        stay: the pieces ``step`` would take one by one from there while each ends at a sample
        of the IMU alone, and the one after, as one engine call that takes the IMU's samples
        inside it (Imu.sample_series), their diagnostics in order; the other sensors due at
        the end sample after it.  Returns the steps taken; 0 when not so, or when a figure on
        the way diverges (``step`` then takes the pieces one by one from the same state, as it
        did before)."""
        imu = self._imu
        if imu is None or not self.fuse_samples:
            return 0
        others = min((o.next_time for o in self._other_sensors), default=math.inf)
        imu_next = imu.next_time
        t = (self.steps + k) * self.dt
        if imu_next > t + 1e-9 or self.engine.moves(self.U, self.U_cmd):
            return 0
        at, total = [k], k  # the pieces' ends (steps from now) at the IMU's samples
        env = self._env_sources()
        while total < left and t + 1e-9 < others:
            # what step's next round would do at t before its piece: nothing that changes the
            # world (a command timeout, the deck's decay, an environment sample) may fall here
            if self.command_timeout > 0 and not self.in_failsafe:
                if t - self.last_command_t > self.command_timeout:
                    break
            if self.deck.acts_at(t) or (env and t >= self._env_next - 1e-9):
                break
            imu_next = imu.after(t)
            total += self._piece(t, left - total, self.deck.steps_until(t), min(imu_next, others))
            t = (self.steps + total) * self.dt
            if imu_next > t + 1e-9:
                break  # (a piece that ends elsewhere: the last of the call)
            at.append(total)
        return self._run_sampled(at, total)

    def _run_sampled(self, at, total):
        """``total`` steps in one engine call with the IMU sampled after each piece end in
        ``at`` (steps from now); 0 and the state as it was when a figure diverges."""
        n = len(at)
        ns = n if at[-1] == total else n + 1  # the figures step would judge (the end's last)
        b = self._sampled
        if b is None or len(b[0]) < n:
            b = self._sampled = (
                np.zeros(n + 8, dtype=np.int64), np.empty((n + 8, STATE.N)),
                np.empty((n + 8, dynamics.NOUT)), np.empty((n + 9, 3)),
                np.empty_like(self.X), np.empty_like(self.E), np.empty_like(self.OUT),
            )
        ats, XS, OS, HS, X0, E0, OUT0 = b
        ats[:n] = at
        X0[...], E0[...], OUT0[...] = self.X, self.E, self.OUT
        self.engine.step_sampled(self.X, self.U[None], self.E, self.OUT, total, ats, n, XS, OS, HS)
        figures = HS[:ns].tolist()
        eng = self.engine
        if self.beyond_envelope or any(
            f[0] == 0.0 or f[1] > eng.speed_max or f[2] > eng.rate_max for f in figures
        ):  # (else every figure is inside the envelope: nothing to judge or count)
            if any(eng.reason_of(f[0] != 0.0, f[1], f[2]) for f in figures):
                self.X[...], self.E[...], self.OUT[...] = X0, E0, OUT0
                return 0
            for f in figures:  # (the envelope diagnostic as step's pieces set it)
                self._divergence(f[0] != 0.0, f[1], f[2])
        steps, dt = self.steps, self.dt
        self._imu.sample_series([(steps + a) * dt for a in at], XS[:n], OS[:n], self.sensors.mass)
        self.steps += total
        self.t = self.steps * dt
        self._sensor_next = self.sensors.next_time
        if self.t >= self._sensor_next - 1e-9:  # the others due at the end
            self._sample_sensors()
        return total
