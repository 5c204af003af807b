//! The two solvers of θ*(p) (docs/model.md §9) behind one trait, and their registry.

use crate::EquilibriumError;
use crate::region::{self, Cube, Outcome, RegionRays};
use crate::scan::{
    COARSE_SCAN, REFERENCE_SCAN, RayRotations, RayScan, Rays, ScanParams, refine, scan,
    symmetric_directions,
};
use crate::screen::Screen;
use crate::setup::Setup;
use crate::sqp::{self, Local};
use crate::verify::Equilibrium;
use cablespace_feasibility::seidel::Lp;
use nalgebra::{Matrix3, Vector3};
use std::collections::BinaryHeap;
use std::sync::Arc;

/// Counters of a solver.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SolverStats {
    /// Points solved.
    pub points: u64,
    /// Points the sound screen proved infeasible.
    pub screened: u64,
    /// Points the local solver (SQP from φ = 0) settled as feasible.
    pub local: u64,
    /// Of the screened points, those proved infeasible by the branch and bound over cells.
    pub cells: u64,
    /// Points that needed the global scan.
    pub scanned: u64,
    /// Points answered infeasible on the scan's word alone: no proof excluded them (the
    /// screen, its branch and bound and the regularity test could not), and the scan found no
    /// admissible orientation. Every other infeasible answer is proved.
    pub unproved: u64,
    /// Points the deeper branch and bound ([`prove_deep`]) proved infeasible where the
    /// solver's own proofs and SQP did not settle them: the `screen-sqp-proof` solver
    /// ([`FastSolver::proving`]), before the scan (n_eff = 5: those points are not scanned)
    /// or after it (n_eff ≥ 6); not in `unproved`.
    pub deep: u64,
    /// Evaluations of the pose (columns, M, w′).
    pub evals: u64,
    /// Cells screened ([`Screen::lps`]).
    pub lps: u64,
    /// Of those, the cells a pooled Farkas certificate rejected without solving the LP.
    pub certified: u64,
    /// Cells proved to hold no equilibrium at all ([M | w′] nonsingular throughout:
    /// [`Screen::regular`]).
    pub regular: u64,
}

impl std::ops::AddAssign for SolverStats {
    fn add_assign(&mut self, o: SolverStats) {
        self.points += o.points;
        self.screened += o.screened;
        self.cells += o.cells;
        self.local += o.local;
        self.scanned += o.scanned;
        self.unproved += o.unproved;
        self.deep += o.deep;
        self.evals += o.evals;
        self.lps += o.lps;
        self.certified += o.certified;
        self.regular += o.regular;
    }
}

impl std::ops::Sub for SolverStats {
    type Output = SolverStats;
    fn sub(self, o: SolverStats) -> SolverStats {
        SolverStats {
            points: self.points - o.points,
            screened: self.screened - o.screened,
            cells: self.cells - o.cells,
            local: self.local - o.local,
            scanned: self.scanned - o.scanned,
            unproved: self.unproved - o.unproved,
            deep: self.deep - o.deep,
            evals: self.evals - o.evals,
            lps: self.lps - o.lps,
            certified: self.certified - o.certified,
            regular: self.regular - o.regular,
        }
    }
}

/// A solver of the least admissible tilt. Instances keep scratch space: one per thread.
pub trait TiltSolver: Send {
    /// The registry name.
    fn name(&self) -> &'static str;

    /// θ*(p) and the equilibrium that attains it, when it is at most θ_max: `Some` is a
    /// verified equilibrium (residual, bounds within `tol` newtons, stability, tilt);
    /// `None` means no admissible orientation within θ_max.
    fn solve(
        &mut self,
        s: &Setup,
        p: &Vector3<f64>,
        tol: f64,
    ) -> Result<Option<Equilibrium>, EquilibriumError>;

