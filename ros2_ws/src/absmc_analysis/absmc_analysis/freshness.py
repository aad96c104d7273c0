"""Which state each applied command was computed from, read off a bag (exact).

A realtime sample k is fresh when the voltage the plant applied over [t_k, t_k+1] was
computed from x_k. The plant's own count (arm_sim's ``command_in_time_ratio``) can only
see that some command arrived after it published x_k: a command carries no stamp
(Float64MultiArray), so a late one computed from x_k-1 counts too. The controller's
diagnostics, published with every command, identify the state: their first row is
q - y_d (ABSMC's ``s1``) or y_d - q (PID + RC's ``error``) of the state and reference the
command came from. For every sample k the applied voltage (row 1 of /motor_states at
k + 1, which arm_sim reports bit for bit) is looked up among the recorded commands, and
the diagnostics of those with the same bits are compared with that signal of sample k,
bit for bit (the same float64 subtraction of the same recorded values).
"""

import numpy as np

from absmc_analysis.errors import AnalysisError
from absmc_common.graph import TOPIC_COMMANDS, TOPIC_CONTROLLER_DIAGNOSTICS
from absmc_common.graph import TOPIC_JOINT_STATES, TOPIC_MOTOR_STATES, TOPIC_REFERENCE

# First diagnostic label -> the sign of q in it (s1 = q - y_d; error = y_d - q).
TRACKING_SIGNALS = {'s1': 1.0, 'error': -1.0}
MAX_TAIL = 2    # samples by which /reference may differ from /joint_states at the end


def command_freshness(data):
    """Count the samples whose applied command was computed from the sample before.

    Parameters
    ----------
    data : absmc_analysis.bag_decode.BagData
        A bag with /joint_states, /motor_states, /reference (one message per sample), the
        commands and the controller's diagnostics.

    Returns
    -------
    dict
        ``samples`` (checked: every sample but the last), ``fresh`` (computed from that
        sample's state and reference), ``fresh_ratio``, ``unmatched`` (applied voltages
        that are no recorded command: the watchdog's 0 V, the start).

    Raises
    ------
    AnalysisError
        When a topic is missing, the diagnostics have no tracking signal, or /reference
        does not hold one message per sample.
    """
    for topic in (TOPIC_JOINT_STATES, TOPIC_MOTOR_STATES, TOPIC_REFERENCE, TOPIC_COMMANDS,
                  TOPIC_CONTROLLER_DIAGNOSTICS):
        if topic not in data:
            raise AnalysisError(f'command freshness needs {topic}, which the bag lacks')
    diagnostics = data[TOPIC_CONTROLLER_DIAGNOSTICS]
    label = diagnostics.dims[0][0].split(',')[0] if diagnostics.dims else ''
    if label not in TRACKING_SIGNALS:
        raise AnalysisError(f'{TOPIC_CONTROLLER_DIAGNOSTICS}: first signal {label!r}, '
                            f'expected one of {sorted(TRACKING_SIGNALS)}')
    sign = TRACKING_SIGNALS[label]
    joints = data[TOPIC_JOINT_STATES]
    position = joints.fields['position']
    samples, n = position.shape
    motors = data[TOPIC_MOTOR_STATES].fields['data'].reshape(-1, 2, n)
    reference = data[TOPIC_REFERENCE].fields['data'].reshape(-1, 4, n)
    # trajectory_gen answers every /clock (reliable): only the end of a run may differ.
    if abs(reference.shape[0] - samples) > MAX_TAIL or motors.shape[0] != samples:
        raise AnalysisError(f'command freshness needs one {TOPIC_REFERENCE} and '
                            f'{TOPIC_MOTOR_STATES} message per sample: {reference.shape[0]} '
                            f'and {motors.shape[0]} for {samples} samples')
    samples = min(samples, reference.shape[0])
    position, reference = position[:samples], reference[:samples]
    # The controller's commands: those the plant accepts (a stray's have no diagnostics).
    from absmc_analysis.bag_reader import accepted_commands
    commands = accepted_commands(data, n)[0]
    signal_rows = diagnostics.fields['data'].reshape(diagnostics.fields['data'].shape[0], -1,
                                                     n)[:, 0, :]
    if signal_rows.shape[0] != commands.shape[0]:
        raise AnalysisError(f'{commands.shape[0]} commands but {signal_rows.shape[0]} '
                            'diagnostics: they are published in pairs')
    by_bits = {}
    for index, command in enumerate(commands):
        by_bits.setdefault(command.tobytes(), []).append(index)
    tracking = sign * (position - reference[:, 0, :])
    fresh = unmatched = 0
    for k in range(samples - 1):
        candidates = by_bits.get(motors[k + 1, 1].tobytes())
        if candidates is None:
            unmatched += 1
            continue
        fresh += any(np.array_equal(signal_rows[i], tracking[k]) for i in candidates)
    checked = samples - 1
    return {'samples': checked, 'fresh': fresh,
            'fresh_ratio': fresh / checked if checked > 0 else float('nan'),
            'unmatched': unmatched}
