//! `cablespace.feasible`: one wrench-feasibility test on the caller's own matrices.

use crate::arrays;
use crate::error::{Error, Result};
use cablespace_feasibility::{
    Band, DEFAULT_TOL, MAX_CABLES, Problem, Verdict, by_name, check_problem, registry,
};
use nalgebra::{SMatrix, Vector3, Vector6};
use numpy::PyArray1;
use pyo3::prelude::*;

/// A Farkas certificate as numpy arrays: (y (6,), λ (3,)).
type PyCertificate = (Py<PyArray1<f64>>, Py<PyArray1<f64>>);

/// The answer of ``cablespace.feasible``. Truthy when the pose counts as feasible.
#[pyclass(frozen, module = "cablespace._core", name = "FeasibilityResult")]
pub struct PyFeasibilityResult {
    /// Whether the point counts (s* > −tol·t_max): the test the search counts with.
    #[pyo3(get)]
    feasible: bool,
    /// ``"feasible"`` (s* ≥ tol·t_max), ``"infeasible"`` (s* ≤ −tol·t_max) or ``"boundary"``.
    #[pyo3(get)]
    verdict: &'static str,
    /// The margin s* (N), −inf when the equalities have no solution; None when the
    /// algorithm did not compute it.
    #[pyo3(get)]
    margin: Option<f64>,
    /// Tensions (n,) of a feasible point, when the point counts.
    #[pyo3(get)]
    tensions: Option<Py<PyArray1<f64>>>,
    /// A verified Farkas certificate (y (6,), λ (3,)) of an infeasible point, when available.
    #[pyo3(get)]
    certificate: Option<PyCertificate>,
    /// The algorithm that answered.
    #[pyo3(get)]
    algorithm: &'static str,
}

#[pymethods]
impl PyFeasibilityResult {
    fn __bool__(&self) -> bool {
        self.feasible
    }

    fn __repr__(&self) -> String {
        format!(
            "FeasibilityResult(verdict={:?}, margin={}, algorithm={:?})",
            self.verdict,
            self.margin
                .map_or("None".to_string(), |m| format!("{m:.6}")),
            self.algorithm
        )
    }
}

fn matrix<const R: usize>(
    obj: &Bound<'_, PyAny>,
    what: &str,
    n: Option<usize>,
) -> Result<(usize, SMatrix<f64, R, MAX_CABLES>)> {
    let (shape, data) = arrays::float_array(obj, what, 2)?;
    let (rows, cols) = (shape[0], shape[1]);
    if rows != R || cols == 0 || cols > MAX_CABLES || n.is_some_and(|n| n != cols) {
        let want = n.map_or(format!("1 ≤ n ≤ {MAX_CABLES}"), |n| format!("n = {n}"));
        return Err(Error::value(format!(
            "{what}: expected shape ({R}, n) with {want}, got {shape:?}"
        )));
    }
    let mut m = SMatrix::<f64, R, MAX_CABLES>::zeros();
    for i in 0..R {
        for j in 0..cols {
            m[(i, j)] = data[i * cols + j];
        }
    }
    Ok((cols, m))
}

fn vector<const N: usize>(obj: &Bound<'_, PyAny>, what: &str) -> Result<[f64; N]> {
    let (shape, data) = arrays::float_array(obj, what, 1)?;
    data.try_into()
        .map_err(|_| Error::value(format!("{what}: expected shape ({N},), got {shape:?}")))
}

