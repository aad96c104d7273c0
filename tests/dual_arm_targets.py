"""The issue's dual-arm targets, one definition for the offline runs and the graph's bags.

Each function takes metrics documents (metrics.json, offline or from a bag) or traces and
asserts one target, with the figures in the message when it fails.
"""

from absmc_common import graph
from absmc_experiment.metrics import injected_estimate_error


def arm(document, side):
    return document['per_arm'][side]


def assert_exp1_within_1_mm(absmc, side):
    assert arm(absmc, side)['ee_rms_error_m'] <= 1e-3, arm(absmc, side)


def assert_exp1_10_times_better_than_pid_rc(absmc, pid_rc, side):
    a, p = arm(absmc, side)['ee_rms_error_m'], arm(pid_rc, side)['ee_rms_error_m']
    assert p >= 10.0 * a, f'{side}: pid_rc {p:.3e} m, absmc {a:.3e} m, ratio {p / a:.2f}'


def assert_exp2_left_peak_within_5_mm(document):
    assert arm(document, 'left')['ee_peak_error_disturbed_m'] <= 5e-3, arm(document, 'left')


def assert_exp2_left_recovers_within_half_a_second(scenario, document):
    times = arm(document, 'left')['recovery_time_s']
    assert len(times) == len(scenario.experiment['disturbance_windows']) == 4
    assert all(t is not None and t <= 0.5 for t in times), times


def assert_exp2_right_arm_within_10_percent(disturbed, undisturbed):
    for key in ('ee_rms_error_m', 'ee_max_error_m'):
        a, b = arm(disturbed, 'right')[key], arm(undisturbed, 'right')[key]
        assert abs(a - b) <= 0.1 * b, (key, a, b)


def assert_exp2_torque_estimated_within_10_percent(scenario, disturbed, undisturbed):
    """The NDO's estimate of the 2 N*m step on left_joint_2 (as D2 = torque/Mt), from 0.2 s
    after the step to its end, against the same run without it (traces)."""
    joint = 'left_joint_2'
    mt = scenario.nodes[graph.NODE_OBSERVER]['model.Mt'][scenario.joint_names.index(joint)]
    error = injected_estimate_error(disturbed, undisturbed, joint, 2.0 / mt, 4.2, 5.999)
    assert error <= 0.1, error


def assert_exp3_waypoints_within_2_mm(document):
    for side in ('left', 'right'):
        metrics = arm(document, side)
        # start hold (from 1 s), the 5 stops and the final hold of the box_carry path
        assert len(metrics['waypoint_errors_m']) >= 5, metrics
        assert metrics['waypoint_error_max_m'] <= 2e-3, metrics
