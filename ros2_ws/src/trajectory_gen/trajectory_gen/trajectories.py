"""Joint references with three continuous derivatives (ROS-free).

A trajectory maps time t (s) to an array of shape (4, n): rows y_d (rad), y_d' (rad/s),
y_d'' (rad/s²) and y_d''' (rad/s³), one column per joint. Back-stepping needs all four.

Types: ``sine`` (:class:`SineTrajectory`, any n, analytic) and the dual arm's Cartesian
tasks ``circle`` and ``box_carry`` (n = 14, :mod:`trajectory_gen.cartesian_tasks`: hand paths
turned into joint references by inverse kinematics at construction; they also offer
``cartesian_sample(t)``, the hand reference positions (2, 3) in m). PyBullet is imported
only when a Cartesian trajectory is built.
"""

import numpy as np

from absmc_common.parameters import Param, per_joint
from trajectory_gen import cartesian_tasks
from trajectory_gen.errors import TrajectoryError

CARTESIAN_TYPES = tuple(cartesian_tasks.BUILDERS)
TRAJECTORY_TYPES = ('sine',) + CARTESIAN_TYPES

SINE_PARAMETERS = [   # the type selector and the joint-space sine
    Param('trajectory_type', 'sine', 'reference generator', choices=TRAJECTORY_TYPES),
    Param('sine.amplitude', [1.0], 'sine amplitude A in y_d = O + A*sin(W*t + P), per joint',
          'rad'),
    Param('sine.omega', [1.0], 'sine angular frequency W, per joint', 'rad/s', low=0.0),
    Param('sine.phase', [0.0], 'sine phase P, per joint', 'rad'),
    Param('sine.offset', [0.0], 'sine offset O, per joint', 'rad'),
]

PARAMETERS = SINE_PARAMETERS + cartesian_tasks.PARAMETERS


class SineTrajectory:
    """y_d = offset + amplitude*sin(omega*t + phase), per joint.

    Parameters
    ----------
    amplitude : array_like, shape (n,)
        In rad.
    omega : array_like, shape (n,)
        In rad/s, >= 0.
    phase, offset : array_like, shape (n,)
        In rad.
    """

    # Joint-space only: no cartesian_sample (CartesianTrajectory has one).
    is_cartesian = False

    def __init__(self, amplitude, omega, phase, offset):
        arrays = [np.asarray(v, float).reshape(-1) for v in (amplitude, omega, phase, offset)]
        n = max(a.size for a in arrays)
        self.amplitude, self.omega, self.phase, self.offset = (
            per_joint(a, name, n) for a, name in zip(
                arrays, ('sine.amplitude', 'sine.omega', 'sine.phase', 'sine.offset')))
        if np.any(self.omega < 0.0):
            raise TrajectoryError(f'sine.omega must be >= 0 rad/s, got {self.omega!r}')

    @property
    def joint_count(self):
        """Number of joints n."""
        return self.amplitude.size

    def sample(self, t):
        """Reference and derivatives at time t (s), shape (4, n)."""
        angle = self.omega * t + self.phase
        s = np.sin(angle)
        c = np.cos(angle)
        a = self.amplitude
        w = self.omega
        return np.vstack((self.offset + a * s, a * w * c, -a * w * w * s, -a * w * w * w * c))


def build_trajectory(values, joint_count):
    """Build the trajectory described by validated parameters (see PARAMETERS).

    Parameters
    ----------
    values : dict
        Validated parameters (:func:`absmc_common.parameters.validate` with
        :data:`PARAMETERS`).
    joint_count : int
        Number of joints n; 14 (the dual arm) for ``circle`` and ``box_carry``.

    Raises
    ------
    TrajectoryError
        For an unknown type, inconsistent values, a joint count a Cartesian task cannot
        drive, or a Cartesian target out of reach (naming the arm, the time and the target).
    """
    kind = values['trajectory_type']
    if kind == 'sine':
        return SineTrajectory(*(per_joint(values[f'sine.{key}'], f'sine.{key}', joint_count)
                                for key in ('amplitude', 'omega', 'phase', 'offset')))
    if kind in CARTESIAN_TYPES:
        return cartesian_tasks.build_cartesian(kind, values, joint_count)
    raise TrajectoryError(f'unknown trajectory_type {kind!r}; expected one of: '
                          + ', '.join(TRAJECTORY_TYPES))
