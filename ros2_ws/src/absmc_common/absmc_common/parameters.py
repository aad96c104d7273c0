"""Parameter specifications shared by the nodes and the offline runner (ROS-free).

Each package lists its parameters once, as :class:`Param` objects. A node declares them with
ROS descriptors (see :mod:`absmc_ros.ros_parameters`); the offline runner validates a
scenario file's node section against the same list. Both then call :func:`validate`, so a
value is accepted or refused, with the same message, whichever way the scenario is run.

Scenario files are ROS 2 parameter files: top-level keys are node names (or ``/**``), each
holding ``ros__parameters``; nested maps become dotted names, as rcl does.
"""

from dataclasses import dataclass
import math
import reprlib

import numpy as np
import yaml

from absmc_common.errors import AbsmcError


class ParameterError(AbsmcError):
    """A parameter is unknown, of the wrong type, out of range or inconsistent."""


_KINDS = ('bool', 'integer', 'double', 'string', 'double_array', 'integer_array',
          'string_array')


@dataclass(frozen=True)
class Param:
    """One parameter: name, default, documentation and admissible values.

    Parameters
    ----------
    name : str
        Dotted parameter name, for example ``'absmc.k1'``.
    default : bool, int, float, str or list
        Default value; its type fixes the parameter's type, unless ``kind`` is given.
    description : str
        What the parameter means.
    unit : str
        SI unit, or ``''`` for dimensionless values.
    low, high : float, optional
        Inclusive range for numbers (element-wise for arrays).
    choices : tuple of str, optional
        Admissible values of a string (element-wise for string arrays).
    kind : str, optional
        One of ``bool, integer, double, string, double_array, integer_array,
        string_array``; needed when the default is an empty list.
    dynamic : bool
        Settable on a running node (``ros2 param set``), checked as at start-up, where the
        node applies it (absmc_ros.ros_parameters.accept_updates); read-only otherwise.
    """

    name: str
    default: object
    description: str
    unit: str = ''
    low: float = None
    high: float = None
    choices: tuple = ()
    kind: str = None
    dynamic: bool = False

    def __post_init__(self):
        if self.kind is None:
            object.__setattr__(self, 'kind', _kind_of(self.default, self.name))
        if self.kind not in _KINDS:
            raise ValueError(f'parameter {self.name}: unknown kind {self.kind!r}')

    @property
    def full_description(self):
        """Return the description with unit and range, as shown by ``ros2 param describe``."""
        text = self.description
        if self.unit:
            text += f' [{self.unit}]'
        if self.low is not None or self.high is not None:
            low = '-inf' if self.low is None else repr(self.low)
            high = 'inf' if self.high is None else repr(self.high)
            text += f', range [{low}, {high}]'
        if self.choices:
            text += ', one of: ' + ', '.join(self.choices)
        return text


def _kind_of(value, name):
    if isinstance(value, bool):
        return 'bool'
    if isinstance(value, int):
        return 'integer'
    if isinstance(value, float):
        return 'double'
    if isinstance(value, str):
        return 'string'
    if isinstance(value, (list, tuple)) and value:
        element = _kind_of(value[0], name)
        if element in ('double', 'integer', 'string'):
            return element + '_array'
    raise ValueError(f'parameter {name}: cannot infer a kind from default {value!r}')


# Values in error messages: a 2000-element array or a long string is shortened with '...'.
_SHORT = reprlib.Repr()
_SHORT.maxlist = _SHORT.maxtuple = _SHORT.maxdict = 8
_SHORT.maxlevel = 3
_SHORT.maxstring = _SHORT.maxother = 80


def short_repr(value):
    """repr() of a value for a one-line message, shortened when long."""
    return _SHORT.repr(value)


def _is_number(value):
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_))


def _is_whole(value):
    # NaN and inf are not whole numbers (and int() of them raises ValueError/OverflowError).
    return math.isfinite(value) and float(value) == int(value)


def _coerce(param, value, where):
    """Return value converted to the parameter's kind, or raise naming what was expected."""
    expected = param.kind.replace('_', ' ')
    bad = ParameterError(
        f'{where}{param.name}: expected {"an" if expected[0] in "ai" else "a"} {expected}'
        f'{" in " + param.unit if param.unit else ""}, got {short_repr(value)}')
    kind = param.kind
    if kind == 'bool':
        if not isinstance(value, (bool, np.bool_)):
            raise bad
        return bool(value)
    if kind == 'integer':
        if not _is_number(value) or not _is_whole(value):
            raise bad
        return int(value)
    if kind == 'double':
        if not _is_number(value):
            raise bad
        return float(value)
    if kind == 'string':
        if not isinstance(value, str):
            raise bad
        return value
    if not isinstance(value, (list, tuple, np.ndarray)):
        raise bad
    if kind == 'string_array':
        if not all(isinstance(item, str) for item in value):
            raise bad
        return [str(item) for item in value]
    if not all(_is_number(item) for item in value):
        raise bad
    if kind == 'integer_array':
        if not all(_is_whole(item) for item in value):
            raise bad
        return [int(item) for item in value]
    return [float(item) for item in value]


