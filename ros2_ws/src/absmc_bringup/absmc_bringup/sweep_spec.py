"""Sweep specifications: read, expand into cells, validate every cell, hash it (ROS-free).

A spec is a YAML map::

    scenario: paper_sim            # built-in name or file (relative to the spec); or a list
    controllers: [absmc, pid_rc]   # default: the scenario's own
    seeds: [1, 2, 3]               # or a count N (seeds 0 .. N-1); default: no seed
    seed_key: realism.seed         # the scenario key each seed sets (this default)
    set:                           # overrides of every cell
      arm_sim.duration: 2.0
    grid:                          # every combination of these values
      absmc_controller.absmc.k3: [100, 150, 200]
    cases:                         # override sets, each crossed with the grid
      - {arm_sim.disturbances: ['joint_1 d3 sine amplitude=4.0 omega=1.0']}
    search: {...}                  # a gain search instead (absmc_bringup.sweep_search)

Keys are ``<section>.<parameter>`` in the scenario's own names (``/**.mode``,
``arm_sim.duration``, ``absmc_controller.absmc.k3``). A number given for a per-joint
array parameter stands for ``[number]``, one value for every joint. Each cell is the base
scenario with its overrides, validated by :class:`~absmc_experiment.scenario.Scenario` (its
own messages) and its cores built (:meth:`Scenario.check_cores`) before any cell runs;
cells that differ only in the seed or the controller share the plant's build.

A cell is identified by the SHA-256 of its fully resolved parameters (every node's
validated values, the experiment section, the scenario's name) in canonical JSON: the same
parameters give the same hash on any machine, whatever the spec's order or spelling.
"""

import hashlib
import itertools
import json
from pathlib import Path

import yaml

from absmc_bringup.errors import BringupError
from absmc_common import graph
from absmc_common.errors import AbsmcError
from absmc_common.parameters import ParameterError, read_parameter_file, short_repr
import absmc_controller.controllers
from absmc_controller.controllers import CONTROLLER_TYPES
from absmc_experiment.errors import ExperimentError
from absmc_experiment.scenario import NODE_PARAMETERS, Scenario

SPEC_KEYS = ('scenario', 'controllers', 'seeds', 'seed_key', 'set', 'grid', 'cases', 'search')
DEFAULT_SEED_KEY = 'realism.seed'
# Bumped when what a cell's hash covers changes: old results are then not reused.
HASH_FORMAT = 1
HASH_LENGTH = 16   # hex digits of the cell directory's name (64 bits)


class Cell:
    """One run of a sweep.

    Attributes
    ----------
    index : int
        Position in the spec's expansion.
    scenario : Scenario
        The validated scenario with the cell's overrides.
    controller : str
    seed : int or None
    overrides : dict
        Spec key -> value (``set``, case and grid entries; not the controller or seed).
    sections : dict
        The scenario file's sections with the cell's overrides, as read (what a worker
        rebuilds the scenario from, validating it again).
    parameters : dict
        Section -> validated parameters: what the hash covers.
    digest : str
        Full SHA-256 hex digest; :attr:`hash` is its first HASH_LENGTH digits.
    """

    def __init__(self, index, scenario, sections, controller, seed, overrides):
        self.index = index
        self.scenario = scenario
        self.sections = sections
        self.controller = controller
        self.seed = seed
        self.overrides = overrides
        self.parameters = resolved_parameters(scenario)
        self.digest = parameters_digest(scenario.name, self.parameters)

    @property
    def hash(self):
        return self.digest[:HASH_LENGTH]

    def describe(self):
        """One line: controller, seed and overrides."""
        parts = [f'controller={self.controller}']
        if self.seed is not None:
            parts.append(f'seed={self.seed}')
        parts += [f'{key}={short_repr(value)}' for key, value in self.overrides.items()]
        return f'cell {self.index} ({self.scenario.name}, ' + ', '.join(parts) + ')'


def resolved_parameters(scenario):
    """Section -> validated values of a scenario: every node's, ``experiment`` and the
    resolved ``realism`` section (its document: profile, seed, model errors)."""
    sections = {node: dict(values) for node, values in scenario.nodes.items()}
    sections[graph.SECTION_EXPERIMENT] = dict(scenario.experiment)
    realism = getattr(scenario, 'realism', None)
    if realism is not None:
        sections['realism'] = realism.document()
    return sections


def parameters_digest(name, parameters):
    """SHA-256 hex digest of a scenario name and its resolved parameters, canonical JSON."""
    text = json.dumps({'format': HASH_FORMAT, 'scenario': name, 'parameters': parameters},
                      sort_keys=True, separators=(',', ':'))
    return hashlib.sha256(text.encode('utf-8')).hexdigest()


