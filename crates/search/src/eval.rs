//! From a robot, an arrangement and a grid point to a feasibility [`Problem`].
//!
//! Every cable of every arrangement joins one of n_e exits to one of n_a anchors, so at a
//! grid point there are only n_e·n_a distinct W_TP columns (120 for the default robot).
//! [`Evaluator`] tabulates them once per grid point and shares them across all arrangements:
//! building W_TP for an arrangement is then a gather of n_c columns.

use cablespace_feasibility::{
    Band, Feasibility, FeasibilityError, MAX_CABLES, Problem, Units, check_problem_fast,
    length_unit, pow2_near,
};
use cablespace_model::{Arrangement, Grid, Mode, Robot};
use nalgebra::{SMatrix, Vector3, Vector6};
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};

/// Source of [`Evaluator`] identities.
static NEXT_ID: AtomicU64 = AtomicU64::new(1);

/// Largest column table kept in memory (bytes); bigger grids compute columns on the fly.
pub const MAX_TABLE_BYTES: usize = 192 << 20;

/// Tabulated W_TP columns and the fixed parts of the problem, for one robot, mode and grid.
#[derive(Debug, Clone)]
pub struct Evaluator {
    robot: Robot,
    mode: Mode,
    grid: Grid,
    /// The boundary tolerance: a fraction of t_max.
    tol: f64,
    /// The units the problems are built in (docs/model.md §5: a problem and its rescaled copy
    /// have the same verdicts; the algorithms' thresholds are made for unit scale).
    units: Units,
    n_anchors: usize,
    /// `(point · n_a + anchor) · n_e + exit` → column; `None` for a zero-length cable.
    /// Point-major, exit-fastest: the block walk ([`crate::block`]) reads at each point the
    /// columns of its n_c anchors to every exit, n_c runs of n_e neighbours in one point's
    /// slice, and the walk's next point is mostly the next slice (point-fastest, each of the
    /// n_c·n_e reads was a cache miss: 5 % of the default search).
    table: Option<Vec<Option<Vector6<f64>>>>,
    template: Problem,
    /// Whether every problem of the template and the table's columns is valid and in units
    /// of one, shown once here ([`Evaluator::prepared`]).
    prepared: bool,
    /// Unique per construction (clones share it: same contents): what a
    /// [`crate::BlockScratch`] was built for.
    id: u64,
}

/// The result of one arrangement over the grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Evaluation {
    /// N_S, feasible points (those that count: s* > −tol).
    pub n_feasible: u32,
    /// Grid points tested before the evaluation ended (all of them unless pruned).
    pub tested: u32,
    /// Whether the evaluation stopped early because the arrangement cannot enter the top K.
    pub pruned: bool,
}

impl Evaluator {
    /// Tabulates the columns for `robot` on `grid` in `mode` with boundary tolerance `tol`
    /// (a fraction of t_max: points with |s*| < tol·t_max are boundary points).
    ///
    /// The problems are built in the robot's units ([`Units`]): tensions and forces divided
    /// by the power of two F nearest t_max, moment arms by a power of two L when the plate's
    /// size is far from 1 m. Margins are converted back to newtons by the callers
    /// ([`Evaluator::units`]).
    pub fn new(robot: &Robot, mode: Mode, grid: &Grid, tol: f64) -> Evaluator {
        let units = robot_units(robot);
        let il = 1.0 / units.length;
        let n_exits = robot.exits.len();
        let n_anchors = robot.anchors.len();
        let entries = grid.len() * n_exits * n_anchors;
        let bytes = entries * std::mem::size_of::<Option<Vector6<f64>>>();
        let table = (bytes <= MAX_TABLE_BYTES).then(|| {
            let mut t = Vec::with_capacity(entries);
            for p in grid.points() {
                for a in 0..n_anchors {
                    t.extend(
                        (0..n_exits).map(|e| robot.cable_column(e, a, &p).map(|c| arms(c, il))),
                    );
                }
            }
            t
        });
        let n = robot.cable_count();
        let band = match mode {
            // Equilibrium mode solves its own problem (cablespace-equilibrium); the template
            // is the platform one.
            Mode::Platform | Mode::Equilibrium => None,
            Mode::Hybrid => {
                let mut w_sw = SMatrix::<f64, 3, MAX_CABLES>::zeros();
                for i in 0..n {
                    w_sw.set_column(i, &robot.wrist_column(i));
                }
                Some(Band {
                    w_sw,
                    offset: robot.external_moment_f0(),
                    mu: robot.wrist.moment_tolerance,
                    r_d: robot.wrist.drum_radius,
                })
            }
        };
        let template = Problem {
            n,
            w_tp: SMatrix::zeros(),
            wrench: -robot.gravity_wrench(),
            t_min: robot.tension_min,
            t_max: robot.tension_max,
            band,
        }
        .in_units(units);
        let always: Vec<usize> = robot.loops.iter().flatten().copied().collect();
        let prepared = table
            .as_ref()
            .is_some_and(|t| prepared(t, &template, tol, (n_anchors, n_exits), &always));
        Evaluator {
            robot: robot.clone(),
            mode,
            grid: grid.clone(),
            tol,
            units,
            n_anchors,
            table,
            template,
            prepared,
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
        }
    }

