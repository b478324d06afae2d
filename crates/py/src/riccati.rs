//! The algebraic Riccati solvers and the LQR and Kalman gains from Python: [`care`],
//! [`dare`], [`lqr`], [`dlqr`], [`kalman`], [`dkalman`] on numpy arrays.
//!
//! Only argument conversion and checking lives here: the solutions are
//! `sim_cli::riccati` (CARE by the Hamiltonian's matrix sign function, DARE by
//! structure-preserving doubling, both on faer; each solution's closed loop checked
//! stable). The arguments are checked here so that a bad one is a `ValueError` naming it:
//! 2-D shapes that agree, finite entries, the weights symmetric and the input (or
//! measurement) weight positive definite; a problem without a stabilizing solution (not
//! stabilizable, or not detectable) is a `ValueError` with the solver's reason.
use crate::trim::type_name;
use numpy::ndarray::Array2;
use numpy::{AllowTypeChange, IntoPyArray, PyArrayLikeDyn};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use sim_cli::riccati::{self, Matrix, RiccatiSolution};

/// Largest dimension accepted (the solvers are dense, `O(n³)` per iteration).
const MAX_DIMENSION: usize = 500;

/// A 2-D array-like argument of finite numbers as a matrix.
fn matrix_arg(arg: &Bound<'_, PyAny>, name: &str) -> PyResult<Matrix> {
    let arr: PyArrayLikeDyn<'_, f64, AllowTypeChange> = arg.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "{name}: expected a 2-D array-like of numbers, not {}",
            type_name(arg)
        ))
    })?;
    let view = arr.as_array();
    let shape = view.shape().to_vec();
    if shape.len() != 2 {
        return Err(PyValueError::new_err(format!(
            "{name}: must be a 2-D array, got shape {shape:?}"
        )));
    }
    let (rows, cols) = (shape[0], shape[1]);
    if rows == 0 || cols == 0 || rows > MAX_DIMENSION || cols > MAX_DIMENSION {
        return Err(PyValueError::new_err(format!(
            "{name}: each dimension must be 1 … {MAX_DIMENSION}, got shape ({rows}, {cols})"
        )));
    }
    let values: Vec<f64> = view.iter().copied().collect();
    if let Some(k) = values.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{name}[{}, {}] is {} (every entry must be finite)",
            k / cols,
            k % cols,
            values[k]
        )));
    }
    let row_slices: Vec<&[f64]> = values.chunks(cols).collect();
    Ok(riccati::from_rows(&row_slices))
}

fn shape_error(name: &str, m: &Matrix, want: String) -> PyErr {
    PyValueError::new_err(format!(
        "{name}: must have shape {want}, got ({}, {})",
        m.nrows(),
        m.ncols()
    ))
}

/// `m` is `rows × cols`.
fn expect_shape(name: &str, m: &Matrix, rows: usize, cols: usize, why: &str) -> PyResult<()> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(shape_error(name, m, format!("({rows}, {cols}) {why}")));
    }
    Ok(())
}

/// `m` is symmetric to rounding (`|m − mᵀ| ≤ 1e-10 max|m|`).
fn symmetric(name: &str, m: &Matrix) -> PyResult<()> {
    let n = m.nrows();
    let mut scale = 0.0_f64;
    let mut asym = 0.0_f64;
    for i in 0..n {
        for j in 0..n {
            scale = scale.max(m[(i, j)].abs());
            asym = asym.max((m[(i, j)] - m[(j, i)]).abs());
        }
    }
    if asym > 1e-10 * scale {
        return Err(PyValueError::new_err(format!(
            "{name}: must be symmetric (largest |{name} − {name}ᵀ| entry {asym:.3e})"
        )));
    }
    Ok(())
}

/// `m` (symmetric) is positive definite: its Cholesky factorization exists.
fn positive_definite(name: &str, m: &Matrix) -> PyResult<()> {
    let n = m.nrows();
    let mut l = vec![vec![0.0_f64; n]; n];
    for j in 0..n {
        let d = m[(j, j)] - l[j][..j].iter().map(|x| x * x).sum::<f64>();
        if d.is_nan() || d <= 0.0 {
            return Err(PyValueError::new_err(format!(
                "{name}: must be positive definite (Cholesky pivot {j} is {d:.3e})"
            )));
        }
        l[j][j] = d.sqrt();
        for i in (j + 1)..n {
            let s = m[(i, j)]
                - l[i][..j]
                    .iter()
                    .zip(&l[j][..j])
                    .map(|(x, y)| x * y)
                    .sum::<f64>();
            l[i][j] = s / l[j][j];
        }
    }
    Ok(())
}

/// The four arguments of a regulator problem `(a, b, q, r)`, checked.
struct Problem {
    a: Matrix,
    b: Matrix,
    q: Matrix,
    r: Matrix,
}

