"""Linear ADRC: a third-order extended state observer per joint and its feedback (ROS-free).

docs/control_law.md, "ADRC". The mechanical channel is taken as q'' = F + b0*i_ref (b0 the
nominal a, in rad/(s^2*A)), with F the total disturbance: -b*dq + c*sin(q) + D2 and the
current loop's error a*(i - i_ref). The linear ESO (Gao 2003, bandwidth parameterisation)::

    e = q - z1
    z1' = z2 + 3*wo*e,   z2' = z3 + b0*i_ref + 3*wo^2*e,   z3' = wo^3*e

has its error poles at -wo (three), so z3 follows a step in F as
1 - exp(-wo*t)*(1 + wo*t + (wo*t)^2/2). The feedback, poles at -wc (two)::

    i_ref = (wc^2*(yd - z1) + 2*wc*(yd' - z2) + yd'' - z3)/b0

i_ref bounded by an optional current limit (the ESO is fed the bounded value), and an
inner PI current loop, the electrical drift cancelled, double pole at -wi/2 (its integral
rejects D3, which a proportional loop would leave as a current error |D3|/wi)::

    u = (1/g)*(wi*e_i + (wi^2/4)*integral(e_i) - f(x)),     e_i = i_ref - i

Forward Euler at Ts, stable for wo*Ts < 2 (the discrete error poles are 1 - wo*Ts).
"""

import numpy as np

from absmc_common.parameters import Param
from absmc_controller.errors import ControllerError


class ExtendedStateObserver:
    """Third-order linear ESO of y'' = F + b0*v with gains 3*wo, 3*wo^2, wo^3.

    Parameters
    ----------
    bandwidth : array_like, shape (n,)
        wo in rad/s, > 0.
    b0 : array_like, shape (n,)
        Input gain (unit of y'' per unit of v), != 0.
    sample_period : float
        Ts in s; wo*Ts < 2 is required (Euler stability).
    joint_count : int
        n.
    """

    def __init__(self, bandwidth, b0, sample_period, joint_count):
        n = joint_count
        self.bandwidth = np.broadcast_to(np.asarray(bandwidth, float), (n,)).copy()
        self.b0 = np.broadcast_to(np.asarray(b0, float), (n,)).copy()
        if not sample_period > 0.0:
            raise ControllerError(f'sample_period must be > 0 s, got {sample_period!r}')
        if (np.any(self.bandwidth <= 0.0) or not np.all(np.isfinite(self.bandwidth))
                or np.any(self.bandwidth * sample_period >= 2.0)):
            raise ControllerError(f'ESO bandwidth must be in (0, 2/Ts) = (0, '
                                  f'{2.0 / sample_period}) rad/s, got {self.bandwidth!r}')
        if np.any(self.b0 == 0.0) or not np.all(np.isfinite(self.b0)):
            raise ControllerError(f'ESO b0 must be finite and non-zero, got {self.b0!r}')
        w = self.bandwidth
        self.gains = np.vstack((3.0 * w, 3.0 * w * w, w * w * w))
        self.sample_period = float(sample_period)
        self.z = np.zeros((3, n))
        self.initialized = False

    def reset(self, y=None, dy=None):
        """z = (y, dy, 0); without y, the first :meth:`update` starts there."""
        self.z[:] = 0.0
        self.initialized = y is not None
        if y is not None:
            self.z[0] = y
            self.z[1] = 0.0 if dy is None else dy

    def update(self, y, v):
        """Advance one sample with the measurement y_k and the input v_k held over it.

        Returns z_k, the estimate used at sample k (before the step), shape (3, n).
        """
        if not self.initialized:
            self.reset(y)
        estimate = self.z.copy()
        e = y - self.z[0]
        rate = np.vstack((self.z[1], self.z[2] + self.b0 * v, np.zeros_like(e)))
        self.z = self.z + self.sample_period * (rate + self.gains * e)
        return estimate


