"""arm_sim's parameters and the plant factory (ROS-free)."""

import numpy as np

from absmc_common.motor_model import motor_parameters, MotorJointModel
from absmc_common.parameters import Param, per_joint
from absmc_common.resources import Closing
from arm_sim.disturbances import DisturbanceSet
from arm_sim.drive import PowerStage
from arm_sim.errors import ArmSimError
from arm_sim.friction import JointFriction
from arm_sim.plant import AnalyticJointPlant, DriveLimits, LIMIT_ACTIONS
from arm_sim.sensors import encoder_resolution, Sensors, VELOCITY_SOURCES
from dual_arm_description import robot_model

# 'pybullet_single_link': eq. (1) with the mechanics integrated by PyBullet
# (arm_sim.pybullet_plant), same parameters and interface as 'analytic'.
# 'dual_arm': the 14-joint humanoid arms (arm_sim.dual_arm_plant, docs/robot.md).
PLANT_TYPES = ('analytic', 'pybullet_single_link', 'dual_arm')

# The robot's drives are 48 V servo drives (docs/robot.md, "Drives: motors and gears"); the
# paper's single joint states no supply, and gets the same (its commands stay below 10 V).
SUPPLY_VOLTAGE = 48.0
# The current bound of the physical range, in stall currents command_limit/R: the back-EMF
# of a joint driven backwards at speed can add at most about the supply's own current.
CURRENT_BOUND_STALLS = 2.0

