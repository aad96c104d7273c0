"""The analytic plant: n independent DC-motor joints of eq. (1), integrated by RK4 (ROS-free).

The command is held over each sample (zero-order hold); the disturbances are evaluated at
every RK4 stage, so time-varying disturbances are integrated, not sampled.
"""

import numpy as np

from absmc_common.timing import ns_to_s
from arm_sim.errors import ArmSimError


class AnalyticJointPlant:
    """n DC-motor joints of eq. (1) with injected disturbances.

    Parameters
    ----------
    model : absmc_common.motor_model.MotorJointModel
        True motor and joint coefficients, n joints.
    disturbances : arm_sim.disturbances.DisturbanceSet
        Injected d2 (rad/s²), d3 (V) and torque (N·m) per joint.
    initial_state : array_like, shape (3, n)
        Rows q (rad), dq (rad/s), i (A).
    period_ns : int
        Sample period Ts in ns.
    substeps : int
        RK4 steps per sample (>= 1).
    inertia : array_like, shape (n,), optional
        Mt in kg·m², to turn torque disturbances into accelerations.
    """

    def __init__(self, model, disturbances, initial_state, period_ns, substeps=4,
                 inertia=None):
        if substeps < 1:
            raise ArmSimError(f'substeps must be >= 1, got {substeps!r}')
        self.model = model
        self.disturbances = disturbances
        self.period_ns = int(period_ns)
        self.substeps = int(substeps)
        n = model.joint_count
        state = np.array(initial_state, dtype=float)
        if state.shape != (3, n):
            raise ArmSimError(f'initial state: expected shape (3, {n}), got {state.shape}')
        self.state = state
        self.step_index = 0
        if disturbances.has('torque') and inertia is None:
            raise ArmSimError('torque disturbances need the joint inertia Mt')
        self._inverse_inertia = None if inertia is None else 1.0 / np.asarray(inertia, float)

    @property
    def joint_count(self):
        """Number of joints n."""
        return self.model.joint_count

    @property
    def time_ns(self):
        """Time of the current sample in ns."""
        return self.step_index * self.period_ns

    def d2_total(self, t):
        """Acceleration disturbance in rad/s² at time t (s): d2 plus torque/Mt, shape (n,)."""
        d2 = self.disturbances.evaluate('d2', t)
        if self._inverse_inertia is not None and self.disturbances.has('torque'):
            d2 = d2 + self.disturbances.evaluate('torque', t) * self._inverse_inertia
        return d2

    def true_disturbance(self):
        """True lumped disturbances at the current sample, as the NDO should estimate them.

        Returns
        -------
        ndarray, shape (2, n)
            Row 0: D2 in rad/s²; row 1: D3 = -d3/L in A/s.
        """
        t = ns_to_s(self.time_ns)
        d3 = self.disturbances.evaluate('d3', t)
        return np.vstack((self.d2_total(t), -d3 / self.model.inductance))

    def _derivative(self, state, u, t):
        m = self.model
        q, dq, i = state
        d3 = self.disturbances.evaluate('d3', t)
        return np.vstack((
            dq,
            m.a * i - m.b * dq + m.c * np.sin(q) + self.d2_total(t),
            m.f(dq, i) + m.g * (u - d3),
        ))

    def step(self, command):
        """Apply the voltage command over one sample and advance to the next sample.

        Parameters
        ----------
        command : array_like, shape (n,)
            Motor voltages in V, held over [t_k, t_k+1].

        Raises
        ------
        ArmSimError
            When the command has the wrong length or a non-finite value; the state is then
            left unchanged.
        """
        u = np.asarray(command, dtype=float)
        if u.shape != (self.joint_count,) or not np.all(np.isfinite(u)):
            raise ArmSimError(
                f'command: expected {self.joint_count} finite voltages, got {command!r}')
        h = self.period_ns * 1e-9 / self.substeps
        t0 = ns_to_s(self.time_ns)
        x = self.state
        for sub in range(self.substeps):
            t = t0 + sub * h
            k1 = self._derivative(x, u, t)
            k2 = self._derivative(x + 0.5 * h * k1, u, t + 0.5 * h)
            k3 = self._derivative(x + 0.5 * h * k2, u, t + 0.5 * h)
            k4 = self._derivative(x + h * k3, u, t + h)
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        self.state = x
        self.step_index += 1