    /// A cheap sound proof, for the search's exact top K, that no admissible orientation
    /// within θ_max exists at `p`: `Ok(true)` only where [`TiltSolver::solve`] answers `None`
    /// (the point is counted as solved then); `Ok(false)` proves nothing. The default proves
    /// nothing.
    fn excludes(
        &mut self,
        _s: &Setup,
        _p: &Vector3<f64>,
        _tol: f64,
    ) -> Result<bool, EquilibriumError> {
        Ok(false)
    }

    /// A dearer sound proof than [`TiltSolver::excludes`] at a point it did not exclude
    /// (the branch and bound over the tilt ball, its cubes split down to `depth` times, at
    /// most [`CELL_DEPTH`]): `Ok(true)` only where [`TiltSolver::solve`] answers `None` (the
    /// point is counted as solved then). The default proves nothing.
    fn excludes_deep(
        &mut self,
        _s: &Setup,
        _p: &Vector3<f64>,
        _tol: f64,
        _depth: usize,
    ) -> Result<bool, EquilibriumError> {
        Ok(false)
    }

    /// [`TiltSolver::solve`] at a point [`TiltSolver::excludes`] just failed to exclude: the
    /// same answer, without repeating that test.
    fn solve_open(
        &mut self,
        s: &Setup,
        p: &Vector3<f64>,
        tol: f64,
    ) -> Result<Option<Equilibrium>, EquilibriumError> {
        self.solve(s, p, tol)
    }

    /// The counters so far.
    fn stats(&self) -> SolverStats;
}

/// The slow, robust reference: a dense scan of the ball ([`REFERENCE_SCAN`]), refined by a
/// pattern search over ray directions and polished by SQP from the best ray. No screen, and
/// no local solve from the level orientation.
pub struct ReferenceSolver {
    dirs: Directions,
    params: ScanParams,
    stats: SolverStats,
    lp: Lp,
}

/// The scan directions of a solver, for the symmetry maps of the setups it last solved
/// ([`symmetric_directions`]); rebuilt when a setup of another robot comes.
struct Directions {
    count: usize,
    maps: Arc<[Matrix3<f64>]>,
    dirs: Vec<Vector3<f64>>,
    /// The orientations of the scan's fixed samples on these directions, for the last
    /// setup's θ_max and R0 ([`Directions::with_table`]).
    table: Option<RayRotations>,
}

impl Directions {
    fn new(count: usize) -> Directions {
        let maps: Arc<[Matrix3<f64>]> = Arc::from(vec![Matrix3::identity()]);
        Directions {
            count,
            dirs: symmetric_directions(count, &maps),
            maps,
            table: None,
        }
    }

    /// The directions for `s` and the table of their samples' orientations for a scan of
    /// `steps` samples per ray (built when θ_max, R0 or the directions change).
    fn with_table(&mut self, s: &Setup, steps: usize) -> (&[Vector3<f64>], &RayRotations) {
        self.of(s);
        if !self
            .table
            .as_ref()
            .is_some_and(|t| t.fits(&self.dirs, s.tilt_max, steps, &s.r0))
        {
            self.table = Some(RayRotations::new(&self.dirs, s.tilt_max, steps, &s.r0));
        }
        let table = self.table.as_ref().expect("built above");
        (&self.dirs, table)
    }

    /// The directions for `s`.
    fn of(&mut self, s: &Setup) -> &[Vector3<f64>] {
        if !Arc::ptr_eq(&self.maps, &s.tilt_maps) {
            if *self.maps != *s.tilt_maps {
                self.dirs = symmetric_directions(self.count, &s.tilt_maps);
            }
            self.maps = s.tilt_maps.clone();
        }
        &self.dirs
    }
}

impl ReferenceSolver {
    /// The reference with [`REFERENCE_SCAN`].
    pub fn new() -> ReferenceSolver {
        ReferenceSolver::with(REFERENCE_SCAN)
    }

    /// The reference with other scan parameters.
    pub fn with(params: ScanParams) -> ReferenceSolver {
        ReferenceSolver {
            dirs: Directions::new(params.directions),
            params,
            stats: SolverStats::default(),
            lp: Lp::new(),
        }
    }
}

impl Default for ReferenceSolver {
    fn default() -> Self {
        ReferenceSolver::new()
    }
}

