//! The global scan of the ball |φ| ≤ θ_max (docs/model.md §9): rays from φ = 0 in many
//! directions, sign changes of g = det[M | w′] along each ray, bisection to the root, and
//! the first admissible root of each ray. Every orientation of the surface lies on the ray
//! of its own direction, so the least admissible root over all rays is θ*; a finite set of
//! directions approaches it from above, and a pattern search over directions around the
//! best rays refines it.

use crate::pose::{G_NOISE, Lanes, Pose, exp_so3};
use crate::setup::Setup;
use crate::verify::{Equilibrium, examine};
use nalgebra::{Matrix3, Vector3};

/// How finely the ball is scanned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanParams {
    /// Number of ray directions (a Fibonacci sphere).
    pub directions: usize,
    /// Samples of g along each ray, from 0 to the radius.
    pub steps: usize,
    /// Rays refined by a pattern search (the best ones found).
    pub refine: usize,
}

/// The reference scan: 1,000 directions (≈ 6.4° apart) × 40 radial samples, the best 3
/// rays refined.
pub const REFERENCE_SCAN: ScanParams = ScanParams {
    directions: 1000,
    steps: 40,
    refine: 3,
};

/// The coarse scan of the fast solver's fallback.
pub const COARSE_SCAN: ScanParams = ScanParams {
    directions: 120,
    steps: 12,
    refine: 1,
};

/// About `k` directions spread evenly on the unit sphere, as a set that every map of
/// `maps` (orthogonal, the identity first) sends to itself: the images under every map of
/// the Fibonacci lattice of ⌈k / maps.len()⌉ points, seed after seed. A scan over such a
/// set answers a mirrored problem as the mirror image of the original (docs/model.md §11).
pub fn symmetric_directions(k: usize, maps: &[nalgebra::Matrix3<f64>]) -> Vec<Vector3<f64>> {
    let m = maps.len().max(1);
    let seeds = fibonacci_sphere(k.div_ceil(m));
    if maps.len() <= 1 {
        return seeds;
    }
    seeds
        .iter()
        .flat_map(|d| maps.iter().map(move |q| q * d))
        .collect()
}

/// `k` directions spread evenly on the unit sphere (Fibonacci lattice).
pub fn fibonacci_sphere(k: usize) -> Vec<Vector3<f64>> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..k)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / k as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let a = golden * i as f64;
            Vector3::new(r * a.cos(), r * a.sin(), z)
        })
        .collect()
}

/// What the scan needs of a position: the first admissible equilibrium along a ray, and
/// the one at φ = 0. [`Rays`] (n_eff = 5: roots of det[M | w′]) and
/// [`crate::region::RegionRays`] (n_eff ≥ 6: the boundary of the admissible region).
pub(crate) trait RayScan {
    /// The first admissible equilibrium on ray `n` with tilt in (0, r_max]; the samples
    /// beyond `limit` need not be taken.
    fn first(
        &mut self,
        n: &Vector3<f64>,
        r_max: f64,
        limit: f64,
        steps: usize,
    ) -> Option<Equilibrium>;
    /// [`RayScan::first`] on direction `d` of the scan's set (`n`), which a table of its
    /// samples may serve.
    fn first_of(
        &mut self,
        d: usize,
        n: &Vector3<f64>,
        r_max: f64,
        limit: f64,
        steps: usize,
    ) -> Option<Equilibrium> {
        let _ = d;
        self.first(n, r_max, limit, steps)
    }
    /// The admissible equilibrium at φ = 0, if there is one.
    fn origin(&mut self) -> Option<Equilibrium>;
    /// The vertical, on which the refinement builds its tangent frames.
    fn up(&self) -> Vector3<f64>;
    /// The least tilt decrease (rad) that counts as a move of the refinement, and the most
    /// moves it makes: a boundary found by bisection can descend by rounding-size steps
    /// for ever along a curved valley. None for roots of det[M | w′] (n_eff = 5).
    fn refine_limits(&self) -> (f64, usize) {
        (0.0, usize::MAX)
    }
}

/// Most samples per ray that are planned ahead and taken up to four at a time
/// ([`Rays::sample`]); finer rays take theirs one at a time.
const MAX_PLAN: usize = 64;

/// The samples of one ray: those planned (bit i: sample i) and those taken (their values
/// in [`Rays::vals`]).
#[derive(Clone, Copy, Default)]
struct Samples {
    plan: u64,
    got: u64,
}

