//! `cablespace.Robot`, `Arrangement` and `Workspace`.

use crate::arrays;
use crate::convert;
use crate::error::{Error, Result};
use crate::search::{PySearchPlan, PySearchResult, SearchArgs, check_progress};
use cablespace_feasibility::{DEFAULT_TOL, by_name};
use cablespace_model::{Mode, Override, PRESETS, Robot, Role};
use cablespace_search::Evaluator;
use cablespace_search::settings::{Requested, RunSettings};
use nalgebra::Vector3;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::path::PathBuf;
use std::sync::Arc;

/// A cable-driven parallel robot with a parallel spherical wrist, loaded from a TOML config
/// (docs/model.md §8) and validated. Immutable: `with_set` returns a new robot.
#[pyclass(frozen, module = "cablespace._core", name = "Robot")]
pub struct PyRobot {
    pub robot: Arc<Robot>,
}

/// A (min, max) box as two (3,) arrays.
type PyBox<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// W_TP columns and W_SW columns of the cables.
type Columns = (Vec<[f64; 6]>, Vec<[f64; 3]>);

fn v3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// A Python point (3 numbers) as a vector.
pub fn point(p: &Bound<'_, PyAny>) -> Result<Vector3<f64>> {
    let (shape, d) = arrays::float_array(p, "point", 1)?;
    if shape != [3] {
        return Err(Error::value(format!(
            "point: expected 3 finite coordinates (x, y, z), got shape {shape:?}"
        )));
    }
    if let Some(v) = d.iter().find(|v| !v.is_finite()) {
        return Err(Error::value(format!(
            "point: expected 3 finite coordinates (x, y, z), got {v} among them"
        )));
    }
    Ok(Vector3::new(d[0], d[1], d[2]))
}

impl PyRobot {
    fn new(robot: Robot) -> PyRobot {
        PyRobot {
            robot: Arc::new(robot),
        }
    }

    /// Checks an arrangement id and decodes it.
    pub fn decode(&self, id: i128) -> Result<cablespace_model::Arrangement> {
        let n = self.robot.arrangements().count();
        // (An i128, so that an id beyond 64 bits is this error, not a bare OverflowError.)
        if id < 0 || id >= i128::from(n) {
            return Err(Error::value(format!(
                "arrangement id {id} out of range: this robot has {n} arrangements (0 ≤ id ≤ {})",
                n.saturating_sub(1)
            )));
        }
        self.robot.arrangement(id as u64).map_err(Error::Value)
    }
}

#[pymethods]
impl PyRobot {
    /// A built-in robot: ``"ls2n-psw"`` (the paper's robot, 1 451 520 arrangements) or
    /// ``"ls2n-psw-reduced"`` (the single candidates R1, R6, R11: 120 960). See
    /// ``cablespace.presets()``.
    #[staticmethod]
    #[pyo3(signature = (name = "ls2n-psw"))]
    fn preset(name: &str) -> Result<PyRobot> {
        Ok(PyRobot::new(Robot::preset(name)?))
    }

    /// Loads and validates the TOML config at ``path``. Raises ``ConfigError`` naming the
    /// key (and line) of a bad value, ``OSError`` if the file cannot be read.
    #[staticmethod]
    fn from_toml(path: PathBuf) -> Result<PyRobot> {
        let text = std::fs::read_to_string(&path)?;
        let robot =
            Robot::from_toml(&text).map_err(|e| e.with_origin(path.display().to_string()))?;
        Ok(PyRobot::new(robot))
    }

    /// Parses and validates a TOML config text. Raises ``ConfigError``.
    #[staticmethod]
    #[pyo3(name = "from_str")]
    fn from_text(text: &str) -> Result<PyRobot> {
        Ok(PyRobot::new(Robot::from_toml(text)?))
    }

    /// A new robot with ``key`` set to ``value``, like the CLI's ``--set KEY=VALUE``.
    ///
    /// ``key`` is a dotted path (``wrist.moment_tolerance``, ``exit[2].position``). A ``str``
    /// value is TOML syntax, exactly as on the command line (``'"platform"'`` for a string);
    /// a bool, int, float, or a list/tuple/array of these (or of str, taken as strings) is
    /// converted. The result is re-validated: raises ``ConfigError`` naming the key.
    fn with_set(&self, key: &str, value: &Bound<'_, PyAny>) -> Result<PyRobot> {
        let o = Override {
            key: key.trim().to_string(),
            value: convert::toml_value(value, true)?,
        };
        Ok(PyRobot::new(self.robot.with_overrides(&[o])?))
    }

