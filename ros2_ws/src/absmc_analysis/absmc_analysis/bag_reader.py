"""Read a recorded run as a :class:`~absmc_experiment.metrics.Trace` (ROS-free).

The bag's files are found by absmc_analysis.bag_files and decoded by
absmc_analysis.bag_decode (only ``mcap`` and ``rosbags``, no rclpy).

Alignment of a run into a :class:`~absmc_experiment.metrics.Trace` (:func:`read_trace`):
/joint_states carries the sample time t_k in its header stamp; the Float64MultiArray topics
carry no stamp. In a lockstep run every node publishes exactly one message per sample, in
sample order, on reliable topics, so **the i-th message of each topic belongs to the i-th
/joint_states sample**. This is checked: the /joint_states stamps must advance by one sample
period each (a gap means a lost message), and every per-sample topic must hold as many
messages as /joint_states, except for at most ``max_tail`` samples at the end of the run (a
run stopped mid-sample); all topics are then cut to the shortest. A larger difference is an
error (a lost message or a realtime run, where nodes may skip samples): never a silent
misalignment. Log times are not used for alignment.

The command of sample k is the voltage the plant applied over [t_k, t_k+1], which it
reports bit for bit in row 1 of /motor_states at sample k+1 (the last sample's, never
applied, is the newest recorded command). Recorded commands the plant rejects (another
length than one value per joint, a non-finite value, undecodable: a stray publisher's) are
left out with a warning, and a stray command cannot shift the others. In a realtime run
(alignment by log time) /joint_states and /motor_states must agree but for a run cut inside
its last sample (trimmed, with a warning); an error after a warning carries the warning.

A realistic plant (its sensors not ideal) also publishes its true state on
graph.TOPIC_TRUE_JOINT_STATES and TOPIC_TRUE_MOTOR_STATES: when the bag has them, the
trace's position, velocity and current are the truth (matched to the samples by stamp),
which the metrics evaluate, and what the sensors reported is kept as ``measured_*``. The
command is then the controller's (aligned by order; a realtime run keeps the applied
voltage) and the voltage the drive applied is ``applied_voltage``.
"""

import dataclasses

import numpy as np

from absmc_analysis.bag_decode import read_bag
from absmc_analysis.bag_files import add_warning as _warn
from absmc_analysis.errors import AnalysisError
from absmc_common import graph
from absmc_experiment.metrics import Trace

# The graph's topics (absmc_common.graph: ROS-free).
TOPIC_CLOCK = graph.TOPIC_CLOCK
TOPIC_JOINT_STATES = graph.TOPIC_JOINT_STATES
TOPIC_MOTOR_STATES = graph.TOPIC_MOTOR_STATES
TOPIC_TRUE_DISTURBANCES = graph.TOPIC_TRUE_DISTURBANCES
TOPIC_ESTIMATED_DISTURBANCES = graph.TOPIC_ESTIMATED_DISTURBANCES
TOPIC_REFERENCE = graph.TOPIC_REFERENCE
TOPIC_COMMANDS = graph.TOPIC_COMMANDS
TOPIC_CONTROLLER_DIAGNOSTICS = graph.TOPIC_CONTROLLER_DIAGNOSTICS
TOPIC_LEFT_EE_POSE = graph.TOPIC_LEFT_EE_POSE
TOPIC_RIGHT_EE_POSE = graph.TOPIC_RIGHT_EE_POSE
TOPIC_EE_REFERENCE = graph.TOPIC_EE_REFERENCE
TOPIC_TRUE_JOINT_STATES = graph.TOPIC_TRUE_JOINT_STATES
TOPIC_TRUE_MOTOR_STATES = graph.TOPIC_TRUE_MOTOR_STATES

# What read_trace needs, and what it uses when present.
TRACE_REQUIRED_TOPICS = (TOPIC_JOINT_STATES, TOPIC_MOTOR_STATES, TOPIC_REFERENCE,
                         TOPIC_COMMANDS, TOPIC_TRUE_DISTURBANCES)
TRACE_OPTIONAL_TOPICS = (TOPIC_ESTIMATED_DISTURBANCES, TOPIC_CONTROLLER_DIAGNOSTICS,
                         TOPIC_LEFT_EE_POSE, TOPIC_RIGHT_EE_POSE, TOPIC_EE_REFERENCE,
                         TOPIC_TRUE_JOINT_STATES, TOPIC_TRUE_MOTOR_STATES)


