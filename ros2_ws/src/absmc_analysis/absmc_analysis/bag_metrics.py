"""Metrics of a recorded run, in the schema of the offline runner's metrics.json (ROS-free).

:func:`metrics_from_bag` reads the bag with :func:`absmc_analysis.bag_reader.read_trace`
(lockstep alignment by message order) and returns the document that
``absmc_bringup.offline.metrics_document`` gives for the same run, with ``source = 'bag'``,
so the two can be compared key by key.
"""

from absmc_analysis.bag_reader import read_bag, read_trace, sample_period_of, with_warnings
from absmc_analysis.bag_reader import TRACE_OPTIONAL_TOPICS, TRACE_REQUIRED_TOPICS
from absmc_analysis.errors import AnalysisError
from absmc_analysis.freshness import command_freshness
from absmc_analysis.metrics import ARM_METRIC_UNITS, compute_metrics, format_summary
from absmc_analysis.metrics import METRIC_UNITS
from absmc_common.graph import PLANT_STATUS_LABELS, TOPIC_PLANT_STATUS


def plant_status_document(status):
    """The ``plant_status`` and ``physical_range`` entries of a metrics document.

    Parameters
    ----------
    status : dict or None
        The plant's counters keyed by absmc_common.graph.PLANT_STATUS_LABELS (None: not
        known, an older bag).

    Returns
    -------
    dict
        ``plant_status`` (the counters, or None) and ``physical_range``: ``ok`` (no sample
        out of the plant's physical range: a non-finite state, a current above its bound,
        a joint beyond its limits), ``out_of_range_samples`` and ``limited_commands``
        (commands beyond the drive's command limit), or None when the status is unknown;
        ``validity``: ``ok`` and ``reasons`` (one line each: why the metrics do not
        describe the controller on a physical drive, see :func:`run_validity`), or None
        when the status is unknown.
    """
    if status is None:
        return {'plant_status': None, 'physical_range': None, 'validity': None}
    out = int(status['out_of_range_samples'])
    reasons = run_validity(status)
    return {'plant_status': dict(status),
            'physical_range': {'ok': out == 0, 'out_of_range_samples': out,
                               'limited_commands': int(status['limited_commands'])},
            'validity': {'ok': not reasons, 'reasons': reasons}}


# A realtime run whose watchdog held 0 V for more than this share of its samples evaluates
# the watchdog, not the controller (a healthy run has none: command_timeout is 50 samples).
MAX_WATCHDOG_SHARE = 0.01


def run_validity(status):
    """Why a run's metrics do not describe its controller on a physical drive.

    Parameters
    ----------
    status : dict
        The plant's counters keyed by absmc_common.graph.PLANT_STATUS_LABELS.

    Returns
    -------
    list of str
        Empty for a valid run; else one line per reason: samples out of the physical
        range, the watchdog holding from the start or for more than MAX_WATCHDOG_SHARE of
        the samples, a status that does not cover the end of the run.
    """
    reasons = []
    samples = max(float(status['samples']), 1.0)
    if status['out_of_range_samples']:
        reasons.append(f'{status["out_of_range_samples"]:g} samples out of the physical range')
    if status.get('watchdog_from_start'):
        reasons.append('the watchdog held 0 V from the start (no command ever arrived)')
    elif status['watchdog_samples'] > MAX_WATCHDOG_SHARE * samples:
        reasons.append(f'the watchdog held 0 V in {status["watchdog_samples"]:g} of '
                       f'{samples:g} samples (more than {MAX_WATCHDOG_SHARE:.0%})')
    if not status.get('complete'):
        reasons.append('the run was cut: the plant status of its end was not recorded')
    return reasons


def plant_status_warnings(document):
    """One line per plant anomaly of a metrics document (out of range, limited, strays)."""
    status, physical = document.get('plant_status'), document.get('physical_range')
    if status is None:
        return []
    lines = []
    if not physical['ok']:
        lines.append(f'the plant left its physical range in {physical["out_of_range_samples"]}'
                     ' samples: the results are not those of a physical drive')
    counts = (('limited_commands', 'commands beyond the command limit (limited)'),
              ('stray_commands', 'stray commands refused (another publisher)'),
              ('rejected_commands', 'malformed commands rejected'))
    for key, text in counts:
        if status.get(key):
            lines.append(f'{text}: {status[key]:g}')
    if status.get('watchdog_from_start'):
        lines.append('the watchdog held 0 V from the start of the run')
    elif status.get('watchdog_samples'):
        lines.append(f'the watchdog held 0 V in {status["watchdog_samples"]:g} samples '
                     '(commands stopped for longer than command_timeout)')
    if not status.get('complete'):
        lines.append('the plant status of the end of the run was not recorded: its counters '
                     f'cover {status["samples"]:g} samples')
    return lines


