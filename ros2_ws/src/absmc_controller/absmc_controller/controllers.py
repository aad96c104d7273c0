"""The controllers by name, their parameters and one factory (ROS-free).

Controllers are plugins (absmc_controller.registry: the contract; docs/writing_a_controller.md:
how to add one): CONTROLLER_TYPES, PARAMETERS and build_controller come from the registry.
Every controller has the same small interface::

    u = controller.step(q, dq, i, reference, estimate)   # (n,) V
    controller.uses_observer                               # whether estimate is used
    controller.diagnostics, controller.DIAGNOSTIC_LABELS   # internal signals, (m, n)
    controller.reset()

Built-in names (ros2_ws/src/absmc_controller/setup.py):

- ``absmc``: adaptive back-stepping SMC with smooth switching, fed by the NDO;
- ``absmc_no_ndo``: the same with D_hat = 0;
- ``smc_sign``: classical back-stepping SMC with sgn and no NDO (the chattering reference);
- ``pid_rc``: PID with series plug-in repetitive control;
- ``super_twisting``: back-stepping with a super-twisting step 3, no NDO;
- ``adrc``: linear ADRC (third-order ESO, bandwidth-parameterised feedback).
"""

from absmc_common.motor_model import motor_parameters
from absmc_common.parameters import Param
from absmc_controller.errors import ControllerError
from absmc_controller.registry import ControllerSettings, REGISTRY

# Registered names at import, built-ins first (REGISTRY.names() for later registrations).
CONTROLLER_TYPES = REGISTRY.names()


def controller_parameters():
    """The controller node's Param list: the type, the nominal model, every plugin's section.

    A plugin's ``Param('k1', ...)`` is the node's ``<type>.k1``.
    """
    return ([Param('controller_type', 'absmc', 'which controller runs',
                   choices=REGISTRY.names())]
            + motor_parameters('model')
            + REGISTRY.parameters(lambda name, plugin: name))


# The built-ins' defaults are the reference gains of control_law.md sec. 6, except:
# absmc_no_ndo's xi3 (3 A, the smallest boundary layer that does not chatter at 1 kHz with
# Delta3 = 4500 A/s, with a 25 % margin) and pid_rc's repetitive shape (phase lead 26 samples
# with the 41-tap Q, the lead that makes the learning converge with the section-6 PID gains on
# the Table I joint). docs/pid_rc_tuning.md: how both were found, and the tuned paper_sim
# values. super_twisting and adrc: docs/control_law.md.
PARAMETERS = controller_parameters()


def build_controller(values, joint_count, sample_period, controller_type=None):
    """Build a controller from validated parameters (see PARAMETERS).

    Parameters
    ----------
    values : dict
        Validated parameters of the controller node.
    joint_count : int
        n.
    sample_period : float
        Ts in s.
    controller_type : str, optional
        Overrides ``values['controller_type']``.

    Raises
    ------
    ControllerError
        For an unknown controller name, inconsistent gains, or a plugin whose controller
        breaks the contract (diagnostics of the wrong shape).
    """
    name = controller_type or values['controller_type']
    plugin = REGISTRY.get(name)
    controller = plugin.from_parameters(
        ControllerSettings(name, values, joint_count, sample_period))
    labels = getattr(controller, 'DIAGNOSTIC_LABELS', ())
    shape = getattr(getattr(controller, 'diagnostics', None), 'shape', None)
    if shape != (len(labels), joint_count):
        raise ControllerError(f'controller plugin {name!r}: diagnostics of shape {shape}, '
                              f'expected {(len(labels), joint_count)} (labels x joints)')
    return controller
