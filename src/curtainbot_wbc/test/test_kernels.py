"""The WBC's hand-written numerics (numba kernels in place of LAPACK and numpy) against
independent references: scipy / numpy linear algebra, and the rows written out in numpy
from the kernels' documented math."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
import scipy.spatial.transform
from hypothesis import given, settings
from hypothesis import strategies as st

from curtainbot_wbc.config import TaskGains
from curtainbot_wbc.controller import orthonormality_error
from curtainbot_wbc.desired_state import integrate_desired
from curtainbot_wbc.dynamics import symmetric_from_upper
from curtainbot_wbc.hierarchical_qp import (
    StackedLevels,
    TaskLevel,
    cholesky_solve,
    eliminate_equalities,
    null_space,
    residual_norm,
    residual_norms,
    solve_levels,
)
from curtainbot_wbc.physical_rows import actuated_torques, all_finite, fill_acceleration_bounds, fill_physical_rows
from curtainbot_wbc.tasks import fill_motion_rows, fill_posture_task

SETTINGS = settings(max_examples=60, deadline=None)


def _check_null_space(matrix: np.ndarray) -> np.ndarray:
    """The documented properties: d - k orthonormal columns that `matrix` maps to zero."""
    k, d = matrix.shape
    basis = null_space(matrix)
    assert basis.shape == (d, max(d - k, 0))
    np.testing.assert_allclose(basis.T @ basis, np.eye(basis.shape[1]), atol=1e-12)
    np.testing.assert_allclose(matrix @ basis, 0.0, atol=1e-12 * max(1.0, np.abs(matrix).max()))
    return basis


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(1, 30), extra=st.integers(1, 20))
def test_null_space_of_independent_rows_is_scipys(seed: int, k: int, extra: int) -> None:
    """Full row rank: the same subspace as scipy's SVD null space (equal projectors), and
    the same basis as LAPACK's Householder QR (dgeqrf / dorgqr through scipy.linalg.qr)."""
    rng = np.random.default_rng(seed)
    matrix = rng.normal(size=(k, k + extra))
    basis = _check_null_space(matrix)
    reference = scipy.linalg.null_space(matrix)
    assert reference.shape == basis.shape
    np.testing.assert_allclose(basis @ basis.T, reference @ reference.T, atol=1e-10)
    q, _ = scipy.linalg.qr(matrix.T)
    np.testing.assert_allclose(basis, q[:, k:], atol=1e-10)


@SETTINGS
@given(
    seed=st.integers(0, 2**32 - 1),
    k=st.integers(2, 20),
    rank_drop=st.integers(1, 5),
    extra=st.integers(1, 15),
    zero_columns=st.integers(0, 10),
    zero_rows=st.integers(0, 2),
)
def test_null_space_of_dependent_rows_and_zero_columns(
    seed: int, k: int, rank_drop: int, extra: int, zero_columns: int, zero_rows: int
) -> None:
    """Dependent rows, rows of zeros and zero columns (level 1's contact rows have zero
    force columns), rows in random order: still orthonormal and mapped to zero, inside
    scipy's null space (the smaller subspace the docstring promises)."""
    rng = np.random.default_rng(seed)
    d = k + extra
    rank = max(k - rank_drop, 1)
    matrix = rng.normal(size=(k, rank)) @ rng.normal(size=(rank, d))
    matrix[:, rng.choice(d, size=min(zero_columns, d - 1), replace=False)] = 0.0
    matrix[rng.choice(k, size=min(zero_rows, k - 1), replace=False)] = 0.0
    matrix = matrix[rng.permutation(k)]
    basis = _check_null_space(matrix)
    reference = scipy.linalg.null_space(matrix)
    np.testing.assert_allclose(reference @ (reference.T @ basis), basis, atol=1e-10)


