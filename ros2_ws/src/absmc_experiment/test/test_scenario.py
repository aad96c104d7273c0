"""Scenario loading: by name and path, refusals naming the bad section or key."""

import shutil

import pytest
import yaml

from absmc_experiment.errors import ExperimentError
from absmc_experiment.scenario import builtin_scenarios, find_scenario, Scenario


def paper_sim_document():
    with open(find_scenario('paper_sim'), encoding='utf-8') as stream:
        return yaml.safe_load(stream)


def write_scenario(tmp_path, edit=None, name='case'):
    """paper_sim with ``edit(document)`` applied, written to tmp_path/<name>.yaml."""
    document = paper_sim_document()
    if edit is not None:
        edit(document)
    path = tmp_path / f'{name}.yaml'
    with open(path, 'w', encoding='utf-8') as stream:
        yaml.safe_dump(document, stream)
    return path


def section(document, node):
    return document[node]['ros__parameters']


def refused(tmp_path, edit):
    path = write_scenario(tmp_path, edit)
    with pytest.raises(ExperimentError) as caught:
        Scenario.load(str(path))
    message = str(caught.value)
    assert str(path) in message                      # says which file
    assert '\n' not in message
    return message


def test_load_builtin_by_name():
    scenario = Scenario.load('paper_sim')
    assert 'paper_sim' in builtin_scenarios()
    assert scenario.name == 'paper_sim'
    assert scenario.joint_names == ['joint_1']
    assert scenario.sample_period == 0.001 and scenario.period_ns == 1_000_000
    assert scenario.duration == 20.0
    assert scenario.controller_type == 'absmc'
    assert scenario.experiment['evaluation_start'] == 5.0
    assert set(scenario.nodes) == {'arm_sim', 'ndo_observer', 'trajectory_gen',
                                   'absmc_controller'}
    # Shared parameters reach every node; each node's own values are validated.
    for values in scenario.nodes.values():
        assert values['sample_period'] == 0.001
    assert scenario.nodes['arm_sim']['disturbances'] == [
        'joint_1 d3 sine amplitude=4.0 omega=1.0']
    assert scenario.nodes['absmc_controller']['absmc.k3'] == [150.0]


def test_load_by_path_takes_the_file_stem_as_name(tmp_path):
    path = tmp_path / 'my_case.yaml'
    shutil.copy(find_scenario('paper_sim'), path)
    scenario = Scenario.load(str(path))
    assert scenario.name == 'my_case'
    assert scenario.path == path
    assert scenario.nodes == Scenario.load('paper_sim').nodes


def test_unknown_scenario_name_lists_the_builtins():
    with pytest.raises(ExperimentError) as caught:
        Scenario.load('paper_simm')
    assert "unknown scenario 'paper_simm'" in str(caught.value)
    assert 'paper_sim' in str(caught.value).split('one of:')[1]


def test_missing_file_is_named(tmp_path):
    path = tmp_path / 'absent.yaml'
    with pytest.raises(ExperimentError, match=f"scenario file '{path}' does not exist"):
        Scenario.load(str(path))


def test_unknown_section_is_named(tmp_path):
    def edit(document):
        document['absmc_controler'] = {'ros__parameters': {'absmc': {'k1': [1.0]}}}
    message = refused(tmp_path, edit)
    assert "unknown section 'absmc_controler'" in message
    assert 'absmc_controller' in message.split('one of:')[1]


@pytest.mark.parametrize('node, key', [('absmc_controller', 'absmc.k4'),
                                       ('arm_sim', 'substep'),
                                       ('experiment', 'evaluation_stop')])
def test_unknown_key_is_named_with_its_section(tmp_path, node, key):
    def edit(document):
        section(document, node)[key] = 1.0
    message = refused(tmp_path, edit)
    assert f"{node}: unknown parameter '{key}'" in message


@pytest.mark.parametrize('node, group, key, expected', [
    ('absmc_controller', 'absmc', 'k1', 'absmc_controller: absmc.k1 = [-50.0] is out of range'),
    ('absmc_controller', 'smc_sign', 'delta3', 'smc_sign.delta3 = [-50.0] is out of range'),
    ('ndo_observer', None, 'gain_d3', 'ndo_observer: gain_d3 = [-50.0] is out of range'),
])
def test_negative_gain_is_named(tmp_path, node, group, key, expected):
    def edit(document):
        values = section(document, node)
        (values[group] if group else values)[key] = [-50.0]
    assert expected in refused(tmp_path, edit)


def test_bad_shared_value_is_named(tmp_path):
    def edit(document):
        section(document, '/**')['sample_period'] = -0.001
    assert '/**: sample_period = -0.001 is out of range' in refused(tmp_path, edit)


def test_non_yaml_scenario_is_an_experiment_error(tmp_path):
    path = tmp_path / 'broken.yaml'
    path.write_text('arm_sim: [1, 2\n', encoding='utf-8')
    with pytest.raises(ExperimentError, match='is not readable YAML'):
        Scenario.load(str(path))


def test_with_overrides_validates_again():
    scenario = Scenario.load('paper_sim')
    changed = scenario.with_overrides({'absmc_controller': {'absmc.k1': [20.0]}})
    assert changed.nodes['absmc_controller']['absmc.k1'] == [20.0]
    assert scenario.nodes['absmc_controller']['absmc.k1'] == [50.0]
    with pytest.raises(ExperimentError, match='absmc.k1'):
        scenario.with_overrides({'absmc_controller': {'absmc.k1': [-1.0]}})


def test_written_parameter_file_loads_back(tmp_path):
    scenario = Scenario.load('paper_sim')
    path = scenario.write_parameter_file(tmp_path / 'full.yaml')
    assert Scenario.load(str(path)).nodes == scenario.nodes
