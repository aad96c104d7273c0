"""The analytic plant: n independent DC-motor joints of eq. (1), integrated by RK4 (ROS-free).

The command is held over each sample (zero-order hold); the disturbances are evaluated at
every RK4 stage, so time-varying disturbances are integrated, not sampled.
"""

import abc
import math

import numpy as np

from absmc_common.timing import ns_to_s
from arm_sim.errors import ArmSimError
from arm_sim.friction import stick_slip_substep


def checked_command(command, joint_count):
    """The command as a float array, or ArmSimError if it is not joint_count finite values.

    Every plant checks its command with this before touching its state, so a rejected
    command leaves the plant as it was.
    """
    u = np.asarray(command, dtype=float)
    if u.shape != (joint_count,) or not np.isfinite(u).all():
        raise ArmSimError(f'command: expected {joint_count} finite voltages, got {command!r}')
    return u


LIMIT_ACTIONS = ('clamp', 'reject')


class DriveLimits:
    """The drive's command limit and the plant's physical range, per joint (ROS-free).

    Parameters
    ----------
    command_limit : array_like, shape (n,)
        Largest |voltage| the drive applies, in V (> 0).
    action : {'clamp', 'reject'}
        For a command beyond the limit: 'clamp' saturates each joint at +-command_limit, as
        a drive does; 'reject' refuses the whole command and applies 0 V over the sample.
    current_limit : array_like, shape (n,)
        |current| in A above which the plant has left its physical range.
    position_limits : tuple of two arrays of shape (n,), optional
        (lower, upper) joint positions in rad beyond which (by more than POSITION_MARGIN)
        the plant has left its physical range; None for joints without limits.

    Attributes
    ----------
    limited_commands, out_of_range_samples : int
        Commands beyond the limit, and samples whose state was out of range.
    last_limited : ndarray or None
        The last command beyond the limit, as sent.
    first_out_of_range : str or None
        What was out of range first, and at which sample.
    """

    POSITION_MARGIN = 0.1   # rad: PyBullet's limit constraints are soft, not a hard stop

    def __init__(self, command_limit, action='clamp', current_limit=None,
                 position_limits=None):
        if action not in LIMIT_ACTIONS:
            raise ArmSimError(f'command_limit_action {action!r}: expected one of '
                              + ', '.join(LIMIT_ACTIONS))
        self.command_limit = np.asarray(command_limit, dtype=float)
        if not np.all(self.command_limit > 0):
            raise ArmSimError(f'command_limit: expected positive voltages, got '
                              f'{self.command_limit.tolist()}')
        self.action = action
        self.current_limit = (np.full(self.command_limit.shape, np.inf)
                              if current_limit is None
                              else np.asarray(current_limit, dtype=float))
        self.position_limits = position_limits
        # The 1 kHz path tests against these (bounds with the margin, computed once).
        self._position_bounds = None if position_limits is None else (
            np.asarray(position_limits[0], dtype=float) - self.POSITION_MARGIN,
            np.asarray(position_limits[1], dtype=float) + self.POSITION_MARGIN)
        self.limited_commands = 0
        self.out_of_range_samples = 0
        self.last_limited = None
        self.first_out_of_range = None

    def limit(self, u):
        """The voltages (n,) applied for the checked command ``u`` (n,), in V."""
        limit = self.command_limit
        if (np.abs(u) <= limit).all():
            return u
        self.limited_commands += 1
        self.last_limited = u.copy()
        if self.action == 'clamp':
            return np.clip(u, -limit, limit)
        return np.zeros_like(u)

    def check(self, state, sample):
        """Count ``state`` (3, n) of sample ``sample`` if it is out of range; True if not."""
        q, _, i = state
        # Fast path (every sample): a NaN fails every comparison, so a finite sum and
        # currents within their bound mean a finite state in range.
        bounds = self._position_bounds
        if (math.isfinite(state.sum()) and (np.abs(i) <= self.current_limit).all()
                and (bounds is None or ((q >= bounds[0]).all() and (q <= bounds[1]).all()))):
            return True
        reason = None
        if not np.isfinite(state).all():
            reason = 'a non-finite state'
        elif np.any(np.abs(i) > self.current_limit):
            reason = (f'|current| {np.max(np.abs(i)):.6g} A above the bound '
                      f'{self.current_limit.tolist()} A')
        elif self.position_limits is not None:
            lower, upper = self.position_limits
            margin = self.POSITION_MARGIN
            if np.any(q < lower - margin) or np.any(q > upper + margin):
                reason = f'a joint beyond its position limits by more than {margin} rad'
        if reason is None:
            return True
        self.out_of_range_samples += 1
        if self.first_out_of_range is None:
            self.first_out_of_range = f'{reason} at sample {sample}'
        return False