def recorded_plant_status(data):
    """The last plant status of a read bag (BagData) as a dict, or None when it has none."""
    if TOPIC_PLANT_STATUS not in data:
        return None
    values = data[TOPIC_PLANT_STATUS].fields['data']
    values = values.reshape(values.shape[0], -1)
    if values.shape[0] == 0 or values.shape[1] != len(PLANT_STATUS_LABELS):
        return None
    return dict(zip(PLANT_STATUS_LABELS, (float(v) for v in values[-1])))


def controller_uses_observer(controller):
    """Whether a controller type feeds on the NDO estimate, or None when unknown.

    Asks absmc_controller (a controller built from its default parameters) when that
    package is importable; absmc_analysis does not depend on it otherwise.
    """
    try:
        from absmc_common.parameters import validate
        from absmc_controller.controllers import build_controller, PARAMETERS
    except ImportError:
        return None
    try:
        values = validate(PARAMETERS, {})
        values['controller_type'] = controller
        return bool(build_controller(values, 1, 0.001, controller).uses_observer)
    except Exception:  # unknown type or an interface change: decide from the bag instead
        return None


def metrics_from_bag(bag_path, evaluation_start, scenario_name, controller,
                     uses_observer=None, max_tail=2, experiment=None):
    """The metrics document of a recorded lockstep run.

    Parameters
    ----------
    bag_path : str or Path
        rosbag2 directory or .mcap file.
    evaluation_start : float
        Metrics are computed over t >= evaluation_start, in s.
    scenario_name, controller : str
        Recorded in the document; controller also decides whether observer metrics are
        given.
    uses_observer : bool, optional
        Whether the controller used the NDO estimate (observer metrics are None when not,
        as in the offline document). Default: asked of absmc_controller for that controller
        type; when unknown, whether /disturbances/estimate was recorded.
    max_tail : int
        See :func:`absmc_analysis.bag_reader.read_trace`.
    experiment : dict, optional
        The scenario's experiment section: its disturbance_windows, recovery_tolerance and
        waypoint_holds shape the per_arm metrics, as offline.

    Returns
    -------
    dict
        ``scenario``, ``controller``, ``source`` ('bag'), ``sample_period`` (s, from the
        /joint_states stamps), ``window`` ([start, end] s), ``units`` (METRIC_UNITS),
        ``per_joint`` ({joint: {rms_error, max_error, itae, tv_u_per_s, rms_du_dt,
        max_abs_u, rms_u, ndo_rms_error_d2, ndo_rms_error_d3, ndo_rel_rms_d2,
        ndo_rel_rms_d3}}), plus ``samples`` (aligned samples read), ``command_freshness``
        (:func:`absmc_analysis.freshness.command_freshness`, or None when the bag cannot
        tell), ``bag_warnings``, ``commands_left_out`` (recorded commands the plant
        rejected: wrong length, non-finite or undecodable), and ``plant_status`` and
        ``physical_range`` (:func:`plant_status_document`, from the last message of
        absmc_common.graph.TOPIC_PLANT_STATUS; None, with a bag warning, when not recorded).

    Raises
    ------
    AnalysisError
        For an unreadable bag, a missing topic, misaligned topics or a window with fewer
        than two samples.
    """
    data = read_bag(bag_path, tuple(TRACE_REQUIRED_TOPICS) + tuple(TRACE_OPTIONAL_TOPICS)
                    + (TOPIC_PLANT_STATUS,), required=TRACE_REQUIRED_TOPICS)
    trace = read_trace(bag_path, scenario_name, controller, max_tail=max_tail, data=data)
    if uses_observer is None:
        uses_observer = controller_uses_observer(controller)
    if uses_observer is False:
        trace.estimated_disturbance = None
    options = {key: experiment[key] for key in (
        'disturbance_windows', 'recovery_tolerance', 'waypoint_holds') if key in experiment} \
        if experiment else {}
    try:
        metrics = compute_metrics(trace, evaluation_start, **options)
    except AnalysisError as error:
        raise with_warnings(error, data.warnings) from None   # a cut bag explains an error
    document = {
        'scenario': scenario_name,
        'controller': controller,
        'source': 'bag',
        'sample_period': sample_period_of(data),
        'window': metrics['window'],
        'units': METRIC_UNITS,
        'per_joint': metrics['per_joint'],
        'samples': int(trace.time.size),
        'bag_warnings': list(data.warnings),
        # Recorded commands the plant rejected (wrong length, non-finite): not evaluated.
        'commands_left_out': data.rejected_commands,
        # Samples the recording lost mid-run (realtime): the metrics cover the others.
        'samples_lost': data.lost_samples,
    }
    # The plant's counters (rejected, limited, stray commands; samples out of range).
    document.update(plant_status_document(recorded_plant_status(data)))
    if data.lost_samples:
        validity = document['validity'] or {'ok': False, 'reasons': []}
        validity['reasons'].append(
            f'the recording lost {data.lost_samples} samples mid-run: the metrics cover '
            f'{trace.time.size} of {trace.time.size + data.lost_samples}')
        validity['ok'] = False
        document['validity'] = validity
    if document['plant_status'] is None:
        document['bag_warnings'].append(f'no plant status recorded ({TOPIC_PLANT_STATUS})')
    # Dual-arm runs whose bag has the end-effector topics: per-arm metrics, as offline.
    if 'per_arm' in metrics:
        document['per_arm_units'] = ARM_METRIC_UNITS
        document['per_arm'] = metrics['per_arm']
    # Which state each applied command came from (1.0 in lockstep; realtime: the loop's
    # real freshness), when the controller's diagnostics were recorded.
    try:
        document['command_freshness'] = command_freshness(data)
    except AnalysisError as error:
        document['command_freshness'] = None
        document['bag_warnings'].append(f'command freshness not computed: {error}')
    return document


