"""Tuning: one procedure for every controller, seeded optuna TPE over a box of gains (ROS-free).

Usage::

    ros2 run absmc_bringup tune SPEC.yaml --out DIR [--controllers absmc pid_rc ...]
        [--trials N] [--startup-trials N]

``--trials`` and ``--startup-trials`` replace the spec's budget (the result's ``spec`` and
``budget`` record the one that ran), so that one spec serves several budgets.

A spec is a YAML map (keys of ``set``, ``space`` and ``start`` are the scenario's own,
``<section>.<parameter>``, as in a sweep spec)::

    scenario: paper_sim_realistic   # the base scenario (built-in name or file)
    seeds: [1000, 1001]             # realism seeds of every trial (not evaluation seeds)
    trials: 25                      # the budget: trials per controller
    sampler_seed: 12                # optuna TPESampler seed
    startup_trials: 10              # random trials before TPE models the cost
    tv_weight: 1.0e-5               # w, rad per V/s
    failure_cost: 1.0               # cost of a run that fails, is not valid or diverges
    cost_error: joint               # joint (default) or ee: the error term, see below
    groups: {large: [0, 1, 7, 8]}   # joint indices, for multiplier keys (below)
    set: {arm_sim.duration: 8.0}    # the tuning scenario: overrides of every run
    controllers:
      absmc:
        set: {absmc_controller.absmc.adaptive: true}   # fixed for this controller
        start: {absmc_controller.absmc.k1: 50.0}       # the first trial (enqueued)
        space:                                         # the box
          absmc_controller.absmc.k1: [10.0, 150.0, log]
          absmc_controller.pid_rc.phase_lead: [0, 60, int]

A key ``<section>.<parameter>*<group>`` of ``start`` or ``space`` is a multiplier: the
array parameter's value (the scenario's, after ``set``) times the value at the group's
joint indices, the other entries kept; the best trial's resolved keys are ``best.frozen``.

The cost of one run is ``rms_error + w * tv_u_per_s`` of joint values (the worst joint for
several joints) over the evaluation window, capped at ``failure_cost``; with
``cost_error: ee`` (a dual-arm plant) the error term is the worst arm's end-effector RMS
error (m; ``w`` then in m per V/s) and the TV(u)/s still the worst joint's. A run that raises
(a non-finite command), is not valid (metrics.json's validity) or has a non-finite metric
costs ``failure_cost``, and its trial stops there (the other seeds are not run). A trial's
cost is the mean over the seeds. Every controller gets the same seeds, budget, sampler,
cost and scenario; only its box differs.

``DIR/<controller>.json`` (written after every trial, so an interrupted tuning keeps what
it found): the spec, the budget, every trial (values, cost, per-seed metrics, CPU time)
and the best trial's values (``best.values``), which are what a scenario freezes. The
result is deterministic for a fixed spec: the runs are seeded, and the sampler too.

Exit codes: 0 done; 2 a bad spec or argument; 130 interrupted.
"""

import argparse
import json
import math
from pathlib import Path
import sys
import time
import warnings

import yaml

from absmc_bringup.errors import BringupError
from absmc_bringup.sweep_spec import nested_overrides
from absmc_common import graph
from absmc_common.cli import interrupted
from absmc_common.errors import AbsmcError
from absmc_common.parameters import read_parameter_file, short_repr
from absmc_controller.controllers import CONTROLLER_TYPES
from absmc_experiment.scenario import Scenario

PROG = 'tune'
SPEC_KEYS = ('scenario', 'seeds', 'trials', 'sampler_seed', 'startup_trials', 'tv_weight',
             'failure_cost', 'cost_error', 'groups', 'set', 'controllers')
COST_ERRORS = ('joint', 'ee')
CONTROLLER_KEYS = ('set', 'start', 'space')
SEED_KEY = 'realism.seed'
RESULT_FORMAT = 1
# Per-seed metrics kept in the result (the worst joint's).
KEPT_METRICS = ('rms_error', 'max_error', 'tv_u_per_s', 'max_abs_u')
# ... and the worst arm's, on a dual-arm plant.
KEPT_ARM_METRICS = ('ee_rms_error_m', 'ee_max_error_m')


