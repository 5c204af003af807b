//! `Robot.search` and its pieces: a [`PySearchPlan`] (the checked inputs of one search, what
//! its run hash covers), a [`PyShardResult`] (one shard's ranking, as `--shard I/N` gives),
//! and their merge into a [`PySearchResult`] by the core's merge
//! (`cablespace_search::merge`, the one `cablespace merge` uses).
//!
//! `Robot.search` is `plan.merge([plan.run_shard(0, 1)])`; `cablespace.distributed` runs
//! the shards of the same plan on a cluster and merges them the same way, so both give the
//! same result element for element.

use crate::arrays;
use crate::error::{Error, Result};
use crate::robot::{PyRobot, PyWorkspace};
use cablespace_model::Symmetry;
use cablespace_model::{Grid, Mode, Robot};
use cablespace_output::csv::fmt_f64;
use cablespace_search::files::{RankingRow, RunKey, best_workspace, ranking_csv};
use cablespace_search::merge::{MergeError, Totals, check_split, merge_rows};
use cablespace_search::search::chunk_len;
use cablespace_search::settings::{Requested, RunSettings};
use cablespace_search::{Evaluator, Hooks, Progress, SearchOptions, SearchState, Shard};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};
use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// Checked search inputs.
pub struct SearchArgs {
    pub robot: Arc<Robot>,
    pub mode: Mode,
    pub grid: Grid,
    pub algorithm: String,
    pub tol: f64,
    pub top: Option<usize>,
    /// Evaluate one arrangement per orbit of the robot's symmetry group.
    pub symmetry: bool,
}

impl SearchArgs {
    /// The inputs of a search of `robot` with the checked settings `s` (threads and shard
    /// are not part of a plan).
    pub fn new(robot: Arc<Robot>, s: RunSettings) -> SearchArgs {
        SearchArgs {
            robot,
            mode: s.mode,
            grid: s.grid,
            algorithm: s.algorithm,
            tol: s.tol,
            top: s.top,
            symmetry: true,
        }
    }

    /// The same inputs with the symmetry reduction on or off.
    pub fn with_symmetry(mut self, on: bool) -> SearchArgs {
        self.symmetry = on;
        self
    }
}

/// The checked inputs of one search: the robot (its single candidates applied), mode, grid,
/// algorithm, tolerance and ``top``; ``run`` is their SHA-256 (the CLI's run hash, which
/// guards ``cablespace merge``). ``run_shard(i, n)`` searches shard ``i/n`` as ``cablespace
/// search --shard i/n`` does and ``merge`` joins all ``n`` into a ``SearchResult``. Pickled
/// as its TOML text and settings (a task of ``cablespace.distributed`` carries it).
#[pyclass(frozen, module = "cablespace._core", name = "SearchPlan")]
pub struct PySearchPlan {
    robot: Arc<Robot>,
    eval: Arc<Evaluator>,
    algorithm: String,
    top: Option<usize>,
    hash: String,
    total: u64,
    chunk: u64,
    /// The group whose orbits are evaluated once each (`None`: reduction off or order 1).
    symmetry: Option<Arc<Symmetry>>,
}

impl PySearchPlan {
    pub fn new(a: SearchArgs) -> PySearchPlan {
        let eval = Evaluator::new(&a.robot, a.mode, &a.grid, a.tol);
        let symmetry = a
            .symmetry
            .then(|| Arc::new(Symmetry::detect(&a.robot, a.mode, &a.grid)))
            .filter(|s| s.order() > 1);
        let hash = RunKey::new(&eval, &a.algorithm, a.top)
            .with_symmetry(symmetry.as_ref().map_or(1, |s| s.order()))
            .hash();
        PySearchPlan {
            symmetry,
            total: a.robot.arrangements().count(),
            chunk: chunk_len(&a.robot),
            eval: Arc::new(eval),
            robot: a.robot,
            algorithm: a.algorithm,
            top: a.top,
            hash,
        }
    }

    fn model(&self) -> &Robot {
        &self.robot
    }

