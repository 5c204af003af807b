//! Cable arrangements (docs/model.md §6, eqs. 29–36): numbering and enumeration.
//!
//! An arrangement picks the n_SC single anchors (a subset `s` of the single candidates, in
//! lexicographic order) and gives every cable its exit (a sequence `q` of distinct exits,
//! ranked lexicographically). Its id is `s · n_e!/(n_e − n_c)! + q`.

use crate::robot::Robot;

/// Numbering of the arrangements of one robot.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Arrangements {
    /// n_e, number of exits.
    pub exits: usize,
    /// n_c, number of cables.
    pub cables: usize,
    /// n_aSC, number of single candidates.
    pub candidates: usize,
    /// n_SC, number of single cables.
    pub singles: usize,
    /// C(n_aSC, n_SC): number of single subsets.
    pub subsets: u64,
    /// n_e!/(n_e − n_c)!: number of exit sequences.
    pub sequences: u64,
}

/// One arrangement, decoded.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Arrangement {
    /// Its id.
    pub id: u64,
    /// Single-subset index s.
    pub subset: u64,
    /// Exit-sequence index q.
    pub sequence: u64,
    /// Positions (in the single-candidate list) of the chosen singles, increasing.
    pub single_choice: Vec<usize>,
    /// Anchor index of each cable, cable order (loop strands, then singles).
    pub anchors: Vec<usize>,
    /// Exit index of each cable.
    pub exits: Vec<usize>,
}

/// C(n, k), saturating at `u64::MAX`.
pub fn binomial(n: u64, k: u64) -> u64 {
    if k > n {
        return 0;
    }
    let k = k.min(n - k);
    let mut r: u128 = 1;
    for i in 0..k {
        r = r * (n - i) as u128 / (i + 1) as u128;
        if r > u64::MAX as u128 {
            return u64::MAX;
        }
    }
    r as u64
}

/// n!/(n − k)!, saturating at `u64::MAX`.
pub fn falling(n: u64, k: u64) -> u64 {
    if k > n {
        return 0;
    }
    let mut r: u128 = 1;
    for i in 0..k {
        r *= (n - i) as u128;
        if r > u64::MAX as u128 {
            return u64::MAX;
        }
    }
    r as u64
}

impl Arrangements {
    /// The numbering for `robot`.
    pub fn new(robot: &Robot) -> Arrangements {
        Arrangements::from_counts(
            robot.exits.len(),
            robot.cable_count(),
            robot.single_candidates.len(),
            robot.singles,
        )
    }

    /// The numbering for n_e exits, n_c cables, n_aSC candidates, n_SC singles.
    pub fn from_counts(exits: usize, cables: usize, candidates: usize, singles: usize) -> Self {
        Arrangements {
            exits,
            cables,
            candidates,
            singles,
            subsets: binomial(candidates as u64, singles as u64),
            sequences: falling(exits as u64, cables as u64),
        }
    }

    /// N_CL = C(n_e, n_c) · C(n_aSC, n_SC) · n_c! (eq. 34).
    pub fn count(&self) -> u64 {
        self.subsets.saturating_mul(self.sequences)
    }

    /// Decodes `id` into single positions and exit sequence; `None` if `id ≥ N_CL`.
    pub fn decode(&self, id: u64) -> Option<(Vec<usize>, Vec<usize>)> {
        if id >= self.count() {
            return None;
        }
        let s = id / self.sequences;
        let q = id % self.sequences;
        Some((
            unrank_subset(self.candidates, self.singles, s),
            unrank_sequence(self.exits, self.cables, q),
        ))
    }

    /// Encodes single positions (increasing) and an exit sequence into an id.
    pub fn encode(&self, singles: &[usize], exits: &[usize]) -> Option<u64> {
        if singles.len() != self.singles || exits.len() != self.cables {
            return None;
        }
        let s = rank_subset(self.candidates, singles)?;
        let q = rank_sequence(self.exits, exits)?;
        Some(s * self.sequences + q)
    }
}

/// Rank of a k-subset (increasing positions) of 0..n in lexicographic order.
pub fn rank_subset(n: usize, subset: &[usize]) -> Option<u64> {
    let k = subset.len();
    let mut rank = 0u64;
    let mut prev: Option<usize> = None;
    for (i, &c) in subset.iter().enumerate() {
        if c >= n || prev.is_some_and(|p| c <= p) {
            return None;
        }
        let start = prev.map_or(0, |p| p + 1);
        // Subsets with a smaller element at position i come first.
        for smaller in start..c {
            rank += binomial((n - smaller - 1) as u64, (k - i - 1) as u64);
        }
        prev = Some(c);
    }
    Some(rank)
}

