"""Scenario files: find them by name or path, validate every section (ROS-free).

A scenario is a ROS 2 parameter file keyed by node name (``arm_sim``, ``ndo_observer``,
``trajectory_gen``, ``absmc_controller``, plus ``/**`` for the shared parameters), with one
extra section, ``experiment``, read by the runners and the analysis. The nodes read their
own section when started with ``--ros-args --params-file``; the offline runner reads them
all, through the same parameter lists, so both refuse the same mistakes.
"""

from pathlib import Path

import yaml

from absmc_bringup.errors import BringupError
from absmc_common import graph
from absmc_common.parameters import Param, ParameterError, read_parameter_file
from absmc_common.parameters import to_parameter_file, validate
from absmc_common.timing import period_to_ns
import absmc_controller.controllers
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


def scenario_directories():
    """Directories holding the built-in scenarios: the installed share, then the source."""
    directories = []
    try:
        from ament_index_python.packages import get_package_share_directory
        directories.append(Path(get_package_share_directory('absmc_bringup')) / 'scenarios')
    except (ImportError, LookupError, ValueError, OSError):
        pass
    directories.append(Path(__file__).resolve().parents[1] / 'scenarios')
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
    BringupError
        When neither a file nor a built-in scenario has that name.
    """
    path = Path(name_or_path)
    if path.suffix in ('.yaml', '.yml') or path.parent != Path('.'):
        if not path.is_file():
            raise BringupError(f'scenario file {str(path)!r} does not exist')
        return path
    for directory in scenario_directories():
        candidate = directory / f'{name_or_path}.yaml'
        if candidate.is_file():
            return candidate
    raise BringupError(f'unknown scenario {name_or_path!r}; expected a file path or one of: '
                       + ', '.join(builtin_scenarios()))


class Scenario:
    """A validated scenario.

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
    """

    def __init__(self, path, sections):
        self.path = Path(path)
        self.name = self.path.stem
        where = f'{self.path}: '
        known = set(NODE_PARAMETERS) | {'/**', graph.SECTION_EXPERIMENT}
        unknown = sorted(set(sections) - known)
        if unknown:
            raise BringupError(f'{where}unknown section {unknown[0]!r}; expected one of: '
                               + ', '.join(sorted(known)))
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
            raise BringupError(str(error)) from None
        self._sections = sections

    @classmethod
    def load(cls, name_or_path):
        """Find, read and validate a scenario (see :func:`find_scenario`)."""
        path = find_scenario(name_or_path)
        try:
            sections = read_parameter_file(path)
        except ParameterError as error:
            raise BringupError(str(error)) from None
        return cls(path, sections)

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
    def controller_type(self):
        """The controller the scenario selects."""
        return self.nodes[graph.NODE_CONTROLLER]['controller_type']

    def with_overrides(self, overrides):
        """A new scenario with ``{node: {name: value}}`` overrides, validated again."""
        sections = {node: dict(values) for node, values in self._sections.items()}
        for node, values in overrides.items():
            sections.setdefault(node, {}).update(values)
        return Scenario(self.path, sections)

    def write_parameter_file(self, path, use_sim_time=True):
        """Write every node's complete, validated parameters as one ROS 2 parameter file.

        Integers given for doubles are written as doubles, so the nodes accept the file.
        """
        sections = {}
        for node, values in self.nodes.items():
            sections[node] = dict(values, use_sim_time=use_sim_time)
        sections[graph.SECTION_EXPERIMENT] = dict(self.experiment)
        with open(path, 'w', encoding='utf-8') as stream:
            yaml.safe_dump(to_parameter_file(sections), stream, default_flow_style=None,
                           sort_keys=False)
        return Path(path)