/// The equilibrium function along rays from one position.
pub(crate) struct Rays<'a> {
    pub s: &'a Setup,
    pub p: Vector3<f64>,
    pub tol: f64,
    /// g at φ = 0 (NaN where a cable has zero length).
    pub g0: f64,
    /// Evaluations of g so far.
    pub evals: u64,
    /// When not empty: cubes (centre, half side) outside of which no admissible
    /// equilibrium lies within the ball ([`crate::screen::Screen::uncertain_cells`]); the
    /// parts of a ray outside them are not sampled.
    pub cubes: &'a [(Vector3<f64>, f64)],
    /// The parameter intervals of the current ray inside those cubes (scratch, lent by the
    /// caller through [`Rays::within`] so that a scan allocates nothing).
    pub spans: Vec<(f64, f64)>,
    /// The orientations of the scan's fixed samples, when the caller keeps them
    /// ([`Rays::with_rotations`]).
    rotations: Option<&'a RayRotations>,
    /// The orientations of the current ray's fixed samples, when it is a direction of the
    /// table ([`RayScan::first_of`]).
    row: Option<&'a [Matrix3<f64>]>,
    /// Whether samples are planned ahead and taken up to four at a time (the default; off,
    /// one at a time as [`Rays::g`]: the tests' reference).
    pub(crate) paired: bool,
    /// The values of the current ray's samples taken so far ([`Samples::got`]).
    vals: [f64; MAX_PLAN],
    /// Scratch of [`Pose::g_normalised_lanes`], two and four lanes.
    cols2: Lanes<2>,
    cols4: Lanes<4>,
}

/// The orientations exp(\[φ\]×) R0 of a scan's fixed samples φ = n·r_max·i/steps (i ≥ 1),
/// per direction n of its set: the same for every position and arrangement of a robot, so
/// a solver computes them once ([`Pose::g_normalised_rot`] then skips the exponential).
#[derive(Debug, Clone, PartialEq)]
pub struct RayRotations {
    dirs: Vec<Vector3<f64>>,
    r_max: f64,
    steps: usize,
    r0: Matrix3<f64>,
    rots: Vec<Matrix3<f64>>,
}

impl RayRotations {
    /// The table for `dirs`, radius `r_max`, `steps` samples per ray and orientation `r0`.
    pub fn new(dirs: &[Vector3<f64>], r_max: f64, steps: usize, r0: &Matrix3<f64>) -> RayRotations {
        let mut rots = Vec::with_capacity(dirs.len() * steps);
        for n in dirs {
            for i in 1..=steps {
                rots.push(exp_so3(&(n * (r_max * i as f64 / steps as f64))) * r0);
            }
        }
        RayRotations {
            dirs: dirs.to_vec(),
            r_max,
            steps,
            r0: *r0,
            rots,
        }
    }

    /// Whether it is the table for these parameters.
    pub fn fits(&self, dirs: &[Vector3<f64>], r_max: f64, steps: usize, r0: &Matrix3<f64>) -> bool {
        self.r_max == r_max && self.steps == steps && self.r0 == *r0 && self.dirs == dirs
    }

    /// The orientations of samples 1..=steps of direction `d`, when it is `n` and the
    /// table's radius and steps are these.
    fn row(&self, d: usize, n: &Vector3<f64>, r_max: f64, steps: usize) -> Option<&[Matrix3<f64>]> {
        (self.r_max == r_max && self.steps == steps && self.dirs.get(d) == Some(n))
            .then(|| &self.rots[d * steps..(d + 1) * steps])
    }
}

