//! A Foxglove 3-D scene writer: one MCAP file showing cable arrangements in their robot.
//!
//! Messages are JSON (`message_encoding = "json"`) with JSON Schemas (`schema encoding =
//! "jsonschema"`) named after Foxglove's well-known types, so Foxglove's 3-D panel draws
//! them without any extension. The schemas (in `crates/output/schemas/`) are
//! self-contained: Foxglove's JSON loader does not resolve `$ref`.
//!
//! | topic | schema | content |
//! |-------|--------|---------|
//! | [`TOPIC_TF`] `/tf` | `foxglove.FrameTransform` | pose of frame `plate` (F1) in `world` (F0) |
//! | [`TOPIC_FRAME`] `/scene/frame` | `foxglove.SceneUpdate` | frame box, F0 axes, exit points with names, the caption |
//! | [`TOPIC_PLATE`] `/scene/plate` | `foxglove.SceneUpdate` | plate disc, F1 axes, anchor candidates (in `plate`) |
//! | [`TOPIC_CABLES`] `/scene/cables` | `foxglove.SceneUpdate` | one segment per cable, exit → anchor |
//! | [`TOPIC_WORKSPACE`] `/workspace` | `foxglove.PointCloud` | the grid, coloured by margin |
//! | [`TOPIC_RANKING`] `/ranking` | `cablespace.Ranking` | JSON written with [`SceneWriter::write_json`] |
//!
//! Each [`SceneWriter::write_scene`] call publishes one message on each scene topic at
//! the given log time. Every `SceneUpdate` first deletes all entities of its topic
//! published earlier, and entities keep stable ids (`exit/<name>`, `anchor/<name>`,
//! `cable/<name>`, `frame`, `plate`, `label`), so scrubbing Foxglove's timeline shows
//! exactly one arrangement at a time. Write scenes with increasing log times (e.g. rank
//! k at k seconds).
//!
//! # What one sees in Foxglove
//!
//! Open the file, add a 3-D panel with display frame `world`. The frame box is drawn as
//! thin grey edges with the F0 axes (x red, y green, z blue) at the origin; the exit
//! points are orange spheres labelled with their names; the caption floats above the
//! box. The plate is a translucent disc in frame `plate` (so it sits at p with
//! orientation R) with its own axes; anchor candidates are spheres on it, green for
//! `loop` anchors and blue for `single` ones, opaque, larger and labelled when used,
//! faint when not. Each cable is a line from its exit to its anchor, coloured like its
//! anchor and labelled with its name at mid-length. The workspace grid is a point cloud
//! (Foxglove picks the "RGBA (separate fields)" colour mode): feasible points on the
//! viridis colormap from dark violet (margin 0) to yellow (largest margin of the grid),
//! infeasible points faint grey. Clicking an entity shows its metadata (names,
//! positions, roles, cable lengths). The `/ranking` messages show in a Raw Messages or
//! Table panel.
//!
//! ```
//! use cablespace_output::mcap::{Scene, SceneWriter, read_summary};
//! # let dir = std::env::temp_dir().join(format!("cablespace-doc-{}", std::process::id()));
//! # std::fs::create_dir_all(&dir).unwrap();
//! let path = dir.join("best.mcap");
//! let mut w = SceneWriter::create(&path)?;
//! w.write_scene(&Scene { label: "rank 1".into(), ..Scene::default() }, 1_000_000_000)?;
//! w.write_json("/ranking", &serde_json::json!({"rank": 1, "id": 7, "r_s": 0.5}), 1_000_000_000)?;
//! w.finish()?;
//! let summary = read_summary(&path)?;
//! assert_eq!(summary.message_count, 6);
//! # std::fs::remove_dir_all(&dir).unwrap();
//! # Ok::<(), cablespace_output::OutputError>(())
//! ```

mod draw;
mod foxglove;
mod read;
mod scene;

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use ::mcap::records::MessageHeader;
use serde::Serialize;

use crate::OutputError;
use crate::atomic::AtomicFile;

pub use read::{ChannelSummary, JsonMessage, McapSummary, SchemaSummary};
pub use read::{read_json_messages, read_summary};
pub use scene::{Anchor, Cable, GridPoint, Scene};

/// Topic of the world → plate transform.
pub const TOPIC_TF: &str = "/tf";
/// Topic of the frame box, exit points and caption.
pub const TOPIC_FRAME: &str = "/scene/frame";
/// Topic of the plate and its anchor candidates.
pub const TOPIC_PLATE: &str = "/scene/plate";
/// Topic of the cables.
pub const TOPIC_CABLES: &str = "/scene/cables";
/// Topic of the workspace point cloud.
pub const TOPIC_WORKSPACE: &str = "/workspace";
/// The topic that [`SceneWriter::write_json`] publishes with the [`RANKING`] schema.
pub const TOPIC_RANKING: &str = "/ranking";

