"""The observer plugin contract and its registry (ROS-free).

An observer is a class named in the entry-point group ``ndo_observer.observers``, chosen by
the observer node's ``observer_type``. It estimates the disturbances D2 (rad/s^2) and D3
(A/s) of every joint; the class must provide:

``PARAMETERS``
    tuple of :class:`absmc_common.parameters.Param`, names relative to the observer's section
    ``<type>.`` (the built-in ``ndo`` keeps its historical top-level names:
    ``PARAMETER_PREFIX = ''``).
``from_parameters(settings)``
    classmethod returning an observer from an :class:`ObserverSettings`.
``reset(q, dq, i)``
    start at sample 0 from x_0: q (rad), dq (rad/s), i (A), ndarray (n,).
``update(q, dq, i, applied_command)``
    advance to sample k from x_k and u_{k-1} (V, the command applied over the last sample);
    returns D_hat_k, ndarray (2, n): row 0 in rad/s^2, row 1 in A/s.
``estimate(dq, i)``
    the current D_hat (2, n) of the sample last given to reset() or update().
``initialized``
    whether reset() has been called (a property, or a class attribute the instance sets).

A parameter declared ``dynamic=True`` may be changed on the running node (``ros2 param set``,
validated as the parameter file is): the node calls the observer's ``set_parameter(key,
value)`` (key relative to the section, value an ndarray (n,) for a per-joint array, else the
scalar), which applies it from the next update on or refuses it with an NdoError whose
message is the reason ``ros2 param set`` prints. The other parameters are read-only.
"""

from dataclasses import dataclass

from absmc_common.motor_model import MotorJointModel
from absmc_common.parameters import per_joint
from absmc_common.plugins import PluginRegistry
from ndo_observer.errors import NdoError

GROUP = 'ndo_observer.observers'


def parameter_prefix(name, plugin):
    """The section of a plugin's parameters: its name, unless it sets PARAMETER_PREFIX."""
    return getattr(plugin, 'PARAMETER_PREFIX', name)


@dataclass(frozen=True)
class ObserverSettings:
    """What ``from_parameters`` gets: the node's validated values and the joint count.

    ``values`` holds every validated parameter of the observer node (``model.*``,
    ``sample_period`` in s); ``prefix`` is the plugin's section.
    """

    name: str
    prefix: str
    values: dict
    joint_count: int

    def key(self, key):
        """The node-level name of the plugin's parameter ``key``."""
        return f'{self.prefix}.{key}' if self.prefix else key

    def __getitem__(self, key):
        return self.values[self.key(key)]

    def get(self, key, default):
        """The parameter, or default when absent (settings recorded by an older version)."""
        return self.values.get(self.key(key), default)

    def per_joint(self, key, default=None):
        """The per-joint parameter ``key`` as ndarray (n,)."""
        value = self[key] if default is None else self.get(key, default)
        return per_joint(value, self.key(key), self.joint_count)

    @property
    def sample_period(self):
        """Ts in s."""
        return self.values['sample_period']

    def model(self):
        """The nominal motor model from the node's ``model.*`` parameters."""
        return MotorJointModel.from_parameters(self.values, 'model', self.joint_count)


def _checks(plugin):
    if not hasattr(plugin, 'initialized'):
        return 'missing attribute initialized'
    prefix = getattr(plugin, 'PARAMETER_PREFIX', None)
    if prefix is not None and not isinstance(prefix, str):
        return f'PARAMETER_PREFIX must be a string, got {prefix!r}'
    return None


def observer_registry():
    """A new registry of the group, read from the installed entry points when first used."""
    return PluginRegistry(GROUP, 'observer', ('from_parameters', 'reset', 'update', 'estimate'),
                          NdoError, 'ndo_observer', _checks)


REGISTRY = observer_registry()