    /// Runs shard `shard` with the GIL released; the progress hook (on this thread, about
    /// every 100 ms) re-acquires it to check for signals (Ctrl-C) and to call `progress`.
    pub fn search_shard(
        &self,
        py: Python<'_>,
        shard: Shard,
        threads: Option<usize>,
        progress: Option<Py<PyAny>>,
    ) -> Result<PyShardResult> {
        let opts = SearchOptions {
            algorithm: self.algorithm.clone(),
            top: self.top,
            threads,
            // No checkpoint files from Python: the hook below ignores them.
            checkpoint_every: Duration::from_secs(3600),
            stop_after_chunks: None,
        };
        let eval = Arc::clone(&self.eval);
        let (total, chunk, top) = (self.total, self.chunk, self.top);
        let symmetry = self.symmetry.clone();
        let (ids, counts, tilts, totals) = py.detach(move || -> Result<_> {
            let cancel = AtomicBool::new(false);
            let mut raised: Option<PyErr> = None;
            let mut on_progress = |p: Progress| -> bool {
                if raised.is_some() {
                    return false;
                }
                Python::attach(|py| {
                    let res = py.check_signals().and_then(|()| match &progress {
                        Some(cb) => cb.call1(py, (p.done, p.total)).map(drop),
                        None => Ok(()),
                    });
                    match res {
                        Ok(()) => true,
                        Err(e) => {
                            raised = Some(e);
                            false
                        }
                    }
                })
            };
            let mut on_checkpoint = |_: &SearchState| {};
            let run = cablespace_search::run(
                &eval,
                &opts,
                SearchState::new(total, chunk, shard).with_symmetry(symmetry),
                Hooks {
                    cancel: &cancel,
                    progress: &mut on_progress,
                    checkpoint: &mut on_checkpoint,
                },
            )?;
            if let Some(e) = raised {
                return Err(Error::Py(e));
            }
            if run.cancelled {
                return Err(Error::Runtime("the search was cancelled".into()));
            }
            let ranked = cablespace_search::ranking(&run.state, top);
            let totals = Totals::of(&run);
            // Equilibrium mode: the mean θ* of each row (NaN without a feasible point).
            let tilts = if eval.mode() == Mode::Equilibrium {
                ranked
                    .iter()
                    .map(|&(id, _)| run.state.mean_tilt_deg(id).unwrap_or(f64::NAN))
                    .collect()
            } else {
                Vec::new()
            };
            drop(run);
            let (ids, counts) = ranked.into_iter().unzip();
            Ok((ids, counts, tilts, totals))
        })?;
        Ok(PyShardResult {
            run: self.hash.clone(),
            shard,
            ids,
            counts,
            tilts,
            totals,
        })
    }

