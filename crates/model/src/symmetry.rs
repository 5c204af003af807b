//! Symmetries of a robot (docs/model.md §11): the isometries of F0 that map the robot, its
//! grid and its problem onto themselves, found from the geometry and verified numerically,
//! never assumed.
//!
//! An isometry x ↦ S (x − o) + o (S orthogonal, o the centroid of the exits) is a symmetry
//! of a search in a mode when it maps every exit to an exit, every anchor to an anchor of
//! the same role (single candidates to single candidates), every loop to a loop (its
//! strands possibly swapped), the wrist's moment directions to themselves (with the sign of
//! the strand swap), the centre of mass, gravity, the external moment and the grid to
//! themselves, and, in hybrid mode, the wrist band's box to itself. Then the problem of an
//! arrangement at a point equals the problem of the mapped arrangement at the mapped point,
//! up to a permutation of the cables and the row map `L = diag(S, det S · S)`: both have the
//! same verdict, margin and least tilt, and an arrangement and its image have the same N_S.
//!
//! The candidates are the rotations about the vertical axis (along −g) through o and the
//! reflections through vertical planes containing it that map one exit onto another. Each
//! candidate that passes the exact checks is then verified on [`VERIFY_CASES`] random
//! arrangements and grid points (the cable columns, wrist columns and gravity wrench
//! compared through the model's own functions, at the config's orientation and, in
//! equilibrium mode, at random tilts); the group must be closed under composition.

use crate::arrangement::Arrangements;
use crate::config::Mode;
use crate::grid::Grid;
use crate::rng::Rng;
use crate::robot::Robot;
use nalgebra::{Matrix3, Rotation3, Unit, Vector3, Vector6};

/// Positions match when closer than this many frame diagonals.
pub const POSITION_TOL: f64 = 1e-9;
/// Directions, matrices and normalised columns match to this.
pub const DIRECTION_TOL: f64 = 1e-9;
/// Random (arrangement, grid point) cases on which every candidate is verified.
pub const VERIFY_CASES: usize = 64;

/// What kind of isometry an element is.
#[derive(Debug, Clone, PartialEq)]
pub enum Kind {
    /// The identity.
    Identity,
    /// A rotation about the vertical axis by `deg` degrees (counter-clockwise seen from
    /// above, in (0, 360)).
    Rotation {
        /// The angle (degrees).
        deg: f64,
    },
    /// A reflection through the vertical plane with horizontal unit normal `normal`.
    Reflection {
        /// The plane's normal (F0).
        normal: [f64; 3],
    },
}

/// One element of a robot's symmetry group, with what it maps.
#[derive(Debug, Clone, PartialEq)]
pub struct Element {
    /// Identity, rotation or reflection.
    pub kind: Kind,
    /// S (F0).
    pub linear: Matrix3<f64>,
    /// det S: +1 for a rotation, −1 for a reflection.
    pub det: f64,
    /// The axis' point o (the exits' centroid).
    pub centre: Vector3<f64>,
    /// Exit j ↦ `exits[j]`.
    pub exits: Vec<usize>,
    /// Anchor k ↦ `anchors[k]`.
    pub anchors: Vec<usize>,
    /// Loop i ↦ (`loops[i].0`, strands swapped `loops[i].1`).
    pub loops: Vec<(usize, bool)>,
    /// Single candidate at position c (config order) ↦ position `candidates[c]`.
    pub candidates: Vec<usize>,
}

/// A robot's symmetry group for one mode and grid ([`Symmetry::detect`]); the identity is
/// always its first element.
#[derive(Debug, Clone, PartialEq)]
pub struct Symmetry {
    /// The elements, identity first.
    pub elements: Vec<Element>,
    /// The arrangement numbering the elements act on.
    pub numbering: Arrangements,
    /// Number of loops (their strands are the first cables).
    loops: usize,
    /// The grid the elements map to itself.
    grid: Grid,
    /// Candidates refused, with the first reason each failed (for reports and tests).
    pub refused: Vec<String>,
}

