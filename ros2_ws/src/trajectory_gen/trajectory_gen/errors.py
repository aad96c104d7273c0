"""The error class of trajectory_gen."""

from absmc_common.errors import AbsmcError


class TrajectoryError(AbsmcError):
    """Bad trajectory configuration: unknown type, bad amplitude or period, unreachable target."""