    /// Merges the parts (all shards of this plan) into a search result.
    pub fn merge_parts(
        &self,
        py: Python<'_>,
        parts: &[&PyShardResult],
        wall: Option<f64>,
    ) -> Result<PySearchResult> {
        for (k, p) in parts.iter().enumerate() {
            if p.run != self.hash {
                return Err(Error::value(format!(
                    "part {k} (shard {}) is a shard of another search (run hash {}…, this \
                     plan's {}…)",
                    p.shard,
                    &p.run[..12.min(p.run.len())],
                    &self.hash[..12]
                )));
            }
        }
        let ids: Vec<(&str, Shard)> = parts.iter().map(|p| (p.run.as_str(), p.shard)).collect();
        check_split(&ids).map_err(|e: MergeError| Error::value(format!("merge: {e}")))?;
        let mut totals = Totals::default();
        for p in parts {
            totals += p.totals;
        }
        let eval = Arc::clone(&self.eval);
        let algorithm = self.algorithm.clone();
        let top = self.top;
        let n_rows: usize = parts.iter().map(|p| p.ids.len()).sum();
        let tilted = self.eval.mode() == Mode::Equilibrium;
        let parts_rows: Vec<(&[u64], &[u32], &[f64])> = parts
            .iter()
            .map(|p| (p.ids.as_slice(), p.counts.as_slice(), p.tilts.as_slice()))
            .collect();
        let cols = py.detach(move || -> Result<Columns> {
            // (id, N_S, mean tilt or NaN)
            let mut rows: Vec<(u64, u32, f64)> = Vec::with_capacity(n_rows);
            for (ids, counts, tilts) in parts_rows {
                if tilted && tilts.len() != ids.len() {
                    return Err(Error::value("merge: a shard result without its mean tilts"));
                }
                rows.extend(
                    (0..ids.len())
                        .map(|k| (ids[k], counts[k], tilts.get(k).map_or(f64::NAN, |&t| t))),
                );
            }
            let rows = merge_rows(rows, |r| (r.1, r.0), top);
            Columns::new(&eval, &algorithm, rows, tilted)
        })?;
        let grid = self.eval.grid();
        let best = match cols.best {
            Some(ref ws) => Some(Py::new(
                py,
                PyWorkspace::new(
                    py,
                    ws.clone(),
                    cols.id.first().map_or(0, |&i| i as u64),
                    self.eval.mode(),
                    grid,
                    &self.algorithm,
                    self.eval.tol(),
                )?,
            )?),
            None => None,
        };
        let robot = self.model();
        let points = grid.len();
        let n = cols.id.len();
        let (n_sc, n_c) = (cols.n_singles, robot.cable_count());
        Ok(PySearchResult {
            rank: arrays::vec1(py, (1..=n as i64).collect())?.unbind(),
            ratio: arrays::vec1(
                py,
                cols.n_feasible
                    .iter()
                    .map(|&c| c as f64 / points as f64)
                    .collect(),
            )?
            .unbind(),
            id: arrays::vec1(py, cols.id)?.unbind(),
            n_feasible: arrays::vec1(py, cols.n_feasible)?.unbind(),
            singles: arrays::mat(py, n, n_sc, cols.singles)?.unbind(),
            exits: arrays::mat(py, n, n_c, cols.exits)?.unbind(),
            extra: match cols.mean_tilt {
                Some(t) => vec![("mean_tilt_deg".to_string(), arrays::vec1(py, t)?.unbind())],
                None => Vec::new(),
            },
            anchor_names: robot.anchors.iter().map(|a| a.name.clone()).collect(),
            exit_names: robot.exits.iter().map(|e| e.name.clone()).collect(),
            cable_names: robot.cable_names(),
            best,
            n_points: points,
            n_arrangements: totals.arrangements,
            n_shards: parts.len(),
            top,
            mode: self.eval.mode().as_str(),
            divisions: (grid.divisions[0], grid.divisions[1], grid.divisions[2]),
            algorithm: self.algorithm.clone(),
            wall: wall.unwrap_or(totals.wall),
            tests: totals.tests,
            threads: totals.threads,
        })
    }
}

/// The columns of a merged ranking, built without the GIL.
struct Columns {
    id: Vec<i64>,
    n_feasible: Vec<i64>,
    n_singles: usize,
    /// Anchor index of each single cable, row-major (rows × n_singles).
    singles: Vec<i16>,
    /// Exit index of each cable, row-major (rows × n_c).
    exits: Vec<i16>,
    /// Equilibrium mode: the mean θ* (degrees) of each row, NaN without a feasible point.
    mean_tilt: Option<Vec<f64>>,
    best: Option<cablespace_search::Workspace>,
}

impl Columns {
    fn new(
        eval: &Evaluator,
        algorithm: &str,
        rows: Vec<(u64, u32, f64)>,
        tilted: bool,
    ) -> Result<Columns> {
        let robot = eval.robot();
        let n_loop = 2 * robot.loops.len();
        let n_c = robot.cable_count();
        let n_sc = n_c - n_loop;
        let index = |k: usize| -> Result<i16> {
            i16::try_from(k).map_err(|_| Error::value("more than 32767 anchors or exits"))
        };
        let mut c = Columns {
            id: Vec::with_capacity(rows.len()),
            n_feasible: Vec::with_capacity(rows.len()),
            n_singles: n_sc,
            singles: Vec::with_capacity(rows.len() * n_sc),
            exits: Vec::with_capacity(rows.len() * n_c),
            mean_tilt: tilted.then(|| rows.iter().map(|r| r.2).collect()),
            best: None,
        };
        for &(id, n, _) in &rows {
            let arr = robot.arrangement(id).map_err(Error::Value)?;
            c.id.push(id as i64);
            c.n_feasible.push(n as i64);
            for &a in &arr.anchors[n_loop..] {
                c.singles.push(index(a)?);
            }
            for &e in &arr.exits {
                c.exits.push(index(e)?);
            }
        }
        if let Some(&(id, _, _)) = rows.first() {
            c.best = Some(
                best_workspace(eval, algorithm, id).map_err(|e| Error::Runtime(e.to_string()))?,
            );
        }
        Ok(c)
    }
}

