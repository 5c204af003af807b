//! Problem generator for tests, property tests and the CLI agreement command: the default
//! robot (`robots/ls2n-psw.toml`, hard-coded here), random arrangements and poses,
//! near-boundary and degenerate cases, and [`agreement_run`], which compares algorithms
//! with `reference`.

use crate::algo::{Certificate, Feasibility, Stats, by_name, check_tensions};
use crate::fast::{FastSeidel, Variant};
use crate::problem::{Band, FeasibilityError, MAX_CABLES, Problem, Verdict};
use nalgebra::{Matrix3, SMatrix, Vector3, Vector6};

/// A small deterministic generator (SplitMix64).
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// Seeded generator.
    pub fn new(seed: u64) -> Self {
        Rng(seed ^ 0x9E37_79B9_7F4A_7C15)
    }
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Uniform in [a, b).
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }
    /// Uniform integer in 0..n (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    /// Fisher–Yates shuffle.
    pub fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            let j = self.below(i + 1);
            v.swap(i, j);
        }
    }
}

/// The default robot's data (docs/model.md §8, `crates/model/ls2n-psw.toml`), orientation R = I.
#[derive(Clone, Debug)]
pub struct Robot {
    /// Exit points a_j (F0).
    pub exits: Vec<[f64; 3]>,
    /// Anchor candidates b_k (F1).
    pub anchors: Vec<[f64; 3]>,
    /// Loops: (strand a, strand b) anchor indices.
    pub loops: Vec<(usize, usize)>,
    /// Single-cable anchor candidates.
    pub single_candidates: Vec<usize>,
    /// Moving mass (kg).
    pub mass: f64,
    /// Centre of mass (F1).
    pub com: [f64; 3],
    /// Gravity.
    pub gravity: [f64; 3],
    /// `Aᵀ / r_o`, the wheel-torque → sphere-moment map.
    pub wrist: Matrix3<f64>,
    /// Drum radius r_d.
    pub r_d: f64,
    /// External moment on the sphere m_e.
    pub external_moment: [f64; 3],
}

/// The wrist map `Aᵀ/r_o` of docs/model.md §4 for angles in degrees.
pub fn wrist_matrix(
    r_s: f64,
    r_o: f64,
    alpha_deg: f64,
    beta_deg: f64,
    gamma_deg: [f64; 3],
) -> Matrix3<f64> {
    let (a, b) = (alpha_deg.to_radians(), beta_deg.to_radians());
    let mut am = Matrix3::zeros();
    for (i, g) in gamma_deg.iter().enumerate() {
        let g = g.to_radians();
        let n = Vector3::new(a.sin() * g.cos(), a.sin() * g.sin(), a.cos());
        let e = Vector3::new(-g.sin(), g.cos(), 0.0);
        let v = e * b.cos() + n.cross(&e) * b.sin();
        let row = n.cross(&v) * r_s;
        for k in 0..3 {
            am[(i, k)] = row[k];
        }
    }
    am.transpose() / r_o
}

/// The default robot `ls2n-psw`.
pub fn default_robot() -> Robot {
    Robot {
        exits: vec![
            [1.70, 1.75, 3.90],
            [2.00, 1.45, 3.90],
            [-2.00, 1.45, 3.90],
            [-1.70, 1.75, 3.90],
            [-1.70, -1.75, 3.90],
            [-2.00, -1.45, 3.90],
            [2.00, -1.45, 3.90],
            [1.70, -1.75, 3.90],
        ],
        anchors: vec![
            [0.0000, 0.2000, 0.0500],
            [-0.0500, 0.1600, 0.0500],
            [-0.0300, 0.1200, -0.0500],
            [0.0300, 0.1200, -0.0500],
            [0.0500, 0.1600, 0.0500],
            [-0.1732, -0.1000, 0.0500],
            [-0.1136, -0.1233, 0.0500],
            [-0.0889, -0.0860, -0.0500],
            [-0.1189, -0.0340, -0.0500],
            [-0.1636, -0.0367, 0.0500],
            [0.1732, -0.1000, 0.0500],
            [0.1636, -0.0367, 0.0500],
            [0.1189, -0.0340, -0.0500],
            [0.0889, -0.0860, -0.0500],
            [0.1136, -0.1233, 0.0500],
        ],
        loops: vec![(2, 3), (7, 8), (12, 13)],
        single_candidates: vec![0, 1, 4, 5, 6, 9, 10, 11, 14],
        mass: 1.87,
        com: [0.0, 0.0, -0.05],
        gravity: [0.0, 0.0, -9.81],
        wrist: wrist_matrix(0.1, 0.03, 35.2644, 0.0, [90.0, 210.0, 330.0]),
        r_d: 0.02,
        external_moment: [0.0, 0.0, 0.0],
    }
}

