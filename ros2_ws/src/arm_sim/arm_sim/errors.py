"""The error class of arm_sim."""

from absmc_common.errors import AbsmcError


class ArmSimError(AbsmcError):
    """Bad plant configuration or input: unknown joint, bad disturbance, invalid command."""
