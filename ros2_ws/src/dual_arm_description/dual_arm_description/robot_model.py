"""The dual-arm humanoid: kinematics, inertials, limits and its URDF generator (ROS-free).

The robot description, apart from any plant: arm_sim builds its dual-arm plant from it,
trajectory_gen its inverse kinematics, and the renders draw it.

A fixed torso carries two 7-DOF arms mirrored about the torso's sagittal (x-z) plane. Each
arm is the KUKA LBR iiwa 14 R820 chain of pybullet_data's ``kuka_iiwa/model.urdf``: its
joint frames, link masses, centres of mass and inertia tensors copied unscaled, its fixed
base segment (link 0 and the 0.1575 m column below joint 1) replaced by a shoulder mount on
the torso. Link 7 ends at the tool flange, where a fixed joint ``<side>_ee_joint`` (the
wrist force/torque sensor) carries a simple hand ``<side>_ee``.

Mounting: each arm base frame ``<side>_base`` sits 0.2 m either side of the torso centre
line at shoulder height, its z axis (joint 1's axis) pointing outward, its x axis forward.
The left base is therefore (x forward, y down, z left) and the right base, its mirror
image, (x forward, y up, z right): a point (x, y, z) of the left base frame and the point
(x, -y, z) of the right base frame are mirror images, for example the box-carry hand
positions (0.44, +0.4, 0.1) m (left) and (0.44, -0.4, 0.1) m (right), 0.44 m in front of,
0.4 m below and 0.1 m outside of each base. The right arm's joint axes are mirrored too
(local -z instead of +z), so equal joint angles on both arms give mirror-image postures.

The URDF is generated once and committed (``urdf/dual_arm.urdf``); regenerate with::

    python3 -m dual_arm_description.robot_model \
        ros2_ws/src/dual_arm_description/urdf/dual_arm.urdf

Geometry is made of primitives only (boxes, cylinders, spheres), so the file loads
anywhere without meshes.
"""

import math
import os
import sys

import numpy as np

from dual_arm_description.errors import DescriptionError

SIDES = ('left', 'right')
JOINTS_PER_ARM = 7
JOINT_NAMES = tuple(f'{side}_joint_{k}' for side in SIDES
                    for k in range(1, JOINTS_PER_ARM + 1))
ARM_LINK_NAMES = tuple(f'{side}_link_{k}' for side in SIDES
                       for k in range(1, JOINTS_PER_ARM + 1))
BASE_LINKS = {side: f'{side}_base' for side in SIDES}
EE_LINKS = {side: f'{side}_ee' for side in SIDES}
EE_JOINTS = {side: f'{side}_ee_joint' for side in SIDES}
TORSO_LINK = 'torso'

# --- torso and shoulder mounts (m, kg) ---------------------------------------------------
TORSO_SIZE = (0.20, 0.30, 0.60)     # depth x, width y, height z; the box sits on z = 0
TORSO_MASS = 20.0
SHOULDER_OFFSET_Y = 0.20            # arm base frames at y = +-0.2 m
SHOULDER_HEIGHT = 0.50              # arm base frames at z = 0.5 m in the torso frame
# left base: x forward, y down, z left (outward) = torso frame rotated -90 deg about x
LEFT_BASE_RPY = (-math.pi / 2.0, 0.0, 0.0)

