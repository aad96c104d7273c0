"""Adaptive back-stepping sliding mode control of DC-motor joints (ROS-free).

Implements section 3 of the corrected control law (``docs/control_law.md``)::

    s1 = x1 - yd,            alpha1 = -k1*s1 + yd1,       s2 = x2 - alpha1
    alpha1_dot = -k1*(x2 - yd1) + yd2
    alpha2 = (1/a)*(-k2*s2 - s1 + b*x2 - c*sin(x1) + alpha1_dot - D2_hat - mu2*sw(s2; xi2))
    s3 = x3 - alpha2
    u = (1/g)*(-k3*s3 - a*s2 - f(x) + alpha2_dot - D3_hat - Delta3*sw(s3; xi3))

with sw = sat (smooth, s/sqrt(s² + xi²)) or sgn (the classical baseline), alpha2_dot
computed analytically with x2' replaced by its estimate, and an optional adaptive Delta3
(sigma-modification with a dead zone and projection).

Measured inputs (issue 12): optional low-pass filters on dq and i, applied before every use
(s2, alpha1_dot, f(x), the x2' estimate, alpha2_dot), and an optional x2' estimate from the
filtered derivative of the measured dq in place of the model's. All off by default.
"""

import numpy as np

from absmc_common.errors import AbsmcError
from absmc_common.estimators import FilteredDerivative, LowPass
from absmc_controller.errors import ControllerError


def smooth_sign(s, xi):
    """sat(s; xi) = s/sqrt(s² + xi²), elementwise."""
    return s / np.sqrt(s * s + xi * xi)


def smooth_sign_slope(s, xi):
    """d sat(s; xi)/ds = xi²/(s² + xi²)^(3/2), elementwise."""
    r2 = s * s + xi * xi
    return xi * xi / (r2 * np.sqrt(r2))


class AdaptiveGain:
    """Switching gain adapted by sigma-modification with a dead zone and projection.

    ``gain' = gamma*max(|s| - eps, 0) - sigma*gain``, clipped to ``[low, high]``, advanced by
    forward Euler over the sample (the law is slow next to Ts).

    Parameters
    ----------
    initial, gamma, sigma, eps, low, high : array_like, shape (n,)
        Initial gain, adaptation rate, leakage (1/s), dead zone (unit of s), bounds.
    sample_period : float
        Ts in s.
    """

    def __init__(self, initial, gamma, sigma, eps, low, high, sample_period):
        self.initial = np.asarray(initial, float)
        self.gamma = np.asarray(gamma, float)
        self.sigma = np.asarray(sigma, float)
        self.eps = np.asarray(eps, float)
        self.low = np.asarray(low, float)
        self.high = np.asarray(high, float)
        if np.any(self.low > self.high):
            raise ControllerError(
                f'adaptive gain bounds: low {self.low!r} exceeds high {self.high!r}')
        self.sample_period = sample_period
        self.value = np.clip(self.initial, self.low, self.high)

    def reset(self):
        """Return to the initial gain."""
        self.value = np.clip(self.initial, self.low, self.high)

    def update(self, s):
        """Advance one sample with the sliding variable s, shape (n,); return the new gain."""
        rate = self.gamma * np.maximum(np.abs(s) - self.eps, 0.0) - self.sigma * self.value
        self.value = np.clip(self.value + self.sample_period * rate, self.low, self.high)
        return self.value


