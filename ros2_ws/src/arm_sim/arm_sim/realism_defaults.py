"""The documented defaults of the realistic plant (ROS-free).

Every value and its source or reasoning is in docs/robot.md, section "Realistic plant";
the constants below are those of that table. :func:`realistic_parameters` turns them into
arm_sim parameter values for a given plant (per-joint lists).
"""

import math

import numpy as np

from absmc_common.parameters import per_joint
from dual_arm_description import robot_model

# Drives: 48 V servo drives (docs/robot.md); peak current 2.5 x rated (range 2 to 3).
SUPPLY_VOLTAGE = 48.0            # V
PEAK_OVER_RATED = 2.5
# The single-link plants' rated current (Table I's motor states none): 1 A, so 1 N*m for
# Table I (Kt = 1 N*m/A), 2.4 x the 0.42 N*m that paper_sim's task needs in steady state.
SINGLE_LINK_RATED_CURRENT = 1.0  # A
SLEW_RATE = 0.0                  # V/s: off (a PWM stage follows its command within a sample)
COMMAND_DELAY = 0                # samples

# Friction (joint side): Coulomb 8 % of rated torque (range 5 to 20 % for harmonic drives),
# breakaway 1.25 x Coulomb, Stribeck velocity 0.03 rad/s.
COULOMB_OVER_RATED = 0.08
BREAKAWAY_OVER_COULOMB = 1.25
STRIBECK_VELOCITY = 0.03         # rad/s

# Sensors: a joint-side encoder of 17 to 20 bit per joint revolution. The dual arm's motors
# carry a 4096-count encoder (1024 lines, quadrature), 655360 (19.3 bit) after a 160:1 gear
# and 409600 (18.6 bit) after 100:1; the gear-1 single link gets a 19-bit encoder.
MOTOR_ENCODER_COUNTS = 4096.0    # counts per motor revolution (geared joints)
DIRECT_ENCODER_BITS = 19         # joint-side bits for a gear ratio of 1
VELOCITY_FILTER_HZ = 250.0       # Hz (range 100 to 500)
CURRENT_ADC_BITS = 12
CURRENT_FULL_SCALE_OVER_PEAK = 2.0   # the ADC's range +-FS covers twice the peak current
CURRENT_NOISE_OVER_FULL_SCALE = 0.002  # 0.2 % of full scale (range 0.1 to 0.5 %)
MEASUREMENT_DELAY = 1            # samples (range 0 to 2): the drive's bus transfer


def rated_current(values, joint_names):
    """Rated (continuous) motor current per joint in A, shape (n,).

    Dual arm: the LBR iiwa data-sheet maximum torque of each joint (robot_model.JOINT_EFFORT)
    is the drive's peak, rated = peak / PEAK_OVER_RATED. Single-link plants:
    SINGLE_LINK_RATED_CURRENT.
    """
    n = len(joint_names)
    if values['plant_type'] != 'dual_arm':
        return np.full(n, SINGLE_LINK_RATED_CURRENT)
    torque_per_amp = (per_joint(values['motor.gear_ratio'], 'motor.gear_ratio', n)
                      * per_joint(values['motor.Kt'], 'motor.Kt', n))
    effort = np.array([robot_model.JOINT_EFFORT[robot_model.JOINT_NAMES.index(name)
                                                % robot_model.JOINTS_PER_ARM]
                       for name in joint_names])
    return effort / torque_per_amp / PEAK_OVER_RATED


def realistic_parameters(values, joint_names):
    """The realistic plant's arm_sim parameters for this plant, documented in docs/robot.md.

    Parameters
    ----------
    values : dict
        Validated arm_sim parameters (config.PARAMETERS defaults plus the scenario's); uses
        plant_type, motor.Kt and motor.gear_ratio.
    joint_names : sequence of str
        The plant's joints, in order.

    Returns
    -------
    dict
        {arm_sim parameter name: value}, per-joint values as lists of n floats, for the
        friction.*, drive.* and sensor.* parameters (not the seed).
    """
    n = len(joint_names)
    gear = per_joint(values['motor.gear_ratio'], 'motor.gear_ratio', n)
    torque_per_amp = gear * per_joint(values['motor.Kt'], 'motor.Kt', n)
    rated = rated_current(values, joint_names)
    peak = PEAK_OVER_RATED * rated
    coulomb = COULOMB_OVER_RATED * rated * torque_per_amp
    counts = np.where(gear == 1.0, 2.0 ** DIRECT_ENCODER_BITS, MOTOR_ENCODER_COUNTS)
    full_scale = CURRENT_FULL_SCALE_OVER_PEAK * peak

    def listed(array):
        return [float(v) for v in np.broadcast_to(array, (n,))]

    return {
        'friction.coulomb': listed(coulomb),
        'friction.breakaway': listed(BREAKAWAY_OVER_COULOMB * coulomb),
        'friction.stribeck_velocity': listed(STRIBECK_VELOCITY),
        'drive.supply_voltage': listed(SUPPLY_VOLTAGE),
        'drive.peak_current': listed(peak),
        'drive.slew_rate': listed(SLEW_RATE),
        'drive.command_delay': COMMAND_DELAY,
        'sensor.encoder_counts': listed(counts),
        'sensor.velocity_source': 'difference',
        'sensor.velocity_filter_hz': VELOCITY_FILTER_HZ,
        'sensor.current_noise': listed(CURRENT_NOISE_OVER_FULL_SCALE * full_scale),
        'sensor.current_full_scale': listed(full_scale),
        'sensor.current_adc_bits': CURRENT_ADC_BITS,
        'sensor.delay': MEASUREMENT_DELAY,
    }


def encoder_bits(counts, gear_ratio):
    """Joint-side encoder resolution in bits per joint revolution: log2(counts*gear)."""
    return math.log2(counts * gear_ratio)
