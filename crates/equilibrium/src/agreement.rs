//! Agreement of a solver with the reference on random arrangements and points, with one
//! definition of the boundary band (docs/model.md §9):
//! - both answers infeasible, or both feasible with tilts within [`TILT_BAND_DEG`]: agree;
//! - either answer's equilibrium lies on the edge of admissibility — a tension within
//!   [`MARGIN_BAND`]·max(tol, 1e-9 F) of a bound, a curvature below [`CURVATURE_BAND`]·F·L
//!   (near-neutral stability), or a tilt within [`TILT_BAND_DEG`] of θ_max: boundary, not
//!   counted;
//! - otherwise: a disagreement. A fast tilt *below* the reference's by more than the band is
//!   counted apart (`fast_lower`): it is a verified equilibrium the reference's finite scan
//!   missed, not a wrong answer.
//!
//! Each case where either solver accepts an orientation (on the edge of admissibility too)
//! also checks the deeper branch and bound ([`crate::solver::prove_deep`]): it must not prove
//! that point infeasible (`proofs_contradicted`, 0 for a pass). And every equilibrium either
//! solver reports is checked again in the robot model's own equations ([`balances`]: the
//! model crate's cable columns, not the solvers' pose code): the plate's and the sphere's
//! balance, every strand within its bounds, the tilt within θ_max (`unbalanced`, 0 for a
//! pass). So a fast answer *below* the reference's (`fast_lower`), which is no disagreement,
//! is still an equilibrium the model confirms.

use crate::EquilibriumError;
use crate::pose::exp_so3;
use crate::screen::Screen;
use crate::setup::Setup;
use crate::solver::{TiltSolver, prove_deep};
use crate::verify::Equilibrium;
use cablespace_model::{Arrangement, Robot};
use nalgebra::{Vector3, Vector6};

/// Tilts closer than this (degrees) agree.
pub const TILT_BAND_DEG: f64 = 0.05;
/// Tension margins below this many tolerances are boundary.
pub const MARGIN_BAND: f64 = 10.0;
/// Non-dimensional curvatures below this are boundary.
pub const CURVATURE_BAND: f64 = 1e-4;

/// The counts of an agreement run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Agreement {
    /// Cases run.
    pub cases: u64,
    /// Both infeasible, or both feasible within the tilt band.
    pub agree: u64,
    /// Outside the band, the answers differ (a verdict, or a fast tilt above the reference's).
    pub disagree: u64,
    /// Inside the band.
    pub boundary: u64,
    /// The fast tilt is below the reference's by more than the band (both verified).
    pub fast_lower: u64,
    /// Of the cases, those both found feasible.
    pub feasible: u64,
    /// Errors of either solver.
    pub errors: u64,
    /// Cases where either solver accepted an orientation, where the deeper branch and bound
    /// was run.
    pub proofs_checked: u64,
    /// Of those, the ones it proved infeasible: an unsound proof (0 for a pass).
    pub proofs_contradicted: u64,
    /// Equilibria reported by either solver and checked in the model's own equations
    /// ([`balances`]).
    pub equilibria_checked: u64,
    /// Of those, the ones the model does not confirm (0 for a pass).
    pub unbalanced: u64,
}

impl Agreement {
    /// Counts one case: `fast` and `reference`, the two answers at one point of `s`.
    pub fn record(
        &mut self,
        s: &Setup,
        fast: Option<Equilibrium>,
        reference: Option<Equilibrium>,
        tol: f64,
    ) {
        match (fast, reference) {
            (None, None) => self.agree += 1,
            (Some(f), Some(r)) => {
                self.feasible += 1;
                let d = f.tilt.to_degrees() - r.tilt.to_degrees();
                if d.abs() <= TILT_BAND_DEG {
                    self.agree += 1;
                } else if on_edge(s, &f, tol) || on_edge(s, &r, tol) {
                    self.boundary += 1;
                } else if d < 0.0 {
                    self.fast_lower += 1;
                } else {
                    self.disagree += 1;
                }
            }
            (Some(e), None) | (None, Some(e)) => {
                if on_edge(s, &e, tol) {
                    self.boundary += 1;
                } else if fast.is_some() {
                    // The fast solver's equilibrium is verified: the reference missed it.
                    self.fast_lower += 1;
                } else {
                    self.disagree += 1;
                }
            }
        }
    }