impl TiltSolver for ReferenceSolver {
    fn name(&self) -> &'static str {
        "reference"
    }

    fn solve(
        &mut self,
        s: &Setup,
        p: &Vector3<f64>,
        tol: f64,
    ) -> Result<Option<Equilibrium>, EquilibriumError> {
        self.stats.points += 1;
        self.stats.scanned += 1;
        if s.n_eff >= 6 {
            // The region (docs/model.md §9): the same scan, admissibility along each ray.
            let dirs = self.dirs.of(s);
            let mut rays = RegionRays::new(s, p, tol, &mut self.lp);
            let found = scan(&mut rays, dirs, &self.params, s.tilt_max);
            self.stats.evals += rays.evals;
            let answer = found.filter(|e| e.counts(s, tol));
            self.stats.unproved += answer.is_none() as u64;
            return Ok(answer);
        }
        let (dirs, table) = self.dirs.with_table(s, self.params.steps);
        let mut rays = Rays::new(s, p, tol).with_rotations(table);
        let found = scan(&mut rays, dirs, &self.params, s.tilt_max);
        let mut evals = rays.evals;
        let answer = found.map(|e| polish(s, p, tol, e, &mut evals));
        self.stats.evals += evals;
        let answer = answer.filter(|e| e.counts(s, tol));
        self.stats.unproved += answer.is_none() as u64;
        Ok(answer)
    }

    fn stats(&self) -> SolverStats {
        self.stats
    }
}

/// The fast solver: the sound screen of the whole tilt ball, then a branch and bound over
/// cells of the ball (every cell screened; a point whose cells are all rejected is proved
/// infeasible) and SQP from the level orientation (SQP first when the arrangement's
/// previous point was feasible), and only when neither settles the point, the coarse global
/// scan (within the cells left undecided) polished by SQP.
pub struct FastSolver {
    screen: Screen,
    dirs: Directions,
    stats: SolverStats,
    lp: Lp,
    heap: BinaryHeap<Cube>,
    found: Vec<Equilibrium>,
    /// The cubes the branch and bound left undecided ([`Screen::uncertain_cells`]).
    cubes: Vec<(Vector3<f64>, f64)>,
    /// Scratch of the restricted scan ([`Rays::within`]).
    spans: Vec<(f64, f64)>,
    /// The `screen-sqp-proof` solver: the screen of the deeper branch and bound
    /// ([`prove_deep`]), run where the solver's own proofs and SQP leave a point ([`FastSolver::proving`];
    /// a screen of its own, so that the solver's own pool and hints see what `screen-sqp`'s see).
    deep: Option<Box<Screen>>,
}

/// Splits of the branch and bound over the tilt ball (cells of side 2θ_max/3/2^depth).
pub const CELL_DEPTH: usize = 1;
/// Most cells per point in the branch and bound; beyond, the global scan decides.
pub const CELL_BUDGET: usize = 100;

impl FastSolver {
    /// A fresh fast solver.
    pub fn new() -> FastSolver {
        FastSolver {
            screen: Screen::new(),
            dirs: Directions::new(COARSE_SCAN.directions),
            stats: SolverStats::default(),
            lp: Lp::new(),
            heap: BinaryHeap::new(),
            found: Vec::new(),
            cubes: Vec::new(),
            spans: Vec::new(),
            deep: None,
        }
    }

    /// The `screen-sqp-proof` solver: the fast solver, with the deeper branch and bound
    /// ([`prove_deep`]) at each point that would go to the scan (n_eff = 5; for n_eff ≥ 6, at
    /// each point the scan answers infeasible). The same answers as [`FastSolver::new`]: where
    /// the deeper pass proves, the scan would have found nothing; where it does not, the scan
    /// runs as before. [`SolverStats::unproved`] counts only what neither proves.
    pub fn proving() -> FastSolver {
        FastSolver {
            deep: Some(Box::new(Screen::new())),
            ..FastSolver::new()
        }
    }