/// A cable arrangement: cable i joins exit `exits[i]` and anchor `anchors[i]`; the first
/// `2 · loops` cables are the loops' strands (a, b), the rest single cables.
#[derive(Clone, Debug, PartialEq)]
pub struct Arrangement {
    /// Anchor index per cable.
    pub anchors: Vec<usize>,
    /// Exit index per cable.
    pub exits: Vec<usize>,
    /// Number of loops (their strands come first).
    pub loops: usize,
}

/// Feasibility mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mode {
    /// Plate only.
    Platform,
    /// Plate and wrist band with moment tolerance μ.
    Hybrid(f64),
}

impl Robot {
    /// A random arrangement with `singles` single cables (n = 6 + singles cables, at most
    /// the number of exits... extra cables reuse exits cyclically when n > exits).
    pub fn random_arrangement(&self, rng: &mut Rng, singles: usize) -> Arrangement {
        let mut anchors = Vec::new();
        for &(a, b) in &self.loops {
            anchors.push(a);
            anchors.push(b);
        }
        let mut cands = self.single_candidates.clone();
        rng.shuffle(&mut cands);
        let mut s: Vec<usize> = cands.into_iter().take(singles).collect();
        s.sort_unstable();
        anchors.extend(s);
        let n = anchors.len();
        let mut ex: Vec<usize> = (0..self.exits.len()).collect();
        rng.shuffle(&mut ex);
        let exits = (0..n).map(|i| ex[i % ex.len()]).collect();
        Arrangement {
            anchors,
            exits,
            loops: self.loops.len(),
        }
    }

    /// The problem at plate position `p` (R = I); `None` when a cable has zero length.
    pub fn problem(
        &self,
        arr: &Arrangement,
        p: [f64; 3],
        mode: Mode,
        t_min: f64,
        t_max: f64,
    ) -> Option<Problem> {
        let n = arr.anchors.len().min(MAX_CABLES);
        let mut w_tp = SMatrix::<f64, 6, MAX_CABLES>::zeros();
        let pv = Vector3::from(p);
        for i in 0..n {
            let a = Vector3::from(self.exits[arr.exits[i]]);
            let b = Vector3::from(self.anchors[arr.anchors[i]]);
            let l = a - pv - b;
            let len = l.norm();
            if len < 1e-9 {
                return None;
            }
            let u = l / len;
            let mo = b.cross(&u);
            for k in 0..3 {
                w_tp[(k, i)] = u[k];
                w_tp[(k + 3, i)] = mo[k];
            }
        }
        let g = Vector3::from(self.gravity) * self.mass;
        let c = Vector3::from(self.com);
        let mg = c.cross(&g);
        let wrench = -Vector6::new(g[0], g[1], g[2], mg[0], mg[1], mg[2]);
        let band = match mode {
            Mode::Platform => None,
            Mode::Hybrid(mu) => {
                let mut w_sw = SMatrix::<f64, 3, MAX_CABLES>::zeros();
                for i in 0..arr.loops.min(3) {
                    for k in 0..3 {
                        w_sw[(k, 2 * i)] = self.r_d * self.wrist[(k, i)];
                        w_sw[(k, 2 * i + 1)] = -self.r_d * self.wrist[(k, i)];
                    }
                }
                Some(Band {
                    w_sw,
                    offset: Vector3::from(self.external_moment),
                    mu,
                    r_d: self.r_d,
                })
            }
        };
        Some(Problem {
            n,
            w_tp,
            wrench,
            t_min,
            t_max,
            band,
        })
    }
}

/// The kinds of generated cases.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CaseKind {
    /// A point of a short random walk (consecutive points of one arrangement).
    Walk,
    /// Bisected to |s*| ≈ tol between a feasible and an infeasible point.
    NearBoundary,
    /// Identical columns, zero column, rank-deficient W, other n.
    Degenerate,
}