class Dimension:
    """One axis of a controller's box: ``[low, high]``, ``[low, high, log]`` (log-uniform),
    ``[low, high, int]`` (integers) or ``{choices: [...]}``."""

    def __init__(self, key, value, where):
        self.key = key
        self.choices = None
        self.log = False
        self.integer = False
        if isinstance(value, dict) and set(value) == {'choices'} \
                and isinstance(value['choices'], list) and value['choices']:
            self.choices = list(value['choices'])
            return
        if not isinstance(value, list) or len(value) not in (2, 3) or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in value[:2]):
            raise BringupError(f'{where}space: {key}: expected [low, high], [low, high, log], '
                               f'[low, high, int] or {{choices: [...]}}, got '
                               f'{short_repr(value)}')
        self.low, self.high = float(value[0]), float(value[1])
        flag = value[2] if len(value) == 3 else None
        if flag not in (None, 'log', 'int'):
            raise BringupError(f'{where}space: {key}: third entry {short_repr(flag)}; expected '
                               'log or int')
        self.log = flag == 'log'
        self.integer = flag == 'int'
        if not self.low < self.high or (self.log and self.low <= 0.0):
            raise BringupError(f'{where}space: {key}: bounds {self.low!r}, {self.high!r}; '
                               'expected low < high (and low > 0 on a log axis)')

    def suggest(self, trial):
        if self.choices is not None:
            return trial.suggest_categorical(self.key, self.choices)
        if self.integer:
            return trial.suggest_int(self.key, int(self.low), int(self.high))
        return trial.suggest_float(self.key, self.low, self.high, log=self.log)

    def document(self):
        if self.choices is not None:
            return {'choices': self.choices}
        return {'low': self.low, 'high': self.high, 'log': self.log, 'int': self.integer}


def _where(path):
    return f'tuning spec {str(path)!r}: '


def _number(spec, key, where, default, low, integer=False):
    value = spec.get(key, default)
    kinds = (int,) if integer else (int, float)
    if isinstance(value, bool) or not isinstance(value, kinds) or not value >= low \
            or not math.isfinite(value):
        kind = 'an integer' if integer else 'a number'
        raise BringupError(f'{where}{key}: {short_repr(value)}; expected {kind} >= {low}')
    return value


def _map(value, key, where):
    value = value or {}
    if not isinstance(value, dict):
        raise BringupError(f'{where}{key}: expected a map of scenario keys, got '
                           f'{short_repr(value)}')
    return value


