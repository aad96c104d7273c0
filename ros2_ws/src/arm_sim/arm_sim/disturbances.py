"""Injected disturbances: per joint and per channel, composed from simple terms (ROS-free).

A scenario lists disturbance terms as strings, one term per string::

    '<joint> <channel> <term> key=value ...'

for example ``'joint_1 d3 sine amplitude=4.0 omega=1.0'``. Terms on the same joint and
channel add up. Channels and their units:

- ``d2``: acceleration disturbance entering x2' (rad/s²);
- ``d3``: voltage disturbance, entering x3' as -d3/L (V);
- ``torque``: external torque at the joint (N·m), entering x2' as torque/Mt in the analytic
  plant, or applied to the link in the multibody plant.

Terms (times in s, angular frequencies in rad/s, values in the channel's unit):

- ``constant value=V``
- ``sine amplitude=A omega=W [phase=P] [offset=O]``: O + A*sin(W*t + P)
- ``step value=V [start=T0] [end=T1]``: V on [T0, T1), 0 elsewhere (end defaults to inf)
- ``ramp slope=S [start=T0] [end=T1]``: S*(t - T0) on [T0, T1], held at its end value after
- ``chirp amplitude=A omega_start=W0 omega_end=W1 duration=D [start=T0]``: a linear chirp
  A*sin(W0*tau + (W1 - W0)*tau²/(2*D)) for tau = t - T0 in [0, D], 0 elsewhere
"""

import math

import numpy as np

from arm_sim.errors import ArmSimError

CHANNELS = ('d2', 'd3', 'torque')

# term -> (required keys, optional keys with defaults)
TERMS = {
    'constant': (('value',), {}),
    'sine': (('amplitude', 'omega'), {'phase': 0.0, 'offset': 0.0}),
    'step': (('value',), {'start': 0.0, 'end': math.inf}),
    'ramp': (('slope',), {'start': 0.0, 'end': math.inf}),
    'chirp': (('amplitude', 'omega_start', 'omega_end', 'duration'), {'start': 0.0}),
}


def _evaluate_term(term, p, t):
    if term == 'constant':
        return p['value']
    if term == 'sine':
        return p['offset'] + p['amplitude'] * math.sin(p['omega'] * t + p['phase'])
    if term == 'step':
        return p['value'] if p['start'] <= t < p['end'] else 0.0
    if term == 'ramp':
        if t < p['start']:
            return 0.0
        return p['slope'] * (min(t, p['end']) - p['start'])
    tau = t - p['start']
    if tau < 0.0 or tau > p['duration']:
        return 0.0
    sweep = (p['omega_end'] - p['omega_start']) / (2.0 * p['duration'])
    return p['amplitude'] * math.sin(p['omega_start'] * tau + sweep * tau * tau)


class DisturbanceTerm:
    """One term of one channel of one joint.

    Parameters
    ----------
    term : str
        One of ``constant, sine, step, ramp, chirp``.
    params : dict
        The term's keys, see the module documentation.
    """

    def __init__(self, term, params):
        self.term = term
        self.params = dict(params)

    def __call__(self, t):
        """Value at time t (s), in the channel's unit."""
        return _evaluate_term(self.term, self.params, t)

    def __repr__(self):
        keys = ' '.join(f'{k}={v!r}' for k, v in self.params.items())
        return f'{self.term} {keys}'


def parse_term(text, joint_names):
    """Parse ``'<joint> <channel> <term> key=value ...'``.

    Returns
    -------
    tuple
        (joint index, channel, DisturbanceTerm).

    Raises
    ------
    ArmSimError
        Naming the bad word and what was expected.
    """
    words = text.split()
    where = f'disturbance {text!r}'
    if len(words) < 3:
        raise ArmSimError(f'{where}: expected "<joint> <channel> <term> key=value ..."')
    joint, channel, term = words[:3]
    if joint not in joint_names:
        raise ArmSimError(f'{where}: unknown joint {joint!r}; expected one of: '
                          + ', '.join(joint_names))
    if channel not in CHANNELS:
        raise ArmSimError(f'{where}: unknown channel {channel!r}; expected one of: '
                          + ', '.join(CHANNELS))
    if term not in TERMS:
        raise ArmSimError(f'{where}: unknown term {term!r}; expected one of: '
                          + ', '.join(TERMS))
    required, optional = TERMS[term]
    params = dict(optional)
    given = set()
    for word in words[3:]:
        key, sep, value = word.partition('=')
        if not sep or (key not in required and key not in optional):
            raise ArmSimError(
                f'{where}: unexpected {word!r}; {term} takes key=value with keys '
                + ', '.join(required + tuple(optional)))
        try:
            number = float(value)
        except ValueError:
            raise ArmSimError(f'{where}: {key}={value!r} is not a number') from None
        if math.isnan(number):
            raise ArmSimError(f'{where}: {key} is NaN')
        params[key] = number
        given.add(key)
    missing = [key for key in required if key not in given]
    if missing:
        raise ArmSimError(f'{where}: missing {", ".join(missing)} for a {term} term')
    if term == 'chirp' and params['duration'] <= 0.0:
        raise ArmSimError(f'{where}: duration must be > 0 s, got {params["duration"]!r}')
    if term in ('step', 'ramp') and params['end'] < params['start']:
        raise ArmSimError(f'{where}: end {params["end"]!r} s is before start '
                          f'{params["start"]!r} s')
    return joint_names.index(joint), channel, DisturbanceTerm(term, params)


class DisturbanceSet:
    """All injected disturbances of a plant.

    Parameters
    ----------
    joint_names : sequence of str
        Joint order of the plant.
    specs : sequence of str
        Terms as described in the module documentation.
    """

    def __init__(self, joint_names, specs=()):
        self.joint_names = list(joint_names)
        self._terms = {channel: [] for channel in CHANNELS}
        for text in specs:
            if not text.strip():
                continue
            index, channel, term = parse_term(text, self.joint_names)
            self._terms[channel].append((index, term))

    def active_channels(self):
        """Channels with at least one term."""
        return [channel for channel in CHANNELS if self._terms[channel]]

    def evaluate(self, channel, t):
        """Sum of the channel's terms at time t (s), shape (n,), in the channel's unit."""
        values = np.zeros(len(self.joint_names))
        for index, term in self._terms[channel]:
            values[index] += term(t)
        return values

    def has(self, channel):
        """Whether the channel has any term."""
        return bool(self._terms[channel])
