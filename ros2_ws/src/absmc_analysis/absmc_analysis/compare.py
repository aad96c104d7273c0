"""Comparison of runs: every metric side by side, and overlays (ROS-free).

Usage::

    ros2 run absmc_analysis compare RUN... [--out DIR] [--scenario NAME]
        [--evaluation-start S] [--controllers TYPE...] [--joints NAME...]

A RUN is a bag (directory or .mcap), a trace .npz or a results directory (metrics.json with
trace.npz or a bag), read as :func:`absmc_analysis.runs.load_run` does. Every run's
metrics are computed the same way as the report's (full-rate samples, its own evaluation
window: ``--evaluation-start``, else the scenario's, else the one in the run's
metrics.json, else 5 s).

Outputs in DIR (default ``comparison``):

- ``comparison.csv``: one row per run, joint (or arm) and metric: ``run, label,
  controller, scenario, source, window_start, window_end, group, name, metric, unit,
  value``;
- ``comparison.md``: the runs, one table per joint (rows metrics, columns runs), per-arm
  tables for Cartesian runs, and the figures;
- ``fig3_<joint>.png`` when a ``pid_rc`` and an ``absmc`` run are among the runs: the
  paper's Fig. 3 layout, (a) PID + RC tracking, (b) ABSMC + NDO tracking, (c), (d) their
  controller outputs;
- overlays of all runs per joint: tracking error, controller output and, for the runs
  with an observer, the D3 estimation error;
- with two or more runs on a realistic plant (:mod:`absmc_analysis.plots_realism`):
  ``overlay_stick_slip.png`` (velocity and error of each at the same reference reversal)
  and ``overlay_spectrum.png`` (their control effort spectra).

Bags do not record the controller type: ``--controllers`` names it per run, in order
('-' keeps what the run says).

A sweep directory (``ros2 run absmc_bringup sweep``: results.csv and cells/) as the only RUN
is compared over its cells instead (:func:`compare_sweep`): ``sweep_comparison.md`` with the
95 % interval table and the paired comparison against ``--baseline`` (default ``absmc``
when the sweep has it, else its first controller; the geometric mean over the seeds of
controller / baseline and its interval), ``summary.csv``, ``paired.csv`` and one box plot
per metric (``box_<metric>.png``: a box per configuration, its cells' values over the
seeds). ``--metrics`` names the metrics (default: RMS and max error, TV(u)/s per joint,
end-effector RMS error per arm).
"""

import argparse
import csv
from pathlib import Path
import sys

from matplotlib.figure import Figure

from absmc_analysis import plots, plots_realism, report, runs, sweep_stats
from absmc_analysis.errors import AnalysisError
from absmc_analysis.parameter_changes import format_changes
from absmc_common.errors import AbsmcError

PROG = 'compare'


class ComparedRun:
    """One run of a comparison: what was read, its label and its metrics document."""

    def __init__(self, run, document, label, evaluation_start):
        self.run = run
        self.document = document
        self.label = label
        self.evaluation_start = evaluation_start

    @property
    def trace(self):
        return self.run.trace

    @property
    def controller(self):
        return self.document['controller']


def load_runs(paths, scenario=None, evaluation_start=None, controllers=None):
    """Read the runs and compute their metrics.

    Parameters
    ----------
    paths : sequence of str or Path
    scenario : str, optional
        Scenario name or file for every run (windows, controller default).
    evaluation_start : float, optional
        Window start in s for every run.
    controllers : sequence of str, optional
        Controller type per run, in order; '-' or '' keeps the run's own.

    Returns
    -------
    list of ComparedRun

    Raises
    ------
    AnalysisError
        For an unreadable run, or more controller names than runs.
    """
    controllers = list(controllers or [])
    if len(controllers) > len(paths):
        raise AnalysisError(f'{len(controllers)} controller names for {len(paths)} runs')
    controllers += [''] * (len(paths) - len(controllers))
    found = runs.scenario_settings(scenario) if scenario else {}
    compared = []
    for path, controller in zip(paths, controllers):
        controller = '' if controller == '-' else controller
        try:
            run = runs.load_run(path, found.get('name', ''),
                                controller or found.get('controller', ''))
        except AbsmcError as error:
            raise AnalysisError(f'run {str(path)!r}: {error}') from None
        if controller:
            run.trace.controller = controller
        settings = runs.resolve_settings(run, found, evaluation_start)
        document, _ = report.run_document(run, settings)
        compared.append(ComparedRun(run, document, '', settings['evaluation_start']))
    _label(compared)
    return compared


