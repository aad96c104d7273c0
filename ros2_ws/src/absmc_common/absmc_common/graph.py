"""The graph's conventions in one place: topic names, shared parameters (ROS-free).

Every node declares COMMON_PARAMETERS; scenario files set them under ``/**``.
"""

from absmc_common.parameters import Param

TOPIC_CLOCK = '/clock'
TOPIC_JOINT_STATES = '/joint_states'
# Float64MultiArray, quantity x 2 (current A, applied voltage V) by joint: x3 at sample k
# and the command actually applied over the sample before it.
TOPIC_MOTOR_STATES = '/motor_states'
# Float64MultiArray, channel x 2 (D2 rad/s^2, D3 A/s) by joint.
TOPIC_TRUE_DISTURBANCES = '/disturbances/true'
TOPIC_ESTIMATED_DISTURBANCES = '/disturbances/estimate'
# Float64MultiArray, derivative x 4 (rad, rad/s, rad/s^2, rad/s^3) by joint.
TOPIC_REFERENCE = '/reference'
# Float64MultiArray, joint: motor voltages in V (forward_command_controller style).
TOPIC_COMMANDS = '/motor_voltage_controller/commands'
# Float64MultiArray, signal x m by joint: the controller's internal signals.
TOPIC_CONTROLLER_DIAGNOSTICS = '/motor_voltage_controller/diagnostics'

COMMON_PARAMETERS = [
    Param('joint_names', ['joint_1'], 'joint order of every per-joint array and message'),
    Param('sample_period', 0.001, 'control and simulation sample period Ts', 's', low=1e-6,
          high=1.0),
    Param('mode', 'lockstep', 'lockstep: the plant waits for each command and every node '
          'uses exactly the inputs of one sample; realtime: the plant steps on a wall-clock '
          'timer and nodes use their newest inputs', choices=('lockstep', 'realtime')),
]

# Node names: the sections of a scenario file.
NODE_ARM_SIM = 'arm_sim'
NODE_OBSERVER = 'ndo_observer'
NODE_TRAJECTORY = 'trajectory_gen'
NODE_CONTROLLER = 'absmc_controller'
NODE_RECORDER = 'recorder'
# Not a node: read by the offline runner, the orchestration and the analysis.
SECTION_EXPERIMENT = 'experiment'

EXPERIMENT_PARAMETERS = [
    Param('description', '', 'what the scenario shows'),
    Param('evaluation_start', 5.0, 'metrics are computed over t >= evaluation_start', 's',
          low=0.0),
]

# Dual arm only (plant_type dual_arm), published by arm_sim at every sample, stamp = sample
# time. geometry_msgs/PoseStamped: each end effector (the tool flange frame <side>_ee) in its
# arm's base frame, frame_id left_base / right_base, position m, orientation quaternion.
TOPIC_LEFT_EE_POSE = '/left_ee/pose'
TOPIC_RIGHT_EE_POSE = '/right_ee/pose'
# geometry_msgs/WrenchStamped: the wrench the hand (and what it holds) exerts on the arm at
# the wrist force/torque sensor, about the flange, in the <side>_ee frame (N, N*m).
TOPIC_LEFT_WRIST_WRENCH = '/left_wrist/wrench'
TOPIC_RIGHT_WRIST_WRENCH = '/right_wrist/wrench'
TOPIC_EE_POSES = {'left': TOPIC_LEFT_EE_POSE, 'right': TOPIC_RIGHT_EE_POSE}
TOPIC_WRIST_WRENCHES = {'left': TOPIC_LEFT_WRIST_WRENCH, 'right': TOPIC_RIGHT_WRIST_WRENCH}

EXPERIMENT_PARAMETERS += [
    Param('disturbance_windows', [], 'times at which injected disturbances change, as '
          'windows [start, end, start, end, ...]: the end-effector metrics report the peak '
          'error inside the windows and the recovery time after every start and end',
          's', low=0.0, kind='double_array'),
    Param('recovery_tolerance', 0.001, 'end-effector position error under which an arm '
          'counts as recovered after a disturbance change', 'm', low=0.0),
    Param('waypoint_holds', False, 'Cartesian tasks: report the end-effector error over every '
          'hold of the reference (every time span in which the hand references stand still: '
          'the waypoints)'),
]