def test_null_space_of_a_block_structured_matrix() -> None:
    """Rows whose last nonzero column grows (and one that reaches back): the kernel's
    shortened reflectors must still give the full null space."""
    matrix = np.zeros((4, 7))
    matrix[0, :2] = [1.0, 2.0]
    matrix[1, :3] = [0.5, 0.0, 1.0]
    matrix[2, 1] = 3.0
    matrix[3, :] = np.arange(1.0, 8.0)
    basis = _check_null_space(matrix)
    reference = scipy.linalg.null_space(matrix)
    np.testing.assert_allclose(basis @ basis.T, reference @ reference.T, atol=1e-12)


def test_null_space_edge_shapes() -> None:
    np.testing.assert_array_equal(null_space(np.zeros((0, 4))), np.eye(4))
    assert null_space(np.ones((5, 4))).shape == (4, 0)
    assert null_space(np.ones((4, 4))).shape == (4, 0)


def _symmetric(rng: np.random.Generator, eigenvalues: np.ndarray) -> np.ndarray:
    q, _ = np.linalg.qr(rng.normal(size=(eigenvalues.size, eigenvalues.size)))
    return (q * eigenvalues) @ q.T


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 40))
def test_cholesky_solve_of_positive_definite_matrices_is_numpys(seed: int, n: int) -> None:
    """Only the lower triangle is read: garbage above the diagonal changes nothing."""
    rng = np.random.default_rng(seed)
    matrix = _symmetric(rng, rng.uniform(0.1, 10.0, n))
    rhs = rng.normal(size=n)
    expected = np.linalg.solve(matrix, rhs)
    garbage = matrix + np.triu(rng.normal(size=(n, n)), 1)
    for given_matrix in (matrix, garbage):
        solution, ok = cholesky_solve(given_matrix, rhs)
        assert ok
        np.testing.assert_allclose(solution, expected, rtol=1e-9, atol=1e-12)


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 40), negative=st.integers(1, 3))
def test_cholesky_solve_fails_on_indefinite_matrices(seed: int, n: int, negative: int) -> None:
    rng = np.random.default_rng(seed)
    eigenvalues = rng.uniform(0.1, 10.0, n)
    eigenvalues[: min(negative, n)] *= -1.0
    matrix = _symmetric(rng, rng.permutation(eigenvalues))
    with pytest.raises(np.linalg.LinAlgError):  # the reference agrees that it is not definite
        np.linalg.cholesky(matrix)
    _, ok = cholesky_solve(matrix, rng.normal(size=n))
    assert not ok