def _label(compared):
    """Controller labels, made unique with the run's name where they repeat."""
    base = [plots.controller_label(c.controller) if c.controller else c.run.name
            for c in compared]
    for c, label in zip(compared, base):
        c.label = label if base.count(label) == 1 else f'{label} ({c.run.name})'
    labels = [c.label for c in compared]
    for k, c in enumerate(compared):
        if labels.count(c.label) > 1:
            c.label = f'{c.label} #{k + 1}'


# --- tables --------------------------------------------------------------------------------
def rows(compared):
    """The comparison as flat rows (dicts with the CSV columns), in run order."""
    result = []
    for c in compared:
        document = c.document
        common = {'run': str(c.run.path), 'label': c.label, 'controller': c.controller,
                  'scenario': document['scenario'], 'source': document['source'],
                  'window_start': document['window'][0],
                  'window_end': document['window'][1]}
        groups = [('joint', document['per_joint'], document['units'])]
        if document.get('per_arm'):
            groups.append(('arm', document['per_arm'], document.get('per_arm_units', {})))
        for group, items, units in groups:
            for name, metrics in items.items():
                for metric, value in metrics.items():
                    if isinstance(value, (list, tuple)):
                        value = ' '.join('' if v is None else repr(v) for v in value)
                    result.append(dict(common, group=group, name=name, metric=metric,
                                       unit=units.get(metric, ''), value=value))
    return result


CSV_COLUMNS = ('run', 'label', 'controller', 'scenario', 'source', 'window_start',
               'window_end', 'group', 'name', 'metric', 'unit', 'value')


def write_csv(path, table_rows):
    with open(path, 'w', encoding='utf-8', newline='') as stream:
        writer = csv.DictWriter(stream, CSV_COLUMNS)
        writer.writeheader()
        for row in table_rows:
            writer.writerow({k: ('' if row[k] is None else row[k]) for k in CSV_COLUMNS})


def markdown_tables(compared):
    """One Markdown table per joint (and per arm): rows metrics, columns runs."""
    blocks = []
    for group, key, units_key in (('joint', 'per_joint', 'units'),
                                  ('arm', 'per_arm', 'per_arm_units')):
        names = []
        for c in compared:
            for name in c.document.get(key) or {}:
                if name not in names:
                    names.append(name)
        for name in names:
            metrics = []
            units = {}
            for c in compared:
                values = (c.document.get(key) or {}).get(name, {})
                units.update(c.document.get(units_key, {}))
                metrics += [m for m in values if m not in metrics]
            header = ['metric'] + [c.label for c in compared]
            lines = [f'### {group} {name}', '', '| ' + ' | '.join(header) + ' |',
                     '|' + '---|' * len(header)]
            for metric in metrics:
                unit = units.get(metric, '')
                title = report.METRIC_TITLES.get(metric, metric)
                title += f' ({unit})' if unit else ''
                cells = []
                for c in compared:
                    values = (c.document.get(key) or {}).get(name)
                    cells.append('-' if values is None else report.format_value(
                        values.get(metric)))
                lines.append('| ' + ' | '.join([title] + cells) + ' |')
            blocks.append('\n'.join(lines))
    return blocks


# --- figures -------------------------------------------------------------------------------
def common_joints(compared):
    """Joints present in every run, in the first run's order."""
    names = list(compared[0].trace.joint_names)
    for c in compared[1:]:
        names = [n for n in names if n in c.trace.joint_names]
    return names


def pick(compared, controller):
    """The first run of a controller type, or None."""
    return next((c for c in compared if c.controller == controller), None)


