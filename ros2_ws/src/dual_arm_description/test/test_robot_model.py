"""The robot description: the committed URDF is the generator's, postures, motor table."""

from pathlib import Path

import numpy as np
import pytest

from dual_arm_description import robot_model
from dual_arm_description.errors import DescriptionError

PACKAGE = Path(__file__).resolve().parents[1]


def test_committed_urdf_is_the_generated_one():
    path = Path(robot_model.default_urdf_path())
    assert path.name == 'dual_arm.urdf' and 'dual_arm_description' in str(path)
    assert path.read_text(encoding='utf-8') == robot_model.urdf_text()
    assert 'mesh' not in robot_model.urdf_text()


def test_main_writes_the_urdf(tmp_path, capsys):
    target = tmp_path / 'robot.urdf'
    assert robot_model.main([str(target)]) == 0
    assert target.read_text(encoding='utf-8') == (PACKAGE / 'urdf' / 'dual_arm.urdf').read_text(
        encoding='utf-8')
    assert str(target) in capsys.readouterr().out


def test_the_urdf_names_every_joint_and_link():
    text = robot_model.urdf_text()
    for name in (robot_model.JOINT_NAMES + robot_model.ARM_LINK_NAMES
                 + tuple(robot_model.EE_LINKS.values()) + tuple(robot_model.EE_JOINTS.values())
                 + tuple(robot_model.BASE_LINKS.values()) + (robot_model.TORSO_LINK,)):
        assert f'name="{name}"' in text, name
    assert len(robot_model.JOINT_NAMES) == 2 * robot_model.JOINTS_PER_ARM == 14


def test_postures_are_both_arms_within_the_limits():
    lower, upper = np.array(robot_model.JOINT_LOWER), np.array(robot_model.JOINT_UPPER)
    for name, one_arm in robot_model.POSTURES.items():
        q = robot_model.posture(name)
        assert q.shape == (14,)
        np.testing.assert_array_equal(q[:7], one_arm)
        np.testing.assert_array_equal(q[7:], one_arm)
        assert np.all(q[:7] >= lower) and np.all(q[:7] <= upper), name


def test_an_unknown_posture_is_one_line_naming_it():
    with pytest.raises(DescriptionError) as caught:
        robot_model.posture('sitting')
    message = str(caught.value)
    assert "unknown posture 'sitting'" in message and 'ready' in message
    assert '\n' not in message


def test_motor_table():
    table = robot_model.motor_table()
    assert set(table) == {'Kt', 'R', 'L', 'rotor_inertia', 'gear_ratio', 'B', 'Kb', 'armature'}
    assert all(values.shape == (14,) for values in table.values())
    np.testing.assert_array_equal(table['Kb'], table['gear_ratio'] * table['Kt'])
    np.testing.assert_array_equal(table['armature'],
                                  table['gear_ratio'] ** 2 * table['rotor_inertia'])
    large = robot_model.MOTOR_CLASSES['large']
    assert table['Kt'][0] == table['Kt'][7] == large['Kt']
    assert table['gear_ratio'][13] == robot_model.MOTOR_CLASSES['small']['gear_ratio']


def test_mirror_helpers():
    assert robot_model.mirror_position((0.1, 0.2, 0.3)) == (0.1, -0.2, 0.3)
    assert robot_model.mirror_position(robot_model.mirror_position((1.0, 2.0, 3.0))) == (
        1.0, 2.0, 3.0)
