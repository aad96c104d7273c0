"""The error class of dual_arm_description."""

from absmc_common.errors import AbsmcError


class DescriptionError(AbsmcError):
    """Unknown posture or other bad request to the robot description."""