def _where(path):
    return f'sweep spec {str(path)!r}: '


def read_spec(path):
    """Read a spec file into a dict, refusing unknown or malformed keys on one line."""
    path = Path(path)
    where = _where(path)
    try:
        with open(path, encoding='utf-8') as stream:
            spec = yaml.safe_load(stream)
    except FileNotFoundError:
        raise BringupError(f'{where}does not exist') from None
    except (OSError, yaml.YAMLError) as error:
        raise BringupError(f'{where}is not readable YAML: {str(error).splitlines()[0]}') \
            from None
    if not isinstance(spec, dict):
        raise BringupError(f'{where}expected a map with keys: ' + ', '.join(SPEC_KEYS))
    unknown = sorted(str(k) for k in spec if k not in SPEC_KEYS)
    if unknown:
        raise BringupError(f'{where}unknown key {unknown[0]!r}; expected one of: '
                           + ', '.join(SPEC_KEYS))
    if 'scenario' not in spec:
        raise BringupError(f'{where}no scenario; expected a built-in name or a file')
    return spec


def _list(spec, key, where, default):
    value = spec.get(key, default)
    if isinstance(value, (str, int, float)) and not isinstance(value, bool):
        value = [value]
    if not isinstance(value, list) or not value:
        raise BringupError(f'{where}{key}: expected a non-empty list, got {short_repr(value)}')
    return value


def _seeds(spec, where):
    seeds = spec.get('seeds')
    if seeds is None:
        return [None]
    if isinstance(seeds, int) and not isinstance(seeds, bool):
        if seeds < 1:
            raise BringupError(f'{where}seeds: {seeds} is not a count; expected N >= 1 or '
                               'a list of integers')
        return list(range(seeds))
    if not isinstance(seeds, list) or not seeds or not all(
            isinstance(s, int) and not isinstance(s, bool) for s in seeds):
        raise BringupError(f'{where}seeds: expected a count or a list of integers, got '
                           f'{short_repr(seeds)}')
    if len(set(seeds)) != len(seeds):
        raise BringupError(f'{where}seeds: {short_repr(seeds)} repeats a seed')
    return seeds


def _overrides(spec, key, where):
    value = spec.get(key) or {}
    if not isinstance(value, dict):
        raise BringupError(f'{where}{key}: expected a map of scenario keys, got '
                           f'{short_repr(value)}')
    return value


def _split_key(key, where):
    """'<section>.<name>' -> (section, name)."""
    if not isinstance(key, str) or '.' not in key.strip('.'):
        raise BringupError(f'{where}key {short_repr(key)}: expected <section>.<parameter>, '
                           'for example arm_sim.duration')
    section, name = key.split('.', 1)
    return section, name


def _param_kinds():
    kinds = {'/**': {p.name: p.kind for p in graph.COMMON_PARAMETERS}}
    for node, specs in NODE_PARAMETERS.items():
        kinds[node] = {p.name: p.kind for p in graph.COMMON_PARAMETERS + specs}
    return kinds


def nested_overrides(flat, where):
    """Spec key -> value into {section: {parameter: value}}; numbers for arrays wrapped."""
    kinds = _param_kinds()
    nested = {}
    for key, value in flat.items():
        section, name = _split_key(key, where)
        kind = kinds.get(section, {}).get(name, '')
        if kind.endswith('_array') and not isinstance(value, (list, tuple)):
            value = [value]
        nested.setdefault(section, {})[name] = value
    return nested


def _combinations(spec, where):
    """The spec's override sets: each case crossed with each grid point, set first."""
    common = _overrides(spec, 'set', where)
    grid = _overrides(spec, 'grid', where)
    axes = []
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise BringupError(f'{where}grid: {key}: expected a non-empty list of values, '
                               f'got {short_repr(values)}')
        axes.append([(key, v) for v in values])
    cases = spec.get('cases') or [{}]
    if not isinstance(cases, list) or not all(isinstance(c, dict) for c in cases):
        raise BringupError(f'{where}cases: expected a list of maps of scenario keys, got '
                           f'{short_repr(cases)}')
    combinations = []
    for case in cases:
        for point in itertools.product(*axes):
            overrides = dict(common)
            overrides.update(case)
            overrides.update(point)
            combinations.append(overrides)
    return combinations


