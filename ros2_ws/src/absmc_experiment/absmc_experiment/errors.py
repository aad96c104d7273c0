"""The error class of absmc_experiment."""

from absmc_common.errors import AbsmcError


class ExperimentError(AbsmcError):
    """Bad scenario (file, name, section, key, value, a core that refuses) or bad run data.

    Bad run data: a trace that cannot be read, an evaluation window with fewer than two
    samples, signals of the wrong shape. absmc_analysis' AnalysisError (bags, reports)
    subclasses it.
    """
