"""The error class of absmc_analysis."""

from absmc_common.errors import AbsmcError


class AnalysisError(AbsmcError):
    """Missing, empty or corrupt bag or trace; missing topic."""