    /// The resolved TOML text of this robot (after ``with_set``); ``Robot.from_str`` of it
    /// gives the same robot.
    fn to_toml(&self) -> String {
        self.robot.toml.clone()
    }

    /// The robot's name (config key ``name``).
    #[getter]
    fn name(&self) -> String {
        self.robot.name.clone()
    }

    /// Names of the exit points, in config order.
    #[getter]
    fn exit_names(&self) -> Vec<String> {
        self.robot.exits.iter().map(|e| e.name.clone()).collect()
    }

    /// Exit points a_j in the base frame F0, shape (n_e, 3), metres.
    #[getter]
    fn exit_points<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f64>>> {
        arrays::points(py, self.robot.exits.iter().map(|e| v3(&e.position)))
    }

    /// Names of the anchor candidates, in config order.
    #[getter]
    fn anchor_names(&self) -> Vec<String> {
        self.robot.anchors.iter().map(|a| a.name.clone()).collect()
    }

    /// Anchor candidates b_k in the plate frame F1, shape (n_a, 3), metres.
    #[getter]
    fn anchor_points<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f64>>> {
        arrays::points(py, self.robot.anchors.iter().map(|a| v3(&a.position)))
    }

    /// Role of each anchor candidate: ``"single"`` or ``"loop"``.
    #[getter]
    fn anchor_roles(&self) -> Vec<&'static str> {
        self.robot
            .anchors
            .iter()
            .map(|a| {
                if a.role == Role::Single {
                    "single"
                } else {
                    "loop"
                }
            })
            .collect()
    }

    /// Names of the single-cable anchor candidates the search chooses from.
    #[getter]
    fn single_candidates(&self) -> Vec<String> {
        let r = &self.robot;
        r.single_candidates
            .iter()
            .map(|&k| r.anchors[k].name.clone())
            .collect()
    }

    /// The cable loops as (strand a, strand b) anchor names; loop i drives omni-wheel i.
    #[getter]
    fn loops(&self) -> Vec<(String, String)> {
        let r = &self.robot;
        r.loops
            .iter()
            .map(|l| (r.anchors[l[0]].name.clone(), r.anchors[l[1]].name.clone()))
            .collect()
    }

    /// Cable names in cable order: ``L1a, L1b, L2a, …, S1, S2, …``.
    #[getter]
    fn cable_names(&self) -> Vec<String> {
        self.robot.cable_names()
    }

    /// Number of cables n_c = 2·n_loops + n_SC.
    #[getter]
    fn n_cables(&self) -> usize {
        self.robot.cable_count()
    }

    /// Tension bounds (t_min, t_max) in newtons.
    #[getter]
    fn tension_bounds(&self) -> (f64, f64) {
        (self.robot.tension_min, self.robot.tension_max)
    }

    /// Top-plate orientation R (3×3, F1 → F0), from ``platform.orientation_zyx_deg``.
    #[getter]
    fn rotation<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f64>>> {
        let r = &self.robot.rotation;
        let data = (0..3)
            .flat_map(|i| (0..3).map(move |j| r[(i, j)]))
            .collect();
        arrays::mat(py, 3, 3, data)
    }

    /// The frame box (min, max) the robot occupies, F0 (config ``[frame]``).
    #[getter]
    fn frame<'py>(&self, py: Python<'py>) -> Result<PyBox<'py>> {
        let r = &self.robot;
        Ok((
            arrays::vec1(py, v3(&r.frame_min).to_vec())?,
            arrays::vec1(py, v3(&r.frame_max).to_vec())?,
        ))
    }

    /// The workspace grid box (min, max), F0 (config ``[workspace]``).
    #[getter]
    fn grid_box<'py>(&self, py: Python<'py>) -> Result<PyBox<'py>> {
        let g = &self.robot.workspace.grid;
        Ok((
            arrays::vec1(py, v3(&g.min).to_vec())?,
            arrays::vec1(py, v3(&g.max).to_vec())?,
        ))
    }

    /// The config's grid divisions (n_x, n_y, n_z).
    #[getter]
    fn divisions(&self) -> (u32, u32, u32) {
        let d = self.robot.workspace.grid.divisions;
        (d[0], d[1], d[2])
    }

    /// The config's equilibrium mode: ``"hybrid"`` or ``"platform"``.
    #[getter]
    fn mode(&self) -> &'static str {
        self.robot.workspace.mode.as_str()
    }

    /// The gravity wrench w_g = [m g ; (R c) × (m g)] (eq. 8), shape (6,), F0, moments about P.
    fn gravity_wrench<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray1<f64>>> {
        arrays::vec1(py, self.robot.gravity_wrench().iter().copied().collect())
    }

    /// Number of cable arrangements N_CL (docs/model.md §6); ids run from 0 to count() − 1.
    fn count(&self) -> u64 {
        self.robot.arrangements().count()
    }

    /// Decodes arrangement ``id``: the anchor and the exit of every cable.
    fn arrangement(&self, id: i128) -> Result<PyArrangement> {
        let arr = self.decode(id)?;
        Ok(PyArrangement::new(&self.robot, &arr))
    }

    /// The static workspace of arrangement ``id`` on the grid (docs/model.md §7): verdict and
    /// margin s* at every point. ``mode`` (``"hybrid"``/``"platform"``/``"equilibrium"``), ``divisions`` (N,
    /// (NX, NY, NZ) or ``"NX,NY,NZ"``) and ``algorithm`` default to the config's / the
    /// default algorithm. Runs with the GIL released.
    #[pyo3(signature = (id, *, mode = None, divisions = None, algorithm = None, tol = DEFAULT_TOL))]
    fn workspace(
        &self,
        py: Python<'_>,
        id: i128,
        mode: Option<&str>,
        divisions: Option<&Bound<'_, PyAny>>,
        algorithm: Option<&str>,
        tol: f64,
    ) -> Result<PyWorkspace> {
        let arr = self.decode(id)?;
        let RunSettings {
            mode,
            grid,
            algorithm,
            tol,
            ..
        } = convert::settings(
            &self.robot,
            Requested {
                mode: convert::mode(mode)?,
                divisions: convert::divisions(divisions)?,
                algorithm: algorithm.map(str::to_string),
                tol: Some(tol),
                ..Requested::default()
            },
        )?;
        if mode == Mode::Equilibrium {
            cablespace_equilibrium::Setup::for_search(&self.robot, &arr)
                .map_err(|e| Error::value(format!("mode: {e}")))?;
        }
        let robot = Arc::clone(&self.robot);
        let algo_name = algorithm.clone();
        let g = grid.clone();
        let ws = py.detach(move || -> Result<cablespace_search::Workspace> {
            let eval = Evaluator::new(&robot, mode, &g, tol);
            if mode == Mode::Equilibrium {
                let mut solver = cablespace_equilibrium::solver_by_name(&algo_name)
                    .map_err(|e| Error::value(e.to_string()))?;
                return cablespace_search::workspace::tilt_workspace(&eval, &arr, solver.as_mut())
                    .map_err(|e| Error::Runtime(format!("arrangement {}, {e}", arr.id)));
            }
            let mut algo = by_name(&algo_name)?;
            Ok(cablespace_search::workspace(&eval, &arr, algo.as_mut())?)
        })?;
        PyWorkspace::new(py, ws, id as u64, mode, &grid, &algorithm, tol)
    }

    /// The wrench matrix of arrangement ``id`` with the plate at ``point`` (F0): shape
    /// (9, n_c), rows 0–5 W_TP (column i = [u_i ; (R b_i) × u_i], eq. 7), rows 6–8 W_SW
    /// (eq. 23 corrected; zero for single cables). Raises ``ValueError`` where a cable has
    /// zero length, or for a point farther than 10 frame diagonals from the frame's centre.
    fn wrench_matrix<'py>(
        &self,
        py: Python<'py>,
        id: i128,
        point: &Bound<'_, PyAny>,
    ) -> Result<Bound<'py, PyArray2<f64>>> {
        let arr = self.decode(id)?;
        let p = crate::robot::point(point)?;
        let (w_tp, w_sw) = self.columns(&arr, &p)?;
        let n = w_tp.len();
        let mut data = Vec::with_capacity(9 * n);
        for i in 0..6 {
            data.extend(w_tp.iter().map(|c| c[i]));
        }
        for k in 0..3 {
            data.extend(w_sw.iter().map(|c| c[k]));
        }
        arrays::mat(py, 9, n, data)
    }

    /// The feasibility problem of arrangement ``id`` at ``point`` as keyword arguments of
    /// ``cablespace.feasible``: ``W`` (6, n) = W_TP, ``w`` = −w_g, ``t_min``, ``t_max`` and
    /// ``band`` = (W_SW, m_e, μ, r_d) in hybrid mode, ``None`` in platform mode.
    #[pyo3(signature = (id, point, mode = None))]
    fn problem<'py>(
        &self,
        py: Python<'py>,
        id: i128,
        point: &Bound<'_, PyAny>,
        mode: Option<&str>,
    ) -> Result<Bound<'py, PyDict>> {
        let arr = self.decode(id)?;
        let p = crate::robot::point(point)?;
        let mode = convert::mode(mode)?.unwrap_or(self.robot.workspace.mode);
        let (w_tp, w_sw) = self.columns(&arr, &p)?;
        let n = w_tp.len();
        let r = &self.robot;
        let d = PyDict::new(py);
        let rows = |k: usize, cols: &dyn Fn(usize) -> Vec<f64>| -> Vec<f64> {
            (0..k).flat_map(cols).collect()
        };
        d.set_item(
            "W",
            arrays::mat(py, 6, n, rows(6, &|i| w_tp.iter().map(|c| c[i]).collect()))?,
        )?;
        d.set_item(
            "w",
            arrays::vec1(py, (-r.gravity_wrench()).iter().copied().collect())?,
        )?;
        d.set_item("t_min", r.tension_min)?;
        d.set_item("t_max", r.tension_max)?;
        match mode {
            Mode::Platform | Mode::Equilibrium => d.set_item("band", py.None())?,
            Mode::Hybrid => {
                let band = PyTuple::new(
                    py,
                    [
                        arrays::mat(py, 3, n, rows(3, &|k| w_sw.iter().map(|c| c[k]).collect()))?
                            .into_any(),
                        arrays::vec1(py, v3(&r.external_moment_f0()).to_vec())?.into_any(),
                        pyo3::types::PyFloat::new(py, r.wrist.moment_tolerance).into_any(),
                        pyo3::types::PyFloat::new(py, r.wrist.drum_radius).into_any(),
                    ],
                )?;
                d.set_item("band", band)?;
            }
        }
        Ok(d)
    }

    /// Ranks all arrangements by the size of their static workspace (the CLI's ``search``,
    /// without files). ``top``: keep the K best (exact, with pruning); ``mode``,
    /// ``divisions``: as in ``workspace``; ``single_candidates``: anchor names replacing
    /// ``cables.single_candidates`` (the paper's reduced run: ``["R1", "R6", "R11"]``);
    /// ``threads``: worker threads (default all cores; at most 4 per core, or 16);
    /// ``progress``: called as ``progress(done, total)`` about every 100 ms on the calling
    /// thread.
    ///
    /// Runs with the GIL released. Ctrl-C (or an exception raised by ``progress``) stops
    /// the search within about a second and is re-raised.
    #[pyo3(signature = (
        top = None, *, mode = None, divisions = None, single_candidates = None, threads = None,
        progress = None, algorithm = None, tol = DEFAULT_TOL, symmetry = true
    ))]
    fn search(
        &self,
        py: Python<'_>,
        top: Option<i64>,
        mode: Option<&str>,
        divisions: Option<&Bound<'_, PyAny>>,
        single_candidates: Option<Vec<String>>,
        threads: Option<i64>,
        progress: Option<Bound<'_, PyAny>>,
        algorithm: Option<&str>,
        tol: f64,
        symmetry: bool,
    ) -> Result<PySearchResult> {
        let args = self
            .search_args(top, mode, divisions, single_candidates, algorithm, tol)?
            .with_symmetry(symmetry);
        let threads = convert::threads(threads)?;
        check_progress(progress.as_ref())?;
        crate::search::search(py, args, threads, progress.map(Bound::unbind))
    }

    /// The checked inputs of ``search`` with these arguments, as a ``SearchPlan``: its
    /// shards can run anywhere (``plan.run_shard(i, n)``, e.g. on a cluster's workers:
    /// ``cablespace.distributed``) and ``plan.merge`` joins them into the result
    /// ``search`` gives. Raises the exceptions ``search`` raises for bad arguments.
    #[pyo3(signature = (
        top = None, *, mode = None, divisions = None, single_candidates = None,
        algorithm = None, tol = DEFAULT_TOL, symmetry = true
    ))]
    #[allow(clippy::too_many_arguments)]
    fn search_plan(
        &self,
        top: Option<i64>,
        mode: Option<&str>,
        divisions: Option<&Bound<'_, PyAny>>,
        single_candidates: Option<Vec<String>>,
        algorithm: Option<&str>,
        tol: f64,
        symmetry: bool,
    ) -> Result<PySearchPlan> {
        let args = self
            .search_args(top, mode, divisions, single_candidates, algorithm, tol)?
            .with_symmetry(symmetry);
        Ok(PySearchPlan::new(args))
    }

    /// Pickled as its TOML text: ``Robot.from_str(robot.to_toml())``.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> Result<Bound<'py, PyTuple>> {
        let py = slf.py();
        Ok(PyTuple::new(
            py,
            [
                slf.get_type().getattr("from_str")?,
                (slf.get().robot.toml.clone(),)
                    .into_pyobject(py)?
                    .into_any(),
            ],
        )?)
    }

    /// Drives arrangement ``id`` along a trajectory (docs/model.md §10): ``builtin`` (one of
    /// ``"paper-t1"``, ``"paper-t2"``, ``"paper-t3"``) or ``file`` (a TOML trajectory),
    /// sampled at ``rate`` Hz (at most 10⁶ samples in all, else ``ValueError``). Returns the
    /// commands (wheel angles, winch lengths for a level plate) and the pose the plate
    /// settles to under them, its tilt, tensions and stability. Runs with the GIL released.
    #[pyo3(signature = (id, *, builtin = None, file = None, rate = 100.0))]
    fn trajectory(
        &self,
        py: Python<'_>,
        id: i128,
        builtin: Option<&str>,
        file: Option<std::path::PathBuf>,
        rate: f64,
    ) -> Result<crate::trajectory::PyTrajectory> {
        crate::trajectory::trajectory(py, self, id, builtin, file, rate)
    }

    fn __repr__(&self) -> String {
        let r = &self.robot;
        format!(
            "Robot(name={:?}, exits={}, anchors={}, cables={}, arrangements={})",
            r.name,
            r.exits.len(),
            r.anchors.len(),
            r.cable_count(),
            r.arrangements().count()
        )
    }
}