class BacksteppingSlidingMode:
    """Back-stepping sliding mode controller for n decoupled DC-motor joints.

    Parameters
    ----------
    model : absmc_common.motor_model.MotorJointModel
        Nominal model.
    k1, k2, k3 : array_like, shape (n,)
        Back-stepping gains in 1/s.
    mu2 : array_like, shape (n,)
        Switching gain of step 2 in rad/s².
    xi2 : array_like, shape (n,)
        Boundary width of sat(s2) in rad/s.
    delta3 : array_like, shape (n,)
        Switching gain of step 3 in A/s (the initial value when adaptive).
    xi3 : array_like, shape (n,)
        Boundary width of sat(s3) in A.
    switching : {'sat', 'sign'}
        Smooth switching (ABSMC) or sgn (classical SMC).
    use_observer : bool
        Whether the disturbance estimate is used (False: D_hat = 0).
    adaptive_delta3 : AdaptiveGain, optional
        Adapts Delta3 from s3 when given.
    velocity_filter_hz, current_filter_hz : array_like, shape (n,)
        Corners in Hz of the low-pass on the measured dq and i before every use; 0 (the
        default) uses the measurement as it is.
    acceleration_filter_hz : array_like, shape (n,)
        0 (the default): x2' in alpha2_dot from the model, ``a*x3 - b*x2 + c*sin(x1) +
        D2_hat`` (section 3); > 0: x2' is the filtered derivative of the measured dq with this
        corner in Hz.
    filter_order : {1, 2}
        Order of those filters (absmc_common.estimators).
    sample_period : float, optional
        Ts in s; needed when a filter is on.
    current_limit : array_like, shape (n,)
        Bound in A on the virtual control alpha2 (the drive's current limit less a margin),
        with alpha2_dot = 0 where it binds; 0 (the default): no bound.
    """

    def __init__(self, model, k1, k2, k3, mu2, xi2, delta3, xi3, switching='sat',
                 use_observer=True, adaptive_delta3=None, velocity_filter_hz=0.0,
                 current_filter_hz=0.0, acceleration_filter_hz=0.0, filter_order=1,
                 sample_period=None, current_limit=0.0):
        n = model.joint_count
        self.model = model
        arrays = {}
        for name, value in (('k1', k1), ('k2', k2), ('k3', k3), ('mu2', mu2), ('xi2', xi2),
                            ('delta3', delta3), ('xi3', xi3)):
            array = np.broadcast_to(np.asarray(value, float), (n,)).copy()
            if np.any(array < 0.0) or not np.all(np.isfinite(array)):
                raise ControllerError(f'{name} must be finite and >= 0, got {array!r}')
            arrays[name] = array
        if switching not in ('sat', 'sign'):
            raise ControllerError(f'switching: expected sat or sign, got {switching!r}')
        if switching == 'sat' and (np.any(arrays['xi2'] <= 0.0) or np.any(arrays['xi3'] <= 0)):
            raise ControllerError('xi2 and xi3 must be > 0 with smooth switching')
        self.k1, self.k2, self.k3 = arrays['k1'], arrays['k2'], arrays['k3']
        self.mu2, self.xi2 = arrays['mu2'], arrays['xi2']
        self.delta3, self.xi3 = arrays['delta3'], arrays['xi3']
        self.switching = switching
        self.uses_observer = use_observer
        self.adaptive_delta3 = adaptive_delta3
        # Filters exist only where a corner is > 0: off, the step is today's, bit for bit.
        self.velocity_filter = self.current_filter = self.acceleration_estimate = None
        corners = {}
        for name, value in (('velocity_filter_hz', velocity_filter_hz),
                            ('current_filter_hz', current_filter_hz),
                            ('acceleration_filter_hz', acceleration_filter_hz)):
            corners[name] = np.asarray(value, float)
            if np.any(corners[name] != 0.0) and sample_period is None:
                raise ControllerError(f'{name} {value!r} needs the sample period')
        try:
            if np.any(corners['velocity_filter_hz'] != 0.0):
                self.velocity_filter = LowPass(corners['velocity_filter_hz'], sample_period,
                                               (n,), filter_order)
            if np.any(corners['current_filter_hz'] != 0.0):
                self.current_filter = LowPass(corners['current_filter_hz'], sample_period,
                                              (n,), filter_order)
            if np.any(corners['acceleration_filter_hz'] != 0.0):
                self.acceleration_estimate = FilteredDerivative(
                    corners['acceleration_filter_hz'], sample_period, (n,), filter_order)
                self._model_acceleration = corners['acceleration_filter_hz'] == 0.0
        except AbsmcError as error:
            raise ControllerError(f'controller filters: {error}') from None
        limit = np.broadcast_to(np.asarray(current_limit, float), (n,))
        if np.any(limit < 0.0) or not np.all(np.isfinite(limit)):
            raise ControllerError(f'current_limit must be finite and >= 0 A, got {limit!r}')
        self.current_limit = None
        if np.any(limit > 0.0):
            self.current_limit = np.where(limit > 0.0, limit, np.inf)
        self.diagnostics = np.zeros((4, n))

    DIAGNOSTIC_LABELS = ('s1', 's2', 's3', 'delta3')
    LIVE_GAINS = ('k1', 'k2', 'k3', 'mu2', 'xi2', 'delta3', 'xi3')

    def set_parameter(self, key, value):
        """Change a gain of LIVE_GAINS on the running controller, from the next step on.

        Parameters
        ----------
        key : str
            The gain's name.
        value : ndarray, shape (n,)
            Its new value, in the unit of the constructor's argument.

        Raises
        ------
        ControllerError
            For another name, a value < 0 or not finite, a boundary width <= 0 with smooth
            switching, or Delta3 while it is adapted on line.
        """
        if key not in self.LIVE_GAINS:
            raise ControllerError(f'{key} cannot change on a running controller; gains that '
                                  f'can: {", ".join(self.LIVE_GAINS)}')
        array = np.array(value, float).reshape(-1)
        if array.shape != self.k1.shape or np.any(array < 0.0) \
                or not np.all(np.isfinite(array)):
            raise ControllerError(f'{key} must be finite and >= 0, one value per joint, got '
                                  f'{array!r}')
        if key in ('xi2', 'xi3') and self.switching == 'sat' and np.any(array <= 0.0):
            raise ControllerError(f'{key} must be > 0 with smooth switching')
        if key == 'delta3' and self.adaptive_delta3 is not None:
            raise ControllerError('Delta3 is adapted on line (adaptive: true): its initial '
                                  'value is fixed at start')
        setattr(self, key, array)

    def reset(self):
        """Forget adaptation and diagnostics."""
        if self.adaptive_delta3 is not None:
            self.adaptive_delta3.reset()
        for estimator in (self.velocity_filter, self.current_filter,
                          self.acceleration_estimate):
            if estimator is not None:
                estimator.reset()
        self.diagnostics[:] = 0.0

    def _switch(self, s, xi):
        if self.switching == 'sign':
            return np.sign(s), np.zeros_like(s)
        return smooth_sign(s, xi), smooth_sign_slope(s, xi)

    def step(self, q, dq, i, reference, estimate):
        """Compute the motor voltages for one sample.

        Parameters
        ----------
        q, dq, i : ndarray, shape (n,)
            Positions (rad), velocities (rad/s), currents (A) at sample k.
        reference : ndarray, shape (4, n)
            yd (rad), yd' (rad/s), yd'' (rad/s²), yd''' (rad/s³) at sample k.
        estimate : ndarray, shape (2, n) or None
            D2_hat (rad/s²), D3_hat (A/s) at sample k; ignored without observer.

        Returns
        -------
        ndarray, shape (n,)
            Motor voltages u_k in V.
        """
        m = self.model
        yd, yd1, yd2, yd3 = reference
        if self.uses_observer and estimate is not None:
            d2_hat, d3_hat = estimate
        else:
            d2_hat = d3_hat = 0.0
        if self.acceleration_estimate is not None:
            measured_acceleration = self.acceleration_estimate.update(dq)
        if self.velocity_filter is not None:
            dq = self.velocity_filter.update(dq)
        if self.current_filter is not None:
            i = self.current_filter.update(i)
        sin_q = np.sin(q)

        s1 = q - yd
        alpha1 = -self.k1 * s1 + yd1
        s2 = dq - alpha1
        alpha1_dot = -self.k1 * (dq - yd1) + yd2
        sw2, sw2_slope = self._switch(s2, self.xi2)
        alpha2 = (-self.k2 * s2 - s1 + m.b * dq - m.c * sin_q + alpha1_dot - d2_hat
                  - self.mu2 * sw2) / m.a
        if self.current_limit is not None:
            # A current the drive cannot deliver is not asked for: s3 stays meaningful.
            bound = np.abs(alpha2) > self.current_limit
            alpha2 = np.clip(alpha2, -self.current_limit, self.current_limit)
        s3 = i - alpha2

        # x2' estimated from the model and D2_hat (D2_hat' taken as 0).
        dq_dot = m.a * i - m.b * dq + m.c * sin_q + d2_hat
        if self.acceleration_estimate is not None:
            dq_dot = np.where(self._model_acceleration, dq_dot, measured_acceleration)
        s2_dot = dq_dot - alpha1_dot
        alpha1_ddot = -self.k1 * (dq_dot - yd2) + yd3
        alpha2_dot = (-self.k2 * s2_dot - (dq - yd1) + m.b * dq_dot - m.c * np.cos(q) * dq
                      + alpha1_ddot - self.mu2 * sw2_slope * s2_dot) / m.a
        if self.current_limit is not None:
            alpha2_dot = np.where(bound, 0.0, alpha2_dot)

        if self.adaptive_delta3 is not None:
            delta3 = self.adaptive_delta3.update(s3)
        else:
            delta3 = self.delta3
        sw3, _ = self._switch(s3, self.xi3)
        u = (-self.k3 * s3 - m.a * s2 - m.f(dq, i) + alpha2_dot - d3_hat - delta3 * sw3) / m.g
        self.diagnostics[0] = s1
        self.diagnostics[1] = s2
        self.diagnostics[2] = s3
        self.diagnostics[3] = delta3
        return u
