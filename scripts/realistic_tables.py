"""Tables of docs/experiments.md, "Under the realistic profile", from sweep results.

Usage::

    python scripts/realistic_tables.py results/realistic/paper_sim/results.csv [...]

Prints, per configuration (controller and swept parameters), n and the mean with its 95 %
Student-t interval of max|e|, RMS e and TV(u)/s of joint_1 (paper_sim), or of the columns
given by ``--metric COLUMN[@SCALE]`` (the dual arm: ``per_arm.left.ee_rms_error_m@1e3`` in
mm), then the paired ratios (geometric mean over seeds, 95 % interval) that the issue's
targets name. ``--worst`` adds the largest value over the seeds; a metric that is empty in
some ok runs (a recovery time that never came) says in how many.
"""

import argparse
import math
import sys

from absmc_analysis import sweep_stats
from absmc_analysis.errors import AnalysisError

METRICS = ('per_joint.joint_1.max_error', 'per_joint.joint_1.rms_error',
           'per_joint.joint_1.tv_u_per_s')
LABELS = ('max abs e (rad)', 'RMS e (rad)', 'TV(u)/s (V/s)')


def _cell(stats):
    if stats['mean'] is None:
        return '-'
    if stats['low'] is None:
        return f'{stats["mean"]:.3g}'
    return f'{stats["mean"]:.3g} [{stats["low"]:.3g}, {stats["high"]:.3g}]'


def parse_metric(text):
    """``COLUMN[@SCALE]`` -> (column, scale, label)."""
    column, _, scale = text.partition('@')
    try:
        factor = float(scale) if scale else 1.0
    except ValueError:
        raise SystemExit(f'realistic_tables: --metric {text!r}: expected COLUMN[@SCALE], '
                         f'SCALE a number') from None
    return column, factor, column + (f' (x {scale})' if scale else '')


def metric_cell(values, scale=1.0, worst=False):
    """Mean [95 % interval] of the non-empty values times scale; the empty ones counted."""
    present = [v * scale for v in values if v is not None]
    text = _cell(sweep_stats.interval(present))
    if worst and present:
        text += f'; max {max(present):.3g}'
    missing = len(values) - len(present)
    if missing:
        text += f' ({missing} of {len(values)} empty)'
    return text


def _config(row, parameters):
    parts = [row['controller']] + [f'{p[len(sweep_stats.PARAM_PREFIX):]}={row[p]}'
                                   for p in parameters if row[p] not in ('', None)]
    return ', '.join(parts)


def interval_table(rows, columns, metrics=None, worst=False):
    """Markdown lines of the table and the rows per configuration.

    metrics: (column, scale, label) triples; default joint_1's max|e|, RMS e, TV(u)/s.
    """
    metrics = metrics or [(m, 1.0, label) for m, label in zip(METRICS, LABELS)]
    parameters = sweep_stats.parameter_columns(columns)
    groups = {}
    for row in rows:
        groups.setdefault(_config(row, parameters), []).append(row)
    lines = ['| configuration | n (not ok) | ' + ' | '.join(m[2] for m in metrics) + ' |',
             '|---|---|' + '---|' * len(metrics)]
    for name, members in groups.items():
        good = [r for r in members if r['status'] == 'ok']
        cells = [metric_cell([r.get(column) for r in good], scale, worst)
                 for column, scale, _ in metrics]
        lines.append(f'| {name} | {len(good)} ({len(members) - len(good)}) | '
                     + ' | '.join(cells) + ' |')
    return lines, groups


def ratio(a_rows, b_rows, metric):
    """Geometric mean over common seeds of a / b and its 95 % interval."""
    b_by_seed = {r['seed']: r for r in b_rows if r['status'] == 'ok'}
    logs = [math.log(r[metric] / b_by_seed[r['seed']][metric]) for r in a_rows
            if r['status'] == 'ok' and r['seed'] in b_by_seed
            and r[metric] > 0 and b_by_seed[r['seed']][metric] > 0]
    stats = sweep_stats.interval(logs)
    if stats['mean'] is None:
        return '-'
    if stats['low'] is None:
        return f'{math.exp(stats["mean"]):.3g}'
    return (f'{math.exp(stats["mean"]):.3g} [{math.exp(stats["low"]):.3g}, '
            f'{math.exp(stats["high"]):.3g}] ({stats["n"]} seeds)')