    /// Counts an infeasible answer of the scan (n_eff ≥ 6): proved by the deeper branch and
    /// bound (the proving solver) or not proved.
    fn count_unproved(&mut self, s: &Setup, p: &Vector3<f64>, tol: f64) {
        let proved = self
            .deep
            .as_deref_mut()
            .is_some_and(|screen| prove_deep(screen, s, p, tol));
        if proved {
            self.stats.deep += 1;
        } else {
            self.stats.unproved += 1;
        }
    }
}

impl Default for FastSolver {
    fn default() -> Self {
        FastSolver::new()
    }
}

impl TiltSolver for FastSolver {
    fn name(&self) -> &'static str {
        if self.deep.is_some() {
            "screen-sqp-proof"
        } else {
            "screen-sqp"
        }
    }

    fn solve(
        &mut self,
        s: &Setup,
        p: &Vector3<f64>,
        tol: f64,
    ) -> Result<Option<Equilibrium>, EquilibriumError> {
        // The ball screen first, then the rest: the top K's passes call the two apart.
        if self.excludes(s, p, tol)? {
            return Ok(None);
        }
        self.solve_open(s, p, tol)
    }

    /// The ball screen, the first stage of [`TiltSolver::solve`] (where the tension bounds
    /// cannot hold at all, too; n_eff ≥ 6 proves nothing here).
    fn excludes(
        &mut self,
        s: &Setup,
        p: &Vector3<f64>,
        tol: f64,
    ) -> Result<bool, EquilibriumError> {
        if !s.bounds_possible() {
            self.stats.points += 1;
            return Ok(true);
        }
        if s.n_eff >= 6 {
            return Ok(false);
        }
        // The hint `last_found` is the arrangement's own (the screen resets it with its pool
        // when the arrangement changes), so the counters do not depend on the thread count.
        if self.screen.rejects_ball(s, p, tol) {
            self.stats.points += 1;
            self.stats.screened += 1;
            self.screen.last_found = false;
            return Ok(true);
        }
        Ok(false)
    }

    /// The branch and bound of [`TiltSolver::solve`] ([`Screen::uncertain_cells`], the same
    /// budget), down to `depth` ≤ [`CELL_DEPTH`]: every cube of a shallower tree rejected
    /// means every cube of the deeper one is.
    fn excludes_deep(
        &mut self,
        s: &Setup,
        p: &Vector3<f64>,
        tol: f64,
        depth: usize,
    ) -> Result<bool, EquilibriumError> {
        if !s.bounds_possible() || s.n_eff >= 6 {
            return Ok(false);
        }
        if self.screen.uncertain_cells(
            s,
            p,
            tol,
            depth.min(CELL_DEPTH),
            CELL_BUDGET,
            &mut self.cubes,
        ) {
            self.stats.points += 1;
            self.stats.screened += 1;
            self.stats.cells += 1;
            self.screen.last_found = false;
            return Ok(true);
        }
        Ok(false)
    }

    fn solve_open(
        &mut self,
        s: &Setup,
        p: &Vector3<f64>,
        tol: f64,
    ) -> Result<Option<Equilibrium>, EquilibriumError> {
        self.stats.points += 1;
        if !s.bounds_possible() {
            return Ok(None);
        }
        if s.n_eff >= 6 {
            return Ok(self.solve_region(s, p, tol));
        }
        let found = self.solve_unscreened(s, p, tol);
        self.screen.last_found = found.is_some();
        Ok(found)
    }

    fn stats(&self) -> SolverStats {
        SolverStats {
            lps: self.screen.lps,
            certified: self.screen.certified,
            regular: self.screen.regular,
            ..self.stats
        }
    }
}

