"""The test tiers stay what scripts/test.sh --quick promises: graph runs only in the full tier.

A test module that starts node graphs or whole experiments (through run_experiment.sh,
tests/graph_helpers.py or the fault suite) must be marked ``slow`` as a whole; the quick
tier keeps only the tests marked ``smoke`` among them.
"""

from pathlib import Path
import re

ROOT = Path(__file__).resolve().parents[1]
GRAPH_RUNNERS = re.compile(r'run_experiment|graph_helpers|fault_suite')
SLOW = re.compile(r'^pytestmark = (pytest\.mark\.slow|\[pytest\.mark\.slow, .*\])$',
                  re.MULTILINE)
SMOKE = re.compile(r'^@pytest\.mark\.smoke$', re.MULTILINE)


def _code(path):
    """The module's text without its comment lines."""
    return '\n'.join(line for line in path.read_text().splitlines()
                     if not line.lstrip().startswith('#'))


def _test_modules():
    yield from (ROOT / 'tests').rglob('test_*.py')
    yield from (ROOT / 'ros2_ws' / 'src').glob('*/test/test_*.py')


def test_every_module_that_runs_graphs_is_in_the_full_tier_only():
    unmarked = [str(path.relative_to(ROOT)) for path in _test_modules()
                if path.name != 'test_tiers.py' and GRAPH_RUNNERS.search(_code(path))
                and not SLOW.search(_code(path))]
    assert unmarked == [], ('modules that run graphs without pytestmark = pytest.mark.slow: '
                            + ', '.join(unmarked))


def test_the_quick_tier_keeps_one_graph_run():
    smoke = [path for path in _test_modules() if SMOKE.search(path.read_text())]
    assert [path.name for path in smoke] == ['test_graph_multiprocess.py']
