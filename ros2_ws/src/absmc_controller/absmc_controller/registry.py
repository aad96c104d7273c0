"""The controller plugin contract and its registry (ROS-free).

A controller is a class named in the entry-point group ``absmc_controller.controllers``
(docs/writing_a_controller.md). The class must provide:

``PARAMETERS``
    tuple of :class:`absmc_common.parameters.Param`, names relative to the controller's
    section: ``Param('k1', [5.0], 'gain, per joint', '1/s', low=0.0)`` is the controller
    node's parameter ``<type>.k1``, validated (unknown key, type, range) like every other.
``DIAGNOSTIC_LABELS``
    tuple of m distinct labels (no commas) of the rows of ``diagnostics``. With a first row
    ``s1`` (q - y_d) or ``error`` (y_d - q) of the state and reference the command came
    from, the analysis checks which state each applied command answered
    (``command_freshness`` in metrics.json); otherwise it says it cannot.
``uses_observer``
    bool class attribute: whether ``step`` uses the NDO estimate (the graph then wires
    /disturbances/estimate to the controller and the analysis scores the estimate).
``from_parameters(settings)``
    classmethod returning a controller from a :class:`ControllerSettings`.
``step(q, dq, i, reference, estimate)``
    q (rad), dq (rad/s), i (A): ndarray (n,) at sample k; reference: ndarray (4, n), yd
    (rad), yd' (rad/s), yd'' (rad/s^2), yd''' (rad/s^3); estimate: ndarray (2, n), D2_hat
    (rad/s^2) and D3_hat (A/s), or None. Returns the motor voltages u_k, ndarray (n,), in V;
    afterwards ``diagnostics`` (ndarray (m, n)) holds that sample's internal signals.
``reset()``
    back to the state after construction.

A parameter declared ``dynamic=True`` may be changed on the running node (``ros2 param set``,
validated as the parameter file is): the node calls the controller's optional
``set_parameter(key, value)`` (key relative, value an ndarray (n,) for a per-joint array,
else the scalar), which applies it from the next step on or refuses it with a
ControllerError whose message is the reason ``ros2 param set`` prints; without that method,
it sets the controller's attribute of that name. The other parameters are read-only.
"""

from dataclasses import dataclass

from absmc_common.motor_model import MotorJointModel
from absmc_common.parameters import per_joint
from absmc_common.plugins import PluginRegistry
from absmc_controller.errors import ControllerError

GROUP = 'absmc_controller.controllers'


@dataclass(frozen=True)
class ControllerSettings:
    """What ``from_parameters`` gets: the node's validated values and the loop's shape.

    Attributes
    ----------
    name : str
        The controller type; its parameters are ``values[f'{name}.{key}']``.
    values : dict
        Every validated parameter of the controller node (``model.*`` included).
    joint_count : int
        n.
    sample_period : float
        Ts in s.
    """

    name: str
    values: dict
    joint_count: int
    sample_period: float

    def __getitem__(self, key):
        """The controller's own parameter ``key`` (relative name), as validated."""
        return self.values[f'{self.name}.{key}']

    def per_joint(self, key):
        """The controller's per-joint parameter ``key`` as ndarray (n,)."""
        return per_joint(self[key], f'{self.name}.{key}', self.joint_count)

    def model(self):
        """The nominal motor model from the node's ``model.*`` parameters."""
        return MotorJointModel.from_parameters(self.values, 'model', self.joint_count)


def _labels_and_flags(plugin):
    labels = getattr(plugin, 'DIAGNOSTIC_LABELS', None)
    if (not isinstance(labels, tuple) or not labels
            or not all(isinstance(label, str) and label and ',' not in label
                       for label in labels)
            or len(set(labels)) != len(labels)):
        return f'DIAGNOSTIC_LABELS must be a tuple of distinct labels without commas, got ' \
               f'{labels!r}'
    if not isinstance(getattr(plugin, 'uses_observer', None), bool):
        return 'uses_observer must be a bool class attribute'
    return None


def controller_registry():
    """A new registry of the group, read from the installed entry points when first used."""
    return PluginRegistry(GROUP, 'controller', ('from_parameters', 'step', 'reset'),
                          ControllerError, 'absmc_controller', _labels_and_flags)


REGISTRY = controller_registry()