# --- the arm: KUKA LBR iiwa 14 R820 as in pybullet_data kuka_iiwa/model.urdf ------------
# Joint k connects link k-1 (link 0 = the arm base) to link k: origin in the parent frame.
# Joint 1 sits on the base frame (the iiwa's 0.1575 m base column is the torso mount).
IIWA_JOINT_ORIGINS = (
    ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
    ((0.0, 0.0, 0.2025), (math.pi / 2.0, 0.0, math.pi)),
    ((0.0, 0.2045, 0.0), (math.pi / 2.0, 0.0, math.pi)),
    ((0.0, 0.0, 0.2155), (math.pi / 2.0, 0.0, 0.0)),
    ((0.0, 0.1845, 0.0), (-math.pi / 2.0, math.pi, 0.0)),
    ((0.0, 0.0, 0.2155), (math.pi / 2.0, 0.0, 0.0)),
    ((0.0, 0.081, 0.0), (-math.pi / 2.0, math.pi, 0.0)),
)
# (mass kg, centre of mass m in the link frame, (ixx, iyy, izz) kg*m^2 about it)
IIWA_INERTIALS = (
    (4.0, (0.0, -0.03, 0.12), (0.1, 0.09, 0.02)),
    (4.0, (0.0003, 0.059, 0.042), (0.05, 0.018, 0.044)),
    (3.0, (0.0, 0.03, 0.13), (0.08, 0.075, 0.01)),
    (2.7, (0.0, 0.067, 0.034), (0.03, 0.01, 0.029)),
    (1.7, (0.0001, 0.021, 0.076), (0.02, 0.018, 0.005)),
    (1.8, (0.0, 0.0006, 0.0004), (0.005, 0.0036, 0.0047)),
    (0.3, (0.0, 0.0, 0.02), (0.001, 0.001, 0.001)),
)
# Limits of the LBR iiwa 14 R820 (position as in model.urdf; torque and speed from the
# manufacturer's data sheet). Position limits are enforced by PyBullet; torque and speed
# limits are informative (see docs/robot.md).
JOINT_LOWER = tuple(-math.radians(d) for d in (170, 120, 170, 120, 170, 120, 175))
JOINT_UPPER = tuple(math.radians(d) for d in (170, 120, 170, 120, 170, 120, 175))
JOINT_EFFORT = (320.0, 320.0, 176.0, 176.0, 110.0, 40.0, 40.0)          # N*m
JOINT_VELOCITY = tuple(math.radians(d) for d in (85, 85, 100, 75, 130, 135, 135))  # rad/s
FLANGE_Z = 0.045                    # tool flange along link 7's z axis (m)

# --- the hand (end effector) beyond the wrist force/torque sensor -----------------------
HAND_MASS = 0.6                     # kg
HAND_SIZE = (0.09, 0.04, 0.12)      # box in the ee frame, from the flange outward (m)
HAND_COM = (0.0, 0.0, 0.06)         # m, in the ee frame

# Segment of each link drawn as a cylinder: (axis 'y' or 'z', length m, radius m).
_LINK_SHAPES = (
    ('z', 0.2025, 0.070), ('y', 0.2045, 0.070), ('z', 0.2155, 0.065), ('y', 0.1845, 0.065),
    ('z', 0.2155, 0.060), ('y', 0.081, 0.055), ('z', FLANGE_Z, 0.045))

# --- the joint drives: DC motor + gear, three sizes (see docs/robot.md) --------------------
# Kt motor torque constant (N*m/A), R armature resistance (ohm), L armature inductance (H,
# L/R = 13.3 ms as in the paper's Table I), rotor_inertia (kg*m^2, motor side), gear_ratio n,
# B viscous friction at the joint (N*m*s/rad). The back-EMF constant at the joint side is
# Kb = n*Kt (V*s/rad: in SI units a DC motor's back-EMF constant equals its Kt).
MOTOR_CLASSES = {
    'large': {'Kt': 0.10, 'R': 0.30, 'L': 4.0e-3, 'rotor_inertia': 2.0e-5,
              'gear_ratio': 160.0, 'B': 2.0},
    'medium': {'Kt': 0.07, 'R': 0.60, 'L': 8.0e-3, 'rotor_inertia': 1.0e-5,
               'gear_ratio': 160.0, 'B': 1.0},
    'small': {'Kt': 0.035, 'R': 1.5, 'L': 20.0e-3, 'rotor_inertia': 2.5e-6,
              'gear_ratio': 100.0, 'B': 0.2},
}
JOINT_MOTOR_CLASS = ('large', 'large', 'medium', 'medium', 'medium', 'small', 'small')

# --- named postures of one arm (rad), applied to both arms ------------------------------
POSTURES = {
    # all zero: each arm stretched straight out sideways (a T-pose)
    'zero': (0.0,) * JOINTS_PER_ARM,
    # arms hanging down beside the torso, forearms bent 0.5 rad forward
    'hanging': (math.pi / 2.0, math.pi / 2.0, -math.pi / 2.0, -0.5, 0.0, 0.0, 0.0),
    # the box-carry posture: hands at (0.44, +-0.4, 0.1) m in their base frames, palms
    # (ee z axes) pointing inward at the box (computed by inverse kinematics, see
    # docs/robot.md)
    'ready': (1.472748, 1.463618, -1.511112, -1.517938, -1.681135, -1.517199, -0.039027),
}
BOX_CARRY_POSITION = (0.44, 0.4, 0.1)   # left hand in the left base frame (m); right: y -> -y


def mirror_position(xyz):
    """Mirror image through the torso's x-z plane of a position (m), as a tuple."""
    x, y, z = xyz
    return (x, -y, z)


def mirror_rpy(rpy):
    """Roll, pitch, yaw (rad) of the mirror image S R S of a frame, S = diag(1, -1, 1)."""
    roll, pitch, yaw = rpy
    return (-roll, pitch, -yaw)


