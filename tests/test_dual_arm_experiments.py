"""The paper's dual-arm experiments on the offline runner: the targets, and what they rest on.

Scenarios (absmc_bringup/scenarios, docs/experiments.md): joint_sine, exp1_circle,
exp2_disturbance, exp3_box. Each (scenario, controller) runs once per module, when a test
first needs it (module-scoped cache); the figures are those of the offline runner's metrics
over the scenario's evaluation window (t >= 1 s). Targets:

- exp1_circle: ABSMC + NDO end-effector RMS error <= 1 mm per arm, >= 10 times lower than
  PID + RC;
- exp2_disturbance: left end-effector peak error in the disturbance windows <= 5 mm, back
  under 1 mm within 0.5 s of every change; the right arm within 10 % of an undisturbed run;
  the NDO's estimate of the injected torque (as D2 = torque/Mt on left_joint_2, from 0.2 s
  after the step) within 10 % RMS;
- exp3_box: every waypoint held within 2 mm; the box never slips (the weld's drift stays
  at the integration error, its forces finite) and follows the hands; the wrist sensors
  carry the box's weight, shared by the arms.

Also: the box weld itself (static sharing, kinematics, energy balance), the new metrics on
synthetic traces, the render, and the dual-arm topics of the node graph. About 2 min in
all on a 2-core machine shared with other work (the runs dominate).
"""

import math

import numpy as np
import pytest

from absmc_bringup.offline import metrics_document, run
from absmc_common import graph
from absmc_experiment.metrics import ARM_METRIC_UNITS, compute_metrics, ee_error
from absmc_experiment.metrics import recovery_times
from absmc_experiment.metrics import reference_holds, Trace
from absmc_experiment.scenario import Scenario
from arm_sim import dual_arm_plant, payload, rigid_body
from arm_sim.disturbances import DisturbanceSet
from dual_arm_description import robot_model
import dual_arm_targets as targets
from graph_helpers import drain, in_process_domain

# Runs node graphs: the full tier only (scripts/test.sh --quick leaves it out).
pytestmark = pytest.mark.slow

GRAVITY = rigid_body.GRAVITY
HAND_MASS = robot_model.HAND_MASS
READY = robot_model.posture('ready')


# --- runs, once each ------------------------------------------------------------------------
@pytest.fixture(scope='module')
def runs():
    """(scenario name, controller, variant) -> (scenario, trace, metrics document)."""
    cache = {}

    def get(name, controller, variant=None):
        key = (name, controller, variant)
        if key not in cache:
            scenario = Scenario.load(name)
            if variant == 'undisturbed':
                scenario = scenario.with_overrides({graph.NODE_ARM_SIM: {'disturbances': []}})
            trace = run(scenario, controller)
            cache[key] = (scenario, trace, metrics_document(trace, scenario, 'offline'))
        return cache[key]
    return get


def world_positions(trace):
    """Hand (flange) positions in the world frame, (K, 2, 3) m, from the base-frame ones.

    left_base: x forward, y down, z left, at (0, 0.2, 0.5) m; right_base its mirror image.
    """
    left = trace.ee_position[:, 0]
    right = trace.ee_position[:, 1]
    height = robot_model.SHOULDER_HEIGHT
    offset = robot_model.SHOULDER_OFFSET_Y
    world_left = np.stack((left[:, 0], left[:, 2] + offset, height - left[:, 1]), axis=1)
    world_right = np.stack((right[:, 0], -right[:, 2] - offset, height + right[:, 1]), axis=1)
    return np.stack((world_left, world_right), axis=1)


# --- exp1_circle ----------------------------------------------------------------------------
@pytest.mark.parametrize('side', ['left', 'right'])
def test_exp1_absmc_end_effector_rms_error_within_1_mm(runs, side):
    _, _, document = runs('exp1_circle', 'absmc')
    targets.assert_exp1_within_1_mm(document, side)


@pytest.mark.parametrize('side', ['left', 'right'])
def test_exp1_absmc_is_10_times_better_than_pid_rc(runs, side):
    _, _, absmc = runs('exp1_circle', 'absmc')
    _, _, pid_rc = runs('exp1_circle', 'pid_rc')
    targets.assert_exp1_10_times_better_than_pid_rc(absmc, pid_rc, side)


