"""The dual-arm multibody plant: 14 DC-motor joints driving the humanoid in PyBullet (ROS-free).

The robot is dual_arm_description's ``urdf/dual_arm.urdf`` (see
:mod:`dual_arm_description.robot_model` and docs/robot.md): a fixed torso with two mirrored
7-DOF arms. Every joint j is driven by a DC motor through a gear of ratio n_j (eq. 1 per
joint, coefficients from a
:class:`absmc_common.motor_model.MotorJointModel`)::

    L_j*i_j' = -R_j*i_j - Kb_j*dq_j + u_j - d3_j              (Kb_j at the joint side)
    (M(q) + A)*q'' + C(q, dq)*dq + G(q) = n_j*Kt_j*i_j - B_j*dq_j + torque_j + (M + A)*d2

M, C, G are PyBullet's (the URDF's masses and inertias); A = diag(n_j²*J_rotor_j) is the
rotor inertia reflected through the gear (the *armature*), which PyBullet has no notion of.
Mt, B and N of the model are the controller's *nominal* values: the plant uses the model's
n*Kt, R/L, Kb/L, 1/L and B = b*Mt (the viscous friction), never Mt or N, whose truth is the
multibody's. :func:`nominal_joint_inertia` gives a sensible nominal Mt_j.

PyBullet setup. The body is loaded with URDF_USE_INERTIA_FROM_FILE (otherwise PyBullet
recomputes inertias from the collision shapes); the default velocity motors of the
revolute joints are disabled (VELOCITY_CONTROL with force 0) and every joint torque is
applied with TORQUE_CONTROL, which PyBullet clears after each physics step; joint damping and
the links' default linear/angular damping (0.04) are set to 0; the joint velocity clamp
(maxJointVelocity, 100 rad/s by default) is raised to 1e6 rad/s so that it never acts.
URDF joint position limits are enforced by PyBullet (joint-limit constraints, solved with
``numSolverIterations``); torque and speed limits are not (they are informative). Self
collision is off (PyBullet's default); there is no ground.

Armature. PyBullet's forward dynamics gives q'' = M^-1*(tau' - h), h = C*dq + G. Applying

    tau' = h + M*((M + A)^-1*(tau - h) + d2)

gives exactly q'' = (M + A)^-1*(tau - h) + d2. M and h come from PyBullet's
calculateMassMatrix and calculateInverseDynamics, evaluated on copies of the robot in a
second PyBullet client: PyBullet builds its inverse-dynamics tree once per body and does
not update it after changeDynamics, so every inertia configuration used by an inertia
change (below) gets its own copy, loaded at construction.

Time stepping. Each sample Ts is split into ``substeps`` physics steps of h = Ts/substeps,
the command held (zero-order hold). As in :mod:`arm_sim.pybullet_plant`, PyBullet's
semi-implicit Euler step (w += h*a; q += h*w) is read as the leapfrog scheme: PyBullet's
joint velocity w is the velocity at the half step, the torque is evaluated at the integer
step (current i_n, disturbances at t_n, velocity 1.5*w_n - 0.5*w_(n-1) for the friction
term, the exact v at a sample), and the current is integrated exactly over each step with
the mid-step velocity w_(n+1) held and d3 at mid-step (i relaxes to
(u - d3 - Kb*w)/R with time constant L/R). At a sample the plant solves
v = w + h/2*a(q, v, i) for the reported velocity, with a = (M + A)^-1*(tau - h) + d2
linear in v through -B*v (the Coriolis term is taken at w). Second order in h.

Disturbances (see :mod:`arm_sim.disturbances`): ``d3`` (V) enters the current equation;
``torque`` (N·m) is added to the joint torque; ``d2`` (rad/s²) is added exactly to q''
(as the torque (M + A)*d2). Inertia changes, ``'<link> inertia add=A [start=T0] [end=T1]
[shape=disc|sphere]'`` (for example ``'left_link_1 inertia add=1.0 start=1.0 end=3.0'``,
the paper's experiment 2), add A kg·m² to the link's moment of inertia about its joint axis
(its local z axis) for T0 <= t <= T1, through changeDynamics(localInertiaDiagonal=...) on
entering and leaving the window. ``shape=disc`` (default) adds (A/2, A/2, A) on the link's
(x, y, z) axes, the inertia of a thin disc about its axis and the least addition that keeps
the tensor physical (PyBullet's inverse dynamics refuses Ixx + Iyy < Izz); ``sphere`` adds
(A, A, A).

True disturbances (:meth:`DualArmPlant.true_disturbance`): D2 is the lumped disturbance
relative to the nominal model, q''_true - (a*i - b*dq + c*sin(q)), with q''_true the
acceleration from the dynamics at the sample, (M + A)^-1*(n*Kt*i - B*dq + torque - h) + d2
(exact at t_k, not a finite difference over the last sample; joint-limit constraint forces
are not included); D3 = -d3/L.

Carried box (``box_mass`` > 0, the paper's experiment 3). A solid box of that mass is held
rigidly between the two hands from t = 0: its centre at the midpoint of the two tool
flanges of the initial posture, its axes those of the left hand frame (size along them,
the z axis from the left palm to the right one). It is welded to the left hand as a fixed
link of the robot (``box`` on ``left_ee``, added to a copy of the URDF), so M, C and G of
both PyBullet clients include it, and welded to the right hand by a closure constraint: the
right flange and its initial pose relative to the box must coincide (6 equations,
J*q'' = c, with c the relative bias acceleration -J'*q' and a Baumgarte term
-2*zeta*omega*e' - omega²*e that holds the drift e at the level of the integration error).
The plant solves the closed-chain dynamics itself, with the armature::

    (M + A)*(q'' - d2) = tau - h + J^T*lambda,    J*q'' = c

(lambda: the weld's wrench on the right hand, force at the right flange and torque, world
frame), then applies lambda physically in PyBullet (applyExternalForce/Torque on the right
hand, the opposite on the box) together with tau' = h + M*q'' - J^T*lambda, so that
PyBullet's step reproduces q'' and its wrist sensors read the hand and box loads. A
PyBullet point-to-point or fixed constraint (createConstraint) would act with M instead of
M + A (PyBullet does not know the armature, which is 17 times the link inertia at joint
7), which is why the weld is solved here. The weld never breaks: it has no force limit.

Friction (``friction``, arm_sim.friction: Coulomb + Stribeck with stiction) on coupled
joints, at every physics step and at each sample (:meth:`DualArmPlant._stick_slip`), is
solved at the velocity the step ends with, w+ = w + h*q'' (time-stepping friction, as
multibody engines do): each joint's friction torque f_j, |f_j| <= F_j (the breakaway torque
Fs for a joint at rest, level(|v|) for a moving one), opposes w+_j and holds it at 0 where
it can: f_j = -F_j*sign(w+_j) where w+_j != 0, |f_j| <= F_j where w+_j = 0 (a bounded
complementarity problem, the optimality conditions of a small convex quadratic programme
solved exactly by an active-set method). A joint at rest stays stuck until the holding
torque would exceed Fs; a moving joint whose velocity would change sign within the step is
stopped in it, by a friction torque at that joint within its bound, and is then stuck or
breaks away in the next step. Every friction torque is a torque of the physics step, at
its own joint, with the box weld's rows kept, so the wrist sensors read the forces that
change the load's momentum. After a physics step the stuck joints are reset to exactly
their position and the held ones to zero velocity: round-off, the step brought them there.
(Until 2026-12-17 a velocity crossing zero was stopped after the step by resetting the
joint's velocity: an impulse no force of the step carried, which broke the weld's velocity
constraint; docs/robot.md.)

Modules: the inertia-change parser is :mod:`arm_sim.inertia_changes`, the box's model, URDF
and weld record :mod:`arm_sim.payload`, the rigid-body queries (M, h, flange poses) and the
nominal motor model :mod:`arm_sim.rigid_body`, the frame and quaternion helpers
:mod:`absmc_common.spatial`, the friction solve (a bounded quadratic programme)
:mod:`arm_sim.friction_solve`. This module keeps the plant alone, still over 500 lines (about
870 of them the class): its methods (armature, weld, stiction, inertia switching, sensors) all
act on one PyBullet state and share one closed-chain solve per step, so splitting the class
would spread one state and one solve over several modules.
"""