def make_figures(compared, out_dir, joints=None):
    """Fig. 3 pairs and overlays; return [(title, file name)]."""
    out = Path(out_dir)
    figures = []
    shared = common_joints(compared)
    if joints:
        unknown = [j for j in joints if j not in shared]
        if unknown:
            raise AnalysisError(f'joint {unknown[0]!r} is not in every run; common joints: '
                                + (', '.join(shared) or 'none'))
        shared = [j for j in shared if j in joints]
    pid, absmc = pick(compared, 'pid_rc'), pick(compared, 'absmc')
    if pid is not None and absmc is not None:
        for joint in shared:
            filename = f'fig3_{joint}.png'
            plots.plot_fig3(pid.trace, absmc.trace, joint, out / filename,
                            (pid.label, absmc.label),
                            f'{joint}: {pid.label} and {absmc.label} (Fig. 3 layout)')
            figures.append((f'Fig. 3 layout, {joint}', filename))
    if not shared:
        return figures
    traces = [c.trace for c in compared]
    labels = [c.label for c in compared]
    start = min(c.evaluation_start for c in compared)
    for quantity, filename, title in (
            ('error', 'overlay_error.png', 'Tracking error e = x1 - yd'),
            ('command', 'overlay_command.png', 'Controller output u'),
            ('d3_estimate_error', 'overlay_d3_estimate_error.png',
             'NDO estimation error D3 - D3_hat')):
        if quantity == 'd3_estimate_error' and all(
                t.estimated_disturbance is None for t in traces):
            continue
        plots.plot_overlay(traces, labels, shared, quantity, out / filename, start,
                           title + (f' (y axes scaled to t >= {start:g} s)'
                                    if quantity != 'command' else ''))
        figures.append((title, filename))
    realistic = [c for c in compared if plots_realism.is_realistic(c.trace, c.document)]
    if len(realistic) >= 2:
        # the realistic plant's: every such run at the same reversal, and their spectra
        traces, labels = [c.trace for c in realistic], [c.label for c in realistic]
        start = min(c.evaluation_start for c in realistic)
        plots_realism.plot_stick_slip_overlay(traces, labels, shared,
                                              out / 'overlay_stick_slip.png', start)
        plots_realism.plot_spectrum_overlay(traces, labels, shared,
                                            out / 'overlay_spectrum.png', start)
        figures += [('Stick-slip at the same velocity reversal', 'overlay_stick_slip.png'),
                    ('Control effort spectra', 'overlay_spectrum.png')]
    return figures


def write_markdown(path, compared, figures):
    lines = ['# Comparison of runs', '', '| run | controller | scenario | source | samples '
             '| window (s) | path |', '|---|---|---|---|---|---|---|']
    for c in compared:
        d = c.document
        lines.append(f'| {c.label} | {d["controller"] or "?"} | {d["scenario"] or "?"} | '
                     f'{d["source"]} | {c.trace.time.size} | {d["window"][0]:g} .. '
                     f'{d["window"][1]:g} | `{c.run.path}` |')
    for c in compared:
        for text in c.run.warnings:
            lines.append(f'\n- warning ({c.label}): {text}')
        # ros2 param set during the run: its metrics mix the gains before and after
        for text in format_changes(c.document.get('parameter_changes', [])):
            lines.append(f'\n- parameter change ({c.label}): {text}')
    lines += ['', '## Metrics', '']
    for block in markdown_tables(compared):
        lines += [block, '']
    if figures:
        lines += ['## Figures', '']
        for title, filename in figures:
            lines += [f'### {title}', '', f'![{title}]({filename})', '']
    Path(path).write_text('\n'.join(lines), encoding='utf-8')


def compare(paths, out_dir='comparison', scenario=None, evaluation_start=None,
            controllers=None, joints=None):
    """Read runs, write comparison.csv, comparison.md and figures into out_dir.

    Returns
    -------
    tuple
        (list of ComparedRun, output Path, figures [(title, file name)]).
    """
    compared = load_runs(paths, scenario, evaluation_start, controllers)
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise AnalysisError(f'cannot create {str(out)!r}: {error.strerror}') from None
    write_csv(out / 'comparison.csv', rows(compared))
    figures = make_figures(compared, out, joints)
    write_markdown(out / 'comparison.md', compared, figures)
    return compared, out, figures


# --- sweep directories ---------------------------------------------------------------------
SWEEP_METRICS = ('rms_error', 'max_error', 'tv_u_per_s', 'ee_rms_error_m')


def is_sweep(path):
    """Whether path is a sweep's results directory."""
    path = Path(path)
    return (path / 'results.csv').is_file() and (path / 'cells').is_dir()


