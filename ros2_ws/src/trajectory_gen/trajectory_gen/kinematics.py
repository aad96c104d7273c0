"""Kinematics of the dual-arm humanoid's hands on the shipped URDF, with PyBullet (ROS-free).

Forward kinematics, Jacobians and inverse kinematics of each hand frame (``left_ee``,
``right_ee``) in its arm's base frame (``left_base``, ``right_base``), see docs/robot.md.
PyBullet is imported when a :class:`DualArmKinematics` is created, never at module import,
so that trajectories without inverse kinematics (the joint-space sine) do not load it.

Precision. ``getLinkState`` reports the link frame (``worldLinkFramePosition``) in single
precision (steps of 3e-8 m), which would put noise into numerically differentiated joint
paths. The hand frame is therefore composed here, in double precision, from the link's
centre-of-mass frame (reported in double precision) and its local inertial frame (from the
URDF). ``calculateJacobian``'s point is documented as relative to the centre of mass, but
the PyBullet in use (3.2.x) takes it in the link frame: at construction the Jacobian is
compared with finite differences of the forward kinematics for both readings and the one
that matches is used (any other outcome is an error).

Inverse kinematics (:meth:`DualArmKinematics.solve`): Gauss-Newton iterations on the task
error (position, and orientation when one is given) with a damped least-squares step from
the SVD of PyBullet's Jacobian (damped only where its smallest singular value falls below
SINGULAR, so that away from singularities the step is the exact pseudo-inverse one), plus
the exact null-space projection of the pull towards a rest posture q_r. The fixed point
of the iteration is the Karush-Kuhn-Tucker point of

    minimise |q - q_r|²  subject to  hand pose(q) = target,

so the solution is a smooth function of the target (no drift along the self-motion of the
redundant 7-DOF arm, no dependence on the iteration history): differentiating a sampled
joint path numerically is then legitimate.
"""

import numpy as np

from absmc_common.resources import Closing
from absmc_common.spatial import link_frame_matrix, orientation_error, rotation_matrix
from dual_arm_description import robot_model
from trajectory_gen.errors import TrajectoryError

SIDES = robot_model.SIDES
JOINTS_PER_ARM = robot_model.JOINTS_PER_ARM
JOINT_NAMES = robot_model.JOINT_NAMES

SINGULAR = 0.02             # m/rad: damping starts when the smallest singular value is below
DAMPING = 0.02              # m/rad: the damping lambda at a singularity, in
#                             J^T (J J^T + lambda² I)^-1 (lambda² = DAMPING²*(1 - (s/SINGULAR)²))
MAX_STEP = 0.2              # rad: largest joint step of one iteration (robustness far away)
STEP_TOLERANCE = 1e-12      # rad: converged when the joint step is this small
MAX_ITERATIONS = 200


