"""The error class of ndo_observer."""

from absmc_common.errors import AbsmcError


class NdoError(AbsmcError):
    """Bad observer configuration or input."""
