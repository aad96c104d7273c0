"""Locate a recorded run's files and stream its MCAP messages (ROS-free).

A run is a rosbag2 bag directory (metadata.yaml and MCAP files) or a bare .mcap file.
:func:`open_bag` finds its files; :class:`MessageStream` yields its messages in one linear
pass, in file order, ending at the first damage: a truncated or corrupt MCAP file (a
recorder killed before closing) is read up to the last complete chunk, with a
:class:`BagWarning`. Decoding is absmc_analysis.bag_decode's; a run as a Trace,
absmc_analysis.bag_reader's.
"""

from dataclasses import dataclass, field
import json
from pathlib import Path
import struct
import warnings

from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader
import yaml

from absmc_analysis.errors import AnalysisError

# The recorder's custom-data key (absmc_bringup.bag_writer.RECORDER_INFO_KEY).
RECORDER_INFO_KEY = 'absmc.recorder'

_MCAP_MAGIC = b'\x89MCAP0\r\n'
# What mcap raises on damaged bytes; OverflowError: a damaged record length too large for a
# read (random bytes into a bag recorded with 0.25 s chunks, tests/faults/test_bag_faults.py)
_READ_ERRORS = (McapError, struct.error, EOFError, ValueError, RuntimeError, OSError,
                KeyError, OverflowError, MemoryError)


class BagWarning(UserWarning):
    """The bag is readable but incomplete (truncated MCAP, no metadata.yaml, ...)."""


def add_warning(warning_list, text):
    warning_list.append(text)
    warnings.warn(text, BagWarning, stacklevel=3)


# --- locating the files ------------------------------------------------------------------
@dataclass
class BagSource:
    """Where a bag's messages are and what its metadata says.

    Attributes
    ----------
    path : Path
        The bag directory, or the .mcap file given.
    mcap_paths : list of Path
        The storage files, in order.
    metadata : dict or None
        ``rosbag2_bagfile_information`` of metadata.yaml, None for a bare .mcap file or a
        bag that was never closed.
    message_counts : dict
        Topic -> message count from metadata.yaml (empty without it).
    recorder : dict or None
        The recorder's account (custom data ``absmc.recorder``), when present.
    """

    path: Path
    mcap_paths: list
    metadata: dict = None
    message_counts: dict = field(default_factory=dict)
    recorder: dict = None


def is_bag_dir(path):
    """Whether a directory holds a bag: a metadata.yaml or .mcap files (a bag never closed)."""
    return (path / 'metadata.yaml').is_file() or any(path.glob('*.mcap'))


def looks_like_mcap(magic):
    """Whether a file's first bytes are MCAP's (its first five suffice: a cut file's)."""
    return magic.startswith(_MCAP_MAGIC[:5])


def _check_mcap(path):
    try:
        with open(path, 'rb') as stream:
            magic = stream.read(len(_MCAP_MAGIC))
    except OSError as error:
        raise AnalysisError(f'cannot read {str(path)!r}: {error.strerror}') from None
    if len(magic) < len(_MCAP_MAGIC) and _MCAP_MAGIC.startswith(magic):
        raise AnalysisError(f'{str(path)!r} is empty: the recorder wrote nothing to it (killed '
                            'before its first chunk?)')
    if magic != _MCAP_MAGIC:
        raise AnalysisError(f'{str(path)!r} is not an MCAP file (bad magic bytes)')


def _read_metadata(directory, warning_list):
    meta_path = directory / 'metadata.yaml'
    try:
        with open(meta_path, encoding='utf-8') as stream:
            document = yaml.safe_load(stream)
    except (OSError, yaml.YAMLError) as error:
        reason = str(error).splitlines()[0]
        raise AnalysisError(f'bag {str(directory)!r}: unreadable metadata.yaml: {reason}') \
            from None
    info = document.get('rosbag2_bagfile_information') if isinstance(document, dict) else None
    if not isinstance(info, dict):
        raise AnalysisError(
            f'bag {str(directory)!r}: metadata.yaml has no rosbag2_bagfile_information')
    storage = info.get('storage_identifier')
    if storage != 'mcap':
        raise AnalysisError(
            f'bag {str(directory)!r}: storage {storage!r} is not supported, only mcap')
    files = info.get('relative_file_paths') or []
    if not files:
        raise AnalysisError(f'bag {str(directory)!r}: metadata.yaml lists no storage files')
    if info.get('compression_mode'):
        raise AnalysisError(
            f'bag {str(directory)!r}: compression mode {info["compression_mode"]!r} is not '
            'supported (record without file/message compression)')
    paths = [directory / name for name in files]
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        raise AnalysisError(f'bag {str(directory)!r}: storage file {missing[0]!r} is missing')
    counts = {}
    for entry in info.get('topics_with_message_count') or []:
        try:
            counts[entry['topic_metadata']['name']] = int(entry['message_count'])
        except (KeyError, TypeError, ValueError):
            continue
    recorder = None
    custom = info.get('custom_data') or {}
    if isinstance(custom, dict) and RECORDER_INFO_KEY in custom:
        try:
            recorder = json.loads(custom[RECORDER_INFO_KEY])
        except (TypeError, ValueError):
            add_warning(warning_list, f'bag {str(directory)!r}: unreadable '
                        f'{RECORDER_INFO_KEY} custom data, ignored')
    return BagSource(directory, paths, info, counts, recorder)


