"""The scenario's ``realism`` section: profile, seed, plant overrides, model error (ROS-free).

A scenario may hold a section ``realism`` (read by the runners, as ``experiment``; no node
reads it). It changes the ``arm_sim`` section only: the observer and the controller keep
the nominal model of their own sections. Keys (dotted, or nested maps as rcl reads them):

``profile``
    ``ideal`` (default: the arm_sim section as written, bit for bit) or ``realistic``
    (arm_sim's documented realistic defaults, ``arm_sim.realism_defaults``, plus model
    error drawn in :data:`REALISTIC_RANGES`).
``seed``
    Integer >= 0 (default 0): arm_sim's ``seed`` (its sensor noise) and the model-error
    draw.
``arm_sim.<name>``
    A realism parameter of arm_sim (``friction.*``, ``drive.*``, ``sensor.*``), replacing
    the profile's value.
``model_error.<parameter>``
    The relative error e per joint (one value for every joint): the plant's true value is
    nominal x (1 + e).
``model_error_range.<parameter>``
    Half-width r per joint: e is drawn uniformly in [-r, r] from the seed, in a stream of
    its own per parameter (:func:`model_error_stream`), so neither the plant's noise nor
    another parameter's draw changes it. Replaces the profile's range; 0 turns it off.

The parameters with a model error: :data:`MODEL_ERROR_PARAMETERS` (those the plant has).
``friction.breakaway`` takes ``friction.coulomb``'s error unless given its own, so the
breakaway stays at or above the Coulomb level.
"""

import argparse
from dataclasses import dataclass, field
import zlib

import numpy as np

from absmc_common.parameters import Param, ParameterError, per_joint, short_repr, validate
from absmc_experiment.errors import ExperimentError

SECTION = 'realism'
PROFILES = ('ideal', 'realistic')
# arm_sim parameters the section may override: the plant's non-idealities.
REALISM_GROUPS = ('friction.', 'drive.', 'sensor.')
OVERRIDE_PREFIX = 'arm_sim.'
ERROR_PREFIX = 'model_error.'
RANGE_PREFIX = 'model_error_range.'

# Parameters that may carry a model error. motor.Mt is the single-joint plants' inertia;
# the dual arm's comes from its URDF plus gear_ratio^2 x dual_arm.rotor_inertia.
MODEL_ERROR_PARAMETERS = ('motor.Kt', 'motor.Mt', 'motor.B', 'motor.N', 'motor.R',
                          'motor.Kb', 'motor.L', 'dual_arm.rotor_inertia', 'friction.coulomb',
                          'friction.breakaway')
# The realistic profile's half-widths (docs/robot.md, Realistic plant: +-10 to 30 % on inertia,
# friction, R, L, Kb). Inertia 20 %: payload and CAD error; viscous and Coulomb friction
# 30 %: harmonic-drive friction varies with temperature and wear by that much; R 10 %:
# copper's 0.39 %/K over +-25 K; L, Kb, Kt 10 %: datasheet tolerance.
_COMMON_RANGES = {'motor.B': 0.3, 'friction.coulomb': 0.3, 'motor.R': 0.1, 'motor.L': 0.1,
                  'motor.Kb': 0.1, 'motor.Kt': 0.1}
REALISTIC_RANGES = {
    'single_joint': dict(_COMMON_RANGES, **{'motor.Mt': 0.2}),
    'dual_arm': dict(_COMMON_RANGES, **{'dual_arm.rotor_inertia': 0.2}),
}
# Parameters a plant does not use, so that an error on them would change nothing.
NO_EFFECT = {
    'dual_arm': {'motor.Mt': 'its inertia is the URDF plus gear_ratio^2 x '
                 'dual_arm.rotor_inertia', 'motor.N': 'its gravity is the multibody model'},
    'single_joint': {'dual_arm.rotor_inertia': 'its inertia is motor.Mt'},
}
# e in (-1, ...): a true parameter stays positive.
ERROR_LOW, ERROR_HIGH = -0.9, 9.0
RANGE_HIGH = 0.9
# The model error's streams: SeedSequence(seed, spawn_key=(MODEL_ERROR_KEY, crc32(name))),
# apart from any stream arm_sim spawns from its seed (small spawn keys).
MODEL_ERROR_KEY = 0x4D4F44454C   # 'MODEL'

BASE_PARAMETERS = [
    Param('profile', 'ideal', 'realism preset: ideal = the arm_sim section as written; '
          'realistic = the documented realistic plant with model error', choices=PROFILES),
    Param('seed', 0, 'seed of every random element of the run (sensor noise, model error)',
          low=0, high=2**63 - 1),
]