    /// Runs both solvers at `p` of `arr` (set up as `s`) and counts the case, with the
    /// deeper proof's check and the model's check of every reported equilibrium.
    #[allow(clippy::too_many_arguments)]
    fn case(
        &mut self,
        robot: &Robot,
        arr: &Arrangement,
        s: &Setup,
        p: &Vector3<f64>,
        fast: &mut dyn TiltSolver,
        reference: &mut dyn TiltSolver,
        deep: &mut Screen,
        tol: f64,
    ) {
        self.cases += 1;
        let (f, r) = match (fast.solve(s, p, tol), reference.solve(s, p, tol)) {
            (Ok(f), Ok(r)) => (f, r),
            _ => {
                self.errors += 1;
                return;
            }
        };
        // The deeper proof must fail where a solver accepted an orientation (its cells
        // cover what a solver accepts, the edge of admissibility included).
        if f.or(r).is_some() {
            self.proofs_checked += 1;
            self.proofs_contradicted += prove_deep(deep, s, p, tol) as u64;
        }
        for e in [f, r].into_iter().flatten() {
            self.equilibria_checked += 1;
            self.unbalanced += !balances(robot, arr, p, &e, tol) as u64;
        }
        self.record(s, f, r, tol);
    }

    /// Whether the run passed: no disagreement, no error, no contradicted proof, no reported
    /// equilibrium the model does not confirm.
    pub fn passed(&self) -> bool {
        self.disagree == 0
            && self.errors == 0
            && self.proofs_contradicted == 0
            && self.unbalanced == 0
    }

    /// Adds the counts of another run.
    pub fn add(&mut self, o: &Agreement) {
        self.cases += o.cases;
        self.agree += o.agree;
        self.disagree += o.disagree;
        self.boundary += o.boundary;
        self.fast_lower += o.fast_lower;
        self.feasible += o.feasible;
        self.errors += o.errors;
        self.proofs_checked += o.proofs_checked;
        self.proofs_contradicted += o.proofs_contradicted;
        self.equilibria_checked += o.equilibria_checked;
        self.unbalanced += o.unbalanced;
    }
}

/// Whether `e`, reported at `p` for arrangement `arr`, is an equilibrium in the robot
/// model's own equations, computed apart from the solvers (their [`crate::Pose`] is not
/// used): at the orientation R = exp(φ) R0,
/// - the plate's wrench Σ t_i [u_i ; (R b_i) × u_i] + w_g(R) vanishes: its force within
///   10⁻⁶ F and its moment within 10⁻⁶ F·D, F = max(t_max, m|g|) and D the frame's
///   diagonal (the model's cable columns, [`Robot::cable_column_rotated`]);
/// - the sphere's moment R (m_e¹ + Σ_l r_d (t_a − t_b) A_l) vanishes within 10⁻⁶ t_max · r_d
///   (each loop's strands, docs/model.md §9);
/// - every strand tension lies in [t_min − tol, t_max + tol];
/// - the tilt is |φ| and at most θ_max.
///
/// Stability is the solvers' own curvature; the tests compare it with the potential's
/// second difference.
pub fn balances(
    robot: &Robot,
    arr: &Arrangement,
    p: &Vector3<f64>,
    e: &Equilibrium,
    tol: f64,
) -> bool {
    let n = arr.anchors.len();
    let rot = exp_so3(&e.phi) * robot.rotation;
    let mut w = Vector6::zeros();
    for i in 0..n {
        match robot.cable_column_rotated(arr.exits[i], arr.anchors[i], p, &rot) {
            Some(c) => w += c * e.tensions[i],
            None => return false,
        }
    }
    let f = robot.gravity * robot.mass;
    let m = (rot * robot.center_of_mass).cross(&f);
    w += Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z);
    // Forces against the largest force involved, moments against it times the frame's size.
    let scale = robot.tension_max.max(f.norm());
    let size = (robot.frame_max - robot.frame_min).norm();
    let plate = w.fixed_rows::<3>(0).norm() <= 1e-6 * scale
        && w.fixed_rows::<3>(3).norm() <= 1e-6 * scale * size;
    let map = rot * robot.wrist.moment_map();
    let mut sphere = rot * robot.wrist.external_moment;
    for l in 0..robot.loops.len().min(3) {
        sphere +=
            map.column(l) * (robot.wrist.drum_radius * (e.tensions[2 * l] - e.tensions[2 * l + 1]));
    }
    let sphere = robot.loops.is_empty() || sphere.norm() <= 1e-6 * scale * robot.wrist.drum_radius;
    let bounds = e.tensions[..n]
        .iter()
        .all(|&t| t >= robot.tension_min - tol && t <= robot.tension_max + tol);
    let tilt = (e.tilt - e.phi.norm()).abs() <= 1e-12 * e.tilt.max(1.0)
        && e.tilt <= robot.workspace.tilt_max_deg.to_radians() * (1.0 + 1e-12);
    plate && sphere && bounds && tilt
}