impl FastSolver {
    /// [`TiltSolver::solve`] for n_eff = 5 after the ball screen left the point.
    fn solve_unscreened(&mut self, s: &Setup, p: &Vector3<f64>, tol: f64) -> Option<Equilibrium> {
        let mut evals = 0;
        // After a feasible point (the previous one solved: feasible points come in
        // clusters), SQP first: where it settles the point the branch and bound, which
        // cannot prove it, is spared. A proof and an accepted SQP answer cannot both exist,
        // so the order changes no answer.
        let sqp_first = self.screen.last_found;
        if sqp_first
            && let Local::Converged(e) = sqp::solve(s, p, &Vector3::zeros(), &mut evals)
            && e.counts(s, tol)
        {
            self.stats.local += 1;
            self.stats.evals += evals;
            return Some(e);
        }
        // Branch and bound: every cell of the tilt ball rejected proves the point infeasible;
        // otherwise the scan below samples only the cubes it left undecided. Unless SQP ran
        // first, it runs before SQP, which it spares where it proves (about half of the
        // points the ball screen leaves). It is skipped where it certainly proves nothing: when the cubes of its
        // tree about the cube where the previous point's branch and bound stopped are none
        // of them rejected (`Screen::holds_chain`); the scan then samples the whole ball.
        self.cubes.clear();
        let hopeless = self
            .screen
            .last_stop
            .is_some_and(|h| self.screen.holds_chain(s, p, tol, CELL_DEPTH, &h));
        if !hopeless
            && self
                .screen
                .uncertain_cells(s, p, tol, CELL_DEPTH, CELL_BUDGET, &mut self.cubes)
        {
            self.stats.screened += 1;
            self.stats.cells += 1;
            self.stats.evals += evals;
            return None;
        }
        if !sqp_first
            && let Local::Converged(e) = sqp::solve(s, p, &Vector3::zeros(), &mut evals)
            && e.counts(s, tol)
        {
            self.stats.local += 1;
            self.stats.evals += evals;
            return Some(e);
        }
        // The proving solver: the deeper branch and bound before the scan. Where it proves,
        // the scan would find nothing (the proof is sound), so it is spared; elsewhere the
        // scan runs as `screen-sqp`'s does, and its infeasible answers stay unproved.
        if let Some(screen) = self.deep.as_deref_mut()
            && prove_deep_within(screen, s, p, tol, &self.cubes)
        {
            self.stats.deep += 1;
            self.stats.evals += evals;
            return None;
        }
        self.screen.drop_regular(s, p, &mut self.cubes);
        self.stats.scanned += 1;
        let spans = std::mem::take(&mut self.spans);
        let (dirs, table) = self.dirs.with_table(s, COARSE_SCAN.steps);
        let mut rays = Rays::new(s, p, tol)
            .within(&self.cubes, spans)
            .with_rotations(table);
        let found = scan(&mut rays, dirs, &COARSE_SCAN, s.tilt_max);
        evals += rays.evals;
        self.spans = rays.spans;
        let answer = found.map(|e| polish(s, p, tol, e, &mut evals));
        self.stats.evals += evals;
        let answer = answer.filter(|e| e.counts(s, tol));
        self.stats.unproved += answer.is_none() as u64;
        answer
    }
}