PARAMETERS = (
    [
        Param('plant_type', 'analytic', 'plant model', choices=PLANT_TYPES),
        # high: the largest ROS time stamp (int32 seconds).
        Param('duration', 20.0, 'simulated time of the run; 0 runs until stopped', 's',
              low=0.0, high=2147483647.0),
        Param('substeps', 4, 'integration steps per sample: RK4 steps (analytic) or physics '
              'steps (pybullet_single_link)', '', low=1, high=1000),
        Param('initial_position', [0.0], 'joint positions at t = 0, per joint', 'rad'),
        Param('initial_velocity', [0.0], 'joint velocities at t = 0, per joint', 'rad/s'),
        Param('initial_current', [0.0], 'motor currents at t = 0, per joint', 'A'),
        Param('disturbances', [], "injected terms, '<joint> <channel> <term> key=value ...' "
              '(see arm_sim.disturbances)', kind='string_array'),
        Param('command_timeout', 0.05, 'realtime watchdog: after this long without a valid '
              'command the plant applies zero voltage', 's', low=0.0),
        Param('startup_timeout', 30.0, 'how long to wait for the graph to connect', 's',
              low=0.0),
        Param('wait_for_subscribers', 0, 'lockstep: number of /joint_states subscribers '
              '(observer, controller, recorder) to wait for before sample 0', '', low=0),
        Param('statistics_period', 1.0, 'period of the plant status (both modes) and of the '
              'realtime loop statistics', 's', low=0.01),
        Param('command_limit', [SUPPLY_VOLTAGE], "the drive's command limit, per joint: "
              'commands beyond +-command_limit are limited (command_limit_action), counted '
              'and logged', 'V', low=1e-9),
        Param('command_limit_action', 'clamp', 'a command beyond command_limit: clamp = each '
              'joint saturated at +-command_limit; reject = refused, 0 V applied over the '
              'sample', choices=LIMIT_ACTIONS),
        Param('current_limit', [0.0], 'physical range: |motor current| above this is out of '
              'range (counted in the plant status, flagged in metrics.json), per joint; 0: '
              f'{CURRENT_BOUND_STALLS:g} x command_limit / motor.R', 'A', low=0.0),
    ]
    + motor_parameters('motor')
    + [
        Param('dual_arm.rotor_inertia',
              [float(v) for v in robot_model.motor_table()['rotor_inertia']],
              'rotor inertia of each joint motor, motor side; the plant adds '
              'motor.gear_ratio^2 times it to the joint inertia (plant_type dual_arm)',
              'kg*m^2', low=0.0),
        Param('dual_arm.urdf', '', 'URDF of the dual arm; empty for the shipped '
              'urdf/dual_arm.urdf (plant_type dual_arm)'),
        Param('box.mass', 0.0, 'mass of a box held rigidly between the two hands from t = 0, '
              'welded to both (plant_type dual_arm); 0: no box', 'kg', low=0.0),
        Param('box.size', [0.2, 0.2, 0.36], 'edges of the box along the x, y, z axes of the '
              'left hand frame (z: from the left palm to the right one); its centre is '
              'midway between the tool flanges of the initial posture (plant_type dual_arm)',
              'm', low=1e-6),
    ]
    # The realistic plant (docs/robot.md "Realistic plant"); every default is off, the
    # ideal plant.
    + [
        Param('friction.coulomb', [0.0], 'Coulomb friction torque at the joint, per joint; '
              '0: viscous friction only', 'N*m', low=0.0),
        Param('friction.breakaway', [0.0], 'breakaway (static) friction torque, per joint, '
              '>= friction.coulomb; 0: equal to friction.coulomb', 'N*m', low=0.0),
        Param('friction.stribeck_velocity', [0.0], 'Stribeck velocity: the friction falls '
              'from breakaway to Coulomb as exp(-(dq/vs)^2), per joint; 0: no Stribeck drop',
              'rad/s', low=0.0),
        Param('drive.supply_voltage', [0.0], "the drive's supply: applied voltages are "
              'clamped to +-supply, per joint; 0: no saturation', 'V', low=0.0),
        Param('drive.peak_current', [0.0], "the drive's current limit by voltage foldback, "
              'per joint; 0: none', 'A', low=0.0),
        Param('drive.slew_rate', [0.0], 'largest rate of change of the applied voltage, per '
              'joint; 0: none', 'V/s', low=0.0),
        Param('drive.command_delay', 0, 'the drive applies the command of this many samples '
              'ago', 'samples', low=0, high=1000),
        Param('drive.command_jitter', 0, 'largest extra delay of a command, drawn uniformly '
              'per command from the seed (the drive applies the newest arrived); 0: none',
              'samples', low=0, high=1000),
        Param('sensor.encoder_counts', [0.0], 'encoder counts per MOTOR revolution, per '
              'joint: joint-side resolution 2*pi/(counts*motor.gear_ratio); 0: exact '
              'position', 'counts', low=0.0),
        Param('sensor.velocity_source', 'true', 'reported velocity: true = the true '
              'velocity; difference = backward difference of the encoder position, '
              'low-passed (sensor.velocity_filter_hz)', choices=VELOCITY_SOURCES),
        Param('sensor.velocity_filter_hz', 0.0, 'corner of the first-order low-pass of the '
              'differenced velocity; 0: unfiltered', 'Hz', low=0.0),
        Param('sensor.current_noise', [0.0], 'standard deviation of the current-sensor '
              'noise, per joint', 'A', low=0.0),
        Param('sensor.current_full_scale', [0.0], "range +-FS of the current sensor's ADC, "
              'per joint (needed when sensor.current_adc_bits > 0)', 'A', low=0.0),
        Param('sensor.current_adc_bits', 0, "resolution of the current sensor's ADC; 0: no "
              'quantisation', 'bits', low=0, high=32),
        Param('sensor.delay', 0, 'measurement delay: every reported value is that of this '
              'many samples ago', 'samples', low=0, high=1000),
        Param('seed', 0, 'seed of every random element of the plant (numpy SeedSequence, '
              'one child per element)', '', low=0),
    ]
)


def initial_state(values, joint_count):
    """Initial (3, n) state: rows q (rad), dq (rad/s), i (A)."""
    return np.vstack([per_joint(values[key], key, joint_count)
                      for key in ('initial_position', 'initial_velocity', 'initial_current')])