    /// Whether the problems the block walk builds (the template with W_TP columns of the
    /// table) are all valid for the algorithms, shown once: every column finite (a problem
    /// of finite columns and a valid template passes `check_problem`, hence its fast form),
    /// the template valid, the tolerance finite and ≥ 0, and every problem in units of one
    /// ([`cablespace_feasibility::Units::is_one`]). The walk then calls
    /// [`Feasibility::counts_at_prepared`], which skips the per-test check.
    pub fn prepared(&self) -> bool {
        self.prepared
    }

    /// The identity of this evaluator (shared by its clones).
    pub fn id(&self) -> u64 {
        self.id
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// The boundary tolerance, a fraction of t_max (what the algorithms get).
    pub fn tol(&self) -> f64 {
        self.tol
    }

    /// The boundary tolerance on s* in newtons (`tol · t_max`).
    pub fn tol_newtons(&self) -> f64 {
        self.tol * self.robot.tension_max
    }

    /// The units of the problems: a margin of the algorithms times `units().force` is in N.
    pub fn units(&self) -> Units {
        self.units
    }

    /// A problem of this evaluator ([`Evaluator::template`], [`Evaluator::fill`]) in SI
    /// units (N, m): for callers that read its tensions (exact, powers of two).
    pub fn in_si(&self, p: &Problem) -> Problem {
        if self.units.is_one() {
            return *p;
        }
        p.in_units(Units {
            force: 1.0 / self.units.force,
            length: 1.0 / self.units.length,
        })
    }

    /// The problem with everything but W_TP filled in.
    pub fn template(&self) -> &Problem {
        &self.template
    }

    /// Writes W_TP of arrangement `arr` at grid point `point` into `p`. Returns `false` when a
    /// cable has zero length there (the pose is infeasible, docs/model.md §3).
    #[inline]
    pub fn fill(&self, p: &mut Problem, arr: &Arrangement, point: usize) -> bool {
        match &self.table {
            Some(table) => {
                for (i, (&e, &a)) in arr.exits.iter().zip(&arr.anchors).enumerate() {
                    match table[self.at(e, a, point)] {
                        Some(c) => p.w_tp.set_column(i, &c),
                        None => return false,
                    }
                }
                true
            }
            None => {
                let x = self.grid.point(point);
                self.fill_at(p, arr, &x)
            }
        }
    }

    /// The W_TP column of a cable from exit `exit` to anchor `anchor` at grid point `point`;
    /// `None` for a zero-length cable.
    #[inline]
    pub fn column(&self, exit: usize, anchor: usize, point: usize) -> Option<Vector6<f64>> {
        match &self.table {
            Some(table) => table[self.at(exit, anchor, point)],
            None => self
                .robot
                .cable_column(exit, anchor, &self.grid.point(point))
                .map(|c| arms(c, 1.0 / self.units.length)),
        }
    }

    /// The index in the column table of the cable from `exit` to `anchor` at grid point
    /// `point` (the layout of [`Evaluator::new`]'s loops).
    #[inline]
    fn at(&self, exit: usize, anchor: usize, point: usize) -> usize {
        (point * self.n_anchors + anchor) * self.robot.exits.len() + exit
    }

    /// Writes W_TP of arrangement `arr` with the plate at `x` into `p` (any point, not only
    /// grid points). Returns `false` for a zero-length cable.
    pub fn fill_at(&self, p: &mut Problem, arr: &Arrangement, x: &Vector3<f64>) -> bool {
        for (i, (&e, &a)) in arr.exits.iter().zip(&arr.anchors).enumerate() {
            match self.robot.cable_column(e, a, x) {
                Some(c) => p.w_tp.set_column(i, &arms(c, 1.0 / self.units.length)),
                None => return false,
            }
        }
        true
    }

    /// N_S of one arrangement with algorithm `algo`, in grid order (so that certificates
    /// carry from point to point, and, with the grid point as slot of
    /// [`Feasibility::counts_at`], from one call to the next for the same point). The search
    /// itself evaluates blocks of arrangements ([`Evaluator::evaluate_block`]), with the same
    /// answers. With `threshold`, stops as soon as the arrangement can no longer reach
    /// `threshold` feasible points (sound pruning for an exact top K).
    pub fn evaluate(
        &self,
        arr: &Arrangement,
        algo: &mut dyn Feasibility,
        threshold: Option<&AtomicU32>,
    ) -> Result<Evaluation, FeasibilityError> {
        algo.reset();
        let total = self.grid.len() as u32;
        let mut p = self.template;
        let mut n_feasible = 0u32;
        for point in 0..self.grid.len() {
            if self.fill(&mut p, arr, point) && algo.counts_at(&p, self.tol, point)? {
                n_feasible += 1;
            }
            if let Some(th) = threshold {
                // Stop when the remaining points cannot lift N_S to the threshold.
                {
                    let remaining = total - point as u32 - 1;
                    if n_feasible + remaining < th.load(Ordering::Relaxed) {
                        return Ok(Evaluation {
                            n_feasible,
                            tested: point as u32 + 1,
                            pruned: true,
                        });
                    }
                }
            }
        }
        Ok(Evaluation {
            n_feasible,
            tested: total,
            pruned: false,
        })
    }
}

/// The units of a robot's problems: F the power of two nearest t_max, L from the largest
/// anchor radius (1 unless it is outside `[2⁻⁶, 2⁶]` m), as [`Problem::units`] would find.
pub fn robot_units(robot: &Robot) -> Units {
    let arm = robot
        .anchors
        .iter()
        .map(|a| a.position.norm())
        .fold(0.0, f64::max);
    Units {
        force: pow2_near(robot.tension_max),
        length: length_unit(arm),
    }
}

/// [`Evaluator::prepared`] for a column table (`n_anchors` × `n_exits` per point) and a
/// template; `always` lists the anchors every arrangement uses (the loop strands').
///
/// Units of one for every problem of the walk: [`Problem::units`] takes F from t_max and L
/// from the largest moment entry over the problem's columns ("arm"), so it is one when the
/// template's units are (its t_max rounds to the force unit 1; it has no columns) and that
/// largest entry is 0 or in the range
/// where [`length_unit`] is 1. It is at most 64 when every column's is; it is at least
/// 1/64 when at every point some anchor of `always` has that much towards every exit (its
/// column is in every problem there), or else when every column's own is 0 or in range.
fn prepared(
    table: &[Option<Vector6<f64>>],
    template: &Problem,
    tol: f64,
    (n_anchors, n_exits): (usize, usize),
    always: &[usize],
) -> bool {
    let arm = |c: &Vector6<f64>| c.fixed_rows::<3>(3).amax();
    let finite = table
        .iter()
        .flatten()
        .all(|c| c.iter().all(|x| x.is_finite()) && arm(c) <= 64.0);
    let per_point = n_anchors * n_exits;
    let held = per_point > 0
        && !always.is_empty()
        && table.chunks(per_point).all(|pt| {
            always.iter().any(|&a| {
                pt[a * n_exits..(a + 1) * n_exits]
                    .iter()
                    .all(|c| c.is_some_and(|c| arm(&c) >= 1.0 / 64.0))
            })
        });
    let each = || table.iter().flatten().all(|c| length_unit(arm(c)) == 1.0);
    finite
        && (held || each())
        && check_problem_fast(template).is_ok()
        && template.units().is_one()
        && tol.is_finite()
        && tol >= 0.0
}

/// A W_TP column with its moment rows divided by the length unit (`il` = 1/L).
#[inline]
fn arms(mut c: Vector6<f64>, il: f64) -> Vector6<f64> {
    if il != 1.0 {
        for i in 3..6 {
            c[i] *= il;
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The prepared path is shown only when every gather of columns is in units of one.
    /// A table of 2 points × 2 anchors × 2 exits, anchor 0 used by every arrangement.
    #[test]
    fn prepared_means_units_of_one() {
        let template = Problem {
            n: 2,
            w_tp: SMatrix::zeros(),
            wrench: Vector6::new(0.0, 0.0, -0.5, 0.0, 0.0, 0.0),
            t_min: 0.01,
            t_max: 1.0,
            band: None,
        };
        let col = |arm: f64| Some(Vector6::new(0.0, 0.6, 0.8, arm, -0.5 * arm, 0.0));
        let dims = (2, 2);
        let ok = |t: &[Option<Vector6<f64>>], always: &[usize]| {
            prepared(t, &template, 1e-6, dims, always)
        };
        // Anchor 1's columns are small, but anchor 0's are in every problem.
        let table = [
            col(0.3),
            col(-2.0),
            col(1e-3),
            None,
            col(0.5),
            col(0.2),
            col(0.0),
            col(1e-4),
        ];
        assert!(ok(&table, &[0]));
        // Not when anchor 1 may be used alone, nor when anchor 0 is small at one point.
        assert!(!ok(&table, &[]));
        assert!(!ok(&table, &[1]));
        let mut t = table;
        t[5] = col(1e-3);
        assert!(!ok(&t, &[0]));
        // Without such an anchor, every column in range is enough.
        let each = [
            col(0.3),
            col(-2.0),
            col(0.1),
            None,
            col(0.5),
            col(0.2),
            col(0.0),
            col(3.0),
        ];
        assert!(ok(&each, &[]));
        // A column too large, in any case.
        let mut t = table;
        t[7] = col(100.0);
        assert!(!ok(&t, &[0]));
        // Such problems would indeed be rescaled.
        for arm in [1e-3, 100.0] {
            let mut q = template;
            q.w_tp.set_column(0, &col(arm).unwrap());
            q.w_tp.set_column(1, &col(arm).unwrap());
            assert!(!q.units().is_one(), "arm {arm}");
        }
        let heavy = Problem {
            t_max: 3.0,
            ..template
        };
        assert!(!prepared(&table, &heavy, 1e-6, dims, &[0]));
        assert!(!prepared(&table, &template, f64::NAN, dims, &[0]));
    }
}