def cell_rows(directory):
    """The ok cells of a sweep's results directory as rows for :func:`metric_cell` and
    :func:`ratio`, read from ``cells/*/cell.json`` and metrics.json (a cell run under an
    earlier hash of the same settings counts too, which results.csv would not list).

    Returns
    -------
    list of dict
        Per ok cell, in path order: ``per_arm.<arm>.<metric>`` and ``box.<metric>`` from
        metrics.json; ``controller``, ``seed``, ``overrides`` (cell.json), ``status`` 'ok',
        ``valid`` (metrics.json validity), ``tv`` (the worst joint's ``tv_u_per_s``, V/s)
        and ``directory`` (the cell's, a Path).
    """
    import json
    from pathlib import Path
    rows = []
    for path in sorted(Path(directory).glob('cells/*/cell.json')):
        cell = json.loads(path.read_text())
        if cell['status'] != 'ok':
            continue
        metrics = json.loads((path.parent / 'metrics.json').read_text())
        row = {f'per_arm.{arm}.{key}': value for arm, values in metrics['per_arm'].items()
               for key, value in values.items()}
        row.update({f'box.{key}': value for key, value in (metrics.get('box') or {}).items()})
        row.update(controller=cell['controller'], seed=cell['seed'],
                   overrides=cell['overrides'], status='ok', valid=metrics['validity']['ok'],
                   tv=max(joint['tv_u_per_s'] for joint in metrics['per_joint'].values()),
                   directory=path.parent)
        rows.append(row)
    return rows


def trace_paths(names, program):
    """The trace.npz files named, a directory standing for its sweep's ``cells/*/trace.npz``.

    Raises
    ------
    SystemExit
        With code 2 and a one-line message naming ``program`` when there is none.
    """
    from pathlib import Path
    paths = []
    for name in names:
        path = Path(name)
        if not path.exists():
            print(f'{program}: {name}: no such file or directory', file=sys.stderr)
            raise SystemExit(2)
        paths += sorted(path.glob('cells/*/trace.npz')) if path.is_dir() else [path]
    if not paths:
        print(f'{program}: no trace.npz given or found in {list(names)}', file=sys.stderr)
        raise SystemExit(2)
    return paths


def rms(values):
    """The root mean square of an array (float)."""
    import numpy as np
    return float(np.sqrt(np.mean(np.asarray(values) ** 2)))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('tables', nargs='+', help='results.csv of sweeps')
    parser.add_argument('--ratio', nargs=3, action='append', default=[],
                        metavar=('A', 'B', 'METRIC'),
                        help='paired ratio A / B of a metric (configurations as printed)')
    parser.add_argument('--metric', action='append', default=[], metavar='COLUMN[@SCALE]',
                        help='a results column to tabulate, optionally scaled (repeatable; '
                             'default: joint_1 max|e|, RMS e, TV(u)/s)')
    parser.add_argument('--worst', action='store_true',
                        help='also the largest value over the seeds')
    args = parser.parse_args(argv)
    metrics = [parse_metric(text) for text in args.metric]
    groups = {}
    for path in args.tables:
        try:
            rows, columns, _ = sweep_stats.read_table(path)
        except AnalysisError as error:
            print(f'realistic_tables: {error}', file=sys.stderr)
            return 2
        unknown = [m[0] for m in metrics if m[0] not in columns]
        if unknown:
            print(f'realistic_tables: {path}: no column {unknown[0]!r}', file=sys.stderr)
            return 2
        lines, found = interval_table(rows, columns, metrics, args.worst)
        groups.update(found)
        print(f'{path}:')
        print('\n'.join(lines))
        print()
    for a, b, metric in args.ratio:
        if a not in groups or b not in groups:
            print(f'realistic_tables: no configuration {a if a not in groups else b!r}',
                  file=sys.stderr)
            return 2
        print(f'{a} / {b}, {metric}: {ratio(groups[a], groups[b], metric)}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
