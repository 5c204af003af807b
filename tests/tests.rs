//! End-to-end tests of the `cablespace` binary and the engine behind it.

mod agreement;
mod cli;
mod equilibrium;
mod mcap;
mod metamorphic;
mod random_robots;
mod search;
mod symmetry;
mod workspace;

use std::path::Path;
use std::process::{Command, Output};

/// Runs the binary with `args`.
pub fn cablespace(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cablespace"))
        .args(args)
        .output()
        .expect("binary runs")
}

/// Stdout as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Reads a file to a string.
pub fn read(p: impl AsRef<Path>) -> String {
    std::fs::read_to_string(p.as_ref()).unwrap_or_else(|e| panic!("{}: {e}", p.as_ref().display()))
}

/// A search's `checkpoint.bin` read back, with its hash and work units taken from its own
/// header (the layout of `cablespace::search::files::checkpoint`), and that hash.
pub fn read_checkpoint_file(path: &Path) -> (cablespace::search::SearchState, String) {
    let bytes = std::fs::read(path).unwrap();
    let hash = String::from_utf8(bytes[8..72].to_vec()).unwrap();
    let total = u64::from_le_bytes(bytes[72..80].try_into().unwrap());
    let chunk = u64::from_le_bytes(bytes[88..96].try_into().unwrap());
    let state = cablespace::search::files::read_checkpoint(path, &hash, total, chunk).unwrap();
    (state, hash)
}

/// The small search used by the tests: the paper's reduced candidates (120,960
/// arrangements) in a 2 m box around the centre, where R_S has a spread (the tests add
/// `--divisions`, e.g. 1 for 2×2×2 points).
pub const SMALL: &[&str] = &[
    "--set",
    "cables.single_candidates=[\"R1\",\"R6\",\"R11\"]",
    "--set",
    "workspace.min=[-1.0,-1.0,1.0]",
    "--set",
    "workspace.max=[1.0,1.0,3.0]",
];