impl<'a> Rays<'a> {
    pub fn new(s: &'a Setup, p: &Vector3<f64>, tol: f64) -> Rays<'a> {
        let g0 = Pose::g_normalised_at(s, p, &Vector3::zeros());
        Rays {
            s,
            p: *p,
            tol,
            g0,
            evals: 1,
            cubes: &[],
            spans: Vec::new(),
            rotations: None,
            row: None,
            paired: true,
            vals: [0.0; MAX_PLAN],
            cols2: [[[0.0; 2]; 6]; crate::setup::MAX_CABLES],
            cols4: [[[0.0; 4]; 6]; crate::setup::MAX_CABLES],
        }
    }

    /// The same rays, with the orientations of the scan's fixed samples from `table` (the
    /// same values).
    pub fn with_rotations(mut self, table: &'a RayRotations) -> Rays<'a> {
        if table.r0 == self.s.r0 {
            self.rotations = Some(table);
        }
        self
    }

    /// The same rays, sampled only inside `cubes` (every admissible equilibrium within the
    /// ball lies in one of them; empty: everywhere), with `spans` as scratch (take it back
    /// from [`Rays::spans`] after the scan).
    pub fn within(mut self, cubes: &'a [(Vector3<f64>, f64)], spans: Vec<(f64, f64)>) -> Rays<'a> {
        self.cubes = cubes;
        self.spans = spans;
        self
    }

    /// The intervals of t ∈ [0, r_max] where t·n lies in a cube of `cubes` (closed cubes,
    /// widened by 10⁻⁹ of their half side against rounding).
    fn spans_of(&mut self, n: &Vector3<f64>, r_max: f64) {
        self.spans.clear();
        // The slab parameters by the reciprocals of the direction's components: a rounding
        // of an ulp or two, far inside the cubes' widening.
        let inv = n.map(|x| 1.0 / x);
        for &(c, h) in self.cubes {
            let h = h * (1.0 + 1e-9);
            let (mut lo, mut hi) = (0.0f64, r_max);
            for i in 0..3 {
                let (a, b) = (c[i] - h, c[i] + h);
                if n[i].abs() < 1e-300 {
                    if a > 0.0 || b < 0.0 {
                        hi = -1.0;
                    }
                } else {
                    let (t0, t1) = (a * inv[i], b * inv[i]);
                    lo = lo.max(t0.min(t1));
                    hi = hi.min(t0.max(t1));
                }
            }
            if lo <= hi {
                let pad = 1e-12 * r_max;
                self.spans.push((lo - pad, hi + pad));
            }
        }
    }

    /// Whether the segment [a, b] of the current ray meets a cube (always, without cubes).
    fn open(&self, a: f64, b: f64) -> bool {
        self.cubes.is_empty() || self.spans.iter().any(|&(lo, hi)| lo <= b && hi >= a)
    }

    fn g(&mut self, phi: &Vector3<f64>) -> f64 {
        self.evals += 1;
        Pose::g_normalised_at(self.s, &self.p, phi)
    }

    /// g at sample `i` of ray `n` (radius r_max·i/steps), from `got` when taken already.
    /// Otherwise it is taken together with the next samples of `plan` (the samples the ray
    /// will take, in order) not yet taken, up to four at a time
    /// ([`Pose::g_normalised_lanes`], bit for bit [`Rays::g`]).
    fn sample(
        &mut self,
        n: &Vector3<f64>,
        r_max: f64,
        steps: usize,
        i: usize,
        s: &mut Samples,
    ) -> f64 {
        if s.got & (1 << i) != 0 {
            return self.vals[i];
        }
        // The orientation of sample k: from the table when the ray is one of its
        // directions, else exp([φ]×) R0 as `Rays::g` computes it.
        let row = self.row;
        let rot = |k: usize| match row {
            Some(row) => row[k - 1],
            None => exp_so3(&(n * (r_max * k as f64 / steps as f64))) * self.s.r0,
        };
        // The next planned samples not taken yet: up to three.
        let mut later = s.plan & !s.got & u64::MAX.checked_shl(i as u32 + 1).unwrap_or(0);
        let mut next = [i; 3];
        let mut count = 0;
        while later != 0 && count < 3 {
            next[count] = later.trailing_zeros() as usize;
            later &= later - 1;
            count += 1;
        }
        if count >= 2 {
            // Four lanes (with three samples, the last one twice).
            let k = [next[0], next[1], if count == 3 { next[2] } else { next[1] }];
            self.evals += 1 + count as u64;
            let g = Pose::g_normalised_lanes(
                self.s,
                &self.p,
                &[rot(i), rot(k[0]), rot(k[1]), rot(k[2])],
                &mut self.cols4,
            );
            self.vals[i] = g[0];
            for (j, &kj) in k.iter().enumerate() {
                self.vals[kj] = g[j + 1];
                s.got |= 1 << kj;
            }
            s.got |= 1 << i;
            g[0]
        } else if count == 1 {
            let k = next[0];
            self.evals += 2;
            let [a, b] =
                Pose::g_normalised_lanes(self.s, &self.p, &[rot(i), rot(k)], &mut self.cols2);
            self.vals[i] = a;
            self.vals[k] = b;
            s.got |= (1 << i) | (1 << k);
            a
        } else {
            self.evals += 1;
            let g = Pose::g_normalised_rot(self.s, &self.p, &rot(i));
            self.vals[i] = g;
            s.got |= 1 << i;
            g
        }
    }

    /// The equilibrium at `phi` if it is one and admissible.
    fn admissible_at(&mut self, phi: &Vector3<f64>) -> Option<Equilibrium> {
        self.evals += 1;
        examine(self.s, &self.p, phi).filter(|e| e.admissible(self.s, self.tol))
    }

    /// The root of g on the segment (a, b) of ray `n`, where g changes sign (g(a) = fa,
    /// g(b) = fb): regula falsi with the Illinois modification, bisection when a step
    /// leaves the bracket.
    fn root(&mut self, n: &Vector3<f64>, mut a: f64, mut fa: f64, mut b: f64, mut fb: f64) -> f64 {
        let mut side = 0i8;
        let mut c = 0.5 * (a + b);
        for _ in 0..100 {
            c = (a * fb - b * fa) / (fb - fa);
            if !(c > a && c < b) {
                c = 0.5 * (a + b);
            }
            let fc = self.g(&(n * c));
            if !fc.is_finite() || fc.abs() < 1e-3 * G_NOISE || b - a < 1e-14 {
                return c;
            }
            if (fc > 0.0) == (fb > 0.0) {
                (b, fb) = (c, fc);
                if side == -1 {
                    fa *= 0.5;
                }
                side = -1;
            } else {
                (a, fa) = (c, fc);
                if side == 1 {
                    fb *= 0.5;
                }
                side = 1;
            }
        }
        c
    }
}

impl RayScan for Rays<'_> {
    /// The first admissible equilibrium on ray `n` with tilt in (0, r_max], sampling g at
    /// `steps` equal steps: each sign change is solved for its root, and each sample where
    /// |g| is at rounding level ([`G_NOISE`]) is examined as it is. The samples beyond
    /// `limit` are not taken (an equilibrium found there may be returned): the answer,
    /// when below `limit`, does not depend on it.
    fn first(
        &mut self,
        n: &Vector3<f64>,
        r_max: f64,
        limit: f64,
        steps: usize,
    ) -> Option<Equilibrium> {
        if !self.cubes.is_empty() {
            self.spans_of(n, r_max);
            if self.spans.is_empty() {
                return None;
            }
        }
        // The samples the loop below takes when it does not return early, planned ahead so
        // that they can be taken up to four at a time (the same values: `Rays::sample`).
        let mut smp = Samples::default();
        let planned = self.paired && steps < MAX_PLAN;
        if planned {
            let (mut ra, mut have) = (0.0, true);
            for i in 1..=steps {
                if ra >= limit {
                    break;
                }
                let r = r_max * i as f64 / steps as f64;
                if !self.open(ra, r) {
                    (ra, have) = (r, false);
                    continue;
                }
                if !have {
                    smp.plan |= 1 << (i - 1);
                }
                smp.plan |= 1 << i;
                (ra, have) = (r, true);
            }
        }
        // A sample not taken (its segments outside every cube) is None; taken late, as the
        // start of a segment that meets a cube, it is examined as it would have been.
        let (mut ra, mut ga) = (0.0, Some(self.g0));
        for i in 1..=steps {
            if ra >= limit {
                break;
            }
            let r = r_max * i as f64 / steps as f64;
            if !self.open(ra, r) {
                (ra, ga) = (r, None);
                continue;
            }
            let g_a = match ga {
                Some(g) => g,
                None => {
                    let g = if planned {
                        self.sample(n, r_max, steps, i - 1, &mut smp)
                    } else {
                        self.g(&(n * ra))
                    };
                    if g.is_finite()
                        && g.abs() < G_NOISE
                        && let Some(e) = self.admissible_at(&(n * ra))
                    {
                        return Some(e);
                    }
                    g
                }
            };
            let g = if planned {
                self.sample(n, r_max, steps, i, &mut smp)
            } else {
                self.g(&(n * r))
            };
            if g.is_finite() {
                if g.abs() < G_NOISE {
                    if let Some(e) = self.admissible_at(&(n * r)) {
                        return Some(e);
                    }
                } else if g_a.is_finite() && g_a.abs() >= G_NOISE && (g > 0.0) != (g_a > 0.0) {
                    let root = self.root(n, ra, g_a, r, g);
                    if let Some(e) = self.admissible_at(&(n * root)) {
                        return Some(e);
                    }
                }
            }
            (ra, ga) = (r, Some(g));
        }
        None
    }

    fn first_of(
        &mut self,
        d: usize,
        n: &Vector3<f64>,
        r_max: f64,
        limit: f64,
        steps: usize,
    ) -> Option<Equilibrium> {
        self.row = self.rotations.and_then(|t| t.row(d, n, r_max, steps));
        let found = self.first(n, r_max, limit, steps);
        self.row = None;
        found
    }

    /// The equilibrium at φ = 0, if g vanishes there (to rounding) and it is admissible.
    fn origin(&mut self) -> Option<Equilibrium> {
        if self.g0.abs() < G_NOISE {
            self.admissible_at(&Vector3::zeros())
        } else {
            None
        }
    }

    fn up(&self) -> Vector3<f64> {
        self.s.up
    }
}

/// The least admissible tilt found by scanning with `params` (over `dirs`, the
/// [`fibonacci_sphere`] of `params.directions`) up to `r_max`, refined around the best
/// rays. `None` when no ray meets an admissible equilibrium.
pub(crate) fn scan<R: RayScan>(
    rays: &mut R,
    dirs: &[Vector3<f64>],
    params: &ScanParams,
    r_max: f64,
) -> Option<Equilibrium> {
    if let Some(e) = rays.origin() {
        return Some(e);
    }
    // The best rays (tilt, direction), fewest first.
    let mut best: Vec<(f64, Vector3<f64>, Equilibrium)> = Vec::new();
    let keep = params.refine.max(1);
    for (d, n) in dirs.iter().enumerate() {
        let limit = if best.len() == keep {
            best[keep - 1].0
        } else {
            r_max
        };
        // Samples at fixed radii (of r_max), whatever the rays scanned before: the best
        // rays do not depend on the order of the directions.
        if let Some(e) = rays.first_of(d, n, r_max, limit, params.steps) {
            best.push((e.tilt, *n, e));
            best.sort_by(|a, b| a.0.total_cmp(&b.0));
            best.truncate(keep);
        }
    }
    let mut winner = best.first().map(|b| b.2)?;
    let spacing = (4.0 * std::f64::consts::PI / params.directions as f64).sqrt();
    for &(_, n0, e0) in best.iter().take(params.refine) {
        let e = refine(rays, n0, e0, spacing, params.steps);
        if e.tilt < winner.tilt {
            winner = e;
        }
    }
    Some(winner)
}

/// Pattern search over ray directions around `n0` (whose first admissible root is `e0`):
/// moves to the neighbouring direction whose first admissible root is nearest, when one is
/// nearer, halving the step when none is, down to 1e-7 rad. The four neighbours lie along
/// a tangent frame built on the vertical, which every symmetry of the robot maps to the
/// frame at the mapped direction (up to signs), and the best of the four is taken: a
/// mirrored problem is refined as the mirror image of the original.
pub(crate) fn refine<R: RayScan>(
    rays: &mut R,
    n0: Vector3<f64>,
    e0: Equilibrium,
    spacing: f64,
    steps: usize,
) -> Equilibrium {
    let (mut n, mut e) = (n0, e0);
    let mut step = spacing;
    let up = rays.up();
    let (gain, max_moves) = rays.refine_limits();
    let mut moves = 0;
    while step > 1e-7 && moves < max_moves {
        let c = n.cross(&up);
        let t1 = if c.norm() > 1e-6 {
            c.normalize()
        } else {
            n.cross(&Vector3::x()).normalize()
        };
        let t2 = n.cross(&t1);
        let mut next: Option<(Vector3<f64>, Equilibrium)> = None;
        for d in [t1, -t1, t2, -t2] {
            let m = (n + d * step).normalize();
            let bar = next.as_ref().map_or(e.tilt, |b| b.1.tilt);
            if let Some(c) = rays.first(&m, e.tilt, bar, steps)
                && c.tilt < bar
                && c.tilt < e.tilt - gain
            {
                next = Some((m, c));
            }
        }
        match next {
            Some((m, c)) => {
                (n, e) = (m, c);
                moves += 1;
            }
            None => step *= 0.5,
        }
    }
    e
}
