//! The TOML robot config (docs/model.md §8): parsing, `--set` overrides and strict validation.
//!
//! Parsing goes in three steps: the text is read by `toml_edit` (which keeps comments) and
//! every `--set KEY=VALUE` is applied to that document; the result is deserialised with serde
//! into the raw structs below (unknown keys, missing keys and wrong types are rejected
//! there, with the key path); then [`crate::Robot::from_raw`] checks the physics (bounds,
//! names, the wrist matrix). Every error is a [`ConfigError`] that names the key and, where
//! the parser knows it, the line.

use serde::Deserialize;
use std::fmt;

/// A bad config: the key it concerns, the line where known, and the reason.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ConfigError {
    /// Dotted key path, e.g. `cables.tension_min` or `exit[2].name` (empty: the whole file).
    pub key: String,
    /// 1-based line in the config text, where the parser knows it.
    pub line: Option<usize>,
    /// Why the value is refused.
    pub message: String,
    /// Where the text came from (a file path, `built-in ls2n-psw`, `--set`).
    pub origin: Option<String>,
}

impl ConfigError {
    /// An error about `key`.
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        ConfigError {
            key: key.into(),
            line: None,
            message: message.into(),
            origin: None,
        }
    }

    /// The same error, with the origin of the text set.
    pub fn with_origin(mut self, origin: impl Into<String>) -> Self {
        self.origin = Some(origin.into());
        self
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(origin) = &self.origin {
            write!(f, "{origin}")?;
            if let Some(line) = self.line {
                write!(f, ":{line}")?;
            }
            write!(f, ": ")?;
        } else if let Some(line) = self.line {
            write!(f, "line {line}: ")?;
        }
        if self.key.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "`{}`: {}", self.key, self.message)
        }
    }
}

impl std::error::Error for ConfigError {}

/// Static-equilibrium mode of the workspace (docs/model.md §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Top plate only: `W_TP t + w_g = 0`; the loops' strands act as plain cables.
    Platform,
    /// Top plate and wrist: plate equilibrium plus `|W_SW t + m_e|_k ≤ μ`.
    Hybrid,
    /// Frictionless wrist: the loops circulate and the plate tilts until it balances; a
    /// point is feasible when the least admissible tilt θ* is at most `tilt_max_deg`.
    Equilibrium,
}

impl Mode {
    /// The name used in configs and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Platform => "platform",
            Mode::Hybrid => "hybrid",
            Mode::Equilibrium => "equilibrium",
        }
    }
}

impl std::str::FromStr for Mode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "platform" => Ok(Mode::Platform),
            "hybrid" => Ok(Mode::Hybrid),
            "equilibrium" => Ok(Mode::Equilibrium),
            other => Err(format!(
                "unknown mode `{other}`: expected `platform`, `hybrid` or `equilibrium`"
            )),
        }
    }
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Role of an anchor candidate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    /// Candidate for a single-actuated cable.
    Single,
    /// Reserved for a strand of a cable loop.
    Loop,
}

/// The config as written, before the physical checks.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawConfig {
    pub name: String,
    pub gravity: [f64; 3],
    pub frame: RawFrame,
    pub exit: Vec<RawExit>,
    pub platform: RawPlatform,
    pub anchor: Vec<RawAnchor>,
    #[serde(rename = "loop")]
    pub loops: Vec<RawLoop>,
    pub cables: RawCables,
    pub wrist: RawWrist,
    pub workspace: RawWorkspace,
}

/// `[frame]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawFrame {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

/// `[[exit]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawExit {
    pub name: String,
    pub position: [f64; 3],
}

/// `[platform]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawPlatform {
    pub mass: f64,
    pub center_of_mass: [f64; 3],
    pub orientation_zyx_deg: [f64; 3],
}

/// `[[anchor]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawAnchor {
    pub name: String,
    pub position: [f64; 3],
    pub role: Role,
}

/// `[[loop]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawLoop {
    pub strands: [String; 2],
}

/// `[cables]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawCables {
    pub tension_min: f64,
    pub tension_max: f64,
    pub singles: u32,
    pub single_candidates: Option<Vec<String>>,
}

/// `[wrist]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawWrist {
    pub sphere_radius: f64,
    pub omniwheel_radius: f64,
    pub drum_radius: f64,
    pub alpha_deg: f64,
    pub beta_deg: f64,
    pub gamma_deg: [f64; 3],
    pub external_moment: [f64; 3],
    pub moment_tolerance: f64,
}

