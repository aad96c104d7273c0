"""The PyBullet single-link plant: eq. (1) with the mechanics integrated by PyBullet (ROS-free).

Each joint is one rigid link on a revolute joint of a fixed base, so the n joints are n
independent pendulums (one multibody, a fixed base with n child links: with the base fixed
the mass matrix is diagonal and the joints do not couple). The mechanical part of eq. (1),

    Mt*q'' = n*Kt*i - B*q' + N*sin(q) + Mt*d2 + torque,

is PyBullet's: the link's mass, centre of mass and inertia give Mt and N*sin(q), PyBullet's
gravity makes the gravity torque; the motor torque n*Kt*i, the viscous friction -B*q' and
the d2 and torque channels are applied as one joint torque (TORQUE_CONTROL) at every
physics step. The motor current, L*i' = -R*i - Kb*q' + u - d3, is integrated here.

Link geometry (per joint, SI units). q = 0 is upright: the centre of mass sits a distance l
above the joint at q = 0, on the joint's +z side, the joint axis is +y, so gravity (-z)
gives the torque +m*g*l*sin(q) about the axis. With g = 9.81 m/s² and the link mass fixed
at m = 0.36 kg (Table I's N = 0.3528 N·m is 0.36 kg * 9.8 m/s² * 0.1 m), l = N/(m*g)
(0.0999 m for Table I) and the link's inertia about its centre of mass is Mt - m*l² on every
axis (0.04771 kg·m² for Table I; the reflected rotor inertia is folded into it, which is
exact for a joint on a fixed base). The mass is fixed rather than l because N = 0 (no
gravity torque) then gives l = 0, a link centred on its axis, instead of a massless link.

The URDF is generated at run time from the parameters (``single_link_urdf``), not read
from a committed file: Mt and N are per-joint scenario parameters, and PyBullet cannot move
a link's centre of mass after loading (changeDynamics sets the mass and the inertia
diagonal, not the inertial frame), so a fixed file would disagree with the analytic plant
as soon as a scenario changes Mt or N.

Time stepping. Every sample Ts is split into ``substeps`` physics steps of h = Ts/substeps;
the command is held over the sample (zero-order hold). PyBullet's btMultiBody step is
semi-implicit Euler (v += h*a(q, v); q += h*v), which is first order if its velocity is
read as the velocity at the step's end (0.6e-2 rad off the analytic plant after 10 s of a
link spinning at 23 rad/s with h = 0.25 ms). Read as the velocity at the half step, the
same update is the second-order leapfrog (Stoermer-Verlet) scheme, so this plant:

- keeps PyBullet's joint velocity w at the half steps: after a reset to (q0, v0) it sets
  w = v0 - h/2*a0, with a0 from PyBullet's inverse dynamics;
- evaluates the applied torque at the integer step t_n (current i_n, disturbances at
  t_n, velocity v_n = 1.5*w_n - 0.5*w_(n-1) for the friction term, or the exact v_n at a
  sample);
- integrates the current exactly over each step with the mid-step velocity w_(n+1) held
  (i relaxes to (u - d3 - Kb*w)/R with time constant L/R), d3 taken at mid-step;
- reports at each sample the velocity v_N = w_N + h/2*a_N, solved with a_N from PyBullet's
  inverse dynamics at q_N.

This is second order in h (halving h divides the error by 4.0) and, at h = 0.25 ms
(substeps = 4, Ts = 1 ms), stays within 3e-5 rad of the RK4 analytic plant over 10 s, 6e-6
rad for a link spinning at 23 rad/s (see test_pybullet_plant.py). There are no contacts
and no constraints, so the solver settings (numSolverIterations, erp) play no part and are
left at their defaults.

Friction (``friction``, arm_sim.friction: Coulomb + Stribeck with stiction), per physics
step, on the joints' own (decoupled) dynamics: a joint at rest whose net torque (motor,
viscous, disturbances, gravity) is within breakaway is stuck: it gets the torque that
cancels gravity and, after the step, is reset to exactly its position and zero velocity;
beyond breakaway it slides with -sign(net)*Fs. A moving joint gets -sign(v)*level(|v|)
(v the step's second-order velocity); when its half-step velocity changes sign over a step
while the net torque is within breakaway, it stops there (position as integrated, velocity
exactly 0) and is stuck from then on. So stiction is exact (no creep); the zero crossing is
resolved to one physics step (the analytic plant locates it within the step).

One module of a little over 500 lines: the URDF generator and the plant share the link
geometry, and every method of the plant works on the same PyBullet leapfrog state.
"""

