#!/usr/bin/env python3
"""Rerun a sweep's offline cells through the lockstep node graph and compare the metrics.

For each selected cell of a sweep directory (``ros2 run absmc_bringup sweep``), runs
``scripts/run_experiment.sh SCENARIO --controller C --seed S --layout container`` and
compares every numeric value of the graph's metrics.json (``per_joint``, ``per_arm``,
``box``) with the cell's (a key only one of them has is listed, not compared). The
lockstep graph is deterministic and runs the offline runner's cores, so the two must be
equal; the table says per run how far apart they are.

    python scripts/graph_vs_sweep.py results/realistic/paper_sim_six \\
        --controllers absmc pid_rc --seeds 0-9 --out results/graph_vs_sweep

Only cells without overrides are taken (a cell's overrides have no run_experiment
option), unless ``--overrides``: then each graph run of a cell with overrides gets the
scenario file with those overrides written into it (OUT/<run>/scenario/<name>.yaml, the
scenario's own file name). Exit code 0 when every run matches to ``--tolerance``
(relative, default 0: bit for bit), 1 when one differs or fails, 2 for bad input.
"""

import argparse
import json
import math
from pathlib import Path
import subprocess
import sys
import time

ROOT = Path(__file__).resolve().parents[1]
SECTIONS = ('per_joint', 'per_arm', 'box')


def parse_seeds(text):
    """'0-9' or '0,3,5' -> list of int."""
    seeds = []
    for part in text.split(','):
        low, _, high = part.partition('-')
        try:
            seeds.extend(range(int(low), int(high or low) + 1))
        except ValueError:
            raise SystemExit(f'graph_vs_sweep: error: --seeds {text!r}: expected '
                             "'0-9' or '0,3,5'") from None
    return seeds


def _number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _flatten(prefix, value, flat):
    """A number, a list of numbers (and lists) or a map of them into 'prefix[.key][i]'.

    None (a metric not defined: a recovery that never came) is NaN, so that None against a
    number is a difference, None against None is not.
    """
    if value is None:
        flat[prefix] = math.nan
    elif _number(value):
        flat[prefix] = float(value)
    elif isinstance(value, (list, tuple)):
        for index, item in enumerate(value):
            _flatten(f'{prefix}[{index}]', item, flat)
    elif isinstance(value, dict):
        for key, item in value.items():
            _flatten(f'{prefix}.{key}', item, flat)


def numbers(document):
    """Flatten the metric sections of a metrics document: 'section.item.key' -> float.

    Per joint and per arm sections map an item to its metrics, ``box`` maps its metrics
    directly ('box.key'); a list gives one number per element ('...key[i]', a recovery
    time per change, the wrists' forces left and right).
    """
    flat = {}
    for section in SECTIONS:
        _flatten(section, document.get(section) or {}, flat)
    return flat


def difference(offline, graph):
    """(largest relative difference, its key, keys present in one document only)."""
    a, b = numbers(offline), numbers(graph)
    worst, where = 0.0, ''
    for key in sorted(set(a) & set(b)):
        x, y = a[key], b[key]
        if math.isnan(x) and math.isnan(y):
            continue
        scale = max(abs(x), abs(y))
        rel = abs(x - y) / scale if scale else 0.0
        if math.isnan(rel) or rel > worst:
            worst, where = (math.inf if math.isnan(rel) else rel), key
    return worst, where, sorted(set(a) ^ set(b))


def scenario_with(path, overrides, target):
    """Write the scenario file ``path`` with a cell's overrides ({'section.name': value})."""
    import yaml
    from absmc_bringup.sweep_spec import nested_overrides
    document = yaml.safe_load(Path(path).read_text())
    for section, values in nested_overrides(overrides, '').items():
        parameters = document.setdefault(section, {}).setdefault('ros__parameters', {})
        for name, value in values.items():
            *parents, leaf = name.split('.')
            node = parameters
            for part in parents:
                node = node.setdefault(part, {})
            node[leaf] = value
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(yaml.safe_dump(document, sort_keys=False))
    return target


