"""The controllers by name, their parameters and one factory (ROS-free).

Every controller has the same small interface::

    u = controller.step(q, dq, i, reference, estimate)   # (n,) V
    controller.uses_observer                               # whether estimate is used
    controller.diagnostics, controller.DIAGNOSTIC_LABELS   # internal signals, (m, n)
    controller.reset()

Names:

- ``absmc``: adaptive back-stepping SMC with smooth switching, fed by the NDO;
- ``absmc_no_ndo``: the same with D_hat = 0;
- ``smc_sign``: classical back-stepping SMC with sgn and no NDO (the chattering reference);
- ``pid_rc``: PID with series plug-in repetitive control.
"""

from absmc_common.motor_model import motor_parameters, MotorJointModel
from absmc_common.parameters import Param, per_joint
from absmc_controller.backstepping import AdaptiveGain, BacksteppingSlidingMode
from absmc_controller.errors import ControllerError
from absmc_controller.pid_repetitive import PidRepetitive

CONTROLLER_TYPES = ('absmc', 'absmc_no_ndo', 'smc_sign', 'pid_rc')


def _backstepping_parameters(prefix, k, mu2, xi2, delta3, xi3, adaptive):
    params = [
        # k1..k3 can be changed on the running node (ControllerNode applies them).
        Param(f'{prefix}.k1', [k[0]], 'back-stepping gain k1 (position), per joint', '1/s',
              low=0.0, dynamic=True),
        Param(f'{prefix}.k2', [k[1]], 'back-stepping gain k2 (velocity), per joint', '1/s',
              low=0.0, dynamic=True),
        Param(f'{prefix}.k3', [k[2]], 'back-stepping gain k3 (current), per joint', '1/s',
              low=0.0, dynamic=True),
        Param(f'{prefix}.mu2', [mu2], 'switching gain of step 2, per joint', 'rad/s^2',
              low=0.0),
        Param(f'{prefix}.delta3', [delta3],
              'switching gain Delta3 of step 3 (initial value when adaptive), per joint',
              'A/s', low=0.0),
    ]
    if xi2 is not None:
        params += [
            Param(f'{prefix}.xi2', [xi2], 'boundary width xi2 of sat(s2), per joint', 'rad/s',
                  low=1e-12),
            Param(f'{prefix}.xi3', [xi3], 'boundary width xi3 of sat(s3), per joint', 'A',
                  low=1e-12),
        ]
    params += [
        Param(f'{prefix}.velocity_filter_hz', [0.0],
              'corner of the low-pass on the measured joint velocity before every use; 0: '
              'unfiltered, per joint', 'Hz', low=0.0),
        Param(f'{prefix}.current_filter_hz', [0.0],
              'corner of the low-pass on the measured motor current before every use; 0: '
              'unfiltered, per joint', 'Hz', low=0.0),
        Param(f'{prefix}.acceleration_filter_hz', [0.0],
              "x2' in alpha2_dot: 0 from the model (a*i - b*dq + c*sin(q) + D2_hat); > 0 the "
              'corner of the filtered derivative of the measured velocity, per joint', 'Hz',
              low=0.0),
        Param(f'{prefix}.filter_order', 1, 'order of those filters (critically damped)', '',
              low=1, high=2),
        Param(f'{prefix}.current_limit', [0.0], 'bound on the virtual current alpha2 (the '
              "drive's current limit less a margin); 0: none, per joint", 'A', low=0.0),
    ]
    if adaptive:
        params += [
            Param(f'{prefix}.adaptive', False, 'adapt Delta3 by sigma-modification'),
            Param(f'{prefix}.adaptive_rate', [2000.0], 'adaptation rate gamma, per joint',
                  '1/s^2', low=0.0),
            Param(f'{prefix}.adaptive_leakage', [0.5], 'sigma-modification leakage sigma, '
                  'per joint', '1/s', low=0.0),
            Param(f'{prefix}.adaptive_dead_zone', [0.005], 'dead zone eps on |s3|, per joint',
                  'A', low=0.0),
            Param(f'{prefix}.adaptive_min', [1.0], 'lower bound of Delta3, per joint', 'A/s',
                  low=0.0),
            Param(f'{prefix}.adaptive_max', [100.0], 'upper bound of Delta3, per joint',
                  'A/s', low=0.0),
        ]
    return params


