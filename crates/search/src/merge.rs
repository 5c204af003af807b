//! The merge of shard results, in memory: one implementation for `cablespace merge` (which
//! reads shard directories, [`crate::files::merge`]) and for Python (`cablespace.distributed`
//! and `Robot.search`, which merge the shards' rows without files).
//!
//! A search split with `--shard I/N` is merged when all N shards of the same run (same run
//! hash, [`crate::files::RunKey`]) are there, each once ([`check_split`]). The merged
//! ranking is the union of the shards' rankings in the one ranking order ([`rank_order`]:
//! N_S descending, then id ascending), cut to K with `--top K` ([`merge_rows`]). Shards are
//! disjoint sets of arrangements, so with `--top K` each shard's top K holds every
//! arrangement of the global top K that it owns: the merge is exact.

use crate::search::{SearchRun, Shard};
use std::cmp::Ordering;

/// The ranking order of (N_S, id) keys: N_S descending, then id ascending. A total order on
/// distinct ids, so a ranking never depends on the order its rows were produced in.
pub fn rank_order(a: (u32, u64), b: (u32, u64)) -> Ordering {
    b.0.cmp(&a.0).then(a.1.cmp(&b.1))
}

/// Sorts `rows` in [`rank_order`] of `key(row) = (N_S, id)` and keeps the first `top`.
///
/// With `top = Some(k)` only the k best are sorted (a selection first): merging the top K
/// of many shards costs O(rows + K log K).
pub fn merge_rows<R>(
    mut rows: Vec<R>,
    key: impl Fn(&R) -> (u32, u64),
    top: Option<usize>,
) -> Vec<R> {
    let cmp = |a: &R, b: &R| rank_order(key(a), key(b));
    if let Some(k) = top {
        if k == 0 {
            rows.clear();
            return rows;
        }
        if k < rows.len() {
            rows.select_nth_unstable_by(k - 1, cmp);
            rows.truncate(k);
        }
    }
    // Keys are distinct (ids are), so an unstable sort is deterministic.
    rows.sort_unstable_by(cmp);
    rows
}

/// Why a set of shards cannot be merged. `part` indices refer to the slice given to
/// [`check_split`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MergeError {
    /// Nothing to merge.
    #[error("nothing to merge: no shard given")]
    Empty,
    /// Part `part` belongs to another search than part 0 (another run hash).
    #[error("part {part} is a shard of another search (run hash differs from part 0)")]
    OtherRun {
        /// The part.
        part: usize,
    },
    /// Part `part` belongs to a split in another number of shards than part 0.
    #[error("part {part}: shard {shard} does not belong to a split in {count}")]
    OtherSplit {
        /// The part.
        part: usize,
        /// Its shard.
        shard: Shard,
        /// Part 0's shard count.
        count: u32,
    },
    /// The same shard twice.
    #[error("part {part}: shard {shard} given twice (also part {first})")]
    Twice {
        /// The later part.
        part: usize,
        /// The earlier part with the same shard.
        first: usize,
        /// The shard.
        shard: Shard,
    },
    /// Shards of the split are missing.
    #[error("missing shards: {}", list(missing))]
    Missing {
        /// The missing shards, in order.
        missing: Vec<Shard>,
    },
}

