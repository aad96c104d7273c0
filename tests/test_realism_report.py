"""Reports and comparisons of short paper_sim_realistic runs of the offline runner draw the
realistic plant's figures (absmc_analysis.plots_realism); those of ideal paper_sim runs do
not."""

import pytest
import yaml

from absmc_analysis import compare, report
from absmc_bringup import offline
from absmc_experiment.scenario import find_scenario, Scenario

# Whole experiments offline: the full tier only (the quick tier stays under 3 minutes).
pytestmark = pytest.mark.slow

PNG_MAGIC = b'\x89PNG\r\n\x1a\n'
REALISM_FIGURES = ('measured_vs_true.png', 'measurement_error.png', 'effort_spectrum.png',
                   'stick_slip.png')
COMPARE_FIGURES = ('overlay_stick_slip.png', 'overlay_spectrum.png')


# --- report and compare of offline runs ----------------------------------------------------
def short_scenario(directory, name):
    """A built-in scenario shortened to 3 s (one reference reversal at pi/2), window >= 1 s."""
    with open(find_scenario(name), encoding='utf-8') as stream:
        document = yaml.safe_load(stream)
    document['arm_sim']['ros__parameters']['duration'] = 3.0
    document['experiment']['ros__parameters']['evaluation_start'] = 1.0
    path = directory / f'{name}_short.yaml'
    with open(path, 'w', encoding='utf-8') as stream:
        yaml.safe_dump(document, stream)
    return path


@pytest.fixture(scope='module')
def short_runs(tmp_path_factory):
    """Results directories {(scenario, controller): path} of the offline runner."""
    base = tmp_path_factory.mktemp('realism_runs')
    runs = {}
    for name in ('paper_sim_realistic', 'paper_sim'):
        scenario = Scenario.load(short_scenario(base, name))
        for controller in ('absmc', 'pid_rc'):
            out = base / f'{name}_{controller}'
            offline.write_results(offline.run(scenario, controller), scenario, out)
            runs[name, controller] = out
    return runs


def assert_png(path):
    assert path.is_file(), f'{path} was not written'
    assert path.read_bytes()[:8] == PNG_MAGIC


def test_report_of_a_realistic_run_has_the_realism_figures(short_runs, tmp_path):
    document, run, out, _ = report.report(short_runs['paper_sim_realistic', 'absmc'],
                                          tmp_path / 'real', jobs=1)
    assert document['realism']['profile'] == 'realistic'
    markdown = (out / 'report.md').read_text(encoding='utf-8')
    for name in REALISM_FIGURES:
        assert_png(out / name)
        assert f']({name})' in markdown
    assert '## Realistic plant' in markdown
    assert 'u power above 50 Hz' in markdown
    row = next(line for line in markdown.splitlines()
               if line.startswith('| joint_1 |') and ' Hz | ' in line)
    assert '1.571' in row            # the reversal of yd = sin t at pi/2


def test_report_of_an_ideal_run_has_none(short_runs, tmp_path):
    _, _, out, _ = report.report(short_runs['paper_sim', 'absmc'], tmp_path / 'ideal', jobs=1)
    assert (out / 'tracking.png').is_file()
    for name in REALISM_FIGURES:
        assert not (out / name).exists()
    assert 'Realistic plant' not in (out / 'report.md').read_text(encoding='utf-8')


def test_compare_overlays_realistic_runs_only(short_runs, tmp_path):
    _, out, figures = compare.compare(
        [short_runs['paper_sim_realistic', c] for c in ('pid_rc', 'absmc')], tmp_path / 'r')
    for name in COMPARE_FIGURES:
        assert_png(out / name)
        assert name in [filename for _, filename in figures]
    _, out, figures = compare.compare(
        [short_runs['paper_sim', c] for c in ('pid_rc', 'absmc')], tmp_path / 'i')
    for name in COMPARE_FIGURES:
        assert not (out / name).exists()