import os
import tempfile
from xml.sax.saxutils import quoteattr

import numpy as np
import pybullet

from absmc_common.resources import Closing
from absmc_common.timing import ns_to_s
from arm_sim.errors import ArmSimError
from arm_sim.plant import Plant

GRAVITY = 9.81           # m/s², along -z
LINK_MASS = 0.36         # kg, per link
# PyBullet clamps joint velocities to +-100 rad/s by default; a motor at 12 V on Table I
# reaches about 140 rad/s. The clamp is raised far above any physical speed.
MAX_JOINT_VELOCITY = 1e6  # rad/s
# Joint bases are spaced along x (cosmetic: the links have no collision shapes).
JOINT_SPACING = 0.5      # m
# Relative tolerance of PyBullet's mass matrix against Mt, checked after loading.
INERTIA_TOLERANCE = 1e-9


def link_geometry(inertia, gravity_coefficient, link_mass=LINK_MASS, gravity=GRAVITY):
    """Centre-of-mass distance and own inertia of links that reproduce Mt and N.

    Parameters
    ----------
    inertia : array_like, shape (n,)
        Mt, total inertia about the joint axis, in kg·m².
    gravity_coefficient : array_like, shape (n,)
        N, amplitude of the gravity torque N*sin(q), in N·m (>= 0).
    link_mass : float
        Link mass m in kg.
    gravity : float
        Gravitational acceleration g in m/s².

    Returns
    -------
    com_distance : ndarray, shape (n,)
        l = N/(m*g) in m, from the joint axis to the centre of mass.
    com_inertia : ndarray, shape (n,)
        Mt - m*l² in kg·m², the link's inertia about its centre of mass (every axis).

    Raises
    ------
    ArmSimError
        When a value is not positive, or when Mt < m*l² (no link of mass m has this Mt and N).
    """
    mt = np.asarray(inertia, dtype=float)
    n_grav = np.asarray(gravity_coefficient, dtype=float)
    if not (link_mass > 0.0 and gravity > 0.0):
        raise ArmSimError(f'link mass {link_mass!r} kg and gravity {gravity!r} m/s² must be > 0')
    if np.any(~(mt > 0.0)) or np.any(~(n_grav >= 0.0)):
        raise ArmSimError(f'expected Mt > 0 kg·m² and N >= 0 N·m, got Mt = {mt}, N = {n_grav}')
    com_distance = n_grav / (link_mass * gravity)
    com_inertia = mt - link_mass * com_distance ** 2
    if np.any(~(com_inertia > 0.0)):
        raise ArmSimError(
            f'Mt = {mt} kg·m² is below m*l² = {mt - com_inertia} kg·m² for N = {n_grav} N·m '
            f'and a {link_mass} kg link: no such link exists')
    return com_distance, com_inertia


