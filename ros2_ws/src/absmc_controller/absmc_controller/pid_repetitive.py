"""PID with series plug-in repetitive control, the paper's baseline (ROS-free).

Spec section 4::

    e[k] = yd[k] - q[k]
    v[k] = Q( v[k-N] + kr*e[k-N+m] )          (N: period in samples, m: phase lead)
    u[k] = Kp*(e + v) + Ki*sum(Ts*(e + v)) + Kd*(yd' - dq)

Q is a zero-phase moving average over ``2*half_width + 1`` taps. The period
T/Ts is generally not a whole number of samples (2*pi s for y_d = sin t): the delay line is
read with linear interpolation at the fractional delay. The derivative acts on the measured
velocity (no differencing of a noisy error), against the reference velocity.
"""

import numpy as np

from absmc_controller.errors import ControllerError


class PidRepetitive:
    """PID + series plug-in repetitive controller for n joints.

    Parameters
    ----------
    kp : array_like, shape (n,)
        Proportional gain in V/rad.
    ki : array_like, shape (n,)
        Integral gain in V/(rad·s).
    kd : array_like, shape (n,)
        Derivative gain in V·s/rad.
    sample_period : float
        Ts in s.
    period : float
        Reference period T in s; 0 switches repetitive control off (plain PID).
    learning_gain : float
        kr, dimensionless.
    phase_lead : int
        m in samples, >= 0.
    filter_half_width : int
        Q has 2*half_width + 1 taps.
    """

    DIAGNOSTIC_LABELS = ('error', 'repetitive_signal', 'integral')

    def __init__(self, kp, ki, kd, sample_period, period=0.0, learning_gain=0.0,
                 phase_lead=0, filter_half_width=20, joint_count=1):
        n = joint_count
        self.kp, self.ki, self.kd = (np.broadcast_to(np.asarray(v, float), (n,)).copy()
                                     for v in (kp, ki, kd))
        if not sample_period > 0.0:
            raise ControllerError(f'sample_period must be > 0 s, got {sample_period!r}')
        if period < 0.0:
            raise ControllerError(f'repetitive period must be >= 0 s, got {period!r}')
        if phase_lead < 0 or filter_half_width < 0:
            raise ControllerError('phase_lead and filter_half_width must be >= 0 samples')
        self.sample_period = sample_period
        self.learning_gain = float(learning_gain)
        self.phase_lead = int(phase_lead)
        self.half_width = int(filter_half_width)
        self.uses_observer = False
        self.delay = period / sample_period
        self.enabled = period > 0.0 and self.learning_gain != 0.0
        if self.enabled and self.delay < self.half_width + self.phase_lead + 2:
            raise ControllerError(
                f'repetitive period {period!r} s is too short for the filter and phase lead')
        taps = np.arange(-self.half_width, self.half_width + 1)
        # Offsets back in time of every tap, with the fractional delay split for interpolation.
        self._v_offsets = self.delay - taps
        self._e_offsets = self.delay - self.phase_lead - taps
        self.history = int(np.ceil(self.delay)) + self.half_width + 2 if self.enabled else 1
        self.diagnostics = np.zeros((3, n))
        self.joint_count = n
        self.reset()

    def reset(self):
        """Clear the delay lines and the integral."""
        n = self.joint_count
        self._v = np.zeros((self.history, n))
        self._e = np.zeros((self.history, n))
        self._k = 0
        self._integral = np.zeros(n)
        self.diagnostics[:] = 0.0

    def _read(self, line, offsets):
        """Line at k - offsets (fractional, linear interpolation), zero before the start."""
        positions = self._k - offsets
        base = np.floor(positions)
        frac = (positions - base)[:, None]
        base = base.astype(int)
        lower = np.where((base >= 0)[:, None], line[base % self.history], 0.0)
        upper_index = base + 1
        upper = np.where((upper_index >= 0)[:, None], line[upper_index % self.history], 0.0)
        return (1.0 - frac) * lower + frac * upper

    def step(self, q, dq, i, reference, estimate):
        """Voltages u_k (n,) in V from q, dq at sample k and the reference (4, n)."""
        error = reference[0] - q
        if self.enabled:
            delayed = (self._read(self._v, self._v_offsets)
                       + self.learning_gain * self._read(self._e, self._e_offsets))
            v = delayed.mean(axis=0)
            slot = self._k % self.history
            self._v[slot] = v
            self._e[slot] = error
        else:
            v = np.zeros_like(error)
        augmented = error + v
        self._integral = self._integral + self.sample_period * augmented
        self._k += 1
        self.diagnostics[0] = error
        self.diagnostics[1] = v
        self.diagnostics[2] = self._integral
        return self.kp * augmented + self.ki * self._integral + self.kd * (reference[1] - dq)
