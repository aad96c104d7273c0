"""The spatial helpers: quaternions, rotation matrices, frames, on hand-checked cases."""

import math

import numpy as np
import pytest

from absmc_common.spatial import (compose, invert, link_frame, link_frame_matrix,
                                  orientation_error, Pose, quaternion_conjugate,
                                  quaternion_multiply, rotate, rotation_matrix, rotation_vector,
                                  Wrench)

HALF = math.sqrt(0.5)
Z90 = np.array((0.0, 0.0, HALF, HALF))          # 90 degrees about z


def random_quaternions(count, seed=3):
    q = np.random.default_rng(seed).normal(size=(count, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def test_rotation_matrix_by_hand():
    # identity and half turns: every entry exact
    assert np.array_equal(rotation_matrix((0.0, 0.0, 0.0, 1.0)), np.eye(3))
    assert np.array_equal(rotation_matrix((1.0, 0.0, 0.0, 0.0)), np.diag((1.0, -1.0, -1.0)))
    assert np.array_equal(rotation_matrix((0.0, 1.0, 0.0, 0.0)), np.diag((-1.0, 1.0, -1.0)))
    # 90 degrees about z: x -> y, y -> -x (z = w = sqrt(1/2): 1 - 2 z^2 = 0, 2 z w = 1)
    np.testing.assert_allclose(rotation_matrix(Z90),
                               ((0.0, -1.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
                               atol=1e-15)
    assert rotation_matrix(Z90).shape == (3, 3)


def test_rotation_matrix_agrees_with_rotate_and_the_product():
    vector = np.array((0.3, -1.2, 2.0))
    quaternions = random_quaternions(20)
    for a, b in zip(quaternions[:10], quaternions[10:]):
        r = rotation_matrix(a)
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-14)
        assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-14)
        np.testing.assert_allclose(r @ vector, rotate(a, vector), atol=1e-14)
        np.testing.assert_allclose(rotation_matrix(quaternion_multiply(a, b)),
                                   r @ rotation_matrix(b), atol=1e-14)
        np.testing.assert_allclose(rotation_matrix(quaternion_conjugate(a)), r.T, atol=1e-14)


def test_quaternion_product_and_rotation_by_hand():
    i, j, k = np.eye(4)[0], np.eye(4)[1], np.eye(4)[2]
    assert np.array_equal(quaternion_multiply(i, j), k)          # i j = k
    assert np.array_equal(quaternion_multiply(j, i), -k)         # j i = -k
    assert np.array_equal(quaternion_multiply(k, k), (0.0, 0.0, 0.0, -1.0))
    np.testing.assert_allclose(rotate(Z90, (1.0, 0.0, 0.0)), (0.0, 1.0, 0.0), atol=1e-15)
    np.testing.assert_allclose(rotate(Z90, (0.0, 2.0, 3.0)), (-2.0, 0.0, 3.0), atol=1e-15)
    assert np.array_equal(quaternion_conjugate((1.0, -2.0, 3.0, 4.0)), (-1.0, 2.0, -3.0, 4.0))


def test_rotation_vector_by_hand():
    np.testing.assert_allclose(rotation_vector(Z90), (0.0, 0.0, math.pi / 2), rtol=1e-15)
    # q and -q are one rotation: the shorter way round either way
    np.testing.assert_allclose(rotation_vector(-Z90), (0.0, 0.0, math.pi / 2), rtol=1e-15)
    assert np.array_equal(rotation_vector((0.0, 0.0, 0.0, 1.0)), np.zeros(3))
    # below 1e-12 of sine the small-angle form 2 v
    assert np.array_equal(rotation_vector((1e-13, 0.0, 0.0, 1.0)), (2e-13, 0.0, 0.0))
    half_turn = rotation_vector((0.0, 1.0, 0.0, 0.0))
    np.testing.assert_allclose(half_turn, (0.0, math.pi, 0.0), rtol=1e-15)


def test_orientation_error_by_hand():
    # target = 30 degrees about z from the identity: m = Rz, (m10 - m01) / 2 = sin 30 = 0.5
    angle = math.radians(30.0)
    target = rotation_matrix((0.0, 0.0, math.sin(angle / 2), math.cos(angle / 2)))
    np.testing.assert_allclose(orientation_error(np.eye(3), target), (0.0, 0.0, 0.5),
                               atol=1e-15)
    np.testing.assert_allclose(orientation_error(target, np.eye(3)), (0.0, 0.0, -0.5),
                               atol=1e-15)
    # in a rotated frame: the same angle, along that frame's rotated axis
    base = rotation_matrix(random_quaternions(1, seed=5)[0])
    error = orientation_error(base, base @ rotation_matrix((math.sin(0.05), 0.0, 0.0,
                                                            math.cos(0.05))))
    np.testing.assert_allclose(error, math.sin(0.1) * base[:, 0], atol=1e-14)
    # zero exactly when the rotations agree (target @ rotation.T exactly symmetric)
    for q in random_quaternions(10):
        r = rotation_matrix(q)
        assert np.array_equal(orientation_error(r, r), np.zeros(3))


def test_frames_compose_and_invert():
    a = (np.array((1.0, 0.0, 0.0)), Z90)
    b = (np.array((1.0, 0.0, 0.0)), np.array((0.0, 0.0, 0.0, 1.0)))
    position, orientation = compose(a, b)
    np.testing.assert_allclose(position, (1.0, 1.0, 0.0), atol=1e-15)
    assert np.array_equal(orientation, Z90)
    for q in random_quaternions(5):
        frame = (np.array((0.4, -0.2, 1.5)), q)
        position, orientation = compose(frame, invert(frame))
        np.testing.assert_allclose(position, np.zeros(3), atol=1e-15)
        np.testing.assert_allclose(rotation_matrix(orientation), np.eye(3), atol=1e-15)


def test_link_frame_from_the_centre_of_mass_frame():
    link = (np.array((0.1, 0.2, 0.3)), random_quaternions(1, seed=11)[0])
    inertial = (np.array((0.0, 0.05, -0.02)), random_quaternions(1, seed=12)[0])
    com_position, com_orientation = compose(link, inertial)
    # getLinkState's layout: COM position, COM orientation, local inertial position, ...
    state = (com_position, com_orientation, inertial[0], inertial[1])
    position, orientation = link_frame(state)
    np.testing.assert_allclose(position, link[0], atol=1e-15)
    np.testing.assert_allclose(rotation_matrix(orientation), rotation_matrix(link[1]),
                               atol=1e-15)
    assert np.linalg.norm(orientation) == pytest.approx(1.0, abs=1e-15)
    # the matrix form: the same frame
    origin, rotation = link_frame_matrix(state)
    np.testing.assert_allclose(origin, link[0], atol=1e-15)
    np.testing.assert_allclose(rotation, rotation_matrix(link[1]), atol=1e-15)


def test_pose_and_wrench_name_their_fields():
    pose = Pose(np.zeros(3), Z90)
    wrench = Wrench(np.ones(3), np.zeros(3))
    assert pose.orientation is Z90 and pose._fields == ('position', 'orientation')
    assert wrench._fields == ('force', 'torque') and wrench.force[0] == 1.0
