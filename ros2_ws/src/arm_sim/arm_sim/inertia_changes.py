"""Link inertia changes of the dual-arm plant and their parser (ROS-free).

``'<link> inertia add=A [start=T0] [end=T1] [shape=disc|sphere]'`` adds A kg·m² to a link's
moment of inertia about its joint axis over a time window; see "Disturbances" in
:mod:`arm_sim.dual_arm_plant`, which applies them.
"""

from dataclasses import dataclass
import math

import numpy as np

from arm_sim.errors import ArmSimError
from dual_arm_description import robot_model

SIDES = robot_model.SIDES
INERTIA_SHAPES = ('disc', 'sphere')
# Links whose inertia may change: the arm links and the hands.
MOVING_LINKS = robot_model.ARM_LINK_NAMES + tuple(robot_model.EE_LINKS[s] for s in SIDES)


@dataclass(frozen=True)
class InertiaChange:
    """A change of one link's inertia over a time window.

    Parameters
    ----------
    link : str
        Link name, one of :data:`MOVING_LINKS`.
    added : float
        Added moment of inertia about the link's joint axis (its z axis) in kg·m².
    start, end : float
        The window T0 <= t <= T1 in s (end may be inf).
    shape : str
        ``'disc'``: adds (A/2, A/2, A) on the link's (x, y, z) axes; ``'sphere'``: (A, A, A).
    """

    link: str
    added: float
    start: float = 0.0
    end: float = math.inf
    shape: str = 'disc'

    def diagonal(self):
        """Added inertia diagonal (x, y, z) in kg·m², in the link's inertial frame."""
        a = self.added
        return np.array((0.5 * a, 0.5 * a, a) if self.shape == 'disc' else (a, a, a))

    def active(self, t_ns):
        """Whether the change is in force at time t_ns (ns): start <= t <= end."""
        if t_ns < round(self.start * 1e9):
            return False
        return math.isinf(self.end) or t_ns <= round(self.end * 1e9)


def parse_inertia_change(text, link_names=MOVING_LINKS):
    """Parse ``'<link> inertia add=A [start=T0] [end=T1] [shape=disc|sphere]'``.

    Returns
    -------
    InertiaChange

    Raises
    ------
    ArmSimError
        Naming the bad word and what was expected (unknown link, missing add, ...).
    """
    words = text.split()
    where = f'inertia change {text!r}'
    if len(words) < 2 or words[1] != 'inertia':
        raise ArmSimError(f'{where}: expected "<link> inertia add=A [start=T0] [end=T1] '
                          '[shape=disc|sphere]"')
    link = words[0]
    if link not in link_names:
        raise ArmSimError(f'{where}: unknown link {link!r}; expected one of: '
                          + ', '.join(link_names))
    values = {'start': 0.0, 'end': math.inf, 'shape': 'disc'}
    given = set()
    for word in words[2:]:
        key, sep, value = word.partition('=')
        if not sep or key not in ('add', 'start', 'end', 'shape'):
            raise ArmSimError(f'{where}: unexpected {word!r}; an inertia change takes '
                              'key=value with keys add, start, end, shape')
        if key == 'shape':
            if value not in INERTIA_SHAPES:
                raise ArmSimError(f'{where}: unknown shape {value!r}; expected one of: '
                                  + ', '.join(INERTIA_SHAPES))
            values[key] = value
        else:
            try:
                number = float(value)
            except ValueError:
                raise ArmSimError(f'{where}: {key}={value!r} is not a number') from None
            if math.isnan(number) or (key != 'end' and math.isinf(number)):
                raise ArmSimError(f'{where}: {key}={value!r} must be finite')
            values[key] = number
        given.add(key)
    if 'add' not in given:
        raise ArmSimError(f'{where}: missing add=A (kg·m²)')
    if values['end'] < values['start']:
        raise ArmSimError(f'{where}: end {values["end"]!r} s is before start '
                          f'{values["start"]!r} s')
    return InertiaChange(link, values['add'], values['start'], values['end'],
                         values['shape'])


def split_disturbance_specs(specs):
    """Split disturbance strings into channel terms and inertia changes.

    Parameters
    ----------
    specs : sequence of str
        Terms of :mod:`arm_sim.disturbances` (``'<joint> <channel> <term> ...'``) mixed with
        inertia changes (``'<link> inertia ...'``).

    Returns
    -------
    tuple of list of str
        (channel terms, inertia changes), each in the given order.
    """
    channels, inertia = [], []
    for text in specs:
        words = text.split()
        (inertia if len(words) > 1 and words[1] == 'inertia' else channels).append(text)
    return channels, inertia
