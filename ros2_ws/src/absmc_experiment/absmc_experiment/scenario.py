"""Scenario files: find them by name or path, validate every section (ROS-free).

A scenario is a ROS 2 parameter file keyed by node name (``arm_sim``, ``ndo_observer``,
``trajectory_gen``, ``absmc_controller``, plus ``/**`` for the shared parameters), with one
extra section, ``experiment``, read by the runners and the analysis. The nodes read their
own section when started with ``--ros-args --params-file``; the offline runner reads them
all, through the same parameter lists, so both refuse the same mistakes. An optional
section ``realism`` (:mod:`absmc_experiment.realism`) turns the plant into a realistic one:
it rewrites the ``arm_sim`` section only, before any node sees it (the runners write the
result into the run's parameter file).

Every node section and ``experiment`` must be present (an empty ``ros__parameters: {}``
takes the defaults on purpose); ``/**`` is optional. Before anything runs, the runners also
build every core from the validated parameters (:meth:`Scenario.check_cores`), so what a
node would refuse at start-up is refused with the node's reason, on one line.
"""

from collections import namedtuple
import math
from pathlib import Path

import yaml

from absmc_common import graph
from absmc_common.errors import AbsmcError
from absmc_common.parameters import Param, ParameterError, read_parameter_file
from absmc_common.parameters import short_repr, to_parameter_file, validate
from absmc_common.timing import period_to_ns
import absmc_controller.controllers
from absmc_experiment import realism as realism_section
from absmc_experiment.errors import ExperimentError
import arm_sim.config
import ndo_observer.observer
import trajectory_gen.trajectories

NODE_PARAMETERS = {
    graph.NODE_ARM_SIM: arm_sim.config.PARAMETERS,
    graph.NODE_OBSERVER: ndo_observer.observer.PARAMETERS,
    graph.NODE_TRAJECTORY: trajectory_gen.trajectories.PARAMETERS,
    graph.NODE_CONTROLLER: absmc_controller.controllers.PARAMETERS,
}

_USE_SIM_TIME = Param('use_sim_time', True, 'nodes run on the clock published by arm_sim')

# Every node's section and the experiment's: a missing one would silently take defaults
# (a controller model that is not the plant's, say).
REQUIRED_SECTIONS = tuple(NODE_PARAMETERS) + (graph.SECTION_EXPERIMENT,)

# The cores of one run, as the nodes build them.
Cores = namedtuple('Cores', 'plant observer trajectory controller')

# The largest time a ROS stamp holds (builtin_interfaces/Time.sec is an int32), s.
MAX_DURATION = float(2**31 - 1)


# The package whose scenarios/ folder holds the built-in scenarios: data found by name (its
# share, or beside this package in the source tree), not imported (it depends on this one).
SCENARIO_PACKAGE = 'absmc_bringup'


def scenario_directories():
    """Directories holding the built-in scenarios: the installed share, then the source."""
    directories = []
    try:
        from ament_index_python.packages import get_package_share_directory
        directories.append(Path(get_package_share_directory(SCENARIO_PACKAGE)) / 'scenarios')
    except (ImportError, LookupError, ValueError, OSError):
        pass
    directories.append(Path(__file__).resolve().parents[2] / SCENARIO_PACKAGE / 'scenarios')
    return directories


def builtin_scenarios():
    """Names of the built-in scenarios."""
    names = set()
    for directory in scenario_directories():
        names.update(path.stem for path in directory.glob('*.yaml'))
    return sorted(names)


def find_scenario(name_or_path):
    """Return the path of a built-in scenario name or of an existing file.

    Raises
    ------
    ExperimentError
        When neither a file nor a built-in scenario has that name.
    """
    path = Path(name_or_path)
    if path.suffix in ('.yaml', '.yml') or path.parent != Path('.'):
        if not path.is_file():
            raise ExperimentError(f'scenario file {str(path)!r} does not exist')
        return path
    for directory in scenario_directories():
        candidate = directory / f'{name_or_path}.yaml'
        if candidate.is_file():
            return candidate
    raise ExperimentError(f'unknown scenario {name_or_path!r}; expected a file path or one of: '
                          + ', '.join(builtin_scenarios()))