fn list(shards: &[Shard]) -> String {
    shards
        .iter()
        .map(Shard::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Checks that `parts` ((run hash, shard) of each part) are the N shards `0/N … N−1/N` of
/// one search, each once. Returns N.
pub fn check_split(parts: &[(&str, Shard)]) -> Result<u32, MergeError> {
    let Some(&(hash, first)) = parts.first() else {
        return Err(MergeError::Empty);
    };
    let count = first.count;
    let mut seen: Vec<Option<usize>> = vec![None; count as usize];
    for (part, &(h, shard)) in parts.iter().enumerate() {
        if h != hash {
            return Err(MergeError::OtherRun { part });
        }
        if shard.count != count || shard.index >= count {
            return Err(MergeError::OtherSplit { part, shard, count });
        }
        match seen[shard.index as usize] {
            Some(first) => return Err(MergeError::Twice { part, first, shard }),
            None => seen[shard.index as usize] = Some(part),
        }
    }
    let missing: Vec<Shard> = seen
        .iter()
        .enumerate()
        .filter(|(_, s)| s.is_none())
        .map(|(i, _)| Shard {
            index: i as u32,
            count,
        })
        .collect();
    if missing.is_empty() {
        Ok(count)
    } else {
        Err(MergeError::Missing { missing })
    }
}

/// The counters of a shard's run that a merge adds up.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Totals {
    /// Arrangements in the shard(s).
    pub arrangements: u64,
    /// Arrangements evaluated (not pruned).
    pub evaluated: u64,
    /// Arrangements pruned by `--top`.
    pub pruned: u64,
    /// Feasibility tests made.
    pub tests: u64,
    /// Work time (s), summed over shards.
    pub wall: f64,
    /// Worker threads of a shard's search (the largest over the shards).
    pub threads: usize,
}

impl Totals {
    /// The totals of a finished run.
    pub fn of(run: &SearchRun) -> Totals {
        let state = &run.state;
        let (evaluated, pruned) = state.answered();
        Totals {
            arrangements: evaluated + pruned,
            evaluated,
            pruned,
            tests: state.tests,
            wall: state.elapsed,
            threads: run.threads,
        }
    }
}

impl std::ops::AddAssign for Totals {
    fn add_assign(&mut self, o: Totals) {
        self.arrangements += o.arrangements;
        self.evaluated += o.evaluated;
        self.pruned += o.pruned;
        self.tests += o.tests;
        self.wall += o.wall;
        self.threads = self.threads.max(o.threads);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(index: u32, count: u32) -> Shard {
        Shard { index, count }
    }

    #[test]
    fn rows_are_ranked_by_count_then_id_and_cut_to_top() {
        let rows = vec![(5u64, 3u32), (1, 7), (9, 3), (2, 7), (0, 1)];
        let key = |r: &(u64, u32)| (r.1, r.0);
        let all = merge_rows(rows.clone(), key, None);
        assert_eq!(all, vec![(1, 7), (2, 7), (5, 3), (9, 3), (0, 1)]);
        for k in 0..=6 {
            assert_eq!(
                merge_rows(rows.clone(), key, Some(k)),
                all[..k.min(all.len())]
            );
        }
    }

    #[test]
    fn top_k_of_shards_is_the_top_k_of_all() {
        // Pseudo-random counts with many ties, split like `--shard I/N` in chunks of 3.
        let n = 300u64;
        let count = |id: u64| ((id * 7919 + 13) % 11) as u32;
        let all: Vec<(u64, u32)> = (0..n).map(|id| (id, count(id))).collect();
        let key = |r: &(u64, u32)| (r.1, r.0);
        for shards in [1u64, 2, 5, 7] {
            for k in [1usize, 4, 10, 299, 300, 1000] {
                let mut union = Vec::new();
                for i in 0..shards {
                    let mine: Vec<(u64, u32)> = all
                        .iter()
                        .copied()
                        .filter(|(id, _)| (id / 3) % shards == i)
                        .collect();
                    union.extend(merge_rows(mine, key, Some(k)));
                }
                assert_eq!(
                    merge_rows(union, key, Some(k)),
                    merge_rows(all.clone(), key, Some(k)),
                    "{shards} shards, top {k}"
                );
            }
        }
    }

    #[test]
    fn a_split_must_be_complete_and_of_one_run() {
        assert_eq!(check_split(&[("h", s(0, 1))]), Ok(1));
        assert_eq!(
            check_split(&[("h", s(2, 3)), ("h", s(0, 3)), ("h", s(1, 3))]),
            Ok(3)
        );
        assert_eq!(check_split(&[]), Err(MergeError::Empty));
        assert_eq!(
            check_split(&[("h", s(0, 2)), ("g", s(1, 2))]),
            Err(MergeError::OtherRun { part: 1 })
        );
        assert_eq!(
            check_split(&[("h", s(0, 2)), ("h", s(1, 3))]),
            Err(MergeError::OtherSplit {
                part: 1,
                shard: s(1, 3),
                count: 2
            })
        );
        assert_eq!(
            check_split(&[("h", s(1, 2)), ("h", s(1, 2))]),
            Err(MergeError::Twice {
                part: 1,
                first: 0,
                shard: s(1, 2)
            })
        );
        let e = check_split(&[("h", s(0, 4)), ("h", s(2, 4))]).unwrap_err();
        assert_eq!(
            e,
            MergeError::Missing {
                missing: vec![s(1, 4), s(3, 4)]
            }
        );
        assert_eq!(e.to_string(), "missing shards: 1/4, 3/4");
    }

    #[test]
    fn totals_add_up() {
        let mut t = Totals {
            arrangements: 3,
            evaluated: 2,
            pruned: 1,
            tests: 10,
            wall: 0.5,
            threads: 2,
        };
        t += Totals {
            arrangements: 4,
            evaluated: 4,
            pruned: 0,
            tests: 7,
            wall: 0.25,
            threads: 1,
        };
        assert_eq!(
            t,
            Totals {
                arrangements: 7,
                evaluated: 6,
                pruned: 1,
                tests: 17,
                wall: 0.75,
                threads: 2
            }
        );
    }
}
