"""The error class of absmc_controller."""

from absmc_common.errors import AbsmcError


class ControllerError(AbsmcError):
    """Bad controller configuration or input: unknown controller, bad gain, bad reference."""
