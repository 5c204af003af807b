//! The search over all cable arrangements (docs/model.md §6–7): evaluation of an arrangement on
//! the grid, the parallel ranked search with exact top-K pruning, checkpoints, shards and
//! their merge, and the result files.
#![deny(missing_docs)]

mod batches;
pub mod block;
pub mod cases;
pub mod eval;
pub mod files;
pub mod merge;
pub mod root_lp;
pub mod search;
pub mod settings;
pub mod tilt;
pub mod workspace;

pub use block::{BlockScratch, BlockStats};
pub use eval::{Evaluation, Evaluator};
pub use search::{Hooks, Progress, SearchOptions, SearchRun, SearchState, Shard, ranking, run};
pub use workspace::{Workspace, workspace};
