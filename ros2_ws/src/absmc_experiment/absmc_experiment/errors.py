"""The error class of absmc_experiment."""

from absmc_common.errors import AbsmcError


class ExperimentError(AbsmcError):
    """Bad scenario: unknown file or name, bad section, key or value, a core that refuses."""