impl FastSolver {
    /// n_eff ≥ 6 (docs/model.md §9): θ* = 0 when R0 is admissible; else the sound screen of
    /// the ball, the best-first branch and bound ([`region::least_tilt`]) and the ray
    /// refinement of what it finds; the coarse scan only when the branch and bound proves
    /// nothing.
    fn solve_region(&mut self, s: &Setup, p: &Vector3<f64>, tol: f64) -> Option<Equilibrium> {
        let mut rays = RegionRays::new(s, p, tol, &mut self.lp);
        let zero = Vector3::zeros();
        if let Some(e) = rays.admissible_at(&zero) {
            self.stats.local += 1;
            self.stats.evals += rays.evals;
            return Some(e);
        }
        if self.screen.rejects_ball(s, p, tol) {
            self.stats.screened += 1;
            self.stats.evals += rays.evals;
            return None;
        }
        let outcome =
            region::least_tilt(&mut self.screen, &mut rays, &mut self.heap, &mut self.found);
        let answer = match outcome {
            Outcome::Found { unresolved } => {
                // Every candidate refined; the least tilt wins (the first on a tie).
                let mut best: Option<Equilibrium> = None;
                for &e in &self.found {
                    let f = refine_region(&mut rays, e);
                    if best.is_none_or(|b| f.tilt < b.tilt) {
                        best = Some(f);
                    }
                }
                if unresolved {
                    // Nearer cubes were left undecided: the coarse scan looks there too.
                    self.stats.scanned += 1;
                    if let Some(e) = scan(&mut rays, self.dirs.of(s), &COARSE_SCAN, s.tilt_max) {
                        let f = refine_region(&mut rays, e);
                        if best.is_none_or(|b| f.tilt < b.tilt) {
                            best = Some(f);
                        }
                    }
                }
                best
            }
            Outcome::Proved => {
                self.stats.screened += 1;
                self.stats.cells += 1;
                self.stats.evals += rays.evals;
                return None;
            }
            Outcome::Unresolved => {
                self.stats.scanned += 1;
                scan(&mut rays, self.dirs.of(s), &COARSE_SCAN, s.tilt_max)
                    .map(|e| refine_region(&mut rays, e))
            }
        };
        self.stats.evals += rays.evals;
        // Not proved: the branch and bound left cubes undecided or found only candidates
        // that do not count.
        let answer = answer.filter(|e| e.counts(s, tol));
        if answer.is_none() {
            self.count_unproved(s, p, tol);
        }
        answer
    }
}

/// The least admissible tilt near `e` (n_eff ≥ 6): the boundary of the region on `e`'s own
/// ray, then the pattern search over ray directions ([`refine`]); kept only when smaller.
fn refine_region(rays: &mut RegionRays<'_>, e: Equilibrium) -> Equilibrium {
    if !(e.tilt > 0.0) {
        return e;
    }
    let n = e.phi / e.tilt;
    let e1 = match rays.first(&n, e.tilt, e.tilt, COARSE_SCAN.steps) {
        Some(f) if f.tilt <= e.tilt => f,
        _ => e,
    };
    // Directions within a few finest cubes of the branch and bound's answer.
    let h = rays.s.tilt_max / 3.0 / (1u64 << region::REGION_DEPTH) as f64;
    let spacing = (4.0 * h / e1.tilt).min(0.5);
    let e2 = refine(rays, n, e1, spacing, COARSE_SCAN.steps);
    if e2.tilt <= e1.tilt { e2 } else { e1 }
}

/// The local refinement of a scanned equilibrium `e`: SQP from it, kept when it converges
/// to an admissible equilibrium of smaller tilt.
fn polish(s: &Setup, p: &Vector3<f64>, tol: f64, e: Equilibrium, evals: &mut u64) -> Equilibrium {
    match sqp::solve(s, p, &e.phi, evals) {
        Local::Converged(f) if f.counts(s, tol) && f.tilt <= e.tilt => f,
        _ => e,
    }
}

/// Splits of the 27 grid cubes in the deeper branch and bound of [`prove_deep`]. One
/// depth-first tree to this depth screens each cube once and proves, within its budget,
/// whatever a shallower tree proves (depths 2, 3 and 4 in turn took 4.6 % more instructions
/// for the same proofs on a unit). On the default grid it proves 117 of the 141 infeasible
/// answers of arrangement 1207608 that the fast solver's own branch and bound (depth
/// [`CELL_DEPTH`], [`CELL_BUDGET`] cells) leaves to the scan.
pub const DEEP_DEPTH: usize = 4;
/// Most cells of the deeper branch and bound of [`prove_deep`].
pub const DEEP_BUDGET: usize = 40_000;

/// Whether a deeper branch and bound over the tilt ball ([`Screen::rejects_cells`] to
/// [`DEEP_DEPTH`] splits, at most [`DEEP_BUDGET`] cells) proves that no admissible orientation
/// within θ_max exists at `p`: every cube of its tree rejected by the regularity test or the
/// screen LP, both sound. `true` is a proof; `false` proves nothing. A point it proves has no
/// admissible orientation, so a solver's scan finds none there either: run where a solver's
/// own proofs failed, it changes no answer, it only adds a proof.
pub fn prove_deep(screen: &mut Screen, s: &Setup, p: &Vector3<f64>, tol: f64) -> bool {
    !s.bounds_possible() || screen.rejects_cells(s, p, tol, DEEP_DEPTH, DEEP_BUDGET)
}