def model_error_stream(seed, name):
    """The numpy Generator of one parameter's model error (independent of everything else)."""
    sequence = np.random.SeedSequence(int(seed),
                                      spawn_key=(MODEL_ERROR_KEY, zlib.crc32(name.encode())))
    return np.random.default_rng(sequence)


def draw_model_errors(seed, ranges, joint_count):
    """Relative errors e drawn uniformly in [-r, r], per joint.

    Parameters
    ----------
    seed : int
        The run's seed.
    ranges : dict
        Parameter name -> half-width r, shape (n,) or one value.
    joint_count : int
        n.

    Returns
    -------
    dict
        Parameter name -> e, ndarray of shape (n,).
    """
    errors = {}
    for name, half_width in ranges.items():
        r = per_joint(half_width, name, joint_count)
        errors[name] = model_error_stream(seed, name).uniform(-1.0, 1.0, joint_count) * r
    return errors


def override_names(arm_specs):
    """arm_sim parameters the section may override (REALISM_GROUPS), sorted."""
    return sorted(p.name for p in arm_specs if p.name.startswith(REALISM_GROUPS))


def plant_kind(arm_values):
    """'dual_arm' or 'single_joint': which table of REALISTIC_RANGES applies."""
    return 'dual_arm' if arm_values.get('plant_type') == 'dual_arm' else 'single_joint'


@dataclass
class Realism:
    """A resolved realism section.

    Attributes
    ----------
    profile : str
        'ideal' or 'realistic'.
    seed : int
        The run's seed.
    overrides : dict
        arm_sim realism parameter -> value before model error (the profile's, then the
        section's).
    model_error : dict
        Parameter -> e per joint (list, n), given or drawn.
    ranges : dict
        Parameter -> half-width per joint (list, n), for the drawn ones.
    arm_sim_values : dict
        arm_sim parameter -> value to set over the scenario's arm_sim section (empty for
        the ideal plant as written).
    """

    profile: str = 'ideal'
    seed: int = 0
    overrides: dict = field(default_factory=dict)
    model_error: dict = field(default_factory=dict)
    ranges: dict = field(default_factory=dict)
    arm_sim_values: dict = field(default_factory=dict)

    @property
    def ideal(self):
        """True when the plant is the arm_sim section as written (no realism at all)."""
        return self.profile == 'ideal' and not self.overrides and not self.model_error

    def document(self):
        """The ``realism`` entry of metrics.json (JSON-serialisable)."""
        return {'profile': self.profile, 'seed': self.seed,
                'arm_sim': dict(self.overrides),
                'model_error': {k: list(v) for k, v in self.model_error.items()},
                'model_error_ranges': {k: list(v) for k, v in self.ranges.items()}}


def _validated_section(section, arm_specs, joint_count, where):
    """(base values, overrides, given errors, given ranges) of a raw section; one-line errors."""
    by_name = {p.name: p for p in arm_specs}
    allowed = override_names(arm_specs)
    base, overrides, errors, ranges = {}, {}, {}, {}
    for key, value in section.items():
        if key.startswith(OVERRIDE_PREFIX):
            name = key[len(OVERRIDE_PREFIX):]
            if name not in allowed:
                raise ExperimentError(
                    f'{where}unknown key {key!r}; expected arm_sim.<name> for one of: '
                    + (', '.join(allowed) or 'none (this arm_sim has no realism parameters)'))
            overrides[name] = validate([by_name[name]], {name: value},
                                       where + OVERRIDE_PREFIX)[name]
        elif key.startswith((ERROR_PREFIX, RANGE_PREFIX)):
            prefix = ERROR_PREFIX if key.startswith(ERROR_PREFIX) else RANGE_PREFIX
            name = key[len(prefix):]
            if name not in MODEL_ERROR_PARAMETERS:
                raise ExperimentError(f'{where}unknown key {key!r}; expected {prefix}<name> for '
                                      'one of: ' + ', '.join(MODEL_ERROR_PARAMETERS))
            low, high = (ERROR_LOW, ERROR_HIGH) if prefix == ERROR_PREFIX else (0.0, RANGE_HIGH)
            spec = Param(key, [0.0], 'relative model error', low=low, high=high)
            checked = validate([spec], {key: value}, where)[key]
            try:
                array = per_joint(checked, where + key, joint_count)
            except ParameterError as error:
                raise ExperimentError(str(error)) from None
            (errors if prefix == ERROR_PREFIX else ranges)[name] = array
        elif key in ('profile', 'seed'):
            base[key] = value
        else:
            raise ExperimentError(
                f'{where}unknown key {short_repr(key)}; expected profile, seed, '
                f'{OVERRIDE_PREFIX}<name>, {ERROR_PREFIX}<name> or {RANGE_PREFIX}<name>')
    both = sorted(set(errors) & set(ranges))
    if both:
        raise ExperimentError(f'{where}{both[0]} has both {ERROR_PREFIX}{both[0]} and '
                              f'{RANGE_PREFIX}{both[0]}; expected one (a given error or a range '
                              'to draw it from)')
    return validate(BASE_PARAMETERS, base, where), overrides, errors, ranges


