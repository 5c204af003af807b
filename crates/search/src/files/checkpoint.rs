//! The checkpoint of a search (`checkpoint.bin`): which chunks are done and the N_S of
//! their arrangements, so that `--resume` continues to the files of an uninterrupted run.
//!
//! Layout (little endian): magic `CBSPCK03`, the run hash (64 hex bytes), total (u64),
//! shard index and count (u32 each), chunk length (u64), elapsed seconds (f64), tests (u64),
//! the number of chunks (u64) and one done flag (u8) per chunk, the number of arrangements
//! (u64) and one N_S (u32, [`PENDING`] when not evaluated) per arrangement; in equilibrium
//! mode then one tilt sum (f64, degrees) per arrangement; last the FNV-1a 64 checksum (u64)
//! of everything before it, so that a damaged or edited file is refused. Version 02, the
//! same without the checksum, is still read.

use super::FilesError;
use crate::search::{PENDING, SearchState, Shard};
use cablespace_output::atomic::write_atomic;
use std::path::Path;

/// Version 03: version 02 with a checksum at the end.
const CHECKPOINT_MAGIC: &[u8; 8] = b"CBSPCK03";
/// Version 02: chunks of `chunk_len` ids, recorded in the header (version 01 had 32); no
/// checksum.
const CHECKPOINT_MAGIC_02: &[u8; 8] = b"CBSPCK02";

/// FNV-1a, 64 bits.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Writes the checkpoint of `state` atomically.
pub fn write_checkpoint(path: &Path, hash: &str, state: &SearchState) -> Result<(), FilesError> {
    let mut b = Vec::with_capacity(state.counts.len() * 4 + state.done.len() + 200);
    b.extend_from_slice(CHECKPOINT_MAGIC);
    b.extend_from_slice(hash.as_bytes());
    b.extend_from_slice(&state.total.to_le_bytes());
    b.extend_from_slice(&state.shard.index.to_le_bytes());
    b.extend_from_slice(&state.shard.count.to_le_bytes());
    b.extend_from_slice(&state.chunk.to_le_bytes());
    b.extend_from_slice(&state.elapsed.to_le_bytes());
    b.extend_from_slice(&state.tests.to_le_bytes());
    b.extend_from_slice(&(state.done.len() as u64).to_le_bytes());
    b.extend(state.done.iter().map(|&d| d as u8));
    b.extend_from_slice(&(state.counts.len() as u64).to_le_bytes());
    for c in &state.counts {
        b.extend_from_slice(&c.to_le_bytes());
    }
    // Equilibrium mode: the tilt sums follow (absent in the other modes).
    if !state.tilt_sums.is_empty() {
        for t in &state.tilt_sums {
            b.extend_from_slice(&t.to_le_bytes());
        }
    }
    let sum = fnv1a(&b);
    b.extend_from_slice(&sum.to_le_bytes());
    write_atomic(path, &b)?;
    Ok(())
}

/// Reads a checkpoint of a search over `total` arrangements; refuses one of another run or
/// a corrupt one.
pub fn read_checkpoint(
    path: &Path,
    hash: &str,
    total_expected: u64,
    chunk: u64,
) -> Result<SearchState, FilesError> {
    let corrupt = |reason: &str| FilesError::Corrupt {
        path: path.to_path_buf(),
        reason: reason.to_string(),
    };
    let mut b = std::fs::read(path).map_err(|e| corrupt(&format!("cannot read: {e}")))?;
    if b.starts_with(CHECKPOINT_MAGIC) {
        let Some(body) = b.len().checked_sub(8) else {
            return Err(corrupt("truncated checkpoint"));
        };
        let sum = u64::from_le_bytes(b[body..].try_into().expect("8 bytes"));
        if sum != fnv1a(&b[..body]) {
            return Err(corrupt(
                "its checksum does not match: the file is damaged or was edited",
            ));
        }
        b.truncate(body);
    }
    let mut pos = 0usize;
    let mut take = |n: usize| -> Result<&[u8], FilesError> {
        let s = b
            .get(pos..pos + n)
            .ok_or_else(|| corrupt("truncated checkpoint"))?;
        pos += n;
        Ok(s)
    };
    let magic = take(8)?;
    if magic != CHECKPOINT_MAGIC && magic != CHECKPOINT_MAGIC_02 {
        return Err(corrupt(if magic.starts_with(b"CBSPCK") {
            "a checkpoint of another cablespace version (other work units): start the search \
             afresh in another --out"
        } else {
            "not a cablespace checkpoint"
        }));
    }
    let h = take(64)?;
    if h != hash.as_bytes() {
        return Err(FilesError::Dir {
            path: path.parent().unwrap_or(Path::new(".")).to_path_buf(),
            reason: format!(
                "the checkpoint belongs to another search (run hash {}…, this one {}…): the \
                 config, mode, grid, algorithm, tolerance or --top differ; resume with the same \
                 inputs or choose another --out",
                String::from_utf8_lossy(&h[..12]),
                &hash[..12]
            ),
        });
    }
    let u64_of = |s: &[u8]| u64::from_le_bytes(s.try_into().expect("8 bytes"));
    let u32_of = |s: &[u8]| u32::from_le_bytes(s.try_into().expect("4 bytes"));
    let total = u64_of(take(8)?);
    let index = u32_of(take(4)?);
    let count = u32_of(take(4)?);
    let chunk_found = u64_of(take(8)?);
    let elapsed = f64::from_le_bytes(take(8)?.try_into().expect("8 bytes"));
    let tests = u64_of(take(8)?);
    if total != total_expected || count == 0 || index >= count || chunk_found != chunk {
        return Err(corrupt("header does not describe this search"));
    }
    let shard = Shard { index, count };
    let mut state = SearchState::new(total, chunk, shard);
    let expected_len =
        8 + 64 + 8 + 4 + 4 + 8 + 8 + 8 + 8 + state.done.len() + 8 + 4 * state.counts.len();
    let with_tilts = expected_len + 8 * state.counts.len();
    if b.len() != expected_len && b.len() != with_tilts {
        return Err(corrupt("wrong length"));
    }
    let nd = u64_of(take(8)?) as usize;
    if nd != state.done.len() {
        return Err(corrupt("chunk count does not match"));
    }
    let done = take(nd)?.to_vec();
    let nc = u64_of(take(8)?) as usize;
    if nc != state.counts.len() {
        return Err(corrupt("arrangement count does not match"));
    }
    let raw = take(nc * 4)?.to_vec();
    for (i, d) in done.iter().enumerate() {
        if *d > 1 {
            return Err(corrupt("bad chunk flag"));
        }
        state.done[i] = *d == 1;
    }
    for (i, c) in raw.chunks_exact(4).enumerate() {
        state.counts[i] = u32_of(c);
    }
    if b.len() == with_tilts {
        let raw = take(8 * nc)?;
        state.tilt_sums = raw
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect();
        if state.tilt_sums.iter().any(|t| !t.is_finite()) {
            return Err(corrupt("a tilt sum is not finite"));
        }
    }
    // A complete chunk has a result for every arrangement.
    let offsets = state.offsets();
    for (i, &d) in state.done.iter().enumerate() {
        if d && state.counts[offsets[i]..offsets[i + 1]].contains(&PENDING) {
            return Err(corrupt("a complete chunk lacks results"));
        }
    }
    state.elapsed = elapsed;
    state.tests = tests;
    Ok(state)
}
