"""Finding and reading a run for the report, compare and reevaluate (ROS-free).

A run is a rosbag2 bag (directory, its metadata.yaml or a bare .mcap file), a ``trace.npz``
(:meth:`absmc_experiment.metrics.Trace.save`), or a results directory holding
``metrics.json`` with ``trace.npz`` or a bag (what the offline runner and
run_experiment.sh write). :func:`locate` tells them apart (what is a bag directory and what
an MCAP file's first bytes are is absmc_analysis.bag_files'), :func:`load_run` reads one
(a bag through :mod:`absmc_analysis.bag_reader`), and :func:`resolve_settings` combines
what the run, its scenario and the command line say about its analysis.
"""

import dataclasses
import json
from pathlib import Path
import warnings
import zipfile
import zlib

import numpy as np

from absmc_analysis.bag_files import is_bag_dir, looks_like_mcap
from absmc_analysis.errors import AnalysisError
from absmc_common.graph import EXPERIMENT_PARAMETERS
from absmc_experiment.metrics import Trace

_ZIP_MAGIC = b'PK\x03\x04'
_DEFAULTS = {p.name: p.default for p in EXPERIMENT_PARAMETERS}
DEFAULT_EVALUATION_START = float(_DEFAULTS['evaluation_start'])


@dataclasses.dataclass
class Run:
    """A run read from disk.

    Attributes
    ----------
    path : Path
        What was given.
    kind : {'bag', 'trace'}
        What the samples came from.
    trace : Trace
        The samples.
    sample_period : float or None
        Ts in s as recorded (recorder account or results metrics.json), else None.
    document : dict or None
        The results directory's metrics.json, when there is one.
    bag : absmc_analysis.bag_decode.BagData or None
        The decoded topics, for a bag (the applied voltages of /motor_states, ...).
    warnings : list of str
        What the reader warned about (truncated bag, cut samples, ...).
    """

    path: Path
    kind: str
    trace: Trace
    sample_period: float = None
    document: dict = None
    bag: object = None
    warnings: list = dataclasses.field(default_factory=list)

    @property
    def name(self):
        """A short name: the results directory or the file's stem."""
        path = self.path
        if path.name in ('trace.npz', 'metadata.yaml', 'bag'):
            path = path.parent
        return path.stem if path.suffix in ('.npz', '.mcap') else path.name


# --- finding and reading runs ------------------------------------------------------------
def _magic(path):
    try:
        with open(path, 'rb') as stream:
            return stream.read(8)
    except OSError as error:
        raise AnalysisError(f'cannot read {str(path)!r}: {error.strerror}') from None


def locate(path):
    """What a run path holds.

    Parameters
    ----------
    path : str or Path
        Bag directory, metadata.yaml, .mcap file, trace .npz file or results directory.

    Returns
    -------
    tuple
        ``(kind, data_path, metrics_json_path or None)``, kind 'bag' or 'trace'.

    Raises
    ------
    AnalysisError
        When the path does not exist or is none of these.
    """
    path = Path(path)
    if not path.exists():
        raise AnalysisError(f'{str(path)!r} does not exist')
    if path.is_file():
        if path.name == 'metadata.yaml':
            return 'bag', path.parent, None
        magic = _magic(path)
        if looks_like_mcap(magic) or path.suffix == '.mcap':
            return 'bag', path, None
        if magic.startswith(_ZIP_MAGIC) or path.suffix == '.npz':
            metrics_json = path.parent / 'metrics.json'
            return 'trace', path, metrics_json if metrics_json.is_file() else None
        raise AnalysisError(f'{str(path)!r} is neither a bag (.mcap) nor a trace (.npz): '
                            f'it starts with bytes {magic[:4]!r}')
    if is_bag_dir(path):
        return 'bag', path, None
    metrics_json = path / 'metrics.json'
    metrics_json = metrics_json if metrics_json.is_file() else None
    if (path / 'trace.npz').is_file():
        return 'trace', path / 'trace.npz', metrics_json
    bags = sorted(p for p in path.iterdir() if p.is_dir() and is_bag_dir(p))
    if bags:
        return 'bag', bags[0], metrics_json
    raise AnalysisError(f'{str(path)!r} is not a bag (no metadata.yaml or .mcap), and holds '
                        'no trace.npz or bag directory')


def _check_shapes(trace, path):
    k = np.shape(trace.time)[0] if np.ndim(trace.time) == 1 else -1
    n = len(trace.joint_names)
    expected = {'position': (k, n), 'velocity': (k, n), 'current': (k, n),
                'reference': (k, 4, n), 'command': (k, n), 'true_disturbance': (k, 2, n),
                'estimated_disturbance': (k, 2, n)}
    for key, shape in expected.items():
        value = getattr(trace, key)
        if value is not None and np.shape(value) != shape:
            raise AnalysisError(f'trace {str(path)!r}: {key} has shape {np.shape(value)}, '
                                f'expected {shape} for {k} samples of {n} joints')
    if k < 2:
        raise AnalysisError(f'trace {str(path)!r} holds {max(k, 0)} samples; a run needs two')
    if trace.diagnostics is not None and (np.ndim(trace.diagnostics) != 3
                                          or np.shape(trace.diagnostics)[::2] != (k, n)):
        raise AnalysisError(f'trace {str(path)!r}: diagnostics has shape '
                            f'{np.shape(trace.diagnostics)}, expected ({k}, m, {n})')


def load_trace(path):
    """Read a trace .npz; every decoding failure an ExperimentError (an AnalysisError, or
    Trace.load's own)."""
    try:
        trace = Trace.load(path)
    except (zipfile.BadZipFile, zlib.error, EOFError, KeyError, ValueError, OSError) as error:
        reason = str(error) or type(error).__name__
        raise AnalysisError(f'cannot read trace {str(path)!r}: {reason}') from None
    _check_shapes(trace, path)
    return trace


