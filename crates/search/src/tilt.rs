//! Equilibrium mode in the search (docs/model.md §9): one arrangement on the grid with a
//! tilt solver of `cablespace-equilibrium`, point by point in the serpentine order of the
//! hybrid walk.

use crate::eval::{Evaluation, Evaluator};
use cablespace_equilibrium::solver::CELL_DEPTH;
use cablespace_equilibrium::{EquilibriumError, Setup, TiltSolver};
use cablespace_model::Arrangement;
use std::sync::atomic::{AtomicU32, Ordering};

/// A failure of the tilt solver at one grid point: never a verdict.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("grid point {point} ({x}, {y}, {z}): {source}")]
pub struct TiltError {
    /// The grid point index.
    pub point: usize,
    /// Its coordinates.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// The failure.
    pub source: EquilibriumError,
}

/// The setup of `arr`; an unsupported robot is an error at the grid's first point.
pub(crate) fn setup_of(eval: &Evaluator, arr: &Arrangement) -> Result<Setup, TiltError> {
    let g = eval.grid();
    Setup::for_search(eval.robot(), arr).map_err(|source| TiltError {
        point: 0,
        x: g.min.x,
        y: g.min.y,
        z: g.min.z,
        source,
    })
}

/// A failure of the solver at grid point `point`, naming it.
fn point_error(grid: &cablespace_model::Grid, point: usize, source: EquilibriumError) -> TiltError {
    let p = grid.point(point);
    TiltError {
        point,
        x: p.x,
        y: p.y,
        z: p.z,
        source,
    }
}

/// θ* at grid point `point` (tolerance in newtons), a failure naming the point.
pub(crate) fn solve_at(
    eval: &Evaluator,
    setup: &Setup,
    solver: &mut dyn TiltSolver,
    point: usize,
) -> Result<Option<cablespace_equilibrium::Equilibrium>, TiltError> {
    let p = eval.grid().point(point);
    solver
        .solve(setup, &p, eval.tol_newtons())
        .map_err(|e| point_error(eval.grid(), point, e))
}

/// N_S of one arrangement in equilibrium mode and the sum of θ* (degrees) over its feasible
/// points, added in grid order. The points are solved in the serpentine order of the hybrid
/// walk (`block::serpentine`: consecutive points are neighbours, so the solver's hints, its
/// pool and the cube where the last branch and bound stopped, fit the next point more
/// often); each point's answer does not depend on the order. With `threshold`, stops as soon
/// as the arrangement can no longer reach `threshold` feasible points, on the tighter bounds
/// of [`top_k_tilt`].
pub fn evaluate_tilt(
    eval: &Evaluator,
    arr: &Arrangement,
    solver: &mut dyn TiltSolver,
    threshold: Option<&AtomicU32>,
) -> Result<(Evaluation, f64), TiltError> {
    let grid = eval.grid();
    let np = grid.len();
    let total = np as u32;
    let setup = setup_of(eval, arr)?;
    let mut n_feasible = 0u32;
    // θ* of each point in grid order (0 where infeasible: adding 0 changes no sum), so that
    // the sum is the one of the grid order whatever the order of the solves.
    let mut tilts = vec![0.0f64; np];
    if let Some(th) = threshold {
        return top_k_tilt(eval, &setup, solver, th, tilts);
    }
    for step in 0..np {
        let point = crate::block::serpentine(grid.divisions, np, step);
        if let Some(e) = solve_at(eval, &setup, solver, point)? {
            n_feasible += 1;
            tilts[point] = e.tilt.to_degrees();
        }
    }
    Ok((
        Evaluation {
            n_feasible,
            tested: total,
            pruned: false,
        },
        grid_sum(&tilts),
    ))
}

/// The sum of per-point tilts in grid order (the order the mean tilt is defined in).
fn grid_sum(tilts: &[f64]) -> f64 {
    tilts.iter().fold(0.0, |s, t| s + t)
}

