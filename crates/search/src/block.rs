//! Evaluation of a block of arrangements, grid point by grid point, over the tree of their
//! exit sequences.
//!
//! The search's work unit is a block of consecutive arrangement ids with the same anchors
//! (one subset of single candidates) whose exit sequences are in lexicographic order, so
//! they form a tree: arrangements that share the first d exits are consecutive. At each grid
//! point the block is walked in that order with a *pool* of Farkas certificates that held
//! at this point before (for other arrangements, in this block or earlier ones), each
//! prepared as a [`SplitCert`]: its term for every (cable, exit) pair is tabulated once,
//! so along the walk the certificate's sum for the current prefix is one addition per
//! level, and the prefix sum plus an upper bound of the remaining terms decides a whole
//! subtree with one comparison. Only the arrangements no pooled certificate decides go to
//! the feasibility algorithm ([`Feasibility::counts_at`], with the arrangement's index as
//! slot: it carries certificates from grid point to grid point); the certificate behind a
//! new infeasible answer ([`Feasibility::last_certificate`]) joins the pool. Where no pooled
//! certificate decides the whole block at a point, the Farkas certificate of the block's
//! relaxation ([`RootLp`]) may: it joins the pool when its terms beat the whole block.
//!
//! Exactness: a pooled certificate decides an arrangement only when it proves that
//! arrangement's problem infeasible with the safety margins of [`SplitCert`] (the same as
//! the algorithm's own reuse), so the answers do not depend on what the pool held, nor on
//! the thread that ran the block before: N_S is the same as one arrangement at a time.

use crate::eval::{Evaluation, Evaluator};
use crate::root_lp::RootLp;
use cablespace_cpu::Level;
use cablespace_feasibility::{Certificate, Feasibility, FeasibilityError, SplitCert};
use cablespace_model::Arrangement;
use nalgebra::{Vector3, Vector6};
use std::sync::atomic::{AtomicU32, Ordering};

/// Certificates kept per grid point. 24: against 16, 1.8 % fewer instructions
/// (`--no-symmetry --shard 3/241 --threads 1`) and about 4 % less time on the full default
/// search, for 14 MB more per thread on the default grid. 32 cost more than 24 again
/// (6.263 against 6.224 G), 8 cost 16 % more than 16.
pub const POOL: usize = 24;

/// Largest memory the pools of one thread take: on huge grids, the grid points beyond it
/// have no pool (every test there goes to the algorithm).
const MAX_POOL_BYTES: usize = 256 << 20;

/// The pool lanes of one table entry: one value per pooled certificate.
type Lanes = [f64; POOL];

/// A failure of the feasibility algorithm on arrangement `index` of a block.
#[derive(Debug)]
pub struct BlockError {
    /// Index of the arrangement in the block.
    pub index: usize,
    /// The failure.
    pub source: FeasibilityError,
}

/// Counters of block evaluations.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BlockStats {
    /// Decisions made (arrangement × grid point, pruned arrangements excluded).
    pub tests: u64,
    /// Decisions made by a pooled certificate (or a zero-length cable) without calling the
    /// algorithm, one by one or a whole subtree at once.
    pub pool_hits: u64,
    /// Certificates added to the pools.
    pub pool_inserts: u64,
    /// Relaxed root LPs attempted ([`RootLp`]; those it refuses, e.g. too large, included).
    pub root_lps: u64,
    /// Of those, the ones whose certificate then decided the whole block at its point.
    pub root_lp_proofs: u64,
}

impl std::ops::AddAssign for BlockStats {
    fn add_assign(&mut self, o: BlockStats) {
        self.tests += o.tests;
        self.pool_hits += o.pool_hits;
        self.pool_inserts += o.pool_inserts;
        self.root_lps += o.root_lps;
        self.root_lp_proofs += o.root_lp_proofs;
    }
}

/// The counts since an earlier snapshot `o` of the same counters.
impl std::ops::Sub for BlockStats {
    type Output = BlockStats;
    fn sub(self, o: BlockStats) -> BlockStats {
        BlockStats {
            tests: self.tests - o.tests,
            pool_hits: self.pool_hits - o.pool_hits,
            pool_inserts: self.pool_inserts - o.pool_inserts,
            root_lps: self.root_lps - o.root_lps,
            root_lp_proofs: self.root_lp_proofs - o.root_lp_proofs,
        }
    }
}