#[pymethods]
impl PySearchPlan {
    /// A plan from its pickled form (see ``__reduce__``).
    #[staticmethod]
    fn _restore(
        config: &str,
        mode: &str,
        divisions: (u32, u32, u32),
        algorithm: &str,
        tol: f64,
        top: Option<i64>,
        symmetry: bool,
    ) -> Result<PySearchPlan> {
        let robot = Arc::new(Robot::from_toml(config)?);
        let s = crate::convert::settings(
            &robot,
            Requested {
                mode: crate::convert::mode(Some(mode))?,
                divisions: Some([divisions.0, divisions.1, divisions.2]),
                algorithm: Some(algorithm.to_string()),
                tol: Some(tol),
                top: crate::convert::positive("top", top)?,
                ..Requested::default()
            },
        )?;
        Ok(PySearchPlan::new(
            SearchArgs::new(robot, s).with_symmetry(symmetry),
        ))
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> Result<Bound<'py, PyTuple>> {
        let py = slf.py();
        let p = slf.get();
        let d = p.eval.grid().divisions;
        let args = (
            p.model().toml.clone(),
            p.eval.mode().as_str(),
            (d[0], d[1], d[2]),
            p.algorithm.clone(),
            p.eval.tol(),
            p.top,
            p.symmetry.is_some(),
        );
        Ok(PyTuple::new(
            py,
            [
                slf.get_type().getattr("_restore")?,
                args.into_pyobject(py)?.into_any(),
            ],
        )?)
    }

    /// The run hash (SHA-256 of the config text, mode, grid, algorithm, tolerance, top), as
    /// in the CLI's ``summary.json``.
    #[getter]
    fn run(&self) -> String {
        self.hash.clone()
    }

    /// The robot searched (its single candidates applied).
    #[getter]
    fn robot(&self) -> PyRobot {
        PyRobot {
            robot: Arc::clone(&self.robot),
        }
    }

    /// Number of arrangements of the search.
    #[getter]
    fn n_arrangements(&self) -> u64 {
        self.total
    }

    /// Number of work units (chunks of consecutive ids): more shards than this leaves some
    /// empty.
    #[getter]
    fn n_chunks(&self) -> u64 {
        self.total.div_ceil(self.chunk)
    }

    /// Arrangements per chunk.
    #[getter]
    fn chunk(&self) -> u64 {
        self.chunk
    }

    /// Number of arrangements in shard ``index/count``.
    fn shard_size(&self, index: u32, count: u32) -> Result<u64> {
        let shard = shard(index, count)?;
        Ok(shard
            .chunks(self.total, self.chunk)
            .iter()
            .map(|&c| {
                cablespace_search::search::chunk_ids(c, self.total, self.chunk).count() as u64
            })
            .sum())
    }

    /// K of ``top`` (None: the full ranking).
    #[getter]
    fn top(&self) -> Option<usize> {
        self.top
    }

    /// The mode.
    #[getter]
    fn mode(&self) -> &'static str {
        self.eval.mode().as_str()
    }

    /// Grid divisions (n_x, n_y, n_z).
    #[getter]
    fn divisions(&self) -> (u32, u32, u32) {
        let d = self.eval.grid().divisions;
        (d[0], d[1], d[2])
    }

    /// The feasibility algorithm.
    #[getter]
    fn algorithm(&self) -> String {
        self.algorithm.clone()
    }

    /// The boundary tolerance (N).
    #[getter]
    fn tol(&self) -> f64 {
        self.eval.tol()
    }

    /// Order of the symmetry group whose orbits are evaluated once each (1: none, or
    /// ``symmetry=False``).
    #[getter]
    fn symmetry(&self) -> usize {
        self.symmetry.as_ref().map_or(1, |s| s.order())
    }

    /// Searches shard ``index/count`` (the chunks ``c`` with ``c mod count = index``, as
    /// ``cablespace search --shard index/count``), keeping its top K with ``top``. Runs with
    /// the GIL released on ``threads`` threads (default all cores); ``progress(done,
    /// total)`` is called about every 100 ms; Ctrl-C stops it.
    #[pyo3(signature = (index, count, *, threads = None, progress = None))]
    fn run_shard(
        &self,
        py: Python<'_>,
        index: u32,
        count: u32,
        threads: Option<i64>,
        progress: Option<Bound<'_, PyAny>>,
    ) -> Result<PyShardResult> {
        let shard = shard(index, count)?;
        let threads = crate::convert::threads(threads)?;
        check_progress(progress.as_ref())?;
        self.search_shard(py, shard, threads, progress.map(Bound::unbind))
    }

    /// Merges the results of all shards ``0/n … n−1/n`` of this plan (any order) into the
    /// ``SearchResult`` one run gives, as ``cablespace merge`` does: the union of their
    /// rankings, best first, the first K with ``top``. ``wall``: the result's wall time
    /// (default the sum over the shards). Raises ``ValueError`` for a missing, repeated or
    /// foreign shard.
    #[pyo3(signature = (parts, *, wall = None))]
    fn merge(
        &self,
        py: Python<'_>,
        parts: Vec<PyRef<'_, PyShardResult>>,
        wall: Option<f64>,
    ) -> Result<PySearchResult> {
        let refs: Vec<&PyShardResult> = parts.iter().map(|p| &**p).collect();
        self.merge_parts(py, &refs, wall)
    }

    fn __repr__(&self) -> String {
        format!(
            "SearchPlan(robot={:?}, arrangements={}, points={}, mode={:?}, algorithm={:?}, top={:?}, run={}…)",
            self.model().name,
            self.total,
            self.eval.grid().len(),
            self.eval.mode().as_str(),
            self.algorithm,
            self.top,
            &self.hash[..12]
        )
    }
}