import math
import os
import shutil
import tempfile

import numpy as np
import pybullet

from absmc_common.motor_model import MotorJointModel
from absmc_common.parameters import per_joint
from absmc_common.resources import Closing
from absmc_common.spatial import (compose, invert, link_frame, Pose, quaternion_conjugate,
                                  quaternion_multiply, rotation_vector, Wrench)
from absmc_common.timing import ns_to_s
from arm_sim.disturbances import DisturbanceSet
from arm_sim.errors import ArmSimError
from arm_sim.friction_solve import friction_torques
from arm_sim.inertia_changes import (InertiaChange, parse_inertia_change,
                                     split_disturbance_specs)
from arm_sim.payload import Box, BOX_LINK, BOX_SIZE, box_urdf, Weld
from arm_sim.plant import Plant
from arm_sim.rigid_body import flange_poses, GRAVITY, load_robot, RigidBodyModel
from dual_arm_description import robot_model

MAX_JOINT_VELOCITY = 1e6        # rad/s: PyBullet's velocity clamp, raised so it never acts
SOLVER_ITERATIONS = 50          # PyBullet's default; only joint limits use the solver
# The weld's and the held joints' rows, solved together (_constrain_rows): singular values of
# rows*(M + A)^-1*rows^T below this share of the largest count as dependence, whose reaction
# the rigid model leaves undetermined (the squeeze between the hands): it gets the least
# norm. Over the 1.32 million solves of 60 exp3_box_realistic runs the dependent rows are
# below 1e-13 (J's round-off), the determined ones at 6.3e-9 and above, but for two, at 1.7e-10
# and 8.6e-11; kept by the friction solve's 1e-11 cut-off, the first turned that squeeze into
# 4.3 kN between the wrists for one sample (13-20 N around it; docs/robot.md,
# scripts/weld_rows_conditioning.py).
WELD_ROWS_RCOND = 1e-9
JOINT_NAMES = robot_model.JOINT_NAMES
SIDES = robot_model.SIDES
WELD_FREQUENCY = 200.0          # rad/s: Baumgarte stabilisation of the weld, critically damped
JACOBIAN_STEP = 1e-4            # s: difference of J along q' for the bias J'*q'


