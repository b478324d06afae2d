"""The Riccati solvers from Python: closed forms, residuals and closed-loop stability
computed here in numpy (no SciPy needed), and the solutions of SciPy's
``solve_continuous_are`` / ``solve_discrete_are`` on random stabilizable systems (skipped
without SciPy); bad arguments raise ``ValueError`` (``TypeError`` for non-numbers)
naming the argument."""

import doctest
import math

import numpy as np
import pytest

import tiltsim


def m(*rows):
    return np.array(rows, dtype=float)


# --- closed forms --------------------------------------------------------------------


@pytest.mark.parametrize(
    "a, b, q, r", [(1.0, 1.0, 1.0, 1.0), (-2.0, 0.5, 3.0, 0.2), (0.3, 2.0, 0.01, 5.0)]
)
def test_scalar_care_and_lqr_match_the_quadratic_formula(a, b, q, r):
    # 2 a p − p² b² / r + q = 0, the positive root.
    p = r * (a + math.sqrt(a * a + b * b * q / r)) / (b * b)
    P = tiltsim.care([[a]], [[b]], [[q]], [[r]])
    assert P.shape == (1, 1) and P.dtype == np.float64
    assert P[0, 0] == pytest.approx(p, rel=1e-10)
    K, P2 = tiltsim.lqr([[a]], [[b]], [[q]], [[r]])
    assert K[0, 0] == pytest.approx(b * p / r, rel=1e-10)
    assert P2[0, 0] == pytest.approx(p, rel=1e-10)


def test_scalar_dare_is_the_golden_ratio():
    # p = p − p² / (1 + p) + 1  ⇒  p² − p − 1 = 0.
    P = tiltsim.dare([[1.0]], [[1.0]], [[1.0]], [[1.0]])
    assert P[0, 0] == pytest.approx((1 + math.sqrt(5)) / 2, rel=1e-12)
    K, _ = tiltsim.dlqr([[1.0]], [[1.0]], [[1.0]], [[1.0]])
    golden = (1 + math.sqrt(5)) / 2
    assert K[0, 0] == pytest.approx(golden / (1 + golden), rel=1e-12)


@pytest.mark.parametrize("q1, q2, r", [(1.0, 0.0, 1.0), (0.01, 0.44, 1.0), (4.0, 1.0, 0.5)])
def test_double_integrator_lqr_matches_its_closed_form(q1, q2, r):
    # ẍ = u: K = [√(q1/r), √(q2/r + 2√(q1/r))].
    K, P = tiltsim.lqr(m([0, 1], [0, 0]), m([0], [1]), np.diag([q1, q2]), [[r]])
    k0 = math.sqrt(q1 / r)
    assert K.shape == (1, 2)
    np.testing.assert_allclose(K, [[k0, math.sqrt(q2 / r + 2 * k0)]], rtol=1e-9)
    np.testing.assert_allclose(P, P.T, atol=0)


def test_kalman_gains_of_a_random_walk_match_their_closed_forms():
    w, v = 0.3, 2.0
    # Continuous: ẋ = w-noise, y = x + v-noise: P = √(w v), L = √(w / v).
    L, P = tiltsim.kalman([[0.0]], [[1.0]], [[w]], [[v]])
    assert P[0, 0] == pytest.approx(math.sqrt(w * v), rel=1e-10)
    assert L[0, 0] == pytest.approx(math.sqrt(w / v), rel=1e-10)
    # Discrete predictor: P² = w (P + v), L = P / (P + v).
    Ld, Pd = tiltsim.dkalman([[1.0]], [[1.0]], [[w]], [[v]])
    p = (w + math.sqrt(w * w + 4 * w * v)) / 2
    assert Pd[0, 0] == pytest.approx(p, rel=1e-10)
    assert Ld[0, 0] == pytest.approx(p / (p + v), rel=1e-10)


# --- random systems: residuals and stability, here in numpy -------------------------