class Scenario:
    """A validated scenario.

    Besides each section's parameters, a scenario must hold every node section and
    ``experiment`` (:data:`REQUIRED_SECTIONS`); the shared parameters (``joint_names``,
    ``sample_period``, ``mode``) must agree across the nodes; ``joint_names`` must list at
    least one joint, each once, without spaces; ``duration`` must be finite, at least two
    samples and at most :data:`MAX_DURATION` (arm_sim_node started on its own takes
    ``duration: 0`` as "until stopped"; the runners need a bounded run). Refusals are
    one-line BringupErrors naming the file, the section and the value.

    Attributes
    ----------
    name : str
        The file's stem.
    path : pathlib.Path
        The file.
    nodes : dict
        Node name -> validated parameters (shared ones included).
    experiment : dict
        Validated ``experiment`` section.
    realism : absmc_experiment.realism.Realism
        The resolved ``realism`` section; ``nodes['arm_sim']`` already holds its values.
    """

    def __init__(self, path, sections, realism=None, seed=None):
        self.path = Path(path)
        self.name = self.path.stem
        where = f'{self.path}: '
        known = set(NODE_PARAMETERS) | {'/**', graph.SECTION_EXPERIMENT, realism_section.SECTION}
        unknown = sorted(set(sections) - known)
        if unknown:
            raise ExperimentError(f'{where}unknown section {unknown[0]!r}; expected one of: '
                                  + ', '.join(sorted(known)))
        missing = [name for name in REQUIRED_SECTIONS if name not in sections]
        if missing:
            raise ExperimentError(f'{where}missing section {missing[0]!r}; a scenario sets every '
                                  'section (an empty ros__parameters: {} takes the defaults): '
                                  + ', '.join(REQUIRED_SECTIONS))
        shared = sections.get('/**', {})
        try:
            validate(graph.COMMON_PARAMETERS + [_USE_SIM_TIME], shared, where + '/**: ')
            self.nodes = {}
            for node, specs in NODE_PARAMETERS.items():
                values = dict(shared)
                values.update(sections.get(node, {}))
                values.pop('use_sim_time', None)
                self.nodes[node] = validate(graph.COMMON_PARAMETERS + specs, values,
                                            f'{where}{node}: ')
            self.experiment = validate(graph.EXPERIMENT_PARAMETERS,
                                       sections.get(graph.SECTION_EXPERIMENT, {}),
                                       f'{where}{graph.SECTION_EXPERIMENT}: ')
            self.period_ns = period_to_ns(self.sample_period)
        except (ParameterError, ValueError) as error:
            raise ExperimentError(str(error)) from None
        self._check_shared(where)
        self._check_run_length(where)
        self._apply_realism(sections, where, realism, seed)
        self._sections = sections
        self._realism_options = (realism, seed)

    def _apply_realism(self, sections, where, profile, seed):
        """Resolve the realism section (and the command line's profile and seed) into arm_sim."""
        arm = graph.NODE_ARM_SIM
        self.realism = realism_section.resolve(
            sections.get(realism_section.SECTION, {}), self.nodes[arm], self.joint_names,
            arm_sim.config.PARAMETERS, f'{where}{realism_section.SECTION}: ', profile, seed)
        if not self.realism.arm_sim_values:
            return
        values = dict(sections.get('/**', {}))
        values.update(sections.get(arm, {}))
        values.pop('use_sim_time', None)
        values.update(self.realism.arm_sim_values)
        try:
            self.nodes[arm] = validate(graph.COMMON_PARAMETERS + NODE_PARAMETERS[arm], values,
                                       f'{where}{arm} (realism profile '
                                       f'{self.realism.profile}): ')
        except ParameterError as error:
            raise ExperimentError(str(error)) from None

    def _check_shared(self, where):
        """The shared parameters agree across nodes; joint names are usable."""
        first = graph.NODE_ARM_SIM
        for param in graph.COMMON_PARAMETERS:
            expected = self.nodes[first][param.name]
            for node, values in self.nodes.items():
                if values[param.name] != expected:
                    raise ExperimentError(
                        f'{where}{node}: {param.name} = {short_repr(values[param.name])} '
                        f"differs from {first}'s {short_repr(expected)}; every node must use "
                        'the same value (set it once, under /**)')
        names = self.joint_names
        if not names:
            raise ExperimentError(f'{where}joint_names is empty; expected at least one joint name')
        seen = set()
        for name in names:
            if not name or name.split() != [name]:
                raise ExperimentError(f'{where}joint_names: {short_repr(name)} is not a joint '
                                      'name; expected a non-empty name without spaces')
            if name in seen:
                raise ExperimentError(f'{where}joint_names: {short_repr(name)} appears more than '
                                      'once; expected each joint once')
            seen.add(name)

    def _check_run_length(self, where):
        """A bounded run of at least two samples."""
        duration = self.duration
        period = self.sample_period
        name = f'{where}{graph.NODE_ARM_SIM}: duration'
        if not math.isfinite(duration) or duration > MAX_DURATION:
            raise ExperimentError(f'{name} = {duration!r} s: expected a finite duration of at '
                                  f'most {MAX_DURATION:.0f} s (the largest ROS time stamp)')
        if self.samples < 2:
            raise ExperimentError(
                f'{name} = {duration!r} s is shorter than two samples of {period!r} s; the '
                'runners need a bounded run (0, "until stopped", is for arm_sim_node alone)')

    @classmethod
    def load(cls, name_or_path, realism=None, seed=None):
        """Find, read and validate a scenario (see :func:`find_scenario`).

        ``realism`` (a profile name) and ``seed`` replace the realism section's
        (absmc_experiment.realism), as ``--realism`` and ``--seed`` on the runners.
        """
        path = find_scenario(name_or_path)
        try:
            sections = read_parameter_file(path)
        except ParameterError as error:
            raise ExperimentError(str(error)) from None
        return cls(path, sections, realism, seed)

    @property
    def joint_names(self):
        """Joint order, from ``/**``."""
        return self.nodes[graph.NODE_ARM_SIM]['joint_names']

    @property
    def sample_period(self):
        """Ts in s."""
        return self.nodes[graph.NODE_ARM_SIM]['sample_period']

    @property
    def duration(self):
        """Simulated time in s."""
        return self.nodes[graph.NODE_ARM_SIM]['duration']

    @property
    def samples(self):
        """Number of samples K the run simulates (times 0, Ts, ..., (K-1)*Ts)."""
        return int(round(self.duration / self.sample_period))

    @property
    def controller_type(self):
        """The controller the scenario selects."""
        return self.nodes[graph.NODE_CONTROLLER]['controller_type']

    def build_cores(self, controller_type=None):
        """Build plant, observer, trajectory and controller as the nodes do, without stepping.

        Parameters
        ----------
        controller_type : str, optional
            Overrides the scenario's controller.

        Returns
        -------
        Cores
            Close them with :func:`close_cores` (the PyBullet plants hold a physics client).

        Raises
        ------
        ExperimentError
            Naming the file, the node and the node's own reason, on one line.
        """
        names = self.joint_names
        n = len(names)
        builders = (
            (graph.NODE_ARM_SIM,
             lambda values: arm_sim.config.build_plant(values, names, self.period_ns)),
            (graph.NODE_OBSERVER,
             lambda values: ndo_observer.observer.build_observer(values, n)),
            (graph.NODE_TRAJECTORY,
             lambda values: trajectory_gen.trajectories.build_trajectory(values, n)),
            (graph.NODE_CONTROLLER,
             lambda values: absmc_controller.controllers.build_controller(
                 values, n, self.sample_period, controller_type)),
        )
        cores = []
        try:
            for node, build in builders:
                try:
                    cores.append(build(self.nodes[node]))
                except AbsmcError as error:
                    raise ExperimentError(f'{self.path}: {node}: {error}') from None
        except BaseException:
            close_cores(cores)
            raise
        return Cores(*cores)

    def check_cores(self, controller_type=None):
        """Refuse, as :meth:`build_cores` does, what a node would refuse at start-up."""
        close_cores(self.build_cores(controller_type))

    def with_overrides(self, overrides):
        """A new scenario with ``{node: {name: value}}`` overrides, validated again."""
        sections = {node: dict(values) for node, values in self._sections.items()}
        for node, values in overrides.items():
            sections.setdefault(node, {}).update(values)
        return Scenario(self.path, sections, *self._realism_options)

    def write_parameter_file(self, path, use_sim_time=True, extra_sections=None):
        """Write every node's complete, validated parameters as one ROS 2 parameter file.

        Integers given for doubles are written as doubles, so the nodes accept the file.
        ``extra_sections`` ({node: {name: value}}) adds sections of other nodes (the
        recorder's).
        """
        sections = {}
        for node, values in self.nodes.items():
            sections[node] = dict(values, use_sim_time=use_sim_time)
        sections[graph.SECTION_EXPERIMENT] = dict(self.experiment)
        sections.update(extra_sections or {})
        with open(path, 'w', encoding='utf-8') as stream:
            yaml.safe_dump(to_parameter_file(sections), stream, default_flow_style=None,
                           sort_keys=False)
        return Path(path)


def close_cores(cores):
    """Release what the cores hold (the PyBullet plants' physics clients); None is skipped."""
    for core in cores:
        close = getattr(core, 'close', None)
        if callable(close):
            close()