def _chosen(metrics, names):
    """Metric columns whose full name or last part is among names."""
    return [m for m in metrics if m in names or m.rsplit('.', 1)[-1] in names]


def _group_label(row, parameters):
    label = plots.controller_label(row['controller'])
    values = [f'{p[len(sweep_stats.PARAM_PREFIX):].rsplit(".", 1)[-1]}={row[p]}'
              for p in parameters if row[p] not in ('', None)]
    return '\n'.join([label] + values)


def box_plot(rows, parameters, metric, unit, path):
    """Box plot of a metric: one box per configuration, over its ok cells."""
    groups = {}
    for row in rows:
        if row['status'] == sweep_stats.STATUS_OK and row[metric] is not None:
            groups.setdefault(_group_label(row, parameters), []).append(row[metric])
    figure = Figure(figsize=(max(4.0, 1.4 * len(groups) + 1.5), 4.0), dpi=plots.DPI)
    axes = figure.add_subplot()
    axes.boxplot(list(groups.values()), showmeans=True)
    axes.set_xticks(range(1, len(groups) + 1), list(groups), fontsize=8)
    values = [v for members in groups.values() for v in members]
    if values and min(values) > 0 and max(values) > 100 * min(values):
        axes.set_yscale('log')   # controllers orders of magnitude apart
    axes.set_ylabel(f'{metric} ({unit})' if unit else metric)
    axes.set_title(f'{metric}: {sum(map(len, groups.values()))} cells')
    axes.grid(True, axis='y', alpha=0.3)
    figure.tight_layout()
    figure.savefig(path)


def _units(sweep_dir, rows):
    """Metric name -> unit, from the first cell's metrics.json that has them."""
    import json
    for row in rows:
        try:
            document = json.loads((Path(sweep_dir) / 'cells' / row['cell']
                                   / 'metrics.json').read_text(encoding='utf-8'))
        except (OSError, ValueError):
            continue
        units = dict(document.get('units', {}))
        units.update(document.get('per_arm_units', {}), **document.get('box_units', {}))
        return units
    return {}


def paired_markdown(paired_rows, parameters):
    header = ['scenario', 'controller', 'baseline'] + [
        p[len(sweep_stats.PARAM_PREFIX):] for p in parameters]
    header += ['metric', 'pairs', 'ratio (geometric mean)', '95 % interval']
    lines = ['| ' + ' | '.join(header) + ' |', '|' + '---|' * len(header)]
    for row in paired_rows:
        interval = '-' if row['low'] is None else (
            f'[{sweep_stats.format_number(row["low"])}, '
            f'{sweep_stats.format_number(row["high"])}]')
        cells = [row['scenario'], row['controller'], row['baseline']]
        cells += [str(row[p]) for p in parameters]
        cells += [row['metric'], str(row['pairs']), sweep_stats.format_number(row['ratio']),
                  interval]
        lines.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def compare_sweep(sweep_dir, out_dir, baseline=None, metric_names=SWEEP_METRICS):
    """Interval table, paired comparison and box plots of a sweep directory.

    Returns
    -------
    tuple
        (summary rows, paired rows, figure file names, baseline).

    Raises
    ------
    AnalysisError
        For an unreadable table, an unknown baseline or metric names that match nothing.
    """
    rows, columns, metrics = sweep_stats.read_table(Path(sweep_dir) / 'results.csv')
    chosen = _chosen(metrics, metric_names)
    if not chosen:
        raise AnalysisError(f'no metric of {str(sweep_dir)!r} matches '
                            f'{", ".join(metric_names)}; it has: ' + ', '.join(metrics))
    parameters = sweep_stats.parameter_columns(columns)
    controllers = list(dict.fromkeys(r['controller'] for r in rows))
    if baseline is None:
        baseline = 'absmc' if 'absmc' in controllers else controllers[0]
    summary = sweep_stats.summary(rows, columns, chosen)
    paired = sweep_stats.paired(rows, columns, chosen, baseline)
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise AnalysisError(f'cannot create {str(out)!r}: {error.strerror}') from None
    units = _units(sweep_dir, rows)
    varying = [p for p in parameters if len({r[p] for r in rows}) > 1]
    figures = []
    for metric in chosen:
        filename = 'box_' + metric.replace('.', '_').replace('/', '_') + '.png'
        box_plot(rows, varying, metric, units.get(metric.rsplit('.', 1)[-1], ''),
                 out / filename)
        figures.append(filename)
    sweep_stats.write_rows(out / 'summary.csv', summary, ['scenario', 'controller']
                           + parameters + ['metric', 'n', 'excluded', 'mean', 'std', 'low',
                                           'high'])
    sweep_stats.write_rows(out / 'paired.csv', paired, ['scenario', 'controller', 'baseline']
                           + parameters + ['metric', 'pairs', 'ratio', 'low', 'high'])
    bad = sum(r['status'] != sweep_stats.STATUS_OK for r in rows)
    lines = [f'# Comparison of sweep `{sweep_dir}`', '',
             f'{len(rows)} cells, {bad} not ok (left out). Mean, sample standard deviation and '
             '95 % Student-t interval of the mean over the seeds:', '',
             sweep_stats.summary_markdown(summary, parameters), '',
             f'## Paired comparison against {plots.controller_label(baseline)}', '',
             'Per seed, controller / baseline in the same configuration; the geometric mean '
             'of the ratios and its 95 % interval (t-interval of the log ratios):', '',
             paired_markdown(paired, parameters), '', '## Box plots', '']
    lines += [f'![{name}]({name})' for name in figures]
    (out / 'sweep_comparison.md').write_text('\n'.join(lines) + '\n', encoding='utf-8')
    return summary, paired, figures, baseline


