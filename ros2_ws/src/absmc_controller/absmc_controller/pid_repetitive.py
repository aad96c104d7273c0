"""PID with series plug-in repetitive control, the paper's baseline (ROS-free).

docs/control_law.md section 4::

    e[k] = yd[k] - q[k]
    v[k] = Q( v[k-N] + kr*e_l[k-N+m] )        (N: period in samples, m: phase lead)
    u[k] = Kp*(e + v) + Ki*sum(Ts*(e + v)) + Kd*(yd' - dq)

Q is a zero-phase moving average over ``2*half_width + 1`` taps, centred on k - N, so it
needs only samples older than k. The period T/Ts is generally not a whole number of samples
(2*pi s for y_d = sin t): both delay lines are read with linear interpolation at the
fractional delay. The derivative acts on the measured velocity (no differencing of the
error), against the reference velocity, optionally low-passed (issue 12: a differenced,
quantised velocity).

``e_l = w[k]*e[k]`` is the learned error, with a learning weight w that is 0 before the
learning start t_l, rises as a raised cosine over the learning ramp t_r and is 1 after
t_l + t_r. The repetitive memory therefore never stores the start transient (an initial
position error is not part of the periodic steady state: learnt, it is replayed one period
later), and the start of learning is itself smooth (a step in e_l would excite the loop one
period later).

Convergence of the learning (the error of period j+1 against period j) needs, at every
frequency up to Nyquist, ``|Q(z)*(1 - kr*z^m*Tv(z))| < 1`` with Tv the response from v to
q: ``(Kp + Ki*Ts*z/(z - 1))*Gq/(1 + L)``, the PI part only, since the derivative acts on the
velocity and not on e + v. At low frequency Tv -> 1 (integral action), hence
``0 <= kr < 2``. ``scripts/tune_pid_rc.py`` checks the full condition for a given plant;
``docs/pid_rc_tuning.md`` is the tuning procedure.
"""

import math

import numpy as np

from absmc_common.errors import AbsmcError
from absmc_common.estimators import LowPass
from absmc_common.parameters import Param
from absmc_controller.errors import ControllerError


def _gain(value, name, joint_count):
    array = np.asarray(value, float)
    try:
        array = np.broadcast_to(array, (joint_count,)).copy()
    except ValueError:
        raise ControllerError(
            f'{name}: expected 1 or {joint_count} values (one per joint), got {array.size}'
        ) from None
    if not np.all(np.isfinite(array)) or np.any(array < 0.0):
        raise ControllerError(f'{name} must be finite and >= 0, got {array!r}')
    return array


class FractionalDelayLine:
    """Ring buffer of past samples, read at fractional delays by linear interpolation.

    Samples are pushed once per sample period; ``read(d)`` returns the value ``d`` samples
    before the sample about to be pushed (d = 1 is the last pushed one), interpolated
    linearly between the two neighbouring samples. Samples before the first push read as 0.

    Parameters
    ----------
    capacity : int
        Number of samples kept, >= 1; delays up to ``capacity`` can be read.
    joint_count : int
        Width n of every sample.
    """

    def __init__(self, capacity, joint_count=1):
        if int(capacity) != capacity or capacity < 1:
            raise ControllerError(f'delay line capacity must be a whole number >= 1, got '
                                  f'{capacity!r}')
        self.capacity = int(capacity)
        self.joint_count = int(joint_count)
        self.reset()

    def reset(self):
        """Forget every sample."""
        self._buffer = np.zeros((self.capacity, self.joint_count))
        self.count = 0

    def push(self, value):
        """Append one sample, shape (n,)."""
        self._buffer[self.count % self.capacity] = value
        self.count += 1

    def read(self, delays):
        """Samples at fractional delays.

        Parameters
        ----------
        delays : array_like, shape (D,)
            Delays in samples, each in [1, capacity].

        Returns
        -------
        ndarray, shape (D, n)

        Raises
        ------
        ControllerError
            For a delay outside [1, capacity].
        """
        delays = np.asarray(delays, float).reshape(-1)
        if np.any(delays < 1.0) or np.any(delays > self.capacity):
            raise ControllerError(f'delay line: delays must be in [1, {self.capacity}] '
                                  f'samples, got {float(delays.min())!r}..{float(delays.max())!r}')
        positions = self.count - delays
        base = np.floor(positions)
        frac = (positions - base)[:, None]
        base = base.astype(int)
        lower = np.where((base >= 0)[:, None], self._buffer[base % self.capacity], 0.0)
        upper_index = base + 1
        # frac = 0 when the upper sample is the one not yet pushed (delay exactly 1).
        upper = np.where((upper_index >= 0)[:, None] & (frac > 0.0),
                         self._buffer[upper_index % self.capacity], 0.0)
        return (1.0 - frac) * lower + frac * upper