impl Element {
    fn identity(robot: &Robot, centre: Vector3<f64>) -> Element {
        Element {
            kind: Kind::Identity,
            linear: Matrix3::identity(),
            det: 1.0,
            centre,
            exits: (0..robot.exits.len()).collect(),
            anchors: (0..robot.anchors.len()).collect(),
            loops: (0..robot.loops.len()).map(|i| (i, false)).collect(),
            candidates: (0..robot.single_candidates.len()).collect(),
        }
    }

    /// The image of a point of F0.
    pub fn map_position(&self, x: &Vector3<f64>) -> Vector3<f64> {
        self.linear * (x - self.centre) + self.centre
    }

    /// The image of a moment (a pseudovector): det S · S m.
    pub fn map_moment(&self, m: &Vector3<f64>) -> Vector3<f64> {
        self.linear * m * self.det
    }

    /// The image of a wrench [f; m] (moments about the plate's reference point, which maps
    /// with the plate): [S f; det S · S m].
    pub fn map_wrench(&self, w: &Vector6<f64>) -> Vector6<f64> {
        let f = self.linear * w.fixed_rows::<3>(0);
        let m = self.map_moment(&w.fixed_rows::<3>(3).into_owned());
        Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z)
    }

    /// The image of a tilt's rotation vector φ (of R R0ᵀ, F0): det S · S φ; its angle |φ|
    /// is unchanged.
    pub fn map_rotation_vector(&self, phi: &Vector3<f64>) -> Vector3<f64> {
        self.map_moment(phi)
    }

    /// Cable `c` (cable order) of an arrangement with single positions `choice` ↦ the cable
    /// of the image arrangement, and the image's single positions (increasing).
    fn cable_map(&self, loops: usize, choice: &[usize]) -> (Vec<usize>, Vec<usize>) {
        let mut image: Vec<usize> = choice.iter().map(|&c| self.candidates[c]).collect();
        let mut sorted = image.clone();
        sorted.sort_unstable();
        let mut map = Vec::with_capacity(2 * loops + choice.len());
        for &(j, swapped) in &self.loops[..loops] {
            map.push(2 * j + usize::from(swapped));
            map.push(2 * j + usize::from(!swapped));
        }
        for c in image.iter_mut() {
            let rank = sorted.binary_search(c).expect("image of a choice");
            map.push(2 * loops + rank);
        }
        (map, sorted)
    }

    /// A human-readable name ([`Kind::name`]).
    pub fn name(&self) -> String {
        self.kind.name()
    }
}

impl Kind {
    /// A human-readable name, e.g. `reflection through the vertical plane with normal
    /// [1.000000, 0.000000, 0.000000]`.
    pub fn name(&self) -> String {
        match self {
            Kind::Identity => "identity".into(),
            Kind::Rotation { deg } => format!("rotation by {deg:.6}° about the vertical axis"),
            Kind::Reflection { normal } => format!(
                "reflection through the vertical plane with normal [{:.6}, {:.6}, {:.6}]",
                normal[0], normal[1], normal[2]
            ),
        }
    }
}

impl Symmetry {
    /// The trivial group (identity only): what `--no-symmetry` uses.
    pub fn trivial(robot: &Robot, grid: &Grid) -> Symmetry {
        let centre = exit_centroid(robot);
        Symmetry {
            elements: vec![Element::identity(robot, centre)],
            numbering: robot.arrangements(),
            loops: robot.loops.len(),
            grid: grid.clone(),
            refused: Vec::new(),
        }
    }

    /// The symmetry group of `robot` for a search in `mode` on `grid` (see the module
    /// docs). Only verified elements are kept; when the verified ones do not form a group,
    /// the group is trivial.
    pub fn detect(robot: &Robot, mode: Mode, grid: &Grid) -> Symmetry {
        let mut sym = Symmetry::trivial(robot, grid);
        let centre = sym.elements[0].centre;
        for (seed, cand) in candidates(robot, centre).into_iter().enumerate() {
            match check(robot, mode, Some(grid), centre, &cand)
                .and_then(|e| verify(robot, mode, grid, &e, seed as u64 + 1).map(|()| e))
            {
                Ok(e) => sym.elements.push(e),
                Err(why) => sym.refused.push(why),
            }
        }
        // Closure: every product of two elements is an element (within tolerance).
        let closed = sym.elements.iter().all(|a| {
            sym.elements.iter().all(|b| {
                let ab = a.linear * b.linear;
                sym.elements
                    .iter()
                    .any(|c| (c.linear - ab).abs().max() <= DIRECTION_TOL)
            })
        });
        if !closed {
            let mut t = Symmetry::trivial(robot, grid);
            t.refused = sym.refused;
            t.refused
                .push("the verified candidates are not closed under composition".into());
            return t;
        }
        sym
    }