def main(argv=None):
    parser = argparse.ArgumentParser(prog=PROG, description='Compare runs: metrics and '
                                     "overlays (the paper's Fig. 3 for PID + RC and ABSMC).")
    parser.add_argument('runs', nargs='+', metavar='RUN',
                        help='bag directory or .mcap, trace .npz, or results directory')
    parser.add_argument('--out', default='comparison', help='output directory')
    parser.add_argument('--scenario', help='scenario of every run: windows, controller')
    parser.add_argument('--evaluation-start', type=float, metavar='S',
                        help='metrics over t >= S s for every run')
    parser.add_argument('--controllers', nargs='+', metavar='TYPE',
                        help="controller type per run, in order ('-' keeps the run's)")
    parser.add_argument('--joints', nargs='+', metavar='NAME', help='joints to draw')
    parser.add_argument('--baseline', metavar='TYPE',
                        help='a sweep: the controller the paired comparison divides by')
    parser.add_argument('--metrics', nargs='+', metavar='NAME',
                        help='a sweep: metrics to compare (name or full column)')
    args = parser.parse_args(argv)
    if len(args.runs) == 1 and is_sweep(args.runs[0]):
        return _main_sweep(args)
    try:
        compared, out, figures = compare(args.runs, args.out, args.scenario,
                                         args.evaluation_start, args.controllers,
                                         args.joints)
    except AbsmcError as error:
        print(f'{PROG}: error: {error}', file=sys.stderr)
        return 2
    for c in compared:
        for text in c.run.warnings:
            print(f'{PROG}: warning: {c.label}: {text}', file=sys.stderr)
    for c in compared:
        worst = max(m['max_error'] for m in c.document['per_joint'].values())
        print(f'{PROG}: {c.label}: {c.run.kind} {c.run.path}, max|e| over joints '
              f'{worst:.3e} rad')
    print(f'{PROG}: wrote {out / "comparison.csv"}, {out / "comparison.md"} and '
          f'{len(figures)} figures')
    return 0


def _main_sweep(args):
    try:
        summary, paired, figures, baseline = compare_sweep(
            args.runs[0], args.out, args.baseline, args.metrics or SWEEP_METRICS)
    except AbsmcError as error:
        print(f'{PROG}: error: {error}', file=sys.stderr)
        return 2
    for row in paired:
        low, high = row['low'], row['high']
        interval = '' if low is None else f' [{low:.3g}, {high:.3g}]'
        print(f'{PROG}: {row["metric"]}: {row["controller"]} / {baseline} = '
              f'{row["ratio"]:.3g}{interval} over {row["pairs"]} seeds')
    print(f'{PROG}: wrote {Path(args.out) / "sweep_comparison.md"}, summary.csv, paired.csv '
          f'and {len(figures)} box plots')
    return 0


if __name__ == '__main__':
    sys.exit(main())
