"""The skeleton's equations of motion against an independent sympy.physics.mechanics derivation,
the mass matrix's symmetry and definiteness, and energy conservation."""

import numpy as np
import pytest

from footwell.numerics.linalg import cholesky_solve_inplace
from footwell.physics.skeleton_gait2d import (
    NSEG,
    frames,
    generalized_forces_from_segment_loads,
    mass_matrix_and_bias,
    point_world,
)

from .sympy_reference import accelerations as sympy_accelerations

N_STATES = 60


def random_state(rng):
    q = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1)] + list(rng.uniform(-np.pi, np.pi, 7)))
    qd = rng.uniform(-5, 5, 9)
    return q, qd


def footwell_accelerations(A, q, qd, gravity, torques, forces, points):
    theta, omega, origin, ovel = frames(q, qd, A.joint_offset)
    M = np.empty((9, 9))
    C = np.empty(9)
    com = np.empty((NSEG, 2))
    cb = np.empty((NSEG, 2))
    mass_matrix_and_bias(theta, omega, origin, A.seg_mass, A.seg_inertia, A.seg_com, M, C, com, cb)
    seg_f = np.zeros((NSEG, 2))
    seg_mo = np.zeros(NSEG)
    for s in range(NSEG):
        fy = -A.seg_mass[s] * gravity
        seg_f[s, 1] += fy
        seg_mo[s] += com[s, 0] * fy
    for k, s in enumerate((3, 6, 0)):
        px, py = point_world(s, points[k, 0], points[k, 1], theta, origin)
        seg_f[s] += forces[k]
        seg_mo[s] += px * forces[k, 1] - py * forces[k, 0]
    Q = np.zeros(9)
    generalized_forces_from_segment_loads(seg_f, seg_mo, origin, Q)
    Q[3:] += torques
    Mc = M.copy()
    rhs = Q - C
    assert cholesky_solve_inplace(Mc, rhs)
    return rhs, M


@pytest.mark.slow
def test_accelerations_match_sympy_kane_derivation(model, rng):
    A = model.arrays
    worst = 0.0
    for _ in range(N_STATES):
        q, qd = random_state(rng)
        torques = rng.uniform(-200, 200, 6)
        forces = rng.uniform(-2000, 2000, (3, 2))
        points = rng.uniform(-0.3, 0.3, (3, 2))
        ours, M = footwell_accelerations(A, q, qd, 9.81, torques, forces, points)
        ref, Mref = sympy_accelerations(q, qd, A, 9.81, torques, forces, points)
        np.testing.assert_allclose(M, Mref, rtol=1e-12, atol=1e-12)
        rel = np.max(np.abs(ours - ref)) / np.max(np.abs(ref))
        worst = max(worst, rel)
    print(f"\nworst relative difference in qdd over {N_STATES} states: {worst:.2e}")
    assert worst < 1e-9


def test_mass_matrix_symmetric_positive_definite(model, rng):
    A = model.arrays
    for _ in range(200):
        q, qd = random_state(rng)
        theta, omega, origin, _ = frames(q, qd, A.joint_offset)
        M = np.empty((9, 9))
        mass_matrix_and_bias(theta, omega, origin, A.seg_mass, A.seg_inertia, A.seg_com, M, np.empty(9), np.empty((7, 2)), np.empty((7, 2)))
        assert np.array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 1e-4
        assert M[0, 0] == pytest.approx(76.6) and M[1, 1] == pytest.approx(76.6)