fn shard(index: u32, count: u32) -> Result<Shard> {
    cablespace_search::settings::check_shard(Shard { index, count }).map_err(Error::value)
}

/// `progress` must be callable.
pub fn check_progress(progress: Option<&Bound<'_, PyAny>>) -> Result<()> {
    match progress {
        Some(p) if !p.is_callable() => Err(Error::Py(pyo3::exceptions::PyTypeError::new_err(
            "progress: expected a callable(done, total)",
        ))),
        _ => Ok(()),
    }
}

/// The ranking of one shard of a search (``SearchPlan.run_shard``): ``(id, N_S)`` rows,
/// best first (its top K with ``top``), and its counters. Picklable (numpy arrays), so a
/// cluster's workers can send it back.
#[pyclass(frozen, module = "cablespace._core", name = "ShardResult")]
pub struct PyShardResult {
    run: String,
    shard: Shard,
    ids: Vec<u64>,
    counts: Vec<u32>,
    /// Equilibrium mode: the mean θ* of each row (NaN without a feasible point); else empty.
    tilts: Vec<f64>,
    totals: Totals,
}

/// (arrangements, evaluated, pruned, tests, wall, threads).
type TotalsTuple = (u64, u64, u64, u64, f64, usize);

#[pymethods]
impl PyShardResult {
    /// A shard result from its pickled form (see ``__reduce__``).
    #[staticmethod]
    fn _restore(
        run: String,
        index: u32,
        count: u32,
        ids: &Bound<'_, PyArray1<u64>>,
        counts: &Bound<'_, PyArray1<u32>>,
        tilts: &Bound<'_, PyArray1<f64>>,
        totals: TotalsTuple,
    ) -> Result<PyShardResult> {
        let ids = ids
            .readonly()
            .as_slice()
            .map_err(|e| Error::value(e.to_string()))?
            .to_vec();
        let counts = counts
            .readonly()
            .as_slice()
            .map_err(|e| Error::value(e.to_string()))?
            .to_vec();
        let tilts = tilts
            .readonly()
            .as_slice()
            .map_err(|e| Error::value(e.to_string()))?
            .to_vec();
        if ids.len() != counts.len() || !(tilts.is_empty() || tilts.len() == ids.len()) {
            return Err(Error::value(
                "ShardResult: ids, counts and tilts differ in length",
            ));
        }
        let (arrangements, evaluated, pruned, tests, wall, threads) = totals;
        Ok(PyShardResult {
            run,
            shard: shard(index, count)?,
            ids,
            counts,
            tilts,
            totals: Totals {
                arrangements,
                evaluated,
                pruned,
                tests,
                wall,
                threads,
            },
        })
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> Result<Bound<'py, PyTuple>> {
        let py = slf.py();
        let p = slf.get();
        let t = p.totals;
        let totals: TotalsTuple = (
            t.arrangements,
            t.evaluated,
            t.pruned,
            t.tests,
            t.wall,
            t.threads,
        );
        let args = (
            p.run.clone(),
            p.shard.index,
            p.shard.count,
            PyArray1::from_slice(py, &p.ids),
            PyArray1::from_slice(py, &p.counts),
            PyArray1::from_slice(py, &p.tilts),
            totals,
        );
        Ok(PyTuple::new(
            py,
            [
                slf.get_type().getattr("_restore")?,
                args.into_pyobject(py)?.into_any(),
            ],
        )?)
    }