/// One generated case.
#[derive(Clone, Debug)]
pub struct Case {
    /// The problem.
    pub problem: Problem,
    /// Its kind.
    pub kind: CaseKind,
    /// True for the first case of a sequence (callers reset reuse state there).
    pub starts_sequence: bool,
}

const BOUNDS: [(f64, f64); 3] = [(1.0, 50.0), (0.0, 100.0), (5.0, 20.0)];
const MUS: [f64; 4] = [0.0, 0.01, 0.1, 1.0];

fn random_point(rng: &mut Rng) -> [f64; 3] {
    [
        rng.range(-2.0, 2.0),
        rng.range(-1.75, 1.75),
        rng.range(0.0, 4.0),
    ]
}

/// Generates cases deterministically from a seed: sequences of 8 walk points, then
/// near-boundary and degenerate cases mixed in (about 10 % each).
pub struct Generator {
    rng: Rng,
    robot: Robot,
    queue: Vec<Case>,
    bisect: FastSeidel,
    /// Boundary tolerance the near-boundary cases aim at.
    pub tol: f64,
}

impl Generator {
    /// A generator for the default robot.
    pub fn new(seed: u64, tol: f64) -> Self {
        Generator {
            rng: Rng::new(seed),
            robot: default_robot(),
            queue: Vec::new(),
            bisect: FastSeidel::new(Variant::General),
            tol,
        }
    }

    fn setting(&mut self) -> (Mode, f64, f64) {
        let (a, b) = BOUNDS[self.rng.below(BOUNDS.len())];
        let mode = if self.rng.below(3) == 0 {
            Mode::Platform
        } else {
            Mode::Hybrid(MUS[self.rng.below(MUS.len())])
        };
        (mode, a, b)
    }

    fn refill(&mut self) {
        let k = self.rng.below(10);
        if k == 0 {
            self.near_boundary();
        } else if k == 1 {
            self.degenerate();
        }
        if self.queue.is_empty() {
            self.walk();
        }
    }

    fn walk(&mut self) {
        let arr = self.robot.random_arrangement(&mut self.rng, 2);
        let (mode, a, b) = self.setting();
        let mut p = random_point(&mut self.rng);
        let step = self.rng.range(0.02, 0.4);
        let dir = [
            self.rng.range(-1.0, 1.0),
            self.rng.range(-1.0, 1.0),
            self.rng.range(-1.0, 1.0),
        ];
        let mut first = true;
        for _ in 0..8 {
            if let Some(pr) = self.robot.problem(&arr, p, mode, a, b) {
                self.queue.push(Case {
                    problem: pr,
                    kind: CaseKind::Walk,
                    starts_sequence: first,
                });
                first = false;
            }
            for k in 0..3 {
                p[k] += step * dir[k];
            }
        }
        self.queue.reverse();
    }

    fn near_boundary(&mut self) {
        for _ in 0..20 {
            let arr = self.robot.random_arrangement(&mut self.rng, 2);
            let (mode, a, b) = self.setting();
            let (p0, p1) = (random_point(&mut self.rng), random_point(&mut self.rng));
            let (Some(q0), Some(q1)) = (
                self.robot.problem(&arr, p0, mode, a, b),
                self.robot.problem(&arr, p1, mode, a, b),
            ) else {
                continue;
            };
            let (Ok(s0), Ok(s1)) = (self.bisect.margin(&q0), self.bisect.margin(&q1)) else {
                continue;
            };
            let straddles = (s0 > 0.0 && s1 < 0.0 && s1.is_finite())
                || (s1 > 0.0 && s0 < 0.0 && s0.is_finite());
            if !straddles {
                continue;
            }
            let (mut f, mut i) = if s0 > 0.0 { (p0, p1) } else { (p1, p0) };
            let target = if self.rng.below(2) == 0 {
                self.tol
            } else {
                -self.tol
            };
            let mut best = None;
            for _ in 0..60 {
                let m = [
                    0.5 * (f[0] + i[0]),
                    0.5 * (f[1] + i[1]),
                    0.5 * (f[2] + i[2]),
                ];
                let Some(q) = self.robot.problem(&arr, m, mode, a, b) else {
                    break;
                };
                let Ok(s) = self.bisect.margin(&q) else {
                    break;
                };
                best = Some(q);
                if (s - target).abs() < 0.3 * self.tol {
                    break;
                }
                if s > target {
                    f = m;
                } else {
                    i = m;
                }
            }
            if let Some(q) = best {
                self.queue.push(Case {
                    problem: q,
                    kind: CaseKind::NearBoundary,
                    starts_sequence: true,
                });
                return;
            }
        }
    }