/// The fixed frame F0.
pub const FRAME_WORLD: &str = "world";
/// The top-plate frame F1.
pub const FRAME_PLATE: &str = "plate";

/// Schema encoding of every schema of this crate.
pub const SCHEMA_ENCODING: &str = "jsonschema";
/// Message encoding of every channel of this crate.
pub const MESSAGE_ENCODING: &str = "json";

/// A JSON Schema: its MCAP schema name and its text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JsonSchema {
    /// Schema name, e.g. `foxglove.SceneUpdate`.
    pub name: &'static str,
    /// The schema, JSON text without `$ref`.
    pub text: &'static str,
}

/// `foxglove.SceneUpdate`.
pub const SCENE_UPDATE: JsonSchema = JsonSchema {
    name: "foxglove.SceneUpdate",
    text: include_str!("../../schemas/SceneUpdate.json"),
};
/// `foxglove.PointCloud`.
pub const POINT_CLOUD: JsonSchema = JsonSchema {
    name: "foxglove.PointCloud",
    text: include_str!("../../schemas/PointCloud.json"),
};
/// `foxglove.FrameTransform`.
pub const FRAME_TRANSFORM: JsonSchema = JsonSchema {
    name: "foxglove.FrameTransform",
    text: include_str!("../../schemas/FrameTransform.json"),
};
/// `cablespace.Ranking`: one ranked arrangement, an object with `rank`, `id`, `r_s`
/// (required) and optionally `feasible_points`, `points`, `singles`, `exits`, `label`
/// and any other key.
pub const RANKING: JsonSchema = JsonSchema {
    name: "cablespace.Ranking",
    text: include_str!("../../schemas/Ranking.json"),
};
/// `cablespace.Json`: any JSON object (topics written with
/// [`SceneWriter::write_json`] other than [`TOPIC_RANKING`]).
pub const GENERIC_JSON: JsonSchema = JsonSchema {
    name: "cablespace.Json",
    text: include_str!("../../schemas/Json.json"),
};
/// Every schema this crate may write.
pub const ALL_SCHEMAS: [JsonSchema; 5] = [
    SCENE_UPDATE,
    POINT_CLOUD,
    FRAME_TRANSFORM,
    RANKING,
    GENERIC_JSON,
];

/// Channel ids of the scene topics.
#[derive(Debug, Clone, Copy)]
struct SceneChannels {
    tf: u16,
    frame: u16,
    plate: u16,
    cables: u16,
    workspace: u16,
}

/// Writes scenes and JSON messages to an MCAP file, atomically: the file appears (or
/// replaces an older one) only when [`finish`](Self::finish) succeeds. Dropping the writer
/// without `finish` leaves no file behind.
///
/// The five scene channels exist from [`create`](Self::create) on; JSON channels are
/// added on first use.
pub struct SceneWriter {
    path: PathBuf,
    writer: ::mcap::Writer<AtomicFile>,
    scene: SceneChannels,
    schemas: HashMap<&'static str, u16>,
    json_channels: HashMap<String, u16>,
    sequences: HashMap<u16, u32>,
}

impl std::fmt::Debug for SceneWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SceneWriter")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

impl SceneWriter {
    /// Starts an MCAP file at `path` (written to a temporary file in the same directory).
    pub fn create(path: impl AsRef<Path>) -> Result<Self, OutputError> {
        let path = path.as_ref().to_path_buf();
        let file = AtomicFile::create(&path)?;
        let options = ::mcap::WriteOptions::new()
            .compression(None)
            .profile("")
            .library(concat!("cablespace-output ", env!("CARGO_PKG_VERSION")));
        let writer = options.create(file).map_err(|source| OutputError::Mcap {
            path: path.clone(),
            source,
        })?;
        let mut w = SceneWriter {
            path,
            writer,
            scene: SceneChannels {
                tf: 0,
                frame: 0,
                plate: 0,
                cables: 0,
                workspace: 0,
            },
            schemas: HashMap::new(),
            json_channels: HashMap::new(),
            sequences: HashMap::new(),
        };
        w.scene = SceneChannels {
            tf: w.add_channel(TOPIC_TF, FRAME_TRANSFORM)?,
            frame: w.add_channel(TOPIC_FRAME, SCENE_UPDATE)?,
            plate: w.add_channel(TOPIC_PLATE, SCENE_UPDATE)?,
            cables: w.add_channel(TOPIC_CABLES, SCENE_UPDATE)?,
            workspace: w.add_channel(TOPIC_WORKSPACE, POINT_CLOUD)?,
        };
        Ok(w)
    }

