"""The dual-arm PyBullet plant: robot model, motors off, hold, disturbances, frames, cost."""

import functools

import numpy as np
import pybullet
import pytest

from absmc_common.motor_model import motor_parameters
from absmc_common.parameters import validate
from arm_sim import dual_arm_plant as dap
from arm_sim import rigid_body
import arm_sim.config
from arm_sim.disturbances import DisturbanceSet
from arm_sim.errors import ArmSimError
from arm_sim.inertia_changes import (InertiaChange, parse_inertia_change,
                                     split_disturbance_specs)
from dual_arm_description import robot_model

PERIOD_NS = 1_000_000
TS = PERIOD_NS * 1e-9
N = 14
EXPECTED_NAMES = tuple([f'left_joint_{k}' for k in range(1, 8)]
                       + [f'right_joint_{k}' for k in range(1, 8)])
READY = robot_model.posture('ready')


@functools.lru_cache(maxsize=None)
def motor_model():
    return rigid_body.default_motor_model()


def make_plant(specs=(), state=None, substeps=2, inertia_changes=(), **kwargs):
    if state is None:
        state = np.vstack((READY, np.zeros(N), np.zeros(N)))
    return dap.DualArmPlant(motor_model(), DisturbanceSet(dap.JOINT_NAMES, specs), state,
                            PERIOD_NS, substeps=substeps, inertia_changes=inertia_changes,
                            **kwargs)


def resistance():
    model = motor_model()
    return model.r_over_l / model.g


def pybullet_hold_torques(q):
    """Gravity torques from PyBullet's calculateInverseDynamics on an independent copy."""
    client = pybullet.connect(pybullet.DIRECT)
    try:
        pybullet.setGravity(0.0, 0.0, -rigid_body.GRAVITY, physicsClientId=client)
        body = pybullet.loadURDF(robot_model.default_urdf_path(), useFixedBase=True,
                                 flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
                                 physicsClientId=client)
        return np.array(pybullet.calculateInverseDynamics(
            body, list(q), [0.0] * N, [0.0] * N, physicsClientId=client))
    finally:
        pybullet.disconnect(physicsClientId=client)


def holding_plant(specs=(), **kwargs):
    """Plant at the ready posture with the currents and voltages that hold it still."""
    plant = make_plant(specs, **kwargs)
    current = pybullet_hold_torques(READY) / motor_model().torque_per_amp
    plant.state = np.vstack((READY, np.zeros(N), current))
    return plant, resistance() * current


# --- the robot ---------------------------------------------------------------------------
def test_joint_names_and_order():
    assert dap.JOINT_NAMES == EXPECTED_NAMES
    with make_plant() as plant:
        assert plant.joint_names == EXPECTED_NAMES
        assert plant.joint_count == N
        client, body = plant._client, plant._body
        revolute = [pybullet.getJointInfo(body, j, physicsClientId=client)
                    for j in range(pybullet.getNumJoints(body, physicsClientId=client))]
        names = [info[1].decode() for info in revolute if info[2] == pybullet.JOINT_REVOLUTE]
        assert tuple(names) == EXPECTED_NAMES
        assert plant.state.shape == (3, N)


def test_arms_are_mirror_images():
    q = np.tile(np.array([0.3, -0.7, 0.5, 1.1, -0.4, 0.9, 0.2]), 2)
    with make_plant(state=np.vstack((q, np.zeros(N), np.zeros(N)))) as plant:
        poses = plant.end_effector_poses()
        left, right = poses['left'], poses['right']
        mirror = np.array([1.0, -1.0, 1.0])
        np.testing.assert_allclose(right['world'].position, mirror * left['world'].position,
                                   atol=1e-9)
        np.testing.assert_allclose(right['base'].position, mirror * left['base'].position,
                                   atol=1e-9)
        # the right arm's axes are mirrored too: equal angles, equal torques
        gravity = plant.gravity_torques()
        np.testing.assert_allclose(gravity[7:], gravity[:7], atol=1e-9)