def random_problem(rng, n, m, discrete):
    a = rng.standard_normal((n, n)) * (1.2 / math.sqrt(n) if discrete else 1.0)
    b = rng.standard_normal((n, m))
    g = rng.standard_normal((n, n))
    h = rng.standard_normal((m, m))
    return a, b, g @ g.T + 0.1 * np.eye(n), h @ h.T + 0.1 * np.eye(m)


SIZES = [(1, 1), (2, 1), (3, 2), (5, 2), (8, 3), (12, 4)]


@pytest.mark.parametrize("n, m", SIZES)
def test_random_care_and_dare_residuals_and_closed_loops(n, m):
    rng = np.random.default_rng(1000 + 10 * n + m)
    a, b, q, r = random_problem(rng, n, m, discrete=False)
    K, P = tiltsim.lqr(a, b, q, r)
    res = a.T @ P + P @ a - P @ b @ np.linalg.solve(r, b.T @ P) + q
    assert np.abs(res).max() < 1e-8 * max(np.abs(a.T @ P).max(), np.abs(q).max())
    assert np.linalg.eigvals(a - b @ K).real.max() < 0
    ad, b, q, r = random_problem(rng, n, m, discrete=True)
    Kd, Pd = tiltsim.dlqr(ad, b, q, r)
    s = r + b.T @ Pd @ b
    res = ad.T @ Pd @ ad - ad.T @ Pd @ b @ np.linalg.solve(s, b.T @ Pd @ ad) + q - Pd
    assert np.abs(res).max() < 1e-8 * np.abs(Pd).max()
    assert np.abs(np.linalg.eigvals(ad - b @ Kd)).max() < 1


# --- against SciPy ----------------------------------------------------------------


@pytest.mark.parametrize("n, m", SIZES)
def test_the_solutions_are_scipys(n, m):
    linalg = pytest.importorskip("scipy.linalg")
    rng = np.random.default_rng(2026 + 10 * n + m)
    a, b, q, r = random_problem(rng, n, m, discrete=False)
    ref = linalg.solve_continuous_are(a, b, q, r)
    P = tiltsim.care(a, b, q, r)
    np.testing.assert_allclose(P, ref, rtol=1e-8, atol=1e-10 * np.abs(ref).max())
    ad, bd, qd, rd = random_problem(rng, n, m, discrete=True)
    ref = linalg.solve_discrete_are(ad, bd, qd, rd)
    Pd = tiltsim.dare(ad, bd, qd, rd)
    np.testing.assert_allclose(Pd, ref, rtol=1e-8, atol=1e-10 * np.abs(ref).max())
    # The filters are the dual problems: P of (aᵀ, cᵀ, w, v).
    c = rng.standard_normal((m, n))
    L, Pk = tiltsim.kalman(a, c, q, r)
    ref = linalg.solve_continuous_are(a.T, c.T, q, r)
    np.testing.assert_allclose(Pk, ref, rtol=1e-8, atol=1e-10 * np.abs(ref).max())
    np.testing.assert_allclose(L, ref @ c.T @ np.linalg.inv(r), rtol=1e-7, atol=1e-10)
    Ld, Pkd = tiltsim.dkalman(ad, c, qd, rd)
    ref = linalg.solve_discrete_are(ad.T, c.T, qd, rd)
    np.testing.assert_allclose(Pkd, ref, rtol=1e-8, atol=1e-10 * np.abs(ref).max())
    gain = ad @ ref @ c.T @ np.linalg.inv(c @ ref @ c.T + rd)
    np.testing.assert_allclose(Ld, gain, rtol=1e-7, atol=1e-10)


def test_the_double_integrator_gain_is_scipys():
    linalg = pytest.importorskip("scipy.linalg")
    a, b, q, r = m([0, 1], [0, 0]), m([0], [1]), np.diag([0.01, 0.44]), m([1])
    P = linalg.solve_continuous_are(a, b, q, r)
    K, _ = tiltsim.lqr(a, b, q, r)
    np.testing.assert_allclose(K, np.linalg.solve(r, b.T @ P), rtol=1e-10)


