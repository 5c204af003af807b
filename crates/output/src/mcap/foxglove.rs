//! Serde mirrors of the Foxglove message types this crate writes, field for field as in
//! `schemas/*.json` (every field the schemas require is always present).

use serde::Serialize;

#[derive(Debug, Clone, Copy, Serialize)]
pub(crate) struct Time {
    pub sec: u64,
    pub nsec: u32,
}

impl Time {
    pub fn from_ns(ns: u64) -> Self {
        Time {
            sec: ns / 1_000_000_000,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

#[derive(Debug, Clone, Copy, Serialize)]
pub(crate) struct Duration {
    pub sec: i64,
    pub nsec: u32,
}

#[derive(Debug, Clone, Copy, Serialize)]
pub(crate) struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl From<[f64; 3]> for Vector3 {
    fn from([x, y, z]: [f64; 3]) -> Self {
        Vector3 { x, y, z }
    }
}

#[derive(Debug, Clone, Copy, Serialize)]
pub(crate) struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Quaternion {
    pub const IDENTITY: Quaternion = Quaternion {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };
}

#[derive(Debug, Clone, Copy, Serialize)]
pub(crate) struct Pose {
    pub position: Vector3,
    pub orientation: Quaternion,
}

impl Pose {
    pub fn at(p: [f64; 3]) -> Self {
        Pose {
            position: p.into(),
            orientation: Quaternion::IDENTITY,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub(crate) struct Color {
    pub r: f64,
    pub g: f64,
    pub b: f64,
    pub a: f64,
}

impl Color {
    pub const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Self {
        Color { r, g, b, a }
    }

    pub const fn with_alpha(self, a: f64) -> Self {
        Color { a, ..self }
    }
}

#[derive(Debug, Clone, Serialize)]
pub(crate) struct KeyValuePair {
    pub key: String,
    pub value: String,
}

#[derive(Debug, Clone, Serialize)]
pub(crate) struct SpherePrimitive {
    pub pose: Pose,
    pub size: Vector3,
    pub color: Color,
}

#[derive(Debug, Clone, Serialize)]
pub(crate) struct CylinderPrimitive {
    pub pose: Pose,
    pub size: Vector3,
    pub bottom_scale: f64,
    pub top_scale: f64,
    pub color: Color,
}

/// `foxglove.LineType`.
#[derive(Debug, Clone, Copy)]
#[allow(dead_code)]
pub(crate) enum LineType {
    Strip = 0,
    Loop = 1,
    List = 2,
}

impl Serialize for LineType {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u8(*self as u8)
    }
}

#[derive(Debug, Clone, Copy, Serialize)]
pub(crate) struct Point3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl From<[f64; 3]> for Point3 {
    fn from([x, y, z]: [f64; 3]) -> Self {
        Point3 { x, y, z }
    }
}

#[derive(Debug, Clone, Serialize)]
pub(crate) struct LinePrimitive {
    #[serde(rename = "type")]
    pub kind: LineType,
    pub pose: Pose,
    pub thickness: f64,
    pub scale_invariant: bool,
    pub points: Vec<Point3>,
    pub color: Color,
    pub colors: Vec<Color>,
    pub indices: Vec<u32>,
}

#[derive(Debug, Clone, Serialize)]
pub(crate) struct TextPrimitive {
    pub pose: Pose,
    pub billboard: bool,
    pub font_size: f64,
    pub scale_invariant: bool,
    pub color: Color,
    pub text: String,
}

/// Primitive kinds this crate never writes (arrows, cubes, triangle lists, models): always
/// serialised as empty arrays.
#[derive(Debug, Clone, Copy, Serialize)]
pub(crate) enum Unused {}

#[derive(Debug, Clone, Serialize)]
pub(crate) struct SceneEntity {
    pub timestamp: Time,
    pub frame_id: String,
    pub id: String,
    pub lifetime: Duration,
    pub frame_locked: bool,
    pub metadata: Vec<KeyValuePair>,
    pub arrows: Vec<Unused>,
    pub cubes: Vec<Unused>,
    pub spheres: Vec<SpherePrimitive>,
    pub cylinders: Vec<CylinderPrimitive>,
    pub lines: Vec<LinePrimitive>,
    pub triangles: Vec<Unused>,
    pub texts: Vec<TextPrimitive>,
    pub models: Vec<Unused>,
}

impl SceneEntity {
    /// An empty entity that never expires and follows its frame.
    pub fn new(timestamp: Time, frame_id: &str, id: String) -> Self {
        SceneEntity {
            timestamp,
            frame_id: frame_id.to_owned(),
            id,
            lifetime: Duration { sec: 0, nsec: 0 },
            frame_locked: true,
            metadata: Vec::new(),
            arrows: Vec::new(),
            cubes: Vec::new(),
            spheres: Vec::new(),
            cylinders: Vec::new(),
            lines: Vec::new(),
            triangles: Vec::new(),
            texts: Vec::new(),
            models: Vec::new(),
        }
    }

    pub fn meta(&mut self, key: &str, value: impl Into<String>) {
        self.metadata.push(KeyValuePair {
            key: key.to_owned(),
            value: value.into(),
        });
    }
}

#[derive(Debug, Clone, Serialize)]
pub(crate) struct SceneEntityDeletion {
    pub timestamp: Time,
    /// `foxglove.SceneEntityDeletionType`: 0 = MATCHING_ID, 1 = ALL.
    #[serde(rename = "type")]
    pub kind: u8,
    pub id: String,
}

#[derive(Debug, Clone, Serialize)]
pub(crate) struct SceneUpdate {
    pub deletions: Vec<SceneEntityDeletion>,
    pub entities: Vec<SceneEntity>,
}

#[derive(Debug, Clone, Serialize)]
pub(crate) struct FrameTransform {
    pub timestamp: Time,
    pub parent_frame_id: String,
    pub child_frame_id: String,
    pub translation: Vector3,
    pub rotation: Quaternion,
}

/// `foxglove.NumericType` values used here.
pub(crate) const UINT8: u8 = 1;
pub(crate) const FLOAT32: u8 = 7;

#[derive(Debug, Clone, Serialize)]
pub(crate) struct PackedElementField {
    pub name: String,
    pub offset: u32,
    #[serde(rename = "type")]
    pub kind: u8,
}

#[derive(Debug, Clone, Serialize)]
pub(crate) struct PointCloud {
    pub timestamp: Time,
    pub frame_id: String,
    pub pose: Pose,
    pub point_stride: u32,
    pub fields: Vec<PackedElementField>,
    /// Base64 (standard alphabet, padded).
    pub data: String,
}
