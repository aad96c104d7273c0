"""Report of one run: metrics.json, PNG figures and report.md (ROS-free).

Usage::

    ros2 run absmc_analysis report BAG_OR_TRACE [--out DIR] [--scenario NAME]
        [--controller TYPE] [--evaluation-start S]

The run is a rosbag2 bag (directory, its metadata.yaml or a bare .mcap file; read with
:mod:`absmc_analysis.bag_reader`, lockstep alignment by message order), a ``trace.npz``
(:meth:`absmc_analysis.metrics.Trace.save`), or a results directory holding
``metrics.json`` with ``trace.npz`` or a bag (what the offline runner and
run_experiment.sh write).

Outputs in DIR (default: ``<run>_report`` next to the run; ``report`` inside a results
directory):

- ``metrics.json``: built by ``absmc_analysis.document.metrics_document`` (as the offline
  runner and bag_metrics build theirs), computed on the full-rate samples over
  t >= evaluation start, with ``source`` ``bag`` or ``trace``;
- ``report.md`` with the figures (the paper's Figs. 4-6, 8-12 and 14 for the
  corresponding runs): position tracking, tracking error, controller output u, NDO
  estimate against the true disturbance (D2 and D3), every recorded controller signal
  (sliding surfaces s1..s3, adaptive gain Delta3, or the PID + RC signals) and, for
  Cartesian runs (the trace holds end-effector positions and references), the end-effector
  path in the task plane and its x, y, z error. Lines are min/max-decimated for display
  only (:func:`absmc_analysis.plots.envelope`). A run on a realistic plant (measured
  signals in its trace, or a ``realism`` section in its metrics.json) adds measured against
  true signals, the control effort's spectrum and stick-slip at the reference's velocity
  reversals, with their numbers (:mod:`absmc_analysis.plots_realism`).

Defaults: the scenario (``--scenario``, a built-in name or a file, read through
absmc_experiment when it is installed) gives the evaluation start, the disturbance windows and
the controller type; a results directory's metrics.json gives scenario, controller and
window; otherwise the evaluation starts at 5 s. Errors are one line
``report: error: ...`` on stderr with exit code 2.
"""

import argparse
import dataclasses
import json
import multiprocessing
from pathlib import Path
import signal
import sys
import threading
import time
import warnings
import zipfile
import zlib

import numpy as np

from absmc_analysis import plots, plots_realism
from absmc_analysis.document import EXPERIMENT_OPTIONS, metrics_document
from absmc_analysis.errors import AnalysisError
from absmc_analysis.metrics import Trace
from absmc_analysis.parameter_changes import format_changes
from absmc_common.cli import interrupted
from absmc_common.errors import AbsmcError
from absmc_common.graph import EXPERIMENT_PARAMETERS

PROG = 'report'
_MCAP_MAGIC = b'\x89MCAP0\r\n'
_ZIP_MAGIC = b'PK\x03\x04'
_DEFAULTS = {p.name: p.default for p in EXPERIMENT_PARAMETERS}
DEFAULT_EVALUATION_START = float(_DEFAULTS['evaluation_start'])

METRIC_TITLES = {
    'rms_error': 'RMS e',
    'max_error': 'max abs e',
    'itae': 'ITAE',
    'tv_u_per_s': 'TV(u)/s',
    'rms_du_dt': 'RMS du/dt',
    'max_abs_u': 'max abs u',
    'rms_u': 'RMS u',
    'ndo_rms_error_d2': 'NDO RMS err D2',
    'ndo_rms_error_d3': 'NDO RMS err D3',
    'ndo_rel_rms_d2': 'NDO rel. err D2',
    'ndo_rel_rms_d3': 'NDO rel. err D3',
    'u_power_share_above_50hz': 'u power share > 50 Hz',
    'ee_rms_error_m': 'EE RMS error',
    'ee_max_error_m': 'EE max error',
    'ee_peak_error_disturbed_m': 'EE peak error (disturbed)',
    'recovery_time_s': 'recovery times',
    'recovery_time_max_s': 'max recovery time',
}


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


def _is_bag_dir(path):
    return (path / 'metadata.yaml').is_file() or any(path.glob('*.mcap'))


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
        if magic.startswith(_MCAP_MAGIC[:5]) or path.suffix == '.mcap':
            return 'bag', path, None
        if magic.startswith(_ZIP_MAGIC) or path.suffix == '.npz':
            metrics_json = path.parent / 'metrics.json'
            return 'trace', path, metrics_json if metrics_json.is_file() else None
        raise AnalysisError(f'{str(path)!r} is neither a bag (.mcap) nor a trace (.npz): '
                            f'it starts with bytes {magic[:4]!r}')
    if _is_bag_dir(path):
        return 'bag', path, None
    metrics_json = path / 'metrics.json'
    metrics_json = metrics_json if metrics_json.is_file() else None
    if (path / 'trace.npz').is_file():
        return 'trace', path / 'trace.npz', metrics_json
    bags = sorted(p for p in path.iterdir() if p.is_dir() and _is_bag_dir(p))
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
    """Read a trace .npz, turning every decoding failure into an AnalysisError."""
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