@pytest.mark.parametrize(
    "matrix",
    [
        np.array([[1.0, 1.0], [1.0, 1.0]]),  # rank one, the second pivot exactly zero
        np.diag([2.0, 0.0, 3.0]),
        np.zeros((3, 3)),
        np.array([[1.0, np.nan], [np.nan, 1.0]]),
    ],
)
def test_cholesky_solve_fails_on_singular_or_non_finite_matrices(matrix: np.ndarray) -> None:
    _, ok = cholesky_solve(matrix, np.ones(matrix.shape[0]))
    assert not ok


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(1, 20), extra=st.integers(1, 20))
def test_eliminate_equalities_is_the_minimum_norm_solution(seed: int, k: int, extra: int) -> None:
    rng = np.random.default_rng(seed)
    equalities = rng.normal(size=(k, k + extra))
    targets = rng.normal(size=k)
    x0, basis, ok = eliminate_equalities(equalities, targets)
    assert ok
    np.testing.assert_allclose(x0, np.linalg.pinv(equalities) @ targets, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(equalities @ basis, 0.0, atol=1e-12)
    dependent = np.vstack((equalities, np.zeros(k + extra)))  # E E' singular: a zero pivot
    assert not eliminate_equalities(dependent, np.append(targets, 0.0))[2]


def test_residual_norm_is_numpys() -> None:
    rng = np.random.default_rng(3)
    matrix, vector, x = rng.normal(size=(9, 14)), rng.normal(size=9), rng.normal(size=14)
    assert residual_norm(matrix, vector, x) == pytest.approx(np.linalg.norm(matrix @ x - vector), rel=1e-13)


def _lexicographic_reference(levels: list[tuple[np.ndarray, np.ndarray]], x: np.ndarray, eps: float) -> np.ndarray:
    """Each level's regularized least squares in the null space left by the ones above,
    with numpy's solve and scipy's SVD null space (another basis of the same subspace)."""
    basis = np.eye(x.size)
    for matrix, vector in levels:
        if basis.shape[1] == 0:
            break
        projected = matrix @ basis
        step = np.linalg.solve(
            projected.T @ projected + eps * np.eye(basis.shape[1]), projected.T @ (vector - matrix @ x)
        )
        x = x + basis @ step
        basis = basis @ scipy.linalg.null_space(projected)
    return x


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), rows=st.lists(st.integers(1, 8), min_size=1, max_size=4))
def test_solve_levels_is_the_lexicographic_least_squares(seed: int, rows: list[int]) -> None:
    """With inactive inequalities the stacked cascade is the level-by-level reference (levels
    past the freedom keep their residual); a bound the next optimum would cross stops it
    there with x, Z and C x as the levels above left them."""
    rng = np.random.default_rng(seed)
    n, eps = 12, 1e-6
    levels = [(rng.normal(size=(r, n)), rng.normal(size=r)) for r in rows]
    stack = StackedLevels.of([TaskLevel(k, (), m, v) for k, (m, v) in enumerate(levels)])
    x0, inequalities = rng.normal(size=n), rng.normal(size=(5, n))
    free = np.full(5, np.inf)
    stop, x, basis, current, *_ = solve_levels(
        stack.matrix, stack.vector, stack.offsets, 0, x0, np.eye(n), eps, inequalities, inequalities @ x0, -free, free
    )
    assert stop == len(rows)
    # eps keeps ill-conditioned random levels solvable; both sides round at ~1e-9 there
    np.testing.assert_allclose(x, _lexicographic_reference(levels, x0, eps), rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(current, inequalities @ x, rtol=1e-9, atol=1e-9)
    assert basis.shape[1] == max(n - sum(rows[:-1]), 0)  # the last level leaves Z as it is
    norms = residual_norms(stack.matrix, stack.vector, stack.offsets, x)
    # a near-zero residual m x - v of O(1) terms is only known to ~1e-14 absolute either way
    np.testing.assert_allclose(norms, [np.linalg.norm(m @ x - v) for m, v in levels], rtol=1e-12, atol=1e-12)
    first = _lexicographic_reference(levels[:1], x0, eps)
    upper = free.copy()
    upper[0] = (inequalities @ first)[0] - 1.0  # level 0's optimum crosses row 0's bound
    stop, x, basis, current, projected, hessian, gradient = solve_levels(
        stack.matrix, stack.vector, stack.offsets, 0, x0, np.eye(n), eps, inequalities, inequalities @ x0, -free, upper
    )
    assert stop == 0
    np.testing.assert_array_equal(x, x0)
    np.testing.assert_array_equal(basis, np.eye(n))
    np.testing.assert_allclose(projected, levels[0][0], rtol=1e-14)
    np.testing.assert_allclose(hessian, levels[0][0].T @ levels[0][0] + eps * np.eye(n), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(gradient, levels[0][0].T @ (levels[0][0] @ x0 - levels[0][1]), rtol=1e-12, atol=1e-12)


def test_stacked_levels_share_the_rows() -> None:
    """Rows written into a level after stacking are the stack's rows."""
    levels = [TaskLevel(2, ("a",), np.zeros((2, 3)), np.zeros(2)), TaskLevel(3, ("b",), np.ones((1, 3)), np.ones(1))]
    stack = StackedLevels.of(levels)
    levels[0].matrix[1, 2], levels[1].vector[0] = 5.0, 7.0
    np.testing.assert_array_equal(stack.offsets, [0, 2, 3])
    assert stack.matrix[1, 2] == 5.0 and stack.vector[2] == 7.0 and stack.matrix[2].tolist() == [1.0, 1.0, 1.0]


NV = 30  # floating base (6) + 24 joints, as the robot's


def _dynamics(rng: np.random.Generator, contacts: int) -> dict:
    mass = rng.normal(size=(NV, NV))
    return {
        "mass": mass @ mass.T + NV * np.eye(NV),
        "nle": rng.normal(size=NV),
        "jc": rng.normal(size=(3 * contacts, NV)),
        "drift": rng.normal(size=3 * contacts),
        "v": rng.normal(size=NV),
        "actuated": np.arange(6, NV),
    }


@pytest.mark.parametrize("contacts", [3, 6])
def test_fill_physical_rows_against_numpy(contacts: int) -> None:
    """Rows from the docstring's math, written with numpy: Jc vdot = -Jc_dot v - k Jc v,
    M_b vdot - Jc_b' f = -h_b, tau = S (M vdot + h - Jc' f) in [tau_low, tau_high] and the
    torque task sqrt(w) tau -> 0; x = [vdot, f / f0]. Rows it does not own stay as they were."""
    rng = np.random.default_rng(contacts)
    d = _dynamics(rng, contacts)
    f0, damping, weight, joints = 812.0, 4.0, 0.3, NV - 6
    tau_low, tau_high = -rng.uniform(1e3, 1e4, joints), rng.uniform(1e3, 1e4, joints)
    n, torque_start = NV + 3 * contacts, 4 * contacts
    equalities, equality_targets = np.zeros((6 + 3 * contacts, n)), np.zeros(6 + 3 * contacts)
    rows = torque_start + joints + 5
    inequalities, lower, upper = np.full((rows, n), 7.0), np.full(rows, 7.0), np.full(rows, 7.0)
    torque_matrix, torque_vector = np.zeros((joints, n)), np.zeros(joints)
    fill_physical_rows(
        d["mass"], d["nle"], d["jc"], d["drift"], d["v"], d["actuated"], f0, damping, tau_low, tau_high,
        equalities, equality_targets, inequalities, lower, upper, torque_start, torque_matrix, torque_vector, weight,
    )  # fmt: skip
    mass, nle, jc, s = d["mass"], d["nle"], d["jc"], d["actuated"]
    contact = np.hstack((jc, np.zeros((3 * contacts, 3 * contacts))))
    base = np.hstack((mass[:6], -f0 * jc[:, :6].T))
    torque = np.hstack((mass[s], -f0 * jc[:, s].T))
    np.testing.assert_allclose(equalities, np.vstack((contact, base)), rtol=1e-14)
    np.testing.assert_allclose(equality_targets, np.concatenate((-d["drift"] - damping * jc @ d["v"], -nle[:6])))
    owned = slice(torque_start, torque_start + joints)
    np.testing.assert_allclose(inequalities[owned], torque, rtol=1e-14)
    np.testing.assert_allclose(lower[owned], tau_low - nle[s])
    np.testing.assert_allclose(upper[owned], tau_high - nle[s])
    np.testing.assert_allclose(torque_matrix, weight * torque, rtol=1e-14)
    np.testing.assert_allclose(torque_vector, -weight * nle[s])
    for array in (inequalities, lower, upper):
        assert (np.delete(array, np.arange(owned.start, owned.stop), axis=0) == 7.0).all()
    # The torque rows and actuated_torques are the same tau: S (M vdot + h - Jc' f).
    vdot, forces = rng.normal(size=NV), f0 * rng.normal(size=3 * contacts)
    expected = (mass @ vdot + nle - jc.T @ forces)[s]
    torques = actuated_torques(mass, nle, jc, s, vdot, forces)
    np.testing.assert_allclose(torques, expected, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(inequalities[owned] @ np.concatenate((vdot, forces / f0)) + nle[s], expected, rtol=1e-12)


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), horizon=st.floats(0.01, 0.5))
def test_acceleration_bounds_stop_inside_the_limits(seed: int, horizon: float) -> None:
    """The docstring's guarantee, checked on the motion: held for the horizon, every
    acceleration in [lower, upper] ends inside the position limits and below the flow
    limit's speed, and a little more than `upper` (less than `lower`) would not. Past a
    limit (no such acceleration) the band is the braking one, still lower <= upper."""
    rng = np.random.default_rng(seed)
    joints = 24
    joint_lower, joint_upper = -rng.uniform(0.2, 2.0, joints), rng.uniform(0.2, 2.0, joints)
    speed = rng.uniform(0.1, 1.0, joints)
    q = rng.uniform(joint_lower - 0.1, joint_upper + 0.1)
    v = rng.uniform(-1.5 * speed, 1.5 * speed)
    lower, upper = np.full(joints + 3, 9.0), np.full(joints + 3, 9.0)
    fill_acceleration_bounds(q, v, speed, joint_lower, joint_upper, horizon, lower, upper, 2)
    assert (lower[:2] == 9.0).all() and (lower[-1] == 9.0) and (upper[:2] == 9.0).all() and (upper[-1] == 9.0)
    lo, hi = lower[2:-1], upper[2:-1]
    assert (lo <= hi).all()

    def inside(a: np.ndarray) -> np.ndarray:
        end_q, end_v = q + v * horizon + 0.5 * a * horizon**2, v + a * horizon
        slack = 1e-12
        return (
            (end_q >= joint_lower - slack)
            & (end_q <= joint_upper + slack)
            & (end_v >= -speed - slack)
            & (end_v <= speed + slack)
        )

    feasible = inside(lo) & inside(hi)
    assert inside(0.5 * (lo + hi))[feasible].all()
    step = 1e-9 / horizon**2 * np.maximum(1.0, np.abs(hi))  # moves the end state by > 1e-10
    assert not inside(hi + step)[feasible].any()
    assert not inside(lo - step)[feasible].any()
    # Where no acceleration satisfies both, the bounds are the two limits' own, swapped.
    gain, stopping = 2.0 / horizon**2, q + v * horizon
    low = np.maximum(gain * (joint_lower - stopping), (-speed - v) / horizon)
    high = np.minimum(gain * (joint_upper - stopping), (speed - v) / horizon)
    np.testing.assert_allclose(lo[~feasible], np.minimum(low, high)[~feasible])
    np.testing.assert_allclose(hi[~feasible], np.maximum(low, high)[~feasible])


@pytest.mark.parametrize("rows", [3, 6])
def test_fill_motion_rows_against_numpy(rows: int) -> None:
    """sqrt(w) J vdot = sqrt(w) (a_des + Kp e + Kd (v_des - J v) - Jdot v), linear rows
    first, e = (target - position, angular error); the force columns left alone; the
    errors' norms returned."""
    rng = np.random.default_rng(rows)
    contacts = 3
    jacobian = rng.normal(size=(rows, NV))
    velocity, drift = rng.normal(size=NV), rng.normal(size=rows)
    target, position = rng.normal(size=3), rng.normal(size=3)
    angular_error, velocities, accelerations = rng.normal(size=3), rng.normal(size=(2, 3)), rng.normal(size=(2, 3))
    kp, kd, weight = rng.uniform(1.0, 100.0, 6), rng.uniform(1.0, 20.0, 6), 7.0
    matrix, vector = np.full((rows, NV + 3 * contacts), 5.0), np.zeros(rows)
    linear, angular = fill_motion_rows(
        matrix, vector, jacobian, velocity, drift, target, position, angular_error, velocities[0], velocities[1],
        accelerations[0], accelerations[1], kp, kd, np.sqrt(weight),
    )  # fmt: skip
    error = np.concatenate((target - position, angular_error))[:rows]
    desired, feedforward = (x.ravel()[:rows] for x in (velocities, accelerations))
    expected = feedforward + kp[:rows] * error + kd[:rows] * (desired - jacobian @ velocity) - drift
    np.testing.assert_allclose(matrix[:, :NV], np.sqrt(weight) * jacobian, rtol=1e-15)
    np.testing.assert_allclose(vector, np.sqrt(weight) * expected, rtol=1e-12)
    assert (matrix[:, NV:] == 5.0).all()
    assert linear == pytest.approx(np.linalg.norm(target - position), rel=1e-14)
    assert angular == (pytest.approx(np.linalg.norm(angular_error), rel=1e-14) if rows == 6 else 0.0)


def test_fill_posture_task_against_numpy() -> None:
    """sqrt(w) (Kp (q_ref - q) - Kd qdot), and the error's norm."""
    rng = np.random.default_rng(5)
    reference, joint_q, joint_v = rng.normal(size=(3, 24))
    gains = TaskGains(weight=0.04, kp=np.full(24, 9.0), kd=np.full(24, 6.0))
    vector = np.zeros(24)
    error = fill_posture_task(vector, reference, joint_q, joint_v, gains)
    np.testing.assert_allclose(vector, 0.2 * (9.0 * (reference - joint_q) - 6.0 * joint_v), rtol=1e-14)
    assert error.linear == pytest.approx(np.linalg.norm(reference - joint_q), rel=1e-14)


def test_integrate_desired_against_numpy() -> None:
    """Leak towards the measured state, then v += a dt, q += v dt + a dt^2 / 2 clipped to
    the joint limits, in place."""
    rng = np.random.default_rng(6)
    desired_q, desired_v, joint_q, joint_v, joint_vdot = rng.normal(size=(5, 24))
    lower, upper = np.full(24, -0.5), np.full(24, 0.5)
    dt, leak = 0.002, 0.1
    base_v = (1.0 - leak) * desired_v + leak * joint_v
    base_q = (1.0 - leak) * desired_q + leak * joint_q
    expected_q = np.clip(base_q + base_v * dt + 0.5 * dt * dt * joint_vdot, lower, upper)
    expected_v = base_v + joint_vdot * dt
    integrate_desired(desired_q, desired_v, joint_q, joint_v, joint_vdot, dt, leak, lower, upper)
    np.testing.assert_allclose(desired_q, expected_q, rtol=1e-15)
    np.testing.assert_allclose(desired_v, expected_v, rtol=1e-15)
    assert ((desired_q == lower) | (desired_q == upper)).any()  # some clipped


def test_symmetric_from_upper_is_numpys() -> None:
    """The upper triangle mirrored, whatever the lower one held."""
    rng = np.random.default_rng(5)
    upper = rng.normal(size=(NV, NV))
    out = np.full((NV, NV), np.nan)
    symmetric_from_upper(upper, out)
    expected = np.triu(upper) + np.triu(upper, 1).T
    np.testing.assert_array_equal(out, expected)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_all_finite_is_numpys(bad: float) -> None:
    a, b = np.arange(5.0), np.linspace(-1.0, 1.0, 7)
    assert all_finite(a, b)
    for array, index in ((a, 0), (a, 4), (b, 3)):
        broken = array.copy()
        broken[index] = bad
        pair = (broken, b) if array is a else (a, broken)
        assert not all_finite(*pair)
        assert not (np.isfinite(pair[0]).all() and np.isfinite(pair[1]).all())


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), scale=st.floats(1e-3, 1e3))
def test_orthonormality_error_against_numpy(seed: int, scale: float) -> None:
    """max |R R' - I| for random matrices, for rotations (~1e-16) and their transposes."""
    rng = np.random.default_rng(seed)
    matrix = scale * rng.normal(size=(3, 3))
    rotation = scipy.spatial.transform.Rotation.random(random_state=seed).as_matrix()
    for m in (matrix, rotation, rotation.T, matrix[:, ::-1]):
        assert orthonormality_error(m) == pytest.approx(np.abs(m @ m.T - np.eye(3)).max(), rel=1e-12, abs=1e-15)
    assert orthonormality_error(rotation) < 1e-14
