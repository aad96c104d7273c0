"""Report of one run: metrics.json, PNG figures and report.md (ROS-free).

Usage::

    ros2 run absmc_analysis report BAG_OR_TRACE [--out DIR] [--scenario NAME]
        [--controller TYPE] [--evaluation-start S]

The run is a rosbag2 bag (directory, its metadata.yaml or a bare .mcap file; read with
:mod:`absmc_analysis.bag_reader`, lockstep alignment by message order), a ``trace.npz``
(:meth:`absmc_experiment.metrics.Trace.save`), or a results directory holding
``metrics.json`` with ``trace.npz`` or a bag (what the offline runner and
run_experiment.sh write).

Outputs in DIR (default: ``<run>_report`` next to the run; ``report`` inside a results
directory):

- ``metrics.json``: built by ``absmc_experiment.document.metrics_document`` (as the offline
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

Finding and reading the run is absmc_analysis.runs' (shared with compare and reevaluate),
the figures absmc_analysis.report_figures'; this module builds the metrics document,
writes report.md and is the command.
"""

import argparse
import dataclasses
import json
from pathlib import Path
import sys
import time

from absmc_analysis import plots, plots_realism
from absmc_analysis.errors import AnalysisError
from absmc_analysis.parameter_changes import format_changes
from absmc_analysis.report_figures import make_figures
from absmc_analysis.runs import (default_out_dir, load_run, resolve_settings,
                                 scenario_settings, uses_observer)
from absmc_common.cli import interrupted
from absmc_common.errors import AbsmcError
from absmc_experiment.document import EXPERIMENT_OPTIONS, metrics_document
from absmc_experiment.errors import ExperimentError

PROG = 'report'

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


# --- metrics ------------------------------------------------------------------------------
def run_document(run, settings):
    """The metrics document of a run with settings from
    :func:`absmc_analysis.runs.resolve_settings`.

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
def report(path, out_dir=None, scenario=None, controller=None, evaluation_start=None,
           jobs=None):
    """Read a run and write its metrics.json, figures and report.md.

    Parameters
    ----------
    path : str or Path
        The run (see :func:`absmc_analysis.runs.locate`).
    out_dir : str or Path, optional
        Output directory (default :func:`absmc_analysis.runs.default_out_dir`).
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
    except ExperimentError as error:    # the metrics' own, or the bag's AnalysisError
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