    fn degenerate(&mut self) {
        let singles = [0usize, 1, 2, 3, 4][self.rng.below(5)];
        let arr = self.robot.random_arrangement(&mut self.rng, singles);
        let (mode, a, b) = self.setting();
        let p = random_point(&mut self.rng);
        let Some(mut q) = self.robot.problem(&arr, p, mode, a, b) else {
            return;
        };
        let n = q.n;
        match self.rng.below(5) {
            0 => {
                // two identical columns
                let (i, j) = (self.rng.below(n), self.rng.below(n));
                let c = q.w_tp.column(i).into_owned();
                q.w_tp.set_column(j, &c);
            }
            1 => {
                // a zero column
                let j = self.rng.below(n);
                q.w_tp.set_column(j, &Vector6::zeros());
            }
            2 | 3 => {
                // rank deficient: all anchors at one point b (moment block of rank 2)
                let b = Vector3::new(0.0, 0.1, -0.05);
                for j in 0..n {
                    let u = Vector3::new(q.w_tp[(0, j)], q.w_tp[(1, j)], q.w_tp[(2, j)]);
                    let mo = b.cross(&u);
                    for k in 0..3 {
                        q.w_tp[(k + 3, j)] = mo[k];
                    }
                }
                if self.rng.below(2) == 0 {
                    // consistent: w = W t0 for a t0 inside the box
                    let mut t0 = crate::Tensions::zeros();
                    for j in 0..n {
                        t0[j] = self.rng.range(q.t_min, q.t_max);
                    }
                    q.wrench = q.w_tp * t0;
                }
            }
            _ => {
                // nearly parallel cables
                let (i, j) = (self.rng.below(n), self.rng.below(n));
                let c = q.w_tp.column(i).into_owned();
                let mut d = c;
                for k in 0..6 {
                    d[k] += 1e-7 * self.rng.range(-1.0, 1.0);
                }
                q.w_tp.set_column(j, &d);
            }
        }
        self.queue.push(Case {
            problem: q,
            kind: CaseKind::Degenerate,
            starts_sequence: true,
        });
    }

    /// The next case.
    pub fn next_case(&mut self) -> Case {
        loop {
            if let Some(c) = self.queue.pop() {
                return c;
            }
            self.refill();
        }
    }
}

/// Per-algorithm results of an [`agreement_run`].
#[derive(Clone, Debug, Default)]
pub struct AlgorithmReport {
    /// Algorithm name.
    pub name: String,
    /// Cases where counts/verdict contradict `reference` outside the boundary zone.
    pub disagreements: u64,
    /// Margins differing from the reference's by more than 1e-6 (relative to max(1, |s|)).
    pub margin_mismatches: u64,
    /// NaN anywhere in an answer.
    pub nans: u64,
    /// Invalid tensions or certificates returned by `solve`.
    pub invalid_outputs: u64,
    /// Errors returned.
    pub errors: u64,
    /// Certificates returned by `solve` for infeasible points.
    pub certificates: u64,
    /// The algorithm's counters.
    pub stats: Stats,
    /// A few descriptions of failures.
    pub examples: Vec<String>,
}

/// The result of an [`agreement_run`].
#[derive(Clone, Debug, Default)]
pub struct AgreementReport {
    /// Cases generated.
    pub cases: u64,
    /// Cases the reference could not decide (skipped).
    pub reference_errors: u64,
    /// Reference verdict counts: feasible, infeasible, boundary.
    pub reference_verdicts: [u64; 3],
    /// Cases per kind: walk, near-boundary, degenerate.
    pub kinds: [u64; 3],
    /// One report per algorithm.
    pub algorithms: Vec<AlgorithmReport>,
}

impl AgreementReport {
    /// Whether no algorithm disagreed, mismatched, produced NaN or invalid output.
    pub fn ok(&self) -> bool {
        self.algorithms.iter().all(|a| {
            a.disagreements == 0
                && a.margin_mismatches == 0
                && a.nans == 0
                && a.invalid_outputs == 0
                && a.errors == 0
        })
    }
}

