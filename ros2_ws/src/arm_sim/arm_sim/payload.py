"""The box carried between the hands of the dual arm: its model, URDF and weld (ROS-free).

The box is a fixed link on the left hand (:func:`box_urdf` adds it to a copy of the robot's
URDF) closed to the right hand by a weld that :mod:`arm_sim.dual_arm_plant` solves (see
"Carried box" there).
"""

from collections import namedtuple
from dataclasses import dataclass

from dual_arm_description import robot_model

# The carried box: a link welded to the left hand, closed to the right hand by a constraint.
BOX_LINK = 'box'
BOX_JOINT = 'box_joint'
BOX_SIZE = (0.2, 0.2, 0.36)     # m along the left hand frame's x, y, z (z: palm to palm)


@dataclass(frozen=True)
class Box:
    """A solid box held rigidly between the hands.

    Parameters
    ----------
    mass : float
        In kg, > 0.
    size : tuple of float
        Edge lengths in m along the left hand frame's x, y, z axes.
    """

    mass: float
    size: tuple = BOX_SIZE

    def inertia(self):
        """Principal moments of inertia (x, y, z) about the centre in kg·m²."""
        a, b, c = self.size
        m = self.mass / 12.0
        return (m * (b * b + c * c), m * (a * a + c * c), m * (a * a + b * b))


def box_urdf(urdf_text, box, xyz):
    """The URDF text with the box as a fixed link on the left hand, centre at xyz (m)."""
    ixx, iyy, izz = box.inertia()
    size = ' '.join(f'{v:.10g}' for v in box.size)
    origin = ' '.join(f'{v:.10g}' for v in xyz)
    shape = (f'      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
             f'      <geometry><box size="{size}"/></geometry>\n')
    text = (f'  <link name="{BOX_LINK}">\n'
            '    <inertial>\n      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
            f'      <mass value="{box.mass:.10g}"/>\n'
            f'      <inertia ixx="{ixx:.10g}" ixy="0" ixz="0" iyy="{iyy:.10g}" iyz="0" '
            f'izz="{izz:.10g}"/>\n    </inertial>\n'
            f'    <visual>\n{shape}      <material name="box_brown">'
            '<color rgba="0.62 0.42 0.2 1"/></material>\n    </visual>\n'
            f'    <collision>\n{shape}    </collision>\n  </link>\n'
            f'  <joint name="{BOX_JOINT}" type="fixed">\n'
            f'    <parent link="{robot_model.EE_LINKS["left"]}"/>\n'
            f'    <child link="{BOX_LINK}"/>\n'
            f'    <origin xyz="{origin}" rpy="0 0 0"/>\n  </joint>\n')
    end = urdf_text.rindex('</robot>')
    return urdf_text[:end] + text + urdf_text[end:]


Weld = namedtuple('Weld', ('wrench', 'jacobian', 'right_point', 'box_point'))
Weld.__doc__ = ('The box weld at a step: wrench (6,) on the right hand (N, N·m, world), '
                'its Jacobian (6, 14) and the world points (3,) where it acts on the right '
                'hand and on the box.')
