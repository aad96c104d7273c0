"""The dual arm's rigid-body model in a PyBullet client of its own (ROS-free).

Mass matrix M(q) and bias torques h = C*dq + G of the robot (one copy of the robot per
inertia configuration, see :class:`RigidBodyModel`), the tool flanges' poses, and the nominal
motor model built from M at a posture (:func:`nominal_joint_inertia`,
:func:`default_motor_model`, :func:`motor_parameter_values`). Used by
:mod:`arm_sim.dual_arm_plant`.
"""

import numpy as np
import pybullet

from absmc_common.motor_model import MotorJointModel
from absmc_common.parameters import per_joint
from absmc_common.spatial import link_frame
from arm_sim.errors import ArmSimError
from arm_sim.inertia_changes import MOVING_LINKS
from dual_arm_description import robot_model

GRAVITY = 9.81                  # m/s², along -z
JOINT_NAMES = robot_model.JOINT_NAMES
SIDES = robot_model.SIDES
NOMINAL_POSTURE = 'ready'


def load_robot(urdf_path, client, flags=0):
    try:
        body = pybullet.loadURDF(urdf_path, useFixedBase=True,
                                 flags=pybullet.URDF_USE_INERTIA_FROM_FILE | flags,
                                 physicsClientId=client)
    except pybullet.error as error:
        raise ArmSimError(f'PyBullet could not load {urdf_path!r}: {error}') from None
    joints = {}
    links = {robot_model.TORSO_LINK: -1}
    for index in range(pybullet.getNumJoints(body, physicsClientId=client)):
        info = pybullet.getJointInfo(body, index, physicsClientId=client)
        joints[info[1].decode()] = (index, info[2])
        links[info[12].decode()] = index
    revolute = [name for name, (_, kind) in joints.items() if kind == pybullet.JOINT_REVOLUTE]
    if tuple(revolute) != JOINT_NAMES:
        raise ArmSimError(f'{urdf_path!r}: expected the revolute joints {JOINT_NAMES}, got '
                          f'{tuple(revolute)}')
    missing = [name for name in MOVING_LINKS + tuple(robot_model.BASE_LINKS.values())
               if name not in links]
    if missing:
        raise ArmSimError(f'{urdf_path!r}: missing links {missing}')
    return body, joints, links


class RigidBodyModel:
    """Mass matrix and bias torques of the robot, in a PyBullet client of their own.

    One copy of the robot per inertia configuration (a tuple of active InertiaChange
    indices): PyBullet's inverse-dynamics tree of a body is built on the first query and
    never follows changeDynamics afterwards.
    """

    def __init__(self, urdf_path, gravity, changes=()):
        self.urdf_path = urdf_path
        self.changes = tuple(changes)
        self.client = pybullet.connect(pybullet.DIRECT)
        if self.client < 0:
            raise ArmSimError('could not connect to a PyBullet DIRECT server')
        pybullet.setGravity(0.0, 0.0, -gravity, physicsClientId=self.client)
        self._bodies = {}
        self._zeros = [0.0] * len(JOINT_NAMES)
        self.base_inertia = {}
        body = self.body(())
        for link in MOVING_LINKS:
            self.base_inertia[link] = np.array(pybullet.getDynamicsInfo(
                body, self.links[link], physicsClientId=self.client)[2])

    def body(self, key):
        """Body id of the copy for the configuration ``key`` (loaded on first use)."""
        body = self._bodies.get(key)
        if body is None:
            body, _, self.links = load_robot(
                self.urdf_path, self.client,
                pybullet.URDF_IGNORE_VISUAL_SHAPES | pybullet.URDF_IGNORE_COLLISION_SHAPES)
            if key:
                for link, diagonal in self.inertia_diagonals(key).items():
                    pybullet.changeDynamics(body, self.links[link],
                                            localInertiaDiagonal=diagonal.tolist(),
                                            physicsClientId=self.client)
            self._bodies[key] = body
            # Build the inverse-dynamics tree now, with the changed inertia.
            self.mass_matrix(key, np.zeros(len(JOINT_NAMES)))
        return body

    def inertia_diagonals(self, key):
        """Inertia diagonal (kg·m²) of every link touched by a change, in configuration key."""
        diagonals = {}
        for index, change in enumerate(self.changes):
            diagonal = diagonals.setdefault(change.link,
                                            self.base_inertia[change.link].copy())
            if index in key:
                diagonal += change.diagonal()
        for link, (ixx, iyy, izz) in diagonals.items():
            if min(ixx, iyy, izz) <= 0.0 or ixx + iyy < izz or iyy + izz < ixx \
                    or izz + ixx < iyy:
                raise ArmSimError(
                    f'inertia change of {link}: the inertia diagonal {diagonals[link]} '
                    'kg·m² is not physical (positive, each <= the sum of the other two)')
        return diagonals

    def mass_matrix(self, key, q):
        """M(q) in kg·m² (rigid bodies only, no armature), shape (14, 14)."""
        try:
            return np.array(pybullet.calculateMassMatrix(
                self.body(key), q.tolist(), physicsClientId=self.client))
        except pybullet.error as error:
            raise ArmSimError(f'PyBullet mass matrix failed at q = {q.tolist()}: {error}') \
                from None

    def bias(self, key, q, dq):
        """h(q, dq) = C(q, dq)*dq + G(q) in N·m, shape (14,): inverse dynamics at q'' = 0."""
        return np.array(pybullet.calculateInverseDynamics(
            self.body(key), q.tolist(), dq.tolist(), self._zeros,
            physicsClientId=self.client))

    def close(self):
        """Disconnect the query client."""
        if self.client is not None:
            if pybullet.isConnected(physicsClientId=self.client):
                pybullet.disconnect(physicsClientId=self.client)
            self.client = None