# --- metrics ------------------------------------------------------------------------------
def run_document(run, settings):
    """The metrics document of a run with settings from :func:`resolve_settings`.

    Returns
    -------
    tuple
        (document, observer_used): observer_used is False for a bag of a controller that
        does not use the NDO estimate. The graph's observer always runs, so such a bag
        holds an estimate; like the offline document, the metrics then give no observer
        figures.
    """
    trace = run.trace
    observer_used = True
    if run.kind == 'bag' and uses_observer(trace.controller) is False:
        observer_used = False
        trace = dataclasses.replace(trace, estimated_disturbance=None)
    experiment = {key: settings[key] for key in EXPERIMENT_OPTIONS
                  if settings.get(key) is not None}
    stored = run.document or {}
    if run.kind == 'bag':
        # as bag_metrics: the same builder, with the bag's own entries and plant status
        from absmc_analysis.bag_metrics import bag_document
        document = bag_document(run.bag, trace, settings['evaluation_start'],
                                settings['name'], observer_used, experiment,
                                stored.get('realism'))
    else:
        # a saved trace has no plant status: the run's own metrics.json has it
        document = metrics_document(trace, settings['evaluation_start'],
                                    settings['sample_period'], settings['name'], run.kind,
                                    experiment, stored.get('plant_status'),
                                    stored.get('realism'))
    return document, observer_used


# --- figures ------------------------------------------------------------------------------
def has_cartesian(trace):
    """Whether the trace holds end-effector positions and references, shape (K, arms, 3)."""
    position = getattr(trace, 'ee_position', None)
    reference = getattr(trace, 'ee_reference', None)
    return (position is not None and reference is not None and np.ndim(position) == 3
            and np.shape(position) == np.shape(reference) and np.shape(position)[2] == 3
            and np.shape(position)[0] == np.shape(trace.time)[0])


def make_figures(trace, out_dir, window_start=None, observer_used=True, jobs=1,
                 realistic=None):
    """Write every figure of a run into out_dir.

    Parameters
    ----------
    trace : Trace
    out_dir : Path
    window_start : float, optional
        Evaluation start in s (marked; error axes scaled to the window).
    observer_used : bool
        False notes on the disturbance figures that the controller ignored the estimate.
    jobs : int
        Worker processes rendering figures (forked, when :func:`fork_is_safe`; else, or
        with 1, the figures are rendered in this process).
    realistic : bool, optional
        Add the realistic plant's figures (absmc_analysis.plots_realism: measured against
        true, effort spectrum, stick-slip); default: when the trace holds measurements.

    Returns
    -------
    list of (str, str)
        (section title, file name) per figure, in report order.
    """
    out = Path(out_dir)
    name = f'{trace.scenario or "run"}, {plots.controller_label(trace.controller)}'
    figures = [
        ('Position tracking', 'tracking.png',
         lambda p: plots.plot_tracking(trace, p, window_start,
                                       f'Position tracking ({name})')),
        ('Tracking error', 'tracking_error.png',
         lambda p: plots.plot_error(trace, p, window_start,
                                    f'Tracking error e = x1 - yd ({name})')),
        ('Controller output', 'command.png',
         lambda p: plots.plot_command(trace, p, window_start,
                                      f'Controller output u ({name})')),
    ]
    note = '' if observer_used else ' (estimate not used by this controller)'
    for channel, (label, unit) in enumerate(plots.CHANNELS):
        what = ('NDO estimate and true disturbance' if trace.estimated_disturbance is not None
                else 'True disturbance (no observer estimate)')
        figures.append((f'Disturbance {label}', f'disturbance_{label.lower()}.png',
                        lambda p, c=channel, w=what, lab=label, u=unit: plots.plot_disturbance(
                            trace, p, c, window_start, f'{w}, {lab} ({u}){note}')))
    if trace.diagnostics is not None:
        for index in range(trace.diagnostics.shape[1]):
            label = (trace.diagnostic_labels[index] if index < len(trace.diagnostic_labels)
                     else f'signal_{index}')
            title = plots.DIAGNOSTIC_TITLES.get(label, (label, ''))[0]
            figures.append((f'Controller signal: {title}', f'diagnostic_{label}.png',
                            lambda p, i=index, t=title: plots.plot_diagnostic(
                                trace, p, i, window_start, f'{t} ({name})')))
    if has_cartesian(trace):
        arms = plots.arm_labels(trace.ee_position.shape[1])
        figures.append(('End-effector path', 'ee_path.png',
                        lambda p: plots.plot_ee_path(trace.time, trace.ee_position,
                                                     trace.ee_reference, p, window_start,
                                                     arms)))
        figures.append(('End-effector error', 'ee_error.png',
                        lambda p: plots.plot_ee_error(trace.time, trace.ee_position,
                                                      trace.ee_reference, p, window_start,
                                                      arms)))
    if (plots_realism.is_realistic(trace) if realistic is None else realistic):
        figures += plots_realism.realism_figures(trace, window_start, name)
    jobs = max(1, min(int(jobs or 1), len(figures)))
    if jobs > 1 and fork_is_safe():
        # Rendering is matplotlib-bound; forked workers inherit the trace (copy-on-write,
        # nothing pickled but the figure's index).
        global _PENDING
        _PENDING = [(draw, out / filename) for _, filename, draw in figures]
        try:
            with multiprocessing.get_context('fork').Pool(jobs, _ignore_sigint) as pool:
                pool.map(_draw_pending, range(len(figures)), chunksize=1)
        finally:
            _PENDING = None
    else:
        for _, filename, draw in figures:
            draw(out / filename)
    return [(title, filename) for title, filename, _ in figures]


