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
