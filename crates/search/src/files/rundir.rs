//! What identifies a search ([`RunKey`], whose hash guards `--resume` and `merge`) and the
//! guard of a results directory ([`prepare_dir`]).

use super::checkpoint::read_checkpoint;
use super::summary::RunInfo;
use super::{BEST_WORKSPACE, CHECKPOINT, FilesError, RANKING, SUMMARY};
use crate::eval::Evaluator;
use crate::search::{SearchState, Shard};
use cablespace_model::Mode;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::Path;

/// What identifies a search: everything that changes its results. Its hash guards resume
/// and merge.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct RunKey {
    /// The resolved config, as TOML (after `--set`).
    pub config: String,
    /// Mode.
    pub mode: Mode,
    /// Grid min, max, divisions.
    pub grid: ([f64; 3], [f64; 3], [u32; 3]),
    /// Algorithm name.
    pub algorithm: String,
    /// Boundary tolerance (a fraction of t_max).
    pub tol: f64,
    /// `--top`.
    pub top: Option<usize>,
    /// Arrangements per work unit (shards and checkpoints are made of them).
    pub chunk: u64,
    /// Order of the symmetry group whose orbits are evaluated once each; left out of the
    /// key (and so of its hash) when 1, as before symmetry existed. Shards of a reduced and
    /// an unreduced search do not merge: they split the arrangements differently.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub symmetry: usize,
}

fn one() -> usize {
    1
}

fn is_one(n: &usize) -> bool {
    *n == 1
}

impl RunKey {
    /// The key of a search with `eval`.
    pub fn new(eval: &Evaluator, algorithm: &str, top: Option<usize>) -> RunKey {
        let g = eval.grid();
        RunKey {
            config: eval.robot().toml.clone(),
            mode: eval.mode(),
            grid: (g.min.into(), g.max.into(), g.divisions),
            algorithm: algorithm.to_string(),
            tol: eval.tol(),
            top,
            chunk: crate::search::chunk_len(eval.robot()),
            symmetry: 1,
        }
    }

    /// The key of a search that evaluates the orbits of a group of order `order` once each.
    pub fn with_symmetry(mut self, order: usize) -> RunKey {
        self.symmetry = order.max(1);
        self
    }

    /// SHA-256 of the canonical JSON of the key, hex.
    pub fn hash(&self) -> String {
        let text = serde_json::to_string(self).expect("serialisable");
        let digest = Sha256::digest(text.as_bytes());
        digest.iter().map(|b| format!("{b:02x}")).collect()
    }
}

/// Checks that `dir` can hold the results of the run `hash` (shard `shard`): creates it if
/// needed, refuses an unwritable directory or one with another run's results. Returns the
/// checkpoint found there, if any, for the same run.
pub fn prepare_dir(
    dir: &Path,
    hash: &str,
    shard: Shard,
    total: u64,
    chunk: u64,
    resume: bool,
) -> Result<Option<SearchState>, FilesError> {
    let derr = |reason: String| FilesError::Dir {
        path: dir.to_path_buf(),
        reason,
    };
    if dir.exists() && !dir.is_dir() {
        return Err(derr("exists and is not a directory".into()));
    }
    std::fs::create_dir_all(dir).map_err(|e| derr(format!("cannot create the directory: {e}")))?;
    // Writable?
    let probe = dir.join(format!(".cablespace-probe-{}", std::process::id()));
    std::fs::write(&probe, b"").map_err(|e| derr(format!("cannot write in the directory: {e}")))?;
    let _ = std::fs::remove_file(&probe);

    let summary = dir.join(SUMMARY);
    let checkpoint = dir.join(CHECKPOINT);
    let mut summary_hash = None;
    if summary.exists() {
        let text = std::fs::read_to_string(&summary)
            .map_err(|e| derr(format!("cannot read {SUMMARY}: {e}")))?;
        // Only `run` matters here: a summary of an older or newer cablespace still guards.
        #[derive(Deserialize)]
        struct Head {
            run: Option<RunInfo>,
        }
        let head: Head = serde_json::from_str(&text).map_err(|_| {
            derr(format!(
                "holds a {SUMMARY} that is not cablespace's; choose another --out"
            ))
        })?;
        let h = head.run.as_ref().map(|r| r.hash.clone());
        let s = head.run.map(|r| r.shard);
        if h.as_deref() != Some(hash) || s.as_deref() != Some(&shard.to_string()) {
            return Err(derr(format!(
                "holds the results of another search (run hash {}, shard {}); nothing was \
                 overwritten: choose another --out or remove them",
                h.as_deref().map_or("unknown", |h| &h[..12.min(h.len())]),
                s.as_deref().unwrap_or("unknown")
            )));
        }
        summary_hash = h;
    } else if (dir.join(RANKING).exists() || dir.join(BEST_WORKSPACE).exists())
        && !checkpoint.exists()
    {
        return Err(derr(format!(
            "holds a {RANKING} or {BEST_WORKSPACE} without {SUMMARY}: results of unknown origin; \
             nothing was overwritten: choose another --out"
        )));
    }
    if checkpoint.exists() {
        let state = read_checkpoint(&checkpoint, hash, total, chunk)?;
        if state.shard != shard {
            return Err(derr(format!(
                "the checkpoint is for shard {}, not {shard}",
                state.shard
            )));
        }
        if !resume {
            return Err(derr(
                "holds an interrupted search of this run: pass --resume to continue it (or remove \
                 checkpoint.bin to start over)"
                    .into(),
            ));
        }
        return Ok(Some(state));
    }
    if resume && summary_hash.is_none() {
        return Err(derr(
            "--resume: there is no checkpoint of this search here".into(),
        ));
    }
    Ok(None)
}
