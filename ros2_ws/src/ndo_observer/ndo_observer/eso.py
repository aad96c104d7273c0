"""Linear extended state observers for D2 and D3, as an observer plugin ``eso`` (ROS-free).

The NDO's slots (D2_hat in rad/s^2, D3_hat in A/s) from linear ESOs with bandwidth
parameterisation (Gao), the known dynamics of eq. (1) included, per joint:

channel 2, third order on the measured position (D2 the extended state)::

    e = q - z1,  z1' = z2 + 3*w2*e,  z2' = phi2(q, dq, i) + z3 + 3*w2^2*e,  z3' = w2^3*e

channel 3, second order on the measured current::

    e = i - y1,  y1' = phi3(dq, i, u) + y2 + 2*w3*e,  y2' = w3^2*e

D2_hat = z3, D3_hat = y2. The error poles are at -w2 (three) and -w3 (two): a step in D3
reaches D3_hat as 1 - exp(-w3*t)*(1 + w3*t). Advanced by forward Euler over the sample with
x_{k-1} and u_{k-1} held, as the NDO (stable for w*Ts < 2); a bandwidth of 0 switches the
channel off (its estimate stays 0). Unlike the NDO, channel 2 needs no velocity
measurement in its innovation (only q), but it uses dq in phi2.
"""

import numpy as np

from absmc_common.parameters import Param
from ndo_observer.errors import NdoError


class ExtendedStateObserverPair:
    """ESOs on channels 2 and 3 of n joints.

    Parameters
    ----------
    model : absmc_common.motor_model.MotorJointModel
        Nominal model of n joints.
    bandwidth_d2, bandwidth_d3 : array_like, shape (n,)
        w2, w3 in rad/s, each in [0, 2/Ts); 0 switches that channel off.
    sample_period : float
        Ts in s.
    """

    PARAMETERS = (
        # dynamic: settable on the running node (set_parameter).
        Param('bandwidth_d2', [0.0], 'ESO bandwidth w2 of channel 2 (third order on q); 0: '
              'off, per joint', 'rad/s', low=0.0, dynamic=True),
        Param('bandwidth_d3', [500.0], 'ESO bandwidth w3 of channel 3 (second order on i); 0: '
              'off, per joint', 'rad/s', low=0.0, dynamic=True),
    )
    initialized = False
    PLUGIN_ORDER = 1

    def __init__(self, model, bandwidth_d2, bandwidth_d3, sample_period):
        n = model.joint_count
        self.model = model
        if not sample_period > 0.0:
            raise NdoError(f'sample_period must be > 0 s, got {sample_period!r}')
        w = np.vstack((np.broadcast_to(np.asarray(bandwidth_d2, float), (n,)),
                       np.broadcast_to(np.asarray(bandwidth_d3, float), (n,))))
        if (np.any(w < 0.0) or not np.all(np.isfinite(w))
                or np.any(w * sample_period >= 2.0)):
            raise NdoError(f'ESO bandwidths must be in [0, 2/Ts) = [0, {2.0 / sample_period}) '
                           f'rad/s, got {w!r}')
        self.bandwidths = w
        self.sample_period = float(sample_period)
        self.z = self.y = self._previous = None

    @classmethod
    def from_parameters(cls, settings):
        """Build from the observer node's ``eso.*`` (ndo_observer.registry)."""
        return cls(settings.model(), settings.per_joint('bandwidth_d2'),
                   settings.per_joint('bandwidth_d3'), settings.sample_period)

    def set_parameter(self, key, value):
        """Change bandwidth_d2 or bandwidth_d3 (ndarray (n,), rad/s) from the next update on.

        The states are kept. A channel cannot be switched on or off live (its states are
        held at 0 while off).

        Raises
        ------
        NdoError
            For another name, a bandwidth outside (0, 2/Ts), or one that switches a channel
            on or off.
        """
        rows = {'bandwidth_d2': 0, 'bandwidth_d3': 1}
        if key not in rows:
            raise NdoError(f'{key} cannot change on a running observer; gains that can: '
                           'bandwidth_d2, bandwidth_d3')
        w = np.array(value, float).reshape(-1)
        limit = 2.0 / self.sample_period
        if w.shape != (self.joint_count,) or not np.all(np.isfinite(w)) \
                or np.any(w < 0.0) or np.any(w >= limit):
            raise NdoError(f'{key} must be in [0, 2/Ts) = [0, {limit}) rad/s, one value per '
                           f'joint, got {w!r}')
        row = rows[key]
        if np.any((w > 0.0) != (self.bandwidths[row] > 0.0)):
            raise NdoError(f'{key}: a channel cannot be switched on or off on a running '
                           f'observer (now {self.bandwidths[row]!r})')
        self.bandwidths[row] = w

    @property
    def joint_count(self):
        """Number of joints n."""
        return self.model.joint_count

    def reset(self, q, dq, i):
        """Start at sample 0 from x_0 with D_hat = 0."""
        q, dq, i = (np.array(v, float) for v in (q, dq, i))
        n = self.joint_count
        self.z = np.vstack((q, dq, np.zeros(n)))
        self.y = np.vstack((i, np.zeros(n)))
        self._previous = (q, dq, i)
        self.initialized = True

    def estimate(self, dq, i):
        """Current estimate (2, n): D2_hat (rad/s^2), D3_hat (A/s)."""
        return np.vstack((self.z[2], self.y[1]))

    def update(self, q, dq, i, applied_command):
        """Advance to sample k from x_k and u_{k-1} (V); return D_hat_k (2, n)."""
        if self.z is None:
            raise NdoError('update() before reset(): the observer has no initial state')
        n = self.joint_count
        values = [np.asarray(v, float) for v in (q, dq, i, applied_command)]
        for name, value in zip(('q', 'dq', 'i', 'applied_command'), values):
            if value.shape != (n,) or not np.all(np.isfinite(value)):
                raise NdoError(f'{name}: expected {n} finite values, got {value!r}')
        q0, dq0, i0 = self._previous
        w2, w3 = self.bandwidths
        ts = self.sample_period
        z, y = self.z, self.y
        e2 = q0 - z[0]
        e3 = i0 - y[0]
        phi2 = self.model.phi2(q0, dq0, i0)
        phi3 = self.model.phi3(dq0, i0, values[3])
        on2, on3 = w2 > 0.0, w3 > 0.0
        self.z = np.where(on2, z + ts * np.vstack((z[1] + 3.0 * w2 * e2,
                                                   phi2 + z[2] + 3.0 * w2 * w2 * e2,
                                                   w2 ** 3 * e2)), 0.0)
        self.y = np.where(on3, y + ts * np.vstack((phi3 + y[1] + 2.0 * w3 * e3,
                                                   w3 * w3 * e3)), 0.0)
        self._previous = tuple(values[:3])
        return self.estimate(values[1], values[2])