/// [`evaluate_tilt`] for an exact top K, in three passes. First the solver's cheap sound
/// exclusion ([`TiltSolver::excludes`], the ball screen) at every point, in the serpentine
/// order: the points it leaves bound N_S from above, so the arrangement is pruned as soon as
/// they cannot reach `threshold`, before any branch and bound, SQP or scan. Then the dearer
/// proof ([`TiltSolver::excludes_deep`], the branch and bound) at the points left, pruning
/// alike. Then the full solve ([`TiltSolver::solve_open`]) at the points neither proved, in
/// the serpentine order, pruning as soon as the feasible ones plus those still to solve
/// cannot reach it. Every point's answer is
/// the one [`TiltSolver::solve`] gives, so an arrangement that is not pruned gets the same
/// N_S and tilt sum as without a threshold; one that is pruned could not have reached it
/// (the same sound rule as the other modes, with a tighter bound).
fn top_k_tilt(
    eval: &Evaluator,
    setup: &Setup,
    solver: &mut dyn TiltSolver,
    th: &AtomicU32,
    mut tilts: Vec<f64>,
) -> Result<(Evaluation, f64), TiltError> {
    let grid = eval.grid();
    let np = grid.len();
    let pruned = |n_feasible, tested: usize, tilts: &[f64]| {
        Ok((
            Evaluation {
                n_feasible,
                tested: tested as u32,
                pruned: true,
            },
            grid_sum(tilts),
        ))
    };
    // Pass 1: the cheap exclusion at every point, in walk order; `open` keeps that order.
    let mut excluded = vec![false; np];
    let mut open = Vec::with_capacity(np);
    for step in 0..np {
        let point = crate::block::serpentine(grid.divisions, np, step);
        let p = grid.point(point);
        let out = solver
            .excludes(setup, &p, eval.tol_newtons())
            .map_err(|e| point_error(grid, point, e))?;
        excluded[point] = out;
        if !out {
            open.push(point);
        }
        // Every point still to screen might be feasible.
        let bound = open.len() + np - step - 1;
        if (bound as u32) < th.load(Ordering::Relaxed) {
            return pruned(0, np - bound, &tilts);
        }
    }
    // Pass 1b: the dearer proofs at the points left, the branch and bound without splits
    // first (it fails fast where it cannot prove), then with them; in each, always next at
    // a point with the most excluded neighbours (grid edges count; the edge of the open
    // region is likelier proved, and every proof raises its neighbours), ties in walk order.
    let n = grid.divisions.map(|d| d as usize + 1);
    let boxed = n[0] * n[1] * n[2] == np;
    let neighbours = |point: usize| {
        let c = [point % n[0], (point / n[0]) % n[1], point / (n[0] * n[1])];
        let mut out = [None; 6];
        if boxed {
            for a in 0..3 {
                let stride = [1, n[0], n[0] * n[1]][a];
                out[2 * a] = (c[a] > 0).then(|| point - stride);
                out[2 * a + 1] = (c[a] + 1 < n[a]).then(|| point + stride);
            }
        }
        out
    };
    // Rank in walk order of the points open at the start, usize::MAX for the others.
    let mut rank = vec![usize::MAX; np];
    for (r, &point) in open.iter().enumerate() {
        rank[point] = r;
    }
    let by_rank = open.clone();
    let mut score = vec![0u8; np];
    let mut done = vec![false; np];
    let mut heap = std::collections::BinaryHeap::with_capacity(open.len());
    for depth in [0, CELL_DEPTH] {
        heap.clear();
        for &point in &open {
            let k = neighbours(point)
                .iter()
                .filter(|q| q.is_none_or(|q| excluded[q]))
                .count();
            score[point] = k as u8;
            done[point] = false;
            heap.push((k as u8, std::cmp::Reverse(rank[point])));
        }
        let start = open.len();
        let mut kept: Vec<usize> = Vec::with_capacity(open.len());
        let mut processed = 0;
        while let Some((k, std::cmp::Reverse(r))) = heap.pop() {
            let point = by_rank[r];
            if done[point] || k != score[point] {
                continue;
            }
            done[point] = true;
            processed += 1;
            let p = grid.point(point);
            let out = solver
                .excludes_deep(setup, &p, eval.tol_newtons(), depth)
                .map_err(|e| point_error(grid, point, e))?;
            if out {
                excluded[point] = true;
                for q in neighbours(point).into_iter().flatten() {
                    if rank[q] != usize::MAX && !excluded[q] && !done[q] {
                        score[q] += 1;
                        heap.push((score[q], std::cmp::Reverse(rank[q])));
                    }
                }
            } else {
                kept.push(point);
            }
            let bound = kept.len() + start - processed;
            if (bound as u32) < th.load(Ordering::Relaxed) {
                return pruned(0, np - bound, &tilts);
            }
        }
        kept.sort_by_key(|&q| rank[q]);
        open = kept;
    }
    // Pass 2: the full solve where the exclusion proved nothing.
    let mut n_feasible = 0u32;
    let decided = np - open.len();
    for (i, &point) in open.iter().enumerate() {
        let p = grid.point(point);
        let found = solver
            .solve_open(setup, &p, eval.tol_newtons())
            .map_err(|e| point_error(grid, point, e))?;
        if let Some(e) = found {
            n_feasible += 1;
            tilts[point] = e.tilt.to_degrees();
        }
        let remaining = (open.len() - i - 1) as u32;
        if n_feasible + remaining < th.load(Ordering::Relaxed) {
            return pruned(n_feasible, decided + i + 1, &tilts);
        }
    }
    Ok((
        Evaluation {
            n_feasible,
            tested: np as u32,
            pruned: false,
        },
        grid_sum(&tilts),
    ))
}

