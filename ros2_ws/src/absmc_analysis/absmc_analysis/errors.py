"""The error class of absmc_analysis."""

from absmc_experiment.errors import ExperimentError


class AnalysisError(ExperimentError):
    """Missing, empty or corrupt bag or trace; missing topic.

    An ExperimentError (the vocabulary's error, raised by the metrics, the metrics document
    and the realism signals of absmc_experiment), so that one ``except ExperimentError``
    catches a bad run wherever it is found.
    """