def test_exp1_references_are_the_circles(runs):
    scenario, trace, _ = runs('exp1_circle', 'absmc')
    radius = scenario.nodes[graph.NODE_TRAJECTORY]['circle.radius']
    reference = trace.ee_reference[:, 0]
    moving = trace.time >= 1.0
    centre = 0.5 * (reference[moving].max(axis=0) + reference[moving].min(axis=0))
    distance = np.linalg.norm(reference[moving] - centre, axis=1)
    # after the 1 s blend the hand is on the circle (yz plane of left_base)
    assert np.allclose(distance, radius, atol=2e-4)
    np.testing.assert_allclose(trace.ee_reference[:, 1], reference * (1.0, -1.0, 1.0),
                               atol=1e-9)


# --- exp2_disturbance -----------------------------------------------------------------------
def test_exp2_left_peak_error_in_the_disturbance_windows_within_5_mm(runs):
    _, _, document = runs('exp2_disturbance', 'absmc')
    targets.assert_exp2_left_peak_within_5_mm(document)


def test_exp2_left_recovers_under_1_mm_within_half_a_second(runs):
    scenario, _, document = runs('exp2_disturbance', 'absmc')
    targets.assert_exp2_left_recovers_within_half_a_second(scenario, document)


def test_exp2_right_arm_within_10_percent_of_an_undisturbed_run(runs):
    _, _, disturbed = runs('exp2_disturbance', 'absmc')
    _, _, undisturbed = runs('exp2_disturbance', 'absmc', 'undisturbed')
    targets.assert_exp2_right_arm_within_10_percent(disturbed, undisturbed)


def test_exp2_disturbances_do_act_on_the_left_arm(runs):
    """The disturbed run differs from the undisturbed one: the terms are applied."""
    _, disturbed, _ = runs('exp2_disturbance', 'absmc')
    _, undisturbed, _ = runs('exp2_disturbance', 'absmc', 'undisturbed')
    left = disturbed.joint_names.index('left_joint_2')
    k = int(round(5.0 / 1e-3))
    # holding the 2 N*m torque takes 2/(n*Kt) = 0.125 A more (or less) in left_joint_2
    change = disturbed.current[k, left] - undisturbed.current[k, left]
    assert change == pytest.approx(-2.0 / 16.0, rel=0.05)


def test_exp2_ndo_estimates_the_injected_torque_within_10_percent(runs):
    scenario, disturbed, _ = runs('exp2_disturbance', 'absmc')
    _, undisturbed, _ = runs('exp2_disturbance', 'absmc', 'undisturbed')
    targets.assert_exp2_torque_estimated_within_10_percent(scenario, disturbed, undisturbed)


# --- exp3_box -------------------------------------------------------------------------------
def test_exp3_every_waypoint_held_within_2_mm(runs):
    _, _, document = runs('exp3_box', 'absmc')
    targets.assert_exp3_waypoints_within_2_mm(document)


def test_exp3_box_never_slips(runs):
    _, trace, _ = runs('exp3_box', 'absmc')
    assert np.all(np.isfinite(trace.box_closure_wrench))
    assert np.max(np.abs(trace.box_closure_wrench[:, :3])) < 100.0      # N
    assert np.max(trace.box_closure_error[:, 0]) < 1e-7                # m
    assert np.max(trace.box_closure_error[:, 1]) < 1e-7                # rad


def test_exp3_box_follows_the_hands(runs):
    scenario, trace, _ = runs('exp3_box', 'absmc')
    hands = world_positions(trace)
    midpoint = hands.mean(axis=1)
    np.testing.assert_allclose(trace.box_pose[:, :3], midpoint, atol=1e-5)
    # and it is carried: 0.06 m down, lifted 0.05 m above the start
    height = trace.box_pose[:, 2] - trace.box_pose[0, 2]
    assert height.min() == pytest.approx(-0.06, abs=1e-3)
    assert height.max() == pytest.approx(0.05, abs=1e-3)


