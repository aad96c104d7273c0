"""The error class of absmc_bringup."""

from absmc_common.errors import AbsmcError


class BringupError(AbsmcError):
    """Bad scenario, unknown controller name, failed run."""