/// The first columns of a workspace in equilibrium mode (CSV header), before the tensions
/// `ten_<cable>` and `curvature`.
pub const TILT_HEADER: &str = "x,y,z,feasible,margin,tilt_deg,rot_x,rot_y,rot_z";

/// The CSV of a workspace in equilibrium mode: [`TILT_HEADER`], then `ten_<cable>` (N) for
/// every cable in cable order and `curvature` (N·m; `inf` where the pose has no free motion,
/// n_eff ≥ 6). Where no admissible orientation exists within θ_max: `feasible` 0, margin
/// `-inf` and empty fields. Never NaN.
pub fn tilt_workspace_csv(ws: &crate::Workspace, cables: &[String]) -> String {
    use cablespace_output::csv::push_f64;
    let mut s = String::with_capacity(ws.points.len() * 160);
    s.push_str(TILT_HEADER);
    for c in cables {
        s.push_str(",ten_");
        s.push_str(c);
    }
    s.push_str(",curvature\n");
    for (i, p) in ws.points.iter().enumerate() {
        for c in p {
            push_f64(&mut s, *c).expect("finite point");
            s.push(',');
        }
        match ws.equilibria.get(i).copied().flatten() {
            Some(e) => {
                s.push_str("1,");
                push_f64(&mut s, e.margin).expect("finite margin");
                s.push(',');
                push_f64(&mut s, e.tilt.to_degrees()).expect("finite tilt");
                for k in 0..3 {
                    s.push(',');
                    push_f64(&mut s, e.phi[k]).expect("finite rotation");
                }
                for t in &e.tensions[..cables.len()] {
                    s.push(',');
                    push_f64(&mut s, *t).expect("finite tension");
                }
                s.push(',');
                if e.curvature == f64::INFINITY {
                    // n_eff ≥ 6 with M of rank 6: no free motion (docs/model.md §9).
                    s.push_str("inf");
                } else {
                    push_f64(&mut s, e.curvature).expect("finite curvature");
                }
            }
            None => {
                s.push_str("0,-inf,,,,");
                for _ in 0..cables.len() {
                    s.push(',');
                }
                s.push(',');
            }
        }
        s.push('\n');
    }
    s
}

