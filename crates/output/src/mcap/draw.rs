//! Turns a [`Scene`] into Foxglove messages: what is drawn, where, and in which colour.

use base64::Engine as _;

use super::foxglove::*;
use super::scene::Scene;
use super::{FRAME_PLATE, FRAME_WORLD};
use crate::csv::fmt_f64;

/// The messages of one scene, one per topic.
pub(crate) struct SceneMessages {
    pub tf: FrameTransform,
    pub frame: SceneUpdate,
    pub plate: SceneUpdate,
    pub cables: SceneUpdate,
    pub workspace: PointCloud,
}

/// Something in a scene that cannot be written: what, and its value.
pub(crate) type Invalid = (String, f64);

const FRAME_COLOR: Color = Color::rgba(0.75, 0.75, 0.78, 1.0);
const EXIT_COLOR: Color = Color::rgba(1.0, 0.55, 0.1, 1.0);
const SINGLE_COLOR: Color = Color::rgba(0.25, 0.55, 1.0, 1.0);
const LOOP_COLOR: Color = Color::rgba(0.2, 0.85, 0.35, 1.0);
const PLATE_COLOR: Color = Color::rgba(0.55, 0.58, 0.7, 0.45);
const TEXT_COLOR: Color = Color::rgba(1.0, 1.0, 1.0, 1.0);
const AXIS_COLORS: [Color; 3] = [
    Color::rgba(0.9, 0.2, 0.2, 1.0),
    Color::rgba(0.2, 0.8, 0.2, 1.0),
    Color::rgba(0.25, 0.45, 1.0, 1.0),
];
/// Opacity of anchor candidates that no cable uses.
const UNUSED_ALPHA: f64 = 0.3;
/// Colour of infeasible workspace points (RGBA bytes): grey, nearly transparent.
const INFEASIBLE_RGBA: [u8; 4] = [128, 128, 128, 40];

/// Bytes per workspace point: x, y, z (float32), red, green, blue, alpha (uint8),
/// margin (float32).
pub(crate) const POINT_STRIDE: u32 = 20;

/// Viridis, sampled at 0, 1/8, …, 1 (sRGB bytes).
const VIRIDIS: [[u8; 3]; 9] = [
    [68, 1, 84],
    [71, 45, 123],
    [59, 82, 139],
    [44, 114, 142],
    [33, 145, 140],
    [40, 174, 128],
    [94, 201, 98],
    [170, 220, 50],
    [253, 231, 37],
];

/// Colour of `t ∈ [0, 1]` on the viridis colormap.
pub(crate) fn viridis(t: f64) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let s = t * (VIRIDIS.len() - 1) as f64;
    let i = (s.floor() as usize).min(VIRIDIS.len() - 2);
    let f = s - i as f64;
    let mut c = [0u8; 3];
    for k in 0..3 {
        let a = VIRIDIS[i][k] as f64;
        let b = VIRIDIS[i + 1][k] as f64;
        c[k] = (a + (b - a) * f).round() as u8;
    }
    c
}

fn check3(p: &[f64; 3], what: impl Fn() -> String) -> Result<(), Invalid> {
    for (axis, &c) in ["x", "y", "z"].iter().zip(p) {
        if !c.is_finite() {
            return Err((format!("{axis} of {}", what()), c));
        }
    }
    Ok(())
}

/// Checks the scene and returns its plate orientation, normalised.
fn validate(scene: &Scene) -> Result<Quaternion, Invalid> {
    check3(&scene.frame_min, || "frame_min".into())?;
    check3(&scene.frame_max, || "frame_max".into())?;
    check3(&scene.plate_position, || "plate_position".into())?;
    for (name, p) in &scene.exits {
        check3(p, || format!("exit {name}"))?;
    }
    for a in &scene.anchors {
        check3(&a.position_f1, || format!("anchor {}", a.name))?;
    }
    for c in &scene.cables {
        check3(&c.exit_world, || format!("exit end of cable {}", c.name))?;
        check3(&c.anchor_world, || {
            format!("anchor end of cable {}", c.name)
        })?;
    }
    for (i, g) in scene.grid.iter().enumerate() {
        check3(&g.position, || format!("grid point {i}"))?;
        if g.margin.is_nan() {
            return Err((format!("margin of grid point {i}"), g.margin));
        }
    }
    let q = scene.plate_orientation;
    let norm = q.iter().map(|c| c * c).sum::<f64>().sqrt();
    if !(norm.is_finite() && norm > 1e-12) {
        return Err(("norm of plate_orientation".into(), norm));
    }
    Ok(Quaternion {
        x: q[0] / norm,
        y: q[1] / norm,
        z: q[2] / norm,
        w: q[3] / norm,
    })
}