class PidRepetitive:
    """PID + series plug-in repetitive controller for n joints.

    Parameters
    ----------
    kp : array_like, shape (n,) or scalar
        Proportional gain in V/rad, >= 0.
    ki : array_like, shape (n,) or scalar
        Integral gain in V/(rad·s), >= 0.
    kd : array_like, shape (n,) or scalar
        Derivative gain in V·s/rad, >= 0, on the velocity error yd' - dq.
    sample_period : float
        Ts in s, > 0.
    period : float
        Reference period T in s; 0 switches repetitive control off (plain PID).
    learning_gain : float
        kr, dimensionless, in [0, 2); 0 switches repetitive control off.
    phase_lead : int
        m in samples, >= 0.
    filter_half_width : int
        Q has 2*half_width + 1 taps, half_width >= 0 samples.
    joint_count : int
        n, >= 1.
    learning_start : float
        t_l: time in s after :meth:`reset` (sample count times Ts) from which the error is
        learned, >= 0; before it the learned error is 0.
    learning_ramp : float
        t_r: duration in s of the raised-cosine fade-in of the learned error after t_l, >= 0
        (0: a step at t_l).
    derivative_filter_hz : array_like, shape (n,) or scalar
        Corner in Hz of the critically damped low-pass on the measured velocity of the
        derivative term, >= 0; 0 (the default) uses the measurement as it is.
    filter_order : {1, 2}
        Order of that low-pass.
    integral_limit : array_like, shape (n,) or scalar
        Anti-windup, in V, >= 0: the integral is clamped so that |ki * integral| <=
        integral_limit (conditional integration by clamping the state: while a drive holds
        the current, the integral cannot grow); 0 (the default) does not clamp.

    Raises
    ------
    ControllerError
        For a negative or non-finite gain, a gain array of the wrong length, kr outside
        [0, 2), a negative period, phase lead, filter width or learning start, or a period
        too short for the filter and the phase lead.
    """

    DIAGNOSTIC_LABELS = ('error', 'repetitive_signal', 'integral')
    uses_observer = False
    PLUGIN_ORDER = 3
    # The controller node's pid_rc.* parameters (absmc_controller.registry). The defaults'
    # repetitive shape: absmc_controller.controllers and docs/pid_rc_tuning.md.
    PARAMETERS = (
        # dynamic: settable on the running node (set_parameter).
        Param('kp', [10.0], 'proportional gain, per joint', 'V/rad', low=0.0, dynamic=True),
        Param('ki', [20.0], 'integral gain, per joint', 'V/(rad*s)', low=0.0, dynamic=True),
        Param('kd', [0.2], 'derivative gain on measured velocity, per joint', 'V*s/rad',
              low=0.0, dynamic=True),
        Param('integral_limit', [0.0],
              'anti-windup: the integral term ki * integral is clamped to +-integral_limit '
              '(the integral held there), per joint; 0: no clamp', 'V', low=0.0),
        Param('derivative_filter_hz', [0.0],
              'corner of the low-pass on the measured velocity of the derivative term; 0: '
              'unfiltered, per joint', 'Hz', low=0.0),
        Param('filter_order', 1, 'order of that filter (critically damped)', '', low=1,
              high=2),
        Param('period', 6.283185307179586,
              'repetitive period T (the reference period); 0 disables repetitive control',
              's', low=0.0),
        Param('learning_gain', 1.0, 'repetitive learning gain kr, < 2; 0 disables '
              'repetitive control', '', low=0.0, high=2.0, dynamic=True),
        Param('phase_lead', 26, 'repetitive phase lead m', 'samples', low=0),
        Param('filter_half_width', 20, 'Q filter half width (taps = 2*w + 1)', 'samples',
              low=0),
        Param('learning_start', 0.0,
              'time after start from which the repetitive memory learns the error (the '
              'start transient is not learned); 0 learns from the first sample', 's',
              low=0.0),
        Param('learning_ramp', 0.0,
              'raised-cosine fade-in of the learned error after learning_start; 0 is a step',
              's', low=0.0),
    )

    @classmethod
    def from_parameters(cls, settings):
        """Build from the controller node's ``pid_rc.*`` (absmc_controller.registry)."""
        return cls(
            settings.per_joint('kp'), settings.per_joint('ki'), settings.per_joint('kd'),
            settings.sample_period, period=settings['period'],
            learning_gain=settings['learning_gain'], phase_lead=settings['phase_lead'],
            filter_half_width=settings['filter_half_width'],
            joint_count=settings.joint_count, learning_start=settings['learning_start'],
            learning_ramp=settings['learning_ramp'],
            derivative_filter_hz=settings.per_joint('derivative_filter_hz'),
            filter_order=settings['filter_order'],
            integral_limit=settings.per_joint('integral_limit'))

    def __init__(self, kp, ki, kd, sample_period, period=0.0, learning_gain=0.0,
                 phase_lead=0, filter_half_width=20, joint_count=1, learning_start=0.0,
                 learning_ramp=0.0, derivative_filter_hz=0.0, filter_order=1,
                 integral_limit=0.0):
        if int(joint_count) != joint_count or joint_count < 1:
            raise ControllerError(f'joint_count must be a whole number >= 1, got '
                                  f'{joint_count!r}')
        n = int(joint_count)
        self.kp = _gain(kp, 'kp', n)
        self.ki = _gain(ki, 'ki', n)
        self.kd = _gain(kd, 'kd', n)
        limit = self._integral_limit = _gain(integral_limit, 'integral_limit', n)
        # Only where a limit and ki are > 0: off, the step is today's, bit for bit.
        self._integral_bound = None
        if np.any((limit > 0.0) & (self.ki > 0.0)):
            self._integral_bound = np.where((limit > 0.0) & (self.ki > 0.0),
                                            limit / np.where(self.ki > 0.0, self.ki, 1.0),
                                            np.inf)
        if not (math.isfinite(sample_period) and sample_period > 0.0):
            raise ControllerError(f'sample_period must be > 0 s, got {sample_period!r}')
        if not (math.isfinite(period) and period >= 0.0):
            raise ControllerError(f'repetitive period must be >= 0 s, got {period!r}')
        if not (math.isfinite(learning_gain) and 0.0 <= learning_gain < 2.0):
            raise ControllerError(
                f'learning gain kr must be in [0, 2) (|1 - kr| < 1 at low frequency, where '
                f'the PID loop tracks exactly), got {learning_gain!r}')
        for name, value in (('learning_start', learning_start),
                            ('learning_ramp', learning_ramp)):
            if not (math.isfinite(value) and value >= 0.0):
                raise ControllerError(f'{name} must be >= 0 s, got {value!r}')
        for name, value in (('phase_lead', phase_lead),
                            ('filter_half_width', filter_half_width)):
            if int(value) != value or value < 0:
                raise ControllerError(f'{name} must be a whole number >= 0 samples, got '
                                      f'{value!r}')
        self.sample_period = float(sample_period)
        self.period = float(period)
        self.learning_gain = float(learning_gain)
        self.phase_lead = int(phase_lead)
        self.half_width = int(filter_half_width)
        self.learning_start = float(learning_start)
        self.learning_ramp = float(learning_ramp)
        # First learned sample: k*Ts >= t_l (to rounding of the float division); the weight
        # reaches 1 at k*Ts >= t_l + t_r.
        self._start_sample = int(math.ceil(learning_start / sample_period - 1e-9))
        self._ramp_samples = learning_ramp / sample_period
        self.uses_observer = False
        self.delay = self.period / self.sample_period
        self.enabled = self.period > 0.0 and self.learning_gain > 0.0
        if self.enabled and self.delay < self.half_width + self.phase_lead + 2:
            raise ControllerError(
                f'repetitive period {period!r} s ({self.delay:.3f} samples) is too short for '
                f'the filter half width {self.half_width} and phase lead {self.phase_lead}: '
                f'it must be >= half width + phase lead + 2 samples')
        taps = np.arange(-self.half_width, self.half_width + 1)
        # Delays (in samples, fractional) of every tap of Q, for both lines.
        self._v_offsets = self.delay - taps
        self._e_offsets = self.delay - self.phase_lead - taps
        self.history = int(np.ceil(self.delay)) + self.half_width + 2 if self.enabled else 1
        self._v_line = FractionalDelayLine(self.history, n)
        self._e_line = FractionalDelayLine(self.history, n)
        self.diagnostics = np.zeros((3, n))
        self.joint_count = n
        # Only where a corner is > 0: off, the step is today's, bit for bit.
        self.velocity_filter = None
        if np.any(np.asarray(derivative_filter_hz, float) != 0.0):
            try:
                self.velocity_filter = LowPass(derivative_filter_hz, self.sample_period, (n,),
                                               filter_order)
            except AbsmcError as error:
                raise ControllerError(f'derivative filter: {error}') from None
        self.reset()

    def set_parameter(self, key, value):
        """Change kp, ki, kd (ndarray (n,)) or learning_gain (float) from the next step on.

        The integral is kept: a new ki scales the integral term (and the anti-windup bound
        follows, integral_limit / ki). kr may change in [0, 2) when repetitive control is on
        (0 then stops the learning and keeps repeating the memory); it cannot be switched on,
        as its memory is sized at start.

        Raises
        ------
        ControllerError
            For another name, a gain < 0 or not finite, kr outside [0, 2), or kr while
            repetitive control is off.
        """
        if key == 'learning_gain':
            if not self.enabled:
                raise ControllerError('repetitive control is off (period or learning_gain 0 '
                                      'at start): its memory is sized at start')
            if not (math.isfinite(value) and 0.0 <= value < 2.0):
                raise ControllerError(f'learning gain kr must be in [0, 2), got {value!r}')
            self.learning_gain = float(value)
            return
        if key not in ('kp', 'ki', 'kd'):
            raise ControllerError(f'{key} cannot change on a running controller; gains that '
                                  'can: kp, ki, kd, learning_gain')
        array = _gain(value, key, self.joint_count)
        setattr(self, key, array)
        if key == 'ki' and np.any(self._integral_limit > 0.0):
            limit = self._integral_limit
            self._integral_bound = np.where((limit > 0.0) & (array > 0.0),
                                            limit / np.where(array > 0.0, array, 1.0),
                                            np.inf)

    def reset(self):
        """Clear the delay lines, the integral and the sample count (learning restarts)."""
        self._v_line.reset()
        self._e_line.reset()
        self._k = 0
        self._integral = np.zeros(self.joint_count)
        if self.velocity_filter is not None:
            self.velocity_filter.reset()
        self.diagnostics[:] = 0.0

    def learning_weight(self, k):
        """Weight w in [0, 1] of the error of sample k in the repetitive memory."""
        elapsed = k - self._start_sample
        if elapsed < 0:
            return 0.0
        if elapsed >= self._ramp_samples:
            return 1.0
        return 0.5 * (1.0 - math.cos(math.pi * elapsed / self._ramp_samples))

    def step(self, q, dq, i, reference, estimate):
        """Compute the motor voltages for one sample.

        Parameters
        ----------
        q, dq, i : ndarray, shape (n,)
            Positions (rad), velocities (rad/s), currents (A, unused) at sample k.
        reference : ndarray, shape (4, n)
            yd (rad), yd' (rad/s), yd'', yd''' (unused) at sample k.
        estimate : ndarray or None
            Ignored (no observer).

        Returns
        -------
        ndarray, shape (n,)
            Motor voltages u_k in V.
        """
        error = reference[0] - q
        if self.velocity_filter is not None:
            dq = self.velocity_filter.update(dq)
        if self.enabled:
            delayed = (self._v_line.read(self._v_offsets)
                       + self.learning_gain * self._e_line.read(self._e_offsets))
            v = delayed.mean(axis=0)
            self._v_line.push(v)
            self._e_line.push(self.learning_weight(self._k) * error)
        else:
            v = np.zeros_like(error)
        augmented = error + v
        self._integral = self._integral + self.sample_period * augmented
        if self._integral_bound is not None:
            # clamping the state, not only the term: it cannot wind up while held
            self._integral = np.clip(self._integral, -self._integral_bound,
                                     self._integral_bound)
        self._k += 1
        self.diagnostics[0] = error
        self.diagnostics[1] = v
        self.diagnostics[2] = self._integral
        return self.kp * augmented + self.ki * self._integral + self.kd * (reference[1] - dq)