def cells(sweep, controllers, seeds, with_overrides=False):
    found = []
    for path in sorted((sweep / 'cells').glob('*/cell.json')):
        if path.parent.name.startswith('.'):
            continue    # a cell being written (or left by a killed sweep)
        cell = json.loads(path.read_text())
        if cell.get('status') == 'ok' and (with_overrides or not cell.get('overrides')) \
                and cell['controller'] in controllers and cell['seed'] in seeds:
            found.append((cell, path.parent / 'metrics.json'))
    return sorted(found, key=lambda item: (item[0]['controller'], item[0]['seed']))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('sweep', type=Path, help='a sweep output directory (with cells/)')
    parser.add_argument('--controllers', nargs='+', required=True)
    parser.add_argument('--seeds', default='0-9', help="'0-9' or '0,3,5' (default 0-9)")
    parser.add_argument('--out', type=Path, required=True, help='where the graph runs go')
    parser.add_argument('--tolerance', type=float, default=0.0,
                        help='largest relative difference accepted (default 0)')
    parser.add_argument('--overrides', action='store_true',
                        help="also cells with overrides (the sweep spec's set, cases, "
                             'grid), run on the scenario file with them written in')
    args = parser.parse_args(argv)
    if not (args.sweep / 'cells').is_dir():
        print(f'graph_vs_sweep: error: {str(args.sweep)!r} has no cells/ (not a sweep '
              'directory)', file=sys.stderr)
        return 2
    selected = cells(args.sweep, set(args.controllers), set(parse_seeds(args.seeds)),
                     args.overrides)
    if not selected:
        which = 'ok cell' if args.overrides else 'ok cell without overrides'
        print(f'graph_vs_sweep: error: no {which} of {args.controllers} '
              f'for seeds {args.seeds} in {str(args.sweep)!r}', file=sys.stderr)
        return 2
    print(f'{"controller":<16}{"seed":>5}{"wall s":>9}  {"max rel diff":>13}  where')
    failed = 0
    for cell, offline_path in selected:
        out = args.out / f'{cell["controller"]}_seed{cell["seed"]}_{cell["hash"]}'
        if (out / 'metrics.json').exists():
            wall = float('nan')     # kept from an earlier call: not rerun
        else:
            # the sweep stores the path it was given (relative to where it ran: the root)
            scenario = ROOT / cell['scenario_path']
            if not scenario.exists():
                scenario = cell['scenario']
            if cell.get('overrides'):
                if not Path(str(scenario)).is_file():
                    failed += 1
                    print(f'{cell["controller"]:<16}{cell["seed"]:>5}{"":>9}  run failed: '
                          f'the scenario file {str(scenario)!r} for the overrides is gone')
                    continue
                scenario = scenario_with(scenario, cell['overrides'],
                                         out / 'scenario' / Path(str(scenario)).name)
            start = time.monotonic()
            result = subprocess.run(
                ['bash', str(ROOT / 'scripts' / 'run_experiment.sh'), str(scenario),
                 '--controller', cell['controller'], '--seed', str(cell['seed']),
                 '--layout', 'container', '--out', str(out)],
                capture_output=True, text=True)
            wall = time.monotonic() - start
            if result.returncode not in (0, 3) or not (out / 'metrics.json').exists():
                failed += 1
                last = (result.stderr.strip().splitlines() or ['(no output)'])[-1]
                print(f'{cell["controller"]:<16}{cell["seed"]:>5}{wall:>9.1f}  '
                      f'run failed (exit {result.returncode}): {last}')
                continue
        worst, where, unmatched = difference(json.loads(offline_path.read_text()),
                                             json.loads((out / 'metrics.json').read_text()))
        # a key in one document only is a schema difference (a sweep made before a metric
        # was added), said but not counted: the values both have are what is compared
        failed += bool(worst > args.tolerance)
        note = where if worst else 'equal'
        if unmatched:
            note += (f'; {len(unmatched)} in one document only: '
                     f'{", ".join(unmatched[:3])}{", ..." if len(unmatched) > 3 else ""}')
        print(f'{cell["controller"]:<16}{cell["seed"]:>5}{wall:>9.1f}  {worst:>13.3g}  {note}')
    print(f'{len(selected) - failed} of {len(selected)} graph runs match the offline cells'
          f' (relative tolerance {args.tolerance:g})')
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