    /// Order of the group.
    pub fn order(&self) -> usize {
        self.elements.len()
    }

    /// Id of the image of arrangement `id` under element `g`.
    pub fn map_id(&self, g: usize, id: u64) -> u64 {
        if g == 0 {
            return id;
        }
        let el = &self.elements[g];
        let (choice, exits) = self.numbering.decode(id).expect("id in range");
        let (cables, singles) = el.cable_map(self.loops, &choice);
        let mut image = vec![0usize; exits.len()];
        for (c, &e) in exits.iter().enumerate() {
            image[cables[c]] = el.exits[e];
        }
        self.numbering
            .encode(&singles, &image)
            .expect("the image of an arrangement is an arrangement")
    }

    /// The cable of the image arrangement that cable `c` of arrangement `id` becomes under
    /// element `g`.
    pub fn map_cable(&self, g: usize, id: u64, c: usize) -> usize {
        let (choice, _) = self.numbering.decode(id).expect("id in range");
        self.elements[g].cable_map(self.loops, &choice).0[c]
    }

    /// Whether `id` is its orbit's representative: the smallest id of the orbit.
    pub fn is_representative(&self, id: u64) -> bool {
        (1..self.order()).all(|g| self.map_id(g, id) >= id)
    }

    /// The representative of `id`'s orbit.
    pub fn representative(&self, id: u64) -> u64 {
        (1..self.order())
            .map(|g| self.map_id(g, id))
            .fold(id, u64::min)
    }