/// `[workspace]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawWorkspace {
    pub mode: Mode,
    pub min: Option<[f64; 3]>,
    pub max: Option<[f64; 3]>,
    pub divisions: [u32; 3],
    pub tilt_max_deg: Option<f64>,
}

/// The config text with its `--set` overrides applied, and its parsed form.
#[derive(Debug, Clone)]
pub struct ConfigText {
    /// The resolved TOML text (comments kept).
    pub text: String,
    /// The document with spans, to find the line of a key.
    doc: toml_edit::Document<String>,
}

/// One `--set KEY=VALUE` override.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// Dotted key path (`wrist.moment_tolerance`, `exit.2.position` or `exit[2].position`).
    pub key: String,
    /// The value in TOML syntax.
    pub value: String,
}

impl std::str::FromStr for Override {
    type Err = ConfigError;
    fn from_str(s: &str) -> Result<Self, ConfigError> {
        let Some((k, v)) = s.split_once('=') else {
            return Err(ConfigError::new(
                s.trim(),
                "`--set` expects KEY=VALUE with VALUE in TOML syntax, e.g. `wrist.moment_tolerance=0.05`",
            )
            .with_origin("--set"));
        };
        Ok(Override {
            key: k.trim().to_string(),
            value: v.trim().to_string(),
        })
    }
}

/// A segment of a key path.
#[derive(Debug, Clone, PartialEq)]
enum Seg {
    Key(String),
    Index(usize),
}

fn split_path(path: &str) -> Result<Vec<Seg>, String> {
    let mut segs = Vec::new();
    for part in path.split('.') {
        if part.is_empty() {
            return Err("empty segment in key path".into());
        }
        // `exit[2]` or plain `2`.
        let (name, rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if !name.is_empty() {
            match name.parse::<usize>() {
                Ok(i) => segs.push(Seg::Index(i)),
                Err(_) => segs.push(Seg::Key(name.to_string())),
            }
        }
        let mut rest = rest;
        while !rest.is_empty() {
            let close = rest
                .find(']')
                .ok_or_else(|| format!("unclosed `[` in `{part}`"))?;
            let idx = rest[1..close]
                .parse::<usize>()
                .map_err(|_| format!("bad index in `{part}`"))?;
            segs.push(Seg::Index(idx));
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return Err(format!("unexpected `{rest}` in `{part}`"));
            }
        }
    }
    Ok(segs)
}

impl ConfigText {
    /// Parses `text` and applies the overrides in order.
    pub fn new(text: &str, overrides: &[Override]) -> Result<ConfigText, ConfigError> {
        let mut doc: toml_edit::DocumentMut = text.parse().map_err(|e: toml_edit::TomlError| {
            let line = e.span().map(|s| line_of_offset(text, s.start));
            ConfigError {
                key: String::new(),
                line,
                message: format!("TOML syntax error: {}", e.message().trim()),
                origin: None,
            }
        })?;
        for o in overrides {
            apply_override(&mut doc, o)?;
        }
        let text = doc.to_string();
        let doc = toml_edit::Document::parse(text.clone()).map_err(|e| {
            ConfigError::new("", format!("TOML syntax error: {}", e.message().trim()))
        })?;
        Ok(ConfigText { text, doc })
    }

    /// Deserialises the raw config; errors name the key path and the line.
    pub fn raw(&self) -> Result<RawConfig, ConfigError> {
        self.parse()
    }