impl PyRobot {
    /// The checked arguments of `search` / `search_plan`.
    fn search_args(
        &self,
        top: Option<i64>,
        mode: Option<&str>,
        divisions: Option<&Bound<'_, PyAny>>,
        single_candidates: Option<Vec<String>>,
        algorithm: Option<&str>,
        tol: f64,
    ) -> Result<SearchArgs> {
        let robot = match single_candidates {
            None => Arc::clone(&self.robot),
            Some(names) => {
                let value = format!(
                    "[{}]",
                    names
                        .iter()
                        .map(|n| convert::toml_string(n))
                        .collect::<Vec<_>>()
                        .join(", ")
                );
                let o = Override {
                    key: "cables.single_candidates".into(),
                    value,
                };
                Arc::new(self.robot.with_overrides(&[o])?)
            }
        };
        let s = convert::settings(
            &robot,
            Requested {
                mode: convert::mode(mode)?,
                divisions: convert::divisions(divisions)?,
                algorithm: algorithm.map(str::to_string),
                tol: Some(tol),
                top: convert::positive("top", top)?,
                ..Requested::default()
            },
        )?;
        Ok(SearchArgs::new(robot, s))
    }

    /// W_TP and W_SW columns of `arr` at `p`.
    fn columns(&self, arr: &cablespace_model::Arrangement, p: &Vector3<f64>) -> Result<Columns> {
        let r = &self.robot;
        r.check_point(p)
            .map_err(|m| Error::value(format!("point: {:?} {m}", v3(p))))?;
        let names = r.cable_names();
        let mut w_tp = Vec::with_capacity(arr.exits.len());
        let mut w_sw = Vec::with_capacity(arr.exits.len());
        for (i, (&e, &a)) in arr.exits.iter().zip(&arr.anchors).enumerate() {
            let c = r.cable_column(e, a, p).ok_or_else(|| {
                Error::value(format!(
                    "cable {} ({} → {}) has zero length at point {:?}: W_TP is undefined there",
                    names[i],
                    r.exits[e].name,
                    r.anchors[a].name,
                    v3(p)
                ))
            })?;
            w_tp.push([c[0], c[1], c[2], c[3], c[4], c[5]]);
            w_sw.push(v3(&r.wrist_column(i)));
        }
        Ok((w_tp, w_sw))
    }
}