def _check_range(param, value, where):
    items = value if isinstance(value, list) else [value]
    for item in items:
        if isinstance(item, str):
            if param.choices and item not in param.choices:
                raise ParameterError(
                    f'{where}{param.name}: unknown value {short_repr(item)}; expected one of: '
                    + ', '.join(param.choices))
            continue
        if isinstance(item, bool):
            continue
        if math.isnan(item):
            raise ParameterError(f'{where}{param.name}: NaN is not a valid value')
        low = -math.inf if param.low is None else param.low
        high = math.inf if param.high is None else param.high
        if not low <= item <= high:
            unit = f' {param.unit}' if param.unit else ''
            raise ParameterError(
                f'{where}{param.name} = {short_repr(value)} is out of range [{low}, {high}]'
                f'{unit}')


def validate(specs, values, where=''):
    """Check values against specs and fill in defaults.

    Parameters
    ----------
    specs : sequence of Param
        The admissible parameters.
    values : dict
        Dotted name -> value, as read from a parameter file or from ROS.
    where : str
        Prefix for error messages, for example ``'absmc_controller: '``.

    Returns
    -------
    dict
        Dotted name -> validated value, one entry per spec.

    Raises
    ------
    ParameterError
        For an unknown name, a wrong type, a value out of range or not among the choices.
    """
    by_name = {param.name: param for param in specs}
    unknown = sorted(set(values) - set(by_name))
    if unknown:
        raise ParameterError(
            f'{where}unknown parameter {short_repr(unknown[0])}; expected one of: '
            + ', '.join(sorted(by_name)))
    result = {}
    for name, param in by_name.items():
        value = _coerce(param, values.get(name, param.default), where)
        _check_range(param, value, where)
        result[name] = value
    return result


def per_joint(values, name, joint_count):
    """Broadcast a per-joint parameter (length 1 or joint_count) to shape (joint_count,).

    Raises
    ------
    ParameterError
        When the length is neither 1 nor joint_count.
    """
    array = np.asarray(values, dtype=float).reshape(-1)
    if array.size == 1:
        return np.full(joint_count, array[0])
    if array.size != joint_count:
        expected = '1 value' if joint_count == 1 else f'1 or {joint_count} values'
        raise ParameterError(
            f'{name}: expected {expected} (one per joint), got {array.size}')
    return array.copy()


def flatten(mapping, prefix=''):
    """Flatten nested maps into dotted names, as rcl reads nested ``ros__parameters``."""
    flat = {}
    for key, value in mapping.items():
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            flat.update(flatten(value, name + '.'))
        else:
            flat[name] = value
    return flat


def read_parameter_file(path):
    """Read a ROS 2 parameter file into ``{node_name: {dotted_name: value}}``.

    The wildcard section ``/**`` is kept under that key; leading slashes of node names are
    dropped.

    Raises
    ------
    ParameterError
        When the file is missing, is not YAML, or is not shaped as a parameter file.
    """
    try:
        with open(path, encoding='utf-8') as stream:
            document = yaml.safe_load(stream)
    except FileNotFoundError:
        raise ParameterError(f'parameter file {str(path)!r} does not exist') from None
    except (OSError, yaml.YAMLError) as error:
        reason = str(error).splitlines()[0]
        raise ParameterError(f'parameter file {str(path)!r} is not readable YAML: {reason}') \
            from None
    if not isinstance(document, dict):
        raise ParameterError(
            f'parameter file {str(path)!r}: expected a map of node names, got '
            f'{type(document).__name__}')
    sections = {}
    for node, body in document.items():
        if not isinstance(body, dict) or set(body) != {'ros__parameters'} \
                or not isinstance(body['ros__parameters'], dict):
            raise ParameterError(
                f'parameter file {str(path)!r}: section {short_repr(node)} must hold exactly '
                'one key, ros__parameters, mapping parameter names to values')
        name = node if node == '/**' else str(node).lstrip('/')
        sections[name] = flatten(body['ros__parameters'])
    return sections


def to_parameter_file(sections):
    """Return ``{node: {dotted: value}}`` as a nested ROS 2 parameter-file mapping."""
    document = {}
    for node, values in sections.items():
        document[node] = {'ros__parameters': dict(sorted(values.items()))}
    return document