def open_bag(path, warning_list=None):
    """Locate a bag's MCAP file(s) and read its metadata.

    Parameters
    ----------
    path : str or Path
        A rosbag2 directory (metadata.yaml and .mcap), its metadata.yaml, or a .mcap file.
    warning_list : list, optional
        Receives the text of every warning issued.

    Returns
    -------
    BagSource

    Raises
    ------
    AnalysisError
        Missing path; a directory that is not a bag; storage other than mcap; a storage
        file that is missing or not MCAP.
    """
    warning_list = [] if warning_list is None else warning_list
    path = Path(path)
    if not path.exists():
        raise AnalysisError(f'bag {str(path)!r} does not exist')
    if path.is_file() and path.name == 'metadata.yaml':
        path = path.parent
    if path.is_file():
        _check_mcap(path)
        return BagSource(path, [path])
    if (path / 'metadata.yaml').is_file():
        source = _read_metadata(path, warning_list)
    else:
        mcaps = sorted(p for p in path.glob('*.mcap') if p.is_file())
        if not mcaps:
            raise AnalysisError(
                f'{str(path)!r} is not a rosbag2 bag: no metadata.yaml and no .mcap file')
        add_warning(warning_list, f'bag {str(path)!r} has no metadata.yaml (the recording was '
                    f'not closed); reading {", ".join(p.name for p in mcaps)}')
        source = BagSource(path, mcaps)
    for mcap_path in source.mcap_paths:
        _check_mcap(mcap_path)
    return source


class MessageStream:
    """A bag's messages in file order, ending at the first damage (one linear pass).

    Iterating yields ``(schema, channel, message)`` (mcap records) of every MCAP file in
    turn. A file that is truncated or corrupt ends the stream where it stops making sense:
    :attr:`complete` is then False and :meth:`warning` says what was read (the reader of
    :func:`read_bag` and of the player, so both say the same).

    Parameters
    ----------
    source : BagSource
    topics : sequence of str, optional
        Topics to yield (default: all).

    Attributes
    ----------
    complete : bool
        False once a file ended early or was corrupt.
    failure : str or None
        The read error and where it happened.
    failed_file : Path or None
    read : int
        Messages yielded so far.
    """

    def __init__(self, source, topics=None):
        self.source = source
        self.topics = None if topics is None else list(topics)
        self.complete = True
        self.failure = None
        self.failed_file = None
        self.read = 0

    def __iter__(self):
        for mcap_path in self.source.mcap_paths:
            with open(mcap_path, 'rb') as stream:
                reader = NonSeekingReader(stream, validate_crcs=True,
                                          record_size_limit=1 << 32)
                iterator = reader.iter_messages(topics=self.topics, log_time_order=False)
                while True:
                    try:
                        record = next(iterator)
                    except StopIteration:
                        break
                    except _READ_ERRORS as error:
                        reason = str(error).splitlines()[0] if str(error) else ''
                        self.complete = False
                        self.failure = f'{reason or type(error).__name__} near byte ' \
                            f'{stream.tell()}'
                        self.failed_file = mcap_path
                        return
                    self.read += 1
                    yield record

    def warning(self, what='messages', used='using'):
        """The text of the warning for an incomplete stream (None when complete)."""
        if self.complete:
            return None
        return (f'bag {str(self.source.path)!r}: {self.failed_file.name} is truncated or '
                f'corrupt ({self.failure}); {used} the {self.read} {what} read before it')