/// The k-subset of 0..n of lexicographic rank `rank`.
pub fn unrank_subset(n: usize, k: usize, mut rank: u64) -> Vec<usize> {
    let mut out = Vec::with_capacity(k);
    let mut next = 0usize;
    for i in 0..k {
        let mut c = next;
        loop {
            let block = binomial((n - c - 1) as u64, (k - i - 1) as u64);
            if rank < block {
                break;
            }
            rank -= block;
            c += 1;
        }
        out.push(c);
        next = c + 1;
    }
    out
}

/// Rank of a sequence of distinct values of 0..n among all such sequences of its length.
pub fn rank_sequence(n: usize, seq: &[usize]) -> Option<u64> {
    let k = seq.len();
    let mut used = vec![false; n];
    let mut rank = 0u64;
    for (i, &e) in seq.iter().enumerate() {
        if e >= n || used[e] {
            return None;
        }
        let smaller_free = (0..e).filter(|&x| !used[x]).count() as u64;
        rank += smaller_free * falling((n - i - 1) as u64, (k - i - 1) as u64);
        used[e] = true;
    }
    Some(rank)
}

/// The sequence of `k` distinct values of 0..n of lexicographic rank `rank`.
pub fn unrank_sequence(n: usize, k: usize, mut rank: u64) -> Vec<usize> {
    let mut free: Vec<usize> = (0..n).collect();
    let mut out = Vec::with_capacity(k);
    for i in 0..k {
        let block = falling((n - i - 1) as u64, (k - i - 1) as u64);
        let pos = (rank / block) as usize;
        rank %= block;
        out.push(free.remove(pos));
    }
    out
}

impl Robot {
    /// The arrangement numbering of this robot.
    pub fn arrangements(&self) -> Arrangements {
        Arrangements::new(self)
    }

    /// Decodes arrangement `id`: anchors and exits per cable.
    pub fn arrangement(&self, id: u64) -> Result<Arrangement, String> {
        let arr = self.arrangements();
        let (choice, exits) = arr.decode(id).ok_or_else(|| {
            format!(
                "arrangement id {id} out of range: this robot has {} arrangements (ids 0..={})",
                arr.count(),
                arr.count().saturating_sub(1)
            )
        })?;
        let mut anchors: Vec<usize> = self.loops.iter().flat_map(|l| [l[0], l[1]]).collect();
        anchors.extend(choice.iter().map(|&c| self.single_candidates[c]));
        Ok(Arrangement {
            id,
            subset: id / arr.sequences,
            sequence: id % arr.sequences,
            single_choice: choice,
            anchors,
            exits,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_enumeration_is_a_bijection_in_lexicographic_order() {
        // 4 exits, 3 cables, 3 candidates, 1 single.
        let a = Arrangements::from_counts(4, 3, 3, 1);
        assert_eq!(a.count(), 3 * 24);
        let mut prev: Option<(Vec<usize>, Vec<usize>)> = None;
        for id in 0..a.count() {
            let (s, q) = a.decode(id).unwrap();
            assert_eq!(a.encode(&s, &q), Some(id));
            if let Some(p) = &prev {
                assert!((s.clone(), q.clone()) > *p, "lexicographic order at {id}");
            }
            prev = Some((s, q));
        }
        assert!(a.decode(a.count()).is_none());
    }

    #[test]
    fn permutation_rank_zero_is_identity() {
        assert_eq!(unrank_sequence(8, 8, 0), (0..8).collect::<Vec<_>>());
        assert_eq!(
            unrank_sequence(8, 8, 40319),
            (0..8).rev().collect::<Vec<_>>()
        );
    }

    #[test]
    fn encode_rejects_bad_input() {
        let a = Arrangements::from_counts(8, 8, 9, 2);
        assert!(a.encode(&[1, 0], &[0, 1, 2, 3, 4, 5, 6, 7]).is_none());
        assert!(a.encode(&[0, 1], &[0, 0, 2, 3, 4, 5, 6, 7]).is_none());
        assert!(a.encode(&[0, 9], &[0, 1, 2, 3, 4, 5, 6, 7]).is_none());
    }
}