/// The built-in robots: (name, description) pairs for ``Robot.preset``.
#[pyfunction]
pub fn presets() -> Vec<(&'static str, &'static str)> {
    PRESETS.iter().map(|p| (p.0, p.1)).collect()
}

/// One arrangement (docs/model.md §6): the anchor and the exit of every cable, in cable order
/// (``L1a, L1b, L2a, …, S1, S2, …``).
#[pyclass(frozen, module = "cablespace._core", name = "Arrangement")]
pub struct PyArrangement {
    /// The arrangement id.
    #[pyo3(get)]
    id: u64,
    /// Index s of the single subset.
    #[pyo3(get)]
    subset: u64,
    /// Index q of the exit sequence.
    #[pyo3(get)]
    sequence: u64,
    /// Cable names.
    #[pyo3(get)]
    cables: Vec<String>,
    /// Anchor name of each cable.
    #[pyo3(get)]
    anchors: Vec<String>,
    /// Exit name of each cable.
    #[pyo3(get)]
    exits: Vec<String>,
    /// Anchor index (into ``Robot.anchor_names``) of each cable.
    #[pyo3(get)]
    anchor_indices: Vec<usize>,
    /// Exit index (into ``Robot.exit_names``) of each cable.
    #[pyo3(get)]
    exit_indices: Vec<usize>,
    /// The single cables' anchor names.
    #[pyo3(get)]
    singles: Vec<String>,
}