    /// The target path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn mcap_err(&self, source: ::mcap::McapError) -> OutputError {
        OutputError::Mcap {
            path: self.path.clone(),
            source,
        }
    }

    fn add_channel(&mut self, topic: &str, schema: JsonSchema) -> Result<u16, OutputError> {
        let schema_id = match self.schemas.get(schema.name) {
            Some(&id) => id,
            None => {
                let id = self
                    .writer
                    .add_schema(schema.name, SCHEMA_ENCODING, schema.text.as_bytes())
                    .map_err(|e| self.mcap_err(e))?;
                self.schemas.insert(schema.name, id);
                id
            }
        };
        self.writer
            .add_channel(schema_id, topic, MESSAGE_ENCODING, &BTreeMap::new())
            .map_err(|e| self.mcap_err(e))
    }

    fn write_message<T: Serialize>(
        &mut self,
        channel_id: u16,
        message: &T,
        log_time_ns: u64,
    ) -> Result<(), OutputError> {
        let data = serde_json::to_vec(message).map_err(|source| OutputError::Json {
            path: self.path.clone(),
            source,
        })?;
        let sequence = self.sequences.entry(channel_id).or_insert(0);
        *sequence += 1;
        let header = MessageHeader {
            channel_id,
            sequence: *sequence,
            log_time: log_time_ns,
            publish_time: log_time_ns,
        };
        self.writer
            .write_to_known_channel(&header, &data)
            .map_err(|e| self.mcap_err(e))
    }

    /// Publishes `scene` at `log_time_ns` (nanoseconds; also the publish time and the
    /// messages' timestamps) on [`TOPIC_TF`], [`TOPIC_FRAME`], [`TOPIC_PLATE`],
    /// [`TOPIC_CABLES`] and [`TOPIC_WORKSPACE`].
    ///
    /// A non-finite position, a NaN margin or a zero quaternion is an
    /// [`OutputError::InvalidValue`], and then nothing is written.
    pub fn write_scene(&mut self, scene: &Scene, log_time_ns: u64) -> Result<(), OutputError> {
        let t = foxglove::Time::from_ns(log_time_ns);
        let m = draw::draw(scene, t).map_err(|(what, value)| OutputError::InvalidValue {
            path: self.path.clone(),
            what,
            value,
        })?;
        let c = self.scene;
        self.write_message(c.tf, &m.tf, log_time_ns)?;
        self.write_message(c.frame, &m.frame, log_time_ns)?;
        self.write_message(c.plate, &m.plate, log_time_ns)?;
        self.write_message(c.cables, &m.cables, log_time_ns)?;
        self.write_message(c.workspace, &m.workspace, log_time_ns)
    }

    /// Publishes a JSON value on `topic` at `log_time_ns`.
    ///
    /// The channel is created on first use, with schema [`RANKING`] for
    /// [`TOPIC_RANKING`] and [`GENERIC_JSON`] for any other topic. The scene topics are
    /// refused (their messages must follow Foxglove's schemas): that is an
    /// [`OutputError::Format`].
    pub fn write_json(
        &mut self,
        topic: &str,
        value: &serde_json::Value,
        log_time_ns: u64,
    ) -> Result<(), OutputError> {
        let channel = match self.json_channels.get(topic) {
            Some(&id) => id,
            None => {
                if [
                    TOPIC_TF,
                    TOPIC_FRAME,
                    TOPIC_PLATE,
                    TOPIC_CABLES,
                    TOPIC_WORKSPACE,
                ]
                .contains(&topic)
                {
                    return Err(OutputError::Format {
                        path: self.path.clone(),
                        reason: format!("topic {topic} is reserved for scenes"),
                    });
                }
                let schema = if topic == TOPIC_RANKING {
                    RANKING
                } else {
                    GENERIC_JSON
                };
                let id = self.add_channel(topic, schema)?;
                self.json_channels.insert(topic.to_owned(), id);
                id
            }
        };
        self.write_message(channel, value, log_time_ns)
    }

    /// Writes the summary section, syncs the file and moves it into place.
    pub fn finish(mut self) -> Result<(), OutputError> {
        self.writer.finish().map_err(|e| self.mcap_err(e))?;
        self.writer.into_inner().commit()
    }
}