_PENDING = None


def fork_is_safe():
    """Whether figure workers may be forked from this process.

    Not when other Python threads run or the ROS middleware is loaded (rclpy: DDS threads
    hold locks that a forked child inherits locked; a test that had spun nodes deadlocked
    in a worker). The report's own process loads neither.
    """
    return ('fork' in multiprocessing.get_all_start_methods()
            and threading.active_count() == 1 and 'rclpy' not in sys.modules)


def _ignore_sigint():
    # Ctrl-C reaches the whole process group: the parent stops the pool, so a worker's own
    # KeyboardInterrupt would only add a traceback.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _draw_pending(index):
    draw, path = _PENDING[index]
    draw(path)


# --- report.md ----------------------------------------------------------------------------
def format_value(value):
    """A metric for a Markdown table: 4 significant digits, n/a for None."""
    if value is None:
        return 'n/a'
    if isinstance(value, (list, tuple)):
        return ', '.join(format_value(v) for v in value) or '-'
    if isinstance(value, float):
        return f'{value:.4g}'
    return str(value)


def metrics_table(per_item, units, first_column='joint'):
    """Markdown table: one row per joint (or arm), one column per metric."""
    keys = list(dict.fromkeys(k for metrics in per_item.values() for k in metrics))
    header = [first_column] + [
        METRIC_TITLES.get(k, k) + (f' ({units[k]})' if units.get(k) else '') for k in keys]
    lines = ['| ' + ' | '.join(header) + ' |', '|' + '---|' * len(header)]
    for name, metrics in per_item.items():
        lines.append('| ' + ' | '.join([name] + [format_value(metrics.get(k))
                                                 for k in keys]) + ' |')
    return '\n'.join(lines)


def write_markdown(path, run, document, figures, timings, evaluation_start):
    trace = run.trace
    k, n = trace.position.shape
    lines = [
        f'# Run report: {document["scenario"] or "unnamed scenario"}, '
        f'{plots.controller_label(document["controller"])}',
        '',
        f'- source: {run.kind} `{run.path}`',
        f'- samples: {k} of {n} joint(s), t = {trace.time[0]:.6g} .. {trace.time[-1]:.6g} s, '
        f'sample period {document["sample_period"]:.6g} s',
        f'- evaluation window: t >= {evaluation_start:g} s '
        f'(samples {document["window"][0]:.6g} .. {document["window"][1]:.6g} s); metrics '
        'on the full-rate samples, figures min/max-decimated for display',
    ]
    for text in run.warnings:
        lines.append(f'- warning: {text}')
    lines += ['', '## Metrics per joint', '',
              metrics_table(document['per_joint'], document['units'])]
    if document.get('per_arm'):
        lines += ['', '## Metrics per arm (end effector)', '',
                  metrics_table(document['per_arm'], document.get('per_arm_units', {}),
                                'arm')]
    if document.get('parameter_changes'):
        lines += ['', '## Parameter changes (ros2 param set)', '',
                  'Each holds from the sample named on (the first computed with it).', '']
        lines += [f'- {line}' for line in format_changes(document['parameter_changes'])]
    lines += ['']
    if plots_realism.is_realistic(trace, document):
        lines += plots_realism.realism_markdown(trace, evaluation_start)
    lines += ['## Figures', '']
    for title, filename in figures:
        lines += [f'### {title}', '', f'![{title}]({filename})', '']
    lines += ['## Timing', '', ', '.join(f'{key} {value:.2f} s' for key, value in
                                         timings.items()), '']
    Path(path).write_text('\n'.join(lines), encoding='utf-8')