    /// The orbit of `id`: its distinct images, increasing.
    pub fn orbit(&self, id: u64) -> Vec<u64> {
        let mut v: Vec<u64> = (0..self.order()).map(|g| self.map_id(g, id)).collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// Index of the grid point that point `idx` maps to under element `g`.
    pub fn map_point(&self, g: usize, idx: usize) -> usize {
        if g == 0 {
            return idx;
        }
        grid_image(&self.grid, &self.elements[g], idx).expect("the grid maps to itself")
    }
}

/// The rotation-vector maps φ ↦ det S · S φ of the robot's symmetries in equilibrium mode,
/// whatever the grid (identity first): the tilt solver scans a set of directions that they
/// map to itself, so that it answers a mirrored problem as the mirror image of the
/// original. Only the exact checks are made here (no numerical verification: a wrong map
/// would cost the solver symmetry, never a verdict).
pub fn tilt_maps(robot: &Robot) -> Vec<Matrix3<f64>> {
    let centre = exit_centroid(robot);
    let mut maps = vec![Matrix3::identity()];
    for cand in candidates(robot, centre) {
        if let Ok(e) = check(robot, Mode::Equilibrium, None, centre, &cand) {
            maps.push(e.linear * e.det);
        }
    }
    maps
}

/// The centroid of the exits.
pub fn exit_centroid(robot: &Robot) -> Vector3<f64> {
    let n = robot.exits.len().max(1) as f64;
    robot
        .exits
        .iter()
        .fold(Vector3::zeros(), |s, e| s + e.position)
        / n
}

fn diagonal(robot: &Robot) -> f64 {
    (robot.frame_max - robot.frame_min).norm()
}

/// The candidate isometries (linear parts): rotations about the vertical axis through `o`
/// and reflections through vertical planes containing it that send the first exit off the
/// axis to an exit at its height and radius.
fn candidates(robot: &Robot, o: Vector3<f64>) -> Vec<(Kind, Matrix3<f64>)> {
    let g = robot.gravity.norm();
    if g == 0.0 {
        return Vec::new();
    }
    let up = -robot.gravity / g;
    let tol = POSITION_TOL * diagonal(robot);
    let split = |x: &Vector3<f64>| {
        let d = x - o;
        let z = d.dot(&up);
        (z, d - up * z)
    };
    let Some((z0, h0)) = robot
        .exits
        .iter()
        .map(|e| split(&e.position))
        .find(|(_, h)| h.norm() > 1e3 * tol)
    else {
        return Vec::new();
    };
    let mut out: Vec<(Kind, Matrix3<f64>)> = Vec::new();
    let mut push = |k: Kind, m: Matrix3<f64>| {
        if (m - Matrix3::identity()).abs().max() > DIRECTION_TOL
            && !out
                .iter()
                .any(|(_, o)| (o - m).abs().max() <= DIRECTION_TOL)
        {
            out.push((k, m));
        }
    };
    for e in &robot.exits {
        let (z, h) = split(&e.position);
        if (z - z0).abs() > tol || (h.norm() - h0.norm()).abs() > tol {
            continue;
        }
        let angle = up.dot(&h0.cross(&h)).atan2(h0.dot(&h));
        if angle.abs() > 1e-12 {
            let r = Rotation3::from_axis_angle(&Unit::new_normalize(up), angle).into_inner();
            let deg = angle.to_degrees().rem_euclid(360.0);
            push(Kind::Rotation { deg }, r);
        }
        let d = h0 - h;
        let n = if d.norm() > tol {
            d.normalize()
        } else {
            up.cross(&h0).normalize()
        };
        let m = Matrix3::identity() - 2.0 * n * n.transpose();
        push(
            Kind::Reflection {
                normal: [n.x, n.y, n.z],
            },
            m,
        );
    }
    out
}

/// The exact checks of a candidate (see the module docs): its element, or why not.
fn check(
    robot: &Robot,
    mode: Mode,
    grid: Option<&Grid>,
    centre: Vector3<f64>,
    cand: &(Kind, Matrix3<f64>),
) -> Result<Element, String> {
    let (kind, s) = cand;
    let det = s.determinant().signum();
    let d = diagonal(robot);
    let tol = POSITION_TOL * d;
    let name = kind.name();
    let fail = |what: String| Err(format!("{name}: {what}"));
    let map = |x: &Vector3<f64>| s * (x - centre) + centre;
    // Exits to exits.
    let mut exits = Vec::with_capacity(robot.exits.len());
    for e in &robot.exits {
        let y = map(&e.position);
        match robot
            .exits
            .iter()
            .position(|f| (f.position - y).norm() <= tol)
        {
            Some(j) => exits.push(j),
            None => return fail(format!("exit {} has no image", e.name)),
        }
    }
    if !is_permutation(&exits) {
        return fail("two exits map to one".into());
    }
    // Anchors (plate frame): T = Rᵀ S R keeps the plate's orientation.
    let t = robot.rotation.transpose() * s * robot.rotation;
    let mut anchors = Vec::with_capacity(robot.anchors.len());
    for a in &robot.anchors {
        let y = t * a.position;
        match robot
            .anchors
            .iter()
            .position(|b| b.role == a.role && (b.position - y).norm() <= tol)
        {
            Some(k) => anchors.push(k),
            None => return fail(format!("anchor {} has no image of its role", a.name)),
        }
    }
    if !is_permutation(&anchors) {
        return fail("two anchors map to one".into());
    }
    let mut candidates = Vec::with_capacity(robot.single_candidates.len());
    for &k in &robot.single_candidates {
        match robot
            .single_candidates
            .iter()
            .position(|&c| c == anchors[k])
        {
            Some(c) => candidates.push(c),
            None => {
                return fail(format!(
                    "single candidate {} maps to {}, which is not a candidate",
                    robot.anchors[k].name, robot.anchors[anchors[k]].name
                ));
            }
        }
    }
    let mut loops = Vec::with_capacity(robot.loops.len());
    for (i, l) in robot.loops.iter().enumerate() {
        let (a, b) = (anchors[l[0]], anchors[l[1]]);
        match robot.loops.iter().position(|m| m.contains(&a)) {
            Some(j) if robot.loops[j].contains(&b) => loops.push((j, robot.loops[j][1] == a)),
            _ => return fail(format!("loop {} is not mapped to a loop", i + 1)),
        }
    }
    if (t * robot.center_of_mass - robot.center_of_mass).norm() > tol {
        return fail("the centre of mass is not on the axis".into());
    }
    if (s * robot.gravity - robot.gravity).norm() > DIRECTION_TOL * robot.gravity.norm() {
        return fail("gravity is not mapped to itself".into());
    }
    if mode != Mode::Platform {
        // The wrist: loop i's moment direction (column i of Aᵀ, F1) maps, as a moment, to
        // ± loop j's, the sign telling the strand swap (τ_i = r_d (t_a − t_b)).
        let at = robot.wrist.a().transpose();
        let scale = robot.wrist.sphere_radius;
        for (i, &(j, swapped)) in loops.iter().enumerate() {
            let ci = t * at.column(i) * det;
            let cj = at.column(j) * if swapped { -1.0 } else { 1.0 };
            if (ci - cj).norm() > DIRECTION_TOL * scale {
                return fail(format!(
                    "the wrist's wheel {} does not map to wheel {}{} (alpha, beta, gamma)",
                    i + 1,
                    j + 1,
                    if swapped { " reversed" } else { "" }
                ));
            }
        }
        let me = robot.wrist.external_moment;
        let mscale = DIRECTION_TOL * robot.tension_max * d + DIRECTION_TOL * me.norm();
        if (t * me * det - me).norm() > mscale {
            return fail("the external moment m_e is not mapped to itself".into());
        }
    }
    if mode == Mode::Hybrid {
        // The band |(W_SW t + m_e)_k| ≤ μ is a box in F0: its rows map by det S · S, which
        // must then be a signed permutation.
        let q = s * det;
        for r in 0..3 {
            let row = q.row(r);
            let big = row
                .iter()
                .filter(|v| (v.abs() - 1.0).abs() <= DIRECTION_TOL);
            let small = row.iter().filter(|v| v.abs() <= DIRECTION_TOL);
            if big.count() != 1 || small.count() != 2 {
                return fail(
                    "it does not map the wrist band's box |m_x|, |m_y|, |m_z| ≤ μ to itself".into(),
                );
            }
        }
    }
    let el = Element {
        kind: kind.clone(),
        linear: *s,
        det,
        centre,
        exits,
        anchors,
        loops,
        candidates,
    };
    if let Some(grid) = grid {
        let mut seen = vec![false; grid.len()];
        for idx in 0..grid.len() {
            match grid_image(grid, &el, idx) {
                Some(j) if !seen[j] => seen[j] = true,
                _ => return fail("the grid is not mapped to itself".into()),
            }
        }
    }
    Ok(el)
}

fn is_permutation(v: &[usize]) -> bool {
    let mut seen = vec![false; v.len()];
    v.iter()
        .all(|&i| i < v.len() && !std::mem::replace(&mut seen[i], true))
}

/// The grid point that point `idx` maps to, if the image is a grid point.
fn grid_image(grid: &Grid, el: &Element, idx: usize) -> Option<usize> {
    let y = el.map_position(&grid.point(idx));
    let size = (grid.max - grid.min)
        .norm()
        .max((grid.max + grid.min).norm());
    let tol = POSITION_TOL * size.max(1.0);
    let mut ijk = [0u32; 3];
    for a in 0..3 {
        let n = grid.divisions[a];
        let i = if n == 0 {
            0
        } else {
            let h = (grid.max[a] - grid.min[a]) / n as f64;
            let f = ((y[a] - grid.min[a]) / h).round();
            if !(0.0..=n as f64).contains(&f) {
                return None;
            }
            f as u32
        };
        if (grid.coord(a, i) - y[a]).abs() > tol {
            return None;
        }
        ijk[a] = i;
    }
    let nx = grid.divisions[0] as usize + 1;
    let ny = grid.divisions[1] as usize + 1;
    Some(ijk[0] as usize + nx * (ijk[1] as usize + ny * ijk[2] as usize))
}

/// The numerical verification of element `el` on [`VERIFY_CASES`] random arrangements and
/// grid points: the problems at the point and at its image are equal up to the cable
/// permutation and the row map.
fn verify(robot: &Robot, mode: Mode, grid: &Grid, el: &Element, seed: u64) -> Result<(), String> {
    let sym = Symmetry {
        elements: vec![Element::identity(robot, el.centre), el.clone()],
        numbering: robot.arrangements(),
        loops: robot.loops.len(),
        grid: grid.clone(),
        refused: Vec::new(),
    };
    let total = sym.numbering.count();
    let mut rng = Rng::new(seed);
    let fail = |what: String| Err(format!("{}: numerical check failed: {what}", el.name()));
    let close = |a: &Vector6<f64>, b: &Vector6<f64>, scale: f64| (a - b).norm() <= 1e-9 * scale;
    let wg = robot.gravity_wrench();
    let wscale = robot.mass * robot.gravity.norm() * (1.0 + diagonal(robot));
    if !close(&el.map_wrench(&wg), &wg, wscale) {
        return fail("the gravity wrench changes".into());
    }
    let me0 = robot.external_moment_f0();
    let tilt_max = robot.workspace.tilt_max_deg.to_radians();
    for _ in 0..VERIFY_CASES {
        let id = rng.below(total);
        let image = sym.map_id(1, id);
        let (a, b) = (robot.arrangement(id)?, robot.arrangement(image)?);
        let idx = rng.below(grid.len() as u64) as usize;
        let p = grid.point(idx);
        let q = grid.point(sym.map_point(1, idx));
        // Orientations: the config's, and in equilibrium mode a random tilt φ and its image.
        let mut poses = vec![(robot.rotation, robot.rotation)];
        if mode == Mode::Equilibrium {
            let phi = Vector3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5)
                .normalize()
                * tilt_max
                * rng.unit();
            let psi = el.map_rotation_vector(&phi);
            poses.push((
                Rotation3::new(phi).into_inner() * robot.rotation,
                Rotation3::new(psi).into_inner() * robot.rotation,
            ));
        }
        for (ra, rb) in &poses {
            let (ca, cb) = (ra * robot.center_of_mass, rb * robot.center_of_mass);
            if (el.linear * ca - cb).norm() > 1e-9 * diagonal(robot) {
                return fail("the centre of mass moves".into());
            }
            for c in 0..a.anchors.len() {
                let c2 = sym.map_cable(1, id, c);
                let ca = robot.cable_column_rotated(a.exits[c], a.anchors[c], &p, ra);
                let cb = robot.cable_column_rotated(b.exits[c2], b.anchors[c2], &q, rb);
                match (ca, cb) {
                    (None, None) => {}
                    (Some(x), Some(y)) if close(&el.map_wrench(&x), &y, 1.0 + diagonal(robot)) => {}
                    _ => {
                        return fail(format!(
                            "arrangement {id}, cable {c}, point {idx}: the cable's column does not map"
                        ));
                    }
                }
                if mode != Mode::Platform {
                    let wa = ra * robot.wrist.moment_map() * robot.loop_torque_matrix().column(c);
                    let wb = rb * robot.wrist.moment_map() * robot.loop_torque_matrix().column(c2);
                    let scale = robot.wrist.moment_map().norm() * robot.wrist.drum_radius;
                    if (el.map_moment(&wa) - wb).norm() > 1e-9 * scale {
                        return fail(format!(
                            "arrangement {id}, cable {c}: the wrist column does not map"
                        ));
                    }
                }
            }
        }
        if mode != Mode::Platform {
            let scale = 1e-9 * (me0.norm() + robot.tension_max * diagonal(robot));
            if (el.map_moment(&me0) - me0).norm() > scale {
                return fail("the external moment changes".into());
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn built_in_robot_has_its_mirror_in_every_mode() {
        let r = Robot::preset("ls2n-psw").unwrap();
        for mode in [Mode::Platform, Mode::Hybrid, Mode::Equilibrium] {
            let s = Symmetry::detect(&r, mode, &r.workspace.grid);
            assert_eq!(s.order(), 2, "{mode:?}: {:?}", s.refused);
            let m = &s.elements[1];
            assert!(matches!(m.kind, Kind::Reflection { .. }));
            let name = |k: usize| r.exits[m.exits[k]].name.clone();
            assert_eq!(name(0), "A4");
            assert_eq!(name(1), "A3");
            assert_eq!(name(4), "A8");
            assert_eq!(name(5), "A7");
            let an = |n: &str| {
                let k = r.anchors.iter().position(|a| a.name == n).unwrap();
                r.anchors[m.anchors[k]].name.clone()
            };
            assert_eq!(an("R1"), "R1");
            assert_eq!(an("R2"), "R5");
            assert_eq!(an("R6"), "R11");
            assert_eq!(an("R7"), "R15");
            assert_eq!(m.loops, vec![(0, true), (2, true), (1, true)]);
        }
    }

    #[test]
    fn orbits_are_involutive_for_a_mirror() {
        let r = Robot::preset("ls2n-psw").unwrap();
        let s = Symmetry::detect(&r, Mode::Hybrid, &r.workspace.grid);
        let mut rng = Rng::new(7);
        for _ in 0..1000 {
            let id = rng.below(s.numbering.count());
            let m = s.map_id(1, id);
            assert_eq!(s.map_id(1, m), id);
            assert_eq!(s.representative(id), id.min(m));
            assert_eq!(s.orbit(id).len(), if m == id { 1 } else { 2 });
        }
    }

    #[test]
    fn a_moved_exit_breaks_the_mirror() {
        let r = Robot::preset("ls2n-psw").unwrap();
        let text = r
            .toml
            .replacen("[ 1.70,  1.75, 3.90]", "[ 1.701,  1.75, 3.90]", 1);
        assert_ne!(text, r.toml);
        let r = Robot::from_toml(&text).unwrap();
        let s = Symmetry::detect(&r, Mode::Hybrid, &r.workspace.grid);
        assert_eq!(s.order(), 1);
    }

    #[test]
    fn a_drive_angle_breaks_the_mirror_except_in_platform_mode() {
        let r = Robot::preset("ls2n-psw").unwrap();
        let r = r
            .with_overrides(&["wrist.beta_deg=5".parse::<crate::Override>().unwrap()])
            .unwrap();
        for mode in [Mode::Hybrid, Mode::Equilibrium] {
            let s = Symmetry::detect(&r, mode, &r.workspace.grid);
            assert_eq!(s.order(), 1, "{mode:?}");
            assert!(
                s.refused.iter().any(|w| w.contains("wheel")),
                "{:?}",
                s.refused
            );
        }
        assert_eq!(
            Symmetry::detect(&r, Mode::Platform, &r.workspace.grid).order(),
            2
        );
    }

    #[test]
    fn an_off_axis_grid_breaks_the_mirror() {
        let r = Robot::preset("ls2n-psw").unwrap();
        let g = Grid::new(
            Vector3::new(-2.0, -1.75, 0.0),
            Vector3::new(1.0, 1.75, 4.0),
            [10, 10, 10],
        )
        .unwrap();
        let s = Symmetry::detect(&r, Mode::Hybrid, &g);
        assert_eq!(s.order(), 1);
        assert!(s.refused.iter().any(|w| w.contains("grid")));
    }
}

#[cfg(test)]
mod d3_tests {
    use super::*;

    const D3: &str = include_str!("../../../examples/robots/d3-hexagon.toml");

    #[test]
    fn the_hexagonal_robot_has_order_six_where_its_band_and_grid_allow() {
        let r = Robot::from_toml(D3).unwrap();
        let g = &r.workspace.grid;
        let order = |m| Symmetry::detect(&r, m, g).order();
        assert_eq!(order(Mode::Platform), 6);
        assert_eq!(order(Mode::Equilibrium), 6);
        // The band is a box in F0: only the mirror x → −x keeps it.
        let h = Symmetry::detect(&r, Mode::Hybrid, g);
        assert_eq!(h.order(), 2, "{:?}", h.refused);
        assert!(h.refused.iter().any(|w| w.contains("band")));
        // A square grid keeps the mirror x → −x only.
        let sq = Grid::new(
            Vector3::new(-1.0, -1.0, 1.0),
            Vector3::new(1.0, 1.0, 3.0),
            [4, 4, 2],
        )
        .unwrap();
        assert_eq!(Symmetry::detect(&r, Mode::Platform, &sq).order(), 2);
        // Orbits of the full group have 1, 2, 3 or 6 members, and the group acts.
        let s = Symmetry::detect(&r, Mode::Platform, g);
        for id in (0..s.numbering.count()).step_by(997) {
            let o = s.orbit(id);
            assert!([1, 2, 3, 6].contains(&o.len()), "{id}: {o:?}");
            assert!(o.iter().all(|&m| s.orbit(m) == o));
            assert_eq!(s.representative(id), o[0]);
        }
    }
}