def test_ready_posture_reaches_the_box_carry_positions():
    with make_plant() as plant:
        poses = plant.end_effector_poses()
        target = np.array(robot_model.BOX_CARRY_POSITION)
        np.testing.assert_allclose(poses['left']['base'].position, target, atol=1e-3)
        np.testing.assert_allclose(poses['right']['base'].position,
                                   target * [1.0, -1.0, 1.0], atol=1e-3)
        # world: 0.44 m ahead, 0.3 m either side, 0.1 m above the torso frame
        np.testing.assert_allclose(poses['left']['world'].position, [0.44, 0.3, 0.1],
                                   atol=1e-3)
        # palms point inward (the ee z axis along -y for the left hand, +y for the right)
        for side, sign in (('left', -1.0), ('right', 1.0)):
            rotation = np.array(pybullet.getMatrixFromQuaternion(
                poses[side]['world'].orientation)).reshape(3, 3)
            np.testing.assert_allclose(rotation[:, 2], [0.0, sign, 0.0], atol=1e-3)
    lower, upper = np.array(robot_model.JOINT_LOWER), np.array(robot_model.JOINT_UPPER)
    assert np.all(READY[:7] > lower + 0.5) and np.all(READY[:7] < upper - 0.5)


def test_nominal_model_and_motor_parameters():
    model = motor_model()
    mt = model.torque_per_amp / model.a
    table = robot_model.motor_table()
    with make_plant() as plant:
        np.testing.assert_allclose(mt, np.diag(plant.joint_space_inertia()), rtol=1e-9)
        currents = plant.hold_currents()
    np.testing.assert_allclose(model.torque_per_amp, table['gear_ratio'] * table['Kt'])
    np.testing.assert_allclose(model.c, 0.0)
    # gravity loads of the ready posture: a few A at the shoulder and the elbow
    assert 0.5 < np.max(np.abs(currents)) < 5.0
    values = rigid_body.motor_parameter_values()
    checked = validate(motor_parameters('motor'), values)
    assert all(len(checked[key]) == N for key in values)


# --- motors off, hold --------------------------------------------------------------------
def test_with_zero_voltage_and_current_the_arms_fall():
    with make_plant() as plant:
        total = plant.joint_space_inertia()
        expected = np.linalg.solve(total, -pybullet_hold_torques(READY))
        plant.step(np.zeros(N))
        # first sample: free fall (the back-EMF current has not built up yet)
        np.testing.assert_allclose(plant.state[1] / TS, expected, rtol=0.02,
                                   atol=0.02 * np.max(np.abs(expected)))
        for _ in range(199):
            plant.step(np.zeros(N))
        moved = plant.state[0] - READY
        loaded = np.abs(expected) > 0.1 * np.max(np.abs(expected))
        assert np.all(np.sign(moved[loaded]) == np.sign(expected[loaded]))
        assert np.max(np.abs(moved)) > 5e-3


def test_gravity_currents_hold_the_arms_still():
    plant, voltage = holding_plant()
    with plant:
        np.testing.assert_allclose(plant.gravity_torques(), pybullet_hold_torques(READY),
                                   atol=1e-9)
        for _ in range(1000):
            plant.step(voltage)
        q, dq, i = plant.state
        assert np.max(np.abs(q - READY)) < 1e-6
        assert np.max(np.abs(dq)) < 1e-6
        assert plant.time_ns == 1000 * PERIOD_NS
        # at rest, D2 is what the nominal model misses: -a*i (gravity), D3 = 0
        truth = plant.true_disturbance()
        np.testing.assert_allclose(truth[0], -motor_model().a * i, atol=1e-6)
        np.testing.assert_allclose(truth[1], 0.0)


# --- disturbances ------------------------------------------------------------------------
@pytest.mark.parametrize('joint, value', [(1, 5.0), (3, -3.0), (12, 2.0)])
def test_torque_disturbance_changes_the_acceleration_by_torque_over_inertia(joint, value):
    name = EXPECTED_NAMES[joint]
    plant, voltage = holding_plant([f'{name} torque constant value={value}'])
    reference, _ = holding_plant()
    with plant, reference:
        total = plant.joint_space_inertia()
        plant.step(voltage)
        reference.step(voltage)
        acceleration = plant.state[1] / TS
        exact = np.linalg.solve(total, np.eye(N)[joint] * value)
        # over the sample the back-EMF current and friction take a per cent or so off it
        np.testing.assert_allclose(acceleration, exact, atol=0.03 * abs(exact[joint]))
        assert np.sign(acceleration[joint]) == np.sign(value)
        # approximately torque/M_jj (the coupling makes it differ by tens of per cent)
        assert acceleration[joint] == pytest.approx(value / total[joint, joint], rel=0.5)
        other_arm = slice(7, 14) if joint < 7 else slice(0, 7)
        np.testing.assert_allclose(acceleration[other_arm], 0.0, atol=1e-9)
        # D2 reports it (on top of the gravity torque the reference also sees)
        change = plant.true_disturbance()[0] - reference.true_disturbance()[0]
        assert change[joint] == pytest.approx(exact[joint], rel=0.05)