# Defaults are the reference gains of control_law.md sec. 6, except: absmc_no_ndo's xi3 (3 A, the
# smallest boundary layer that does not chatter at 1 kHz with Delta3 = 4500 A/s, with a 25 %
# margin) and pid_rc's repetitive shape (phase lead 26 samples with the 41-tap Q, the lead
# that makes the learning converge with the section-6 PID gains on the Table I joint).
# docs/pid_rc_tuning.md: how both were found, and the tuned paper_sim values.
PARAMETERS = (
    [Param('controller_type', 'absmc', 'which controller runs', choices=CONTROLLER_TYPES)]
    + motor_parameters('model')
    + _backstepping_parameters('absmc', (50.0, 50.0, 150.0), 0.0, 0.5, 6.0, 0.05, True)
    + _backstepping_parameters('absmc_no_ndo', (50.0, 50.0, 150.0), 0.0, 0.5, 4500.0, 3.0,
                               False)
    + _backstepping_parameters('smc_sign', (50.0, 50.0, 150.0), 0.0, None, 4500.0, None,
                               False)
    + [
        Param('pid_rc.kp', [10.0], 'proportional gain, per joint', 'V/rad', low=0.0),
        Param('pid_rc.ki', [20.0], 'integral gain, per joint', 'V/(rad*s)', low=0.0),
        Param('pid_rc.kd', [0.2], 'derivative gain on measured velocity, per joint',
              'V*s/rad', low=0.0),
        Param('pid_rc.derivative_filter_hz', [0.0],
              'corner of the low-pass on the measured velocity of the derivative term; 0: '
              'unfiltered, per joint', 'Hz', low=0.0),
        Param('pid_rc.filter_order', 1, 'order of that filter (critically damped)', '',
              low=1, high=2),
        Param('pid_rc.period', 6.283185307179586,
              'repetitive period T (the reference period); 0 disables repetitive control',
              's', low=0.0),
        Param('pid_rc.learning_gain', 1.0, 'repetitive learning gain kr, < 2; 0 disables '
              'repetitive control', '', low=0.0, high=2.0),
        Param('pid_rc.phase_lead', 26, 'repetitive phase lead m', 'samples', low=0),
        Param('pid_rc.filter_half_width', 20, 'Q filter half width (taps = 2*w + 1)',
              'samples', low=0),
        Param('pid_rc.learning_start', 0.0,
              'time after start from which the repetitive memory learns the error (the '
              'start transient is not learned); 0 learns from the first sample', 's',
              low=0.0),
        Param('pid_rc.learning_ramp', 0.0,
              'raised-cosine fade-in of the learned error after learning_start; 0 is a step',
              's', low=0.0),
    ]
)


def build_controller(values, joint_count, sample_period, controller_type=None):
    """Build a controller from validated parameters (see PARAMETERS).

    Parameters
    ----------
    values : dict
        Validated parameters of the controller node.
    joint_count : int
        n.
    sample_period : float
        Ts in s.
    controller_type : str, optional
        Overrides ``values['controller_type']``.

    Raises
    ------
    ControllerError
        For an unknown controller name or inconsistent gains.
    """
    name = controller_type or values['controller_type']
    if name not in CONTROLLER_TYPES:
        raise ControllerError(f'unknown controller {name!r}; expected one of: '
                              + ', '.join(CONTROLLER_TYPES))

    def joint_values(key):
        return per_joint(values[key], key, joint_count)

    if name == 'pid_rc':
        return PidRepetitive(
            joint_values('pid_rc.kp'), joint_values('pid_rc.ki'), joint_values('pid_rc.kd'),
            sample_period, period=values['pid_rc.period'],
            learning_gain=values['pid_rc.learning_gain'],
            phase_lead=values['pid_rc.phase_lead'],
            filter_half_width=values['pid_rc.filter_half_width'], joint_count=joint_count,
            learning_start=values['pid_rc.learning_start'],
            learning_ramp=values['pid_rc.learning_ramp'],
            derivative_filter_hz=joint_values('pid_rc.derivative_filter_hz'),
            filter_order=values['pid_rc.filter_order'])

    model = MotorJointModel.from_parameters(values, 'model', joint_count)
    gains = {key: joint_values(f'{name}.{key}') for key in ('k1', 'k2', 'k3', 'mu2', 'delta3')}
    filters = {key: joint_values(f'{name}.{key}') for key in (
        'velocity_filter_hz', 'current_filter_hz', 'acceleration_filter_hz', 'current_limit')}
    filters.update(filter_order=values[f'{name}.filter_order'], sample_period=sample_period)
    if name == 'smc_sign':
        return BacksteppingSlidingMode(model, **gains, xi2=0.0, xi3=0.0, switching='sign',
                                       use_observer=False, **filters)
    adaptive = None
    if name == 'absmc' and values['absmc.adaptive']:
        adaptive = AdaptiveGain(
            gains['delta3'], joint_values('absmc.adaptive_rate'),
            joint_values('absmc.adaptive_leakage'), joint_values('absmc.adaptive_dead_zone'),
            joint_values('absmc.adaptive_min'), joint_values('absmc.adaptive_max'),
            sample_period)
    return BacksteppingSlidingMode(
        model, **gains, xi2=joint_values(f'{name}.xi2'), xi3=joint_values(f'{name}.xi3'),
        switching='sat', use_observer=(name == 'absmc'), adaptive_delta3=adaptive, **filters)