def realistic_defaults(arm_values, joint_names, where=''):
    """arm_sim's realistic defaults for this plant (arm_sim.realism_defaults, owner arm_sim).

    Raises
    ------
    ExperimentError
        When this arm_sim has no realistic defaults.
    """
    try:
        from arm_sim.realism_defaults import realistic_parameters
    except ImportError:
        raise ExperimentError(f'{where}profile realistic: this arm_sim has no '
                              'arm_sim.realism_defaults.realistic_parameters') from None
    return dict(realistic_parameters(arm_values, list(joint_names)))


def resolve(section, arm_values, joint_names, arm_specs, where='', profile=None, seed=None):
    """Resolve a realism section against the validated arm_sim values.

    Parameters
    ----------
    section : dict
        The raw section (dotted name -> value); empty when the scenario has none.
    arm_values : dict
        Validated arm_sim parameters (the nominal plant as written).
    joint_names : list of str
        n joint names.
    arm_specs : sequence of Param
        arm_sim's parameter specifications (arm_sim.config.PARAMETERS).
    where : str
        Prefix of messages (file and section).
    profile, seed : optional
        Command-line overrides of the section's profile and seed.

    Returns
    -------
    Realism

    Raises
    ------
    ExperimentError
        One line, for an unknown key, a wrong type or range, or a parameter the plant lacks.
    """
    n = len(joint_names)
    try:
        base, overrides, errors, ranges = _validated_section(section, arm_specs, n, where)
        cli = {}
        if profile is not None:
            cli['profile'] = profile
        if seed is not None:
            cli['seed'] = seed
        if cli:
            base = validate(BASE_PARAMETERS, dict(base, **cli), where)
    except ParameterError as error:
        raise ExperimentError(str(error)) from None
    realism = Realism(profile=base['profile'], seed=base['seed'])
    values = dict(arm_values)
    if realism.profile == 'realistic':
        realism.overrides.update(realistic_defaults(arm_values, joint_names, where))
        table = REALISTIC_RANGES[plant_kind(arm_values)]
        ranges = dict({k: per_joint(v, k, n) for k, v in table.items()
                       if k in arm_values and k not in errors}, **ranges)
    realism.overrides.update(overrides)
    values.update(realism.overrides)
    kind = plant_kind(arm_values)
    for name in sorted(set(errors) | set(ranges)):
        if name not in values:
            raise ExperimentError(f'{where}model error on {name}: this arm_sim has no such '
                                  'parameter')
        if name in NO_EFFECT[kind]:
            raise ExperimentError(f'{where}model error on {name}: no effect on plant_type '
                                  f'{arm_values.get("plant_type")!r} ({NO_EFFECT[kind][name]})')
    drawn = draw_model_errors(realism.seed, ranges, n)
    realism.ranges = {k: [float(x) for x in v] for k, v in ranges.items()}
    errors = dict(drawn, **errors)
    if ('friction.coulomb' in errors and 'friction.breakaway' not in errors
            and 'friction.breakaway' in values):
        errors['friction.breakaway'] = errors['friction.coulomb']
    realism.model_error = {k: [float(x) for x in v] for k, v in sorted(errors.items())}
    updates = dict(realism.overrides)
    for name, e in sorted(errors.items()):
        nominal = per_joint(values[name], name, n)
        updates[name] = [float(x) for x in nominal * (1.0 + e)]
    # The seed reaches arm_sim when the run is not ideal or the seed was given: an ideal
    # section without one leaves the arm_sim section exactly as written.
    if 'seed' in arm_values and (updates or 'seed' in section or seed is not None):
        updates['seed'] = realism.seed
    realism.arm_sim_values = updates
    return realism


def add_realism_arguments(parser):
    """``--realism PROFILE`` and ``--seed N`` of the runners (argparse), defaults None."""
    parser.add_argument('--realism', choices=PROFILES,
                        help="realism profile (default: the scenario's realism section, else "
                        'ideal)')
    parser.add_argument('--seed', type=_seed, help="seed of the run's random elements "
                        "(default: the scenario's realism seed, else 0)")


def _seed(text):
    """An argparse type: an integer >= 0."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f'{text!r}: expected an integer >= 0')
    return value