def test_d3_and_d2_channels():
    plant, voltage = holding_plant(['left_joint_4 d3 constant value=2.0',
                                    'right_joint_2 d2 constant value=0.5'])
    with plant:
        truth = plant.true_disturbance()
        model = motor_model()
        assert truth[1][3] == pytest.approx(-2.0 / model.inductance[3])
        np.testing.assert_allclose(np.delete(truth[1], 3), 0.0)
        plant.step(voltage)
        # d2 adds exactly to the acceleration of its joint, with no coupling
        acceleration = plant.state[1] / TS
        assert acceleration[8] == pytest.approx(0.5, rel=0.02)
        # the d3 voltage lowers left_joint_4's current
        assert plant.state[2][3] < holding_plant()[0].state[2][3]


def test_inertia_change_acts_inside_its_window_only():
    change = 'left_link_1 inertia add=1.0 start=0.005 end=0.010'
    torque = 'left_joint_1 torque constant value=4.0'
    plant, voltage = holding_plant([torque], inertia_changes=[change])
    reference, _ = holding_plant([torque])
    with plant, reference:
        base = plant.joint_space_inertia()[0, 0]
        link = plant._links['left_link_1']
        izz = []
        added = []
        response = []
        for k in range(16):
            added.append(plant.joint_space_inertia()[0, 0] - base)
            izz.append(pybullet.getDynamicsInfo(plant._body, link,
                                                physicsClientId=plant._client)[2][2])
            before, before_ref = plant.state[1][0], reference.state[1][0]
            plant.step(voltage)
            reference.step(voltage)
            response.append((plant.state[1][0] - before) / (reference.state[1][0]
                                                            - before_ref))
        inside = [5 <= k <= 10 for k in range(16)]
        for k in range(16):
            assert added[k] == pytest.approx(1.0 if inside[k] else 0.0, abs=1e-4)
            assert izz[k] == pytest.approx(0.02 + (1.0 if inside[k] else 0.0))
        # the torque accelerates the heavier link less, inside the window only
        # (the step ending at the window's start already reports its velocity with the
        # new inertia, hence 4 and not 5)
        np.testing.assert_allclose(response[:4], 1.0, atol=1e-6)
        total = reference.joint_space_inertia()
        heavier = total + np.diag([1.0] + [0.0] * (N - 1))
        expected = np.linalg.inv(heavier)[0, 0] / np.linalg.inv(total)[0, 0]
        # (approximately: the two runs' states, hence back-EMF currents, differ by then)
        assert response[7] == pytest.approx(expected, rel=0.1)
        assert response[7] < 0.85
        assert plant.time_ns == 16 * PERIOD_NS


@pytest.mark.parametrize('text, message', [
    ('left_link_9 inertia add=1', 'unknown link'),
    ('left_link_1 inertia start=1', 'missing add'),
    ('left_link_1 inertia add=1 shape=cube', 'unknown shape'),
    ('left_link_1 inertia add=1 start=3 end=1', 'before start'),
    ('left_link_1 inertia add=x', 'not a number'),
    ('left_link_1 inertia add=1 colour=red', 'unexpected'),
    ('left_link_1 mass add=1', 'expected'),
])
def test_inertia_change_errors(text, message):
    with pytest.raises(ArmSimError, match=message):
        parse_inertia_change(text)


def test_unphysical_inertia_change_is_refused():
    with pytest.raises(ArmSimError, match='not physical'):
        make_plant(inertia_changes=['left_link_7 inertia add=-0.01'])


def test_split_disturbance_specs():
    specs = ['left_joint_1 d3 constant value=1', 'left_link_1 inertia add=1.0 start=1 end=3',
             'right_joint_2 torque sine amplitude=1 omega=2']
    channels, inertia = split_disturbance_specs(specs)
    assert channels == [specs[0], specs[2]]
    assert inertia == [specs[1]]
    assert parse_inertia_change(inertia[0]) == InertiaChange('left_link_1', 1.0, 1.0,
                                                             3.0, 'disc')