def test_exp3_wrist_sensors_share_the_box_weight(runs):
    scenario, trace, document = runs('exp3_box', 'absmc')
    box = scenario.nodes[graph.NODE_ARM_SIM]['box.mass']
    window = trace.time >= scenario.experiment['evaluation_start']
    vertical = trace.wrist_wrench[window][:, :, 2]                     # world z, N
    total = vertical.sum(axis=1)
    weight = (box + 2.0 * HAND_MASS) * GRAVITY
    assert np.mean(total) == pytest.approx(-weight, rel=0.01)
    assert np.max(np.abs(total + weight)) < 0.05 * weight              # accelerations
    # each arm: its hand plus 40..60 % of the box
    share = (-vertical.mean(axis=0) - HAND_MASS * GRAVITY) / (box * GRAVITY)
    assert np.all((share > 0.4) & (share < 0.6)), share
    metrics = document['box']
    assert metrics['wrist_force_z_sum_mean_n'] == pytest.approx(np.mean(total))
    np.testing.assert_allclose(metrics['wrist_force_z_mean_n'], vertical.mean(axis=0))
    assert metrics['box_height_range_m'] == [pytest.approx(-0.06, abs=1e-3),
                                             pytest.approx(0.05, abs=1e-3)]


def test_exp3_report_of_the_offline_run_is_its_document(runs, tmp_path):
    # issue 10: report's own builder dropped waypoint_holds and box; now one builder
    from absmc_analysis.report import report
    from absmc_bringup.offline import write_results
    scenario, trace, _ = runs('exp3_box', 'absmc')
    expected = write_results(trace, scenario, tmp_path / 'offline')
    document, _, _, _ = report(tmp_path / 'offline', tmp_path / 'report', jobs=1)
    assert document['source'] == 'trace' and 'box' in document
    assert targets.arm(document, 'left')['waypoint_errors_m']
    assert {k: v for k, v in document.items() if k != 'source'} == \
        {k: v for k, v in expected.items() if k != 'source'}


# --- joint_sine -----------------------------------------------------------------------------
def test_joint_sine_absmc_tracks_every_joint(runs):
    _, _, absmc = runs('joint_sine', 'absmc')
    _, _, pid_rc = runs('joint_sine', 'pid_rc')
    for name, metrics in absmc['per_joint'].items():
        assert metrics['max_error'] <= 5e-4, (name, metrics)
        assert metrics['rms_error'] < pid_rc['per_joint'][name]['rms_error'], name


# --- the box weld ---------------------------------------------------------------------------
def box_plant(box_mass=2.0, substeps=2):
    model = rigid_body.default_motor_model()
    state = np.vstack((READY, np.zeros(14), np.zeros(14)))
    return dual_arm_plant.DualArmPlant(model, DisturbanceSet(robot_model.JOINT_NAMES, []),
                                       state, 1_000_000, substeps=substeps,
                                       box_mass=box_mass)


def hold_voltages(plant, currents):
    return np.array(rigid_body.motor_parameter_values()['motor.R']) * currents


def test_weld_holds_the_box_still_and_shares_it():
    with box_plant() as plant:
        currents = plant.hold_currents()
        np.testing.assert_allclose(currents[:7], currents[7:], atol=1e-9)   # mirror image
        plant.state = np.vstack((READY, np.zeros(14), currents))
        for _ in range(500):
            plant.step(hold_voltages(plant, currents))
        assert np.max(np.abs(plant.state[0] - READY)) < 1e-8
        wrenches = plant.wrist_wrenches('world')
        vertical = [wrenches[side].force[2] for side in ('left', 'right')]
        box = plant.box.mass
        assert sum(vertical) == pytest.approx(-(box + 2 * HAND_MASS) * GRAVITY, rel=1e-4)
        assert vertical[0] == pytest.approx(vertical[1], rel=1e-4)
        _, position_error, angle_error = plant.box_closure()
        assert position_error < 1e-9 and angle_error < 1e-9