/// One wrench-feasibility test (docs/model.md §5): is there t with ``W t = w``,
/// ``t_min ≤ t ≤ t_max`` and, with ``band = (W_SW, m_e, mu, r_d)``,
/// ``|(W_SW t + m_e)_k| ≤ mu`` for k = x, y, z?
///
/// ``W``: (6, n) with 1 ≤ n ≤ 16 (W_TP); ``w``: (6,), the wrench the cables must produce
/// (−w_g); ``band``: W_SW (3, n), m_e (3,), μ ≥ 0, r_d ≥ 0, or None (platform mode);
/// ``algorithm``: a name of ``cablespace.algorithms()`` (default ``cablespace.DEFAULT_ALGORITHM``, ``"seidel-2d-n8-reuse"``; earlier names are accepted); ``tol``:
/// the boundary tolerance on the margin s*, a fraction of ``t_max`` (|s*| < tol·t_max is
/// a boundary point). ``Robot.problem`` gives these arguments
/// for an arrangement and a point. Supported scales (else ``ValueError``): the largest entry
/// of W's force rows (0–2) in [1e-3, 1e3] (they are unit vectors in W_TP), and the largest
/// |W_SW| in [1e-8, 1e8] times W's longest moment arm. Runs with the GIL released.
#[pyfunction]
#[pyo3(signature = (W, w, t_min, t_max, band = None, algorithm = None, *, tol = DEFAULT_TOL))]
#[allow(non_snake_case)]
pub fn feasible(
    py: Python<'_>,
    W: &Bound<'_, PyAny>,
    w: &Bound<'_, PyAny>,
    t_min: f64,
    t_max: f64,
    band: Option<&Bound<'_, PyAny>>,
    algorithm: Option<&str>,
    tol: f64,
) -> Result<PyFeasibilityResult> {
    let (n, w_tp) = matrix::<6>(W, "W", None)?;
    let wrench = Vector6::from(vector::<6>(w, "w")?);
    let band = match band {
        None => None,
        Some(b) if b.is_none() => None,
        Some(b) => {
            let (w_sw, offset, mu, r_d): (Bound<'_, PyAny>, Bound<'_, PyAny>, f64, f64) =
                b.extract().map_err(|_| {
                    Error::value("band: expected a tuple (W_SW (3, n), m_e (3,), mu, r_d) or None")
                })?;
            let (_, w_sw) = matrix::<3>(&w_sw, "band W_SW", Some(n))?;
            let offset = Vector3::from(vector::<3>(&offset, "band m_e")?);
            Some(Band {
                w_sw,
                offset,
                mu,
                r_d,
            })
        }
    };
    let p = Problem {
        n,
        w_tp,
        wrench,
        t_min,
        t_max,
        band,
    };
    check_problem(&p)?;
    check_scales(&p)?;
    let tol = crate::convert::tol(tol)?;
    let mut algo = by_name(&crate::convert::algorithm(algorithm)?)?;
    let name = algo.name();
    let out = py.detach(move || algo.solve(&p, tol))?;
    let f = |v: Vec<f64>| arrays::vec1(py, v).map(Bound::unbind);
    Ok(PyFeasibilityResult {
        feasible: out.verdict.counts(),
        verdict: match out.verdict {
            Verdict::Feasible => "feasible",
            Verdict::Infeasible => "infeasible",
            Verdict::Boundary => "boundary",
        },
        margin: out.margin,
        tensions: out
            .tensions
            .map(|t| f(t.iter().take(n).copied().collect()))
            .transpose()?,
        certificate: out
            .certificate
            .map(|c| -> Result<_> {
                Ok((
                    f(c.y.iter().copied().collect())?,
                    f(c.lambda.iter().copied().collect())?,
                ))
            })
            .transpose()?,
        algorithm: name,
    })
}

/// Refuses a problem whose scales the algorithms do not support. They put a problem in units
/// of its tension bound and of its longest moment arm (powers of two: exact), which makes
/// every physical problem's rows of order one: the force parts of W_TP's columns are unit
/// vectors, and W_SW, a length like the moment arms, is r_d times a map of order one. A
/// generic W may be anything; outside these ranges the rows of order one become rows of
/// order 10⁻¹⁰ or 10¹⁰ after the units, where the algorithms' absolute tests of degenerate
/// rows and pivots, and their verification's slack, no longer hold: a band 10⁻¹⁰ of the
/// moment arms was answered feasible where it is not. So: the force rows' largest entry
/// within [10⁻³, 10³], and the band's largest |W_SW| within [10⁻⁸, 10⁸] times the longest
/// moment arm (times one without moment arms).
fn check_scales(p: &Problem) -> Result<()> {
    let n = p.n;
    let force = p.w_tp.view((0, 0), (3, n)).amax();
    if !(1e-3..=1e3).contains(&force) {
        return Err(Error::value(format!(
            "W: the largest entry of its force rows (0–2) is {force:e}, outside the supported \
             [1e-3, 1e3]: the columns of W_TP are [u; r × u] with |u| = 1 (scale the tension \
             bounds and w instead)"
        )));
    }
    if let Some(b) = &p.band {
        let arms = p.w_tp.view((3, 0), (3, n)).amax();
        let reference = if arms > 0.0 { arms } else { 1.0 };
        let w_sw = b.w_sw.columns(0, n).amax();
        if w_sw > 0.0 && !(1e-8..=1e8).contains(&(w_sw / reference)) {
            return Err(Error::value(format!(
                "band: the largest |W_SW| entry is {w_sw:e}, {:e} times the longest moment arm \
                 of W ({reference:e}), outside the supported [1e-8, 1e8] (both are lengths: \
                 give them in one unit)",
                w_sw / reference
            )));
        }
    }
    Ok(())
}

/// The feasibility algorithms: (name, description) pairs for the ``algorithm`` arguments.
#[pyfunction]
pub fn algorithms() -> Vec<(&'static str, &'static str)> {
    registry().iter().map(|a| (a.name, a.description)).collect()
}