# --- validation --------------------------------------------------------------------------
@pytest.mark.parametrize('command', [np.zeros(13), np.zeros(15), [0.0] * 13 + [np.nan],
                                     [0.0] * 13 + [np.inf], np.zeros((2, 14))])
def test_invalid_command_is_refused_and_state_unchanged(command):
    with make_plant() as plant:
        plant.step(np.zeros(N))
        before = plant.state.copy()
        pose = plant.end_effector_poses()['left']['world'].position
        with pytest.raises(ArmSimError, match='command'):
            plant.step(command)
        np.testing.assert_array_equal(plant.state, before)
        assert plant.step_index == 1
        np.testing.assert_array_equal(plant.end_effector_poses()['left']['world'].position,
                                      pose)


def test_bad_construction_is_refused():
    with pytest.raises(ArmSimError, match='outside the joint limits'):
        make_plant(state=np.vstack((np.full(N, 2.5), np.zeros(N), np.zeros(N))))
    with pytest.raises(ArmSimError, match=r'\(3, 14\) array'):
        make_plant(state=np.zeros((3, 7)))
    with pytest.raises(ArmSimError, match='substeps'):
        make_plant(substeps=0)
    with pytest.raises(ArmSimError, match='disturbances must be over'):
        dap.DualArmPlant(motor_model(), DisturbanceSet(['joint_1']), np.zeros((3, N)),
                         PERIOD_NS)
    plant = make_plant()
    plant.close()
    with pytest.raises(ArmSimError, match='closed'):
        plant.step(np.zeros(N))


# --- frames and sensors ------------------------------------------------------------------
def test_end_effector_frames_and_wrist_sensor_weight():
    plant, voltage = holding_plant()
    with plant:
        client, body = plant._client, plant._body
        for side in dap.SIDES:
            for link in (f'{side}_base', f'{side}_ee'):
                assert link in plant._links
        for _ in range(5):
            plant.step(voltage)
        weight = robot_model.HAND_MASS * rigid_body.GRAVITY
        world = plant.wrist_wrenches('world')
        sensor = plant.wrist_wrenches()
        poses = plant.end_effector_poses()
        for side in dap.SIDES:
            np.testing.assert_allclose(world[side].force, [0.0, 0.0, -weight], atol=1e-6)
            assert np.linalg.norm(sensor[side].force) == pytest.approx(weight, rel=1e-6)
            # torque about the sensor origin = r_com x weight
            com = np.array(pybullet.getLinkState(body, plant._links[f'{side}_ee'],
                                                 computeForwardKinematics=True,
                                                 physicsClientId=client)[0])
            lever = com - poses[side]['world'].position
            np.testing.assert_allclose(world[side].torque,
                                       np.cross(lever, [0.0, 0.0, -weight]), atol=1e-6)
        with pytest.raises(ArmSimError, match='frame'):
            plant.wrist_wrenches('base')


# --- integration and cost ----------------------------------------------------------------
def test_second_order_in_the_physics_step():
    voltage = resistance() * np.linspace(-1.0, 1.0, N) + 2.0

    def final(substeps):
        with make_plant(substeps=substeps) as plant:
            for k in range(100):
                plant.step(voltage * np.sin(0.05 * k))
            return plant.state.copy()

    reference = final(8)
    error_1 = np.max(np.abs(final(1) - reference)[1])
    error_2 = np.max(np.abs(final(2) - reference)[1])
    assert 2.5 < error_1 / error_2 < 6.0


def test_factory_builds_the_plant_from_parameters():
    names = list(EXPECTED_NAMES)
    values = dict(rigid_body.motor_parameter_values())
    values.update({
        'substeps': 2,
        'initial_position': READY.tolist(),
        'disturbances': ['left_joint_1 d3 constant value=1.0',
                         'left_link_1 inertia add=1.0 start=1.0 end=3.0'],
    })
    specs = arm_sim.config.PARAMETERS
    checked = validate(specs, values)
    with dap.build_dual_arm_plant(checked, names, PERIOD_NS) as plant:
        assert len(plant.inertia_changes) == 1
        assert plant.disturbances.has('d3')
        np.testing.assert_allclose(plant.state[0], READY)
        np.testing.assert_allclose(plant.armature, robot_model.motor_table()['armature'])
    with pytest.raises(ArmSimError, match='joint_names'):
        dap.build_dual_arm_plant(checked, ['joint_1'], PERIOD_NS)