    /// The run hash of the plan it belongs to.
    #[getter]
    fn run(&self) -> String {
        self.run.clone()
    }

    /// The shard, ``"I/N"``.
    #[getter]
    fn shard(&self) -> String {
        self.shard.to_string()
    }

    /// Arrangement ids of the rows, best first.
    #[getter]
    fn id<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray1<i64>>> {
        arrays::vec1(py, self.ids.iter().map(|&i| i as i64).collect())
    }

    /// N_S of the rows.
    #[getter]
    fn n_feasible<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray1<i64>>> {
        arrays::vec1(py, self.counts.iter().map(|&c| c as i64).collect())
    }

    /// Equilibrium mode: the mean θ* (degrees) of each row, NaN without a feasible point;
    /// None in the other modes (and for an empty shard).
    #[getter]
    fn mean_tilt_deg<'py>(&self, py: Python<'py>) -> Result<Option<Bound<'py, PyArray1<f64>>>> {
        if self.tilts.is_empty() {
            return Ok(None);
        }
        Ok(Some(arrays::vec1(py, self.tilts.clone())?))
    }

    /// Arrangements in the shard.
    #[getter]
    fn n_arrangements(&self) -> u64 {
        self.totals.arrangements
    }

    /// Arrangements pruned by ``top``.
    #[getter]
    fn n_pruned(&self) -> u64 {
        self.totals.pruned
    }

    /// Feasibility tests made.
    #[getter]
    fn tests(&self) -> u64 {
        self.totals.tests
    }

    /// Wall time of the shard's search (s).
    #[getter]
    fn wall(&self) -> f64 {
        self.totals.wall
    }

    /// Worker threads of the shard's search.
    #[getter]
    fn threads(&self) -> usize {
        self.totals.threads
    }

    fn __len__(&self) -> usize {
        self.ids.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "ShardResult(shard={}, rows={}, arrangements={}, wall={:.2}s)",
            self.shard,
            self.ids.len(),
            self.totals.arrangements,
            self.totals.wall
        )
    }
}

/// The ranking of a search, best first: numpy columns as in the CLI's ``ranking.csv``
/// (``rank, id, singles, exits, n_feasible, ratio``). ``singles`` (rows × n_SC) holds the
/// single anchors of each row as indices into ``anchor_names``, ``exits`` (rows × n_c) the
/// exit of each cable (cable order) as indices into ``exit_names``; ``to_pandas``,
/// ``to_csv`` and ``names`` give them as names. Ties in N_S are broken by id. Arrays are
/// read-only.
#[pyclass(frozen, module = "cablespace._core", name = "SearchResult")]
pub struct PySearchResult {
    /// 1-based rank.
    #[pyo3(get)]
    rank: Py<PyArray1<i64>>,
    /// Arrangement id.
    #[pyo3(get)]
    id: Py<PyArray1<i64>>,
    /// Single anchors of each row: indices into ``anchor_names``, shape (rows, n_SC).
    #[pyo3(get)]
    singles: Py<PyArray2<i16>>,
    /// Exit of each cable (cable order): indices into ``exit_names``, shape (rows, n_c).
    #[pyo3(get)]
    exits: Py<PyArray2<i16>>,
    /// N_S, the number of feasible grid points.
    #[pyo3(get)]
    n_feasible: Py<PyArray1<i64>>,
    /// R_S = N_S / n_points.
    #[pyo3(get)]
    ratio: Py<PyArray1<f64>>,
    /// Further float columns after ``ratio`` (name, values), in column order: where a mode
    /// adds a ranking column (such as a mean tilt), it goes here and into every export.
    extra: Vec<(String, Py<PyArray1<f64>>)>,
    /// The robot's anchor names (what ``singles`` indexes).
    #[pyo3(get)]
    anchor_names: Vec<String>,
    /// The robot's exit names (what ``exits`` indexes).
    #[pyo3(get)]
    exit_names: Vec<String>,
    /// Cable names, the column order of ``exits``.
    #[pyo3(get)]
    cable_names: Vec<String>,
    /// The workspace of the best arrangement (the CLI's ``best_workspace.csv``), None when
    /// nothing is ranked.
    #[pyo3(get)]
    best: Option<Py<PyWorkspace>>,
    /// Grid points per arrangement.
    #[pyo3(get)]
    n_points: usize,
    /// Arrangements searched.
    #[pyo3(get)]
    n_arrangements: u64,
    /// Shards merged (1 for ``Robot.search``).
    #[pyo3(get)]
    n_shards: usize,
    /// K of ``top`` (None: the full ranking).
    #[pyo3(get)]
    top: Option<usize>,
    /// The mode.
    #[pyo3(get)]
    mode: &'static str,
    /// Grid divisions (n_x, n_y, n_z).
    #[pyo3(get)]
    divisions: (u32, u32, u32),
    /// The feasibility algorithm.
    #[pyo3(get)]
    algorithm: String,
    /// Wall time of the search (s).
    #[pyo3(get)]
    wall: f64,
    /// Feasibility tests run (pruning saves the others).
    #[pyo3(get)]
    tests: u64,
    /// Worker threads of a shard's search.
    #[pyo3(get)]
    threads: usize,
}