def rotation_matrix(quaternion):
    """Rotation matrix (3, 3) of a unit quaternion (x, y, z, w), double precision."""
    x, y, z, w = np.asarray(quaternion, float) / np.linalg.norm(quaternion)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def test_box_pose_and_weld_kinematics_under_motion():
    """The right hand keeps its pose relative to the box; the box its pose on the left hand."""
    def relative(a, b):
        rotation = rotation_matrix(a.orientation)
        return (rotation.T @ (b.position - a.position),
                rotation.T @ rotation_matrix(b.orientation))

    rng = np.random.default_rng(7)
    amplitude, omega = rng.uniform(-4.0, 4.0, 14), rng.uniform(5.0, 15.0, 14)
    with box_plant() as plant:
        currents = plant.hold_currents()
        plant.state = np.vstack((READY, np.zeros(14), currents))
        first = None
        for k in range(400):
            poses = plant.end_effector_poses()
            box = plant.box_pose()
            now = (relative(box, poses['right']['world']), relative(poses['left']['world'], box))
            if first is None:
                first = now
            for (p0, r0), (p1, r1) in zip(first, now):
                assert np.max(np.abs(p1 - p0)) < 1e-7                  # m
                assert np.max(np.abs(r1 - r0)) < 1e-6                  # rad
            plant.step(hold_voltages(plant, currents) + amplitude * np.sin(omega * k * 1e-3))
        assert np.max(np.abs(plant.state[0] - READY)) > 1e-3          # it did move


@pytest.mark.parametrize('box_mass', [0.0, 2.0])
def test_energy_balance_with_and_without_box(box_mass):
    """d/dt 1/2 dq'(M + A)dq = (n*Kt*i - B*dq - G)'dq: the weld does no work."""
    rng = np.random.default_rng(3)
    amplitude, omega = rng.uniform(-3.0, 3.0, 14), rng.uniform(5.0, 15.0, 14)
    friction = np.array(rigid_body.motor_parameter_values()['motor.B'])
    with box_plant(box_mass) as plant:
        currents = plant.hold_currents()
        plant.state = np.vstack((READY, np.zeros(14), currents))
        energy, power = [], []
        for k in range(400):
            q, v, i = plant.state
            energy.append(0.5 * v @ plant.joint_space_inertia(q) @ v)
            torque = plant.model.torque_per_amp * i - friction * v - plant.gravity_torques(q)
            power.append(torque @ v)
            plant.step(hold_voltages(plant, currents) + amplitude * np.sin(omega * k * 1e-3))
    energy, power = np.array(energy), np.array(power)
    work = np.concatenate(([0.0], np.cumsum(0.5e-3 * (power[1:] + power[:-1]))))
    scale = np.sum(np.abs(power)) * 1e-3
    assert np.max(np.abs(energy - energy[0] - work)) < 2e-3 * scale


def test_no_box_by_default():
    with box_plant(0.0) as plant:
        assert plant.box is None
        with pytest.raises(dual_arm_plant.ArmSimError, match='no box'):
            plant.box_pose()


def test_box_parameters_reach_the_plant():
    scenario = Scenario.load('exp3_box')
    values = scenario.nodes[graph.NODE_ARM_SIM]
    assert values['box.mass'] == 2.0
    import arm_sim.config
    with arm_sim.config.build_plant(values, scenario.joint_names, scenario.period_ns) as plant:
        assert plant.box == payload.Box(2.0, (0.2, 0.2, 0.36))
        np.testing.assert_allclose(plant.box_pose().position, (0.44, 0.0, 0.1), atol=1e-6)


# --- the new metrics on synthetic traces ----------------------------------------------------
def synthetic(time, error_left, error_right=None, reference=None):
    """Dual-arm-shaped trace: hands at reference + (error, 0, 0) in x."""
    k = time.size
    ref = np.zeros((k, 2, 3)) if reference is None else reference
    position = ref.copy()
    position[:, 0, 0] += error_left
    position[:, 1, 0] += np.zeros(k) if error_right is None else error_right
    zeros = np.zeros((k, 1))
    return Trace(time=time, joint_names=['joint_1'], position=zeros, velocity=zeros,
                 current=zeros, reference=np.zeros((k, 4, 1)), command=zeros,
                 true_disturbance=np.zeros((k, 2, 1)), ee_position=position, ee_reference=ref)


def test_recovery_times():
    time = np.arange(0, 4.0, 1e-3)
    error = np.where((time >= 1.0) & (time < 1.3), 2e-3, 1e-4)     # 0.3 s over 1 mm
    error = np.where((time >= 3.0), 2e-3, error)                     # never recovers
    times = recovery_times(time, error, [1.0, 2.0, 3.0], 1e-3)
    assert times[0] == pytest.approx(0.3, abs=1e-9)
    assert times[1] == 0.0
    assert times[2] is None