/// [`prove_deep`] for the cubes a branch and bound left ([`Screen::uncertain_cells`]: the
/// rest of the ball is proved empty), when there are any: the same deepest level and budget,
/// without screening again the cubes already rejected. With no cubes (the branch and bound was
/// skipped), [`prove_deep`] itself.
pub fn prove_deep_within(
    screen: &mut Screen,
    s: &Setup,
    p: &Vector3<f64>,
    tol: f64,
    cubes: &[(Vector3<f64>, f64)],
) -> bool {
    if cubes.is_empty() || !s.bounds_possible() {
        return prove_deep(screen, s, p, tol);
    }
    screen.rejects_cubes(s, p, tol, cubes, DEEP_DEPTH, DEEP_BUDGET)
}

/// Name of the default (fast) solver.
pub const DEFAULT_SOLVER: &str = "screen-sqp";

/// The solvers: (name, description).
pub const SOLVERS: &[(&str, &str)] = &[
    (
        "screen-sqp",
        "sound linear screen and its branch and bound over cubes, SQP from the level orientation, coarse global scan when they do not settle",
    ),
    (
        "screen-sqp-proof",
        "screen-sqp with a deeper branch and bound (the 27 cubes split up to 4 times) at every point that would go to its scan, the scan spared where it proves: the same answers, most infeasible ones the scan would give then proved (summary.json infeasible_unproved counts the rest), about 2× the time of a search",
    ),
    (
        "reference",
        "dense global scan of the tilt ball (1,000 rays × 40 samples) refined by pattern search",
    ),
];