impl PySearchResult {
    fn n_rows(&self, py: Python<'_>) -> usize {
        self.id.bind(py).len()
    }

    /// Space-separated names of each row of `col` (rows × k indices into `names`), as a list
    /// sharing one `str` per distinct value.
    fn joined<'py>(
        py: Python<'py>,
        col: &Py<PyArray2<i16>>,
        names: &[String],
    ) -> Result<Bound<'py, PyList>> {
        let a = col.bind(py).readonly();
        let a = a.as_array();
        let mut cache: HashMap<Vec<i16>, Bound<'py, PyString>> = HashMap::new();
        let mut out = Vec::with_capacity(a.nrows());
        for row in a.rows() {
            let key: Vec<i16> = row.to_vec();
            let s = match cache.get(&key) {
                Some(s) => s.clone(),
                None => {
                    let text = key
                        .iter()
                        .map(|&k| names[k as usize].as_str())
                        .collect::<Vec<_>>()
                        .join(" ");
                    let s = PyString::new(py, &text);
                    cache.insert(key, s.clone());
                    s
                }
            };
            out.push(s);
        }
        Ok(PyList::new(py, out)?)
    }
}

const COLUMNS: [&str; 6] = ["rank", "id", "singles", "exits", "n_feasible", "ratio"];

#[pymethods]
impl PySearchResult {
    /// Equilibrium mode: the mean θ* (degrees) over each row's feasible points, NaN where
    /// it has none (``ranking.csv``'s ``mean_tilt_deg``, empty there); None in the other modes.
    #[getter]
    fn mean_tilt_deg<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.extra
            .iter()
            .find(|(k, _)| k == "mean_tilt_deg")
            .map(|(_, v)| v.bind(py).clone())
    }

    /// The column names, as in ``ranking.csv``.
    #[getter]
    fn columns(&self) -> Vec<String> {
        COLUMNS
            .iter()
            .map(|s| s.to_string())
            .chain(self.extra.iter().map(|(k, _)| k.clone()))
            .collect()
    }

    /// The columns as a dict of numpy arrays (``singles`` and ``exits`` as index arrays).
    fn to_dict<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("rank", &self.rank)?;
        d.set_item("id", &self.id)?;
        d.set_item("singles", &self.singles)?;
        d.set_item("exits", &self.exits)?;
        d.set_item("n_feasible", &self.n_feasible)?;
        d.set_item("ratio", &self.ratio)?;
        for (k, v) in &self.extra {
            d.set_item(k, v)?;
        }
        Ok(d)
    }

    /// ``singles`` or ``exits`` of every row as space-separated names (a list of str, the
    /// ``ranking.csv`` field).
    fn names<'py>(&self, py: Python<'py>, column: &str) -> Result<Bound<'py, PyList>> {
        match column {
            "singles" => Self::joined(py, &self.singles, &self.anchor_names),
            "exits" => Self::joined(py, &self.exits, &self.exit_names),
            other => Err(Error::value(format!(
                "names: expected \"singles\" or \"exits\", got {other:?}"
            ))),
        }
    }

    /// The ranking as a ``pandas.DataFrame`` with the columns of ``ranking.csv``
    /// (``singles`` and ``exits`` as space-separated names). pandas is optional:
    /// ``ImportError`` without it.
    fn to_pandas<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        let pd = py.import("pandas").map_err(|e| {
            Error::Py(pyo3::exceptions::PyImportError::new_err(format!(
                "SearchResult.to_pandas needs pandas (pip install pandas): {e}"
            )))
        })?;
        // Copies: a DataFrame of its own, writable.
        let d = PyDict::new(py);
        let copy = |a: &Bound<'py, PyAny>| a.call_method0("copy");
        d.set_item("rank", copy(self.rank.bind(py).as_any())?)?;
        d.set_item("id", copy(self.id.bind(py).as_any())?)?;
        d.set_item("singles", self.names(py, "singles")?)?;
        d.set_item("exits", self.names(py, "exits")?)?;
        d.set_item("n_feasible", copy(self.n_feasible.bind(py).as_any())?)?;
        d.set_item("ratio", copy(self.ratio.bind(py).as_any())?)?;
        for (k, v) in &self.extra {
            d.set_item(k, copy(v.bind(py).as_any())?)?;
        }
        Ok(pd.getattr("DataFrame")?.call1((d,))?)
    }

    /// The ranking as the CLI's ``ranking.csv`` text.
    fn to_csv(&self, py: Python<'_>) -> Result<String> {
        let robot_names = (&self.anchor_names, &self.exit_names);
        let id = self.id.bind(py).readonly();
        let nf = self.n_feasible.bind(py).readonly();
        let ratio = self.ratio.bind(py).readonly();
        let singles = self.singles.bind(py).readonly();
        let exits = self.exits.bind(py).readonly();
        let (id, nf, ratio) = (id.as_array(), nf.as_array(), ratio.as_array());
        let (singles, exits) = (singles.as_array(), exits.as_array());
        let extra_ro: Vec<_> = self
            .extra
            .iter()
            .map(|(_, v)| v.bind(py).readonly())
            .collect();
        let extra: Vec<_> = extra_ro.iter().map(|v| v.as_array()).collect();
        let names = |row: numpy::ndarray::ArrayView1<'_, i16>, names: &[String]| -> Vec<String> {
            row.iter().map(|&k| names[k as usize].clone()).collect()
        };
        let mut out = String::with_capacity(id.len() * 64 + 64);
        const BATCH: usize = 4096;
        let mut start = 0usize;
        loop {
            let end = (start + BATCH).min(id.len());
            let batch: Vec<RankingRow> = (start..end)
                .map(|i| RankingRow {
                    rank: i as u64 + 1,
                    id: id[i] as u64,
                    singles: names(singles.row(i), robot_names.0),
                    exits: names(exits.row(i), robot_names.1),
                    n_feasible: nf[i] as u32,
                    ratio: ratio[i],
                })
                .collect();
            let text = ranking_csv(&batch);
            // Each batch's text starts with the header: keep the first one only.
            let (header, body) = text.split_once('\n').unwrap_or((&text, ""));
            if start == 0 {
                out.push_str(header);
                for (k, _) in &self.extra {
                    out.push(',');
                    out.push_str(k);
                }
                out.push('\n');
            }
            if extra.is_empty() {
                out.push_str(body);
            } else {
                // Further columns after `ratio`, as the CLI writes them (empty for NaN).
                for (line, i) in body.lines().zip(start..end) {
                    out.push_str(line);
                    for col in &extra {
                        out.push(',');
                        if let Ok(v) = fmt_f64(col[i]) {
                            out.push_str(&v);
                        }
                    }
                    out.push('\n');
                }
            }
            start = end;
            if start >= id.len() {
                break;
            }
        }
        Ok(out)
    }

    fn __len__(&self, py: Python<'_>) -> usize {
        self.n_rows(py)
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "SearchResult(rows={}, arrangements={}, points={}, mode={:?}, shards={}, wall={:.2}s)",
            self.n_rows(py),
            self.n_arrangements,
            self.n_points,
            self.mode,
            self.n_shards,
            self.wall
        )
    }
}

/// `Robot.search`: one shard (`0/1`), merged.
pub fn search(
    py: Python<'_>,
    a: SearchArgs,
    threads: Option<usize>,
    progress: Option<Py<PyAny>>,
) -> Result<PySearchResult> {
    let plan = PySearchPlan::new(a);
    let part = plan.search_shard(py, Shard::default(), threads, progress)?;
    plan.merge_parts(py, &[&part], None)
}
