"""The back-stepping controllers as plugins: absmc, absmc_no_ndo, smc_sign (ROS-free).

Each is :class:`BacksteppingSlidingMode` with its own parameter section and defaults
(absmc_controller.registry describes the contract). Defaults are the reference gains of
control_law.md sec. 6, except absmc_no_ndo's xi3 (3 A, the smallest boundary layer that does
not chatter at 1 kHz with Delta3 = 4500 A/s, with a 25 % margin); docs/pid_rc_tuning.md.
"""

from absmc_common.parameters import Param
from absmc_controller.backstepping import AdaptiveGain, BacksteppingSlidingMode


def backstepping_parameters(k, mu2, xi2, delta3, xi3, adaptive):
    """Param specs (relative names) of one back-stepping controller section."""
    params = [
        # dynamic: settable on the running node (BacksteppingSlidingMode.set_parameter).
        Param('k1', [k[0]], 'back-stepping gain k1 (position), per joint', '1/s', low=0.0,
              dynamic=True),
        Param('k2', [k[1]], 'back-stepping gain k2 (velocity), per joint', '1/s', low=0.0,
              dynamic=True),
        Param('k3', [k[2]], 'back-stepping gain k3 (current), per joint', '1/s', low=0.0,
              dynamic=True),
        Param('mu2', [mu2], 'switching gain of step 2, per joint', 'rad/s^2', low=0.0,
              dynamic=True),
        Param('delta3', [delta3],
              'switching gain Delta3 of step 3 (initial value when adaptive), per joint',
              'A/s', low=0.0, dynamic=True),
    ]
    if xi2 is not None:
        params += [
            Param('xi2', [xi2], 'boundary width xi2 of sat(s2), per joint', 'rad/s',
                  low=1e-12, dynamic=True),
            Param('xi3', [xi3], 'boundary width xi3 of sat(s3), per joint', 'A', low=1e-12,
                  dynamic=True),
        ]
    params += [
        Param('velocity_filter_hz', [0.0],
              'corner of the low-pass on the measured joint velocity before every use; 0: '
              'unfiltered, per joint', 'Hz', low=0.0),
        Param('current_filter_hz', [0.0],
              'corner of the low-pass on the measured motor current before every use; 0: '
              'unfiltered, per joint', 'Hz', low=0.0),
        Param('acceleration_filter_hz', [0.0],
              "x2' in alpha2_dot: 0 from the model (a*i - b*dq + c*sin(q) + D2_hat); > 0 the "
              'corner of the filtered derivative of the measured velocity, per joint', 'Hz',
              low=0.0),
        Param('filter_order', 1, 'order of those filters (critically damped)', '', low=1,
              high=2),
        Param('current_limit', [0.0], 'bound on the virtual current alpha2 (the '
              "drive's current limit less a margin); 0: none, per joint", 'A', low=0.0),
    ]
    if adaptive:
        params += [
            Param('adaptive', False, 'adapt Delta3 by sigma-modification'),
            Param('adaptive_rate', [2000.0], 'adaptation rate gamma, per joint', '1/s^2',
                  low=0.0),
            Param('adaptive_leakage', [0.5], 'sigma-modification leakage sigma, per joint',
                  '1/s', low=0.0),
            Param('adaptive_dead_zone', [0.005], 'dead zone eps on |s3|, per joint', 'A',
                  low=0.0),
            Param('adaptive_min', [1.0], 'lower bound of Delta3, per joint', 'A/s', low=0.0),
            Param('adaptive_max', [100.0], 'upper bound of Delta3, per joint', 'A/s',
                  low=0.0),
        ]
    return tuple(params)


def _common(settings):
    model = settings.model()
    gains = {key: settings.per_joint(key) for key in ('k1', 'k2', 'k3', 'mu2', 'delta3')}
    gains.update({key: settings.per_joint(key) for key in (
        'velocity_filter_hz', 'current_filter_hz', 'acceleration_filter_hz', 'current_limit')})
    gains.update(filter_order=settings['filter_order'], sample_period=settings.sample_period)
    return model, gains


class Absmc(BacksteppingSlidingMode):
    """ABSMC: smooth switching, fed by the NDO, optionally adaptive Delta3."""

    PLUGIN_ORDER = 0
    uses_observer = True
    PARAMETERS = backstepping_parameters((50.0, 50.0, 150.0), 0.0, 0.5, 6.0, 0.05, True)

    @classmethod
    def from_parameters(cls, settings):
        """Build from the controller node's ``absmc.*``."""
        model, gains = _common(settings)
        adaptive = None
        if settings['adaptive']:
            adaptive = AdaptiveGain(
                gains['delta3'], settings.per_joint('adaptive_rate'),
                settings.per_joint('adaptive_leakage'),
                settings.per_joint('adaptive_dead_zone'), settings.per_joint('adaptive_min'),
                settings.per_joint('adaptive_max'), settings.sample_period)
        return cls(model, **gains, xi2=settings.per_joint('xi2'),
                   xi3=settings.per_joint('xi3'), switching='sat', use_observer=True,
                   adaptive_delta3=adaptive)


class AbsmcNoNdo(BacksteppingSlidingMode):
    """ABSMC with D_hat = 0 (no observer)."""

    PLUGIN_ORDER = 1
    uses_observer = False
    PARAMETERS = backstepping_parameters((50.0, 50.0, 150.0), 0.0, 0.5, 4500.0, 3.0, False)

    @classmethod
    def from_parameters(cls, settings):
        """Build from the controller node's ``absmc_no_ndo.*``."""
        model, gains = _common(settings)
        return cls(model, **gains, xi2=settings.per_joint('xi2'),
                   xi3=settings.per_joint('xi3'), switching='sat', use_observer=False)


class SmcSign(BacksteppingSlidingMode):
    """Classical back-stepping SMC with sgn and no NDO (the chattering reference)."""

    PLUGIN_ORDER = 2
    uses_observer = False
    PARAMETERS = backstepping_parameters((50.0, 50.0, 150.0), 0.0, None, 4500.0, None, False)

    @classmethod
    def from_parameters(cls, settings):
        """Build from the controller node's ``smc_sign.*``."""
        model, gains = _common(settings)
        return cls(model, **gains, xi2=0.0, xi3=0.0, switching='sign', use_observer=False)
