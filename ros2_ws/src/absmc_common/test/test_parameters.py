"""Parameter specs: validation messages, per-joint broadcasting, parameter files."""

import math

import numpy as np
import pytest

from absmc_common.errors import AbsmcError
from absmc_common.parameters import Param, ParameterError, per_joint, read_parameter_file
from absmc_common.parameters import validate

SPECS = [
    Param('gain', 2.0, 'a gain', '1/s', low=0.0, high=10.0),
    Param('count', 3, 'a count', 'samples', low=1),
    Param('enabled', False, 'a switch'),
    Param('mode', 'fast', 'a mode', choices=('fast', 'slow')),
    Param('names', ['a'], 'names'),
    Param('weights', [1.0], 'per-joint weights', 'kg', low=0.0),
    Param('taps', [1], 'integer array', low=0),
    Param('modes', ['fast'], 'per-joint modes', choices=('fast', 'slow')),
]


def refused(values, where=''):
    """The message of the ParameterError that validate raises."""
    with pytest.raises(ParameterError) as caught:
        validate(SPECS, values, where)
    assert isinstance(caught.value, AbsmcError)
    return str(caught.value)


def test_defaults_are_filled_in_and_types_coerced():
    result = validate(SPECS, {'gain': 4, 'count': 5.0, 'weights': [1, 2.5], 'taps': [2.0]})
    assert result == {'gain': 4.0, 'count': 5, 'enabled': False, 'mode': 'fast',
                      'names': ['a'], 'weights': [1.0, 2.5], 'taps': [2], 'modes': ['fast']}
    assert isinstance(result['gain'], float) and isinstance(result['count'], int)


def test_unknown_key_is_named_with_the_valid_ones():
    message = refused({'gian': 1.0}, 'node_a: ')
    assert message.startswith("node_a: unknown parameter 'gian'")
    for name in ('count', 'gain', 'weights'):
        assert name in message


@pytest.mark.parametrize('key, value, expected', [
    ('gain', 'fast', 'gain: expected a double in 1/s, got '),
    ('gain', True, 'gain: expected a double in 1/s, got True'),
    ('count', True, 'count: expected an integer in samples, got True'),
    ('count', 2.5, 'count: expected an integer in samples, got 2.5'),
    ('count', '3', 'count: expected an integer'),
    ('enabled', 1, 'enabled: expected a bool, got 1'),
    ('mode', 3, 'mode: expected a string, got 3'),
    ('weights', 1.0, 'weights: expected a double array in kg, got 1.0'),
    ('weights', [1.0, 'x'], 'weights: expected a double array'),
    ('weights', [1.0, False], 'weights: expected a double array'),
    ('taps', [1, 2.5], 'taps: expected an integer array'),
    ('names', ['a', 2], 'names: expected a string array'),
])
def test_wrong_type_names_key_and_expected_type(key, value, expected):
    assert expected in refused({key: value})


@pytest.mark.parametrize('key, value, expected', [
    ('gain', 10.5, 'gain = 10.5 is out of range [0.0, 10.0] 1/s'),
    ('gain', -1e-9, 'gain = -1e-09 is out of range [0.0, 10.0] 1/s'),
    ('count', 0, 'count = 0 is out of range [1, inf] samples'),
    ('weights', [1.0, -2.0], 'weights = [1.0, -2.0] is out of range [0.0, inf] kg'),
    ('taps', [3, -1], 'taps = [3, -1] is out of range [0, inf]'),
])
def test_out_of_range_names_key_and_range(key, value, expected):
    assert expected in refused({key: value}, 'node_b: ')


def test_bounds_are_inclusive():
    result = validate(SPECS, {'gain': 10.0, 'count': 1, 'weights': [0.0]})
    assert (result['gain'], result['count'], result['weights']) == (10.0, 1, [0.0])


@pytest.mark.parametrize('key, value, bad', [('mode', 'medium', 'medium'),
                                             ('modes', ['slow', 'turbo'], 'turbo')])
def test_not_in_choices_names_key_and_choices(key, value, bad):
    message = refused({key: value})
    assert f"{key}: unknown value '{bad}'; expected one of: fast, slow" in message


