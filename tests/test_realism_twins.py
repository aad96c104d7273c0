"""The realistic twins of paper_sim and the three experiments: their originals' tasks.

A change to an original that its twin misses fails here.
"""

import pytest

from absmc_common.parameters import read_parameter_file
from absmc_experiment.scenario import find_scenario, Scenario

TWINS = ('paper_sim', 'exp1_circle', 'exp2_disturbance', 'exp3_box')
# Sections a twin takes from its original unchanged (the observer's and the controller's
# gains may be retuned for the realistic plant, their nominal models not).
SAME_SECTIONS = ('/**', 'arm_sim', 'trajectory_gen')


@pytest.mark.parametrize('base', TWINS)
def test_a_twin_is_its_original_on_the_realistic_plant(base):
    original = read_parameter_file(find_scenario(base))
    twin = read_parameter_file(find_scenario(f'{base}_realistic'))
    assert twin['realism'] == {'profile': 'realistic', 'seed': 0}
    assert 'realism' not in original
    assert set(twin) == set(original) | {'realism'}
    for section in SAME_SECTIONS:
        assert twin[section] == original[section], section
    experiment = dict(twin['experiment'])
    assert experiment.pop('description') == \
        original['experiment']['description'] + ', realistic plant'
    assert experiment == {k: v for k, v in original['experiment'].items()
                          if k != 'description'}
    for section in ('ndo_observer', 'absmc_controller'):
        models = {k: v for k, v in twin[section].items() if k.startswith('model.')}
        assert models == {k: v for k, v in original[section].items()
                          if k.startswith('model.')}, section
        assert models, section


@pytest.mark.parametrize('base', TWINS)
def test_a_twin_equals_its_original_with_the_realistic_profile(base):
    twin = Scenario.load(f'{base}_realistic')
    applied = Scenario.load(base, realism='realistic')
    assert twin.name == f'{base}_realistic'
    assert twin.realism.profile == 'realistic' and not twin.realism.ideal
    assert twin.nodes['arm_sim'] == applied.nodes['arm_sim']
    assert twin.realism.document() == applied.realism.document()
    # the realistic plant differs from the ideal one in every group of elements
    ideal = Scenario.load(base).nodes['arm_sim']
    for group in ('friction.', 'drive.', 'sensor.', 'motor.'):
        assert any(twin.nodes['arm_sim'][k] != ideal[k] for k in ideal
                   if k.startswith(group)), group