fn fmt3(p: &[f64; 3]) -> String {
    // Finite (validated), so fmt_f64 cannot fail.
    let f = |x: f64| fmt_f64(x).unwrap_or_default();
    format!("[{}, {}, {}]", f(p[0]), f(p[1]), f(p[2]))
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn sphere(at: [f64; 3], diameter: f64, color: Color) -> SpherePrimitive {
    SpherePrimitive {
        pose: Pose::at(at),
        size: [diameter; 3].into(),
        color,
    }
}

/// A label that faces the camera, `px` pixels high.
fn label(at: [f64; 3], text: &str, px: f64, color: Color) -> TextPrimitive {
    TextPrimitive {
        pose: Pose::at(at),
        billboard: true,
        font_size: px,
        scale_invariant: true,
        color,
        text: text.to_owned(),
    }
}

/// Segments `0-1, 2-3, …`, `px` pixels thick.
fn segments(points: Vec<[f64; 3]>, px: f64, color: Color, colors: Vec<Color>) -> LinePrimitive {
    LinePrimitive {
        kind: LineType::List,
        pose: Pose::at([0.0; 3]),
        thickness: px,
        scale_invariant: true,
        points: points.into_iter().map(Point3::from).collect(),
        color,
        colors,
        indices: Vec::new(),
    }
}

/// Coordinate axes at the origin: x red, y green, z blue.
fn axes(length: f64) -> LinePrimitive {
    let mut points = Vec::new();
    let mut colors = Vec::new();
    for k in 0..3 {
        let mut tip = [0.0; 3];
        tip[k] = length;
        points.extend([[0.0; 3], tip]);
        colors.extend([AXIS_COLORS[k]; 2]);
    }
    segments(points, 2.0, AXIS_COLORS[0], colors)
}

/// The 12 edges of the box `[lo, hi]` as a line list.
fn box_edges(lo: [f64; 3], hi: [f64; 3]) -> Vec<[f64; 3]> {
    let corner = |i: usize| {
        [
            if i & 1 == 0 { lo[0] } else { hi[0] },
            if i & 2 == 0 { lo[1] } else { hi[1] },
            if i & 4 == 0 { lo[2] } else { hi[2] },
        ]
    };
    let mut points = Vec::with_capacity(24);
    for i in 0..8 {
        for bit in [1, 2, 4] {
            if i & bit == 0 {
                points.push(corner(i));
                points.push(corner(i | bit));
            }
        }
    }
    points
}

fn role_color(role: &str) -> Color {
    if role == "loop" {
        LOOP_COLOR
    } else {
        SINGLE_COLOR
    }
}

/// Deletes every entity of the topic published before `t`; the entities of the new
/// scene (same ids where they persist) follow.
fn clear_all(t: Time) -> Vec<SceneEntityDeletion> {
    vec![SceneEntityDeletion {
        timestamp: t,
        kind: 1,
        id: String::new(),
    }]
}

/// Builds the messages of `scene` at time `t`.
pub(crate) fn draw(scene: &Scene, t: Time) -> Result<SceneMessages, Invalid> {
    let rotation = validate(scene)?;

    // Sizes relative to the frame box, so that any robot looks alike.
    let diag = dist(scene.frame_min, scene.frame_max);
    let d = if diag > 0.0 { diag } else { 1.0 };
    let exit_size = 0.012 * d;
    let plate_radius = scene
        .anchors
        .iter()
        .map(|a| a.position_f1[0].hypot(a.position_f1[1]))
        .fold(0.0, f64::max);
    let plate_radius = if plate_radius > 0.0 {
        plate_radius
    } else {
        0.02 * d
    };
    let anchor_size = (0.1 * plate_radius).clamp(0.003 * d, 0.01 * d);

    // /tf: world → plate.
    let tf = FrameTransform {
        timestamp: t,
        parent_frame_id: FRAME_WORLD.into(),
        child_frame_id: FRAME_PLATE.into(),
        translation: scene.plate_position.into(),
        rotation,
    };

    // /scene/frame: box, world axes, exits, caption.
    let mut frame = Vec::new();
    let mut e = SceneEntity::new(t, FRAME_WORLD, "frame".into());
    e.lines.push(segments(
        box_edges(scene.frame_min, scene.frame_max),
        1.5,
        FRAME_COLOR,
        vec![],
    ));
    e.lines.push(axes(0.08 * d));
    e.meta("min", fmt3(&scene.frame_min));
    e.meta("max", fmt3(&scene.frame_max));
    frame.push(e);
    for (name, p) in &scene.exits {
        let mut e = SceneEntity::new(t, FRAME_WORLD, format!("exit/{name}"));
        e.spheres.push(sphere(*p, exit_size, EXIT_COLOR));
        e.texts.push(label(
            add(*p, [0.0, 0.0, 1.5 * exit_size]),
            name,
            14.0,
            TEXT_COLOR,
        ));
        e.meta("exit", name.clone());
        e.meta("position", fmt3(p));
        frame.push(e);
    }
    if !scene.label.is_empty() {
        let mid = |k: usize| 0.5 * (scene.frame_min[k] + scene.frame_max[k]);
        let top = scene.frame_min[2].max(scene.frame_max[2]) + 0.04 * d;
        let mut e = SceneEntity::new(t, FRAME_WORLD, "label".into());
        e.texts
            .push(label([mid(0), mid(1), top], &scene.label, 20.0, TEXT_COLOR));
        e.meta("label", scene.label.clone());
        frame.push(e);
    }

    // /scene/plate: the plate disc, its axes and the anchor candidates, all in F1.
    let mut plate = Vec::new();
    let mut e = SceneEntity::new(t, FRAME_PLATE, "plate".into());
    e.cylinders.push(CylinderPrimitive {
        pose: Pose::at([0.0; 3]),
        size: [2.2 * plate_radius, 2.2 * plate_radius, 0.04 * plate_radius].into(),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: PLATE_COLOR,
    });
    e.lines.push(axes(1.3 * plate_radius));
    e.meta("position", fmt3(&scene.plate_position));
    e.meta(
        "orientation_xyzw",
        format!(
            "[{}, {}, {}, {}]",
            rotation.x, rotation.y, rotation.z, rotation.w
        ),
    );
    plate.push(e);
    for a in &scene.anchors {
        let (size, alpha) = if a.used {
            (1.5 * anchor_size, 1.0)
        } else {
            (anchor_size, UNUSED_ALPHA)
        };
        let color = role_color(&a.role).with_alpha(alpha);
        let mut e = SceneEntity::new(t, FRAME_PLATE, format!("anchor/{}", a.name));
        e.spheres.push(sphere(a.position_f1, size, color));
        let text_color = TEXT_COLOR.with_alpha(if a.used { 1.0 } else { 0.5 });
        let px = if a.used { 13.0 } else { 10.0 };
        e.texts.push(label(
            add(a.position_f1, [0.0, 0.0, 1.2 * size]),
            &a.name,
            px,
            text_color,
        ));
        e.meta("anchor", a.name.clone());
        e.meta("role", a.role.clone());
        e.meta("used", a.used.to_string());
        e.meta("position_f1", fmt3(&a.position_f1));
        plate.push(e);
    }

    // /scene/cables: one segment exit → anchor per cable, in F0.
    let mut cables = Vec::new();
    for c in &scene.cables {
        let role = scene
            .anchors
            .iter()
            .find(|a| a.name == c.anchor_name)
            .map_or("single", |a| a.role.as_str());
        let color = role_color(role);
        let mut e = SceneEntity::new(t, FRAME_WORLD, format!("cable/{}", c.name));
        e.lines.push(segments(
            vec![c.exit_world, c.anchor_world],
            3.0,
            color,
            vec![],
        ));
        let mid = [0, 1, 2].map(|k| 0.5 * (c.exit_world[k] + c.anchor_world[k]));
        e.texts.push(label(mid, &c.name, 11.0, color));
        e.meta("cable", c.name.clone());
        e.meta("exit", c.exit_name.clone());
        e.meta("anchor", c.anchor_name.clone());
        e.meta(
            "length",
            fmt_f64(dist(c.exit_world, c.anchor_world)).unwrap_or_default(),
        );
        cables.push(e);
    }

    Ok(SceneMessages {
        tf,
        frame: SceneUpdate {
            deletions: clear_all(t),
            entities: frame,
        },
        plate: SceneUpdate {
            deletions: clear_all(t),
            entities: plate,
        },
        cables: SceneUpdate {
            deletions: clear_all(t),
            entities: cables,
        },
        workspace: workspace_cloud(scene, t),
    })
}

/// The workspace grid as a point cloud in `world`: feasible points coloured by margin on
/// viridis (0 → dark violet, the largest margin of the grid → yellow), infeasible points
/// faint grey. The margin is also a float32 field, for Foxglove's "colour by" setting.
fn workspace_cloud(scene: &Scene, t: Time) -> PointCloud {
    let max_margin = scene
        .grid
        .iter()
        .filter(|g| g.feasible && g.margin.is_finite())
        .map(|g| g.margin)
        .fold(0.0, f64::max);
    let mut data = Vec::with_capacity(scene.grid.len() * POINT_STRIDE as usize);
    for g in &scene.grid {
        for c in g.position {
            data.extend_from_slice(&(c as f32).to_le_bytes());
        }
        let rgba = if g.feasible {
            let t = if max_margin > 0.0 {
                g.margin / max_margin
            } else {
                1.0
            };
            let [r, gr, b] = viridis(t);
            [r, gr, b, 255]
        } else {
            INFEASIBLE_RGBA
        };
        data.extend_from_slice(&rgba);
        data.extend_from_slice(&(g.margin as f32).to_le_bytes());
    }
    debug_assert_eq!(data.len(), scene.grid.len() * POINT_STRIDE as usize);
    let field = |name: &str, offset: u32, kind: u8| PackedElementField {
        name: name.into(),
        offset,
        kind,
    };
    PointCloud {
        timestamp: t,
        frame_id: FRAME_WORLD.into(),
        pose: Pose::at([0.0; 3]),
        point_stride: POINT_STRIDE,
        fields: vec![
            field("x", 0, FLOAT32),
            field("y", 4, FLOAT32),
            field("z", 8, FLOAT32),
            field("red", 12, UINT8),
            field("green", 13, UINT8),
            field("blue", 14, UINT8),
            field("alpha", 15, UINT8),
            field("margin", 16, FLOAT32),
        ],
        data: base64::engine::general_purpose::STANDARD.encode(&data),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_ends_and_clamps() {
        assert_eq!(viridis(0.0), VIRIDIS[0]);
        assert_eq!(viridis(1.0), VIRIDIS[8]);
        assert_eq!(viridis(-1.0), VIRIDIS[0]);
        assert_eq!(viridis(2.0), VIRIDIS[8]);
        assert_eq!(viridis(0.5), VIRIDIS[4]);
        assert_eq!(viridis(f64::NAN), VIRIDIS[0]);
    }

    #[test]
    fn box_has_twelve_unit_edges() {
        let pts = box_edges([0.0; 3], [1.0; 3]);
        assert_eq!(pts.len(), 24);
        for pair in pts.chunks(2) {
            assert_eq!(dist(pair[0], pair[1]), 1.0);
        }
    }

    #[test]
    fn time_split() {
        let t = Time::from_ns(3_000_000_007);
        assert_eq!((t.sec, t.nsec), (3, 7));
    }
}
