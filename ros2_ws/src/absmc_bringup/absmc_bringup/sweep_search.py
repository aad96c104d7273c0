"""Gain search on top of a sweep: minimise a stated cost over a box of parameters (optuna).

A spec with a ``search`` section, run as ``sweep SPEC --out DIR --search``::

    scenario: paper_sim
    controllers: [pid_rc]             # exactly one
    seeds: [0]                        # each trial runs every seed; its cost is their mean
    set: {arm_sim.duration: 10.0}
    search:
      box:                            # <section>.<parameter>: [low, high] (log: true per key
        absmc_controller.pid_rc.kp: [1.0, 20.0]          #  as {low, high, log})
        absmc_controller.pid_rc.ki: {low: 10.0, high: 2000.0, log: true}
      cost: {rms_error: 1.0, tv_u_per_s: 1.0e-4}         # weights of per-joint metrics
      budget: 40                      # trials, fixed
      batch: 2                        # trials asked at once (run in parallel)
      seed: 0                         # the sampler's seed

The cost of a cell is sum_m w_m * mean_j metric_m(joint j) (per-joint metrics of its
metrics.json); a trial's cost is the mean over its seeds' cells; a trial with a failed or
not valid cell is a failed trial (the sampler learns nothing from it). The sampler is
optuna's TPE, seeded: the same spec asks the same trials. Trials' cells go through the
sweep's cell store, so an interrupted search resumes without running a cell twice.
Outputs: ``DIR/search.csv`` (trial, parameters, cost, state) and the best trial, printed.
"""

import csv
import math

from absmc_bringup.errors import BringupError
from absmc_bringup.sweep_spec import expand
from absmc_common.parameters import short_repr

SEARCH_KEYS = ('box', 'cost', 'budget', 'batch', 'seed')


def _number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(
        value)


def read_search(spec, where):
    """The validated ``search`` section: box {key: (low, high, log)}, cost, budget, ..."""
    section = spec.get('search')
    if not isinstance(section, dict):
        raise BringupError(f'{where}search: expected a map with keys: ' + ', '.join(SEARCH_KEYS))
    unknown = sorted(str(k) for k in section if k not in SEARCH_KEYS)
    if unknown:
        raise BringupError(f'{where}search: unknown key {unknown[0]!r}; expected one of: '
                           + ', '.join(SEARCH_KEYS))
    box = {}
    for key, bounds in (section.get('box') or {}).items():
        log = False
        if isinstance(bounds, dict):
            log = bounds.get('log', False)
            bounds = [bounds.get('low'), bounds.get('high')]
        if not (isinstance(bounds, list) and len(bounds) == 2 and all(map(_number, bounds))
                and bounds[0] < bounds[1] and (not log or bounds[0] > 0)):
            raise BringupError(f'{where}search: box: {key}: expected [low, high] with low < '
                               f'high (low > 0 for log), got {short_repr(bounds)}')
        box[key] = (float(bounds[0]), float(bounds[1]), bool(log))
    if not box:
        raise BringupError(f'{where}search: box: expected at least one parameter')
    cost = section.get('cost')
    if not isinstance(cost, dict) or not cost or not all(map(_number, cost.values())):
        raise BringupError(f'{where}search: cost: expected a map of per-joint metric names to '
                           f'weights, got {short_repr(cost)}')
    result = {'box': box, 'cost': cost}
    for key, default in (('budget', None), ('batch', 1), ('seed', 0)):
        value = section.get(key, default)
        if not isinstance(value, int) or isinstance(value, bool) or value < (
                0 if key == 'seed' else 1):
            raise BringupError(f'{where}search: {key}: expected a positive integer, got '
                               f'{short_repr(value)}')
        result[key] = value
    return result


def trial_cells(spec, spec_path, values):
    """The cells of one trial: the spec with the trial's values set."""
    base = {k: v for k, v in spec.items() if k != 'search'}
    base['set'] = dict(base.get('set') or {}, **values)
    cells, _ = expand(base, spec_path)
    return cells


def check(spec, spec_path):
    """Validate the search and every corner of its box before anything runs; return it."""
    where = f'sweep spec {str(spec_path)!r}: '
    search = read_search(spec, where)
    if len(spec.get('controllers') or [None]) != 1:
        raise BringupError(f'{where}search: expected exactly one controller, got '
                           f'{short_repr(spec.get("controllers"))}')
    for corner in ({k: b[0] for k, b in search['box'].items()},
                   {k: b[1] for k, b in search['box'].items()}):
        trial_cells(spec, spec_path, corner)
    metrics = set(_metric_names())
    unknown = sorted(set(search['cost']) - metrics)
    if unknown:
        raise BringupError(f'{where}search: cost: unknown metric {unknown[0]!r}; expected '
                           'per-joint metrics: ' + ', '.join(sorted(metrics)))
    return search


def _metric_names():
    from absmc_experiment.metrics import METRIC_UNITS
    return METRIC_UNITS


def cell_cost(document, weights):
    """sum_m w_m * mean over joints of metric m, or None when a value is missing."""
    total = 0.0
    for metric, weight in weights.items():
        values = [j.get(metric) for j in document['per_joint'].values()]
        if any(v is None or not math.isfinite(v) for v in values):
            return None
        total += weight * sum(values) / len(values)
    return total


def run_search(spec, spec_path, store, run_cells, stream):
    """Ask, run and tell ``budget`` trials; write DIR/search.csv; return (best, rows).

    ``run_cells(cells)`` runs the cells not yet in the store (serially or on Dask).
    """
    import json

    import optuna
    search = check(spec, spec_path)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction='minimize',
                                sampler=optuna.samplers.TPESampler(seed=search['seed']))
    distributions = {key: optuna.distributions.FloatDistribution(low, high, log=log)
                     for key, (low, high, log) in search['box'].items()}
    rows = []
    while len(rows) < search['budget']:
        count = min(search['batch'], search['budget'] - len(rows))
        trials = [study.ask(distributions) for _ in range(count)]
        cells = {t.number: trial_cells(spec, spec_path, t.params) for t in trials}
        run_cells([c for group in cells.values() for c in group if not store.is_done(c)])
        for trial in trials:
            costs = []
            for cell in cells[trial.number]:
                record = store.record(cell) or {}
                if record.get('status') != 'ok':
                    costs = None
                    break
                with open(store.directory(cell) / 'metrics.json', encoding='utf-8') as f:
                    costs.append(cell_cost(json.load(f), search['cost']))
            if costs is None or None in costs:
                study.tell(trial, state=optuna.trial.TrialState.FAIL)
                cost, state = None, 'failed'
            else:
                cost, state = sum(costs) / len(costs), 'complete'
                study.tell(trial, cost)
            rows.append(dict(trial=trial.number, state=state, cost=cost, **trial.params,
                             cells=' '.join(c.hash for c in cells[trial.number])))
            print(f'sweep: trial {trial.number}: cost {cost!r} ({state}) at '
                  + ', '.join(f'{k}={v:.6g}' for k, v in trial.params.items()), file=stream)
    columns = ['trial', 'state', 'cost'] + list(search['box']) + ['cells']
    with open(store.root / 'search.csv', 'w', encoding='utf-8', newline='') as out:
        writer = csv.DictWriter(out, columns)
        writer.writeheader()
        writer.writerows({k: ('' if r.get(k) is None else r[k]) for k in columns} for r in rows)
    complete = [r for r in rows if r['state'] == 'complete']
    best = min(complete, key=lambda r: r['cost']) if complete else None
    return best, rows