def single_link_urdf(joint_names, inertia, gravity_coefficient, link_mass=LINK_MASS,
                     gravity=GRAVITY):
    """URDF text of n independent links on revolute joints of one fixed base.

    Parameters
    ----------
    joint_names : sequence of str
        Joint names, in plant order; link k is ``'<joint name>_link'``.
    inertia, gravity_coefficient, link_mass, gravity
        As in :func:`link_geometry` (kg·m², N·m, kg, m/s²).

    Returns
    -------
    str
        The URDF. Joint k is continuous about +y at x = k*JOINT_SPACING; at q = 0 its link's
        centre of mass is at +z (upright). Joint damping and friction are 0: the plant applies
        the viscous friction itself.
    """
    com_distance, com_inertia = link_geometry(inertia, gravity_coefficient, link_mass,
                                              gravity)
    lines = [
        '<?xml version="1.0"?>',
        '<!-- Generated by arm_sim.pybullet_plant.single_link_urdf. -->',
        '<robot name="single_link">',
        '  <link name="world_base">',
        '    <inertial><mass value="0"/>'
        '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>',
        '  </link>',
    ]
    for k, name in enumerate(joint_names):
        inertia_k = repr(float(com_inertia[k]))
        lines += [
            f'  <link name={quoteattr(name + "_link")}>',
            '    <inertial>',
            f'      <origin xyz="0 0 {float(com_distance[k])!r}" rpy="0 0 0"/>',
            f'      <mass value="{float(link_mass)!r}"/>',
            f'      <inertia ixx="{inertia_k}" ixy="0" ixz="0" iyy="{inertia_k}" iyz="0"'
            f' izz="{inertia_k}"/>',
            '    </inertial>',
            '  </link>',
            f'  <joint name={quoteattr(name)} type="continuous">',
            '    <parent link="world_base"/>',
            f'    <child link={quoteattr(name + "_link")}/>',
            f'    <origin xyz="{k * JOINT_SPACING!r} 0 0" rpy="0 0 0"/>',
            '    <axis xyz="0 1 0"/>',
            '    <dynamics damping="0" friction="0"/>',
            '  </joint>',
        ]
    lines.append('</robot>')
    return '\n'.join(lines) + '\n'


