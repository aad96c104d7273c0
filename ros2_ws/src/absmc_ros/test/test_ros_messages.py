"""absmc_ros.ros_messages: the one lookup of a message class by its ROS type name."""

import pytest
from std_msgs.msg import Float64MultiArray

from absmc_common.errors import AbsmcError
from absmc_ros.errors import RosHelperError
from absmc_ros.ros_messages import message_class


class CallerError(AbsmcError):
    pass


def test_a_type_name_gives_its_class():
    assert message_class('std_msgs/msg/Float64MultiArray') is Float64MultiArray


@pytest.mark.parametrize('msgtype', ['no_such_pkg/msg/Thing', 'std_msgs/msg/NoSuchMessage',
                                     '', '/msg/'])
def test_an_unknown_type_is_the_callers_one_line_error(msgtype):
    with pytest.raises(CallerError) as caught:
        message_class(msgtype, CallerError)
    assert str(caught.value) == f'message type {msgtype!r} is not importable in Python'
    with pytest.raises(RosHelperError):
        message_class(msgtype)