/// The generator of the agreement runs (the model's xorshift64*, reproducible by its seed).
pub use cablespace_model::rng::Rng;

fn on_edge(s: &Setup, e: &Equilibrium, tol: f64) -> bool {
    e.margin.abs() < MARGIN_BAND * tol.max(1e-9 * s.force)
        || e.curvature < CURVATURE_BAND * s.force * s.length
        || (e.tilt.to_degrees() - s.tilt_max.to_degrees()).abs() < TILT_BAND_DEG
}

/// Compares `fast` with `reference` on `cases` random (arrangement, point) pairs of `robot`:
/// a random arrangement, then a point uniform in the workspace box.
pub fn agreement(
    robot: &Robot,
    fast: &mut dyn TiltSolver,
    reference: &mut dyn TiltSolver,
    cases: u64,
    seed: u64,
    tol: f64,
) -> Result<Agreement, EquilibriumError> {
    let mut rng = Rng::new(seed);
    let total = robot.arrangements().count();
    let g = &robot.workspace.grid;
    let mut a = Agreement::default();
    let mut setup: Option<(Setup, Arrangement)> = None;
    let mut deep = Screen::new();
    for case in 0..cases {
        // A new arrangement every 16 cases.
        if case % 16 == 0 || setup.is_none() {
            let arr = robot
                .arrangement(rng.below(total))
                .map_err(EquilibriumError::Unsupported)?;
            setup = Some((Setup::new(robot, &arr)?, arr));
        }
        let (s, arr) = setup.as_ref().expect("set above");
        let p = Vector3::new(
            g.min.x + rng.unit() * (g.max.x - g.min.x),
            g.min.y + rng.unit() * (g.max.y - g.min.y),
            g.min.z + rng.unit() * (g.max.z - g.min.z),
        );
        a.case(robot, arr, s, &p, fast, reference, &mut deep, tol);
    }
    Ok(a)
}

/// [`agreement`] on chosen cases: (arrangement id, point) pairs, e.g. the feasible points of
/// an arrangement and their neighbours, where the edge of feasibility passes.
pub fn agreement_at(
    robot: &Robot,
    fast: &mut dyn TiltSolver,
    reference: &mut dyn TiltSolver,
    cases: &[(u64, Vector3<f64>)],
    tol: f64,
) -> Result<Agreement, EquilibriumError> {
    let mut a = Agreement::default();
    let mut deep = Screen::new();
    let mut setup: Option<(Setup, Arrangement)> = None;
    for (id, p) in cases {
        if setup.as_ref().is_none_or(|(_, arr)| arr.id != *id) {
            let arr = robot
                .arrangement(*id)
                .map_err(EquilibriumError::Unsupported)?;
            setup = Some((Setup::new(robot, &arr)?, arr));
        }
        let (s, arr) = setup.as_ref().expect("set above");
        a.case(robot, arr, s, p, fast, reference, &mut deep, tol);
    }
    Ok(a)
}
