"""Metrics of a recorded run, in the schema of the offline runner's metrics.json (ROS-free).

:func:`metrics_from_bag` reads the bag with :func:`absmc_analysis.bag_reader.read_trace`
and builds its document with :func:`absmc_experiment.document.metrics_document`, the builder
the offline runner uses, with ``source = 'bag'``, so the two can be compared key by key.
"""

import dataclasses

from absmc_analysis.bag_reader import read_bag, read_trace, sample_period_of, with_warnings
from absmc_analysis.bag_reader import TRACE_OPTIONAL_TOPICS, TRACE_REQUIRED_TOPICS
from absmc_analysis.errors import AnalysisError
from absmc_analysis.freshness import command_freshness
from absmc_analysis.parameter_changes import format_changes, parameter_changes
from absmc_common.graph import PLANT_STATUS_LABELS, TOPIC_PARAMETER_CHANGES, TOPIC_PLANT_STATUS
from absmc_experiment.document import invalid_run_code, metrics_document, plant_status_warnings
from absmc_experiment.document import write_document
from absmc_experiment.errors import ExperimentError
from absmc_experiment.metrics import format_summary

# What a bag's metrics document reads: the trace's topics, the plant status and the
# parameter changes.
BAG_METRICS_TOPICS = (tuple(TRACE_REQUIRED_TOPICS) + tuple(TRACE_OPTIONAL_TOPICS)
                      + (TOPIC_PLANT_STATUS, TOPIC_PARAMETER_CHANGES))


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
                     uses_observer=None, max_tail=2, experiment=None, realism=None):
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
    realism : dict, optional
        The realism document of the run's plant when it is not ideal.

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
        absmc_common.graph.TOPIC_PLANT_STATUS; None, with a bag warning, when not recorded);
        ``parameter_changes`` (absmc_analysis.parameter_changes) only when the run had any.

    Raises
    ------
    AnalysisError
        For an unreadable bag, a missing topic, misaligned topics.
    absmc_experiment.errors.ExperimentError
        For a window with fewer than two samples (AnalysisError when the bag has warnings).
    """
    data = read_bag(bag_path, BAG_METRICS_TOPICS, required=TRACE_REQUIRED_TOPICS)
    if uses_observer is None:
        uses_observer = controller_uses_observer(controller)
    trace = read_trace(bag_path, scenario_name, controller, max_tail=max_tail, data=data,
                       observer_used=uses_observer is not False)
    return bag_document(data, trace, evaluation_start, scenario_name, uses_observer,
                        experiment, realism)


def bag_document(data, trace, evaluation_start, scenario_name, uses_observer=None,
                 experiment=None, realism=None):
    """The metrics document of a bag already read (:func:`metrics_from_bag`'s, and report's).

    Parameters
    ----------
    data : absmc_analysis.bag_decode.BagData
        The bag, read with BAG_METRICS_TOPICS.
    trace : Trace
        ``read_trace`` of it.
    evaluation_start, scenario_name, uses_observer, experiment, realism
        As :func:`metrics_from_bag`.
    """
    if uses_observer is None:
        uses_observer = controller_uses_observer(trace.controller)
    if uses_observer is False:
        trace = dataclasses.replace(trace, estimated_disturbance=None)
    extra = {
        'samples': int(trace.time.size),
        'bag_warnings': list(data.warnings),
        # Recorded commands the plant rejected (wrong length, non-finite): not evaluated.
        'commands_left_out': data.rejected_commands,
        # Samples the recording lost mid-run (realtime): the metrics cover the others.
        'samples_lost': data.lost_samples,
    }
    # ros2 param set during the run: only when there were any (other documents unchanged).
    changes = parameter_changes(data, sample_period_of(data))
    if changes:
        extra['parameter_changes'] = changes
    lost = ([f'the recording lost {data.lost_samples} samples mid-run: the metrics cover '
             f'{trace.time.size} of {trace.time.size + data.lost_samples}']
            if data.lost_samples else [])
    try:
        document = metrics_document(trace, evaluation_start, sample_period_of(data),
                                    scenario_name, 'bag', experiment,
                                    recorded_plant_status(data), realism, extra, lost)
    except ExperimentError as error:
        raise with_warnings(error, data.warnings) from None   # a cut bag explains an error
    if document['plant_status'] is None:
        document['bag_warnings'].append(f'no plant status recorded ({TOPIC_PLANT_STATUS})')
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

    Via absmc_experiment; realism is the document of a scenario whose plant is not the ideal
    one as written (absmc_experiment.realism), else None.
    """
    try:
        from absmc_experiment.scenario import Scenario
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
                                        experiment=experiment, realism=realism)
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
    for line in format_changes(document.get('parameter_changes', [])):
        print(f'parameter change: {line}')
    if args.out:
        print(f'bag_metrics: wrote {args.out}')
    return invalid_run_code(document, 'bag_metrics')


if __name__ == '__main__':
    raise SystemExit(main())
