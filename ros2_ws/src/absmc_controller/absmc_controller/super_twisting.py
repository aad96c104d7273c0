"""Super-twisting sliding mode control on the back-stepping surface s3 (ROS-free).

docs/control_law.md, "Super-twisting SMC". The surface is the back-stepping current error
s3 = i - alpha2 (relative degree 1 from u; s = e' + lambda*e would have relative degree 2
through the motor current). With the back-stepping steps 1 and 2 of BacksteppingSlidingMode
(mu2 = 0, no observer), step 3 becomes::

    u = (1/g)*(-k3*s3 - a*s2 - f(x) + alpha2_dot + v)
    v = -k1_st*|s3|^(1/2)*sgn(s3) + w,      w' = -k2_st*sgn(s3)

so that s3' = -k3*s3 - a*s2 + v + rho with rho = D3 (plus model error). The measured-input
filters and the bound on alpha2 are BacksteppingSlidingMode's (off by default). For |rho'| <= Lr
(A/s^2), Levant's sufficient condition for finite-time convergence to s3 = s3' = 0 is
``k2_st > Lr`` and ``k1_st^2 >= 4*Lr*(k2_st + Lr)/(k2_st - Lr)``; then w -> -rho. The
control is continuous (w is an integral of the switching term): no boundary layer.
Discretized with forward Euler at Ts (|s3| then stays within O(k2_st*Ts^2)).
"""

import numpy as np

from absmc_common.parameters import Param
from absmc_controller.backstepping import BacksteppingSlidingMode
from absmc_controller.errors import ControllerError


class SuperTwistingLaw:
    """The super-twisting algorithm v = -k1*|s|^(1/2)*sgn(s) + w, w' = -k2*sgn(s).

    Parameters
    ----------
    k1 : array_like, shape (n,)
        Proportional gain, unit of s^(1/2)/s (A^(1/2)/s on s3).
    k2 : array_like, shape (n,)
        Integral gain, unit of s/s^2 (A/s^2 on s3).
    sample_period : float
        Ts in s.
    joint_count : int
        n.
    """

    def __init__(self, k1, k2, sample_period, joint_count):
        self.k1 = np.broadcast_to(np.asarray(k1, float), (joint_count,)).copy()
        self.k2 = np.broadcast_to(np.asarray(k2, float), (joint_count,)).copy()
        for name, value in (('k1', self.k1), ('k2', self.k2)):
            if np.any(value < 0.0) or not np.all(np.isfinite(value)):
                raise ControllerError(f'super-twisting {name} must be finite and >= 0, got '
                                      f'{value!r}')
        if not sample_period > 0.0:
            raise ControllerError(f'sample_period must be > 0 s, got {sample_period!r}')
        self.sample_period = float(sample_period)
        self.w = np.zeros(joint_count)

    def reset(self):
        """w = 0."""
        self.w[:] = 0.0

    def update(self, s):
        """v_k from s_k, shape (n,); advances w to sample k + 1."""
        sign = np.sign(s)
        v = -self.k1 * np.sqrt(np.abs(s)) * sign + self.w
        self.w = self.w - self.sample_period * self.k2 * sign
        return v


