"""Fuzzing of the inputs that come from files: CDR messages and bags (issue 13).

Every decoder of absmc_common.cdr gets random bytes, every truncation and random byte flips
of valid messages: it returns a value or raises AbsmcError (one line, naming the message
type), never IndexError, struct.error or ValueError. A small MCAP bag, as the recorder
writes it, gets random truncations and byte flips before bag_reader.read_bag/read_trace and
report read it: an AnalysisError with a one-line message or a result (with warnings when
the damage was seen), never a traceback. Reproducible: no example database, derandomized.
"""

from pathlib import Path
import sys
import tempfile
import warnings

from hypothesis import given, HealthCheck, settings, strategies as st
import numpy as np
import pytest

from absmc_analysis import report
from absmc_analysis.bag_reader import read_bag, read_trace
from absmc_analysis.errors import AnalysisError
from absmc_bringup.bag_writer import BagRecording
from absmc_common.cdr import (ClockDecoder, ClockEncoder, CommandDecoder, CommandEncoder,
                              JointStateDecoder, JointStateEncoder, MultiArrayDecoder,
                              MultiArrayEncoder, PoseStampedEncoder, WrenchStampedEncoder)
from absmc_common.errors import AbsmcError

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / 'ros2_ws' / 'src' / 'absmc_analysis' / 'test'))
from synthetic_bags import sample_messages, STORE, synthetic_run, TOPICS  # noqa: E402

# Reproducible in CI: no example database, derandomized; small counts (the file in < 30 s).
FUZZ = dict(database=None, derandomize=True, deadline=None,
            suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])

# name -> (decode function of a fresh decoder, valid messages)
_MULTI = MultiArrayEncoder((('quantity', 2), ('joint', 3)))
_JOINTS = JointStateEncoder(['joint_1', 'joint_2'], frame_id='base')
VALID = {
    'multiarray': [_MULTI.encode(np.arange(6.0)), MultiArrayEncoder((('joint', 1),)).encode(
        [0.5]), MultiArrayEncoder(()).encode([])],
    'jointstate': [_JOINTS.encode(123_456_789, [1.0, 2.0], [3.0, 4.0], [5.0, 6.0]),
                   JointStateEncoder([]).encode(5, [], [], [])],
    'clock': [ClockEncoder().encode(1_500_000_000)],
    'command': [CommandEncoder(2).encode(41, [0.5, -0.5])],
}
# Pose and wrench messages go to the generic decoder (rosbags) in the bag reader; as CDR
# they must not crash the typed decoders either.
OTHER = [PoseStampedEncoder('left_base').encode(7, [1.0, 2.0, 3.0], [0.0, 0.0, 0.0, 1.0]),
         WrenchStampedEncoder('wrist').encode(7, [1.0, 2.0, 3.0], [4.0, 5.0, 6.0])]


def _decoders(primed=None):
    """Each decode function; primed with a valid message, so the cached fast path is used."""
    multi, joints, clock = MultiArrayDecoder(), JointStateDecoder(), ClockDecoder()
    command = CommandDecoder(2)
    if primed:
        multi.decode(VALID['multiarray'][0])
        joints.decode(VALID['jointstate'][0])
        command.decode_command(VALID['command'][0])
    return {
        'multiarray': multi.decode,
        'multiarray_shaped': lambda raw: multi.decode_shaped(raw, (2, 3)),
        'jointstate': joints.decode,
        'clock': clock.decode,
        'command': command.decode_command,
    }


def _check_decode(decode, raw):
    try:
        decode(raw)
    except AbsmcError as error:
        text = str(error)
        assert text and '\n' not in text, repr(text)


@pytest.mark.parametrize('primed', [False, True])
def test_every_truncation_of_every_valid_message(primed):
    for raw in [m for messages in VALID.values() for m in messages] + OTHER:
        for end in range(len(raw) + 1):
            for decode in _decoders(primed).values():
                _check_decode(decode, raw[:end])


@settings(**FUZZ, max_examples=300)
@given(raw=st.binary(max_size=160), primed=st.booleans())
def test_random_bytes_into_every_decoder(raw, primed):
    for decode in _decoders(primed).values():
        _check_decode(decode, raw)
        # With a valid CDR header, the fields themselves are random.
        _check_decode(decode, b'\x00\x01\x00\x00' + raw)