impl PyArrangement {
    fn new(r: &Robot, a: &cablespace_model::Arrangement) -> PyArrangement {
        PyArrangement {
            id: a.id,
            subset: a.subset,
            sequence: a.sequence,
            cables: r.cable_names(),
            anchors: a
                .anchors
                .iter()
                .map(|&k| r.anchors[k].name.clone())
                .collect(),
            exits: a.exits.iter().map(|&e| r.exits[e].name.clone()).collect(),
            anchor_indices: a.anchors.clone(),
            exit_indices: a.exits.clone(),
            singles: a.anchors[2 * r.loops.len()..]
                .iter()
                .map(|&k| r.anchors[k].name.clone())
                .collect(),
        }
    }
}

#[pymethods]
impl PyArrangement {
    /// (cable, anchor, exit) name triples, in cable order.
    fn cable_table(&self) -> Vec<(String, String, String)> {
        self.cables
            .iter()
            .zip(&self.anchors)
            .zip(&self.exits)
            .map(|((c, a), e)| (c.clone(), a.clone(), e.clone()))
            .collect()
    }

    fn __len__(&self) -> usize {
        self.cables.len()
    }

    fn __repr__(&self) -> String {
        let cables: Vec<String> = self
            .cables
            .iter()
            .zip(&self.anchors)
            .zip(&self.exits)
            .map(|((c, a), e)| format!("{c}:{a}→{e}"))
            .collect();
        format!("Arrangement(id={}, {})", self.id, cables.join(" "))
    }
}