class SuperTwistingSmc:
    """Back-stepping steps 1-2 with a super-twisting step 3, no observer."""

    PLUGIN_ORDER = 4
    uses_observer = False
    DIAGNOSTIC_LABELS = ('s1', 's2', 's3', 'w')
    # Defaults for paper_sim (docs/control_law.md): Lr = 5000 A/s^2 >= |D3'| = 4000 A/s^2,
    # k2_st = 2*Lr, k1_st = 3.5*sqrt(Lr) >= sqrt(12*Lr) (Levant's condition with k2 = 2 Lr).
    PARAMETERS = (
        # dynamic: settable on the running node (set_parameter).
        Param('k1', [50.0], 'back-stepping gain k1 (position), per joint', '1/s', low=0.0,
              dynamic=True),
        Param('k2', [50.0], 'back-stepping gain k2 (velocity), per joint', '1/s', low=0.0,
              dynamic=True),
        Param('k3', [150.0], 'linear gain k3 on s3, per joint', '1/s', low=0.0, dynamic=True),
        Param('sta_k1', [247.5], 'super-twisting gain k1_st on |s3|^(1/2)*sgn(s3), per joint',
              'A^(1/2)/s', low=0.0, dynamic=True),
        Param('sta_k2', [10000.0], 'super-twisting integral gain k2_st on sgn(s3), per joint',
              'A/s^2', low=0.0, dynamic=True),
        # Measured inputs, as the other back-stepping controllers' (all off by default).
        Param('velocity_filter_hz', [0.0],
              'corner of the low-pass on the measured joint velocity before every use; 0: '
              'unfiltered, per joint', 'Hz', low=0.0),
        Param('current_filter_hz', [0.0],
              'corner of the low-pass on the measured motor current before every use; 0: '
              'unfiltered, per joint', 'Hz', low=0.0),
        Param('filter_order', 1, 'order of those filters (critically damped)', '', low=1,
              high=2),
        Param('current_limit', [0.0], 'bound on the virtual current alpha2 (the '
              "drive's current limit less a margin); 0: none, per joint", 'A', low=0.0),
    )

    def __init__(self, model, k1, k2, k3, sta_k1, sta_k2, sample_period,
                 velocity_filter_hz=0.0, current_filter_hz=0.0, filter_order=1,
                 current_limit=0.0):
        n = model.joint_count
        # delta3 = 0: the base's step 3 is the linear part only (its sat term is 0 * finite).
        self.base = BacksteppingSlidingMode(
            model, k1, k2, k3, 0.0, 1.0, 0.0, 1.0, switching='sat', use_observer=False,
            velocity_filter_hz=velocity_filter_hz, current_filter_hz=current_filter_hz,
            filter_order=filter_order, sample_period=sample_period,
            current_limit=current_limit)
        self.law = SuperTwistingLaw(sta_k1, sta_k2, sample_period, n)
        self.model = model
        self.diagnostics = np.zeros((4, n))

    @classmethod
    def from_parameters(cls, settings):
        """Build from the controller node's ``super_twisting.*``."""
        return cls(settings.model(), *(settings.per_joint(key) for key in (
            'k1', 'k2', 'k3', 'sta_k1', 'sta_k2')), settings.sample_period,
            **{key: settings.per_joint(key) for key in (
                'velocity_filter_hz', 'current_filter_hz', 'current_limit')},
            filter_order=settings['filter_order'])

    def set_parameter(self, key, value):
        """Change k1, k2, k3, sta_k1 or sta_k2 (ndarray (n,)) from the next step on.

        Raises
        ------
        ControllerError
            For another name or a value < 0 or not finite.
        """
        if key in ('k1', 'k2', 'k3'):
            self.base.set_parameter(key, value)
            return
        if key not in ('sta_k1', 'sta_k2'):
            raise ControllerError(f'{key} cannot change on a running controller; gains that '
                                  'can: k1, k2, k3, sta_k1, sta_k2')
        array = np.array(value, float).reshape(-1)
        if array.shape != self.law.k1.shape or np.any(array < 0.0) \
                or not np.all(np.isfinite(array)):
            raise ControllerError(f'{key} must be finite and >= 0, one value per joint, got '
                                  f'{array!r}')
        setattr(self.law, key[4:], array)

    def reset(self):
        """w = 0, diagnostics 0."""
        self.base.reset()
        self.law.reset()
        self.diagnostics[:] = 0.0

    def step(self, q, dq, i, reference, estimate):
        """Motor voltages u_k (n,) in V; arguments as BacksteppingSlidingMode.step."""
        u = self.base.step(q, dq, i, reference, None)
        s3 = self.base.diagnostics[2]
        self.diagnostics[:3] = self.base.diagnostics[:3]
        self.diagnostics[3] = self.law.w
        return u + self.law.update(s3) / self.model.g