class TuningSpec:
    """A validated tuning spec (see the module's docstring); ``path`` is its file."""

    def __init__(self, document, path='.'):
        where = _where(path)
        if not isinstance(document, dict):
            raise BringupError(f'{where}expected a map with keys: ' + ', '.join(SPEC_KEYS))
        unknown = sorted(str(k) for k in document if k not in SPEC_KEYS)
        if unknown:
            raise BringupError(f'{where}unknown key {unknown[0]!r}; expected one of: '
                               + ', '.join(SPEC_KEYS))
        self.path = Path(path)
        self.document = document
        scenario = document.get('scenario')
        if not isinstance(scenario, str):
            raise BringupError(f'{where}scenario: {short_repr(scenario)}; expected a built-in '
                               'name or a file')
        if Path(scenario).suffix in ('.yaml', '.yml') and not Path(scenario).is_absolute():
            scenario = str(self.path.parent / scenario)
        self.scenario = scenario
        seeds = document.get('seeds')
        if not isinstance(seeds, list) or not seeds or not all(
                isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds):
            raise BringupError(f'{where}seeds: {short_repr(seeds)}; expected a non-empty list '
                               'of integers >= 0')
        self.seeds = seeds
        self.trials = _number(document, 'trials', where, None, 1, integer=True)
        self.sampler_seed = _number(document, 'sampler_seed', where, 0, 0, integer=True)
        self.startup_trials = _number(document, 'startup_trials', where, 10, 0, integer=True)
        self.tv_weight = float(_number(document, 'tv_weight', where, 0.0, 0.0))
        self.failure_cost = float(_number(document, 'failure_cost', where, 1.0, 0.0))
        self.cost_error = document.get('cost_error', 'joint')
        if self.cost_error not in COST_ERRORS:
            raise BringupError(f'{where}cost_error: {short_repr(self.cost_error)}; expected '
                               'one of: ' + ', '.join(COST_ERRORS))
        self.common = _map(document.get('set'), 'set', where)
        self.groups = _map(document.get('groups'), 'groups', where)
        for group, indices in self.groups.items():
            if not isinstance(indices, list) or not indices or not all(
                    isinstance(i, int) and not isinstance(i, bool) and i >= 0
                    for i in indices):
                raise BringupError(f'{where}groups: {group}: {short_repr(indices)}; expected '
                                   'a non-empty list of joint indices >= 0')
        controllers = document.get('controllers')
        if not isinstance(controllers, dict) or not controllers:
            raise BringupError(f'{where}controllers: expected a map controller -> '
                               '{set, start, space}')
        self.controllers = {}
        for name, entry in controllers.items():
            if name not in CONTROLLER_TYPES:
                raise BringupError(f'{where}controllers: unknown controller '
                                   f'{short_repr(name)}; expected one of: '
                                   + ', '.join(CONTROLLER_TYPES))
            entry = _map(entry, f'controllers: {name}', where)
            bad = sorted(str(k) for k in entry if k not in CONTROLLER_KEYS)
            if bad:
                raise BringupError(f'{where}controllers: {name}: unknown key {bad[0]!r}; '
                                   'expected one of: ' + ', '.join(CONTROLLER_KEYS))
            space = _map(entry.get('space'), f'controllers: {name}: space', where)
            if not space:
                raise BringupError(f'{where}controllers: {name}: space: expected at least '
                                   'one dimension')
            self.controllers[name] = {
                'set': _map(entry.get('set'), f'controllers: {name}: set', where),
                'start': _map(entry.get('start'), f'controllers: {name}: start', where),
                'space': [Dimension(k, v, f'{where}controllers: {name}: ')
                          for k, v in space.items()],
            }
        try:
            self.base = Scenario.load(self.scenario)
            self.sections = read_parameter_file(self.base.path)
        except AbsmcError as error:
            raise BringupError(f'{where}{error}') from None
        for name in self.controllers:
            # every box corner must be a scenario the nodes accept, before anything runs
            for corner in ('low', 'high'):
                values = {d.key: (d.choices[0] if d.choices is not None else
                                  (int(getattr(d, corner)) if d.integer
                                   else getattr(d, corner)))
                          for d in self.controllers[name]['space']}
                try:
                    self.scenario_for(name, values, self.seeds[0]).check_cores(name)
                except AbsmcError as error:
                    raise BringupError(f"{where}controllers: {name}: the box's {corner} "
                                       f'corner: {error}') from None

    @classmethod
    def read(cls, path):
        where = _where(path)
        try:
            with open(path, encoding='utf-8') as stream:
                document = yaml.safe_load(stream)
        except FileNotFoundError:
            raise BringupError(f'{where}does not exist') from None
        except (OSError, yaml.YAMLError) as error:
            raise BringupError(f'{where}is not readable YAML: '
                               f'{str(error).splitlines()[0]}') from None
        return cls(document, path)

    def resolved(self, controller, values):
        """Spec's set, the controller's set and values, multiplier keys applied."""
        flat = dict(self.common)
        flat.update(self.controllers[controller]['set'])
        scaled = {}
        for key, value in values.items():
            if '*' not in key:
                flat[key] = value
                continue
            key, group = key.rsplit('*', 1)
            if group not in self.groups:
                raise BringupError(f'{_where(self.path)}{key}*{group}: unknown group '
                                   f'{group!r}; expected one of: ' + ', '.join(self.groups))
            if key not in scaled:
                section, name = key.split('.', 1)
                base = flat.get(key, self.sections.get(section, {}).get(name))
                if not isinstance(base, list) or max(self.groups[group]) >= len(base):
                    raise BringupError(f'{_where(self.path)}{key}*{group}: the scaled value '
                                       f'{short_repr(base)}; expected an array with an '
                                       f'entry at every index of group {group}')
                scaled[key] = [float(v) for v in base]
            for index in self.groups[group]:
                scaled[key][index] *= value
        flat.update(scaled)
        return flat

    def frozen(self, controller, values):
        """The scenario keys that a set of values fixes (multipliers resolved)."""
        keys = {k.rsplit('*', 1)[0] for k in values}
        return {k: v for k, v in self.resolved(controller, values).items() if k in keys}

    def scenario_for(self, controller, values, seed):
        """The tuning scenario of one run: base, spec's set, the controller's set, values."""
        flat = self.resolved(controller, values)
        flat[f'{graph.NODE_CONTROLLER}.controller_type'] = controller
        flat[SEED_KEY] = seed
        sections = {k: dict(v) for k, v in self.sections.items()}
        for section, entries in nested_overrides(flat, _where(self.path)).items():
            sections.setdefault(section, {}).update(entries)
        return Scenario(self.base.path, sections)