/// The static workspace of one arrangement on a grid (docs/model.md §7), points in index order
/// ``i + (n_x+1)(j + (n_y+1) k)``. Arrays are read-only.
#[pyclass(frozen, module = "cablespace._core", name = "Workspace")]
pub struct PyWorkspace {
    /// Grid points in F0, shape (N, 3).
    #[pyo3(get)]
    points: Py<PyArray2<f64>>,
    /// Whether each point counts (s* > −tol), shape (N,).
    #[pyo3(get)]
    feasible: Py<PyArray1<bool>>,
    /// The margin s* (N) at each point, −inf where the equalities have no solution. In
    /// equilibrium mode the tension margin at the least-tilt equilibrium (−inf where none).
    #[pyo3(get)]
    margin: Py<PyArray1<f64>>,
    /// Equilibrium mode: θ* (degrees) at each point, NaN where no admissible orientation
    /// exists within θ_max (all NaN in the other modes), shape (N,).
    #[pyo3(get)]
    tilt: Py<PyArray1<f64>>,
    /// Equilibrium mode: the rotation vector φ (rad) of R R0ᵀ at each point's least-tilt
    /// equilibrium, NaN rows where none, shape (N, 3).
    #[pyo3(get)]
    rotation: Py<PyArray2<f64>>,
    /// Equilibrium mode: ``True`` at the points answered infeasible on the global scan's
    /// word alone, where no proof (the screen, its branch and bound, the regularity test, then
    /// a deeper branch and bound) excludes every orientation within θ_max; every other
    /// infeasible point is proved. All ``False`` in the other modes, shape (N,).
    #[pyo3(get)]
    unproved: Py<PyArray1<bool>>,
    /// R_S = N_S / N.
    #[pyo3(get)]
    ratio: f64,
    /// N_S, the number of feasible points.
    #[pyo3(get)]
    n_feasible: usize,
    /// The arrangement id.
    #[pyo3(get)]
    id: u64,
    /// ``"hybrid"``, ``"platform"`` or ``"equilibrium"``.
    #[pyo3(get)]
    mode: &'static str,
    /// Grid divisions (n_x, n_y, n_z).
    #[pyo3(get)]
    divisions: (u32, u32, u32),
    /// The feasibility algorithm.
    #[pyo3(get)]
    algorithm: String,
    /// The boundary tolerance on s* (N).
    #[pyo3(get)]
    tol: f64,
}

