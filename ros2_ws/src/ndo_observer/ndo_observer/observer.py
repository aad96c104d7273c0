"""Nonlinear disturbance observer on channels 2 and 3 of every joint (ROS-free).

For a channel x' = phi(x, u) + D with p(x) = l*x (docs/control_law.md section 2)::

    D_hat = z + l*x,    z' = -l*z - l*(l*x + phi(x, u))

discretized exactly with x and u held over the sample::

    z <- exp(-l*Ts)*z - (1 - exp(-l*Ts))*(l*x + phi(x, u))

The held values are those at the start of the sample: x_{k-1} and u_{k-1}, the command
actually applied over [t_{k-1}, t_k]. Channel 2 observes x2 = dq with
phi2 = a*i - b*dq + c*sin(q); channel 3 observes x3 = i with phi3 = f(x) + g*u.

Measured inputs (issue 12): optional low-pass filters on the measured dq and i before the
recursion (x and phi then use the filtered values; D_hat = z + l*x would otherwise pass the
measurement noise times l straight to the estimate), and an optional low-pass on D_hat
itself. All off by default, which is the recursion above bit for bit.
"""

import numpy as np

from absmc_common.errors import AbsmcError
from absmc_common.estimators import LowPass
from absmc_common.motor_model import motor_parameters
from absmc_common.parameters import Param
from ndo_observer.errors import NdoError
from ndo_observer.registry import ObserverSettings, parameter_prefix, REGISTRY

# The NDO's own parameters: top-level names of the observer node (PARAMETER_PREFIX = '').
NDO_PARAMETERS = (
    # dynamic: settable on the running node (NonlinearDisturbanceObserver.set_parameter).
    Param('gain_d2', [200.0], 'observer gain l2 of channel 2 (x2 = joint velocity), per joint',
          '1/s', low=0.0, dynamic=True),
    Param('gain_d3', [500.0], 'observer gain l3 of channel 3 (x3 = motor current), per joint',
          '1/s', low=0.0, dynamic=True),
    Param('velocity_filter_hz', [0.0], 'corner of the low-pass on the measured joint velocity '
          'before the observer; 0: unfiltered, per joint', 'Hz', low=0.0),
    Param('current_filter_hz', [0.0], 'corner of the low-pass on the measured motor current '
          'before the observer; 0: unfiltered, per joint', 'Hz', low=0.0),
    Param('estimate_filter_hz', [0.0], 'corner of the low-pass on the estimate D_hat (both '
          'channels); 0: unfiltered, per joint', 'Hz', low=0.0),
    Param('filter_order', 1, 'order of those filters (critically damped)', '', low=1, high=2),
)