# --- a run as a Trace ----------------------------------------------------------------------
def _per_sample(data, topic, shape, what):
    """The values of a Float64MultiArray topic as (K, *shape), or an AnalysisError."""
    values = data[topic].fields['data']
    rows = values.shape[0]
    size = int(np.prod(shape))
    flat = values.reshape(rows, -1)
    if flat.shape[1] != size:
        dims = ' x '.join(f'{label} {size}' for label, size in data[topic].dims) or 'none'
        raise AnalysisError(
            f'{topic}: expected {" x ".join(map(str, shape))} values per message ({what}), '
            f'got {flat.shape[1]} (layout: {dims})')
    return flat.reshape((rows,) + tuple(shape))


def accepted_commands(data, n):
    """The recorded commands the plant accepts: n finite values each (arm_sim's check).

    When the controller stamps its commands with their sample (graph.command_label), an
    unstamped one is another publisher's, which the plant refuses: left out too.

    Returns
    -------
    tuple
        (values (K, n) V, log times (K,) ns, how many recorded commands were left out as
        malformed (wrong length, non-finite, undecodable), how many as strays).
    """
    series = data[TOPIC_COMMANDS]
    strays = 0
    if series.ragged is None:
        values, log_times, rejected = (_per_sample(data, TOPIC_COMMANDS, (n,), 'joint'),
                                       series.log_time_ns, 0)
    else:
        groups = series.ragged
        if n not in groups:
            raise AnalysisError(
                f'{TOPIC_COMMANDS}: no message holds {n} values (one per joint); lengths '
                + ', '.join(f'{length} ({len(groups[length][0])} messages)'
                            for length in sorted(groups)) + f', {series.undecodable} '
                'undecodable')
        values, log_times, _, stamped = groups[n]
        rejected = series.undecodable + sum(len(group[0]) for length, group in
                                            groups.items() if length != n)
    finite = np.isfinite(values).all(axis=1)
    if not finite.all():
        rejected += int(values.shape[0] - np.count_nonzero(finite))
        values, log_times = values[finite], log_times[finite]
        if series.ragged is not None:
            stamped = stamped[finite]
    # The plant checks the values first, then the stamp.
    if series.ragged is not None and stamped.any() and not stamped.all():
        strays = int(stamped.size - np.count_nonzero(stamped))
        values, log_times = values[stamped], log_times[stamped]
    if values.shape[0] == 0:
        raise AnalysisError(f'{TOPIC_COMMANDS}: no command the plant accepts ({n} finite '
                            f'values); {rejected} malformed, {strays} stray')
    return values, log_times, rejected, strays


def with_warnings(error, warning_list):
    """An AnalysisError carrying the bag's warnings: a cut bag explains a failure after it."""
    if not warning_list:
        return error
    return AnalysisError(f'{error} (the bag: ' + '; '.join(warning_list) + ')')


