"""Fuzzing scenario YAML (issue 13): documents of the right shape with wrong values.

Hypothesis starts from a built-in scenario (paper_sim: the analytic plant; joint_sine: the
dual-arm PyBullet plant with a joint-space trajectory, cheap to build) and changes one to
three things: a parameter set to a value of the wrong type, NaN, inf, a negative number, a
huge or empty array or an array of the wrong length; an unknown key; a malformed
disturbance term; a section removed or emptied; odd joint names. Most values have the
parameter's own type, so that many pass the parameter checks and reach the core build.
Each document goes through what the runners do before anything runs (:meth:`Scenario.load`,
then :meth:`Scenario.check_cores`, which builds every core as the nodes do): the result must
be a valid scenario or an ExperimentError with a one-line message; never a traceback of another
exception type.
"""

import math
from pathlib import Path
import tempfile

from hypothesis import event, given, HealthCheck, settings, strategies as st
import pytest
import yaml

from absmc_common import graph
from absmc_experiment.errors import ExperimentError
from absmc_experiment.scenario import find_scenario, NODE_PARAMETERS, Scenario
from arm_sim.disturbances import CHANNELS, TERMS

SECTIONS = ('/**',) + tuple(NODE_PARAMETERS) + (graph.SECTION_EXPERIMENT,)
SPECS = {
    '/**': graph.COMMON_PARAMETERS,
    graph.SECTION_EXPERIMENT: graph.EXPERIMENT_PARAMETERS,
    **{node: graph.COMMON_PARAMETERS + list(specs) for node, specs in NODE_PARAMETERS.items()},
}
BASES = {name: yaml.safe_load(Path(find_scenario(name)).read_text(encoding='utf-8'))
         for name in ('paper_sim', 'joint_sine')}
FUZZ = settings(database=None, derandomize=True, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

numbers = st.one_of(
    st.sampled_from([0, -1, 1, 2, 0.0, -0.0, -1.0, 1e-300, 1e300, -1e300, 2**63, -2**63,
                     math.nan, math.inf, -math.inf]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-2**70, max_value=2**70))
scalars = st.one_of(numbers, st.booleans(), st.none(), st.text(max_size=12),
                    st.sampled_from(['1.0', 'nan', 'inf', '', 'absmc', 'lockstep']))
arrays = st.one_of(
    st.lists(numbers, max_size=16),
    st.lists(scalars, max_size=6),
    st.lists(st.lists(numbers, max_size=3), max_size=3),
    st.builds(lambda value, size: [value] * size, numbers,
              st.sampled_from([0, 2, 3, 13, 15, 2000])))
values = st.one_of(scalars, arrays, st.dictionaries(st.text(max_size=6), scalars, max_size=3))
# Values of the right type, often in range: they pass validation and reach the core build.
plausible = st.one_of(st.sampled_from([0.0, 1e-9, 0.001, 0.5, 1.0, 2.0, 1e6]),
                      st.floats(min_value=-10.0, max_value=1e4))
typed_arrays = st.one_of(
    st.lists(plausible, max_size=3),
    st.builds(lambda value, size: [value] * size, plausible, st.sampled_from([1, 2, 14, 15])),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=1, max_size=2))


def typed(param):
    """Values of the parameter's own type."""
    if param.kind == 'double':
        return st.one_of(plausible, st.floats(allow_nan=True, allow_infinity=True))
    if param.kind == 'integer':
        return st.one_of(st.integers(min_value=-2, max_value=200),
                         st.integers(min_value=-2**64, max_value=2**64))
    if param.kind == 'bool':
        return st.booleans()
    if param.kind == 'string':
        return st.one_of(st.sampled_from(param.choices or ('',)), st.text(max_size=8))
    if param.kind == 'string_array':
        return st.lists(st.text(max_size=8), max_size=3)
    return typed_arrays


words = st.one_of(
    st.sampled_from(['joint_1', 'joint_2', 'left_joint_1', 'right_joint_7', '']),
    st.sampled_from(CHANNELS + ('d1', 'force')),
    st.sampled_from(tuple(TERMS) + ('sinus', 'pulse')),
    st.builds(lambda key, value: f'{key}={value}',
              st.sampled_from(['value', 'amplitude', 'omega', 'phase', 'offset', 'start',
                               'end', 'slope', 'omega_start', 'omega_end', 'duration', 'x',
                               '']),
              st.one_of(numbers.map(repr), st.sampled_from(['', 'nan', 'inf', '-inf', 'abc',
                                                            '1e999', '=', '1,0'])),
              ),
    st.text(max_size=8))
disturbance = st.one_of(
    st.lists(words, max_size=8).map(' '.join),
    st.builds(lambda joint, channel, term, keys: ' '.join([joint, channel, term] + keys),
              st.sampled_from(['joint_1', 'left_joint_1', 'joint_9']),
              st.sampled_from(CHANNELS), st.sampled_from(tuple(TERMS)),
              st.lists(words, max_size=6)))