def test_arm_metrics_with_windows():
    time = np.arange(0, 5.0, 1e-3)
    error = 1e-4 + np.where((time >= 2.0) & (time < 2.2), 3e-3, 0.0)
    document = compute_metrics(synthetic(time, error), 1.0, disturbance_windows=[2.0, 3.0],
                               recovery_tolerance=1e-3)
    left = document['per_arm']['left']
    assert left['ee_peak_error_disturbed_m'] == pytest.approx(3.1e-3)
    assert left['recovery_time_s'] == [pytest.approx(0.2), 0.0]
    assert left['recovery_time_max_s'] == pytest.approx(0.2)
    assert left['ee_max_error_m'] == pytest.approx(3.1e-3)
    window = time >= 1.0
    assert left['ee_rms_error_m'] == pytest.approx(np.sqrt(np.mean(error[window] ** 2)))
    assert document['per_arm']['right']['ee_max_error_m'] == 0.0
    assert set(left) <= set(ARM_METRIC_UNITS)
    assert 'per_joint' in document


def test_no_per_arm_metrics_without_references():
    time = np.arange(0, 2.0, 1e-3)
    trace = synthetic(time, np.zeros(time.size))
    trace.ee_reference = None
    assert 'per_arm' not in compute_metrics(trace, 0.5)
    with pytest.raises(Exception, match='no end-effector'):
        ee_error(trace)


def test_waypoint_holds():
    time = np.arange(0, 6.0, 1e-3)
    reference = np.zeros((time.size, 2, 3))
    moving = (time > 1.0) & (time < 2.0)
    reference[:, :, 2] = np.clip(time - 1.0, 0.0, 1.0)[:, None] * 0.1     # hold, move, hold
    assert reference_holds(time, reference) == [(0.0, pytest.approx(1.0)),
                                                (pytest.approx(2.0), pytest.approx(5.999))]
    error = np.where(moving, 5e-3, 1e-4)
    left = compute_metrics(synthetic(time, error, reference=reference), 0.5,
                           waypoint_holds=True)['per_arm']['left']
    assert left['waypoint_times_s'] == [[0.5, pytest.approx(1.0)],
                                        [pytest.approx(2.0), pytest.approx(5.999)]]
    assert left['waypoint_error_max_m'] == pytest.approx(1e-4)


def test_trace_keeps_the_dual_arm_arrays(tmp_path, runs):
    _, trace, _ = runs('exp3_box', 'absmc')
    trace.save(tmp_path / 'trace.npz')
    loaded = Trace.load(tmp_path / 'trace.npz')
    for key in ('ee_position', 'ee_reference', 'wrist_wrench', 'box_pose',
                'box_closure_wrench', 'box_closure_error'):
        np.testing.assert_array_equal(getattr(loaded, key), getattr(trace, key))


# --- render ---------------------------------------------------------------------------------
def test_render_writes_the_pictures(tmp_path, runs):
    from matplotlib.image import imread

    from absmc_analysis.render import main, render_run
    scenario, trace, _ = runs('exp3_box', 'absmc')
    written = render_run(trace, scenario, tmp_path)
    assert [p.name for p in written] == ['robot_snapshots.png', 'ee_paths.png']
    for path in written:
        image = imread(path)
        assert image.ndim == 3 and image.shape[0] > 200 and image.shape[1] > 600
        assert np.std(image[..., :3]) > 0.05                  # not blank
    trace.save(tmp_path / 'trace.npz')
    assert main([str(tmp_path / 'trace.npz'), '--scenario', 'exp3_box',
                 '--out', str(tmp_path / 'cli')]) == 0
    assert (tmp_path / 'cli' / 'ee_paths.png').is_file()