# --- the plant ---------------------------------------------------------------------------
class DualArmPlant(Closing, Plant):
    """The dual-arm humanoid: 14 DC-motor joints, multibody dynamics by PyBullet.

    Same interface as :class:`arm_sim.plant.AnalyticJointPlant`.

    Parameters
    ----------
    model : absmc_common.motor_model.MotorJointModel
        Motor coefficients of the 14 joints (n*Kt, R/L, Kb/L, 1/L, B = b*Mt are used; Mt
        and N are the nominal values of the controller, unused here).
    disturbances : arm_sim.disturbances.DisturbanceSet
        Over :data:`JOINT_NAMES`: d2 (rad/s²), d3 (V), torque (N·m) per joint.
    initial_state : array_like, shape (3, 14)
        Rows q (rad, within the joint limits), dq (rad/s), i (A).
    period_ns : int
        Sample period Ts in ns.
    substeps : int
        Physics steps per sample (>= 1); the physics step is Ts/substeps. 2 (0.5 ms at
        1 kHz) costs about 0.2 ms of CPU per sample (docs/robot.md).
    armature : array_like, shape (14,), optional
        Reflected rotor inertias n²*J_rotor in kg·m² (>= 0); by default the robot's
        motors' (:func:`dual_arm_description.robot_model.motor_table`).
    inertia_changes : sequence of str or InertiaChange
        Link inertia changes, ``'<link> inertia add=A [start=T0] [end=T1] [shape=...]'``.
    urdf_path : str, optional
        The robot's URDF; by default the shipped ``urdf/dual_arm.urdf``.
    gravity : float
        Gravitational acceleration in m/s², along -z of the world (= torso) frame.
    solver_iterations : int
        PyBullet's numSolverIterations (joint-limit constraints only).
    box_mass : float
        Mass in kg of a box held rigidly between the hands from t = 0 (see the module
        documentation); 0: no box.
    box_size : tuple of float
        The box's edges in m along the left hand frame's x, y, z axes at the initial
        posture; its centre is midway between the two tool flanges.
    friction : arm_sim.friction.JointFriction, optional
        Coulomb, Stribeck and stiction beside B (None: viscous only); see "Friction" in
        the module documentation.
    """

    has_end_effectors = True
    can_render = True

    def __init__(self, model, disturbances, initial_state, period_ns, substeps=2,
                 armature=None, inertia_changes=(), urdf_path=None, gravity=GRAVITY,
                 solver_iterations=SOLVER_ITERATIONS, box_mass=0.0, box_size=BOX_SIZE,
                 friction=None):
        self._client = None
        self._rigid = None
        self._box_directory = None
        if int(substeps) < 1:
            raise ArmSimError(f'substeps must be >= 1, got {substeps!r}')
        n = len(JOINT_NAMES)
        if model.joint_count != n:
            raise ArmSimError(f'the dual-arm plant has {n} joints, the motor model '
                              f'{model.joint_count}')
        if tuple(disturbances.joint_names) != JOINT_NAMES:
            raise ArmSimError(f'disturbances must be over the joints {JOINT_NAMES}, got '
                              f'{tuple(disturbances.joint_names)}')
        self.model = model
        self.disturbances = disturbances
        self.period_ns = int(period_ns)
        self.substeps = int(substeps)
        self.joint_names = JOINT_NAMES
        self.urdf_path = urdf_path or robot_model.default_urdf_path()
        self._friction = model.b * model.torque_per_amp / model.a      # B in N·m·s/rad
        if armature is None:
            armature = robot_model.motor_table()['armature']
        self.armature = per_joint(armature, 'armature', n)
        if not np.all(self.armature >= 0.0):
            raise ArmSimError(f'armature must be >= 0 kg·m², got {self.armature}')
        self.inertia_changes = tuple(
            change if isinstance(change, InertiaChange) else parse_inertia_change(change)
            for change in inertia_changes)
        self._h = self.period_ns * 1e-9 / self.substeps
        self._armature_matrix = np.diag(self.armature)
        self._implicit_matrix = np.diag(self.armature + 0.5 * self._h * self._friction)
        self._sub_ns = [self.period_ns * k // self.substeps for k in range(self.substeps)]
        self._decay = np.exp(-model.r_over_l * self._h)
        self._needs_model = bool(np.any(self.armature > 0.0)) or disturbances.has('d2')
        self.friction = friction if friction is not None and friction.enabled else None
        self._stuck = np.zeros(n, dtype=bool)
        self._stopping = np.zeros(n, dtype=bool)
        self.unresolved_friction_solves = 0
        self._direction = np.zeros(n)
        if self.friction is not None:
            self._needs_model = True
        self.box = None
        self._model_urdf = self.urdf_path
        if not (math.isfinite(box_mass) and box_mass >= 0.0):
            raise ArmSimError(f'box mass must be >= 0 kg, got {box_mass!r}')
        if box_mass > 0.0:
            self._prepare_box(Box(float(box_mass), tuple(float(v) for v in box_size)),
                              np.asarray(initial_state, dtype=float)[0])
        self._rigid = RigidBodyModel(self._model_urdf, gravity, self.inertia_changes)
        self._connect(gravity, solver_iterations)
        if self.box is not None:
            self._connect_box()
        self._preload_inertia_configurations()
        self.step_index = 0
        self._inertia_key = ()
        self.state = initial_state

    # --- PyBullet world ------------------------------------------------------------------
    def _connect(self, gravity, solver_iterations):
        cid = pybullet.connect(pybullet.DIRECT)
        if cid < 0:
            raise ArmSimError('could not connect to a PyBullet DIRECT server')
        self._client = cid
        pybullet.setGravity(0.0, 0.0, -gravity, physicsClientId=cid)
        pybullet.setTimeStep(self._h, physicsClientId=cid)
        # Reaction wrenches about the joint origin, in the child link's frame.
        pybullet.setPhysicsEngineParameter(
            numSolverIterations=int(solver_iterations),
            jointFeedbackMode=pybullet.JOINT_FEEDBACK_IN_JOINT_FRAME, physicsClientId=cid)
        self._body, joints, self._links = load_robot(self._model_urdf, cid)
        body = self._body
        self._joints = [joints[name][0] for name in JOINT_NAMES]
        self._ee_joints = {side: joints[robot_model.EE_JOINTS[side]][0] for side in SIDES}
        self._ee_links = [self._links[robot_model.EE_LINKS[side]] for side in SIDES]
        for link in range(-1, pybullet.getNumJoints(body, physicsClientId=cid)):
            pybullet.changeDynamics(body, link, linearDamping=0.0, angularDamping=0.0,
                                    physicsClientId=cid)
        for joint in self._joints:
            pybullet.changeDynamics(body, joint, jointDamping=0.0,
                                    maxJointVelocity=MAX_JOINT_VELOCITY, physicsClientId=cid)
            # The default velocity motor holds the joint still (a velocity-0 constraint);
            # force 0 disables it, so the joint moves under the applied torque alone.
            pybullet.setJointMotorControl2(body, joint, pybullet.VELOCITY_CONTROL,
                                           targetVelocity=0.0, force=0.0, physicsClientId=cid)
        for joint in self._ee_joints.values():
            pybullet.enableJointForceTorqueSensor(body, joint, True, physicsClientId=cid)
        self._lower = np.array([pybullet.getJointInfo(body, j, physicsClientId=cid)[8]
                                for j in self._joints])
        self._upper = np.array([pybullet.getJointInfo(body, j, physicsClientId=cid)[9]
                                for j in self._joints])
        # Arm base frames are fixed to the torso: world -> base transforms, once.
        self._base_inverse = {}
        for side in SIDES:
            state = pybullet.getLinkState(body, self._links[robot_model.BASE_LINKS[side]],
                                          computeForwardKinematics=True, physicsClientId=cid)
            self._base_inverse[side] = invert(link_frame(state))

    def _prepare_box(self, box, q):
        """The URDF with the box on the left hand, and the weld's pose, for posture q."""
        if len(box.size) != 3 or not all(math.isfinite(v) and v > 0.0 for v in box.size):
            raise ArmSimError(f'box size must be three lengths > 0 m, got {box.size!r}')
        if q.shape != (len(JOINT_NAMES),) or not np.all(np.isfinite(q)):
            raise ArmSimError(f'initial_state: expected 14 finite positions, got {q!r}')
        poses = flange_poses(self.urdf_path, q)
        (p_left, o_left), (p_right, o_right) = poses['left'], poses['right']
        rotation = np.array(pybullet.getMatrixFromQuaternion(o_left)).reshape(3, 3)
        centre = rotation.T @ (0.5 * (p_right - p_left))      # in the left hand frame
        with open(self.urdf_path, encoding='utf-8') as stream:
            text = box_urdf(stream.read(), box, centre)
        self._box_directory = tempfile.mkdtemp(prefix='dual_arm_box_')
        self._model_urdf = os.path.join(self._box_directory, 'dual_arm_box.urdf')
        with open(self._model_urdf, 'w', encoding='utf-8') as stream:
            stream.write(text)
        # The right flange's pose in the box frame: what the weld keeps.
        box_frame = compose((p_left, o_left), (centre, np.array((0.0, 0.0, 0.0, 1.0))))
        self._weld_pose = compose(invert(box_frame), (p_right, o_right))
        self.box = box

    def _connect_box(self):
        """Link indices and the weld's points in the links' frames."""
        self._box_link = self._links[BOX_LINK]
        self._right_ee_link = self._links[robot_model.EE_LINKS['right']]
        self._needs_model = True
        # calculateJacobian takes the point in the link (URDF) frame, as measured against
        # PyBullet's link velocities (tested): the right flange is its frame's origin.
        self._weld_points = {self._right_ee_link: [0.0, 0.0, 0.0],
                             self._box_link: list(self._weld_pose[0])}
        self._jacobian_zeros = [0.0] * len(JOINT_NAMES)

    def _weld_jacobian(self, q):
        """J (6, 14) of the weld: right flange minus its box point, linear then angular."""
        body = self._rigid.body(())
        cid = self._rigid.client
        q = q.tolist()
        zeros = self._jacobian_zeros
        right = pybullet.calculateJacobian(body, self._right_ee_link,
                                           self._weld_points[self._right_ee_link], q, zeros,
                                           zeros, physicsClientId=cid)
        box = pybullet.calculateJacobian(body, self._box_link,
                                         self._weld_points[self._box_link], q, zeros, zeros,
                                         physicsClientId=cid)
        return np.array(right[0] + right[1]) - np.array(box[0] + box[1])

    def _weld_error(self):
        """Weld drift at PyBullet's current state: (position error (3,) m, rotation vector
        (3,) rad, right flange point (3,), box point (3,)), world frame."""
        right, box = (link_frame(state) for state in pybullet.getLinkStates(
            self._body, [self._right_ee_link, self._box_link], computeForwardKinematics=True,
            physicsClientId=self._client))
        box_point, target = compose(box, self._weld_pose)
        right_point = right[0]
        rotation = rotation_vector(quaternion_multiply(right[1],
                                                       quaternion_conjugate(target)))
        return right_point - box_point, rotation, right_point, box_point

    def _weld_rows(self, q, w):
        """The weld's constraint J*q'' = target: (J (6, 14), target (6,), right flange point
        (3,), box point (3,)), world frame."""
        jacobian = self._weld_jacobian(q)
        # J'*q' by a forward difference along q' (error O(JACOBIAN_STEP*|q'|^3), far below
        # what the Baumgarte term corrects).
        bias = (self._weld_jacobian(q + JACOBIAN_STEP * w) - jacobian) @ w / JACOBIAN_STEP
        position_error, rotation_error, right_point, box_point = self._weld_error()
        omega = WELD_FREQUENCY
        target = (-bias - 2.0 * omega * (jacobian @ w)
                  - omega * omega * np.concatenate((position_error, rotation_error)))
        return jacobian, target, right_point, box_point

    def _constrain(self, matrix, acceleration, q, w):
        """Closed-chain acceleration with the box weld.

        Parameters
        ----------
        matrix : ndarray, shape (14, 14)
            The matrix multiplying q'' - d2 (M + A, plus the implicit friction term).
        acceleration : ndarray, shape (14,)
            q'' without the weld, rad/s².
        q, w : ndarray, shape (14,)
            Positions (rad, PyBullet's current state) and velocities (rad/s).

        Returns
        -------
        tuple
            (q'' with the weld's wrench, Weld), or (acceleration, None) without a box.
        """
        if self.box is None:
            return acceleration, None
        jacobian, target, right_point, box_point = self._weld_rows(q, w)
        mobility = np.linalg.solve(matrix, jacobian.T)               # (M + A)^-1 J^T
        wrench = np.linalg.solve(jacobian @ mobility, target - jacobian @ acceleration)
        return acceleration + mobility @ wrench, Weld(wrench, jacobian, right_point, box_point)

    def _apply_weld(self, weld):
        """Apply the weld's wrench to the right hand and its opposite to the box (one step)."""
        if weld is None:
            return
        cid = self._client
        force, torque = weld.wrench[:3].tolist(), weld.wrench[3:].tolist()
        pybullet.applyExternalForce(self._body, self._right_ee_link, force,
                                    weld.right_point.tolist(), pybullet.WORLD_FRAME,
                                    physicsClientId=cid)
        pybullet.applyExternalTorque(self._body, self._right_ee_link, torque,
                                     pybullet.WORLD_FRAME, physicsClientId=cid)
        pybullet.applyExternalForce(self._body, self._box_link, [-f for f in force],
                                    weld.box_point.tolist(), pybullet.WORLD_FRAME,
                                    physicsClientId=cid)
        pybullet.applyExternalTorque(self._body, self._box_link, [-f for f in torque],
                                     pybullet.WORLD_FRAME, physicsClientId=cid)

    @staticmethod
    def _pybullet_torque(mass, bias, acceleration, weld):
        """tau' = h + M*q'' - J^T*lambda: PyBullet's step then gives q'' (weld applied)."""
        tau = bias + mass @ acceleration
        if weld is not None:
            tau = tau - weld.jacobian.T @ weld.wrench
        return tau

    def _preload_inertia_configurations(self):
        """Load the rigid-body copies of every configuration met between window edges."""
        edges = {0}
        for change in self.inertia_changes:
            edges.add(round(change.start * 1e9))
            if not math.isinf(change.end):
                edges.update((round(change.end * 1e9), round(change.end * 1e9) + 1))
        for t_ns in sorted(edges):
            self._rigid.body(self._key_at(max(t_ns, 0)))

    def _key_at(self, t_ns):
        return tuple(k for k, change in enumerate(self.inertia_changes)
                     if change.active(t_ns))

    def _update_inertia(self, t_ns):
        """Apply the inertia configuration in force at t_ns (ns) to the simulated body."""
        key = self._key_at(t_ns)
        if key == self._inertia_key:
            return
        for link, diagonal in self._rigid.inertia_diagonals(key).items():
            pybullet.changeDynamics(self._body, self._links[link],
                                    localInertiaDiagonal=diagonal.tolist(),
                                    physicsClientId=self._client)
        self._inertia_key = key

    def close(self):
        """Disconnect from PyBullet; the plant cannot step afterwards."""
        if self._client is not None:
            if pybullet.isConnected(physicsClientId=self._client):
                pybullet.disconnect(physicsClientId=self._client)
            self._client = None
        if self._rigid is not None:
            self._rigid.close()
            self._rigid = None
        if self._box_directory is not None:
            shutil.rmtree(self._box_directory, ignore_errors=True)
            self._box_directory = None

    # --- interface of AnalyticJointPlant -------------------------------------------------
    @property
    def joint_count(self):
        """Number of joints n (14)."""
        return len(JOINT_NAMES)

    @property
    def time_ns(self):
        """Time of the current sample in ns."""
        return self.step_index * self.period_ns

    @property
    def joint_limits(self):
        """(lower, upper) joint position limits from the URDF, shape (14,) each, rad."""
        return self._lower.copy(), self._upper.copy()

    @property
    def state(self):
        """State at the current sample, read-only, shape (3, 14): q (rad), dq (rad/s), i (A).

        Assigning a (3, 14) array resets PyBullet's joints to it (time is kept).
        """
        return self._state

    @state.setter
    def state(self, value):
        n = self.joint_count
        state = np.array(value, dtype=float)
        if state.shape != (3, n) or not np.all(np.isfinite(state)):
            raise ArmSimError(f'state: expected a finite (3, {n}) array, got {value!r}')
        q, v, i = state
        outside = (q < self._lower) | (q > self._upper)
        if np.any(outside):
            names = [JOINT_NAMES[k] for k in np.flatnonzero(outside)]
            raise ArmSimError(f'state: {", ".join(names)} outside the joint limits '
                              f'[{self._lower.round(4).tolist()}, '
                              f'{self._upper.round(4).tolist()}] rad')
        self._ensure_open()
        t_ns = self.time_ns
        self._update_inertia(t_ns)
        t = ns_to_s(t_ns)
        # PyBullet's velocity is the half-step one, w = v - h/2*a.
        mass = self._rigid.mass_matrix(self._inertia_key, q)
        bias = self._rigid.bias(self._inertia_key, q, v)
        torque, d2 = self._external(t)
        tau = self.model.torque_per_amp * i - self._friction * v + torque
        matrix = mass + self._armature_matrix
        if self.box is not None:
            for k, joint in enumerate(self._joints):   # the weld's drift is read from PyBullet
                pybullet.resetJointState(self._body, joint, q[k], v[k],
                                         physicsClientId=self._client)
        if self.friction is not None:
            acceleration, _ = self._stick_slip(matrix, tau - bias, d2, q, v, v)
        else:
            acceleration = np.linalg.solve(matrix, tau - bias) + d2
            if self.box is not None:
                acceleration, _ = self._constrain(matrix, acceleration, q, v)
        w = v - 0.5 * self._h * acceleration
        for k, joint in enumerate(self._joints):
            pybullet.resetJointState(self._body, joint, q[k], w[k],
                                     physicsClientId=self._client)
        self._current = i.copy()
        self._w = w
        self._sample = self._acceleration(q, w, i, t)
        self._w_previous = w - self._h * self._sample[0]
        self._set_state(q, v, i)

    def _set_state(self, q, v, i):
        state = np.array((q, v, i))
        state.flags.writeable = False
        self._state = state

    def _ensure_open(self):
        if self._client is None:
            raise ArmSimError('the dual-arm plant is closed')

    def _ensure_box(self):
        self._ensure_open()
        if self.box is None:
            raise ArmSimError('the plant carries no box (box mass 0)')

    def true_disturbance(self):
        """True lumped disturbances at the current sample, as the NDO should estimate them.

        Returns
        -------
        ndarray, shape (2, 14)
            Row 0: D2 = q''_true - (a*i - b*dq + c*sin(q)) in rad/s², q''_true from the
            dynamics at the sample; row 1: D3 = -d3/L in A/s.
        """
        q, v, i = self._state
        d3 = self.disturbances.evaluate('d3', ns_to_s(self.time_ns))
        d2 = self._sample[0] - self.model.phi2(q, v, i)
        return np.vstack((d2, -d3 / self.model.inductance))

    # --- dynamics ------------------------------------------------------------------------
    def _external(self, t):
        """Torque (N·m) and acceleration (rad/s²) disturbances at t (s), shape (14,) each."""
        dist = self.disturbances
        torque = dist.evaluate('torque', t) if dist.has('torque') else 0.0
        d2 = dist.evaluate('d2', t) if dist.has('d2') else 0.0
        return torque, d2

    def _acceleration(self, q, w, i, t):
        """Joint accelerations at a sample, the velocity v = w + h/2*a implicit in -B*v.

        Parameters
        ----------
        q, w : ndarray, shape (14,)
            Positions (rad) and PyBullet's half-step velocities (rad/s).
        i : ndarray, shape (14,)
            Currents in A.
        t : float
            Time in s.

        Returns
        -------
        tuple
            (a in rad/s², the torque tau' in N·m that makes PyBullet's step apply a, the
            box weld (Weld) or None).
        """
        key = self._inertia_key
        mass = self._rigid.mass_matrix(key, q)
        bias = self._rigid.bias(key, q, w)
        torque, d2 = self._external(t)
        drive = self.model.torque_per_amp * i + torque
        # (M + A)*(a - d2) = drive - B*(w + h/2*a) - h(q, w), solved for a - d2:
        matrix = mass + self._implicit_matrix
        force = drive - self._friction * (w + 0.5 * self._h * d2) - bias
        if self.friction is not None:
            acceleration, weld = self._stick_slip(matrix, force, d2, q, w, w, stop=True)
        else:
            acceleration = np.linalg.solve(matrix, force) + d2
            acceleration, weld = self._constrain(matrix, acceleration, q, w)
        return acceleration, self._pybullet_torque(mass, bias, acceleration, weld), weld

    def _explicit_torque(self, q, w, v, i, t):
        """Torque tau' (N·m) to apply to PyBullet at an inner step, v (rad/s) explicit.

        Returns
        -------
        tuple
            (tau', the box weld (Weld) or None).
        """
        torque, d2 = self._external(t)
        tau = self.model.torque_per_amp * i - self._friction * v + torque
        if not self._needs_model:
            return tau, None
        key = self._inertia_key
        mass = self._rigid.mass_matrix(key, q)
        bias = self._rigid.bias(key, q, w)
        matrix = mass + self._armature_matrix
        if self.friction is not None:
            acceleration, weld = self._stick_slip(matrix, tau - bias, d2, q, w, v, stop=True)
        else:
            acceleration = np.linalg.solve(matrix, tau - bias) + d2
            acceleration, weld = self._constrain(matrix, acceleration, q, w)
        return self._pybullet_torque(mass, bias, acceleration, weld), weld

    def _stick_slip(self, matrix, force, d2, q, w, v, stop=False):
        """Accelerations with stick/slip friction, solved at the velocity of the step's end.

        Friction is the torque f_j at each joint, |f_j| <= F_j (breakaway for a joint at
        rest, v exactly 0; level(|v|) for a moving one), that opposes the joint's velocity
        at the end of the coming physics step of h, w+ = w + h*q'', and holds that velocity
        at 0 where it can (maximal dissipation; a bounded linear complementarity problem):
        f_j = -F_j*sign(w+_j) where w+_j != 0, |f_j| <= F_j where w+_j = 0. The joints held
        at 0 are the stuck ones and, with ``stop``, the moving ones stopped within the step;
        every friction torque acts at its own joint, with the box weld's rows kept, so the
        wrist sensors read the forces that change the load's momentum. q'' and the weld's
        wrench follow from f (:func:`arm_sim.friction_solve.friction_torques` solves for it).

        Parameters
        ----------
        matrix : ndarray, shape (14, 14)
            The matrix multiplying q'' - d2.
        force : ndarray, shape (14,)
            Every generalised force but this friction (motor, viscous, disturbance, minus
            the bias h), N·m.
        d2 : ndarray or float
            Acceleration disturbance, rad/s².
        q, w : ndarray, shape (14,)
            Positions (rad) and the velocities the weld is evaluated at (rad/s): PyBullet's
            half-step velocities, which its step integrates.
        v : ndarray, shape (14,)
            Velocities that set the friction (rad/s).
        stop : bool
            The accelerations of a physics step: moving joints may be stopped within it
            (:meth:`_hold` then sets their velocity to exactly 0). Without, only the joints
            at rest are solved for (the acceleration at a state) and moving ones get
            -sign(v)*level(|v|).

        Returns
        -------
        tuple
            (q'' (14,) rad/s², exactly 0 on stuck joints; the box weld (Weld) or None).
        """
        friction = self.friction
        rest = v == 0.0
        limit = np.where(rest, friction.breakaway, friction.level(v))
        mobility = np.linalg.inv(matrix)
        free = mobility @ force + d2                 # q'' without friction and weld
        coupling = mobility
        weld_rows = None
        if self.box is not None:
            weld_rows = self._weld_rows(q, w)
            jacobian = weld_rows[0]
            weld_mobility = mobility @ jacobian.T                     # (M + A)^-1 J^T
            gain = np.linalg.solve(jacobian @ weld_mobility, np.eye(jacobian.shape[0]))
            coupling = mobility - weld_mobility @ gain @ weld_mobility.T
            # The weld's end velocity J*w+ held at 0 for the friction law: its Baumgarte
            # drift correction would otherwise have to move stuck joints, at any friction.
            offset = w / self._h + free
            offset = offset - weld_mobility @ (gain @ (jacobian @ offset))
        else:
            offset = w / self._h + free
        start = np.where(rest, 0.0, -np.sign(v) * limit)
        fixed = ~rest if not stop else np.zeros(rest.shape, dtype=bool)
        torque, resolved = friction_torques(coupling, offset, limit, start, fixed)
        self.unresolved_friction_solves += not resolved
        held = np.abs(torque) < limit
        stuck = held & rest
        # The held joints as rows beside the weld's (drift correction included), the
        # others' friction as solved: q'' and the weld's wrench.
        target = np.where(rest, 0.0, -w / self._h)[held]
        acceleration = mobility @ (force + np.where(held, 0.0, torque)) + d2
        acceleration, weld, _ = self._constrain_rows(acceleration, weld_rows, held, target,
                                                     mobility)
        acceleration[stuck] = 0.0
        self._stuck = stuck
        self._stopping = held & ~rest
        self._direction = np.where(held, 0.0, -np.sign(torque))
        return acceleration, weld

    @staticmethod
    def _constrain_rows(acceleration, weld_rows, locked, locked_target, mobility):
        """The weld's rows (``weld_rows`` from :meth:`_weld_rows`, or None) and the rows
        q''_j = target_j of the ``locked`` joints, solved for their reactions.

        Returns
        -------
        tuple
            (q'', the box weld (Weld) or None, the locked joints' reactions in N·m, in joint
            order); with the box, the smallest reactions when the rows are dependent (the
            weld and the locked joints can lock more than the chain's 8 degrees of
            freedom: statically indeterminate), least squares when their targets disagree.
        """
        rows = np.eye(locked.size)[locked]
        target = np.asarray(locked_target, dtype=float)
        if weld_rows is None:
            if not locked.any():
                return acceleration, None, np.zeros(0)
            reaction = np.linalg.solve(rows @ mobility @ rows.T, target - rows @ acceleration)
            return acceleration + mobility @ rows.T @ reaction, None, reaction
        jacobian, weld_target, right_point, box_point = weld_rows
        rows = np.vstack((jacobian, rows))
        target = np.concatenate((weld_target, target))
        response = mobility @ rows.T
        reaction = np.linalg.lstsq(rows @ response, target - rows @ acceleration,
                                   rcond=WELD_ROWS_RCOND)[0]
        weld_count = jacobian.shape[0]
        weld = Weld(reaction[:weld_count], jacobian, right_point, box_point)
        return acceleration + response @ reaction, weld, reaction[weld_count:]

    def _hold(self, q_start, states, w_previous):
        """After a physics step with friction: stuck joints back to exactly where they were
        and at rest, joints stopped within the step (:meth:`_stick_slip`) at exactly 0, so
        that the next step's :meth:`_stick_slip` sticks or reverses them. Both resets are of
        round-off size: the step's constraint rows brought those joints there. A velocity
        that still changed sign (not foreseen by the step's solve) is stopped too.

        Returns
        -------
        tuple
            (q (14,), w (14,), w_previous (14,)).
        """
        q = np.array([s[0] for s in states])
        w = np.array([s[1] for s in states])
        stuck = self._stuck
        crossed = ~stuck & ~self._stopping & (w * self._direction < 0.0)
        stop = stuck | self._stopping | crossed
        if stop.any():
            q[stuck] = q_start[stuck]
            w[stop] = 0.0
            w_previous = np.where(stop, 0.0, w_previous)
            for k in np.flatnonzero(stop):
                pybullet.resetJointState(self._body, self._joints[k], q[k], 0.0,
                                         physicsClientId=self._client)
        return q, w, w_previous

    def step(self, command):
        """Apply the voltage command over one sample and advance to the next sample.

        Parameters
        ----------
        command : array_like, shape (14,)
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
        self._ensure_open()
        m = self.model
        h = self._h
        cid = self._client
        body = self._body
        joints = self._joints
        dist = self.disturbances
        has_d3 = dist.has('d3')
        t0_ns = self.time_ns
        gu = m.g * u
        i = self._current
        w = self._w
        w_previous = self._w_previous
        q = self._state[0]
        _, tau, weld = self._sample
        for sub in range(self.substeps):
            t_ns = t0_ns + self._sub_ns[sub]
            t = ns_to_s(t_ns)
            if sub:
                self._update_inertia(t_ns)
                v = 1.5 * w - 0.5 * w_previous         # velocity at t, second order
                tau, weld = self._explicit_torque(q, w, v, i, t)
            pybullet.setJointMotorControlArray(body, joints, pybullet.TORQUE_CONTROL,
                                               forces=tau.tolist(), physicsClientId=cid)
            self._apply_weld(weld)
            pybullet.stepSimulation(physicsClientId=cid)
            w_previous = w
            states = pybullet.getJointStates(body, joints, physicsClientId=cid)
            if self.friction is not None:
                q, w, w_previous = self._hold(q, states, w_previous)
            else:
                q = np.array([s[0] for s in states])
                w = np.array([s[1] for s in states])    # velocity at t + h/2
            drive = gu
            if has_d3:
                drive = gu - m.g * dist.evaluate('d3', t + 0.5 * h)
            # Exact over the step with w held: i -> (g*(u - d3) - (Kb/L)*w)/(R/L).
            i_final = (drive - m.kb_over_l * w) / m.r_over_l
            i = i_final + (i - i_final) * self._decay
        self.step_index += 1
        t1_ns = self.time_ns
        self._update_inertia(t1_ns)
        self._sample = self._acceleration(q, w, i, ns_to_s(t1_ns))
        v = w + 0.5 * h * self._sample[0]
        self._current = i
        self._w = w
        self._w_previous = w_previous
        self._set_state(q, v, i)
        self._drive_check()
        return u

    # --- robot quantities ----------------------------------------------------------------
    def _posture(self, q):
        if q is None:
            return self._state[0]
        q = np.asarray(q, dtype=float)
        if q.shape != (self.joint_count,) or not np.all(np.isfinite(q)):
            raise ArmSimError(f'q: expected {self.joint_count} finite positions, got {q!r}')
        return q

    def gravity_torques(self, q=None):
        """Joint torques in N·m that hold the arms still against gravity at q, shape (14,).

        With a box the load sharing of the closed chain is not unique (any internal wrench
        of the weld can be added): this returns the torques of the smallest motor currents,
        min |tau/(n*Kt)| subject to tau = G(q) - J^T*lambda, which share the box between
        the arms (equally at a mirror-symmetric posture).

        Parameters
        ----------
        q : array_like, shape (14,), optional
            Joint positions in rad; by default the current ones.
        """
        self._ensure_open()
        q = self._posture(q)
        gravity = self._rigid.bias(self._inertia_key, q, np.zeros(self.joint_count))
        if self.box is None:
            return gravity
        jacobian = self._weld_jacobian(q)
        weight = 1.0 / self.model.torque_per_amp ** 2
        wrench = np.linalg.solve((jacobian * weight) @ jacobian.T, jacobian @ (weight * gravity))
        return gravity - jacobian.T @ wrench

    def hold_currents(self, q=None):
        """Motor currents in A whose torque n*Kt*i equals :meth:`gravity_torques`, (14,)."""
        return self.gravity_torques(q) / self.model.torque_per_amp

    def joint_space_inertia(self, q=None):
        """M(q) + A in kg·m², shape (14, 14): rigid bodies plus reflected rotor inertia."""
        self._ensure_open()
        q = self._posture(q)
        return self._rigid.mass_matrix(self._inertia_key, q) + self._armature_matrix

    def end_effector_poses(self):
        """Poses of the hand frames ``left_ee`` and ``right_ee`` at the current sample.

        Returns
        -------
        dict
            ``{'left': {'world': Pose, 'base': Pose}, 'right': {...}}``: position (3,) in m
            and quaternion (x, y, z, w) of the end-effector frame in the world (= torso)
            frame and in the arm's base frame (``left_base`` / ``right_base``), in double
            precision (composed from the centre-of-mass frames, see
            :func:`absmc_common.spatial.link_frame`).
        """
        self._ensure_open()
        states = pybullet.getLinkStates(self._body, self._ee_links,
                                        computeForwardKinematics=True,
                                        physicsClientId=self._client)
        poses = {}
        for side, state in zip(SIDES, states):
            world = link_frame(state)
            base = compose(self._base_inverse[side], world)
            poses[side] = {'world': Pose(*world), 'base': Pose(*base)}
        return poses

    def box_pose(self):
        """Pose of the box's centre in the world frame at the current sample.

        Raises
        ------
        ArmSimError
            Without a box.
        """
        self._ensure_box()
        state = pybullet.getLinkState(self._body, self._box_link, computeForwardKinematics=True,
                                      physicsClientId=self._client)
        return Pose(*link_frame(state))

    def box_closure(self):
        """The weld between the box and the right hand at the current sample.

        Returns
        -------
        tuple
            (wrench (6,): force in N at the right flange and torque in N·m that the box
            exerts on the right hand, world frame, as applied over the coming step;
            position drift of the weld in m; angular drift in rad).

        Raises
        ------
        ArmSimError
            Without a box.
        """
        self._ensure_box()
        position_error, rotation_error, _, _ = self._weld_error()
        return (self._sample[2].wrench.copy(), float(np.linalg.norm(position_error)),
                float(np.linalg.norm(rotation_error)))

    def render_image(self, width=640, height=480, target=(0.3, 0.0, 0.25), distance=1.6,
                     yaw=50.0, pitch=-20.0, fov=45.0):
        """Picture of the robot (and the box) at the current sample, rendered headless.

        PyBullet's software TinyRenderer (ER_TINY_RENDERER, no display or GPU needed), with
        a camera orbiting ``target``.

        Parameters
        ----------
        width, height : int
            Image size in pixels.
        target : tuple of float
            Point looked at, world frame, m.
        distance : float
            Camera distance from the target in m.
        yaw, pitch : float
            Camera yaw about the world z axis and pitch (negative: from above) in degrees,
            as pybullet.computeViewMatrixFromYawPitchRoll takes them.
        fov : float
            Vertical field of view in degrees.

        Returns
        -------
        ndarray, shape (height, width, 3), uint8
            RGB image.
        """
        self._ensure_open()
        cid = self._client
        view = pybullet.computeViewMatrixFromYawPitchRoll(list(target), distance, yaw, pitch,
                                                          0.0, 2, physicsClientId=cid)
        projection = pybullet.computeProjectionMatrixFOV(fov, width / height, 0.05, 10.0,
                                                         physicsClientId=cid)
        image = pybullet.getCameraImage(int(width), int(height), view, projection,
                                        renderer=pybullet.ER_TINY_RENDERER,
                                        physicsClientId=cid)[2]
        return np.reshape(np.asarray(image, dtype=np.uint8), (int(height), int(width), 4))[
            :, :, :3].copy()

    def wrist_wrenches(self, frame='sensor'):
        """Wrenches measured by the wrist force/torque sensors (joints ``<side>_ee_joint``).

        The wrench is the one the hand (and whatever it holds) exerts on the arm, about the
        sensor origin (the tool flange, origin of the ``<side>_ee`` frame), as a wrist
        sensor reads it: at rest, the hand's weight and its moment. It comes from the last
        physics step (zeros before the first step).

        Parameters
        ----------
        frame : str
            ``'sensor'``: components in the ``<side>_ee`` frame; ``'world'``: in the world.

        Returns
        -------
        dict
            ``{'left': Wrench, 'right': Wrench}``, force (3,) in N, torque (3,) in N·m.
        """
        if frame not in ('sensor', 'world'):
            raise ArmSimError(f"frame: expected 'sensor' or 'world', got {frame!r}")
        self._ensure_open()
        wrenches = {}
        for side in SIDES:
            reaction = np.array(pybullet.getJointState(
                self._body, self._ee_joints[side], physicsClientId=self._client)[2])
            # PyBullet gives the parent's wrench on the child (the hand): negate.
            force, torque = -reaction[:3], -reaction[3:]
            if frame == 'world':
                state = pybullet.getLinkState(self._body, self._ee_joints[side],
                                              computeForwardKinematics=True,
                                              physicsClientId=self._client)
                rotation = np.array(pybullet.getMatrixFromQuaternion(state[5])).reshape(3, 3)
                force, torque = rotation @ force, rotation @ torque
            wrenches[side] = Wrench(force, torque)
        return wrenches


# --- factory (for arm_sim.config) ----------------------------------------------------
def build_dual_arm_plant(values, joint_names, period_ns, friction=None):
    """Build the dual-arm plant from validated arm_sim parameters.

    Uses ``motor.*``, ``substeps``, ``initial_position``, ``initial_velocity``,
    ``initial_current``, ``disturbances`` (channel terms and inertia changes mixed) and, when
    present, ``dual_arm.rotor_inertia``, ``dual_arm.urdf``, ``box.mass`` and ``box.size``.

    Raises
    ------
    ArmSimError
        When the joint names are not the robot's, or for a bad term or array.
    """
    n = len(JOINT_NAMES)
    if tuple(joint_names) != JOINT_NAMES:
        raise ArmSimError('plant_type dual_arm needs joint_names = [' + ', '.join(JOINT_NAMES)
                          + f'], got {list(joint_names)}')
    model = MotorJointModel.from_parameters(values, 'motor', n)
    channels, inertia = split_disturbance_specs(values['disturbances'])
    disturbances = DisturbanceSet(joint_names, channels)
    rotor = per_joint(values['dual_arm.rotor_inertia'], 'dual_arm.rotor_inertia', n)
    armature = per_joint(values['motor.gear_ratio'], 'motor.gear_ratio', n) ** 2 * rotor
    state = np.vstack([per_joint(values[key], key, n) for key in
                       ('initial_position', 'initial_velocity', 'initial_current')])
    return DualArmPlant(model, disturbances, state, period_ns, substeps=values['substeps'],
                        armature=armature, inertia_changes=inertia,
                        urdf_path=values['dual_arm.urdf'] or None,
                        box_mass=values.get('box.mass', 0.0),
                        box_size=tuple(values.get('box.size', BOX_SIZE)), friction=friction)
