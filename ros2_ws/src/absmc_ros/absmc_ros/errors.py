"""The error class of absmc_ros."""

from absmc_common.errors import AbsmcError


class RosHelperError(AbsmcError):
    """A ROS-side precondition that does not hold (an rclpy API this code relies on)."""