class Adrc:
    """Linear ADRC of n DC-motor joints: ESO on q, PD on the estimate, current loop."""

    PLUGIN_ORDER = 5
    uses_observer = False
    # error = yd - q first, as PID + RC's: the analysis reads it to tell which state each
    # command came from (absmc_analysis.freshness)
    DIAGNOSTIC_LABELS = ('error', 'z1', 'z2', 'z3', 'current_reference')
    # Defaults for paper_sim (docs/control_law.md): wc = 50 rad/s as the back-stepping k1, k2;
    # wo = 6*wc; wi = 1/(2*Ts).
    PARAMETERS = (
        # dynamic: settable on the running node (set_parameter).
        Param('controller_bandwidth', [50.0], 'closed-loop bandwidth wc (double pole at -wc), '
              'per joint', 'rad/s', low=1e-12, dynamic=True),
        Param('observer_bandwidth', [300.0], 'ESO bandwidth wo (triple pole at -wo), < 2/Ts, '
              'per joint', 'rad/s', low=1e-12, dynamic=True),
        Param('current_bandwidth', [500.0], 'inner PI current loop gain wi (double pole at '
              '-wi/2), < 2/Ts, per joint', '1/s', low=0.0, dynamic=True),
        Param('b0', [0.0], 'ESO input gain b0; 0: the nominal model a, per joint',
              'rad/(s^2*A)', low=0.0),
        Param('current_limit', [0.0], 'bound on i_ref (the drive current limit less a '
              'margin), fed to the ESO as bounded (no wind-up); 0: none, per joint', 'A',
              low=0.0),
    )

    def __init__(self, model, controller_bandwidth, observer_bandwidth, current_bandwidth,
                 b0, sample_period, current_limit=0.0):
        n = model.joint_count
        self.model = model
        b0 = np.broadcast_to(np.asarray(b0, float), (n,))
        self.b0 = np.where(b0 == 0.0, model.a, b0)
        self.eso = ExtendedStateObserver(observer_bandwidth, self.b0, sample_period, n)
        wc = np.broadcast_to(np.asarray(controller_bandwidth, float), (n,))
        wi = np.broadcast_to(np.asarray(current_bandwidth, float), (n,))
        if np.any(wc <= 0.0) or not np.all(np.isfinite(wc)):
            raise ControllerError(f'controller_bandwidth must be finite and > 0 rad/s, got '
                                  f'{wc!r}')
        if np.any(wi < 0.0) or np.any(wi * sample_period >= 2.0):
            raise ControllerError(f'current_bandwidth must be in [0, 2/Ts) 1/s, got {wi!r}')
        self.kp = wc * wc
        self.kd = 2.0 * wc
        self.current_gain = wi.copy()
        self.current_integral_gain = 0.25 * wi * wi
        self.sample_period = float(sample_period)
        self._current_integral = np.zeros(n)
        limit = np.broadcast_to(np.asarray(current_limit, float), (n,))
        if np.any(limit < 0.0) or not np.all(np.isfinite(limit)):
            raise ControllerError(f'current_limit must be finite and >= 0 A, got {limit!r}')
        self.current_limit = np.where(limit > 0.0, limit, np.inf)
        self.diagnostics = np.zeros((5, n))

    @classmethod
    def from_parameters(cls, settings):
        """Build from the controller node's ``adrc.*``."""
        return cls(settings.model(), *(settings.per_joint(key) for key in (
            'controller_bandwidth', 'observer_bandwidth', 'current_bandwidth', 'b0')),
            settings.sample_period, settings.per_joint('current_limit'))

    def set_parameter(self, key, value):
        """Change a bandwidth (ndarray (n,)) from the next step on; the states are kept.

        Raises
        ------
        ControllerError
            For another name, or a bandwidth out of its range (wc > 0, wo in (0, 2/Ts), wi
            in [0, 2/Ts)).
        """
        w = np.array(value, float).reshape(-1)
        ts = self.sample_period
        if w.shape != self.kp.shape or not np.all(np.isfinite(w)):
            raise ControllerError(f'{key} must be finite, one value per joint, got {w!r}')
        if key == 'controller_bandwidth':
            if np.any(w <= 0.0):
                raise ControllerError(f'{key} must be > 0 rad/s, got {w!r}')
            self.kp, self.kd = w * w, 2.0 * w
        elif key == 'observer_bandwidth':
            if np.any(w <= 0.0) or np.any(w * ts >= 2.0):
                raise ControllerError(f'ESO bandwidth must be in (0, 2/Ts) = (0, {2.0 / ts}) '
                                      f'rad/s, got {w!r}')
            self.eso.bandwidth = w
            self.eso.gains = np.vstack((3.0 * w, 3.0 * w * w, w * w * w))
        elif key == 'current_bandwidth':
            if np.any(w < 0.0) or np.any(w * ts >= 2.0):
                raise ControllerError(f'current_bandwidth must be in [0, 2/Ts) = [0, '
                                      f'{2.0 / ts}) 1/s, got {w!r}')
            self.current_gain, self.current_integral_gain = w.copy(), 0.25 * w * w
        else:
            raise ControllerError(f'{key} cannot change on a running controller; gains that '
                                  'can: controller_bandwidth, observer_bandwidth, '
                                  'current_bandwidth')

    def reset(self):
        """The ESO starts again at the next sample's position."""
        self.eso.reset()
        self._current_integral[:] = 0.0
        self.diagnostics[:] = 0.0

    def step(self, q, dq, i, reference, estimate):
        """Motor voltages u_k (n,) in V.

        q (rad), dq (rad/s), i (A): (n,); reference (4, n): yd, yd', yd'', yd'''; the
        estimate is ignored (the ESO is the observer).
        """
        if not self.eso.initialized:
            self.eso.reset(q, dq)
        z1, z2, z3 = self.eso.z
        yd, yd1, yd2, _ = reference
        current_reference = (self.kp * (yd - z1) + self.kd * (yd1 - z2) + yd2 - z3) / self.b0
        # The ESO is told the current that can flow: a bound it does not know winds z3 up.
        current_reference = np.clip(current_reference, -self.current_limit, self.current_limit)
        self.diagnostics[0] = yd - q
        self.diagnostics[1] = z1
        self.diagnostics[2] = z2
        self.diagnostics[3] = z3
        self.diagnostics[4] = current_reference
        self.eso.update(q, current_reference)
        m = self.model
        error = current_reference - i
        voltage = (self.current_gain * error
                   + self.current_integral_gain * self._current_integral - m.f(dq, i)) / m.g
        self._current_integral = self._current_integral + self.sample_period * error
        return voltage