/// Regulator arguments: `a` (n, n), `b` (n, m), `q` (n, n) symmetric, `r` (m, m)
/// symmetric positive definite.
fn regulator(
    a: &Bound<'_, PyAny>,
    b: &Bound<'_, PyAny>,
    q: &Bound<'_, PyAny>,
    r: &Bound<'_, PyAny>,
) -> PyResult<Problem> {
    let a = matrix_arg(a, "a")?;
    let n = a.nrows();
    if a.ncols() != n {
        return Err(shape_error("a", &a, "(n, n): square".into()));
    }
    let b = matrix_arg(b, "b")?;
    if b.nrows() != n {
        return Err(shape_error("b", &b, format!("({n}, m): as many rows as a")));
    }
    let m = b.ncols();
    let q = matrix_arg(q, "q")?;
    expect_shape("q", &q, n, n, "like a")?;
    let r = matrix_arg(r, "r")?;
    expect_shape("r", &r, m, m, "(m = the columns of b)")?;
    symmetric("q", &q)?;
    symmetric("r", &r)?;
    positive_definite("r", &r)?;
    Ok(Problem { a, b, q, r })
}

/// Filter arguments: `a` (n, n), `c` (p, n), `w` (n, n) symmetric, `v` (p, p) symmetric
/// positive definite; returned as the dual regulator problem `(aᵀ, cᵀ, w, v)`.
fn filter(
    a: &Bound<'_, PyAny>,
    c: &Bound<'_, PyAny>,
    w: &Bound<'_, PyAny>,
    v: &Bound<'_, PyAny>,
) -> PyResult<(Matrix, Matrix, Matrix, Matrix)> {
    let a = matrix_arg(a, "a")?;
    let n = a.nrows();
    if a.ncols() != n {
        return Err(shape_error("a", &a, "(n, n): square".into()));
    }
    let c = matrix_arg(c, "c")?;
    if c.ncols() != n {
        return Err(shape_error(
            "c",
            &c,
            format!("(p, {n}): as many columns as a"),
        ));
    }
    let p = c.nrows();
    let w = matrix_arg(w, "w")?;
    expect_shape("w", &w, n, n, "like a")?;
    let v = matrix_arg(v, "v")?;
    expect_shape("v", &v, p, p, "(p = the rows of c)")?;
    symmetric("w", &w)?;
    symmetric("v", &v)?;
    positive_definite("v", &v)?;
    Ok((a, c, w, v))
}

/// A solver's failure as a `ValueError` naming the pair it concerns.
fn no_solution(pair: &str, e: sim_cli::Error) -> PyErr {
    PyValueError::new_err(format!("{pair}: {e}"))
}

fn array<'py>(py: Python<'py>, m: &Matrix) -> Bound<'py, PyAny> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)])
        .into_pyarray(py)
        .into_any()
}

/// Solves the continuous algebraic Riccati equation
/// `aᵀ P + P a − P b r⁻¹ bᵀ P + q = 0` for its stabilizing solution `P` (symmetric, shape
/// (n, n)), as `scipy.linalg.solve_continuous_are(a, b, q, r)`.
///
/// `a` (n, n), `b` (n, m), `q` (n, n) symmetric, `r` (m, m) symmetric positive definite:
/// 2-D array-likes of finite numbers. Raises `ValueError` naming the argument for a bad
/// shape, a non-finite entry, an asymmetric weight or an `r` that is not positive
/// definite, and naming `(a, b)` when no stabilizing solution exists (not stabilizable,
/// or `(q, a)` not detectable, or an eigenvalue of the Hamiltonian on the imaginary
/// axis).
///
/// >>> import tiltsim
/// >>> tiltsim.care([[0.0]], [[1.0]], [[4.0]], [[1.0]])   # 4 − P² = 0
/// array([[2.]])
#[pyfunction]
pub(crate) fn care<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    b: &Bound<'py, PyAny>,
    q: &Bound<'py, PyAny>,
    r: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let p = regulator(a, b, q, r)?;
    let sol = py
        .allow_threads(|| riccati::care(&p.a, &p.b, &p.q, &p.r))
        .map_err(|e| no_solution("(a, b)", e))?;
    Ok(array(py, &sol.p))
}

/// Solves the discrete algebraic Riccati equation
/// `P = aᵀ P a − aᵀ P b (r + bᵀ P b)⁻¹ bᵀ P a + q` for its stabilizing solution `P`
/// (symmetric, shape (n, n)), as `scipy.linalg.solve_discrete_are(a, b, q, r)`.
///
/// Arguments and errors as [`care`]; the doubling algorithm starts from `q`, so `(q, a)`
/// must be detectable (an unstable mode that `q` does not weigh is an error).
///
/// >>> import tiltsim
/// >>> tiltsim.dare([[1.0]], [[1.0]], [[1.0]], [[1.0]])   # P² − P − 1 = 0
/// array([[1.61803399]])
#[pyfunction]
pub(crate) fn dare<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    b: &Bound<'py, PyAny>,
    q: &Bound<'py, PyAny>,
    r: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let p = regulator(a, b, q, r)?;
    let sol = py
        .allow_threads(|| riccati::dare(&p.a, &p.b, &p.q, &p.r))
        .map_err(|e| no_solution("(a, b)", e))?;
    Ok(array(py, &sol.p))
}