def _check_stamps(stamps, topic, gaps=False):
    """The sample period in ns and the samples missing between uniform stamps.

    Parameters
    ----------
    stamps : ndarray, shape (K,)
        Sample stamps in ns.
    topic : str
        For messages.
    gaps : bool
        Admit missing samples (steps that are whole multiples of the period): a realtime
        recording that lost messages. Otherwise any step but one period is an error.

    Returns
    -------
    tuple of (int, int)
        The sample period in ns, and the number of samples missing between the stamps.

    Raises
    ------
    AnalysisError
        Fewer than two stamps, stamps that do not increase, a repeated or off-grid stamp,
        or (without ``gaps``) a missing sample.
    """
    if stamps.size < 2:
        raise AnalysisError(f'{topic}: {stamps.size} message(s), a run needs at least two')
    steps = np.diff(stamps)
    period = int(np.median(steps))
    if period <= 0:
        raise AnalysisError(f'{topic}: stamps do not increase (median step {period} ns)')
    bad = np.flatnonzero((steps != period) if not gaps else
                         ((steps <= 0) | (steps % period != 0)))
    if bad.size:
        i = int(bad[0])
        raise AnalysisError(
            f'{topic}: stamp steps from {stamps[i] * 1e-9:.9f} s to '
            f'{stamps[i + 1] * 1e-9:.9f} s at message {i + 1} (sample period {period} ns): '
            + ('a sample is repeated or off the sample grid' if gaps else
               'a sample is missing or repeated, so messages cannot be aligned by order'))
    return period, int(np.sum(steps // period - 1))


def align_counts(counts, reference_topic, max_tail):
    """The number of aligned samples, after checking the per-topic counts.

    Parameters
    ----------
    counts : dict of str to int
        Messages per per-sample topic, including reference_topic.
    reference_topic : str
        The topic defining the samples (/joint_states).
    max_tail : int
        Largest admissible difference from the reference count.

    Returns
    -------
    int
        The smallest count: every topic is cut to it.

    Raises
    ------
    AnalysisError
        When a count differs from the reference by more than max_tail.
    """
    reference = counts[reference_topic]
    for topic, count in counts.items():
        if abs(count - reference) > max_tail:
            raise AnalysisError(
                f'{topic} has {count} messages but {reference_topic} has {reference}: more '
                f'than {max_tail} apart, so messages cannot be aligned by order (a message '
                'was lost, the recorder started late, or the run was not lockstep)')
    return min(counts.values())


def read_trace(path, scenario='', controller='', max_tail=2, data=None, alignment='auto',
               observer_used=True):
    """Read a run from a bag as a Trace (alignment rule: module docstring).

    Parameters
    ----------
    path : str or Path
        The bag.
    scenario, controller : str
        Stored in the Trace.
    max_tail : int
        Samples by which a topic may fall short of, or exceed, /joint_states at the end.
    data : BagData, optional
        Already read bag (path is then only used in messages).
    alignment : {'auto', 'order', 'time'}
        ``order``: the i-th message of every topic is sample i (lockstep runs). ``time``
        (realtime runs, where a node may skip or repeat samples): each sample takes the
        newest message of each topic logged at or before its stamp, and the command is the
        voltage the plant reports having applied (/motor_states, one sample later).
        ``auto``: order when the counts allow it, else time.
    observer_used : bool
        False for a controller that does not feed on the NDO estimate: /disturbances/estimate
        is then left out (estimated_disturbance None). Nothing waits for that observer in
        lockstep, so under load it may skip samples, which must not decide the alignment.

    Returns
    -------
    Trace
        time (s) from the /joint_states stamps; position, velocity from /joint_states;
        current from /motor_states [0] (from the ground-truth topics when recorded, the
        measurement then in ``measured_*``); reference, command, true disturbance; the estimated
        disturbance and the diagnostics when recorded (else None), diagnostic labels from
        the first layout label (comma-separated, as the controller node writes it).

    Raises
    ------
    AnalysisError
        As :func:`read_bag`; wrong array sizes; a gap in the sample stamps; counts that
        disagree by more than max_tail.
    """
    if data is None:
        data = read_bag(path, TRACE_REQUIRED_TOPICS + TRACE_OPTIONAL_TOPICS,
                        required=TRACE_REQUIRED_TOPICS)
    try:
        return _with_truth(data, _read_trace(path, scenario, controller, max_tail, data,
                                             alignment, observer_used))
    except AnalysisError as error:
        raise with_warnings(error, data.warnings) from None


def _with_truth(data, trace):
    """The trace with the true state of the ground-truth topics, when the bag has them.

    The sensors' values move to ``measured_*``. The true joint states are matched to the
    trace's samples by stamp; the true motor states pair with them by order, as arm_sim
    publishes the two together (as /joint_states and /motor_states).
    """
    present = [t for t in (TOPIC_TRUE_JOINT_STATES, TOPIC_TRUE_MOTOR_STATES) if t in data]
    if not present:
        return trace
    if len(present) == 1:
        other = ({TOPIC_TRUE_JOINT_STATES, TOPIC_TRUE_MOTOR_STATES} - set(present)).pop()
        raise AnalysisError(f'the bag has {present[0]} but not {other}: the true state needs '
                            'both')
    truth = data[TOPIC_TRUE_JOINT_STATES]
    names = list(trace.joint_names)
    if list(truth.names) != names:
        raise AnalysisError(f'{TOPIC_TRUE_JOINT_STATES} names the joints {list(truth.names)}, '
                            f'{TOPIC_JOINT_STATES} {names}: expected the same joints')
    k = trace.time.size
    stamps = data[TOPIC_JOINT_STATES].fields['stamp_ns'][:k]
    motors = _per_sample(data, TOPIC_TRUE_MOTOR_STATES, (2, len(names)), 'quantity 2 x joint')
    paired = min(len(truth), motors.shape[0])
    true_stamps = truth.fields['stamp_ns'][:paired]
    index = np.minimum(np.searchsorted(true_stamps, stamps), max(paired - 1, 0))
    found = true_stamps[index] == stamps if paired else np.zeros(k, bool)
    if not found.all():
        i = int(np.argmin(found))
        raise AnalysisError(
            f'{TOPIC_TRUE_JOINT_STATES} (with {TOPIC_TRUE_MOTOR_STATES}) has no message for '
            f'the sample at {stamps[i] * 1e-9:.9f} s (message {i} of {TOPIC_JOINT_STATES}): '
            'the true state cannot be evaluated')
    trace.measured_position, trace.measured_velocity, trace.measured_current = (
        trace.position, trace.velocity, trace.current)
    trace.position = truth.fields['position'][index]
    trace.velocity = truth.fields['velocity'][index]
    trace.current = motors[index, 0, :].copy()
    return trace


def _read_trace(path, scenario, controller, max_tail, data, alignment, observer_used=True):
    missing = [t for t in TRACE_REQUIRED_TOPICS if t not in data]
    if missing:
        raise AnalysisError(f'bag {str(path)!r} has no messages on {missing[0]} (needed)')
    joints = data[TOPIC_JOINT_STATES]
    names = joints.names
    n = len(names)
    if n == 0:
        raise AnalysisError(f'{TOPIC_JOINT_STATES}: messages name no joints')
    # A realtime recording may have lost samples mid-run (the recorder outrun): aligned by
    # log time, and the run is marked not valid (document.run_validity).
    _, lost = _check_stamps(joints.fields['stamp_ns'], TOPIC_JOINT_STATES,
                            gaps=alignment != 'order')

    arrays = {
        TOPIC_MOTOR_STATES: _per_sample(data, TOPIC_MOTOR_STATES, (2, n),
                                        'quantity 2 x joint'),
        TOPIC_REFERENCE: _per_sample(data, TOPIC_REFERENCE, (4, n), 'derivative 4 x joint'),
        TOPIC_TRUE_DISTURBANCES: _per_sample(data, TOPIC_TRUE_DISTURBANCES, (2, n),
                                             'channel 2 x joint'),
    }
    if TOPIC_ESTIMATED_DISTURBANCES in data and observer_used:
        arrays[TOPIC_ESTIMATED_DISTURBANCES] = _per_sample(
            data, TOPIC_ESTIMATED_DISTURBANCES, (2, n), 'channel 2 x joint')
    labels = []
    if TOPIC_CONTROLLER_DIAGNOSTICS in data:
        diagnostics = data[TOPIC_CONTROLLER_DIAGNOSTICS]
        values = diagnostics.fields['data']
        total = values.reshape(values.shape[0], -1).shape[1]
        if total % n:
            raise AnalysisError(f'{TOPIC_CONTROLLER_DIAGNOSTICS}: {total} values per message '
                                f'is not a multiple of {n} joints')
        m = total // n
        arrays[TOPIC_CONTROLLER_DIAGNOSTICS] = _per_sample(
            data, TOPIC_CONTROLLER_DIAGNOSTICS, (m, n), 'signal x joint')
        first_label = diagnostics.dims[0][0] if diagnostics.dims else ''
        candidates = first_label.split(',') if first_label else []
        labels = candidates if len(candidates) == m else []

    # A command from another publisher, of a length or with values the plant rejects, was
    # never applied: left out (issue 13, defect 1). What was applied is /motor_states row 1.
    commands, command_log_ns, rejected, strays = accepted_commands(data, n)
    if rejected:
        _warn(data.warnings, f'bag {str(data.source.path)!r}: {rejected} commands the plant '
              'rejected (wrong length / non-finite) were left out')
    if strays:
        _warn(data.warnings, f'bag {str(data.source.path)!r}: {strays} stray commands (no '
              "sample stamp: another publisher's, refused by the plant) were left out")
    data.rejected_commands = rejected + strays
    arrays[TOPIC_COMMANDS] = commands
    log_times = {topic: data[topic].log_time_ns for topic in arrays}
    log_times[TOPIC_COMMANDS] = command_log_ns

    counts = {TOPIC_JOINT_STATES: len(joints)}
    counts.update({topic: values.shape[0] for topic, values in arrays.items()})
    # Commands beyond one per sample (a stray publisher's) are no sign of a realtime run.
    counts[TOPIC_COMMANDS] = min(counts[TOPIC_COMMANDS], len(joints))
    if alignment not in ('auto', 'order', 'time'):
        raise AnalysisError(f'alignment: expected auto, order or time, got {alignment!r}')
    if lost:
        data.lost_samples = lost
        _warn(data.warnings, f'bag {str(data.source.path)!r}: the recording lost {lost} '
              f'samples mid-run (gaps in the {TOPIC_JOINT_STATES} stamps); the metrics cover '
              f'the {len(joints)} recorded ones')
    if alignment == 'time' or lost or (alignment == 'auto' and any(
            abs(count - counts[TOPIC_JOINT_STATES]) > max_tail for count in counts.values())):
        return _time_aligned_trace(data, joints, arrays, log_times, labels, scenario,
                                   controller, max_tail)
    k = align_counts(counts, TOPIC_JOINT_STATES, max_tail)
    cut = {topic: count - k for topic, count in counts.items() if count != k}
    if cut:
        _warn(data.warnings, f'bag {str(data.source.path)!r}: run cut to {k} samples; '
              'dropped the last ' + ', '.join(f'{c} of {t}' for t, c in sorted(cut.items())))

    # The command of sample k is the voltage applied over [t_k, t_k+1] (row 1 of sample k+1,
    # bit for bit what the plant took); the last sample's, never applied, is the newest
    # command. So a stray command, even one the plant took, cannot shift the others.
    motors = arrays[TOPIC_MOTOR_STATES]
    command = np.empty((k, n))
    applied = motors[1:k + 1, 1, :]
    command[:applied.shape[0]] = applied
    command[applied.shape[0]:] = commands[-1]
    applied_voltage = None
    if TOPIC_TRUE_JOINT_STATES in data:
        # A realistic plant's drive applies what its supply, current limit and slew rate
        # allow: the command is the controller's (one per sample, in order), the applied
        # voltage is kept beside it (the last sample's was never applied), as offline.
        applied_voltage = command
        applied_voltage[applied.shape[0]:] = np.nan
        command = commands[:k].copy()
    stamps = joints.fields['stamp_ns'][:k]
    ee_position, ee_reference = _end_effector_arrays(data, k)
    estimate = arrays.get(TOPIC_ESTIMATED_DISTURBANCES)
    diagnostics = arrays.get(TOPIC_CONTROLLER_DIAGNOSTICS)
    return Trace(
        time=stamps * 1e-9, joint_names=list(names),
        position=joints.fields['position'][:k], velocity=joints.fields['velocity'][:k],
        current=arrays[TOPIC_MOTOR_STATES][:k, 0, :].copy(),
        reference=arrays[TOPIC_REFERENCE][:k], command=command,
        true_disturbance=arrays[TOPIC_TRUE_DISTURBANCES][:k],
        estimated_disturbance=None if estimate is None else estimate[:k],
        diagnostics=None if diagnostics is None else diagnostics[:k],
        diagnostic_labels=labels, scenario=scenario, controller=controller,
        ee_position=ee_position, ee_reference=ee_reference, applied_voltage=applied_voltage)


def _end_effector_arrays(data, k, stamps=None):
    """(ee_position, ee_reference), (k, 2, 3) m each, when the bag has all three topics.

    The poses come from arm_sim with every sample, so they align by order; the reference
    comes from trajectory_gen with every /reference: by order too, or, given the samples'
    ``stamps`` (ns, a realtime run), the newest one logged at or before each stamp.
    """
    topics = (TOPIC_LEFT_EE_POSE, TOPIC_RIGHT_EE_POSE, TOPIC_EE_REFERENCE)
    if not all(topic in data for topic in topics):
        return None, None
    counts = [len(data[topic]) for topic in (topics if stamps is None else topics[:2])]
    if min(counts) < k:
        _warn(data.warnings, f'end-effector topics hold {min(counts)} of {k} samples: '
              'end-effector metrics left out')
        return None, None
    position = np.empty((k, 2, 3))
    for row, topic in enumerate(topics[:2]):
        for i, message in enumerate(data[topic].messages[:k]):
            point = message.pose.position
            position[i, row] = (point.x, point.y, point.z)
    reference = _per_sample(data, TOPIC_EE_REFERENCE, (2, 3), 'arm 2 x axis 3')
    if stamps is None:
        return position, reference[:k]
    return position, _newest_logged(data[TOPIC_EE_REFERENCE].log_time_ns, reference, stamps)


def _newest_logged(log_time_ns, values, stamps):
    """values[i] of the newest message logged at or before each stamp (the first, before)."""
    index = np.clip(np.searchsorted(log_time_ns, stamps, side='right') - 1, 0,
                    log_time_ns.size - 1)
    return values[index]


def _time_aligned_trace(data, joints, arrays, log_times, labels, scenario, controller,
                        max_tail):
    """A Trace whose samples take each topic's newest message logged by their stamp."""
    stamps = joints.fields['stamp_ns']
    # Motor states are published with the sample, so they align exactly: row 1 of sample
    # k + 1 is the voltage applied over [t_k, t_k+1]; the last sample keeps the command held.
    motors = arrays[TOPIC_MOTOR_STATES]
    k = min(motors.shape[0], stamps.size)
    if max(motors.shape[0], stamps.size) - k > max_tail:
        raise AnalysisError(f'{TOPIC_MOTOR_STATES} has {motors.shape[0]} messages but '
                            f'{TOPIC_JOINT_STATES} has {stamps.size}: both come from arm_sim '
                            'with every sample, so the bag lost messages')
    if k != stamps.size or k != motors.shape[0]:
        # The plant (or the recorder) stopped between the two messages of its last sample,
        # unless the motor states were lost mid-run: those after the loss then belong to
        # the next sample, and are logged one sample later than before it.
        period = int(np.median(np.diff(stamps)))
        late = log_times[TOPIC_MOTOR_STATES][:k] - stamps[:k]
        if k >= 4 and np.median(late[k // 2:]) - np.median(late[:k // 2]) >= period / 2:
            raise AnalysisError(
                f'{TOPIC_MOTOR_STATES} has {motors.shape[0]} messages but '
                f'{TOPIC_JOINT_STATES} has {stamps.size}, and the later ones are logged a '
                'sample late: the bag lost messages mid-run, not at its end')
        longer = TOPIC_JOINT_STATES if stamps.size > k else TOPIC_MOTOR_STATES
        _warn(data.warnings, f'bag {str(data.source.path)!r}: run cut to {k} samples, the '
              f'last complete one; dropped the last {abs(stamps.size - motors.shape[0])} of '
              f'{longer}')
        stamps, motors = stamps[:k], motors[:k]
        joints = dataclasses.replace(joints, log_time_ns=joints.log_time_ns[:k], fields={
            key: values[:k] for key, values in joints.fields.items()})
    if data.lost_samples:
        # Paired by order only if both topics lost the same samples: the plant publishes a
        # sample's two messages together, so each pair is logged within a sample period.
        period = int(np.median(np.diff(stamps)))
        apart = np.abs(log_times[TOPIC_MOTOR_STATES][:k] - joints.log_time_ns[:k])
        if apart.size and int(apart.max()) >= period:
            i = int(np.argmax(apart >= period))
            raise AnalysisError(
                f'the recording lost samples of {TOPIC_JOINT_STATES} and {TOPIC_MOTOR_STATES} '
                f'apart (message {i} of each logged {apart[i] * 1e-9:.6f} s apart): the '
                'states cannot be paired')
    aligned = {topic: _newest_logged(log_times[topic], values, stamps)
               for topic, values in arrays.items()}
    command = np.vstack((motors[1:, 1, :], aligned[TOPIC_COMMANDS][-1:]))
    _warn(data.warnings, f'bag {str(data.source.path)!r}: topics have different counts '
          '(a realtime run): samples aligned by log time, command = the applied voltage')
    estimate = aligned.get(TOPIC_ESTIMATED_DISTURBANCES)
    diagnostics = aligned.get(TOPIC_CONTROLLER_DIAGNOSTICS)
    ee_position, ee_reference = _end_effector_arrays(data, stamps.size, stamps)
    return Trace(
        time=stamps * 1e-9, joint_names=list(joints.names), position=joints.fields['position'],
        velocity=joints.fields['velocity'], current=motors[:, 0, :].copy(),
        reference=aligned[TOPIC_REFERENCE], command=command,
        true_disturbance=aligned[TOPIC_TRUE_DISTURBANCES], estimated_disturbance=estimate,
        diagnostics=diagnostics, diagnostic_labels=labels, scenario=scenario,
        controller=controller, ee_position=ee_position, ee_reference=ee_reference)


def sample_period_of(data):
    """The sample period in s: the step of the /joint_states stamps (on a uniform grid)."""
    period_ns, _ = _check_stamps(data[TOPIC_JOINT_STATES].fields['stamp_ns'],
                                 TOPIC_JOINT_STATES, gaps=True)
    return period_ns * 1e-9