/// Per-thread state of block evaluations: the certificate pools of every grid point (kept
/// from block to block) and scratch space, allocated once.
pub struct BlockScratch {
    /// The [`Evaluator::id`] the tables belong to (another evaluator rebuilds them).
    eval_id: u64,
    nc: usize,
    ne: usize,
    np: usize,
    /// Grid points `0..pooled` have a pool (all of them unless the grid is huge).
    pooled: usize,
    /// Per point: the block generation the pool terms were tabulated for (0: none).
    key: Vec<u64>,
    /// The current block's generation: it changes when the anchors or the exits used at
    /// some depth change (then the pooled terms are tabulated again).
    generation: u64,
    anchors: Vec<usize>,
    /// The exits the block's arrangements use at each depth: `used[used_off[j]..used_off[j + 1]]`.
    used: Vec<usize>,
    used_off: Vec<usize>,
    /// Per point × POOL: the certificates and their last use.
    certs: Vec<Option<Certificate>>,
    stamp: Vec<u64>,
    /// Per point: terms `[cable][exit]`, suffix bounds `[depth]`, bounds.
    t: Vec<Lanes>,
    m: Vec<Lanes>,
    l: Vec<Lanes>,
    /// Prefix sums `[depth]` along the walk.
    s: Vec<Lanes>,
    /// This point's columns `[cable][exit]` (`None`: zero-length cable) and wrist columns.
    cols: Vec<Option<Vector6<f64>>>,
    /// The same columns by component, `[cable][row][exit block][8]` (zero for a zero-length
    /// cable): a certificate's terms for all the exits of a cable are then a few vector
    /// operations.
    cx: Vec<f64>,
    /// `[cable][row]`: the largest `|w_i|` over the cable's exits at this point. The rounding
    /// guard of a term needs an upper bound of `Σ_i |y_i||w_i|`; one per cable, from these,
    /// serves all its exits (it is at least the exit's own sum, floating-point products and
    /// sums of non-negative numbers being monotone, so a term is never smaller than
    /// [`SplitCert::term`]'s).
    amax: Vec<f64>,
    /// `ne` rounded up to a multiple of 8 (the exit blocks of `cx`).
    ne8: usize,
    /// Scratch: the terms of one cable for every exit.
    gbuf: Vec<f64>,
    wrist: Vec<Vector3<f64>>,
    lcp: Vec<usize>,
    n_feasible: Vec<u32>,
    tested: Vec<u32>,
    pruned: Vec<bool>,
    clock: u64,
    /// The order the grid points are walked in.
    order: Vec<usize>,
    /// The block's relaxed root LP.
    lp: RootLp,
    /// Counters since creation.
    pub stats: BlockStats,
}

impl BlockScratch {
    /// Scratch space for blocks of `eval`'s robot and grid.
    pub fn new(eval: &Evaluator) -> BlockScratch {
        let nc = eval.robot().cable_count();
        let ne = eval.robot().exits.len();
        let np = eval.grid().len();
        let per_point = (nc * ne + nc + 2) * std::mem::size_of::<Lanes>()
            + POOL * (std::mem::size_of::<Option<Certificate>>() + 8)
            + 8;
        let pts = np.min(MAX_POOL_BYTES / per_point.max(1));
        let mut l = vec![[0.0; POOL]; pts];
        for v in l.iter_mut() {
            *v = [f64::NEG_INFINITY; POOL];
        }
        let wrist = (0..nc)
            .map(|j| match &eval.template().band {
                Some(b) => b.w_sw.column(j).into_owned(),
                None => Vector3::zeros(),
            })
            .collect();
        BlockScratch {
            eval_id: eval.id(),
            nc,
            ne,
            np,
            pooled: pts,
            key: vec![0; pts],
            generation: 0,
            anchors: Vec::new(),
            used: Vec::new(),
            used_off: Vec::new(),
            certs: vec![None; pts * POOL],
            stamp: vec![0; pts * POOL],
            t: vec![[0.0; POOL]; pts * nc * ne],
            m: vec![[0.0; POOL]; pts * (nc + 1)],
            l,
            s: vec![[0.0; POOL]; nc + 1],
            cols: vec![None; nc * ne],
            cx: vec![0.0; nc * 6 * ne.next_multiple_of(8)],
            amax: vec![0.0; nc * 6],
            ne8: ne.next_multiple_of(8),
            gbuf: vec![0.0; ne.next_multiple_of(8)],
            wrist,
            lcp: Vec::new(),
            n_feasible: Vec::new(),
            tested: Vec::new(),
            pruned: Vec::new(),
            clock: 0,
            order: walk_order(eval.grid().divisions, np),
            lp: RootLp::default(),
            stats: BlockStats::default(),
        }
    }

