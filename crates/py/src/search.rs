//! `Robot.search` and its result.

use crate::arrays;
use crate::error::{Error, Result};
use cablespace_model::{Grid, Mode, Robot};
use cablespace_search::files::{RankingRow, ranking_csv, ranking_rows};
use cablespace_search::{Evaluator, Hooks, Progress, SearchOptions, SearchState, Shard};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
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
    pub threads: Option<usize>,
}

/// Runs the search with the GIL released; the progress hook (on this thread, about every
/// 100 ms) re-acquires it to check for signals (Ctrl-C) and to call `progress`.
pub fn search(
    py: Python<'_>,
    a: SearchArgs,
    progress: Option<Py<PyAny>>,
) -> Result<PySearchResult> {
    let SearchArgs {
        robot,
        mode,
        grid,
        algorithm,
        tol,
        top,
        threads,
    } = a;
    let opts = SearchOptions {
        algorithm: algorithm.clone(),
        top,
        threads,
        // No checkpoint files from Python: the hook below ignores them.
        checkpoint_every: Duration::from_secs(3600),
    };
    let r = Arc::clone(&robot);
    let g = grid.clone();
    let (run, rows) = py.detach(move || -> Result<_> {
        let eval = Evaluator::new(&r, mode, &g, tol);
        let total = r.arrangements().count();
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
            SearchState::new(
                total,
                cablespace_search::search::chunk_len(eval.robot()),
                Shard::default(),
            ),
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
        let rows = ranking_rows(&r, &ranked, g.len());
        Ok((run, rows))
    })?;
    let n = rows.len();
    let col = |f: &dyn Fn(&RankingRow) -> i64| -> Vec<i64> { rows.iter().map(f).collect() };
    Ok(PySearchResult {
        rank: arrays::vec1(py, col(&|r| r.rank as i64))?.unbind(),
        id: arrays::vec1(py, col(&|r| r.id as i64))?.unbind(),
        singles: arrays::strings(py, rows.iter().map(|r| r.singles.join(" ")).collect())?.unbind(),
        exits: arrays::strings(py, rows.iter().map(|r| r.exits.join(" ")).collect())?.unbind(),
        n_feasible: arrays::vec1(py, col(&|r| r.n_feasible as i64))?.unbind(),
        ratio: arrays::vec1(py, rows.iter().map(|r| r.ratio).collect())?.unbind(),
        csv: ranking_csv(&rows),
        n_rows: n,
        n_points: grid.len(),
        n_arrangements: run.state.len(),
        top,
        mode: mode.as_str(),
        divisions: (grid.divisions[0], grid.divisions[1], grid.divisions[2]),
        algorithm,
        wall: run.wall,
        tests: run.tests,
        threads: run.threads,
    })
}

/// The ranking of a search, best first: numpy columns as in the CLI's ``ranking.csv``
/// (``rank, id, singles, exits, n_feasible, ratio``; ``singles`` and ``exits`` are
/// space-separated names, exits in cable order). Ties in N_S are broken by id. Arrays are
/// read-only.
#[pyclass(frozen, module = "cablespace._core", name = "SearchResult")]
pub struct PySearchResult {
    /// 1-based rank.
    #[pyo3(get)]
    rank: Py<PyArray1<i64>>,
    /// Arrangement id.
    #[pyo3(get)]
    id: Py<PyArray1<i64>>,
    /// Single anchors' names, space-separated.
    #[pyo3(get)]
    singles: Py<PyAny>,
    /// Exit name of each cable (cable order), space-separated.
    #[pyo3(get)]
    exits: Py<PyAny>,
    /// N_S, the number of feasible grid points.
    #[pyo3(get)]
    n_feasible: Py<PyArray1<i64>>,
    /// R_S = N_S / n_points.
    #[pyo3(get)]
    ratio: Py<PyArray1<f64>>,
    csv: String,
    n_rows: usize,
    /// Grid points per arrangement.
    #[pyo3(get)]
    n_points: usize,
    /// Arrangements searched.
    #[pyo3(get)]
    n_arrangements: u64,
    /// K of ``top`` (None: the full ranking).
    #[pyo3(get)]
    top: Option<usize>,
    /// ``"hybrid"`` or ``"platform"``.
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
    /// Worker threads used.
    #[pyo3(get)]
    threads: usize,
}

const COLUMNS: [&str; 6] = ["rank", "id", "singles", "exits", "n_feasible", "ratio"];

#[pymethods]
impl PySearchResult {
    /// The column names, as in ``ranking.csv``.
    #[getter]
    fn columns(&self) -> Vec<&'static str> {
        COLUMNS.to_vec()
    }

    /// The columns as a dict of numpy arrays.
    fn to_dict<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("rank", &self.rank)?;
        d.set_item("id", &self.id)?;
        d.set_item("singles", &self.singles)?;
        d.set_item("exits", &self.exits)?;
        d.set_item("n_feasible", &self.n_feasible)?;
        d.set_item("ratio", &self.ratio)?;
        Ok(d)
    }

    /// The ranking as a ``pandas.DataFrame`` (pandas is optional: ``ImportError`` without it).
    fn to_pandas<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        let pd = py.import("pandas").map_err(|e| {
            Error::Py(pyo3::exceptions::PyImportError::new_err(format!(
                "SearchResult.to_pandas needs pandas (pip install pandas): {e}"
            )))
        })?;
        // Copies: a DataFrame of its own, writable.
        let d = PyDict::new(py);
        for (k, v) in self.to_dict(py)?.iter() {
            d.set_item(k, v.call_method0("copy")?)?;
        }
        Ok(pd.getattr("DataFrame")?.call1((d,))?)
    }

    /// The ranking as the CLI's ``ranking.csv`` text.
    fn to_csv(&self) -> String {
        self.csv.clone()
    }

    fn __len__(&self) -> usize {
        self.n_rows
    }

    fn __repr__(&self) -> String {
        format!(
            "SearchResult(rows={}, arrangements={}, points={}, mode={:?}, wall={:.2}s)",
            self.n_rows, self.n_arrangements, self.n_points, self.mode, self.wall
        )
    }
}