/// One point of a workspace in equilibrium mode as JSON (the CSV's fields; `null` where the
/// CSV is empty, and for an infinite curvature).
pub fn tilt_point_json(
    p: &[f64; 3],
    e: Option<&cablespace_equilibrium::Equilibrium>,
    n: usize,
) -> serde_json::Value {
    match e {
        Some(e) => serde_json::json!({
            "x": p[0], "y": p[1], "z": p[2], "feasible": true, "margin": e.margin,
            "tilt_deg": e.tilt.to_degrees(),
            "rot_x": e.phi[0], "rot_y": e.phi[1], "rot_z": e.phi[2],
            "tensions": &e.tensions[..n],
            "curvature": e.curvature.is_finite().then_some(e.curvature),
        }),
        None => serde_json::json!({
            "x": p[0], "y": p[1], "z": p[2], "feasible": false, "margin": null,
            "tilt_deg": null, "rot_x": null, "rot_y": null, "rot_z": null,
            "tensions": null, "curvature": null,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::evaluate_tilt;
    use crate::eval::Evaluator;
    use cablespace_equilibrium::{Equilibrium, EquilibriumError, Setup, SolverStats, TiltSolver};
    use cablespace_model::rng::Rng;
    use cablespace_model::{Grid, Mode, Robot};
    use nalgebra::Vector3;
    use std::collections::HashMap;
    use std::sync::atomic::AtomicU32;

    /// What a point is to [`Scripted`]: excluded by the cheap test, by the dear one from this
    /// depth on, feasible (with this tilt), or infeasible with neither proof.
    #[derive(Clone, Copy)]
    enum Kind {
        Cheap,
        Deep(usize),
        Feasible(f64),
        Hard,
    }

    /// A solver whose answers are scripted per position, consistent between its methods as
    /// the trait requires.
    struct Scripted(HashMap<[u64; 3], Kind>);

    impl Scripted {
        fn kind(&self, p: &Vector3<f64>) -> Kind {
            self.0[&[p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]]
        }
    }

    fn equilibrium(tilt: f64) -> Equilibrium {
        Equilibrium {
            phi: Vector3::new(tilt, 0.0, 0.0),
            tilt,
            tensions: [0.0; cablespace_feasibility::MAX_CABLES],
            margin: 1.0,
            curvature: 1.0,
            residual: 0.0,
        }
    }

    impl TiltSolver for Scripted {
        fn name(&self) -> &'static str {
            "scripted"
        }
        fn solve(
            &mut self,
            _: &Setup,
            p: &Vector3<f64>,
            _: f64,
        ) -> Result<Option<Equilibrium>, EquilibriumError> {
            Ok(match self.kind(p) {
                Kind::Feasible(t) => Some(equilibrium(t)),
                _ => None,
            })
        }
        fn excludes(
            &mut self,
            _: &Setup,
            p: &Vector3<f64>,
            _: f64,
        ) -> Result<bool, EquilibriumError> {
            Ok(matches!(self.kind(p), Kind::Cheap))
        }
        fn excludes_deep(
            &mut self,
            _: &Setup,
            p: &Vector3<f64>,
            _: f64,
            depth: usize,
        ) -> Result<bool, EquilibriumError> {
            match self.kind(p) {
                Kind::Cheap => panic!("the dear test after the cheap one proved"),
                Kind::Deep(d) => Ok(depth >= d),
                _ => Ok(false),
            }
        }
        fn solve_open(
            &mut self,
            s: &Setup,
            p: &Vector3<f64>,
            tol: f64,
        ) -> Result<Option<Equilibrium>, EquilibriumError> {
            assert!(
                matches!(self.kind(p), Kind::Feasible(_) | Kind::Hard),
                "solve_open at a point a test proved"
            );
            self.solve(s, p, tol)
        }
        fn stats(&self) -> SolverStats {
            SolverStats::default()
        }
    }

    /// The top K's pruning against scripted answers, at every threshold: pruned exactly when
    /// N_S is below it; otherwise N_S and the tilt sum of the run without a threshold. The
    /// scripts include the tight cases of each pass's bound (every point the cheap test
    /// leaves feasible, every point the dear test leaves feasible), where a bound one too
    /// small prunes an arrangement that reaches the threshold.
    #[test]
    fn pruning_is_exact_at_every_threshold() {
        let robot = Robot::preset("ls2n-psw").unwrap();
        let grid = Grid::new(
            robot.workspace.grid.min,
            robot.workspace.grid.max,
            [3, 2, 4],
        )
        .unwrap();
        let np = grid.len() as u32;
        let eval = Evaluator::new(&robot, Mode::Equilibrium, &grid, 1e-7);
        let arr = robot.arrangement(0).unwrap();
        let mut rng = Rng::new(5);
        // Probabilities of Cheap, Deep, Feasible (the rest Hard).
        let mixes = [
            (0.5, 0.2, 0.2),
            (0.7, 0.0, 0.3),
            (0.0, 0.6, 0.4),
            (0.3, 0.3, 0.4),
            (0.0, 0.0, 1.0),
            (0.9, 0.05, 0.05),
            (0.2, 0.2, 0.1),
        ];
        for (round, &(cheap, deep, feasible)) in mixes.iter().cycle().take(28).enumerate() {
            let mut script = HashMap::new();
            for i in 0..grid.len() {
                let p = grid.point(i);
                let u = rng.unit();
                let kind = if u < cheap {
                    Kind::Cheap
                } else if u < cheap + deep {
                    Kind::Deep(rng.below(2) as usize)
                } else if u < cheap + deep + feasible {
                    Kind::Feasible(rng.unit() * 0.17)
                } else {
                    Kind::Hard
                };
                script.insert([p.x.to_bits(), p.y.to_bits(), p.z.to_bits()], kind);
            }
            let mut solver = Scripted(script);
            let (full, sum) = evaluate_tilt(&eval, &arr, &mut solver, None).unwrap();
            let n = full.n_feasible;
            for th in 0..=np + 1 {
                let t = AtomicU32::new(th);
                let (ev, s) = evaluate_tilt(&eval, &arr, &mut solver, Some(&t)).unwrap();
                assert_eq!(ev.pruned, n < th, "round {round}: N_S {n}, threshold {th}");
                if ev.pruned {
                    assert!(ev.tested <= np && ev.n_feasible < th, "{ev:?}");
                } else {
                    assert_eq!((ev.n_feasible, ev.tested), (n, np));
                    assert_eq!(s.to_bits(), sum.to_bits(), "round {round}, threshold {th}");
                }
            }
        }
    }
}