def _read_json(path):
    try:
        with open(path, encoding='utf-8') as stream:
            document = json.load(stream)
    except (OSError, ValueError) as error:
        raise AnalysisError(f'cannot read {str(path)!r}: {error}') from None
    if not isinstance(document, dict):
        raise AnalysisError(f'{str(path)!r} is not a metrics document (no JSON object)')
    return document


def load_run(path, scenario='', controller=''):
    """Read a run (see :func:`locate`) and what is known about it.

    Parameters
    ----------
    path : str or Path
    scenario, controller : str
        Names stored in the trace when the run does not carry them (bags do not).

    Returns
    -------
    Run

    Raises
    ------
    AnalysisError
        For anything unreadable: missing path, empty or truncated-to-nothing bag, a topic
        the trace needs missing, corrupt trace.
    """
    path = Path(path)
    kind, data_path, metrics_json = locate(path)
    document = _read_json(metrics_json) if metrics_json else None
    scenario = scenario or (document or {}).get('scenario', '')
    controller = controller or (document or {}).get('controller', '')
    caught = []
    with warnings.catch_warnings(record=True) as records:
        warnings.simplefilter('always')
        if kind == 'trace':
            trace = load_trace(data_path)
            bag = None
            period = (document or {}).get('sample_period')
        else:
            from absmc_analysis import bag_reader
            from absmc_analysis.bag_metrics import BAG_METRICS_TOPICS
            bag = bag_reader.read_bag(data_path, BAG_METRICS_TOPICS,
                                      required=bag_reader.TRACE_REQUIRED_TOPICS)
            trace = bag_reader.read_trace(data_path, scenario, controller, data=bag,
                                          observer_used=uses_observer(controller) is not False)
            period = bag_reader.sample_period_of(bag)
        caught = [str(record.message) for record in records]
    if trace.position.shape[0] < 2:
        raise AnalysisError(f'{str(path)!r} holds {trace.position.shape[0]} samples; a run '
                            'needs at least two')
    trace.scenario = trace.scenario or scenario
    trace.controller = trace.controller or controller
    return Run(path, kind, trace, period, document, bag, list(dict.fromkeys(caught)))


def scenario_settings(name_or_path):
    """What a scenario says about the analysis of its runs, via absmc_experiment.

    Returns
    -------
    dict
        ``name``, ``evaluation_start`` (s), ``disturbance_windows`` (s),
        ``recovery_tolerance`` (m), ``waypoint_holds``, ``controller``, ``sample_period`` (s) and
        ``observer`` (the validated ndo_observer parameters).

    Raises
    ------
    AnalysisError
        When absmc_experiment is not installed; AbsmcError for an unknown or invalid
        scenario.
    """
    try:
        from absmc_experiment.scenario import Scenario
    except ImportError:
        raise AnalysisError('--scenario needs absmc_experiment (not importable here)') from None
    scenario = Scenario.load(name_or_path)
    experiment = scenario.experiment
    return {
        'name': scenario.name,
        'evaluation_start': experiment['evaluation_start'],
        'disturbance_windows': list(experiment.get('disturbance_windows', [])),
        'recovery_tolerance': experiment.get('recovery_tolerance',
                                             _DEFAULTS.get('recovery_tolerance', 1e-3)),
        'waypoint_holds': experiment.get('waypoint_holds', False),
        'controller': scenario.controller_type,
        'sample_period': scenario.sample_period,
        'observer': scenario.nodes['ndo_observer'],
    }


def uses_observer(controller):
    """Whether a controller type feeds on the NDO estimate; None when unknown."""
    if not controller:
        return None
    try:
        from absmc_analysis.bag_metrics import controller_uses_observer
    except ImportError:
        return None
    return controller_uses_observer(controller)


def default_out_dir(path, what='report'):
    """Where output goes by default: DIR/what inside a results directory, else beside the
    run as ``<run>_<what>``."""
    path = Path(path)
    if path.is_dir() and not is_bag_dir(path):
        return path / what
    if path.name == 'trace.npz':
        return path.parent / what
    stem = path.parent.name if path.name == 'metadata.yaml' else path.stem
    base = path.parent.parent if path.name == 'metadata.yaml' else path.parent
    return base / f'{stem}_{what}'


def resolve_settings(run, found=None, evaluation_start=None):
    """Scenario name, window start, sample period and disturbance windows of a run.

    Parameters
    ----------
    run : Run
    found : dict, optional
        :func:`scenario_settings` of the scenario given, which wins over the run's own.
    evaluation_start : float, optional
        In s; wins over everything.
    """
    document = run.document or {}
    settings = {
        'name': run.trace.scenario or document.get('scenario', ''),
        'evaluation_start': None,
        'disturbance_windows': [],
        'recovery_tolerance': None,
        'waypoint_holds': False,
        'sample_period': run.sample_period,
    }
    if found:
        settings.update({key: found[key] for key in (
            'name', 'evaluation_start', 'disturbance_windows', 'recovery_tolerance',
            'waypoint_holds')})
        settings['sample_period'] = settings['sample_period'] or found['sample_period']
    if evaluation_start is not None:
        settings['evaluation_start'] = evaluation_start
    if settings['evaluation_start'] is None:
        window = document.get('window')
        settings['evaluation_start'] = (
            float(window[0]) if isinstance(window, list) and window
            and isinstance(window[0], (int, float)) else DEFAULT_EVALUATION_START)
    if not settings['sample_period']:
        settings['sample_period'] = float(np.median(np.diff(run.trace.time)))
    return settings