def _fmt(values):
    return ' '.join(_number(v) for v in values)


def _number(value):
    text = f'{value:.10g}'
    return '0' if text in ('-0', '0') else text


def _origin(xyz, rpy=(0.0, 0.0, 0.0)):
    return f'<origin xyz="{_fmt(xyz)}" rpy="{_fmt(rpy)}"/>'


def _inertial(mass, com, diagonal):
    ixx, iyy, izz = diagonal
    return (f'    <inertial>\n      {_origin(com)}\n      <mass value="{_number(mass)}"/>\n'
            f'      <inertia ixx="{_number(ixx)}" ixy="0" ixz="0" iyy="{_number(iyy)}" '
            f'iyz="0" izz="{_number(izz)}"/>\n    </inertial>\n')


def _shape(kind, geometry, xyz, rpy, material):
    out = ''
    for tag in ('visual', 'collision'):
        colour = f'\n      <material name="{material}"/>' if tag == 'visual' else ''
        out += (f'    <{tag}>\n      {_origin(xyz, rpy)}\n      <geometry><{kind} {geometry}/>'
                f'</geometry>{colour}\n    </{tag}>\n')
    return out


def _cylinder(axis, length, radius, side, material):
    centre = (0.0, length / 2.0, 0.0) if axis == 'y' else (0.0, 0.0, length / 2.0)
    rpy = (-math.pi / 2.0, 0.0, 0.0) if axis == 'y' else (0.0, 0.0, 0.0)
    if side == 'right':
        centre, rpy = mirror_position(centre), mirror_rpy(rpy)
    return _shape('cylinder', f'radius="{_number(radius)}" length="{_number(length)}"',
                  centre, rpy, material)


def _box_inertia(mass, size):
    a, b, c = size
    return (mass * (b * b + c * c) / 12.0, mass * (a * a + c * c) / 12.0,
            mass * (a * a + b * b) / 12.0)


def _arm(side):
    """URDF text of one arm, from its base mount to its hand."""
    mirror = side == 'right'
    base = BASE_LINKS[side]
    sign = -1.0 if mirror else 1.0
    xyz = (0.0, sign * SHOULDER_OFFSET_Y, SHOULDER_HEIGHT)
    rpy = mirror_rpy(LEFT_BASE_RPY) if mirror else LEFT_BASE_RPY
    mount = 0.05   # the mount flange between the torso side and the base frame
    text = (f'  <link name="{base}">\n'
            + _inertial(1.0, (0.0, 0.0, -mount / 2.0), (1e-3, 1e-3, 1e-3))
            + _shape('cylinder', f'radius="0.07" length="{mount}"', (0.0, 0.0, -mount / 2.0),
                     (0.0, 0.0, 0.0), 'grey')
            + '  </link>\n'
            + f'  <joint name="{side}_base_joint" type="fixed">\n'
            f'    <parent link="{TORSO_LINK}"/>\n    <child link="{base}"/>\n'
            f'    {_origin(xyz, rpy)}\n  </joint>\n')
    parent = base
    # A rotation about a under the mirror S becomes a rotation about -S a.
    axis = (0.0, 0.0, -1.0) if mirror else (0.0, 0.0, 1.0)
    for k in range(JOINTS_PER_ARM):
        link = f'{side}_link_{k + 1}'
        j_xyz, j_rpy = IIWA_JOINT_ORIGINS[k]
        mass, com, diagonal = IIWA_INERTIALS[k]
        if mirror:
            j_xyz, j_rpy, com = mirror_position(j_xyz), mirror_rpy(j_rpy), mirror_position(com)
        material = 'orange' if k % 2 == 0 else 'grey'
        shape_axis, length, radius = _LINK_SHAPES[k]
        text += (f'  <joint name="{side}_joint_{k + 1}" type="revolute">\n'
                 f'    <parent link="{parent}"/>\n    <child link="{link}"/>\n'
                 f'    {_origin(j_xyz, j_rpy)}\n    <axis xyz="{_fmt(axis)}"/>\n'
                 f'    <limit lower="{_number(JOINT_LOWER[k])}" '
                 f'upper="{_number(JOINT_UPPER[k])}" effort="{_number(JOINT_EFFORT[k])}" '
                 f'velocity="{_number(JOINT_VELOCITY[k])}"/>\n'
                 '    <dynamics damping="0" friction="0"/>\n  </joint>\n'
                 f'  <link name="{link}">\n' + _inertial(mass, com, diagonal)
                 + _cylinder(shape_axis, length, radius, side, material)
                 + _shape('sphere', f'radius="{_number(radius)}"', (0.0, 0.0, 0.0),
                          (0.0, 0.0, 0.0), material)
                 + '  </link>\n')
        parent = link
    hand_centre = (0.0, 0.0, HAND_SIZE[2] / 2.0)
    text += (f'  <joint name="{EE_JOINTS[side]}" type="fixed">\n'
             f'    <parent link="{parent}"/>\n    <child link="{EE_LINKS[side]}"/>\n'
             f'    {_origin((0.0, 0.0, FLANGE_Z))}\n  </joint>\n'
             f'  <link name="{EE_LINKS[side]}">\n'
             + _inertial(HAND_MASS, HAND_COM, _box_inertia(HAND_MASS, HAND_SIZE))
             + _shape('box', f'size="{_fmt(HAND_SIZE)}"', hand_centre, (0.0, 0.0, 0.0),
                      'dark')
             + '  </link>\n')
    return text