impl AgreementReport {
    /// Adds the counts of `other` (a run of the same algorithms, e.g. another block of
    /// cases) to this report; keeps at most 5 examples per algorithm.
    pub fn absorb(&mut self, other: &AgreementReport) {
        self.cases += other.cases;
        self.reference_errors += other.reference_errors;
        for k in 0..3 {
            self.reference_verdicts[k] += other.reference_verdicts[k];
            self.kinds[k] += other.kinds[k];
        }
        for (a, b) in self.algorithms.iter_mut().zip(&other.algorithms) {
            a.disagreements += b.disagreements;
            a.margin_mismatches += b.margin_mismatches;
            a.nans += b.nans;
            a.invalid_outputs += b.invalid_outputs;
            a.errors += b.errors;
            a.certificates += b.certificates;
            a.stats += b.stats;
            let room = 5usize.saturating_sub(a.examples.len());
            a.examples.extend(b.examples.iter().take(room).cloned());
        }
    }
}

impl std::fmt::Display for AgreementReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "{} cases (walk {}, near-boundary {}, degenerate {}), reference: {} feasible, {} infeasible, {} boundary, {} errors",
            self.cases,
            self.kinds[0],
            self.kinds[1],
            self.kinds[2],
            self.reference_verdicts[0],
            self.reference_verdicts[1],
            self.reference_verdicts[2],
            self.reference_errors
        )?;
        for a in &self.algorithms {
            writeln!(
                f,
                "  {:<16} disagreements {} margin mismatches {} NaN {} invalid {} errors {} certificates {} | tests {} feasible hits {} certificate hits {} full {} fallbacks {}",
                a.name,
                a.disagreements,
                a.margin_mismatches,
                a.nans,
                a.invalid_outputs,
                a.errors,
                a.certificates,
                a.stats.tests,
                a.stats.feasible_hits,
                a.stats.infeasible_hits,
                a.stats.full_solves,
                a.stats.fallbacks
            )?;
            for e in &a.examples {
                writeln!(f, "    {e}")?;
            }
        }
        Ok(())
    }
}