def expand(spec, spec_path='.'):
    """Validate every cell of a spec and return them, in order (seeds vary fastest).

    Parameters
    ----------
    spec : dict
        As :func:`read_spec` returns it.
    spec_path : str or Path
        The spec's file: relative scenario paths are taken from its directory.

    Returns
    -------
    tuple
        (list of Cell, number of distinct core builds that checked them).

    Raises
    ------
    BringupError
        On one line, naming the spec, the cell and the scenario's own reason, before any
        cell has run; also when two cells resolve to the same parameters.
    """
    where = _where(spec_path)
    base = Path(spec_path).parent
    names = _list(spec, 'scenario', where, None)
    seeds = _seeds(spec, where)
    seed_key = spec.get('seed_key', DEFAULT_SEED_KEY)
    _split_key(seed_key, where + 'seed_key: ')
    combinations = _combinations(spec, where)
    scenarios = []
    for name in names:
        if not isinstance(name, str):
            raise BringupError(f'{where}scenario: expected a name or a file, got '
                               f'{short_repr(name)}')
        candidate = base / name
        if Path(name).suffix in ('.yaml', '.yml') and not Path(name).is_absolute():
            name = str(candidate)
        try:
            scenario = Scenario.load(name)
            scenarios.append((scenario, read_parameter_file(scenario.path)))
        except (ExperimentError, ParameterError) as error:
            raise BringupError(f'{where}{error}') from None
    cells = []
    for scenario, file_sections in scenarios:
        controllers = _list(spec, 'controllers', where, scenario.controller_type)
        for controller in controllers:
            if controller not in CONTROLLER_TYPES:
                raise BringupError(f'{where}controllers: unknown controller '
                                   f'{short_repr(controller)}; expected one of: '
                                   + ', '.join(CONTROLLER_TYPES))
        for overrides in combinations:
            for controller in controllers:
                for seed in seeds:
                    flat = dict(overrides)
                    flat[f'{graph.NODE_CONTROLLER}.controller_type'] = controller
                    if seed is not None:
                        flat[seed_key] = seed
                    sections = {k: dict(v) for k, v in file_sections.items()}
                    for section, values in nested_overrides(flat, where).items():
                        sections.setdefault(section, {}).update(values)
                    try:
                        resolved = Scenario(scenario.path, sections)
                    except ExperimentError as error:
                        cell = f'cell {len(cells)} ({scenario.name}, controller={controller}'
                        cell += f', seed={seed})' if seed is not None else ')'
                        raise BringupError(f'{where}{cell}: {error}') from None
                    cells.append(Cell(len(cells), resolved, sections, controller, seed,
                                      overrides))
    _check_unique(cells, where)
    return cells, _check_cores(cells, seed_key, where)


def _check_unique(cells, where):
    seen = {}
    for cell in cells:
        if cell.digest in seen:
            raise BringupError(f'{where}{cell.describe()} has the same parameters as '
                               f'{seen[cell.digest].describe()}; expected distinct cells')
        seen[cell.digest] = cell


def _check_cores(cells, seed_key, where):
    """Build each distinct cell's cores as the nodes would; return the number of builds.

    The plant, observer and trajectory are built once per distinct cell but for its seed and
    its controller section (a dual-arm build takes many seconds); the controller once per
    distinct controller section, with the package's own builder.
    """
    section, name = seed_key.split('.', 1)
    controller = graph.NODE_CONTROLLER
    built, controllers, controller_builds = set(), set(), 0
    for cell in cells:
        sections = {s: dict(v) for s, v in cell.sections.items()}
        sections.get(section, {}).pop(name, None)
        own = sections.pop(controller, {})
        scenario = cell.scenario
        key = parameters_digest(scenario.name, sections)
        controller_key = parameters_digest(scenario.name, [
            own, scenario.nodes[controller], len(scenario.joint_names),
            scenario.sample_period])
        try:
            if key not in built:
                scenario.check_cores()
                built.add(key)
                controllers.add(controller_key)
            elif controller_key not in controllers:
                try:
                    absmc_controller.controllers.build_controller(
                        scenario.nodes[controller], len(scenario.joint_names),
                        scenario.sample_period)
                except AbsmcError as error:
                    raise BringupError(f'{scenario.path}: {controller}: {error}') from None
                controllers.add(controller_key)
                controller_builds += 1
        except (BringupError, ExperimentError) as error:
            raise BringupError(f'{where}{cell.describe()}: {error}') from None
    return len(built) + controller_builds


def scenario_from_sections(path, sections):
    """Rebuild a cell's scenario on a worker: the client's validation, done again."""
    return Scenario(path, {section: dict(values) for section, values in sections.items()})