    /// Tabulates pool entry `k` of point `p` for `c` (or empties it), from the point's
    /// columns (`cx`, `amax`).
    #[inline(always)]
    fn tabulate(&mut self, eval: &Evaluator, p: usize, k: usize, c: Option<&Certificate>) {
        let (nc, ne) = (self.nc, self.ne);
        let split = c.and_then(|c| SplitCert::new(c, eval.template(), eval.tol()));
        let tb = p * nc * ne;
        let mb = p * (nc + 1);
        let mut suffix = 0.0;
        self.m[mb + nc][k] = 0.0;
        if let Some(sp) = &split {
            let (y, ya) = sp.plate();
            let nb = self.ne8 / 8;
            for j in (0..nc).rev() {
                let (gs, gsa) = sp.wrist(&self.wrist[j]);
                // The guard's sum for every exit of the cable (see `amax`), in the order of
                // `SplitCert::term`.
                let am = &self.amax[j * 6..j * 6 + 6];
                let ga = (am[0] * ya[0] + am[1] * ya[1])
                    + (am[2] * ya[2] + am[3] * ya[3])
                    + (am[4] * ya[4] + am[5] * ya[5])
                    + gsa;
                // g of eight exits at a time, in registers.
                for blk in 0..nb {
                    let mut g = [gs; 8];
                    for i in 0..6 {
                        let at = ((j * 6 + i) * nb + blk) * 8;
                        let row: &[f64; 8] = self.cx[at..at + 8].try_into().expect("8");
                        let yi = y[i];
                        for e in 0..8 {
                            g[e] += yi * row[e];
                        }
                    }
                    let out: &mut [f64; 8] = (&mut self.gbuf[blk * 8..blk * 8 + 8])
                        .try_into()
                        .expect("8");
                    for e in 0..8 {
                        out[e] = sp.finish(g[e], ga);
                    }
                }
                let mut big = f64::NEG_INFINITY;
                // Only the exits the block uses at this depth are ever read (a zero-length
                // column is decided before its term is). A NaN term makes `big`, hence the
                // suffix bound, NaN: the lane is then disabled below.
                for &e in &self.used[self.used_off[j]..self.used_off[j + 1]] {
                    let v = self.gbuf[e];
                    self.t[tb + j * ne + e][k] = v;
                    big = if v > big || v.is_nan() { v } else { big };
                }
                suffix += big;
                self.m[mb + j][k] = suffix;
            }
        }
        match split {
            Some(s) if suffix.is_finite() => {
                self.l[p][k] = s.bound();
                self.certs[p * POOL + k] = c.copied();
            }
            _ => {
                // Never decides anything.
                self.l[p][k] = f64::NEG_INFINITY;
                self.certs[p * POOL + k] = None;
                for j in 0..=nc {
                    self.m[mb + j][k] = 0.0;
                }
                for v in &mut self.t[tb..tb + nc * ne] {
                    v[k] = 0.0;
                }
            }
        }
    }

    /// Adds `c` to the pool of point `p` (replacing the least recently used entry) and
    /// seeds its prefix sums along `exits`. No-op when it is pooled already. Inlined into
    /// the walk, so that the AVX2 copy of the walk tabulates with AVX2 too.
    #[inline(always)]
    fn insert(&mut self, eval: &Evaluator, p: usize, c: &Certificate, exits: &[usize]) {
        let base = p * POOL;
        // One pass: whether `c` is pooled already, and the entry to replace (the first
        // empty one, else the first least recently used).
        let (mut k, mut oldest) = (0, u64::MAX);
        for (j, (e, &t)) in self.certs[base..base + POOL]
            .iter()
            .zip(&self.stamp[base..base + POOL])
            .enumerate()
        {
            let key = match e {
                None => 0,
                Some(e) if e == c => return,
                Some(_) => t + 1,
            };
            if key < oldest {
                (k, oldest) = (j, key);
            }
        }
        self.tabulate(eval, p, k, Some(c));
        self.stamp[base + k] = self.clock;
        self.stats.pool_inserts += 1;
        let tb = p * self.nc * self.ne;
        self.s[0][k] = 0.0;
        for (d, &e) in exits.iter().enumerate() {
            self.s[d + 1][k] = self.s[d][k] + self.t[tb + d * self.ne + e][k];
        }
    }
}

impl BlockScratch {
    /// [`BlockScratch::insert`] of a certificate for the whole block at point `p`, before
    /// the walk there: the pool entry that then decides the block, if any.
    #[inline(always)]
    fn insert_at_root<K: Decide>(
        &mut self,
        eval: &Evaluator,
        p: usize,
        c: &Certificate,
        exits: &[usize],
    ) -> Option<usize> {
        self.clock += 1;
        self.insert(eval, p, c, exits);
        self.root_decision::<K>(p)
    }

    /// The pool entry of point `p` that decides the whole block (the root: prefix sums
    /// zero, `s[0]`), if any.
    #[inline(always)]
    fn root_decision<K: Decide>(&self, p: usize) -> Option<usize> {
        K::decides(&self.s[0], &self.m[p * (self.nc + 1)], &self.l[p])
    }
}

/// How the walk finds the pool entry that decides a node: the first lane `k` with
/// `s + m − l < 0` (⇔ `s + m < l`: prefix sums `s`, suffix bounds `m`, bounds `l` of the
/// point's pool), or at a leaf, whose suffix bounds are zero, with `s − l < 0`.
trait Decide {
    /// The first lane with `s + m − l < 0`.
    fn decides(s: &Lanes, m: &Lanes, l: &Lanes) -> Option<usize>;
    /// The first lane with `s − l < 0`.
    fn decides_leaf(s: &Lanes, l: &Lanes) -> Option<usize>;
}

/// The lanes one by one ([`first_negative`]): the portable copy.
struct Scalar;

impl Decide for Scalar {
    #[inline(always)]
    fn decides(s: &Lanes, m: &Lanes, l: &Lanes) -> Option<usize> {
        first_negative(|k| s[k] + m[k] - l[k])
    }
    #[inline(always)]
    fn decides_leaf(s: &Lanes, l: &Lanes) -> Option<usize> {
        first_negative(|k| s[k] - l[k])
    }
}