class Plant(abc.ABC):
    """The plant contract: what every arm_sim plant offers its node and the offline runner.

    Every plant (AnalyticJointPlant, pybullet_plant.PyBulletSingleLinkPlant,
    dual_arm_plant.DualArmPlant) has

    - ``joint_count`` (n), ``period_ns`` (Ts in ns), ``step_index`` (k) and ``time_ns``;
    - ``state``: the true state, shape (3, n), rows q (rad), dq (rad/s), i (A), settable;
    - ``measured_state`` and ``sensors_ideal``: what its sensors report (below);
    - ``step(command)``: applies n voltages over one sample, returns the applied voltages;
    - ``true_disturbance()``: (2, n) D2 (rad/s²) and D3 (A/s) at the current sample;
    - ``close()``: releases what the plant holds (a physics server), safe to call twice.

    Optional capabilities are asked through the contract, not by probing attributes:
    ``has_end_effectors`` (``end_effector_poses()``, ``wrist_wrenches(frame)``),
    ``can_render`` (``render_image(...)``) and ``box`` (the carried payload or None; with
    one, ``box_pose()`` and ``box_closure()``).

    ``step`` passes its command through ``drive`` (DriveLimits, the command-limit guard),
    then ``power`` (arm_sim.drive.PowerStage: delay, slew, supply, current foldback); at the
    end of each step the plant checks its range and its ``sensors``
    (arm_sim.sensors.Sensors) sample the new state. Each is None (off) unless set, as
    arm_sim.config.build_plant does (``power`` and ``sensors`` only when not ideal).
    """

    drive = None
    power = None
    sensors = None
    has_end_effectors = False
    can_render = False
    box = None

    @property
    @abc.abstractmethod
    def joint_count(self):
        """Number of joints n."""

    @property
    @abc.abstractmethod
    def time_ns(self):
        """Time of the current sample in ns."""

    @abc.abstractmethod
    def step(self, command):
        """Apply ``command`` (n voltages, V) over one sample; return the applied voltages."""

    @abc.abstractmethod
    def true_disturbance(self):
        """The lumped disturbances at the current sample, (2, n): D2 in rad/s², D3 in A/s."""

    def close(self):
        """Release what the plant holds; the analytic plant holds nothing."""

    def _drive_command(self, command):
        """The voltages to apply for ``command``: checked (checked_command), then limited."""
        u = checked_command(command, self.joint_count)
        if self.drive is not None:
            u = self.drive.limit(u)
        if self.power is not None:
            state = self.state
            disturbances = self.disturbances
            d3 = (disturbances.evaluate('d3', ns_to_s(self.time_ns)) if disturbances.has('d3')
                  else None)
            u = self.power.apply(u, state[1], state[2], d3)
        return u

    def _drive_check(self):
        """End of a step: the physical-range check, then the sensors sample the new state."""
        if self.drive is not None:
            self.drive.check(self.state, self.step_index)
        if self.sensors is not None:
            self.sensors.sample(self.state)

    def attach_sensors(self, sensors):
        """Measure through ``sensors`` (Sensors or None) from now on; samples the state now."""
        self.sensors = sensors
        if sensors is not None:
            sensors.sample(self.state)

    @property
    def sensors_ideal(self):
        """True when every sensor element is off: measured_state then equals state."""
        return self.sensors is None or self.sensors.ideal

    @property
    def measured_state(self):
        """What the sensors report for the current sample, shape (3, n): q, dq, i.

        Rad, rad/s, A; a copy of the true ``state`` while the sensors are ideal.
        """
        if self.sensors is None:
            return np.array(self.state, dtype=float)
        return self.sensors.measurement.copy()