joint_names = st.one_of(
    st.just([]),
    st.lists(st.sampled_from(['joint_1', 'joint_2', 'left_joint_1', '', ' ', 'a b', 'j\n']),
             max_size=4),
    st.lists(st.text(max_size=6), max_size=4),
    st.builds(lambda size: [f'j{index}' for index in range(size)],
              st.sampled_from([2, 14, 300])))


def nested(body, name):
    """The map that holds the dotted name's last part, and that part."""
    *groups, key = name.split('.')
    for group in groups:
        if not isinstance(body.get(group), dict):
            body[group] = {}
        body = body[group]
    return body, key


@st.composite
def edits(draw):
    """One change to a document (applied in place)."""
    section = draw(st.sampled_from(SECTIONS))
    kind = draw(st.sampled_from(['typed'] * 6 + ['value'] * 2 + [
        'unknown_key', 'disturbances', 'disturbances', 'joint_names', 'run_length',
        'drop_section', 'empty_section', 'section_shape', 'unknown_section']))
    if kind in ('typed', 'value'):
        param = draw(st.sampled_from(SPECS[section]))
        return ('value', section, param.name, draw(typed(param) if kind == 'typed' else values))
    if kind == 'unknown_key':
        return ('value', section, draw(st.sampled_from(['k9', 'absmc.k4', 'motor.Q', 'a.b.c'])),
                draw(values))
    if kind == 'disturbances':
        return ('value', graph.NODE_ARM_SIM, 'disturbances',
                draw(st.lists(disturbance, min_size=1, max_size=3)))
    if kind == 'joint_names':
        return ('value', draw(st.sampled_from(['/**', graph.NODE_CONTROLLER])), 'joint_names',
                draw(joint_names))
    if kind == 'run_length':
        name = draw(st.sampled_from(['duration', 'sample_period', 'substeps',
                                     'evaluation_start', 'command_timeout']))
        where = {'sample_period': '/**', 'evaluation_start': graph.SECTION_EXPERIMENT}
        return ('value', where.get(name, graph.NODE_ARM_SIM), name, draw(numbers))
    return (kind, section, None, None)


def apply(document, edit):
    kind, section, name, value = edit
    if kind == 'drop_section':
        document.pop(section, None)
    elif kind == 'empty_section':
        document[section] = {'ros__parameters': {}}
    elif kind == 'section_shape':
        document[section] = {'ros__parameters': [1, 2]}
    elif kind == 'unknown_section':
        document['absmc_controler'] = {'ros__parameters': {}}
    else:
        if not isinstance(document.get(section, {}).get('ros__parameters'), dict):
            document[section] = {'ros__parameters': {}}     # reshaped by an earlier change
        target, key = nested(document[section]['ros__parameters'], name)
        target[key] = value


def check(document, record=lambda outcome: None):
    """Load and build as the runners do: a valid scenario, or one ExperimentError line."""
    with tempfile.TemporaryDirectory() as directory:
        path = Path(directory) / 'fuzz.yaml'
        path.write_text(yaml.safe_dump(document), encoding='utf-8')
        stage = 'validation'
        try:
            scenario = Scenario.load(str(path))
            stage = 'core build'
            scenario.check_cores()
        except ExperimentError as error:
            message = str(error)
            assert message and '\n' not in message and '\r' not in message, repr(message)
            assert len(message) < 4000, f'a {len(message)}-character error line'
            record(f'refused by the {stage}')
            return None
        # A valid scenario is written as a parameter file the nodes and the runners accept.
        written = scenario.write_parameter_file(Path(directory) / 'params.yaml')
        assert Scenario.load(str(written)).nodes == scenario.nodes
        record('valid')
        return scenario


def mutated(base):
    return st.lists(edits(), min_size=1, max_size=3).map(
        lambda changes: _mutate(BASES[base], changes))


def _mutate(base, changes):
    document = yaml.safe_load(yaml.safe_dump(base))    # a deep copy
    for change in changes:
        apply(document, change)
    return document


@pytest.mark.slow  # quick tier: under 3 minutes (pytest.ini)
@settings(FUZZ, max_examples=200)
@given(mutated('paper_sim'))
def test_fuzzed_analytic_scenarios_are_valid_or_one_line_errors(document):
    check(document, event)


@pytest.mark.slow  # quick tier: under 3 minutes (pytest.ini)
@settings(FUZZ, max_examples=40)
@given(mutated('joint_sine'))
def test_fuzzed_dual_arm_scenarios_are_valid_or_one_line_errors(document):
    check(document, event)


def test_the_fuzz_reaches_both_outcomes():
    # Not vacuous: the built-ins are valid, and the five faults of defect 8 are refused.
    assert check(BASES['paper_sim']) is not None
    assert check(BASES['joint_sine']) is not None
    document = _mutate(BASES['paper_sim'], [('value', 'arm_sim', 'disturbances',
                                             ['joint_1 d3 sinus amplitude=1'])])
    assert check(document) is None