def run_cost(scenario, tv_weight, failure_cost, cost_error='joint'):
    """Cost and metrics of one offline run; (cost, metrics or None, reason or None)."""
    # imported here: importing this module (and the spec's validation) needs no plant run
    from absmc_bringup.offline import metrics_document, run
    try:
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', RuntimeWarning)    # a diverging run's overflow
            trace = run(scenario)
            document = metrics_document(trace, scenario, 'tune')
    except AbsmcError as error:
        return failure_cost, None, str(error)
    validity = document.get('validity') or {'ok': True, 'reasons': []}
    joints = document['per_joint'].values()
    metrics = {m: max(float(j[m]) for j in joints) for m in KEPT_METRICS}
    arms = (document.get('per_arm') or {}).values()
    if arms:
        metrics.update({m: max(float(a[m]) for a in arms) for m in KEPT_ARM_METRICS})
    elif cost_error == 'ee':
        return failure_cost, metrics, 'cost_error ee: the run has no per-arm metrics'
    if not validity['ok']:
        return failure_cost, metrics, 'not valid: ' + '; '.join(validity['reasons'])
    if not all(math.isfinite(v) for v in metrics.values()):
        return failure_cost, metrics, 'a non-finite metric'
    error = metrics['ee_rms_error_m' if cost_error == 'ee' else 'rms_error']
    cost = error + tv_weight * metrics['tv_u_per_s']
    return min(cost, failure_cost), metrics, None