    /// Deserialises the text as any strict serde type (e.g. a trajectory file); errors name
    /// the key path and the line.
    pub fn parse<T: serde::de::DeserializeOwned>(&self) -> Result<T, ConfigError> {
        let de = toml::Deserializer::parse(&self.text).map_err(|e| self.toml_error(&e, ""))?;
        serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            let key = if path == "." { String::new() } else { path };
            self.toml_error(&inner, &key)
        })
    }

    fn toml_error(&self, e: &toml::de::Error, key: &str) -> ConfigError {
        let mut message = e.message().trim().to_string();
        // serde says "missing field `x`": name the full key.
        let mut key = key.to_string();
        if let Some(rest) = message.strip_prefix("missing field `")
            && let Some(field) = rest.strip_suffix('`')
        {
            key = if key.is_empty() {
                field.to_string()
            } else {
                format!("{key}.{field}")
            };
            message = "missing key".to_string();
        }
        if let Some(rest) = message.strip_prefix("unknown field `")
            && let Some((field, expected)) = rest.split_once('`')
        {
            key = if key.is_empty() {
                field.to_string()
            } else if key.ends_with(field) {
                key
            } else {
                format!("{key}.{field}")
            };
            message = format!("unknown key{}", expected.trim_start_matches(','));
        }
        let line = e
            .span()
            .map(|s| line_of_offset(&self.text, s.start))
            .or_else(|| self.line_of(&key));
        ConfigError {
            key,
            line,
            message,
            origin: None,
        }
    }

    /// The 1-based line of a key path such as `cables.tension_min` or `exit[2].name`.
    pub fn line_of(&self, key: &str) -> Option<usize> {
        let segs = split_path(key).ok()?;
        let mut item: &toml_edit::Item = self.doc.as_item();
        let mut span = None;
        for seg in &segs {
            let next = match seg {
                Seg::Key(k) => item.get(k.as_str()),
                Seg::Index(i) => item.get(*i),
            };
            let Some(next) = next else { break };
            item = next;
            if let Some(s) = item.span() {
                span = Some(s);
            } else if let toml_edit::Item::Table(t) = item {
                span = t.span().or(span);
            }
        }
        span.map(|s| line_of_offset(&self.text, s.start))
    }

    /// An error about `key` with its line filled in.
    pub fn error(&self, key: &str, message: impl Into<String>) -> ConfigError {
        ConfigError {
            key: key.to_string(),
            line: self.line_of(key),
            message: message.into(),
            origin: None,
        }
    }
}

fn line_of_offset(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

fn apply_override(doc: &mut toml_edit::DocumentMut, o: &Override) -> Result<(), ConfigError> {
    let err = |m: String| ConfigError::new(o.key.clone(), m).with_origin("--set");
    let segs = split_path(&o.key).map_err(err)?;
    if segs.is_empty() {
        return Err(err("empty key".into()));
    }
    // Parse the value as TOML: `v = VALUE`.
    let value_doc: toml_edit::DocumentMut = format!("v = {}", o.value).parse().map_err(|_| {
        err(format!(
            "value `{}` is not valid TOML (strings need quotes: --set 'workspace.mode=\"platform\"'; \
             arrays use brackets: --set 'cables.single_candidates=[\"R1\",\"R6\",\"R11\"]')",
            o.value
        ))
    })?;
    let value = value_doc["v"].clone();
    set_in_table(doc.as_table_mut(), &segs, value).map_err(err)
}

fn set_in_table(
    table: &mut dyn toml_edit::TableLike,
    segs: &[Seg],
    value: toml_edit::Item,
) -> Result<(), String> {
    let Seg::Key(k) = &segs[0] else {
        return Err("an index must follow an array name, e.g. `exit[2].position`".into());
    };
    if segs.len() == 1 {
        // Unknown keys are inserted here and refused by the strict deserialiser.
        table.insert(k, value);
        return Ok(());
    }
    let item = table
        .get_mut(k)
        .ok_or_else(|| format!("the config has no `{k}`"))?;
    set_in_item(item, &segs[1..], value)
}

fn set_in_item(
    item: &mut toml_edit::Item,
    segs: &[Seg],
    value: toml_edit::Item,
) -> Result<(), String> {
    match (item, &segs[0]) {
        (toml_edit::Item::ArrayOfTables(a), Seg::Index(i)) => {
            let len = a.len();
            let t = a
                .get_mut(*i)
                .ok_or_else(|| format!("index {i} out of range (length {len})"))?;
            if segs.len() == 1 {
                return Err("cannot replace a whole table; set its keys one by one".into());
            }
            set_in_table(t, &segs[1..], value)
        }
        (toml_edit::Item::Value(toml_edit::Value::Array(a)), Seg::Index(i)) => {
            if *i >= a.len() {
                return Err(format!("index {i} out of range (length {})", a.len()));
            }
            if segs.len() != 1 {
                return Err("nested arrays cannot be set by path".into());
            }
            let v = value
                .into_value()
                .map_err(|_| "an array element must be a plain value".to_string())?;
            a.replace(*i, v);
            Ok(())
        }
        (item, Seg::Key(_)) => match item.as_table_like_mut() {
            Some(t) => set_in_table(t, segs, value),
            None => Err("not a table".into()),
        },
        (_, Seg::Index(i)) => Err(format!(
            "index {i} applied to something that is not an array"
        )),
    }
}