# --- bad arguments ----------------------------------------------------------------

A2, B2, Q2, R1 = m([0, 1], [0, 0]), m([0], [1]), np.eye(2), m([1])


@pytest.mark.parametrize(
    "args, pattern",
    [
        ((A2[:, :1], B2, Q2, R1), r"^a: must have shape \(n, n\)"),
        ((A2, m([0], [1], [2]), Q2, R1), r"^b: must have shape \(2, m\)"),
        ((A2, B2, np.eye(3), R1), r"^q: must have shape \(2, 2\)"),
        ((A2, B2, Q2, np.eye(2)), r"^r: must have shape \(1, 1\)"),
        ((A2, [0.0, 1.0], Q2, R1), r"^b: must be a 2-D array, got shape \[2\]"),
        ((A2, B2, m([1, np.nan], [0, 1]), R1), r"^q\[0, 1\] is NaN"),
        ((A2, B2, Q2, [[np.inf]]), r"^r\[0, 0\] is inf"),
        ((A2, B2, m([1, 1], [0, 1]), R1), r"^q: must be symmetric"),
        ((A2, B2, Q2, [[-1.0]]), r"^r: must be positive definite"),
        ((np.zeros((0, 0)), B2, Q2, R1), r"^a: each dimension must be 1"),
    ],
)
@pytest.mark.parametrize("solver", [tiltsim.care, tiltsim.dare, tiltsim.lqr, tiltsim.dlqr])
def test_bad_arguments_are_value_errors_naming_them(solver, args, pattern):
    with pytest.raises(ValueError, match=pattern):
        solver(*args)


def test_bad_filter_arguments_name_the_filters_arguments():
    with pytest.raises(ValueError, match=r"^c: must have shape \(p, 2\)"):
        tiltsim.kalman(A2, m([1, 0, 0]), Q2, R1)
    with pytest.raises(ValueError, match=r"^v: must be positive definite"):
        tiltsim.dkalman(A2, m([1, 0]), Q2, [[0.0]])
    with pytest.raises(ValueError, match=r"^w: must be symmetric"):
        tiltsim.kalman(A2, m([1, 0]), m([1, 2], [0, 1]), R1)


def test_non_numbers_are_type_errors_naming_the_argument():
    with pytest.raises(TypeError, match=r"^a: expected a 2-D array-like of numbers"):
        tiltsim.care("abc", B2, Q2, R1)


def test_an_unstabilizable_system_is_a_value_error():
    # An unstable mode the input cannot reach.
    a, b = m([1, 0], [0, -1]), m([0], [1])
    for solver in (tiltsim.care, tiltsim.lqr):
        with pytest.raises(ValueError, match=r"^\(a, b\): Riccati equation: .*stabiliz"):
            solver(a, b, np.eye(2), R1)
    with pytest.raises(ValueError, match=r"^\(a, b\): Riccati equation"):
        tiltsim.dare(m([2, 0], [0, 0.5]), b, np.eye(2), R1)
    # An unstable mode the sensor cannot see.
    with pytest.raises(ValueError, match=r"^\(a, c\): Riccati equation"):
        tiltsim.kalman(a, m([0, 1]), np.eye(2), R1)


# --- docs -------------------------------------------------------------------------------


@pytest.mark.parametrize("func", [tiltsim.care, tiltsim.dare, tiltsim.lqr])
def test_docstring_examples_run(func):
    doc = func.__doc__ or ""
    assert ">>>" in doc
    test = doctest.DocTestParser().get_doctest(doc, {}, func.__name__, None, 0)
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    out = []
    runner.run(test, out=out.append)
    assert runner.failures == 0, "".join(out)