/// Compare `algorithms` (registry names; empty = all but `reference`) with `reference` on
/// `cases` generated cases from `seed`, at boundary tolerance `tol`. Every algorithm runs
/// `counts` (on the sequence, with `reset` at sequence starts), `verdict`, `margin` and
/// `solve` on each case. Reference errors (no verdict) skip the case.
pub fn agreement_run(
    cases: usize,
    seed: u64,
    algorithms: &[&str],
    tol: f64,
) -> Result<AgreementReport, FeasibilityError> {
    let names: Vec<&str> = if algorithms.is_empty() {
        crate::registry()
            .iter()
            .map(|a| a.name)
            .filter(|n| *n != "reference")
            .collect()
    } else {
        algorithms.to_vec()
    };
    let mut algs: Vec<Box<dyn Feasibility>> =
        names.iter().map(|n| by_name(n)).collect::<Result<_, _>>()?;
    let mut reference = by_name("reference")?;
    let mut rep = AgreementReport {
        algorithms: names
            .iter()
            .map(|n| AlgorithmReport {
                name: n.to_string(),
                ..Default::default()
            })
            .collect(),
        ..Default::default()
    };
    let mut generator = Generator::new(seed, tol);
    for _ in 0..cases {
        let case = generator.next_case();
        let p = &case.problem;
        rep.cases += 1;
        rep.kinds[case.kind as usize] += 1;
        if case.starts_sequence {
            for a in algs.iter_mut() {
                a.reset();
            }
        }
        let s_ref = match reference.margin(p) {
            Ok(s) => s,
            Err(_) => {
                rep.reference_errors += 1;
                // still run the algorithms' counts to keep sequences intact
                for a in algs.iter_mut() {
                    let _ = a.counts(p, tol);
                }
                continue;
            }
        };
        let v_ref = Verdict::from_margin(s_ref, tol);
        rep.reference_verdicts[match v_ref {
            Verdict::Feasible => 0,
            Verdict::Infeasible => 1,
            Verdict::Boundary => 2,
        }] += 1;
        let zone = 1e-6 * s_ref.abs().max(1.0);
        for (a, r) in algs.iter_mut().zip(rep.algorithms.iter_mut()) {
            let fail = |r: &mut AlgorithmReport, what: String| {
                if r.examples.len() < 5 {
                    r.examples.push(format!(
                        "{what} (s_ref = {s_ref:e}, kind {:?}, n {}, band {})",
                        case.kind,
                        p.n,
                        p.band.is_some()
                    ));
                }
            };
            match a.counts(p, tol) {
                Ok(c) => {
                    let must = s_ref > -0.5 * tol + zone;
                    let mustnt = s_ref < -1.5 * tol - zone;
                    if (must && !c) || (mustnt && c) {
                        r.disagreements += 1;
                        fail(r, format!("counts = {c}"));
                    }
                }
                Err(e) => {
                    r.errors += 1;
                    fail(r, format!("counts error {e}"));
                }
            }
            match a.verdict(p, tol) {
                Ok(v) => {
                    let clear = s_ref.abs() > 2.0 * tol + zone;
                    if (clear && v != v_ref)
                        || matches!(
                            (v, v_ref),
                            (Verdict::Feasible, Verdict::Infeasible)
                                | (Verdict::Infeasible, Verdict::Feasible)
                        )
                    {
                        r.disagreements += 1;
                        fail(r, format!("verdict {v:?} vs {v_ref:?}"));
                    }
                }
                Err(e) => {
                    r.errors += 1;
                    fail(r, format!("verdict error {e}"));
                }
            }
            match a.margin(p) {
                Ok(s) => {
                    if s.is_nan() {
                        r.nans += 1;
                        fail(r, "margin NaN".into());
                    } else if s.is_finite() != s_ref.is_finite()
                        || (s.is_finite() && (s - s_ref).abs() > 1e-6 * s_ref.abs().max(1.0))
                    {
                        r.margin_mismatches += 1;
                        fail(r, format!("margin {s:e}"));
                    }
                }
                Err(e) => {
                    r.errors += 1;
                    fail(r, format!("margin error {e}"));
                }
            }
            match a.solve(p, tol) {
                Ok(o) => {
                    if o.margin.is_some_and(f64::is_nan) {
                        r.nans += 1;
                    }
                    if let Some(t) = &o.tensions {
                        if t.iter().any(|v| v.is_nan()) {
                            r.nans += 1;
                        }
                        if let Err(e) = check_tensions(p, t, tol, 1e-6 * p.t_max.max(1.0)) {
                            r.invalid_outputs += 1;
                            fail(r, format!("bad tensions: {e}"));
                        }
                    }
                    if let Some(c) = &o.certificate {
                        r.certificates += 1;
                        if !c.is_valid(p, tol) {
                            r.invalid_outputs += 1;
                            fail(r, "bad certificate".into());
                        }
                    }
                    if o.verdict.counts() && o.tensions.is_none() {
                        r.invalid_outputs += 1;
                        fail(r, "counting point without tensions".into());
                    }
                }
                Err(e) => {
                    r.errors += 1;
                    fail(r, format!("solve error {e}"));
                }
            }
        }
    }
    for (a, r) in algs.iter().zip(rep.algorithms.iter_mut()) {
        r.stats = a.stats();
    }
    Ok(rep)
}

/// The infeasible `n = 8` cases (walk and near-boundary ones) among `cases` generated from
/// `seed`, each with the certificate `seidel2-reuse` answered with
/// ([`Feasibility::last_certificate`]).
pub fn certified_cases(seed: u64, tol: f64, cases: usize) -> Vec<(Problem, Certificate)> {
    let mut generator = Generator::new(seed, tol);
    let mut fast = FastSeidel::new(Variant::R2Reuse);
    let mut out = Vec::new();
    for _ in 0..cases {
        let case = generator.next_case();
        if case.starts_sequence {
            fast.reset();
        }
        let p = case.problem;
        if p.n != 8 || case.kind == CaseKind::Degenerate {
            continue;
        }
        if fast.counts(&p, tol) == Ok(false)
            && let Some(c) = fast.last_certificate()
        {
            out.push((p, c));
        }
    }
    out
}

/// `p` with its column `j` replaced by column `i` of `donor` (plate and, in hybrid mode,
/// wrist column).
pub fn swap_column(p: &Problem, donor: &Problem, j: usize, i: usize) -> Problem {
    let mut q = *p;
    q.w_tp.set_column(j, &donor.w_tp.column(i).into_owned());
    if let (Some(bq), Some(bd)) = (q.band.as_mut(), donor.band.as_ref()) {
        bq.w_sw.set_column(j, &bd.w_sw.column(i).into_owned());
    }
    q
}
