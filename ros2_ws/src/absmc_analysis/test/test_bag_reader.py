"""bag_reader and bag_metrics on bags written here with rosbags (no ROS needed)."""

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer

from absmc_analysis.bag_files import BagWarning
from absmc_analysis.bag_metrics import metrics_from_bag
from absmc_analysis.bag_reader import AnalysisError, read_bag, read_trace
from absmc_experiment.metrics import compute_metrics, METRIC_UNITS
from synthetic_bags import DUAL_ARM_TOPICS, labelled, NAMES, STORE, synthetic_run, TOPICS
from synthetic_bags import write_bag


@pytest.fixture(scope='module')
def run_bag(tmp_path_factory):
    run = synthetic_run(300)
    return run, write_bag(tmp_path_factory.mktemp('bags') / 'run', run,
                          recorder={'timestamp': 'sample'})


@pytest.fixture(scope='module')
def long_bag(tmp_path_factory):
    """A bag of several 1 MiB MCAP chunks (for truncation)."""
    run = synthetic_run(6000)
    return run, write_bag(tmp_path_factory.mktemp('long') / 'run', run)


def test_reader_and_metrics_do_not_import_rclpy():
    code = ('import sys, absmc_analysis.bag_reader, absmc_analysis.bag_metrics; '
            'sys.exit(1 if "rclpy" in sys.modules else 0)')
    assert subprocess.run([sys.executable, '-c', code], check=False).returncode == 0


def test_read_bag_decodes_every_topic_into_arrays(run_bag):
    run, path = run_bag
    data = read_bag(path)
    assert data.complete and data.warnings == []
    assert data.source.metadata['version'] == 9
    assert data.source.recorder == {'timestamp': 'sample'}
    assert set(data.series) == set(TOPICS)
    np.testing.assert_array_equal(data['/clock'].fields['clock_ns'], run['stamp_ns'])
    joints = data['/joint_states']
    assert joints.names == NAMES
    np.testing.assert_array_equal(joints.fields['stamp_ns'], run['stamp_ns'])
    for name in ('position', 'velocity', 'effort'):
        np.testing.assert_array_equal(joints.fields[name], run[name])
    motors = data['/motor_states']
    assert motors.dims == [('quantity', 2), ('joint', 2)]
    np.testing.assert_array_equal(motors.fields['data'], run['motor'])
    np.testing.assert_array_equal(data['/reference'].fields['data'], run['reference'])
    np.testing.assert_array_equal(data['/motor_voltage_controller/commands'].fields['data'],
                                  run['command'])
    np.testing.assert_array_equal(motors.log_time_ns, run['stamp_ns'])


def test_read_bag_subset_and_required(run_bag):
    _, path = run_bag
    data = read_bag(path, ['/reference'])
    assert set(data.series) == {'/reference'}
    with pytest.raises(AnalysisError, match='no messages on /nothing'):
        read_bag(path, ['/reference'], required=['/nothing'])


def test_bare_mcap_file_and_metadata_path(run_bag):
    run, path = run_bag
    bare = read_bag(path / 'run.mcap')
    assert bare.source.metadata is None and len(bare['/joint_states']) == 300
    assert len(read_bag(path / 'metadata.yaml')['/clock']) == 300


