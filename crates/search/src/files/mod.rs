//! The search's files, one module per job:
//!
//! - [`rundir`]: the run key (what identifies a search) and the guard of a results
//!   directory (`--resume`, another search's results, files of unknown origin);
//! - [`checkpoint`]: the binary checkpoint that `--resume` continues;
//! - [`results`]: `ranking.csv`, `best_workspace.csv` and `summary.json` (typed as
//!   [`Summary`]);
//! - [`shards`]: the merge of shard directories (its in-memory core is [`crate::merge`]).
//!
//! Every file is written atomically (temporary file + rename). `ranking.csv` and
//! `best_workspace.csv` depend only on the inputs; timings live in `summary.json`.

pub mod checkpoint;
pub mod results;
pub mod rundir;
pub mod shards;
pub mod summary;

pub use checkpoint::{read_checkpoint, write_checkpoint};
pub use results::{
    RankingRow, ResultsContext, best_workspace, histogram, ranking_csv, ranking_rows,
    write_ranking, write_results,
};
pub use rundir::{RunKey, prepare_dir};
pub use shards::merge;
pub use summary::Summary;

use std::path::PathBuf;

/// File names inside a results directory.
pub const RANKING: &str = "ranking.csv";
/// See [`RANKING`].
pub const SUMMARY: &str = "summary.json";
/// See [`RANKING`].
pub const BEST_WORKSPACE: &str = "best_workspace.csv";
/// See [`RANKING`].
pub const CHECKPOINT: &str = "checkpoint.bin";

/// The header of `ranking.csv`.
pub const RANKING_HEADER: &str = "rank,id,singles,exits,n_feasible,ratio";

/// Errors about results directories (bad input: exit code 2 in the CLI).
#[derive(Debug, thiserror::Error)]
pub enum FilesError {
    /// The directory cannot be used.
    #[error("{}: {reason}", path.display())]
    Dir {
        /// The directory.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// Writing failed.
    #[error(transparent)]
    Output(#[from] cablespace_output::OutputError),
    /// The engine failed while writing results (a solver without a verdict).
    #[error("{0}")]
    Engine(String),
    /// A file is corrupt or not ours.
    #[error("{}: {reason}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}