def flange_poses(urdf_path, q):
    """World poses (position, quaternion) of both tool flanges at q, {side: (p, o)}."""
    client = pybullet.connect(pybullet.DIRECT)
    if client < 0:
        raise ArmSimError('could not connect to a PyBullet DIRECT server')
    try:
        body, joints, links = load_robot(
            urdf_path, client,
            pybullet.URDF_IGNORE_VISUAL_SHAPES | pybullet.URDF_IGNORE_COLLISION_SHAPES)
        for k, name in enumerate(JOINT_NAMES):
            pybullet.resetJointState(body, joints[name][0], q[k], 0.0, physicsClientId=client)
        poses = {}
        for side in SIDES:
            state = pybullet.getLinkState(body, links[robot_model.EE_LINKS[side]],
                                          computeForwardKinematics=True,
                                          physicsClientId=client)
            poses[side] = link_frame(state)
        return poses
    finally:
        pybullet.disconnect(physicsClientId=client)


def nominal_joint_inertia(posture=NOMINAL_POSTURE, armature=None, urdf_path=None,
                          gravity=GRAVITY):
    """Nominal joint inertias Mt_j = M_jj(posture) + n_j²*J_rotor_j, shape (14,), kg·m².

    Parameters
    ----------
    posture : str or array_like, shape (14,)
        A name of :data:`dual_arm_description.robot_model.POSTURES` or joint positions in rad.
    armature : array_like, shape (14,), optional
        Reflected rotor inertias n²*J_rotor in kg·m²; by default the robot's motors'.
    urdf_path : str, optional
        The robot's URDF; by default the shipped one.
    gravity : float
        Gravitational acceleration in m/s² (no effect on M).
    """
    q = robot_model.posture(posture) if isinstance(posture, str) else np.asarray(
        posture, dtype=float)
    if armature is None:
        armature = robot_model.motor_table()['armature']
    model = RigidBodyModel(urdf_path or robot_model.default_urdf_path(), gravity)
    try:
        mass = model.mass_matrix((), q)
    finally:
        model.close()
    return np.diag(mass) + per_joint(armature, 'armature', len(JOINT_NAMES))


def default_motor_model(posture=NOMINAL_POSTURE, urdf_path=None):
    """The robot's drives as a MotorJointModel, nominal Mt from :func:`nominal_joint_inertia`.

    N = 0 (no nominal gravity model: gravity and coupling land in D2).
    """
    table = robot_model.motor_table()
    return MotorJointModel.from_physical(
        Kt=table['Kt'], Mt=nominal_joint_inertia(posture, table['armature'], urdf_path),
        B=table['B'], N=0.0, R=table['R'], Kb=table['Kb'], L=table['L'],
        gear_ratio=table['gear_ratio'], joint_count=len(JOINT_NAMES))


def motor_parameter_values(posture=NOMINAL_POSTURE, urdf_path=None):
    """The ``motor.*`` parameters (per-joint lists) of the robot, for a scenario file."""
    table = robot_model.motor_table()
    mt = nominal_joint_inertia(posture, table['armature'], urdf_path)
    values = {'motor.Mt': mt, 'motor.N': np.zeros(len(JOINT_NAMES))}
    for key in ('Kt', 'B', 'R', 'Kb', 'L', 'gear_ratio'):
        values[f'motor.{key}'] = table[key]
    return {key: [float(v) for v in value] for key, value in sorted(values.items())}