/// A fresh solver called `name`.
pub fn solver_by_name(name: &str) -> Result<Box<dyn TiltSolver>, EquilibriumError> {
    match name {
        "screen-sqp" => Ok(Box::new(FastSolver::new())),
        "screen-sqp-proof" => Ok(Box::new(FastSolver::proving())),
        "reference" => Ok(Box::new(ReferenceSolver::new())),
        other => Err(EquilibriumError::UnknownSolver(format!(
            "unknown equilibrium algorithm `{other}` (known: {})",
            SOLVERS.iter().map(|s| s.0).collect::<Vec<_>>().join(", ")
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cablespace_model::Robot;
    use cablespace_model::rng::Rng;

    /// The scan that takes its fixed samples up to four at a time, with their orientations
    /// from a table ([`RayRotations`], [`Rays::with_rotations`]), answers exactly as the scan
    /// that takes them one at a time: the coarse scan (full and restricted to the branch and
    /// bound's cubes) and the reference scan, on random arrangements.
    #[test]
    fn the_paired_scan_is_the_one_at_a_time_scan() {
        let r = Robot::preset("ls2n-psw").unwrap();
        let mut rng = Rng::new(31);
        let total = r.arrangements().count();
        let tol = 1e-5;
        let mut dirs = Directions::new(COARSE_SCAN.directions);
        let mut fine = Directions::new(REFERENCE_SCAN.directions);
        let mut screen = Screen::new();
        let mut cubes = Vec::new();
        let (mut cases, mut found) = (0, 0);
        for a in 0..16 {
            let arr = r.arrangement(rng.below(total)).unwrap();
            let s = Setup::new(&r, &arr).unwrap();
            for i in (0..r.workspace.grid.len()).step_by(5) {
                let p = r.workspace.grid.point(i);
                if screen.rejects_ball(&s, &p, tol) {
                    continue;
                }
                cubes.clear();
                if a % 2 == 0 {
                    screen.uncertain_cells(&s, &p, tol, CELL_DEPTH, CELL_BUDGET, &mut cubes);
                }
                let (d, table) = dirs.with_table(&s, COARSE_SCAN.steps);
                let mut one = Rays::new(&s, &p, tol).within(&cubes, Vec::new());
                one.paired = false;
                let x = scan(&mut one, d, &COARSE_SCAN, s.tilt_max);
                let mut two = Rays::new(&s, &p, tol)
                    .within(&cubes, Vec::new())
                    .with_rotations(table);
                let y = scan(&mut two, d, &COARSE_SCAN, s.tilt_max);
                assert_eq!(x, y, "{} at {p:?}", arr.id);
                found += x.is_some() as u32;
                cases += 1;
                if i % 45 == 0 {
                    let (d, table) = fine.with_table(&s, REFERENCE_SCAN.steps);
                    let mut one = Rays::new(&s, &p, tol);
                    one.paired = false;
                    let x = scan(&mut one, d, &REFERENCE_SCAN, s.tilt_max);
                    let mut two = Rays::new(&s, &p, tol).with_rotations(table);
                    assert_eq!(x, scan(&mut two, d, &REFERENCE_SCAN, s.tilt_max));
                }
            }
        }
        assert!(cases > 200 && found > 10, "{cases} scans, {found} found");
    }

    /// The fallback scan samples only the cubes the branch and bound left undecided
    /// ([`Screen::uncertain_cells`]), and that changes nothing: on random arrangements,
    /// wherever the branch and bound proves nothing, the restricted scan returns exactly the
    /// full scan's answer (equilibria found included), with fewer evaluations of g.
    #[test]
    fn the_scan_within_the_undecided_cubes_is_the_full_scan() {
        let r = Robot::preset("ls2n-psw").unwrap();
        let mut rng = Rng::new(7);
        let total = r.arrangements().count();
        let tol = 1e-5;
        let dirs = symmetric_directions(COARSE_SCAN.directions, &[Matrix3::identity()]);
        let mut screen = Screen::new();
        let mut cubes = Vec::new();
        let (mut cases, mut found, mut full_evals, mut part_evals) = (0, 0, 0, 0);
        let (mut rest, mut dropped) = (0usize, 0usize);
        for _ in 0..24 {
            let arr = r.arrangement(rng.below(total)).unwrap();
            let s = Setup::new(&r, &arr).unwrap();
            for i in (0..r.workspace.grid.len()).step_by(3) {
                let p = r.workspace.grid.point(i);
                if screen.rejects_ball(&s, &p, tol)
                    || screen.uncertain_cells(&s, &p, tol, CELL_DEPTH, CELL_BUDGET, &mut cubes)
                {
                    continue;
                }
                let mut full = Rays::new(&s, &p, tol);
                let a = scan(&mut full, &dirs, &COARSE_SCAN, s.tilt_max);
                let mut part = Rays::new(&s, &p, tol).within(&cubes, Vec::new());
                let b = scan(&mut part, &dirs, &COARSE_SCAN, s.tilt_max);
                assert_eq!(a, b, "{} at {p:?}", arr.id);
                part_evals += part.evals;
                rest += cubes.len();
                // Without the cubes proved regular, as the solver scans.
                let before = cubes.len();
                screen.drop_regular(&s, &p, &mut cubes);
                dropped += before - cubes.len();
                let mut fewer = Rays::new(&s, &p, tol).within(&cubes, Vec::new());
                let c = scan(&mut fewer, &dirs, &COARSE_SCAN, s.tilt_max);
                assert_eq!(a, c, "{} at {p:?}, regular cubes dropped", arr.id);
                cases += 1;
                found += a.is_some() as u32;
                full_evals += full.evals;
            }
        }
        println!(
            "{cases} scans ({found} found an equilibrium), {rest} cubes left, {dropped} of \
             them regular; g evaluations {full_evals} full, {part_evals} restricted"
        );
        assert!(cases > 100 && found > 10, "{cases} scans, {found} found");
        assert!(dropped > 20, "{dropped} regular cubes dropped");
        assert!(
            part_evals * 10 < full_evals * 9,
            "{part_evals} vs {full_evals}"
        );
    }
}