@pytest.mark.parametrize('key, value', [('gain', math.nan), ('weights', [1.0, math.nan])])
def test_nan_double_is_refused_by_name(key, value):
    assert f'{key}: NaN is not a valid value' in refused({key: value})


@pytest.mark.parametrize('key, value, expected', [
    ('count', math.nan, 'count: expected an integer in samples, got nan'),
    ('count', math.inf, 'count: expected an integer in samples, got inf'),
    ('taps', [1, math.nan], 'taps: expected an integer array, got [1, nan]'),
])
def test_non_finite_integer_is_a_parameter_error(key, value, expected):
    """NaN or inf for an integer (as YAML .nan/.inf) is refused, not a crash in int()."""
    assert expected in refused({key: value})


def test_per_joint_broadcasts_one_value():
    np.testing.assert_array_equal(per_joint([2.5], 'k', 3), [2.5, 2.5, 2.5])
    np.testing.assert_array_equal(per_joint(4.0, 'k', 2), [4.0, 4.0])


def test_per_joint_keeps_one_value_per_joint_as_a_copy():
    values = np.array([1.0, 2.0, 3.0])
    result = per_joint(values, 'k', 3)
    np.testing.assert_array_equal(result, values)
    result[0] = 9.0
    assert values[0] == 1.0


@pytest.mark.parametrize('values, count', [([1.0, 2.0], 3), ([1.0, 2.0, 3.0], 2), ([], 2)])
def test_per_joint_wrong_length_names_key_and_counts(values, count):
    with pytest.raises(ParameterError) as caught:
        per_joint(values, 'motor.Kt', count)
    assert str(caught.value) == (f'motor.Kt: expected 1 or {count} values (one per joint), '
                                 f'got {len(values)}')


def write(tmp_path, text, name='params.yaml'):
    path = tmp_path / name
    path.write_text(text, encoding='utf-8')
    return path


def test_read_parameter_file_flattens_and_strips_slashes(tmp_path):
    path = write(tmp_path, '/**:\n  ros__parameters:\n    sample_period: 0.001\n'
                           '/arm_sim:\n  ros__parameters:\n    motor: {Kt: [1.0], L: [0.001]}\n'
                           '    duration: 2.0\n')
    assert read_parameter_file(path) == {
        '/**': {'sample_period': 0.001},
        'arm_sim': {'motor.Kt': [1.0], 'motor.L': [0.001], 'duration': 2.0}}


def test_read_parameter_file_missing(tmp_path):
    path = tmp_path / 'nowhere.yaml'
    with pytest.raises(ParameterError, match=f"parameter file '{path}' does not exist"):
        read_parameter_file(path)


@pytest.mark.parametrize('text', ['a: [1, 2\n', 'a: b: c\n', '\tkey: 1\n'])
def test_read_parameter_file_not_yaml(tmp_path, text):
    path = write(tmp_path, text)
    with pytest.raises(ParameterError) as caught:
        read_parameter_file(path)
    message = str(caught.value)
    assert f"'{path}' is not readable YAML" in message
    assert '\n' not in message


@pytest.mark.parametrize('text, expected', [
    ('', 'expected a map of node names, got NoneType'),
    ('- a\n- b\n', 'expected a map of node names, got list'),
    ('42\n', 'expected a map of node names, got int'),
    ('node:\n  gain: 1.0\n', "section 'node' must hold exactly one key, ros__parameters"),
    ('node:\n  ros__parameters: [1, 2]\n', "section 'node' must hold exactly one key"),
    ('node:\n  ros__parameters: {a: 1}\n  extra: 2\n', "section 'node' must hold exactly"),
    ('node: 3\n', "section 'node' must hold exactly one key"),
])
def test_read_parameter_file_wrong_shape(tmp_path, text, expected):
    path = write(tmp_path, text)
    with pytest.raises(ParameterError) as caught:
        read_parameter_file(path)
    assert f"parameter file '{path}'" in str(caught.value)
    assert expected in str(caught.value)
