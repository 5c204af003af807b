//! Feasibility problems of a robot for tests, benches and `cablespace bench agreement`:
//! random arrangements and poses, near-boundary and degenerate cases, all built by the
//! model (`cablespace-model` through [`Evaluator`]), for any robot config.

use crate::eval::Evaluator;
use cablespace_feasibility::{Case, CaseKind, FastSeidel, Feasibility, Problem, Tensions, Variant};
use cablespace_model::{Arrangement, Mode, Robot};
use nalgebra::{Vector3, Vector6};

/// The cases' generator (SplitMix64, from the model's generators).
pub use cablespace_model::rng::SplitMix64 as Rng;

/// Generates cases of one robot deterministically from a seed: sequences of 8 points of a
/// random walk of a random arrangement, with near-boundary and degenerate cases mixed in
/// (about 10 % each). Each sequence is in one of the `modes`, and is given either in the
/// units the search uses ([`Evaluator`]) or in SI units (newtons, metres), at random, so
/// that the algorithms' own change of units is exercised too.
pub struct Generator {
    rng: Rng,
    evals: Vec<Evaluator>,
    n_arrangements: u64,
    queue: Vec<Case>,
    bisect: FastSeidel,
    /// Present every case in SI units (`Some(true)`), in the search's (`Some(false)`), or
    /// either at random (`None`, the default).
    pub si: Option<bool>,
    /// Boundary tolerance the near-boundary cases aim at (a fraction of t_max).
    pub tol: f64,
}

impl Generator {
    /// A generator for `robot` in `modes` (at least one).
    pub fn new(robot: &Robot, modes: &[Mode], seed: u64, tol: f64) -> Generator {
        assert!(!modes.is_empty(), "at least one mode");
        Generator {
            rng: Rng::new(seed),
            evals: modes
                .iter()
                .map(|&m| Evaluator::new(robot, m, &robot.workspace.grid, tol))
                .collect(),
            n_arrangements: robot.arrangements().count(),
            queue: Vec::new(),
            bisect: FastSeidel::new(Variant::General),
            si: None,
            tol,
        }
    }

    /// A random point of the workspace box.
    fn point(&mut self, e: usize) -> Vector3<f64> {
        let g = self.evals[e].grid();
        let (lo, hi) = (g.min, g.max);
        Vector3::new(
            self.rng.range(lo.x, hi.x),
            self.rng.range(lo.y, hi.y),
            self.rng.range(lo.z, hi.z),
        )
    }

    fn arrangement(&mut self, e: usize) -> Arrangement {
        let id = self.rng.next_u64() % self.n_arrangements;
        self.evals[e].robot().arrangement(id).expect("id in range")
    }

    /// The problem of `arr` with the plate at `x` (in the evaluator's units), `None` for a
    /// zero-length cable.
    fn problem(&self, e: usize, arr: &Arrangement, x: &Vector3<f64>) -> Option<Problem> {
        let ev = &self.evals[e];
        let mut p = *ev.template();
        ev.fill_at(&mut p, arr, x).then_some(p)
    }

    /// `p` in SI units when `si`.
    fn presented(&self, e: usize, p: Problem, si: bool) -> Problem {
        if !si {
            return p;
        }
        self.evals[e].in_si(&p)
    }

    fn refill(&mut self) {
        let k = self.rng.below(10);
        let e = self.rng.below(self.evals.len());
        let si = self.si.unwrap_or_else(|| self.rng.below(2) == 0);
        if k == 0 {
            self.near_boundary(e, si);
        } else if k == 1 {
            self.degenerate(e, si);
        }
        if self.queue.is_empty() {
            self.walk(e, si);
        }
    }

    fn walk(&mut self, e: usize, si: bool) {
        let arr = self.arrangement(e);
        let mut x = self.point(e);
        let size = {
            let g = self.evals[e].grid();
            (g.max - g.min).norm().max(1e-300)
        };
        let step = self.rng.range(0.005, 0.1) * size;
        let dir = Vector3::new(
            self.rng.range(-1.0, 1.0),
            self.rng.range(-1.0, 1.0),
            self.rng.range(-1.0, 1.0),
        );
        let mut first = true;
        for _ in 0..8 {
            if let Some(p) = self.problem(e, &arr, &x) {
                self.queue.push(Case {
                    problem: self.presented(e, p, si),
                    kind: CaseKind::Walk,
                    starts_sequence: first,
                });
                first = false;
            }
            x += step * dir;
        }
        self.queue.reverse();
    }

    fn near_boundary(&mut self, e: usize, si: bool) {
        for _ in 0..20 {
            let arr = self.arrangement(e);
            let (x0, x1) = (self.point(e), self.point(e));
            let (Some(q0), Some(q1)) = (self.problem(e, &arr, &x0), self.problem(e, &arr, &x1))
            else {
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
            let (mut f, mut i) = if s0 > 0.0 { (x0, x1) } else { (x1, x0) };
            let delta = self.tol * q0.t_max;
            let target = if self.rng.below(2) == 0 {
                delta
            } else {
                -delta
            };
            let mut best = None;
            for _ in 0..60 {
                let m = 0.5 * (f + i);
                let Some(q) = self.problem(e, &arr, &m) else {
                    break;
                };
                let Ok(s) = self.bisect.margin(&q) else {
                    break;
                };
                best = Some(q);
                if (s - target).abs() < 0.3 * delta {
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
                    problem: self.presented(e, q, si),
                    kind: CaseKind::NearBoundary,
                    starts_sequence: true,
                });
                return;
            }
        }
    }

    fn degenerate(&mut self, e: usize, si: bool) {
        let arr = self.arrangement(e);
        let x = self.point(e);
        let Some(mut q) = self.problem(e, &arr, &x) else {
            return;
        };
        let n = q.n;
        match self.rng.below(6) {
            0 => {
                // two identical cables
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
                // rank deficient: every anchor at one point b (moment block of rank 2)
                let arm = (0..n)
                    .map(|j| q.w_tp.fixed_view::<3, 1>(3, j).amax())
                    .fold(0.0, f64::max);
                let b = Vector3::new(0.0, 0.5, -0.25) * arm;
                for j in 0..n {
                    let u = Vector3::new(q.w_tp[(0, j)], q.w_tp[(1, j)], q.w_tp[(2, j)]);
                    let mo = b.cross(&u);
                    for k in 0..3 {
                        q.w_tp[(k + 3, j)] = mo[k];
                    }
                }
                if self.rng.below(2) == 0 {
                    // consistent: w = W t0 for a t0 inside the box
                    let mut t0 = Tensions::zeros();
                    for j in 0..n {
                        t0[j] = self.rng.range(q.t_min, q.t_max);
                    }
                    q.wrench = q.w_tp * t0;
                }
            }
            4 => {
                // fewer cables: the last one or two dropped
                let m = n.saturating_sub(1 + self.rng.below(2)).max(1);
                for j in m..n {
                    q.w_tp.set_column(j, &Vector6::zeros());
                    if let Some(b) = q.band.as_mut() {
                        b.w_sw.set_column(j, &Vector3::zeros());
                    }
                }
                q.n = m;
            }
            _ => {
                // nearly parallel cables
                let (i, j) = (self.rng.below(n), self.rng.below(n));
                let mut d = q.w_tp.column(i).into_owned();
                for k in 0..6 {
                    d[k] += 1e-7 * self.rng.range(-1.0, 1.0) * d.amax();
                }
                q.w_tp.set_column(j, &d);
            }
        }
        self.queue.push(Case {
            problem: self.presented(e, q, si),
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