/// The same lanes from AVX-512 mask registers: the 16 comparisons as one bit mask, the
/// first lane its lowest set bit (no branch per lane). The same values (`(s + m) − l`,
/// an ordered `<`: a NaN lane is never below zero), hence the same lane.
#[cfg(target_arch = "x86_64")]
struct Masked;

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
impl Masked {
    /// The first lane below zero of the values `x(h)` of lanes `8h..8h + 8`.
    ///
    /// # Safety
    /// The CPU has AVX-512F (only the AVX-512 copy of the walk calls it).
    #[inline(always)]
    unsafe fn first_negative(x: impl Fn(usize) -> std::arch::x86_64::__m512d) -> Option<usize> {
        use std::arch::x86_64::*;
        // SAFETY: AVX-512F, by the caller's contract.
        unsafe {
            let z = _mm512_setzero_pd();
            let mut mask = 0u32;
            for h in 0..POOL / 8 {
                mask |= (_mm512_cmp_pd_mask::<_CMP_LT_OQ>(x(h), z) as u32) << (8 * h);
            }
            (mask != 0).then(|| mask.trailing_zeros() as usize)
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
impl Decide for Masked {
    #[inline(always)]
    fn decides(s: &Lanes, m: &Lanes, l: &Lanes) -> Option<usize> {
        use std::arch::x86_64::*;
        // SAFETY: only called from the AVX-512 copy of the walk (the CPU has AVX-512F);
        // the unaligned loads read lanes 8h..8h + 8 of 16-lane arrays.
        unsafe {
            Masked::first_negative(|h| {
                let sv = _mm512_loadu_pd(s.as_ptr().add(8 * h));
                let mv = _mm512_loadu_pd(m.as_ptr().add(8 * h));
                let lv = _mm512_loadu_pd(l.as_ptr().add(8 * h));
                _mm512_sub_pd(_mm512_add_pd(sv, mv), lv)
            })
        }
    }
    #[inline(always)]
    fn decides_leaf(s: &Lanes, l: &Lanes) -> Option<usize> {
        use std::arch::x86_64::*;
        // SAFETY: as in `decides`.
        unsafe {
            Masked::first_negative(|h| {
                let sv = _mm512_loadu_pd(s.as_ptr().add(8 * h));
                let lv = _mm512_loadu_pd(l.as_ptr().add(8 * h));
                _mm512_sub_pd(sv, lv)
            })
        }
    }
}

/// The same lanes with AVX2: the comparisons four at a time (`vcmppd`, an ordered `<`),
/// their signs gathered into one bit mask (`vmovmskpd`), the first lane its lowest set bit.
/// The same values in the same order as [`Scalar`], hence the same lane, without its second
/// pass over the lanes.
#[cfg(target_arch = "x86_64")]
struct Masked4;

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
impl Masked4 {
    /// The first lane below zero of the values `x(h)` of lanes `4h..4h + 4`.
    ///
    /// # Safety
    /// The CPU has AVX2 (only the AVX2 copy of the walk calls it).
    #[inline(always)]
    unsafe fn first_negative(x: impl Fn(usize) -> std::arch::x86_64::__m256d) -> Option<usize> {
        use std::arch::x86_64::*;
        // SAFETY: AVX2, by the caller's contract.
        unsafe {
            let z = _mm256_setzero_pd();
            let mut mask = 0u32;
            for h in 0..POOL / 4 {
                let lt = _mm256_cmp_pd::<_CMP_LT_OQ>(x(h), z);
                mask |= (_mm256_movemask_pd(lt) as u32) << (4 * h);
            }
            (mask != 0).then(|| mask.trailing_zeros() as usize)
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
impl Decide for Masked4 {
    #[inline(always)]
    fn decides(s: &Lanes, m: &Lanes, l: &Lanes) -> Option<usize> {
        use std::arch::x86_64::*;
        // SAFETY: only called from the AVX2 copy of the walk (the CPU has AVX2); the
        // unaligned loads read lanes 4h..4h + 4 of 16-lane arrays.
        unsafe {
            Masked4::first_negative(|h| {
                let sv = _mm256_loadu_pd(s.as_ptr().add(4 * h));
                let mv = _mm256_loadu_pd(m.as_ptr().add(4 * h));
                let lv = _mm256_loadu_pd(l.as_ptr().add(4 * h));
                _mm256_sub_pd(_mm256_add_pd(sv, mv), lv)
            })
        }
    }
    #[inline(always)]
    fn decides_leaf(s: &Lanes, l: &Lanes) -> Option<usize> {
        use std::arch::x86_64::*;
        // SAFETY: as in `decides`.
        unsafe {
            Masked4::first_negative(|h| {
                let sv = _mm256_loadu_pd(s.as_ptr().add(4 * h));
                let lv = _mm256_loadu_pd(l.as_ptr().add(4 * h));
                _mm256_sub_pd(sv, lv)
            })
        }
    }
}

/// The lanes are taken 8 at a time by [`Masked`].
const _: () = assert!(POOL.is_multiple_of(8) && POOL <= 32);

/// The first lane `k` with `v(k)` below zero, if any: first the smallest value over the
/// lanes, in four independent running minima (minpd; a NaN lane is never below zero), then
/// the lane (`v` is evaluated again: cheaper than keeping the values).
#[inline(always)]
fn first_negative(v: impl Fn(usize) -> f64) -> Option<usize> {
    let mut acc = [f64::INFINITY; 4];
    for k in 0..POOL {
        let x = v(k);
        let a = &mut acc[k % 4];
        *a = if x < *a { x } else { *a };
    }
    let any = (acc[0] < 0.0) | (acc[1] < 0.0) | (acc[2] < 0.0) | (acc[3] < 0.0);
    if any {
        (0..POOL).find(|&k| v(k) < 0.0)
    } else {
        None
    }
}

impl Evaluator {
    /// Evaluates the block `arrs` (see the module docs) and writes one [`Evaluation`] per
    /// arrangement into `out`. Arrangements that do not share their anchors are evaluated
    /// one by one. With `threshold`, arrangements that can
    /// no longer reach it are pruned (sound for an exact top K). `cancel` is polled once per
    /// grid point: `Ok(false)` when it stopped the block (then `out` is incomplete), `Ok(true)`
    /// when the block is complete. Runs at the CPU's [`Level::detected`].
    #[allow(clippy::too_many_arguments)]
    pub fn evaluate_block(
        &self,
        arrs: &[Arrangement],
        algo: &mut dyn Feasibility,
        sc: &mut BlockScratch,
        threshold: Option<&AtomicU32>,
        out: &mut Vec<Evaluation>,
        cancel: &dyn Fn() -> bool,
    ) -> Result<bool, BlockError> {
        self.evaluate_block_at(Level::detected(), arrs, algo, sc, threshold, out, cancel)
    }

    /// [`Evaluator::evaluate_block`] with the walk and the tabulation compiled for `level`
    /// (lowered to what this CPU runs): the AVX2 copy on 4-wide vectors with the pool's
    /// lanes compared into a bit mask ([`Masked4`]), the AVX-512 one on 8-wide vectors with
    /// them compared into a mask register ([`Masked`]).
    /// The same operations in the same order (Rust never fuses or reorders floating-point
    /// arithmetic), so the same results and counters bit for bit at every level (the tests
    /// compare them).
    #[allow(clippy::too_many_arguments)]
    pub fn evaluate_block_at(
        &self,
        level: Level,
        arrs: &[Arrangement],
        algo: &mut dyn Feasibility,
        sc: &mut BlockScratch,
        threshold: Option<&AtomicU32>,
        out: &mut Vec<Evaluation>,
        cancel: &dyn Fn() -> bool,
    ) -> Result<bool, BlockError> {
        #[cfg(target_arch = "x86_64")]
        #[allow(unsafe_code)]
        match level.clamp() {
            // SAFETY: `clamp` keeps only a level this CPU runs.
            Level::Avx512 => unsafe {
                self.evaluate_block_avx512(arrs, algo, sc, threshold, out, cancel)
            },
            // SAFETY: as above.
            Level::Avx2 => unsafe {
                self.evaluate_block_avx2(arrs, algo, sc, threshold, out, cancel)
            },
            Level::Portable => {
                self.evaluate_block_body::<Scalar>(arrs, algo, sc, threshold, out, cancel)
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = level;
            self.evaluate_block_body::<Scalar>(arrs, algo, sc, threshold, out, cancel)
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[allow(clippy::too_many_arguments, unsafe_code)]
    unsafe fn evaluate_block_avx2(
        &self,
        arrs: &[Arrangement],
        algo: &mut dyn Feasibility,
        sc: &mut BlockScratch,
        threshold: Option<&AtomicU32>,
        out: &mut Vec<Evaluation>,
        cancel: &dyn Fn() -> bool,
    ) -> Result<bool, BlockError> {
        self.evaluate_block_body::<Masked4>(arrs, algo, sc, threshold, out, cancel)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512vl,avx512dq,avx512bw,avx512cd,avx2")]
    #[allow(clippy::too_many_arguments, unsafe_code)]
    unsafe fn evaluate_block_avx512(
        &self,
        arrs: &[Arrangement],
        algo: &mut dyn Feasibility,
        sc: &mut BlockScratch,
        threshold: Option<&AtomicU32>,
        out: &mut Vec<Evaluation>,
        cancel: &dyn Fn() -> bool,
    ) -> Result<bool, BlockError> {
        self.evaluate_block_body::<Masked>(arrs, algo, sc, threshold, out, cancel)
    }

    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn evaluate_block_body<K: Decide>(
        &self,
        arrs: &[Arrangement],
        algo: &mut dyn Feasibility,
        sc: &mut BlockScratch,
        threshold: Option<&AtomicU32>,
        out: &mut Vec<Evaluation>,
        cancel: &dyn Fn() -> bool,
    ) -> Result<bool, BlockError> {
        out.clear();
        if sc.eval_id != self.id() {
            // Tables of another robot, mode, grid or tolerance: never reused.
            let stats = sc.stats;
            *sc = BlockScratch::new(self);
            sc.stats = stats;
        }
        let b = arrs.len();
        let (nc, ne, np) = (sc.nc, sc.ne, sc.np);
        let uniform = arrs.iter().all(|a| {
            a.anchors == arrs[0].anchors
                && a.anchors.len() == nc
                && a.exits.len() == nc
                && a.exits.iter().all(|&e| e < ne)
                && a.anchors.iter().all(|&k| k < self.robot().anchors.len())
        });
        if b == 0 || !uniform {
            for (index, a) in arrs.iter().enumerate() {
                if cancel() {
                    return Ok(false);
                }
                algo.forget();
                let ev = self
                    .evaluate(a, algo, threshold)
                    .map_err(|source| BlockError { index, source })?;
                sc.stats.tests += ev.tested as u64;
                out.push(ev);
            }
            return Ok(true);
        }
        algo.forget();
        let anchors = &arrs[0].anchors;
        // The exits used at each depth; a new generation when they or the anchors change.
        let mut used = Vec::with_capacity(nc * ne);
        let mut used_off = Vec::with_capacity(nc + 1);
        used_off.push(0);
        let mut seen = vec![false; ne];
        for j in 0..nc {
            seen.fill(false);
            for a in arrs {
                seen[a.exits[j]] = true;
            }
            used.extend((0..ne).filter(|&e| seen[e]));
            used_off.push(used.len());
        }
        if sc.generation == 0
            || used != sc.used
            || used_off != sc.used_off
            || *anchors != sc.anchors
        {
            sc.generation += 1;
            sc.used = used;
            sc.used_off = used_off;
            sc.anchors.clone_from(anchors);
        }
        let key = sc.generation;
        sc.lcp.clear();
        sc.lcp.push(0);
        for w in arrs.windows(2) {
            let l = w[0]
                .exits
                .iter()
                .zip(&w[1].exits)
                .take_while(|(a, b)| a == b);
            sc.lcp.push(l.count());
        }
        sc.n_feasible.clear();
        sc.n_feasible.resize(b, 0);
        sc.tested.clear();
        sc.tested.resize(b, np as u32);
        sc.pruned.clear();
        sc.pruned.resize(b, false);
        let mut prob = *self.template();
        let prepared = self.prepared();
        let mut alive = b;
        // The block's relaxed root LP (see `root_lp`) at each point where the pool does not
        // decide the whole block: only after a point where no arrangement of the block was
        // feasible (feasible points come in clusters, and there the relaxation is feasible
        // too), and not within two points of an LP whose certificate did not hold (on the
        // built-in robot's unreduced `--shard 0/48`, 6.5 % of the LPs right after a failed
        // one succeed, 75 % of those after a successful one). Before it, the certificate
        // that decided the block at the previous point is tried. Each only adds a pool
        // entry that the root check must then accept: no answer depends on them.
        sc.lp.forget();
        let root_lp = algo.gives_certificates();
        let mut none_before = true;
        let mut carried: Option<Certificate> = None;
        let mut lp_failed_at: Option<usize> = None;
        for step in 0..np {
            let p = sc.order[step];
            if cancel() {
                return Ok(false);
            }
            let ne8 = sc.ne8;
            sc.amax.fill(0.0);
            // Whether some cable has zero length at this point (hardly ever: the walk then
            // checks every node's column).
            let mut any_zero = false;
            for j in 0..nc {
                for e in 0..ne {
                    let c = self.column(e, anchors[j], p);
                    sc.cols[j * ne + e] = c;
                    any_zero |= c.is_none();
                    let c = c.unwrap_or_else(Vector6::zeros);
                    for i in 0..6 {
                        let at = (j * 6 + i) * ne8 + e;
                        sc.cx[at] = c[i];
                        let a = &mut sc.amax[j * 6 + i];
                        *a = a.max(c[i].abs());
                    }
                }
            }
            let pool = p < sc.pooled;
            if pool && sc.key[p] != key {
                for k in 0..POOL {
                    let c = sc.certs[p * POOL + k];
                    sc.tabulate(self, p, k, c.as_ref());
                }
                sc.key[p] = key;
            }
            let tb = p * nc * ne;
            let mb = p * (nc + 1);
            sc.s[0] = [0.0; POOL];
            let mut found = false;
            // The pool entry that decides the whole block here, if any.
            let mut root = if pool { sc.root_decision::<K>(p) } else { None };
            if root.is_none() && pool && root_lp && !any_zero && b > 1 && none_before {
                if let Some(c) = carried
                    && root_holds(&c, self, sc)
                {
                    root = sc.insert_at_root::<K>(self, p, &c, &arrs[0].exits);
                }
                if root.is_none() && lp_failed_at.is_none_or(|f| step - f >= 3) {
                    sc.stats.root_lps += 1;
                    lp_failed_at = Some(step);
                    if let Some(c) = sc.lp.certificate(
                        self.template(),
                        self.tol(),
                        &sc.used,
                        &sc.used_off,
                        &sc.cols,
                        ne,
                        &sc.wrist,
                    ) && root_holds(&c, self, sc)
                    {
                        root = sc.insert_at_root::<K>(self, p, &c, &arrs[0].exits);
                        if root.is_some() {
                            sc.stats.root_lp_proofs += 1;
                            lp_failed_at = None;
                        }
                    }
                }
            }
            carried = root.and_then(|k| sc.certs[p * POOL + k]);
            let mut i = 0;
            while i < b {
                sc.clock += 1;
                let exits = &arrs[i].exits;
                // Prefix sums are valid up to the common prefix with the previous
                // arrangement, whose nodes were checked then.
                let mut d = sc.lcp[i];
                // Nodes deeper than this hold this arrangement alone: their bound is never
                // below its own sum (each term is at most its depth's largest), so only the
                // leaf is checked there (a node is only a shortcut to its leaves).
                let shared = if i + 1 < b { sc.lcp[i + 1] } else { 0 };
                let mut decided_at = None;
                if i == 0
                    && let Some(k) = root
                {
                    sc.stamp[p * POOL + k] = sc.clock;
                    decided_at = Some(0);
                }
                // The prefix sums of the current level, carried in registers: a level is
                // stored only where a later arrangement starts from it (depth ≤ `shared`:
                // the deeper ones hold this arrangement alone and are never read again).
                let mut s = sc.s[d];
                while decided_at.is_none() && d < nc {
                    let e = exits[d];
                    if any_zero && sc.cols[d * ne + e].is_none() {
                        // A zero-length cable: every arrangement with this prefix fails.
                        decided_at = Some(d + 1);
                        break;
                    }
                    d += 1;
                    if pool {
                        let t = &sc.t[tb + (d - 1) * ne + e];
                        for k in 0..POOL {
                            s[k] += t[k];
                        }
                        if d <= shared {
                            sc.s[d] = s;
                        }
                        let hit = if d == nc {
                            K::decides_leaf(&s, &sc.l[p])
                        } else if d <= shared {
                            K::decides(&s, &sc.m[mb + d], &sc.l[p])
                        } else {
                            None
                        };
                        if let Some(k) = hit {
                            sc.stamp[p * POOL + k] = sc.clock;
                            decided_at = Some(d);
                        }
                    }
                }
                if let Some(depth) = decided_at {
                    // This arrangement and the following ones that share its first
                    // `depth` exits are infeasible here.
                    let mut j = i;
                    loop {
                        if !sc.pruned[j] {
                            sc.stats.pool_hits += 1;
                        }
                        j += 1;
                        if j >= b || sc.lcp[j] < depth {
                            break;
                        }
                    }
                    i = j;
                    continue;
                }
                if !sc.pruned[i] {
                    for (j, &e) in exits.iter().enumerate() {
                        let c = sc.cols[j * ne + e].expect("checked along the walk");
                        prob.w_tp.set_column(j, &c);
                    }
                    // The algorithm's own ring of recent certificates would hold those of
                    // the previous arrangements at this point: the pool has them already.
                    algo.reset();
                    let feasible = if prepared {
                        algo.counts_at_prepared(&prob, self.tol(), i)
                    } else {
                        algo.counts_at(&prob, self.tol(), i)
                    }
                    .map_err(|source| BlockError { index: i, source })?;
                    if feasible {
                        sc.n_feasible[i] += 1;
                        found = true;
                    } else if pool && let Some(c) = algo.last_certificate() {
                        sc.insert(self, p, &c, exits);
                    }
                }
                i += 1;
            }
            none_before = !found;
            if let Some(th) = threshold {
                let th = th.load(Ordering::Relaxed);
                let remaining = (np - step - 1) as u32;
                for i in 0..b {
                    if !sc.pruned[i] && sc.n_feasible[i] + remaining < th {
                        sc.pruned[i] = true;
                        sc.tested[i] = step as u32 + 1;
                        alive -= 1;
                    }
                }
                if alive == 0 {
                    break;
                }
            }
        }
        for i in 0..b {
            sc.stats.tests += sc.tested[i] as u64;
            out.push(Evaluation {
                n_feasible: sc.n_feasible[i],
                tested: sc.tested[i],
                pruned: sc.pruned[i],
            });
        }
        Ok(true)
    }
}

/// Whether certificate `c` decides the whole block at the current point (each cable's
/// largest term over its depth's exits, [`SplitCert::term`]): the test a candidate from
/// [`RootLp`] passes before it may take a pool entry.
fn root_holds(c: &Certificate, eval: &Evaluator, sc: &BlockScratch) -> bool {
    let Some(sp) = SplitCert::new(c, eval.template(), eval.tol()) else {
        return false;
    };
    let mut sum = 0.0;
    for j in 0..sc.nc {
        let mut big = f64::NEG_INFINITY;
        for &e in &sc.used[sc.used_off[j]..sc.used_off[j + 1]] {
            let Some(w) = &sc.cols[j * sc.ne + e] else {
                return false;
            };
            let t = sp.term(w, &sc.wrist[j]);
            big = if t > big || t.is_nan() { t } else { big };
        }
        sum += big;
    }
    sum < sp.bound()
}

/// The grid points in serpentine order: x back and forth along each row, the rows back and
/// forth in each layer, so that consecutive points are neighbours (an arrangement's
/// certificate from the previous point holds more often: on `--shard 0/24`, 7.7 % fewer
/// full solves than in index order). Any order gives the same counts.
fn walk_order(divisions: [u32; 3], np: usize) -> Vec<usize> {
    (0..np)
        .map(|step| serpentine(divisions, np, step))
        .collect()
}

/// Point `step` of [`walk_order`] (the equilibrium mode walks the grid alike, point by
/// point); the index order when `np` is not the grid's size.
pub(crate) fn serpentine(divisions: [u32; 3], np: usize, step: usize) -> usize {
    let [nx, ny, nz] = divisions.map(|d| d as usize + 1);
    if nx * ny * nz != np {
        return step;
    }
    let (k, rem) = (step / (nx * ny), step % (nx * ny));
    let (jj, ii) = (rem / nx, rem % nx);
    let j = if k % 2 == 0 { jj } else { ny - 1 - jj };
    let row = k * ny + jj;
    let i = if row % 2 == 0 { ii } else { nx - 1 - ii };
    i + nx * (j + ny * k)
}

#[cfg(test)]
mod tests {
    use super::walk_order;

    /// The AVX-512 and AVX2 lane searches find the same pool entry as the scalar one, on
    /// lanes with ties, signed zeros, infinities, NaNs and values a rounding away from the
    /// bound (each where this CPU runs it).
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_masked_lane_search_is_the_scalar_one() {
        use super::{Decide, Lanes, Masked, Masked4, POOL, Scalar};
        use cablespace_cpu::Level;
        let (wide, narrow) = (
            Level::detected() >= Level::Avx512,
            Level::detected() >= Level::Avx2,
        );
        if !narrow {
            eprintln!("no AVX2 on this CPU: nothing to compare");
            return;
        }
        let specials = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            1.0 + f64::EPSILON,
            1.0 - f64::EPSILON / 2.0,
            1e300,
            -1e300,
        ];
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let draw = |next: &mut dyn FnMut() -> u64| -> Lanes {
            std::array::from_fn(|_| {
                let r = next();
                if r.is_multiple_of(3) {
                    specials[(r >> 8) as usize % specials.len()]
                } else {
                    ((r >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 4.0
                }
            })
        };
        let (mut hits, mut misses) = (0, 0);
        for _ in 0..200_000 {
            let (s, m, mut l) = (draw(&mut next), draw(&mut next), draw(&mut next));
            // Half the draws with most lanes at or just below their sum (`s + m − l` zero or
            // a rounding either side of it), a few left random; the other half with every
            // lane at zero but a rare random one, so that many nodes are not decided
            // whatever the number of lanes.
            let quiet = next().is_multiple_of(2);
            for k in 0..POOL {
                match next() % if quiet { 128 } else { 24 } {
                    0 => {}
                    1..8 => l[k] = s[k] + m[k],
                    _ if quiet => l[k] = s[k] + m[k],
                    _ => l[k] = (s[k] + m[k]) * (1.0 - f64::EPSILON) - f64::MIN_POSITIVE,
                }
            }
            let a = Scalar::decides(&s, &m, &l);
            assert_eq!(Masked4::decides(&s, &m, &l), a, "{s:?} {m:?} {l:?}");
            assert_eq!(Masked4::decides_leaf(&s, &l), Scalar::decides_leaf(&s, &l));
            if wide {
                assert_eq!(Masked::decides(&s, &m, &l), a, "{s:?} {m:?} {l:?}");
                assert_eq!(Masked::decides_leaf(&s, &l), Scalar::decides_leaf(&s, &l));
            }
            if a.is_some() {
                hits += 1;
            } else {
                misses += 1;
            }
        }
        assert!(hits > 1000 && misses > 1000, "{hits} hits, {misses} misses");
        // All lanes NaN or non-negative: no lane decides.
        let none: Lanes = std::array::from_fn(|k| if k % 2 == 0 { f64::NAN } else { 0.0 });
        assert_eq!(Masked4::decides_leaf(&none, &[0.0; POOL]), None);
        assert_eq!(Scalar::decides_leaf(&none, &[0.0; POOL]), None);
        if wide {
            assert_eq!(Masked::decides_leaf(&none, &[0.0; POOL]), None);
        }
    }

    /// The serpentine order visits every point once, each next to the one before.
    #[test]
    fn the_walk_visits_every_point_once_through_neighbours() {
        for d in [[10, 10, 10], [3, 4, 5], [0, 2, 1], [1, 0, 0], [0, 0, 0]] {
            let [nx, ny, nz] = d.map(|v: u32| v as usize + 1);
            let np = nx * ny * nz;
            let order = walk_order(d, np);
            let mut seen = vec![false; np];
            for &p in &order {
                assert!(!seen[p], "{d:?}: point {p} twice");
                seen[p] = true;
            }
            assert!(seen.iter().all(|&v| v), "{d:?}");
            let at = |p: usize| [p % nx, (p / nx) % ny, p / (nx * ny)];
            for w in order.windows(2) {
                let (a, b) = (at(w[0]), at(w[1]));
                let steps: usize = (0..3).map(|i| a[i].abs_diff(b[i])).sum();
                assert_eq!(steps, 1, "{d:?}: {a:?} then {b:?}");
            }
        }
        // A grid whose size does not match keeps the index order.
        assert_eq!(walk_order([1, 1, 1], 5), vec![0, 1, 2, 3, 4]);
    }
}