def urdf_text():
    """The dual-arm URDF as a string."""
    depth, width, height = TORSO_SIZE
    torso_inertia = _box_inertia(TORSO_MASS, TORSO_SIZE)
    text = ('<?xml version="1.0"?>\n'
            '<!-- Generated by arm_sim/robot_model.py: do not edit by hand, regenerate.\n'
            '     Dual 7-DOF arm humanoid; arm links copied from pybullet_data\n'
            '     kuka_iiwa/model.urdf (LBR iiwa 14 R820, BSD licence, (c) 2015 R. Krug and\n'
            '     T. Stoyanov, AASS Orebro University). See docs/robot.md. -->\n'
            '<robot name="dual_arm_humanoid">\n'
            '  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>\n'
            '  <material name="orange"><color rgba="1.0 0.45 0.1 1"/></material>\n'
            '  <material name="dark"><color rgba="0.2 0.2 0.2 1"/></material>\n'
            f'  <link name="{TORSO_LINK}">\n'
            + _inertial(TORSO_MASS, (0.0, 0.0, height / 2.0), torso_inertia)
            + _shape('box', f'size="{_fmt((depth, width, height))}"',
                     (0.0, 0.0, height / 2.0), (0.0, 0.0, 0.0), 'grey')
            + '  </link>\n')
    for side in SIDES:
        text += _arm(side)
    return text + '</robot>\n'


SOURCE_URDF_PATH = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                                'urdf', 'dual_arm.urdf')


def default_urdf_path():
    """Path of the committed URDF: the source tree's, else the installed share directory."""
    if os.path.isfile(SOURCE_URDF_PATH):
        return SOURCE_URDF_PATH
    try:
        from ament_index_python.packages import get_package_share_directory
        return os.path.join(get_package_share_directory('dual_arm_description'), 'urdf',
                            'dual_arm.urdf')
    except (ImportError, LookupError, OSError):
        return SOURCE_URDF_PATH


def posture(name):
    """Joint positions (14,) in rad of a named posture of :data:`POSTURES`, both arms."""
    if name not in POSTURES:
        raise DescriptionError(f'unknown posture {name!r}; expected one of: '
                               + ', '.join(POSTURES))
    return np.tile(np.asarray(POSTURES[name], dtype=float), len(SIDES))


def motor_table():
    """Per-joint drive constants of both arms, from :data:`MOTOR_CLASSES`.

    Returns
    -------
    dict of str to ndarray, shape (14,)
        Kt (N*m/A), R (ohm), L (H), rotor_inertia (kg*m^2, motor side), gear_ratio,
        B (N*m*s/rad), Kb = n*Kt (V*s/rad, joint side) and armature = n^2*rotor_inertia
        (kg*m^2, the rotor inertia reflected to the joint).
    """
    keys = ('Kt', 'R', 'L', 'rotor_inertia', 'gear_ratio', 'B')
    table = {key: np.array([MOTOR_CLASSES[JOINT_MOTOR_CLASS[k % JOINTS_PER_ARM]][key]
                            for k in range(len(JOINT_NAMES))]) for key in keys}
    table['Kb'] = table['gear_ratio'] * table['Kt']
    table['armature'] = table['gear_ratio'] ** 2 * table['rotor_inertia']
    return table


def main(argv=None):
    """Write the URDF to the path given (default: the source tree's urdf/dual_arm.urdf)."""
    argv = sys.argv[1:] if argv is None else argv
    path = argv[0] if argv else SOURCE_URDF_PATH
    with open(path, 'w', encoding='utf-8') as stream:
        stream.write(urdf_text())
    print(f'wrote {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