def tune_controller(spec, controller, out_path, stream=None):
    """Run one controller's study; write and return its result document."""
    import optuna
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    stream = stream or sys.stderr
    entry = spec.controllers[controller]
    sampler = optuna.samplers.TPESampler(seed=spec.sampler_seed,
                                         n_startup_trials=spec.startup_trials)
    study = optuna.create_study(direction='minimize', sampler=sampler)
    if entry['start']:
        study.enqueue_trial(dict(entry['start']))
    trials = []
    result = {'format': RESULT_FORMAT, 'controller': controller,
              'spec': spec.document, 'spec_path': str(spec.path),
              'budget': {'trials': spec.trials, 'seeds': spec.seeds,
                         'duration_s': spec.scenario_for(controller, {}, spec.seeds[0])
                         .duration},
              'space': {d.key: d.document() for d in entry['space']},
              'optuna': optuna.__version__, 'trials': trials, 'best': None}

    def objective(trial):
        values = {d.key: d.suggest(trial) for d in entry['space']}
        started = time.process_time()
        runs, costs = [], []
        for seed in spec.seeds:
            scenario = spec.scenario_for(controller, values, seed)
            cost, metrics, reason = run_cost(scenario, spec.tv_weight, spec.failure_cost,
                                             spec.cost_error)
            runs.append({'seed': seed, 'cost': cost, 'metrics': metrics, 'error': reason})
            costs.append(cost)
            if reason is not None:
                break
        cost = spec.failure_cost if runs[-1]['error'] else sum(costs) / len(costs)
        trials.append({'number': trial.number, 'values': values, 'cost': cost, 'runs': runs,
                       'cpu_s': time.process_time() - started})
        best = min(trials, key=lambda t: (t['cost'], t['number']))
        result['best'] = {'number': best['number'], 'cost': best['cost'],
                          'values': best['values'], 'runs': best['runs'],
                          'frozen': spec.frozen(controller, best['values'])}
        result['cpu_s'] = sum(t['cpu_s'] for t in trials)
        _write_json(out_path, result)
        print(f'{PROG}: {controller} trial {trial.number + 1}/{spec.trials}: cost '
              f'{cost:.4g} (best {best["cost"]:.4g}, trial {best["number"]})', file=stream,
              flush=True)
        return cost

    study.optimize(objective, n_trials=spec.trials)
    return result


def _write_json(path, document):
    path = Path(path)
    staging = path.with_name(f'.{path.name}.tmp')
    with open(staging, 'w', encoding='utf-8') as out:
        json.dump(document, out, indent=1, sort_keys=False)
        out.write('\n')
    staging.replace(path)


def frozen_yaml(result):
    """The best values of a result as scenario lines, ``<section>.<parameter>: value``."""
    best = result['best']
    return '\n'.join(f'{key}: {json.dumps(value)}'
                     for key, value in best.get('frozen', best['values']).items())


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog=PROG, description='Tune controllers by one procedure (optuna TPE, seeded).')
    parser.add_argument('spec', help='tuning spec (YAML)')
    parser.add_argument('--out', required=True, help='directory for <controller>.json')
    parser.add_argument('--controllers', nargs='+', metavar='NAME',
                        help="tune only these of the spec's controllers")
    parser.add_argument('--trials', type=int, metavar='N',
                        help="the budget, trials per controller (default: the spec's)")
    parser.add_argument('--startup-trials', type=int, metavar='N',
                        help="random trials before TPE (default: the spec's)")
    args = parser.parse_args(argv)
    if args.trials is not None and args.trials < 1:
        parser.error(f'--trials {args.trials}: expected 1 or more')
    if args.startup_trials is not None and args.startup_trials < 0:
        parser.error(f'--startup-trials {args.startup_trials}: expected 0 or more')
    try:
        spec = TuningSpec.read(args.spec)
        budget = {key: value for key, value in (('trials', args.trials),
                                                ('startup_trials', args.startup_trials))
                  if value is not None}
        if budget:
            spec = TuningSpec(dict(spec.document, **budget), spec.path)
        names = args.controllers or list(spec.controllers)
        for name in names:
            if name not in spec.controllers:
                raise BringupError(f'--controllers: {name!r} is not in the spec; expected '
                                   'one of: ' + ', '.join(spec.controllers))
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        for name in names:
            result = tune_controller(spec, name, out / f'{name}.json')
            print(f'{PROG}: {name}: best cost {result["best"]["cost"]:.4g} (trial '
                  f'{result["best"]["number"]}, {result["cpu_s"]:.0f} s CPU); frozen values:')
            print(frozen_yaml(result))
    except AbsmcError as error:
        print(f'{PROG}: error: {error}', file=sys.stderr)
        return 2
    except OSError as error:
        print(f'{PROG}: error: cannot write into {args.out!r}: {error.strerror}',
              file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return interrupted(PROG)
    return 0


if __name__ == '__main__':
    sys.exit(main())