class PyBulletSingleLinkPlant(Closing, Plant):
    """n DC-motor joints of eq. (1), mechanics by PyBullet, with injected disturbances.

    Same interface as :class:`arm_sim.plant.AnalyticJointPlant`.

    Parameters
    ----------
    model : absmc_common.motor_model.MotorJointModel
        True motor and joint coefficients, n joints; B = b*Mt and N = c*Mt.
    disturbances : arm_sim.disturbances.DisturbanceSet
        Injected d2 (rad/s², applied as the torque Mt*d2), d3 (V) and torque (N·m, applied
        as a joint torque) per joint.
    initial_state : array_like, shape (3, n)
        Rows q (rad), dq (rad/s), i (A).
    period_ns : int
        Sample period Ts in ns.
    substeps : int
        Physics steps per sample (>= 1); the physics step is Ts/substeps.
    inertia : array_like, shape (n,), optional
        Mt in kg·m²; by default n*Kt/a from the model.
    link_mass : float
        Link mass m in kg (see the module documentation).
    gravity : float
        Gravitational acceleration g in m/s².
    friction : arm_sim.friction.JointFriction, optional
        Coulomb, Stribeck and stiction beside B (None: viscous only). See "Friction" in the
        module documentation.

    Attributes
    ----------
    urdf : str
        The URDF loaded into PyBullet.
    """

    def __init__(self, model, disturbances, initial_state, period_ns, substeps=4,
                 inertia=None, link_mass=LINK_MASS, gravity=GRAVITY, friction=None):
        if substeps < 1:
            raise ArmSimError(f'substeps must be >= 1, got {substeps!r}')
        self._client = None
        self.model = model
        self.disturbances = disturbances
        self.period_ns = int(period_ns)
        self.substeps = int(substeps)
        n = model.joint_count
        if inertia is None:
            inertia = model.torque_per_amp / model.a
        mt = np.array(inertia, dtype=float).reshape(-1)
        if mt.shape != (n,):
            raise ArmSimError(f'inertia: expected {n} values, got {inertia!r}')
        self._inertia = mt
        self._inverse_inertia = 1.0 / mt
        self._friction = model.b * mt                # B in N·m·s/rad
        self._h = self.period_ns * 1e-9 / self.substeps
        self.friction = friction if friction is not None and friction.enabled else None
        self._stuck = np.zeros(n, dtype=bool)
        self._coefficients = tuple(np.asarray(c, dtype=float).tolist() for c in (
            model.torque_per_amp, self._friction, model.kb_over_l, model.r_over_l, model.g,
            np.exp(-model.r_over_l * self._h)))
        self.urdf = single_link_urdf(disturbances.joint_names, mt, model.c * mt, link_mass,
                                     gravity)
        self._connect(gravity)
        self.step_index = 0
        self.state = initial_state

    # --- PyBullet world ------------------------------------------------------------------
    def _connect(self, gravity):
        n = self.joint_count
        self._client = pybullet.connect(pybullet.DIRECT)
        if self._client < 0:
            raise ArmSimError('could not connect to a PyBullet DIRECT server')
        cid = self._client
        with tempfile.TemporaryDirectory(prefix='arm_sim_') as folder:
            path = os.path.join(folder, 'single_link.urdf')
            with open(path, 'w', encoding='utf-8') as stream:
                stream.write(self.urdf)
            # Without URDF_USE_INERTIA_FROM_FILE PyBullet recomputes the inertia from the
            # collision shapes (there are none here).
            self._body = pybullet.loadURDF(path, useFixedBase=True,
                                           flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
                                           physicsClientId=cid)
        if self._body < 0 or pybullet.getNumJoints(self._body, physicsClientId=cid) != n:
            raise ArmSimError('PyBullet failed to load the generated single-link URDF')
        self._joints = list(range(n))
        pybullet.setGravity(0.0, 0.0, -gravity, physicsClientId=cid)
        pybullet.setTimeStep(self._h, physicsClientId=cid)
        pybullet.changeDynamics(self._body, -1, linearDamping=0.0, angularDamping=0.0,
                                physicsClientId=cid)
        for joint in self._joints:
            # No damping of PyBullet's own: friction is the plant's -B*dq. The default
            # velocity motor (a velocity-0 constraint) is disabled with force 0, so that the
            # joint moves under the applied torque alone.
            pybullet.changeDynamics(self._body, joint, linearDamping=0.0, angularDamping=0.0,
                                    jointDamping=0.0, maxJointVelocity=MAX_JOINT_VELOCITY,
                                    physicsClientId=cid)
            pybullet.setJointMotorControl2(self._body, joint, pybullet.VELOCITY_CONTROL,
                                           force=0.0, physicsClientId=cid)
        mass_matrix = np.array(pybullet.calculateMassMatrix(
            self._body, [0.0] * n, physicsClientId=cid))
        if np.any(np.abs(mass_matrix - np.diag(self._inertia))
                  > INERTIA_TOLERANCE * np.max(self._inertia)):
            raise ArmSimError(f'PyBullet mass matrix {mass_matrix.tolist()} differs from '
                              f'Mt = {self._inertia.tolist()} kg·m²')

    def close(self):
        """Disconnect from PyBullet; the plant cannot step afterwards."""
        if self._client is not None:
            if pybullet.isConnected(physicsClientId=self._client):
                pybullet.disconnect(physicsClientId=self._client)
            self._client = None

    # --- interface of AnalyticJointPlant -------------------------------------------------
    @property
    def joint_count(self):
        """Number of joints n."""
        return self.model.joint_count

    @property
    def time_ns(self):
        """Time of the current sample in ns."""
        return self.step_index * self.period_ns

    @property
    def state(self):
        """State at the current sample, read-only, shape (3, n): q (rad), dq (rad/s), i (A).

        Assigning a (3, n) array resets PyBullet's joints to it (time is kept).
        """
        return self._state

    @state.setter
    def state(self, value):
        n = self.joint_count
        state = np.array(value, dtype=float)
        if state.shape != (3, n) or not np.all(np.isfinite(state)):
            raise ArmSimError(f'state: expected a finite (3, {n}) array, got {value!r}')
        q, dq, i = state
        t = ns_to_s(self.time_ns)
        tau = (self.model.torque_per_amp * i - self._friction * dq
               + self._external_torque(t))
        net = tau - self._bias_torque(q, dq)
        if self.friction is not None:
            self._stuck = self.friction.stuck(dq, net)
            net = np.where(self._stuck, 0.0, net + self.friction.sliding_torque(
                dq, np.where(dq != 0.0, np.sign(dq), np.sign(net))))
        acceleration = net * self._inverse_inertia
        w = dq - 0.5 * self._h * acceleration       # the velocity at t - h/2
        for joint in self._joints:
            pybullet.resetJointState(self._body, joint, q[joint], w[joint],
                                     physicsClientId=self._client)
        self._current = i.copy()
        self._w = w
        self._w_previous = w - self._h * acceleration  # the velocity at t - 3h/2
        self._set_state(q, dq, i)

    def _set_state(self, q, dq, i):
        state = np.vstack((q, dq, i))
        state.flags.writeable = False
        self._state = state

    def d2_total(self, t):
        """Acceleration disturbance in rad/s² at time t (s): d2 plus torque/Mt, shape (n,)."""
        d2 = self.disturbances.evaluate('d2', t)
        if self.disturbances.has('torque'):
            d2 = d2 + self.disturbances.evaluate('torque', t) * self._inverse_inertia
        return d2

    def true_disturbance(self):
        """True lumped disturbances at the current sample, as the NDO should estimate them.

        Returns
        -------
        ndarray, shape (2, n)
            Row 0: D2 in rad/s²; row 1: D3 = -d3/L in A/s.
        """
        t = ns_to_s(self.time_ns)
        d3 = self.disturbances.evaluate('d3', t)
        d2 = self.d2_total(t)
        if self.friction is not None:
            # The stick/slip friction is part of the lumped D2 (as in the analytic plant).
            q, dq, i = self._state
            mt = self._inertia
            d2 = d2 + self.friction.torque(dq, mt * (self.model.phi2(q, dq, i) + d2)) / mt
        return np.vstack((d2, -d3 / self.model.inductance))

    # --- dynamics ------------------------------------------------------------------------
    def _external_torque(self, t):
        """Disturbance torque in N·m at time t (s): Mt*d2 + torque, shape (n,)."""
        disturbances = self.disturbances
        tau = np.zeros(self.joint_count)
        if disturbances.has('d2'):
            tau += self._inertia * disturbances.evaluate('d2', t)
        if disturbances.has('torque'):
            tau += disturbances.evaluate('torque', t)
        return tau

    def _bias_torque(self, q, dq):
        """PyBullet's inverse dynamics at zero acceleration in N·m: -(gravity torque)."""
        return np.array(pybullet.calculateInverseDynamics(
            self._body, q.tolist(), dq.tolist(), [0.0] * self.joint_count,
            physicsClientId=self._client))

    def _friction_torque(self, q, v, w, tau):
        """Joint torques (list, N·m) with the stick/slip friction for the coming physics step.

        Parameters
        ----------
        q, v, w : ndarray, shape (n,)
            Positions (rad), velocities at the step's start and at the last half step
            (rad/s).
        tau : list of float
            The motor, viscous and disturbance torques of the step, N·m.

        Returns
        -------
        tuple
            (torques to apply, (stuck joints (n,) bool, net torques (n,) without friction,
            directions of motion (n,), positions q)) for :meth:`_hold`.
        """
        friction = self.friction
        bias = self._bias_torque(q, np.zeros(self.joint_count))
        tau = np.array(tau)
        net = tau - bias
        # A joint that is stuck stays stuck while |net| <= breakaway; it is held still by
        # the torque that cancels gravity (and reset to rest after the step).
        stuck = self._stuck & (np.abs(net) <= friction.breakaway)
        direction = np.where(self._stuck | (v == 0.0), np.sign(net), np.sign(v))
        applied = np.where(stuck, bias, tau + friction.sliding_torque(v, direction))
        self._stuck = stuck
        return applied.tolist(), (stuck, net, direction, q)

    def _hold(self, states, w_previous, held):
        """After a physics step: stuck joints back to rest, joints whose velocity crossed
        zero stuck there when the net torque is within breakaway.

        Returns
        -------
        tuple
            (joint states as (q, w) pairs, half-step velocities of the step before).
        """
        stuck, net, direction, q_start = held
        friction = self.friction
        w = np.array([s[1] for s in states])
        crossed = ~stuck & (w * direction <= 0.0) & (np.abs(net) <= friction.breakaway)
        self._stuck = stuck | crossed
        if not self._stuck.any():
            return states, w_previous
        states = [tuple(s) for s in states]
        w_previous = list(w_previous)
        for joint in np.flatnonzero(self._stuck):
            # A joint stuck over the step returns exactly to where it was.
            q_joint = float(q_start[joint]) if stuck[joint] else states[joint][0]
            pybullet.resetJointState(self._body, self._joints[joint], q_joint, 0.0,
                                     physicsClientId=self._client)
            states[joint] = (q_joint, 0.0)
            w_previous[joint] = 0.0
        return states, w_previous

    def step(self, command):
        """Apply the voltage command over one sample and advance to the next sample.

        Parameters
        ----------
        command : array_like, shape (n,)
            Motor voltages in V, held over [t_k, t_k+1].

        Raises
        ------
        ArmSimError
            When the command has the wrong length or a non-finite value; the state is then
            left unchanged.

        Returns
        -------
        ndarray, shape (n,)
            The voltages applied (the command after the drive's limit).
        """
        u = self._drive_command(command)
        if self._client is None:
            raise ArmSimError('the PyBullet plant is closed')
        # The sub-step loop works on Python floats, one per joint: for the few joints of
        # this plant, numpy's per-call overhead would cost more than the physics.
        h = self._h
        cid = self._client
        body = self._body
        joints = self._joints
        disturbances = self.disturbances
        external = disturbances.has('d2') or disturbances.has('torque')
        has_d3 = disturbances.has('d3')
        torque_per_amp, friction, kb_over_l, r_over_l, g, decay = self._coefficients
        t0 = ns_to_s(self.time_ns)
        gu = (self.model.g * u).tolist()
        i = self._current.tolist()
        w = self._w.tolist()
        w_previous = self._w_previous.tolist()
        v = self._state[1].tolist()
        states = None
        for sub in range(self.substeps):
            t = t0 + sub * h
            if sub:
                v = [1.5 * a - 0.5 * b for a, b in zip(w, w_previous)]  # second order at t
            tau = [c * x - f * y for c, x, f, y in zip(torque_per_amp, i, friction, v)]
            if external:
                tau = [a + b for a, b in zip(tau, self._external_torque(t).tolist())]
            held = None
            if self.friction is not None:
                q_now = self._state[0] if states is None else np.array([s[0] for s in states])
                tau, held = self._friction_torque(q_now, np.array(v), np.array(w), tau)
            pybullet.setJointMotorControlArray(body, joints, pybullet.TORQUE_CONTROL,
                                               forces=tau, physicsClientId=cid)
            pybullet.stepSimulation(physicsClientId=cid)
            w_previous = w
            states = pybullet.getJointStates(body, joints, physicsClientId=cid)
            if held is not None:
                states, w_previous = self._hold(states, w_previous, held)
            w = [s[1] for s in states]                  # velocity at t + h/2
            drive = gu
            if has_d3:
                d3 = disturbances.evaluate('d3', t + 0.5 * h).tolist()
                drive = [a - b * c for a, b, c in zip(gu, g, d3)]
            # Exact over the step with w held: i relaxes to (g*(u - d3) - (Kb/L)*w)/(R/L).
            i_final = [(a - b * c) / d for a, b, c, d in zip(drive, kb_over_l, w, r_over_l)]
            i = [a + (b - a) * c for a, b, c in zip(i_final, i, decay)]
        self.step_index += 1
        q = np.array([s[0] for s in states])
        w = np.array(w)
        i = np.array(i)
        # Velocity at the sample: v = w + h/2*a(q, v, i), linear in v through -B*v.
        tau = self.model.torque_per_amp * i - self._bias_torque(q, w)
        if external:
            tau = tau + self._external_torque(ns_to_s(self.time_ns))
        if self.friction is not None:
            tau = tau + np.where(self._stuck, 0.0, self.friction.sliding_torque(w))
        half = 0.5 * h * self._inverse_inertia
        v = (w + half * tau) / (1.0 + half * self._friction)
        if self.friction is not None:
            v[self._stuck] = 0.0
        self._current = i
        self._w = w
        self._w_previous = np.array(w_previous)
        self._set_state(q, v, i)
        self._drive_check()
        return u
