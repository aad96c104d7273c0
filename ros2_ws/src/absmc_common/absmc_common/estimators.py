"""Low-pass filters and derivative estimates of sampled signals (ROS-free).

Shared by the controller and observer cores to condition measured, noisy inputs (issue 12):
a quantised encoder's differenced velocity, a noisy current, the acceleration x2' that the
back-stepping's alpha2_dot needs.

One low-pass section is ``y' = w*(x - y)`` with ``w = 2*pi*fc`` (fc the corner in Hz),
discretised exactly at Ts with the input held at its newest sample over the sample::

    y_k = a*y_{k-1} + (1 - a)*x_k,    a = exp(-w*Ts)

(the step response is ``1 - a^(k+1)``: no extra sample of delay). Order 2 is two identical
sections in series, ``(w/(s + w))^2``: critically damped, no overshoot. A derivative
estimate is the backward difference of the low-passed signal::

    d_k = (y_k - y_{k-1})/Ts

exact for a ramp once the transient has decayed (the low-pass passes a ramp with a constant
lag), and about ``j*omega`` below fc. A corner of 0 switches a joint's filter off: the
low-pass passes x unchanged (bit for bit) and the derivative is the plain backward
difference. Every array is of one shape, (n,) in the cores, fixed at construction.
Where the cores use them: docs/control_law.md section 8.
"""

import math

import numpy as np

from absmc_common.errors import AbsmcError

FILTER_ORDERS = (1, 2)


def _corners(corner_hz, sample_period, shape):
    if not (isinstance(sample_period, (int, float)) and math.isfinite(sample_period)
            and sample_period > 0.0):
        raise AbsmcError(f'filter sample period must be > 0 s, got {sample_period!r}')
    corner = np.asarray(corner_hz, float)
    try:
        corner = np.broadcast_to(corner, shape).copy()
    except ValueError:
        raise AbsmcError(f'filter corner: expected shape {shape} or one value, got '
                         f'{corner.shape}') from None
    if not np.all(np.isfinite(corner)) or np.any(corner < 0.0):
        raise AbsmcError(f'filter corner must be finite and >= 0 Hz, got {corner!r}')
    return corner


class LowPass:
    """Critically damped low-pass of order 1 or 2, elementwise over an array.

    Parameters
    ----------
    corner_hz : array_like, shape ``shape`` or scalar
        Corner frequency fc in Hz, >= 0; 0 passes that element through unchanged.
    sample_period : float
        Ts in s, > 0.
    shape : tuple of int
        Shape of every input sample, (n,) for n joints.
    order : {1, 2}
        Number of identical first-order sections in series.

    Raises
    ------
    AbsmcError
        For a negative or non-finite corner, a corner of the wrong shape, Ts <= 0 or an
        order other than 1 or 2.
    """

    def __init__(self, corner_hz, sample_period, shape, order=1):
        if order not in FILTER_ORDERS:
            raise AbsmcError(f'filter order must be 1 or 2, got {order!r}')
        self.shape = tuple(shape)
        self.corner_hz = _corners(corner_hz, sample_period, self.shape)
        self.sample_period = float(sample_period)
        self.order = int(order)
        self.off = self.corner_hz == 0.0
        self.pole = np.where(self.off, 0.0,
                             np.exp(-2.0 * math.pi * self.corner_hz * self.sample_period))
        self._sections = None

    @property
    def initialized(self):
        """Whether the filter holds a state (reset() or a first update())."""
        return self._sections is not None

    @property
    def value(self):
        """The last output, shape ``shape`` (None before the first sample)."""
        return None if self._sections is None else self._sections[-1].copy()

    def reset(self, initial=None):
        """Start in steady state at ``initial`` (shape ``shape``), or at the next input."""
        if initial is None:
            self._sections = None
        else:
            initial = np.broadcast_to(np.asarray(initial, float), self.shape)
            self._sections = [initial.copy() for _ in range(self.order)]

    def update(self, x):
        """Filter one sample x_k, shape ``shape``; return y_k (a new array).

        The first sample after construction or ``reset()`` without a value starts the filter
        in steady state at it (y_0 = x_0).
        """
        x = np.asarray(x, float)
        if self._sections is None:
            self.reset(x)
            return x.copy()
        signal = x
        a = self.pole
        for index in range(self.order):
            signal = a * self._sections[index] + (1.0 - a) * signal
            self._sections[index] = signal
        # An element switched off is the input itself, whatever its history held.
        signal = np.where(self.off, x, signal)
        self._sections[-1] = signal
        return signal.copy()

    def frequency_response(self, frequency_hz):
        """H(exp(j*omega*Ts)) per element at the frequency f in Hz (complex, ``shape``)."""
        z_inv = np.exp(-2j * math.pi * frequency_hz * self.sample_period)
        section = (1.0 - self.pole) / (1.0 - self.pole * z_inv)
        return np.where(self.off, 1.0 + 0j, section ** self.order)

    def noise_gain(self):
        """std(y)/std(x) for white input in steady state, per element (Parseval).

        Order 1: ``sqrt((1 - a)/(1 + a))``; order 2: ``sqrt((1 - a)^4*(1 + a^2)/(1 - a^2)^3)``.
        """
        a = self.pole
        if self.order == 1:
            return np.sqrt((1.0 - a) / (1.0 + a))
        return np.sqrt((1.0 - a) ** 4 * (1.0 + a * a) / (1.0 - a * a) ** 3)


class FilteredDerivative:
    """Derivative estimate: backward difference of a critically damped low-pass.

    ``D(z) = (1 - 1/z)/Ts * H(z)`` with H the :class:`LowPass` of the same corner and order
    (a 'dirty derivative'; a corner of 0 is the plain backward difference).

    Parameters
    ----------
    corner_hz : array_like, shape ``shape`` or scalar
        Corner frequency fc in Hz, >= 0.
    sample_period : float
        Ts in s, > 0.
    shape : tuple of int
        Shape of every input sample.
    order : {1, 2}
        Order of the low-pass.

    Raises
    ------
    AbsmcError
        As :class:`LowPass`.
    """

    def __init__(self, corner_hz, sample_period, shape, order=1):
        self.low_pass = LowPass(corner_hz, sample_period, shape, order)
        self.sample_period = self.low_pass.sample_period
        self.shape = self.low_pass.shape
        self._smoothed = None
        self.value = None

    def reset(self, initial=None):
        """Start at rest at ``initial`` (derivative 0), or at the next input."""
        self.low_pass.reset(initial)
        self._smoothed = self.low_pass.value
        self.value = None if initial is None else np.zeros(self.shape)

    def update(self, x):
        """Estimate dx/dt at sample k from x_k, shape ``shape``, in units of x per second.

        The first sample after construction or ``reset()`` without a value gives 0.
        """
        if not self.low_pass.initialized:
            self._smoothed = self.low_pass.update(x)
            self.value = np.zeros(self.shape)
        else:
            previous, self._smoothed = self._smoothed, self.low_pass.update(x)
            self.value = (self._smoothed - previous) / self.sample_period
        return self.value.copy()

    def frequency_response(self, frequency_hz):
        """D(exp(j*omega*Ts)) at f in Hz, per element (complex; 1/s times the unit of x)."""
        z_inv = np.exp(-2j * math.pi * frequency_hz * self.sample_period)
        return (1.0 - z_inv) / self.sample_period * self.low_pass.frequency_response(
            frequency_hz)