def _scenario_defaults(name_or_path, realism=None, seed=None):
    """(name, evaluation_start, controller, experiment, realism) of a scenario.

    Via absmc_bringup; realism is the document of a scenario whose plant is not the ideal
    one as written (absmc_bringup.realism), else None.
    """
    try:
        from absmc_bringup.scenario import Scenario
    except ImportError:
        return name_or_path, None, None, None, None
    scenario = Scenario.load(name_or_path, realism, seed)
    return (scenario.name, scenario.experiment['evaluation_start'], scenario.controller_type,
            scenario.experiment,
            None if scenario.realism.ideal else scenario.realism.document())


def main(argv=None):
    """``bag_metrics BAG [--scenario S] [--controller C] [--evaluation-start T] [--out F]``

    ``--realism P`` and ``--seed N`` (the run's, as given to prepare) record the realism.

    Exit code 0; 2 for an error (one line); 3 when the document says the run is not valid
    (written all the same); 130 after Ctrl-C (one line, no traceback).
    """
    try:
        return _main(argv)
    except KeyboardInterrupt:
        from absmc_common.cli import interrupted
        return interrupted('bag_metrics')


def _main(argv):
    import argparse
    import sys
    import warnings

    from absmc_common.errors import AbsmcError
    from absmc_common.graph import EXPERIMENT_PARAMETERS

    parser = argparse.ArgumentParser(
        prog='bag_metrics', description='Metrics of a recorded lockstep run (rosbag2/MCAP).')
    parser.add_argument('bag', help='rosbag2 directory or .mcap file')
    parser.add_argument('--scenario', default='',
                        help='scenario name or file: gives evaluation_start and controller')
    parser.add_argument('--controller', help="controller type (default: the scenario's)")
    parser.add_argument('--evaluation-start', type=float,
                        help='start of the evaluation window in s (default: from the scenario)')
    parser.add_argument('--realism', help="the run's realism profile (prepare's --realism)")
    parser.add_argument('--seed', type=int, help="the run's seed (prepare's --seed)")
    parser.add_argument('--out', help='write the metrics document to this JSON file')
    args = parser.parse_args(argv)
    try:
        name, start, controller, experiment, realism = args.scenario, None, None, None, None
        if args.scenario:
            name, start, controller, experiment, realism = _scenario_defaults(
                args.scenario, args.realism, args.seed)
        if args.evaluation_start is not None:
            start = args.evaluation_start
        if start is None:
            start = next(p.default for p in EXPERIMENT_PARAMETERS
                         if p.name == 'evaluation_start')
        controller = args.controller or controller or ''
        with warnings.catch_warnings():
            warnings.simplefilter('ignore')     # reported below, once, on one line each
            document = metrics_from_bag(args.bag, start, name, controller,
                                        experiment=experiment)
        if realism is not None:
            document['realism'] = realism
    except AbsmcError as error:
        print(f'bag_metrics: error: {error}', file=sys.stderr)
        return 2
    for text in document['bag_warnings'] + plant_status_warnings(document):
        print(f'bag_metrics: warning: {text}', file=sys.stderr)
    if args.out:
        try:
            write_document(document, args.out)
        except OSError as error:
            print(f'bag_metrics: error: cannot write {args.out!r}: {error.strerror}',
                  file=sys.stderr)
            return 2
    print(format_summary(document))
    if args.out:
        print(f'bag_metrics: wrote {args.out}')
    return invalid_run_code(document, 'bag_metrics')


def write_document(document, path):
    """Write a metrics document as JSON; a partial file is removed (OSError raised)."""
    import json
    from pathlib import Path

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        with open(path, 'w', encoding='utf-8') as stream:
            json.dump(document, stream, indent=2)
            stream.write('\n')
    except OSError:
        path.unlink(missing_ok=True)   # no half-written metrics.json left to be read
        raise


# The exit code of a metrics tool whose document says the run is not valid.
EXIT_INVALID_RUN = 3


def invalid_run_code(document, tool):
    """0, or EXIT_INVALID_RUN after one line on stderr when the run is not valid."""
    import sys

    validity = document.get('validity')
    if validity is None or validity['ok']:
        return 0
    print(f'{tool}: error: the run is not valid: ' + '; '.join(validity['reasons'])
          + ' (validity.ok is false in its metrics)', file=sys.stderr)
    return EXIT_INVALID_RUN


if __name__ == '__main__':
    raise SystemExit(main())