class NonlinearDisturbanceObserver:
    """NDO for channels 2 (rad/s²) and 3 (A/s) of n joints.

    Parameters
    ----------
    model : absmc_common.motor_model.MotorJointModel
        Nominal model of n joints.
    gain_d2, gain_d3 : array_like, shape (n,)
        Observer gains l2, l3 in 1/s; 0 switches a channel's estimate off (it stays 0).
    sample_period : float
        Ts in s.
    velocity_filter_hz, current_filter_hz : array_like, shape (n,)
        Corners in Hz of the low-pass on the measured dq and i; 0 (the default): none.
    estimate_filter_hz : array_like, shape (n,)
        Corner in Hz of the low-pass on D_hat (both channels); 0 (the default): none.
    filter_order : {1, 2}
        Order of those filters (absmc_common.estimators).
    """

    PARAMETERS = NDO_PARAMETERS
    PARAMETER_PREFIX = ''
    PLUGIN_ORDER = 0

    def __init__(self, model, gain_d2, gain_d3, sample_period, velocity_filter_hz=0.0,
                 current_filter_hz=0.0, estimate_filter_hz=0.0, filter_order=1):
        n = model.joint_count
        self.model = model
        self.gains = np.vstack((np.broadcast_to(np.asarray(gain_d2, float), (n,)),
                                np.broadcast_to(np.asarray(gain_d3, float), (n,))))
        if np.any(self.gains < 0.0) or not np.all(np.isfinite(self.gains)):
            raise NdoError(f'observer gains must be finite and >= 0 1/s, got {self.gains!r}')
        if not sample_period > 0.0:
            raise NdoError(f'sample_period must be > 0 s, got {sample_period!r}')
        self.sample_period = sample_period
        self.decay = np.exp(-self.gains * sample_period)
        self.z = None
        self._previous = None
        # Filters exist only where a corner is > 0: off, the recursion is today's, bit for bit.
        self.input_filters = [None, None]
        self.estimate_filter = None
        try:
            for index, corner in enumerate((velocity_filter_hz, current_filter_hz)):
                if np.any(np.asarray(corner, float) != 0.0):
                    self.input_filters[index] = LowPass(corner, sample_period, (n,),
                                                        filter_order)
            if np.any(np.asarray(estimate_filter_hz, float) != 0.0):
                corner = np.broadcast_to(np.asarray(estimate_filter_hz, float), (n,))
                self.estimate_filter = LowPass(np.vstack((corner, corner)), sample_period,
                                               (2, n), filter_order)
        except AbsmcError as error:
            raise NdoError(f'observer filters: {error}') from None
        self._filtered = None

    @classmethod
    def from_parameters(cls, settings):
        """The NDO of the observer node's parameters (ndo_observer.registry)."""
        model = settings.model()
        filters = {key: settings.per_joint(key, [0.0])
                   for key in ('velocity_filter_hz', 'current_filter_hz', 'estimate_filter_hz')}
        # Defaults: the observer settings recorded with a run that predates the filters lack
        # them.
        return cls(model, settings.per_joint('gain_d2'), settings.per_joint('gain_d3'),
                   settings.sample_period, filter_order=settings.get('filter_order', 1),
                   **filters)

    def set_parameter(self, key, value):
        """Change gain_d2 or gain_d3 (ndarray (n,), 1/s) from the next update on.

        The estimate is kept continuous: z is shifted by the gain step times the held x
        (D_hat = z + l*x), so a new gain changes how fast the estimate follows, not its
        value at the change.

        Raises
        ------
        NdoError
            For another name or a gain < 0 or not finite.
        """
        rows = {'gain_d2': 0, 'gain_d3': 1}
        if key not in rows:
            raise NdoError(f'{key} cannot change on a running observer; gains that can: '
                           'gain_d2, gain_d3')
        gain = np.array(value, float).reshape(-1)
        if gain.shape != (self.joint_count,) or np.any(gain < 0.0) \
                or not np.all(np.isfinite(gain)):
            raise NdoError(f'{key} must be finite and >= 0 1/s, one value per joint, got '
                           f'{gain!r}')
        row = rows[key]
        if self.z is not None:
            held = self._previous[1 + row]
            self.z[row] = self.z[row] - (gain - self.gains[row]) * held
        self.gains[row] = gain
        self.decay = np.exp(-self.gains * self.sample_period)

    @property
    def initialized(self):
        """Whether reset() has given the observer its initial state."""
        return self.z is not None

    @property
    def joint_count(self):
        """Number of joints n."""
        return self.model.joint_count

    @property
    def filtered(self):
        """Whether an input or estimate filter is on."""
        return self.estimate_filter is not None or self.input_filters != [None, None]

    def _filter_inputs(self, dq, i, start):
        values = []
        for value, low_pass in zip((dq, i), self.input_filters):
            if low_pass is not None:
                if start:
                    low_pass.reset(value)
                value = low_pass.update(value)
            values.append(value)
        return values

    def reset(self, q, dq, i):
        """Start at sample 0 so that D_hat(0) = 0: z = -l*x(0)."""
        self.z = -self.gains * np.vstack((dq, i))
        self._previous = (np.array(q, float), np.array(dq, float), np.array(i, float))
        if self.filtered:
            self._filter_inputs(np.array(dq, float), np.array(i, float), True)
            if self.estimate_filter is not None:
                self.estimate_filter.reset(np.zeros((2, self.joint_count)))
            self._filtered = np.zeros((2, self.joint_count))

    def estimate(self, dq, i):
        """Current estimate (2, n): row 0 D2_hat in rad/s², row 1 D3_hat in A/s.

        dq, i are x_k of the sample last given to reset() or update(). With a filter on,
        that sample's filtered estimate is returned (the filters hold x_k already).
        """
        if self._filtered is not None:
            return self._filtered.copy()
        return self.z + self.gains * np.vstack((dq, i))

    def update(self, q, dq, i, applied_command):
        """Advance to sample k from x_k and the command applied over the last sample.

        Parameters
        ----------
        q, dq, i : array_like, shape (n,)
            x_k: positions (rad), velocities (rad/s), currents (A).
        applied_command : array_like, shape (n,)
            u_{k-1} in V.

        Returns
        -------
        ndarray, shape (2, n)
            D_hat_k: row 0 in rad/s², row 1 in A/s.
        """
        q = np.asarray(q, float)
        dq = np.asarray(dq, float)
        i = np.asarray(i, float)
        u = np.asarray(applied_command, float)
        n = self.joint_count
        for name, value in (('q', q), ('dq', dq), ('i', i), ('applied_command', u)):
            if value.shape != (n,) or not np.all(np.isfinite(value)):
                raise NdoError(f'{name}: expected {n} finite values, got {value!r}')
        if self.z is None:
            raise NdoError('update() before reset(): the observer has no initial state')
        q0, dq0, i0 = self._previous
        held_x = np.vstack((dq0, i0))
        held_phi = np.vstack((self.model.phi2(q0, dq0, i0), self.model.phi3(dq0, i0, u)))
        self.z = self.decay * self.z - (1.0 - self.decay) * (self.gains * held_x + held_phi)
        if not self.filtered:
            self._previous = (q, dq, i)
            return self.estimate(dq, i)
        dq, i = self._filter_inputs(dq, i, False)
        self._previous = (q, dq, i)
        estimate = self.z + self.gains * np.vstack((dq, i))
        if self.estimate_filter is not None:
            estimate = self.estimate_filter.update(estimate)
        self._filtered = estimate
        return estimate.copy()


def build_observer(values, joint_count):
    """The observer described by validated ndo_observer parameters (see PARAMETERS)."""
    # .get: the observer settings recorded with a run that predates the plugins lack it.
    name = values.get('observer_type', 'ndo')
    plugin = REGISTRY.get(name)
    return plugin.from_parameters(
        ObserverSettings(name, parameter_prefix(name, plugin), values, joint_count))


# Every registered observer's parameters, the model, and the choice among them.
PARAMETERS = (REGISTRY.parameters(parameter_prefix) + motor_parameters('model')
              + [Param('observer_type', 'ndo', 'which observer runs',
                       choices=REGISTRY.names())])