type Gain = (Matrix, RiccatiSolution);

fn gain_pair<'py>(py: Python<'py>, g: Gain) -> (Bound<'py, PyAny>, Bound<'py, PyAny>) {
    (array(py, &g.0), array(py, &g.1.p))
}

/// The continuous LQR: `(K, P)` with `K = r⁻¹ bᵀ P` (shape (m, n); the control
/// `u = −K x` minimizes `∫ xᵀ q x + uᵀ r u dt`) and `P` the stabilizing solution of
/// [`care`]. Arguments and errors as [`care`].
///
/// >>> import tiltsim
/// >>> K, P = tiltsim.lqr([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0], [0.0, 0.0]], [[1.0]])
/// >>> K.round(6).tolist()                 # the double integrator: [1, √2]
/// [[1.0, 1.414214]]
#[pyfunction]
pub(crate) fn lqr<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    b: &Bound<'py, PyAny>,
    q: &Bound<'py, PyAny>,
    r: &Bound<'py, PyAny>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let p = regulator(a, b, q, r)?;
    let g = py
        .allow_threads(|| riccati::lqr(&p.a, &p.b, &p.q, &p.r))
        .map_err(|e| no_solution("(a, b)", e))?;
    Ok(gain_pair(py, g))
}

/// The discrete LQR: `(K, P)` with `K = (r + bᵀ P b)⁻¹ bᵀ P a` (shape (m, n);
/// `u_k = −K x_k` minimizes `Σ x_kᵀ q x_k + u_kᵀ r u_k`) and `P` of [`dare`]. Arguments
/// and errors as [`dare`].
#[pyfunction]
pub(crate) fn dlqr<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    b: &Bound<'py, PyAny>,
    q: &Bound<'py, PyAny>,
    r: &Bound<'py, PyAny>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let p = regulator(a, b, q, r)?;
    let g = py
        .allow_threads(|| riccati::dlqr(&p.a, &p.b, &p.q, &p.r))
        .map_err(|e| no_solution("(a, b)", e))?;
    Ok(gain_pair(py, g))
}

/// The continuous (Kalman–Bucy) filter gain of `ẋ = a x + w`, `y = c x + v` with noise
/// intensities `w` and `v`: `(L, P)` with `L = P cᵀ v⁻¹` (shape (n, p); the observer
/// `x̂̇ = a x̂ + L (y − c x̂)`) and `P` the steady error covariance, the stabilizing
/// solution of `a P + P aᵀ − P cᵀ v⁻¹ c P + w = 0`.
///
/// `a` (n, n), `c` (p, n), `w` (n, n) symmetric, `v` (p, p) symmetric positive definite.
/// Raises `ValueError` naming the argument (bad shape, non-finite entry, asymmetric
/// intensity, `v` not positive definite), or naming `(a, c)` when no stabilizing
/// solution exists (not detectable, or `(a, w)` not stabilizable).
#[pyfunction]
pub(crate) fn kalman<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    c: &Bound<'py, PyAny>,
    w: &Bound<'py, PyAny>,
    v: &Bound<'py, PyAny>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let (a, c, w, v) = filter(a, c, w, v)?;
    let g = py
        .allow_threads(|| riccati::kalman(&a, &c, &w, &v))
        .map_err(|e| no_solution("(a, c)", e))?;
    Ok(gain_pair(py, g))
}

/// The discrete Kalman predictor gain of `x_{k+1} = a x_k + w_k`, `y_k = c x_k + v_k`
/// with noise covariances `w` and `v`: `(L, P)` with `L = a P cᵀ (c P cᵀ + v)⁻¹`
/// (shape (n, p); `x̂_{k+1} = a x̂_k + L (y_k − c x̂_k)`) and `P` the steady a-priori
/// error covariance. Arguments and errors as [`kalman`].
#[pyfunction]
pub(crate) fn dkalman<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    c: &Bound<'py, PyAny>,
    w: &Bound<'py, PyAny>,
    v: &Bound<'py, PyAny>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let (a, c, w, v) = filter(a, c, w, v)?;
    let g = py
        .allow_threads(|| riccati::dkalman(&a, &c, &w, &v))
        .map_err(|e| no_solution("(a, c)", e))?;
    Ok(gain_pair(py, g))
}