# --- the node graph's dual-arm topics -------------------------------------------------------
def test_graph_publishes_poses_and_wrenches_as_offline(tmp_path):
    """Lockstep exp3_box for 30 ms: /left_ee/pose ... equal the offline trace."""
    from graph_helpers import isolate_ros_domain
    isolate_ros_domain()
    import rclpy
    from geometry_msgs.msg import PoseStamped, WrenchStamped
    from rclpy.experimental import EventsExecutor

    from absmc_bringup.prepare import prepare
    from absmc_controller.controller_node import ControllerNode
    from absmc_ros.ros_messages import GRAPH_QOS, stamp_to_ns
    from arm_sim.arm_sim_node import ArmSimNode
    from ndo_observer.ndo_node import NdoNode
    from trajectory_gen.trajectory_node import TrajectoryNode

    scenario = prepare('exp3_box', tmp_path, controller='absmc')
    scenario = scenario.with_overrides({graph.NODE_ARM_SIM: {'duration': 0.03}})
    params = scenario.write_parameter_file(tmp_path / 'params.yaml')
    received = {topic: [] for topic in (graph.TOPIC_LEFT_EE_POSE, graph.TOPIC_RIGHT_EE_POSE,
                                        graph.TOPIC_LEFT_WRIST_WRENCH,
                                        graph.TOPIC_RIGHT_WRIST_WRENCH)}
    context = rclpy.Context()
    rclpy.init(args=['--ros-args', '--params-file', str(params)], context=context,
               domain_id=in_process_domain())
    try:
        nodes = [cls(context=context) for cls in (NdoNode, TrajectoryNode, ControllerNode)]
        probe = rclpy.create_node('test_dual_arm_probe', context=context)
        for topic, kind in ((graph.TOPIC_LEFT_EE_POSE, PoseStamped),
                            (graph.TOPIC_RIGHT_EE_POSE, PoseStamped),
                            (graph.TOPIC_LEFT_WRIST_WRENCH, WrenchStamped),
                            (graph.TOPIC_RIGHT_WRIST_WRENCH, WrenchStamped)):
            probe.create_subscription(kind, topic,
                                      lambda m, topic=topic: received[topic].append(m),
                                      GRAPH_QOS)
        arm_node = ArmSimNode(context=context)
        executor = EventsExecutor(context=context)
        for node in nodes + [probe, arm_node]:
            executor.add_node(node)
        executor.spin_until_future_complete(arm_node.finished, timeout_sec=120.0)
        assert arm_node.finished.done() and arm_node.finished.result() == 0
        drain(executor)         # the last sample's poses and wrenches follow its command
        for node in nodes + [probe, arm_node]:
            node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    trace = run(scenario)
    samples = len(trace.time)
    for row, (pose_topic, wrench_topic) in enumerate(
            ((graph.TOPIC_LEFT_EE_POSE, graph.TOPIC_LEFT_WRIST_WRENCH),
             (graph.TOPIC_RIGHT_EE_POSE, graph.TOPIC_RIGHT_WRIST_WRENCH))):
        poses, wrenches = received[pose_topic], received[wrench_topic]
        assert len(poses) == len(wrenches) == samples
        side = robot_model.SIDES[row]
        assert poses[0].header.frame_id == f'{side}_base'
        assert wrenches[0].header.frame_id == f'{side}_ee'
        stamps = [stamp_to_ns(m.header.stamp) for m in poses]
        assert stamps == [round(t * 1e9) for t in trace.time]
        position = np.array([(m.pose.position.x, m.pose.position.y, m.pose.position.z)
                             for m in poses])
        np.testing.assert_allclose(position, trace.ee_position[:, row], rtol=0, atol=1e-9)
        quaternion = np.array([(m.pose.orientation.x, m.pose.orientation.y,
                                m.pose.orientation.z, m.pose.orientation.w) for m in poses])
        assert np.allclose(np.linalg.norm(quaternion, axis=1), 1.0)
        # sensor frame on the topic, world frame in the trace: the same magnitudes
        force = np.array([(m.wrench.force.x, m.wrench.force.y, m.wrench.force.z)
                          for m in wrenches])
        torque = np.array([(m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z)
                           for m in wrenches])
        np.testing.assert_allclose(np.linalg.norm(force, axis=1),
                                   np.linalg.norm(trace.wrist_wrench[:, row, :3], axis=1),
                                   rtol=0, atol=1e-9)
        np.testing.assert_allclose(np.linalg.norm(torque, axis=1),
                                   np.linalg.norm(trace.wrist_wrench[:, row, 3:], axis=1),
                                   rtol=0, atol=1e-9)
        assert np.all(np.linalg.norm(force[1:], axis=1) > 5.0)        # the hand and the box
    assert math.isclose(scenario.duration, 0.03)