# Float64MultiArray, arm x 2 (left, right) by axis x 3: the end-effector reference positions
# in m, each in its arm's base frame, for Cartesian trajectories (published by
# trajectory_gen with every /reference).
TOPIC_EE_REFERENCE = '/end_effector/reference'

# Float64MultiArray, statistic x len(PLANT_STATUS_LABELS): the plant's counters since the
# start of the run, published by arm_sim every statistics_period and once when the run is
# complete (before its 'run complete' log line), in both modes. samples: samples stepped;
# rejected_commands: malformed (wrong length, non-finite) commands of the controller;
# limited_commands: commands beyond the command limit (clamped, or refused and 0 V applied);
# stray_commands: commands not stamped by the controller for the sample (other publishers);
# watchdog_samples: realtime samples stepped with 0 V for want of a fresh command;
# out_of_range_samples: samples whose state left the plant's physical range (non-finite,
# |current| above the current bound, a joint beyond its position limits);
# watchdog_from_start: 1 when the realtime watchdog held 0 V from the first tick on, before
# any command after sample 0's arrived, and no command came after (a late second command
# clears it; its held samples count in watchdog_samples); complete: 1 in the message sent at
# the end of a run.
TOPIC_PLANT_STATUS = '/arm_sim/status'
PLANT_STATUS_LABELS = ('samples', 'rejected_commands', 'limited_commands', 'stray_commands',
                       'watchdog_samples', 'out_of_range_samples', 'watchdog_from_start',
                       'complete')

# rcl_interfaces/msg/ParameterEvent, the changes of settable parameters (ros2 param set on a
# running node; absmc_ros.ros_parameters.ParameterChanges): as /parameter_events, but the
# stamp is the sample time t_k of the first sample computed with the new values, and each
# node's settable parameters are published once at start as new_parameters (stamp 0), so the
# old value of a change is known. Transient local: a recorder that subscribes late gets both.
TOPIC_PARAMETER_CHANGES = '/parameter_changes'

# The plant's true state where its sensors are not ideal (realism profile, issue 12):
# /joint_states and /motor_states carry what the sensors measure (quantised, filtered,
# delayed, noisy), which is what the observer and controller see; these carry the truth in
# the same layouts, for evaluation. Published only when a measurement differs from the truth,
# so an ideal run's graph and bag are unchanged; the analysis evaluates these when present.
TOPIC_TRUE_JOINT_STATES = '/arm_sim/ground_truth/joint_states'
TOPIC_TRUE_MOTOR_STATES = '/arm_sim/ground_truth/motor_states'

# The controller stamps every command with the sample it answers, in the label of the
# layout's one dimension ('joint@<k>', k zero-padded to COMMAND_SAMPLE_DIGITS digits): the
# plant applies a command only to the sample it was computed for, and refuses unstamped
# commands (any other publisher's) as strays. rclpy 7.1.6 gives no publisher GID with a
# message (and no message info at all under the EventsExecutor), so the stamp is how the
# plant knows which command answers which sample.
COMMAND_DIM_LABEL = 'joint'
COMMAND_SAMPLE_DIGITS = 12


def command_label(sample):
    """The layout label of the command for sample ``sample`` (int >= 0)."""
    return f'{COMMAND_DIM_LABEL}@{int(sample):0{COMMAND_SAMPLE_DIGITS}d}'


def command_sample(label):
    """The sample a command's layout label names, or None for an unstamped label."""
    prefix = COMMAND_DIM_LABEL + '@'
    digits = label[len(prefix):] if label.startswith(prefix) else ''
    if len(digits) != COMMAND_SAMPLE_DIGITS or not digits.isdigit():
        return None
    return int(digits)