def test_multiarray_layout_change_is_decoded_and_length_change_refused(tmp_path):
    topic = {'/a': 'std_msgs/msg/Float64MultiArray'}
    with Writer(tmp_path / 'bag', version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connection = writer.add_connection('/a', topic['/a'], typestore=STORE)
        for i, label in enumerate(['x', 'x', 'longer label', 'x']):
            message = labelled(((label, 3),), [i, i + 0.5, -i])
            writer.write(connection, i, STORE.serialize_cdr(message, topic['/a']))
    data = read_bag(tmp_path / 'bag')
    np.testing.assert_array_equal(data['/a'].fields['data'][:, 0], [0, 1, 2, 3])
    with Writer(tmp_path / 'bad', version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connection = writer.add_connection('/a', topic['/a'], typestore=STORE)
        for i, size in enumerate([3, 3, 4]):
            message = labelled((('x', size),), np.arange(size))
            writer.write(connection, i, STORE.serialize_cdr(message, topic['/a']))
    with pytest.raises(AnalysisError, match=r'/a message 2: 4 values, the earlier .* 3'):
        read_bag(tmp_path / 'bad')


def test_read_trace_aligns_by_order(run_bag):
    run, path = run_bag
    trace = read_trace(path, 'synthetic', 'absmc')
    assert trace.joint_names == NAMES and trace.time.size == 300
    np.testing.assert_array_equal(trace.time, run['stamp_ns'] * 1e-9)
    np.testing.assert_array_equal(trace.position, run['position'])
    np.testing.assert_array_equal(trace.current, run['motor'][:, 0, :])
    np.testing.assert_array_equal(trace.reference, run['reference'])
    np.testing.assert_array_equal(trace.command, run['command'])
    np.testing.assert_array_equal(trace.true_disturbance, run['truth'])
    np.testing.assert_array_equal(trace.estimated_disturbance, run['estimate'])
    np.testing.assert_array_equal(trace.diagnostics, run['diagnostics'])
    assert trace.diagnostic_labels == ['s1', 's2', 's3', 'delta3']


def test_metrics_from_bag_has_the_offline_schema(run_bag):
    _, path = run_bag
    document = metrics_from_bag(path, 0.1, 'synthetic', 'absmc', uses_observer=True)
    assert {'scenario', 'controller', 'source', 'sample_period', 'window', 'units',
            'per_joint'} <= set(document)
    assert document['source'] == 'bag' and document['units'] == METRIC_UNITS
    assert document['sample_period'] == pytest.approx(1e-3, abs=0)
    expected = compute_metrics(read_trace(path), 0.1)
    assert document['window'] == expected['window']
    for name in NAMES:
        assert set(document['per_joint'][name]) == set(METRIC_UNITS)
        assert document['per_joint'][name] == expected['per_joint'][name]
    without = metrics_from_bag(path, 0.1, 'synthetic', 'smc_sign', uses_observer=False)
    assert without['per_joint']['joint_1']['ndo_rms_error_d3'] is None
    json.dumps(document)


def test_a_short_tail_is_cut_with_a_warning(tmp_path):
    run = synthetic_run(50)
    path = write_bag(tmp_path / 'bag', run, counts={'/motor_voltage_controller/commands': 49})
    with pytest.warns(BagWarning, match='cut to 49 samples'):
        trace = read_trace(path)
    assert trace.time.size == 49


def test_counts_apart_by_more_than_the_tail_are_an_error(tmp_path):
    run = synthetic_run(50)
    path = write_bag(tmp_path / 'bag', run, counts={'/reference': 40})
    with pytest.raises(AnalysisError, match='/reference has 40 messages but /joint_states has '
                                            '50: more than 2 apart'):
        read_trace(path, alignment='order')


def test_unequal_counts_are_aligned_by_log_time(tmp_path):
    # A realtime run: a topic may skip samples; each sample takes the newest message logged
    # at or before its stamp, and the command is the applied voltage the plant reports.
    run = synthetic_run(50)
    path = write_bag(tmp_path / 'bag', run, skip=('/reference', 20))
    trace = read_trace(path, alignment='time')
    np.testing.assert_array_equal(trace.reference[20], run['reference'][19])
    np.testing.assert_array_equal(trace.reference[:20], run['reference'][:20])
    np.testing.assert_array_equal(trace.reference[21:], run['reference'][21:])
    np.testing.assert_array_equal(trace.command[:-1], run['motor'][1:, 1, :])
    np.testing.assert_array_equal(trace.command[-1], run['command'][-1])
    short = write_bag(tmp_path / 'short', run, counts={'/reference': 40})
    with pytest.raises(AnalysisError, match='more than 2 apart'):
        read_trace(short, alignment='order')
    held = read_trace(short)  # auto: counts too far apart for order, so by time
    np.testing.assert_array_equal(held.reference[40:], np.repeat(run['reference'][39:40], 10, 0))


def test_an_observer_nobody_used_does_not_decide_the_alignment(tmp_path):
    # Found with the example controller (no observer) through the lockstep graph under load:
    # nothing waits for the NDO, it skipped samples, and the short estimate topic made the
    # lockstep bag look like a realtime one (metrics aligned by log time, off by 1e-3)
    run = synthetic_run(50)
    path = write_bag(tmp_path / 'bag', run, skip={('/disturbances/estimate', i)
                                                  for i in range(10, 30)})
    trace = read_trace(path, observer_used=False)
    assert trace.estimated_disturbance is None
    np.testing.assert_array_equal(trace.reference, run['reference'])
    np.testing.assert_array_equal(trace.command[:-1], run['motor'][1:, 1, :])
    with pytest.warns(BagWarning, match='aligned by log time'):
        read_trace(path)                       # the estimate counts when it was used


@pytest.mark.parametrize('alignment', ['order', 'time'])
def test_end_effector_arrays_in_both_alignments(tmp_path, alignment):
    run = synthetic_run(50)
    # by time, the reference is late once (a realtime run): the sample holds the previous
    skip = ('/end_effector/reference', 20) if alignment == 'time' else None
    path = write_bag(tmp_path / 'bag', run, topics=DUAL_ARM_TOPICS, skip=skip)
    trace = read_trace(path, alignment=alignment)
    np.testing.assert_array_equal(trace.ee_position, run['ee_position'])
    expected = run['ee_reference'].copy()
    if alignment == 'time':
        expected[20] = expected[19]
    np.testing.assert_array_equal(trace.ee_reference, expected)


def test_a_missing_sample_stamp_is_an_error(tmp_path):
    run = synthetic_run(50)
    path = write_bag(tmp_path / 'bag', run, skip=('/joint_states', 20))
    with pytest.raises(AnalysisError, match='a sample is missing or repeated'):
        read_trace(path, alignment='order')
    # by time: the joint states lost a sample that the motor states kept, so the two
    # cannot be paired by order
    with pytest.raises(AnalysisError, match='cannot be paired'):
        read_trace(path)


def test_samples_the_recording_lost_are_counted_and_the_run_is_not_valid(tmp_path):
    # As found in the fault suite: a realtime recorder outrun under load lost the same
    # samples of every topic mid-run; the bag was refused ('metrics from the bag failed')
    run = synthetic_run(60)
    lost = range(20, 26)
    path = write_bag(tmp_path / 'bag', run, skip={(topic, i) for topic in TOPICS for i in lost})
    kept = np.array([i for i in range(60) if i not in lost])
    with pytest.warns(BagWarning, match='the recording lost 6 samples mid-run'):
        trace = read_trace(path)
    np.testing.assert_array_equal(trace.time, run['stamp_ns'][kept] * 1e-9)
    np.testing.assert_array_equal(trace.position, run['position'][kept])
    np.testing.assert_array_equal(trace.current, run['motor'][kept, 0, :])
    document = metrics_from_bag(path, 0.0, 'synthetic', 'absmc')
    assert document['samples_lost'] == 6 and document['samples'] == 54
    assert document['validity']['ok'] is False
    assert 'the recording lost 6 samples mid-run' in document['validity']['reasons'][-1]


def test_a_missing_needed_topic_is_an_error(tmp_path):
    run = synthetic_run(20)
    topics = {t: m for t, m in TOPICS.items() if t != '/motor_states'}
    path = write_bag(tmp_path / 'bag', run, topics=topics)
    with pytest.raises(AnalysisError, match=r'no messages on /motor_states \(needed\)'):
        read_trace(path)


def test_wrong_array_size_is_an_error(tmp_path):
    run = synthetic_run(20)
    run['reference'] = run['reference'][:, :3, :]
    path = write_bag(tmp_path / 'bag', run)
    with pytest.raises(AnalysisError, match=r'/reference: expected 4 x 2 values per message'):
        read_trace(path)


def test_missing_path_empty_directory_and_non_bags(tmp_path):
    with pytest.raises(AnalysisError, match='does not exist'):
        read_bag(tmp_path / 'nothing')
    (tmp_path / 'empty').mkdir()
    with pytest.raises(AnalysisError, match='is not a rosbag2 bag: no metadata.yaml and no '
                                            '.mcap file'):
        read_bag(tmp_path / 'empty')
    (tmp_path / 'zero.mcap').write_bytes(b'')
    with pytest.raises(AnalysisError, match='is empty'):
        read_bag(tmp_path / 'zero.mcap')
    (tmp_path / 'text.mcap').write_text('hello')
    with pytest.raises(AnalysisError, match='is not an MCAP file'):
        read_bag(tmp_path / 'text.mcap')
    sqlite = tmp_path / 'sqlite'
    with Writer(sqlite, version=9) as writer:
        writer.add_connection('/a', 'std_msgs/msg/Float64MultiArray', typestore=STORE)
    with pytest.raises(AnalysisError, match="storage 'sqlite3' is not supported"):
        read_bag(sqlite)


def test_a_bag_without_messages_is_an_error(tmp_path):
    with Writer(tmp_path / 'bag', version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        writer.add_connection('/a', 'std_msgs/msg/Float64MultiArray', typestore=STORE)
    with pytest.raises(AnalysisError, match='holds no messages'):
        read_bag(tmp_path / 'bag')


def test_errors_are_one_line(tmp_path):
    with pytest.raises(AnalysisError) as error:
        read_bag(tmp_path / 'nothing')
    assert '\n' not in str(error.value)


def test_truncated_mcap_gives_the_readable_messages_with_a_warning(long_bag, tmp_path):
    run, path = long_bag
    source = path / 'run.mcap'
    cut = tmp_path / 'cut.mcap'
    blob = source.read_bytes()
    assert len(blob) > 3 * 2**20, 'the bag must span several chunks'
    cut.write_bytes(blob[:len(blob) // 2])
    with pytest.warns(BagWarning, match='truncated or corrupt'):
        data = read_bag(cut)
    assert not data.complete
    count = len(data['/joint_states'])
    assert 0 < count < 6000
    np.testing.assert_array_equal(data['/joint_states'].fields['position'],
                                  run['position'][:count])
    # A recorder killed before closing: a directory with the .mcap but no metadata.yaml.
    killed = tmp_path / 'killed'
    killed.mkdir()
    shutil.copy(cut, killed / 'killed.mcap')
    with pytest.warns(BagWarning) as record:
        trace = read_trace(killed)
    texts = ' '.join(str(w.message) for w in record)
    assert 'no metadata.yaml' in texts and 'truncated or corrupt' in texts
    assert abs(trace.time.size - count) <= 2
