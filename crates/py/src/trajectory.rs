//! `Robot.trajectory`: commands and settled poses along a trajectory (docs/model.md §10).

use crate::arrays;
use crate::error::{Error, Result};
use crate::robot::PyRobot;
use cablespace_trajectory::{Status, Trajectory};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Arc;

/// A trajectory sampled at a rate: commands and the settled pose of every sample. Arrays are
/// read-only; ``to_pandas()`` gives one row per sample with the CLI's column names.
#[pyclass(frozen, module = "cablespace._core", name = "TrajectoryResult")]
pub struct PyTrajectory {
    /// Sample times (s), shape (N,).
    #[pyo3(get)]
    t: Py<PyArray1<f64>>,
    /// Commanded plate positions (F0), shape (N, 3).
    #[pyo3(get)]
    position: Py<PyArray2<f64>>,
    /// Wheel angles ψ (rad), shape (N, 3).
    #[pyo3(get)]
    psi: Py<PyArray2<f64>>,
    /// Commanded winch-side lengths λ (m), shape (N, n_c), cable order.
    #[pyo3(get)]
    lengths: Py<PyArray2<f64>>,
    /// Settled plate positions, shape (N, 3).
    #[pyo3(get)]
    settled_position: Py<PyArray2<f64>>,
    /// Rotation vectors φ (rad) of R R0ᵀ at the settled poses, shape (N, 3).
    #[pyo3(get)]
    rotation: Py<PyArray2<f64>>,
    /// Tilt θ = |φ| (degrees), shape (N,).
    #[pyo3(get)]
    tilt: Py<PyArray1<f64>>,
    /// Strand tensions (N) at the settled poses, shape (N, n_c).
    #[pyo3(get)]
    tensions: Py<PyArray2<f64>>,
    /// Whether each settled pose is stable, shape (N,).
    #[pyo3(get)]
    stable: Py<PyArray1<bool>>,
    /// ``"ok"``, ``"slack"``, ``"over"``, ``"unstable"``, ``"lost"`` or ``"jump"`` per sample.
    #[pyo3(get)]
    status: Vec<&'static str>,
    /// Cable names, cable order.
    #[pyo3(get)]
    cables: Vec<String>,
    /// The trajectory's name.
    #[pyo3(get)]
    name: String,
    /// The arrangement id.
    #[pyo3(get)]
    id: u64,
}

#[pymethods]
impl PyTrajectory {
    fn __len__(&self) -> usize {
        self.status.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "TrajectoryResult(name={:?}, id={}, samples={})",
            self.name,
            self.id,
            self.status.len()
        )
    }

    /// One row per sample as a ``pandas.DataFrame`` with the CLI's columns (pandas is
    /// optional: ``ImportError`` without it).
    fn to_pandas<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        let pd = py.import("pandas").map_err(|e| {
            Error::Py(pyo3::exceptions::PyImportError::new_err(format!(
                "TrajectoryResult.to_pandas needs pandas (pip install pandas): {e}"
            )))
        })?;
        let d = PyDict::new(py);
        let col = |a: &Py<PyArray2<f64>>, k: usize| -> PyResult<Bound<'py, PyAny>> {
            a.bind(py)
                .call_method1("__getitem__", ((py.Ellipsis(), k),))?
                .call_method0("copy")
        };
        d.set_item("t", self.t.bind(py).call_method0("copy")?)?;
        for (k, c) in ["x", "y", "z"].iter().enumerate() {
            d.set_item(*c, col(&self.position, k)?)?;
        }
        for k in 0..3 {
            d.set_item(format!("psi{}", k + 1), col(&self.psi, k)?)?;
        }
        for (k, c) in self.cables.iter().enumerate() {
            d.set_item(format!("len_{c}"), col(&self.lengths, k)?)?;
        }
        for (k, c) in ["x_s", "y_s", "z_s"].iter().enumerate() {
            d.set_item(*c, col(&self.settled_position, k)?)?;
        }
        for (k, c) in ["rot_x", "rot_y", "rot_z"].iter().enumerate() {
            d.set_item(*c, col(&self.rotation, k)?)?;
        }
        d.set_item("tilt_deg", self.tilt.bind(py).call_method0("copy")?)?;
        for (k, c) in self.cables.iter().enumerate() {
            d.set_item(format!("ten_{c}"), col(&self.tensions, k)?)?;
        }
        d.set_item("stable", self.stable.bind(py).call_method0("copy")?)?;
        d.set_item("status", self.status.clone())?;
        Ok(pd.getattr("DataFrame")?.call1((d,))?)
    }
}

/// Runs `Robot.trajectory` with the GIL released.
pub fn trajectory(
    py: Python<'_>,
    robot: &PyRobot,
    id: i128,
    builtin: Option<&str>,
    file: Option<std::path::PathBuf>,
    rate: f64,
) -> Result<PyTrajectory> {
    let arr = robot.decode(id)?;
    if !(rate.is_finite() && rate > 0.0 && rate <= 1e5) {
        return Err(Error::value(format!(
            "rate: must be a number of samples per second in (0, 100000], got {rate}"
        )));
    }
    let r = Arc::clone(&robot.robot);
    let traj = match (builtin, file) {
        (Some(name), None) => Trajectory::builtin(name, &r)?,
        (None, Some(path)) => {
            let text = std::fs::read_to_string(&path)
                .map_err(|e| Error::value(format!("file {}: cannot read: {e}", path.display())))?;
            Trajectory::from_toml(&text, &r)
                .map_err(|e| e.with_origin(path.display().to_string()))?
        }
        _ => {
            return Err(Error::value(
                "trajectory: give exactly one of builtin= or file=",
            ));
        }
    };
    traj.periods(rate)
        .map_err(|e| Error::value(format!("rate: {e}")))?;
    let r2 = Arc::clone(&r);
    let t2 = traj.clone();
    let rows = py
        .detach(move || cablespace_trajectory::run(&r2, &arr, &t2, rate))
        .map_err(|e| Error::value(e.to_string()))?;
    let n = r.cable_count();
    let flat = |f: &dyn Fn(&cablespace_trajectory::Row) -> Vec<f64>,
                k: usize|
     -> Result<Py<PyArray2<f64>>> {
        let data: Vec<f64> = rows.iter().flat_map(f).collect();
        Ok(arrays::mat(py, rows.len(), k, data)?.unbind())
    };
    Ok(PyTrajectory {
        t: arrays::vec1(py, rows.iter().map(|r| r.t).collect())?.unbind(),
        position: flat(&|r| r.position.iter().copied().collect(), 3)?,
        psi: flat(&|r| r.psi.to_vec(), 3)?,
        lengths: flat(&|r| r.lengths[..n].to_vec(), n)?,
        settled_position: flat(&|r| r.settled.p.iter().copied().collect(), 3)?,
        rotation: flat(&|r| r.settled.phi.iter().copied().collect(), 3)?,
        tilt: arrays::vec1(
            py,
            rows.iter()
                .map(|r| r.settled.phi.norm().to_degrees())
                .collect(),
        )?
        .unbind(),
        tensions: flat(&|r| r.settled.tensions[..n].to_vec(), n)?,
        stable: arrays::vec1(
            py,
            rows.iter()
                .map(|r| !matches!(r.settled.status, Status::Unstable | Status::Lost))
                .collect(),
        )?
        .unbind(),
        status: rows.iter().map(|r| r.settled.status.as_str()).collect(),
        cables: r.cable_names(),
        name: traj.name.clone(),
        id: id as u64,
    })
}