class AnalyticJointPlant(Plant):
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
    friction : arm_sim.friction.JointFriction, optional
        Coulomb, Stribeck and stiction beside the viscous B (None: viscous only, and the
        integration is the plain RK4 loop); needs Mt from ``inertia`` or n*Kt/a.
    """

    def __init__(self, model, disturbances, initial_state, period_ns, substeps=4,
                 inertia=None, friction=None):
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
        self.friction = friction if friction is not None and friction.enabled else None
        if self.friction is not None:
            mt = model.torque_per_amp / model.a if inertia is None else inertia
            self._friction_levels = self.friction.scaled(mt)
            self._joint_coefficients = tuple(zip(*(np.asarray(c, float).tolist() for c in (
                model.a, model.b, model.c, model.g, model.r_over_l, model.kb_over_l))))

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
            Row 0: D2 in rad/s² (injected, plus the stick/slip friction's acceleration when
            it is on); row 1: D3 = -d3/L in A/s.
        """
        t = ns_to_s(self.time_ns)
        d3 = self.disturbances.evaluate('d3', t)
        d2 = self.d2_total(t)
        if self.friction is not None:
            # The stick/slip friction is part of the lumped D2 (as the dual arm's, whose
            # D2 is q''_true - phi2).
            q, dq, i = self.state
            mt = self.model.torque_per_amp / self.model.a
            d2 = d2 + self.friction.torque(dq, mt * (self.model.phi2(q, dq, i) + d2)) / mt
        return np.vstack((d2, -d3 / self.model.inductance))

    def _stage_disturbances(self, t0, h):
        """d2_total (rad/s²) and d3 (V) at the 2*substeps + 1 RK4 stage times, (m, n) each."""
        times = [t0 + 0.5 * h * s for s in range(2 * self.substeps + 1)]
        n = self.joint_count
        d2 = ([self.d2_total(t) for t in times]
              if self.disturbances.has('d2') or self.disturbances.has('torque') else None)
        d3 = [self.disturbances.evaluate('d3', t) for t in times] \
            if self.disturbances.has('d3') else None
        zeros = [0.0] * len(times)
        return ([[row[j] for row in d2] if d2 is not None else zeros for j in range(n)],
                [[row[j] for row in d3] if d3 is not None else zeros for j in range(n)])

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

        Returns
        -------
        ndarray, shape (n,)
            The voltages applied (the command after the drive's limit).
        """
        u = self._drive_command(command)
        h = self.period_ns * 1e-9 / self.substeps
        d2_stages, d3_stages = self._stage_disturbances(ns_to_s(self.time_ns), h)
        if self.friction is not None:
            self._step_with_friction(u, h, d2_stages, d3_stages)
            return u
        m = self.model
        state = self.state.copy()
        # Joints are decoupled: RK4 on plain floats per joint is ~15x faster than on arrays.
        for j in range(self.joint_count):
            a, b, c, g = float(m.a[j]), float(m.b[j]), float(m.c[j]), float(m.g[j])
            r_l, kb_l = float(m.r_over_l[j]), float(m.kb_over_l[j])
            uj = float(u[j])
            d2, d3 = d2_stages[j], d3_stages[j]
            q, dq, i = float(state[0, j]), float(state[1, j]), float(state[2, j])
            for sub in range(self.substeps):
                k = 2 * sub
                # Stage 1 at t, stages 2 and 3 at t + h/2, stage 4 at t + h.
                q1, w1 = dq, a * i - b * dq + c * math.sin(q) + d2[k]
                i1 = -r_l * i - kb_l * dq + g * (uj - d3[k])
                qa, wa, ia = q + 0.5 * h * q1, dq + 0.5 * h * w1, i + 0.5 * h * i1
                q2, w2 = wa, a * ia - b * wa + c * math.sin(qa) + d2[k + 1]
                i2 = -r_l * ia - kb_l * wa + g * (uj - d3[k + 1])
                qb, wb, ib = q + 0.5 * h * q2, dq + 0.5 * h * w2, i + 0.5 * h * i2
                q3, w3 = wb, a * ib - b * wb + c * math.sin(qb) + d2[k + 1]
                i3 = -r_l * ib - kb_l * wb + g * (uj - d3[k + 1])
                qc, wc, ic = q + h * q3, dq + h * w3, i + h * i3
                q4, w4 = wc, a * ic - b * wc + c * math.sin(qc) + d2[k + 2]
                i4 = -r_l * ic - kb_l * wc + g * (uj - d3[k + 2])
                q += (h / 6.0) * (q1 + 2.0 * q2 + 2.0 * q3 + q4)
                dq += (h / 6.0) * (w1 + 2.0 * w2 + 2.0 * w3 + w4)
                i += (h / 6.0) * (i1 + 2.0 * i2 + 2.0 * i3 + i4)
            state[0, j], state[1, j], state[2, j] = q, dq, i
        self.state = state
        self.step_index += 1
        self._drive_check()
        return u

    def _step_with_friction(self, u, h, d2_stages, d3_stages):
        """One sample with stick/slip friction (arm_sim.friction.stick_slip_substep)."""
        state = self.state.copy()
        for j in range(self.joint_count):
            coefficients = self._joint_coefficients[j]
            levels = self._friction_levels[j]
            uj = float(u[j])
            d2, d3 = d2_stages[j], d3_stages[j]
            x = (float(state[0, j]), float(state[1, j]), float(state[2, j]))
            for sub in range(self.substeps):
                k = 2 * sub
                x, _ = stick_slip_substep(x, h, uj, (d2[k], d2[k + 1], d2[k + 2]),
                                          (d3[k], d3[k + 1], d3[k + 2]), coefficients, levels)
            state[0, j], state[1, j], state[2, j] = x
        self.state = state
        self.step_index += 1
        self._drive_check()