def build_plant(values, joint_names, period_ns):
    """Build the plant described by validated arm_sim parameters.

    Raises
    ------
    ArmSimError
        For an unknown plant, a bad disturbance term or inconsistent arrays.
    """
    n = len(joint_names)
    if n == 0:
        raise ArmSimError('joint_names is empty; expected the name of every joint')
    plant_type = values['plant_type']
    if plant_type not in PLANT_TYPES:
        raise ArmSimError(f'unknown plant_type {plant_type!r}; expected one of: '
                          + ', '.join(PLANT_TYPES))
    friction = joint_friction(values, n)
    if plant_type == 'dual_arm':
        # Imported here: only the multibody plants need pybullet.
        from arm_sim.dual_arm_plant import build_dual_arm_plant
        plant = build_dual_arm_plant(values, joint_names, period_ns, friction)
        plant.drive = drive_limits(values, plant.model, n, plant.joint_limits)
        return _realistic(plant, values, period_ns)
    model = MotorJointModel.from_parameters(values, 'motor', n)
    disturbances = DisturbanceSet(joint_names, values['disturbances'])
    if plant_type == 'pybullet_single_link':
        # Imported here: only this plant needs pybullet.
        from arm_sim.pybullet_plant import PyBulletSingleLinkPlant
        plant_class = PyBulletSingleLinkPlant
    else:
        plant_class = AnalyticJointPlant
    plant = plant_class(model, disturbances, initial_state(values, n), period_ns,
                        substeps=values['substeps'],
                        inertia=per_joint(values['motor.Mt'], 'motor.Mt', n), friction=friction)
    plant.drive = drive_limits(values, model, n)
    return _realistic(plant, values, period_ns)


def joint_friction(values, joint_count):
    """The JointFriction of the friction.* parameters, or None when it is off (all 0)."""
    friction = JointFriction(*(per_joint(values[key], key, joint_count) for key in (
        'friction.coulomb', 'friction.breakaway', 'friction.stribeck_velocity')))
    return friction if friction.enabled else None


def power_stage(values, model, joint_count, period):
    """The PowerStage of the drive.* parameters (None when every element is off)."""
    n = joint_count
    stage = PowerStage(model.r_over_l * model.inductance, model.kb_over_l * model.inductance,
                       model.inductance, period,
                       *(per_joint(values[key], key, n) for key in (
                           'drive.supply_voltage', 'drive.peak_current', 'drive.slew_rate')),
                       values['drive.command_delay'], values['drive.command_jitter'],
                       values['seed'])
    return None if stage.ideal else stage


def sensors(values, joint_count, period):
    """The Sensors of the sensor.* parameters and the seed (None when every one is off)."""
    n = joint_count
    result = Sensors(
        n, period,
        encoder_resolution(per_joint(values['sensor.encoder_counts'], 'sensor.encoder_counts',
                                     n),
                           per_joint(values['motor.gear_ratio'], 'motor.gear_ratio', n)),
        values['sensor.velocity_source'], values['sensor.velocity_filter_hz'],
        per_joint(values['sensor.current_noise'], 'sensor.current_noise', n),
        per_joint(values['sensor.current_full_scale'], 'sensor.current_full_scale', n),
        values['sensor.current_adc_bits'], values['sensor.delay'], values['seed'])
    return None if result.ideal else result


def _realistic(plant, values, period_ns):
    """The plant with its power stage and sensors (each None, off, when ideal)."""
    period = period_ns * 1e-9
    try:
        plant.power = power_stage(values, plant.model, plant.joint_count, period)
        plant.attach_sensors(sensors(values, plant.joint_count, period))
    except BaseException:
        if isinstance(plant, Closing):
            plant.close()
        raise
    return plant


def drive_limits(values, model, joint_count, position_limits=None):
    """The plant's DriveLimits from the command_limit parameters and the motor model.

    Parameters
    ----------
    values : dict
        Validated arm_sim parameters.
    model : absmc_common.motor_model.MotorJointModel
        The plant's motors (their resistance gives the default current bound).
    joint_count : int
        Number of joints n.
    position_limits : tuple of two arrays of shape (n,), optional
        The joints' (lower, upper) position limits in rad, where the plant has them.

    Raises
    ------
    absmc_common.parameters.ParameterError
        For a per-joint array of the wrong length.
    """
    n = joint_count
    limit = per_joint(values['command_limit'], 'command_limit', n)
    current = per_joint(values['current_limit'], 'current_limit', n)
    resistance = model.r_over_l * model.inductance
    current = np.where(current > 0, current, CURRENT_BOUND_STALLS * limit / resistance)
    return DriveLimits(limit, values['command_limit_action'], current, position_limits)