# --- the whole report ---------------------------------------------------------------------
def default_out_dir(path, what='report'):
    """Where output goes by default: DIR/what inside a results directory, else beside the
    run as ``<run>_<what>``."""
    path = Path(path)
    if path.is_dir() and not _is_bag_dir(path):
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


def report(path, out_dir=None, scenario=None, controller=None, evaluation_start=None,
           jobs=None):
    """Read a run and write its metrics.json, figures and report.md.

    Parameters
    ----------
    path : str or Path
        The run (see :func:`locate`).
    out_dir : str or Path, optional
        Output directory (default :func:`default_out_dir`).
    scenario : str, optional
        Scenario name or file (defaults, see the module docstring).
    controller : str, optional
        The controller type, for bags (which do not record it).
    evaluation_start : float, optional
        Window start in s.
    jobs : int, optional
        Processes rendering the figures (default 1: in this process; forking workers from
        a process with BLAS or DDS threads can deadlock, so only on request).

    Returns
    -------
    tuple
        (metrics document, Run, output directory, timings {phase: s}).
    """
    start = time.perf_counter()
    jobs = 1 if jobs is None else jobs
    found = scenario_settings(scenario) if scenario else {}
    run = load_run(path, found.get('name', ''), controller or found.get('controller', ''))
    if not found and (run.document or {}).get('scenario'):
        # a results directory names its scenario: its experiment options (disturbance
        # windows, waypoint holds) shape the metrics as they did the run's own document
        try:
            found = scenario_settings(run.document['scenario'])
        except AbsmcError:
            found = {}      # not a built-in name: the run's own window, default options
    read_done = time.perf_counter()
    settings = resolve_settings(run, found, evaluation_start)
    trace = run.trace
    try:
        document, observer_used = run_document(run, settings)
    except AnalysisError as error:
        if not run.warnings:
            raise
        # A cut bag explains an empty window: say so in the error (issue 13, defect 11).
        raise AnalysisError(f'{error} (the bag: ' + '; '.join(run.warnings) + ')') from None
    metrics_done = time.perf_counter()
    out = Path(out_dir) if out_dir else default_out_dir(path)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise AnalysisError(f'cannot create {str(out)!r}: {error.strerror}') from None
    with open(out / 'metrics.json', 'w', encoding='utf-8') as stream:
        json.dump(document, stream, indent=2)
        stream.write('\n')
    figures = make_figures(trace, out, settings['evaluation_start'], observer_used, jobs,
                           plots_realism.is_realistic(trace, document))
    plots_done = time.perf_counter()
    timings = {'read': read_done - start, 'metrics': metrics_done - read_done,
               'plots': plots_done - metrics_done}
    write_markdown(out / 'report.md', run, document, figures, timings,
                   settings['evaluation_start'])
    timings['total'] = time.perf_counter() - start
    return document, run, out, timings


def main(argv=None):
    """The ``report`` command: exit code 0, 2 for an error, 130 after Ctrl-C (one line)."""
    try:
        return _main(argv)
    except KeyboardInterrupt:
        return interrupted(PROG)


def _main(argv):
    parser = argparse.ArgumentParser(
        prog=PROG, description='Metrics, figures and a Markdown report of one run.')
    parser.add_argument('run', help='bag directory or .mcap, trace .npz, or results directory')
    parser.add_argument('--out', help='output directory (default: <run>_report beside it)')
    parser.add_argument('--scenario', help='scenario name or file: evaluation window, '
                        'disturbance windows, controller type')
    parser.add_argument('--controller', help='controller type of a bag (default: the '
                        "scenario's)")
    parser.add_argument('--evaluation-start', type=float, metavar='S',
                        help="metrics over t >= S seconds (default: the scenario's, 5 s)")
    parser.add_argument('--jobs', type=int, metavar='N',
                        help='processes rendering figures (default: CPUs, at most 4)')
    args = parser.parse_args(argv)
    if args.jobs is not None and args.jobs < 1:
        parser.error('--jobs must be at least 1')
    try:
        document, run, out, timings = report(args.run, args.out, args.scenario,
                                             args.controller, args.evaluation_start,
                                             args.jobs)
    except AbsmcError as error:
        print(f'{PROG}: error: {error}', file=sys.stderr)
        return 2
    for text in run.warnings:
        print(f'{PROG}: warning: {text}', file=sys.stderr)
    k, n = run.trace.position.shape
    print(f'{PROG}: {run.kind} {run.path}: {k} samples, {n} joint(s), controller '
          f'{document["controller"] or "unknown"}, window {document["window"][0]:g} .. '
          f'{document["window"][1]:g} s')
    print(f'{PROG}: wrote {out / "metrics.json"}, {out / "report.md"} and figures')
    print(f'{PROG}: timing: ' + ', '.join(f'{key} {value:.2f} s'
                                          for key, value in timings.items()))
    return 0


if __name__ == '__main__':
    sys.exit(main())