@settings(**FUZZ, max_examples=300)
@given(data=st.data())
def test_byte_flips_of_valid_messages(data):
    raw = bytearray(data.draw(st.sampled_from(
        [m for messages in VALID.values() for m in messages] + OTHER)))
    for _ in range(data.draw(st.integers(1, 4))):
        raw[data.draw(st.integers(0, len(raw) - 1))] = data.draw(st.integers(0, 255))
    for primed in (False, True):
        for decode in _decoders(primed).values():
            _check_decode(decode, bytes(raw))


# --- bags ---------------------------------------------------------------------------------
def _recorded_bag(path, samples=40):
    """A bag written by the recorder's writer (absmc_bringup.bag_writer), ROS-free."""
    run = synthetic_run(samples)
    recording = BagRecording(path)
    recording.open()
    handles = {topic: recording.add_topic(topic, msgtype) for topic, msgtype in TOPICS.items()}
    for i in range(samples):
        for topic, message in sample_messages(run, i).items():
            if topic in handles:
                recording.write(handles[topic], STORE.serialize_cdr(message, TOPICS[topic]),
                                lambda: 0)
    recording.close()
    return Path(path)


@pytest.fixture(scope='module')
def bag_bytes(tmp_path_factory):
    bag = _recorded_bag(tmp_path_factory.mktemp('fuzz') / 'bag')
    assert read_trace(bag).time.size == 40
    return next(bag.glob('*.mcap')).read_bytes()


def _damaged(bag_bytes, cut, flips):
    data = bytearray(bag_bytes[:cut])
    for position, value in flips:
        if position < len(data):
            data[position] = value
    return bytes(data)


def _read_damaged(data, directory):
    path = Path(directory) / 'damaged.mcap'
    path.write_bytes(data)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')
        try:
            read_bag(path)
            read_trace(path)
        except AnalysisError as error:
            text = str(error)
            assert text and '\n' not in text, repr(text)
    return path


_FLIPS = st.lists(st.tuples(st.integers(0, 40_000), st.integers(0, 255)), max_size=6)


@settings(**FUZZ, max_examples=60)
@given(data=st.data())
def test_truncated_and_flipped_bags_into_the_reader(bag_bytes, data):
    cut = data.draw(st.integers(0, len(bag_bytes)))
    flips = data.draw(_FLIPS.map(lambda f: [(p % len(bag_bytes), v) for p, v in f]))
    with tempfile.TemporaryDirectory() as directory:
        _read_damaged(_damaged(bag_bytes, cut, flips), directory)


@settings(**FUZZ, max_examples=6)
@given(data=st.data())
def test_truncated_and_flipped_bags_into_report(bag_bytes, data, capsys):
    cut = data.draw(st.integers(len(bag_bytes) // 4, len(bag_bytes)))
    flips = data.draw(_FLIPS.map(lambda f: [(p % len(bag_bytes), v) for p, v in f]))
    with tempfile.TemporaryDirectory() as directory:
        path = Path(directory) / 'damaged.mcap'
        path.write_bytes(_damaged(bag_bytes, cut, flips))
        capsys.readouterr()
        code = report.main([str(path), '--out', str(Path(directory) / 'r'),
                            '--evaluation-start', '0.0'])
        err = capsys.readouterr().err
    assert code in (0, 2), err
    if code == 2:
        assert err.startswith('report: error: ') and err.count('\n') == 1, err


def test_a_truncated_bag_always_warns_or_fails(bag_bytes, tmp_path):
    # Every cut through the storage file is seen: an error, or a result with a warning.
    for index, cut in enumerate(range(0, len(bag_bytes) - 1, max(1, len(bag_bytes) // 97))):
        path = tmp_path / f'cut_{index}.mcap'
        path.write_bytes(bag_bytes[:cut])
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter('always')
            try:
                read_trace(path)
            except AnalysisError:
                continue
        assert caught, f'a bag cut at byte {cut} of {len(bag_bytes)} read without a warning'