impl PyWorkspace {
    /// The Python object of a workspace of arrangement `id`.
    pub fn new(
        py: Python<'_>,
        ws: cablespace_search::Workspace,
        id: u64,
        mode: Mode,
        grid: &cablespace_model::Grid,
        algorithm: &str,
        tol: f64,
    ) -> Result<PyWorkspace> {
        let n_feasible = ws.n_feasible();
        let ratio = ws.ratio();
        let n_points = ws.points.len();
        // Equilibrium mode: θ* (degrees) and φ per point, NaN where no admissible
        // orientation exists (numpy's convention; files never hold NaN).
        let (tilt, rotation) = if ws.equilibria.is_empty() {
            (vec![f64::NAN; n_points], vec![f64::NAN; 3 * n_points])
        } else {
            let tilt = ws
                .equilibria
                .iter()
                .map(|e| e.map_or(f64::NAN, |e| e.tilt.to_degrees()))
                .collect();
            let rot = ws
                .equilibria
                .iter()
                .flat_map(|e| e.map_or([f64::NAN; 3], |e| [e.phi.x, e.phi.y, e.phi.z]))
                .collect();
            (tilt, rot)
        };
        let unproved = if ws.unproved.is_empty() {
            vec![false; n_points]
        } else {
            ws.unproved
        };
        Ok(PyWorkspace {
            unproved: arrays::vec1(py, unproved)?.unbind(),
            tilt: arrays::vec1(py, tilt)?.unbind(),
            rotation: arrays::mat(py, n_points, 3, rotation)?.unbind(),
            points: arrays::points(py, ws.points)?.unbind(),
            feasible: arrays::vec1(py, ws.feasible)?.unbind(),
            margin: arrays::vec1(py, ws.margin)?.unbind(),
            ratio,
            n_feasible,
            id,
            mode: mode.as_str(),
            divisions: (grid.divisions[0], grid.divisions[1], grid.divisions[2]),
            algorithm: algorithm.to_string(),
            tol,
        })
    }
}

#[pymethods]
impl PyWorkspace {
    fn __len__(&self, py: Python<'_>) -> usize {
        numpy::PyUntypedArrayMethods::len(self.margin.bind(py))
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "Workspace(id={}, mode={:?}, points={}, n_feasible={}, ratio={:.4})",
            self.id,
            self.mode,
            self.__len__(py),
            self.n_feasible,
            self.ratio
        )
    }
}
