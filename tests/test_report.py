"""The report (metrics.json, figures, report.md), the observer re-evaluation, and their
one-line errors; on a short paper_sim run of the offline runner, its trace and a bag
written from it the way the graph publishes the run. Here, not in absmc_analysis's test/:
the runs come from absmc_bringup, which depends on absmc_analysis."""

import importlib.util
import json
from pathlib import Path
import struct
import subprocess
import sys

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores
import yaml

from absmc_analysis import plots, reevaluate, report, report_figures
from absmc_analysis.runs import load_run
from absmc_bringup import offline
from absmc_experiment.metrics import compute_metrics, Trace
from absmc_experiment.scenario import find_scenario, Scenario

ROOT = Path(__file__).resolve().parents[1]


def _synthetic_bags():
    """absmc_analysis's synthetic-bag helpers (its test folder), loaded from their file."""
    spec = importlib.util.spec_from_file_location(
        'absmc_analysis_synthetic_bags',
        ROOT / 'ros2_ws' / 'src' / 'absmc_analysis' / 'test' / 'synthetic_bags.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


TOPICS = _synthetic_bags().TOPICS
PNG_MAGIC = b'\x89PNG\r\n\x1a\n'
EVALUATION_START = 1.0
STORE = get_typestore(Stores.ROS2_JAZZY)


# --- fixtures ------------------------------------------------------------------------------
def short_scenario(directory):
    """paper_sim shortened to 2.5 s, metrics over t >= 1 s."""
    with open(find_scenario('paper_sim'), encoding='utf-8') as stream:
        document = yaml.safe_load(stream)
    document['arm_sim']['ros__parameters']['duration'] = 2.5
    document['experiment']['ros__parameters']['evaluation_start'] = EVALUATION_START
    path = directory / 'paper_short.yaml'
    with open(path, 'w', encoding='utf-8') as stream:
        yaml.safe_dump(document, stream)
    return path


@pytest.fixture(scope='module')
def runs(tmp_path_factory):
    """{'scenario': path, 'absmc': results dir} from the offline runner."""
    base = tmp_path_factory.mktemp('runs')
    scenario_path = short_scenario(base)
    scenario = Scenario.load(scenario_path)
    result = {'scenario': scenario_path}
    trace = offline.run(scenario, 'absmc')
    offline.write_results(trace, scenario, base / 'absmc')
    result['absmc'] = base / 'absmc'
    return result


def _array_message(values, dims):
    types = STORE.types
    stride = int(np.prod([size for _, size in dims]))
    dim_messages = []
    for label, size in dims:
        dim_messages.append(types['std_msgs/msg/MultiArrayDimension'](
            label=label, size=size, stride=stride))
        stride //= max(size, 1)
    message = types['std_msgs/msg/Float64MultiArray'](
        layout=types['std_msgs/msg/MultiArrayLayout'](dim=dim_messages, data_offset=0),
        data=np.ascontiguousarray(values, float).ravel())
    return bytes(STORE.serialize_cdr(message, 'std_msgs/msg/Float64MultiArray'))


def write_run_bag(trace, path, skip_topics=(), samples=None):
    """A rosbag2 bag (version 9, MCAP) of a trace as the graph publishes it per sample.

    /motor_states holds the current and the voltage applied over the previous sample (the
    previous command, 0 V at sample 0), as arm_sim publishes it.
    """
    types = STORE.types
    k_total = trace.time.size if samples is None else samples
    n = len(trace.joint_names)
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    connections = {topic: writer.add_connection(topic, msgtype, typestore=STORE)
                   for topic, msgtype in TOPICS.items() if topic not in skip_topics}
    applied = np.zeros_like(trace.command)
    applied[1:] = trace.command[:-1]
    labels = ','.join(trace.diagnostic_labels)
    for k in range(k_total):
        t_ns = int(round(trace.time[k] * 1e9))
        sec, nanosec = divmod(t_ns, 1_000_000_000)
        stamp = types['builtin_interfaces/msg/Time'](sec=sec, nanosec=nanosec)
        messages = {
            '/clock': bytes(STORE.serialize_cdr(types['rosgraph_msgs/msg/Clock'](clock=stamp),
                                                'rosgraph_msgs/msg/Clock')),
            '/joint_states': bytes(STORE.serialize_cdr(types['sensor_msgs/msg/JointState'](
                header=types['std_msgs/msg/Header'](stamp=stamp, frame_id=''),
                name=list(trace.joint_names), position=trace.position[k].copy(),
                velocity=trace.velocity[k].copy(), effort=trace.current[k].copy()),
                'sensor_msgs/msg/JointState')),
            '/motor_states': _array_message(np.vstack((trace.current[k], applied[k])),
                                            [('quantity', 2), ('joint', n)]),
            '/disturbances/true': _array_message(trace.true_disturbance[k],
                                                 [('channel', 2), ('joint', n)]),
            '/disturbances/estimate': _array_message(
                trace.estimated_disturbance[k] if trace.estimated_disturbance is not None
                else np.zeros((2, n)), [('channel', 2), ('joint', n)]),
            '/reference': _array_message(trace.reference[k], [('derivative', 4), ('joint', n)]),
            '/motor_voltage_controller/commands': _array_message(trace.command[k],
                                                                 [('joint', n)]),
            '/motor_voltage_controller/diagnostics': _array_message(
                trace.diagnostics[k], [(labels, len(trace.diagnostic_labels)), ('joint', n)]),
        }
        for topic, connection in connections.items():
            writer.write(connection, t_ns, messages[topic])
    writer.close()
    return path


@pytest.fixture(scope='module')
def run_bag(runs, tmp_path_factory):
    trace = Trace.load(runs['absmc'] / 'trace.npz')
    return write_run_bag(trace, tmp_path_factory.mktemp('bags') / 'absmc_bag')


def run_cli(capsys, *argv):
    code = report.main([str(a) for a in argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def assert_png(path, min_bytes=8000):
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC, path
    assert len(data) > min_bytes, (path, len(data))
    width, height = struct.unpack('>II', data[16:24])
    assert width >= 400 and height >= 250, (path, width, height)


# --- the report ----------------------------------------------------------------------------
def test_report_of_a_trace_equals_compute_metrics(runs, capsys, tmp_path):
    out = tmp_path / 'report'
    code, stdout, err = run_cli(capsys, runs['absmc'] / 'trace.npz', '--out', out,
                                '--evaluation-start', EVALUATION_START, '--jobs', 1)
    assert code == 0, err
    assert 'timing: read' in stdout and 'total' in stdout
    with open(out / 'metrics.json', encoding='utf-8') as stream:
        document = json.load(stream)
    trace = Trace.load(runs['absmc'] / 'trace.npz')
    expected = compute_metrics(trace, EVALUATION_START)
    assert document['per_joint'] == expected['per_joint']
    assert document['window'] == expected['window']
    # The offline runner's metrics.json, key for key and value for value (the plant status
    # comes from it: a saved trace has none).
    with open(runs['absmc'] / 'metrics.json', encoding='utf-8') as stream:
        reference = json.load(stream)
    assert set(document) == set(reference)
    assert {k: v for k, v in document.items() if k not in ('source', 'scenario')} == \
        {k: v for k, v in reference.items() if k not in ('source', 'scenario')}
    assert document['source'] == 'trace'
    assert document['controller'] == 'absmc'
    markdown = (out / 'report.md').read_text(encoding='utf-8')
    names = ['tracking.png', 'tracking_error.png', 'command.png', 'disturbance_d2.png',
             'disturbance_d3.png', 'diagnostic_s1.png', 'diagnostic_s2.png',
             'diagnostic_s3.png', 'diagnostic_delta3.png']
    for name in names:
        assert_png(out / name)
        assert f']({name})' in markdown
    assert 'joint_1' in markdown and 'TV(u)/s (V/s)' in markdown


def test_report_of_a_results_directory_takes_its_window(runs, capsys, tmp_path):
    out = tmp_path / 'report'
    code, _, err = run_cli(capsys, runs['absmc'], '--out', out)
    assert code == 0, err
    with open(runs['absmc'] / 'metrics.json', encoding='utf-8') as stream:
        recorded = json.load(stream)
    with open(out / 'metrics.json', encoding='utf-8') as stream:
        document = json.load(stream)
    assert document['per_joint'] == recorded['per_joint']
    assert document['scenario'] == recorded['scenario']


def test_report_in_parallel_writes_the_same_figures(runs, tmp_path):
    # In a process of its own: this one may hold the ROS middleware's threads (other tests
    # spin nodes), and then report renders in-process instead of forking workers.
    serial = report.report(runs['absmc'], tmp_path / 'serial', jobs=1)
    result = subprocess.run([sys.executable, '-m', 'absmc_analysis.report', str(runs['absmc']),
                             '--out', str(tmp_path / 'parallel'), '--jobs', '2'],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    with open(tmp_path / 'parallel' / 'metrics.json', encoding='utf-8') as stream:
        assert json.load(stream) == serial[0]
    names = sorted(p.name for p in (tmp_path / 'serial').glob('*.png'))
    assert names == sorted(p.name for p in (tmp_path / 'parallel').glob('*.png'))
    for name in names:
        assert_png(tmp_path / 'parallel' / name)


def test_no_fork_once_the_middleware_is_loaded(monkeypatch):
    monkeypatch.setitem(sys.modules, 'rclpy', object())
    assert not report_figures.fork_is_safe()


def test_report_of_a_bag_equals_the_trace(runs, run_bag, capsys, tmp_path):
    out = tmp_path / 'report'
    code, stdout, err = run_cli(capsys, run_bag, '--out', out, '--scenario',
                                runs['scenario'], '--controller', 'absmc')
    assert code == 0, err
    assert stdout.startswith('report: bag ')
    with open(out / 'metrics.json', encoding='utf-8') as stream:
        document = json.load(stream)
    trace = Trace.load(runs['absmc'] / 'trace.npz')
    expected = compute_metrics(trace, EVALUATION_START)
    assert document['source'] == 'bag'
    assert document['scenario'] == 'paper_short'
    assert document['window'] == expected['window']
    for joint, metrics in expected['per_joint'].items():
        for key, value in metrics.items():
            got = document['per_joint'][joint][key]
            if value is None:
                assert got is None, key
            else:
                assert got == pytest.approx(value, rel=1e-12, abs=1e-15), key
    assert_png(out / 'disturbance_d3.png')


def test_bag_of_a_controller_without_observer_has_no_observer_metrics(run_bag, capsys,
                                                                      tmp_path):
    code, _, err = run_cli(capsys, run_bag, '--out', tmp_path / 'r', '--controller',
                           'pid_rc', '--evaluation-start', EVALUATION_START)
    assert code == 0, err
    with open(tmp_path / 'r' / 'metrics.json', encoding='utf-8') as stream:
        document = json.load(stream)
    assert document['per_joint']['joint_1']['ndo_rel_rms_d3'] is None


def synthetic_trace(n=14, samples=3000, cartesian=False):
    """A smooth many-joint run with every optional array."""
    t = np.arange(samples) * 1e-3
    phase = np.linspace(0.0, 1.0, n)
    ref = np.stack([np.sin(t[:, None] + phase + d * np.pi / 2) for d in range(4)], axis=1)
    position = ref[:, 0] + 1e-3 * np.exp(-5 * t)[:, None]
    names = ([f'{side}_joint_{k}' for side in ('left', 'right') for k in range(1, 8)]
             if n == 14 else [f'joint_{k + 1}' for k in range(n)])
    truth = np.stack((np.zeros((samples, n)), np.cos(t[:, None] + phase)), axis=1)
    extra = {}
    if cartesian:
        circle = np.stack((0.5 + 0.1 * np.cos(t), 0.1 * np.sin(t), 0.3 + 0 * t), axis=1)
        reference = np.stack((circle, circle * [1, -1, 1]), axis=1)
        extra = {'ee_reference': reference,
                 'ee_position': reference + 1e-3 * np.exp(-5 * t)[:, None, None]}
    return Trace(time=t, joint_names=names, position=position, velocity=ref[:, 1],
                 current=0.1 * ref[:, 1], reference=ref, command=np.sin(t[:, None] + phase),
                 true_disturbance=truth, estimated_disturbance=truth * 0.99,
                 diagnostics=np.stack((position - ref[:, 0], ref[:, 1], ref[:, 2],
                                       np.ones((samples, n))), axis=1),
                 diagnostic_labels=['s1', 's2', 's3', 'delta3'], scenario='synthetic',
                 controller='absmc', **extra)


@pytest.mark.slow  # quick tier: under 3 minutes (pytest.ini)
def test_fourteen_joints_in_a_grid(capsys, tmp_path):
    trace = synthetic_trace()
    trace.save(tmp_path / 'trace.npz')
    code, _, err = run_cli(capsys, tmp_path / 'trace.npz', '--out', tmp_path / 'r',
                           '--evaluation-start', 1.0)
    assert code == 0, err
    with open(tmp_path / 'r' / 'metrics.json', encoding='utf-8') as stream:
        document = json.load(stream)
    assert list(document['per_joint']) == trace.joint_names
    assert_png(tmp_path / 'r' / 'tracking.png', min_bytes=40000)
    width, height = struct.unpack('>II', (tmp_path / 'r' / 'tracking.png').read_bytes()[16:24])
    assert height > width          # 7 rows by 2 columns


@pytest.mark.skipif('ee_position' not in Trace.__dataclass_fields__,
                    reason='Trace has no end-effector fields')
@pytest.mark.slow  # quick tier: under 3 minutes (pytest.ini)
def test_cartesian_run_has_end_effector_figures_and_metrics(capsys, tmp_path):
    trace = synthetic_trace(cartesian=True)
    trace.save(tmp_path / 'trace.npz')
    code, _, err = run_cli(capsys, tmp_path / 'trace.npz', '--out', tmp_path / 'r',
                           '--evaluation-start', 1.0)
    assert code == 0, err
    assert_png(tmp_path / 'r' / 'ee_path.png')
    assert_png(tmp_path / 'r' / 'ee_error.png')
    with open(tmp_path / 'r' / 'metrics.json', encoding='utf-8') as stream:
        document = json.load(stream)
    expected = compute_metrics(trace, 1.0)
    assert document['per_arm'] == expected['per_arm']
    assert 'per_arm_units' in document
    assert 'ee_path.png' in (tmp_path / 'r' / 'report.md').read_text(encoding='utf-8')


def test_envelope_keeps_the_extremes_of_every_bucket():
    rng = np.random.default_rng(3)
    t = np.arange(100_003) * 1e-3
    y = rng.standard_normal((t.size, 3))
    y[54_321, 1] = 40.0
    tt, yy = plots.envelope(t, y, max_points=1000)
    assert yy.shape[0] <= 1000 and yy.shape[1] == 3
    assert yy.max(axis=0).tolist() == y.max(axis=0).tolist()
    assert yy.min(axis=0).tolist() == y.min(axis=0).tolist()
    assert np.all(np.diff(tt, axis=0) >= 0.0)           # time order kept, per column
    short_t, short_y = plots.envelope(t[:500], y[:500, 0], max_points=1000)
    assert short_y is not None and np.array_equal(short_y, y[:500, 0])


# --- errors --------------------------------------------------------------------------------
def assert_one_line_error(code, out, err, *words):
    assert code == 2, err
    assert out == ''
    assert 'Traceback' not in err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith('report: error: ')
    for word in words:
        assert word in lines[0], lines[0]


def test_empty_bag(capsys, tmp_path):
    path = tmp_path / 'empty'
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    writer.add_connection('/joint_states', 'sensor_msgs/msg/JointState', typestore=STORE)
    writer.close()
    assert_one_line_error(*run_cli(capsys, path, '--out', tmp_path / 'r'), 'no messages')


def test_bag_without_a_needed_topic(runs, capsys, tmp_path):
    trace = Trace.load(runs['absmc'] / 'trace.npz')
    path = write_run_bag(trace, tmp_path / 'partial', skip_topics=('/reference',),
                         samples=50)
    assert_one_line_error(*run_cli(capsys, path, '--out', tmp_path / 'r'), '/reference')


def test_path_that_is_not_a_bag(capsys, tmp_path):
    text = tmp_path / 'notes.txt'
    text.write_text('hello\n')
    assert_one_line_error(*run_cli(capsys, text), 'neither a bag')
    (tmp_path / 'plain').mkdir()
    assert_one_line_error(*run_cli(capsys, tmp_path / 'plain'), 'not a bag')
    assert_one_line_error(*run_cli(capsys, tmp_path / 'missing'), 'does not exist')


def test_corrupt_files(runs, run_bag, capsys, tmp_path):
    bad_mcap = tmp_path / 'bad.mcap'
    bad_mcap.write_bytes(b'\x89MCAP0\r\n' + bytes(range(256)) * 8)
    assert_one_line_error(*run_cli(capsys, bad_mcap, '--out', tmp_path / 'r1'))
    bad_npz = tmp_path / 'bad.npz'
    good = (runs['absmc'] / 'trace.npz').read_bytes()
    bad_npz.write_bytes(good[:len(good) // 2])
    assert_one_line_error(*run_cli(capsys, bad_npz, '--out', tmp_path / 'r2'), 'bad.npz')
    garbage = tmp_path / 'garbage.npz'
    garbage.write_bytes(b'PK\x03\x04' + b'\0' * 100)
    assert_one_line_error(*run_cli(capsys, garbage, '--out', tmp_path / 'r3'))
    # A bag whose storage file is cut in the middle of the data: read what is complete.
    mcap_file = next(run_bag.glob('*.mcap'))
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(mcap_file.read_bytes()[:200])
    assert_one_line_error(*run_cli(capsys, cut, '--out', tmp_path / 'r4'))


def test_window_after_the_run(runs, capsys, tmp_path):
    assert_one_line_error(*run_cli(capsys, runs['absmc'], '--out', tmp_path / 'r',
                                   '--evaluation-start', 100.0), 'fewer than two samples')


# --- observer re-evaluation ----------------------------------------------------------------
def observer_section(runs):
    return Scenario.load(runs['scenario']).nodes['ndo_observer']


def test_replay_with_the_recorded_gains_reproduces_the_trace(runs):
    run = load_run(runs['absmc'] / 'trace.npz')
    recorded = observer_section(runs)
    observer = reevaluate.build(recorded, 1)
    estimate = reevaluate.replay(observer, run.trace, reevaluate.applied_voltages(run))
    np.testing.assert_allclose(estimate, run.trace.estimated_disturbance, rtol=0, atol=1e-12)


def test_replay_of_the_bag_reproduces_the_recorded_estimate(runs, run_bag):
    run = load_run(run_bag, controller='absmc')
    assert run.kind == 'bag'
    result = reevaluate.reevaluate(run, observer_section(runs))
    assert result.reproduced is None                     # same gains: one replay
    assert max(result.max_abs_difference) <= 1e-12
    np.testing.assert_allclose(result.estimate, run.trace.estimated_disturbance, rtol=0,
                               atol=1e-12)


def test_other_gains_change_the_estimate(runs, tmp_path, capsys):
    run = load_run(runs['absmc'])
    result = reevaluate.reevaluate(run, observer_section(runs), gain_d3=[100.0])
    assert result.gains[1, 0] == 100.0 and result.recorded_gains[1, 0] == 500.0
    assert max(result.max_abs_difference) <= 1e-12       # the recorded-gain replay
    assert np.max(np.abs(result.estimate[:, 1] - run.trace.estimated_disturbance[:, 1])) > 1.0
    # Lower gain, slower observer: a larger D3 error on the sine disturbance.
    new = compute_metrics(run.trace.__class__(**{**run.trace.__dict__,
                                                 'estimated_disturbance': result.estimate}),
                          EVALUATION_START)['per_joint']['joint_1']['ndo_rel_rms_d3']
    old = compute_metrics(run.trace, EVALUATION_START)['per_joint']['joint_1']
    assert new > old['ndo_rel_rms_d3']
    code = reevaluate.main([str(runs['absmc']), '--scenario', str(runs['scenario']),
                            '--gain-d3', '100', '--out', str(tmp_path / 'reev')])
    out = capsys.readouterr().out
    assert code == 0
    assert 'max |D_hat - recorded| = 0' in out
    with open(tmp_path / 'reev' / 'reevaluation.json', encoding='utf-8') as stream:
        document = json.load(stream)
    assert document['gains']['gain_d3'] == [100.0]
    assert document['per_joint']['new_gains']['joint_1']['ndo_rel_rms_d3'] == \
        pytest.approx(new, rel=1e-12)
    assert_png(tmp_path / 'reev' / 'reevaluation_d3.png')


def test_reevaluation_without_a_scenario_is_one_line_error(capsys, tmp_path):
    trace = synthetic_trace(n=1, samples=100)
    trace.scenario = ''
    trace.save(tmp_path / 'trace.npz')
    code = reevaluate.main([str(tmp_path / 'trace.npz')])
    captured = capsys.readouterr()
    assert code == 2
    assert captured.err.startswith('reevaluate: error: ') and '--scenario' in captured.err
    assert len(captured.err.splitlines()) == 1