class DualArmKinematics(Closing):
    """Hand poses, Jacobians and inverse kinematics of both arms, in their base frames.

    Parameters
    ----------
    urdf_path : str, optional
        The robot description; default the shipped ``dual_arm_description/urdf/dual_arm.urdf``.

    Notes
    -----
    Holds a PyBullet DIRECT client of its own (visual and collision shapes not loaded);
    :meth:`close` disconnects it (also on garbage collection). Joint vectors are per arm,
    shape (7,), in rad, in the order ``<side>_joint_1..7``.
    """

    def __init__(self, urdf_path=None):
        import pybullet   # lazily: see the module docstring
        self._pb = pybullet
        self.urdf_path = urdf_path or robot_model.default_urdf_path()
        self._client = pybullet.connect(pybullet.DIRECT)
        if self._client < 0:
            raise TrajectoryError('could not connect to a PyBullet DIRECT server')
        cid = self._client
        try:
            self._body = pybullet.loadURDF(
                self.urdf_path, useFixedBase=True,
                flags=(pybullet.URDF_USE_INERTIA_FROM_FILE | pybullet.URDF_IGNORE_VISUAL_SHAPES
                       | pybullet.URDF_IGNORE_COLLISION_SHAPES), physicsClientId=cid)
        except pybullet.error as error:
            self.close()
            raise TrajectoryError(f'PyBullet could not load {self.urdf_path!r}: {error}') \
                from None
        links, joints = {}, {}
        for index in range(pybullet.getNumJoints(self._body, physicsClientId=cid)):
            info = pybullet.getJointInfo(self._body, index, physicsClientId=cid)
            links[info[12].decode()] = index
            if info[2] == pybullet.JOINT_REVOLUTE:
                joints[info[1].decode()] = index
        if tuple(joints) != JOINT_NAMES:
            self.close()
            raise TrajectoryError(f'{self.urdf_path!r}: expected the revolute joints '
                                  f'{JOINT_NAMES}, got {tuple(joints)}')
        self._joints = {side: [joints[f'{side}_joint_{k}'] for k in range(1, 8)]
                        for side in SIDES}
        self._ee = {side: links[robot_model.EE_LINKS[side]] for side in SIDES}
        self._q = np.zeros(len(JOINT_NAMES))
        self._base = {}
        self._jacobian_point = {}
        for side in SIDES:
            state = pybullet.getLinkState(self._body, links[robot_model.BASE_LINKS[side]],
                                          computeForwardKinematics=True, physicsClientId=cid)
            # Fixed base frames: compose in double precision from the centre-of-mass frame.
            self._base[side] = link_frame_matrix(state)
            ee_state = pybullet.getLinkState(self._body, self._ee[side], physicsClientId=cid)
            # Hand frame origin in the hand's centre-of-mass (inertial) frame: the documented
            # reading of calculateJacobian's point (see _calibrate_jacobian_point).
            r_inertial = rotation_matrix(ee_state[3])
            self._jacobian_point[side] = (-r_inertial.T @ np.asarray(ee_state[2])).tolist()
        self._calibrate_jacobian_point()

    def _calibrate_jacobian_point(self):
        """Choose the reading of calculateJacobian's point that matches the kinematics."""
        q = np.array(robot_model.POSTURES['ready'])
        step = 1e-6
        for side in SIDES:
            numeric = np.empty((3, JOINTS_PER_ARM))
            for j in range(JOINTS_PER_ARM):
                dq = np.zeros(JOINTS_PER_ARM)
                dq[j] = step
                numeric[:, j] = (self.forward(side, q + dq)[0]
                                 - self.forward(side, q - dq)[0]) / (2.0 * step)
            errors = {}
            for point in ([0.0, 0.0, 0.0], list(self._jacobian_point[side])):
                self._jacobian_point[side] = point
                errors[tuple(point)] = np.max(np.abs(self.jacobian(side, q)[:3] - numeric))
            point, error = min(errors.items(), key=lambda item: item[1])
            if error > 1e-6:
                self.close()
                raise TrajectoryError(
                    f'PyBullet Jacobian of {robot_model.EE_LINKS[side]} does not match its '
                    f'forward kinematics (error {error:.3g} m/rad)')
            self._jacobian_point[side] = list(point)

    def close(self):
        """Disconnect the PyBullet client."""
        client, self._client = getattr(self, '_client', None), None
        if client is not None and client >= 0 and self._pb.isConnected(physicsClientId=client):
            self._pb.disconnect(physicsClientId=client)

    def _check_side(self, side):
        if side not in SIDES:
            raise TrajectoryError(f'unknown arm {side!r}; expected one of: ' + ', '.join(SIDES))
        if self._client is None:
            raise TrajectoryError('the kinematics client is closed')

    def _set(self, side, q):
        q = np.asarray(q, dtype=float).reshape(JOINTS_PER_ARM)
        offset = 0 if side == SIDES[0] else JOINTS_PER_ARM
        self._q[offset:offset + JOINTS_PER_ARM] = q
        self._pb.resetJointStatesMultiDof(self._body, self._joints[side], [[v] for v in q],
                                          physicsClientId=self._client)

    def base_pose(self, side):
        """The arm's base frame in the world (torso) frame.

        Returns
        -------
        origin : ndarray, shape (3,)
            In m.
        rotation : ndarray, shape (3, 3)
            Base axes in world coordinates (columns).
        """
        self._check_side(side)
        origin, rotation = self._base[side]
        return origin.copy(), rotation.copy()

    def forward(self, side, q):
        """Hand pose in the arm's base frame.

        Parameters
        ----------
        side : str
            ``'left'`` or ``'right'``.
        q : array_like, shape (7,)
            The arm's joint positions in rad.

        Returns
        -------
        position : ndarray, shape (3,)
            Of the ``<side>_ee`` frame's origin, in m, in ``<side>_base``.
        rotation : ndarray, shape (3, 3)
            Of the ``<side>_ee`` frame relative to ``<side>_base``.
        """
        self._check_side(side)
        self._set(side, q)
        return self._pose(side)

    def _pose(self, side):
        state = self._pb.getLinkState(self._body, self._ee[side], computeForwardKinematics=True,
                                      physicsClientId=self._client)
        origin, rotation = link_frame_matrix(state)
        base_origin, base_rotation = self._base[side]
        return base_rotation.T @ (origin - base_origin), base_rotation.T @ rotation

    def jacobian(self, side, q):
        """Geometric Jacobian of the hand frame in the arm's base frame.

        Returns
        -------
        ndarray, shape (6, 7)
            Rows: linear velocity (m/s) then angular velocity (rad/s) of ``<side>_ee`` in
            ``<side>_base`` coordinates per joint velocity (rad/s) of the arm.
        """
        self._check_side(side)
        self._set(side, q)
        return self._jacobian(side)

    def _jacobian(self, side):
        zeros = [0.0] * len(JOINT_NAMES)
        linear, angular = self._pb.calculateJacobian(
            self._body, self._ee[side], self._jacobian_point[side], self._q.tolist(), zeros, zeros,
            physicsClientId=self._client)
        offset = 0 if side == SIDES[0] else JOINTS_PER_ARM
        columns = slice(offset, offset + JOINTS_PER_ARM)
        rotation = self._base[side][1].T
        return np.vstack((rotation @ np.asarray(linear)[:, columns],
                          rotation @ np.asarray(angular)[:, columns]))

    def solve(self, side, position, rotation, seed, rest, max_iterations=MAX_ITERATIONS):
        """Inverse kinematics: the joint positions nearest ``rest`` that reach the target.

        Parameters
        ----------
        side : str
            ``'left'`` or ``'right'``.
        position : array_like, shape (3,)
            Target hand position in m, in the arm's base frame.
        rotation : array_like, shape (3, 3) or None
            Target hand orientation relative to the base frame; None for a position-only
            (3-D) task, the orientation then free.
        seed : array_like, shape (7,)
            Initial guess in rad (warm start: the previous sample's solution).
        rest : array_like, shape (7,)
            The posture the redundancy is resolved towards (rad): the solution minimises
            |q - rest| among the joint positions reaching the target.
        max_iterations : int

        Returns
        -------
        q : ndarray, shape (7,)
            In rad.
        position_error : float
            Remaining |target - position| in m.
        orientation_error : float
            Remaining orientation error in rad (0 without an orientation target).
        jacobian : ndarray, shape (3, 7) or (6, 7)
            The task Jacobian at the solution.
        """
        self._check_side(side)
        target = np.asarray(position, dtype=float)
        target_rotation = None if rotation is None else np.asarray(rotation, dtype=float)
        rest = np.asarray(rest, dtype=float)
        q = np.array(seed, dtype=float)
        rows = 3 if target_rotation is None else 6
        for _ in range(max_iterations):
            self._set(side, q)
            p, r = self._pose(side)
            jac = self._jacobian(side)[:rows]
            error = target - p
            if target_rotation is not None:
                error = np.concatenate((error, orientation_error(r, target_rotation)))
            u, sigma, vt = np.linalg.svd(jac)
            # damped least squares, damping only near a singularity (sigma_min < SINGULAR)
            damping = 0.0 if sigma[-1] >= SINGULAR else DAMPING ** 2 * (
                1.0 - (sigma[-1] / SINGULAR) ** 2)
            step = vt[:rows].T @ (sigma / (sigma ** 2 + damping) * (u.T @ error))
            # exact null-space projection of the pull towards the rest posture
            null = vt[rows:]
            step += null.T @ (null @ (rest - q))
            size = np.max(np.abs(step))
            if size > MAX_STEP:
                step *= MAX_STEP / size
            q += step
            if size < STEP_TOLERANCE:
                break
        self._set(side, q)
        p, r = self._pose(side)
        jac = self._jacobian(side)[:rows]
        position_error = float(np.linalg.norm(target - p))
        angle_error = 0.0 if target_rotation is None else float(
            np.linalg.norm(orientation_error(r, target_rotation)))
        return q, position_error, angle_error, jac


__all__ = ['DualArmKinematics']
