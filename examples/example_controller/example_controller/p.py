"""A proportional-derivative controller as a plugin: the template of a user's controller.

docs/writing_a_controller.md walks through this package. ROS-free: numpy only.
"""

import numpy as np

from absmc_common.parameters import Param


class Proportional:
    """u = kp*(yd - q) + kd*(yd' - dq), per joint, no observer.

    Parameters
    ----------
    kp : ndarray, shape (n,)
        Proportional gain in V/rad.
    kd : ndarray, shape (n,)
        Derivative gain in V*s/rad.
    """

    # The controller node's example_p.kp and example_p.kd, validated like the built-ins'.
    PARAMETERS = (
        Param('kp', [20.0], 'proportional gain, per joint', 'V/rad', low=0.0),
        Param('kd', [0.5], 'derivative gain, per joint', 'V*s/rad', low=0.0),
    )
    DIAGNOSTIC_LABELS = ('error',)
    uses_observer = False

    def __init__(self, kp, kd):
        self.kp, self.kd = kp, kd
        self.diagnostics = np.zeros((1, kp.size))

    @classmethod
    def from_parameters(cls, settings):
        """Build from the node's validated parameters (absmc_controller.registry)."""
        return cls(settings.per_joint('kp'), settings.per_joint('kd'))

    def reset(self):
        """No state but the diagnostics."""
        self.diagnostics[:] = 0.0

    def step(self, q, dq, i, reference, estimate):
        """Voltages (n,) in V from q (rad), dq (rad/s) and the reference (4, n)."""
        self.diagnostics[0] = reference[0] - q
        return self.kp * self.diagnostics[0] + self.kd * (reference[1] - dq)
