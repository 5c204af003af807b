//! Writes scenes with `SceneWriter`, reads them back and checks them against the schemas
//! and the inputs.

use std::collections::HashMap;
use std::path::Path;

use base64::Engine as _;
use cablespace_output::OutputError;
use cablespace_output::mcap::{
    ALL_SCHEMAS, Anchor, Cable, GridPoint, JsonMessage, McapSummary, SCHEMA_ENCODING, Scene,
    SceneWriter, TOPIC_CABLES, TOPIC_FRAME, TOPIC_PLATE, TOPIC_RANKING, TOPIC_TF, TOPIC_WORKSPACE,
    read_json_messages, read_summary,
};
use serde_json::{Value, json};

// ---------------------------------------------------------------------------------------
// A small JSON Schema validator: the subset Foxglove's schemas use. Unknown keywords are
// errors (so the schemas stay within what is checked), and in strict mode an object may
// only hold the properties its schema lists (catches misspelt field names).

fn validate(schema: &Value, value: &Value, at: &str, strict: bool, errors: &mut Vec<String>) {
    let s = schema.as_object().expect("schema is an object");
    for key in s.keys() {
        let known = [
            "title",
            "description",
            "$comment",
            "type",
            "properties",
            "required",
            "items",
            "oneOf",
            "const",
            "minimum",
            "maximum",
            "contentEncoding",
            "additionalProperties",
        ];
        assert!(
            known.contains(&key.as_str()),
            "unknown keyword {key} at {at}"
        );
    }
    if let Some(c) = s.get("const")
        && c != value
    {
        errors.push(format!("{at}: {value} is not {c}"));
    }
    if let Some(options) = s.get("oneOf") {
        let matching = options
            .as_array()
            .unwrap()
            .iter()
            .filter(|o| {
                let mut e = Vec::new();
                validate(o, value, at, strict, &mut e);
                e.is_empty()
            })
            .count();
        if matching != 1 {
            errors.push(format!("{at}: {value} matches {matching} oneOf options"));
        }
    }
    if let Some(t) = s.get("type") {
        let ok = match t.as_str().unwrap() {
            "object" => value.is_object(),
            "array" => value.is_array(),
            "string" => value.is_string(),
            "number" => value.is_number(),
            "integer" => value.is_u64() || value.is_i64(),
            "boolean" => value.is_boolean(),
            other => panic!("type {other} at {at}"),
        };
        if !ok {
            errors.push(format!("{at}: {value} is not of type {t}"));
            return;
        }
    }
    if let Some(min) = s.get("minimum")
        && value.as_f64().unwrap() < min.as_f64().unwrap()
    {
        errors.push(format!("{at}: {value} < {min}"));
    }
    if let Some(max) = s.get("maximum")
        && value.as_f64().unwrap() > max.as_f64().unwrap()
    {
        errors.push(format!("{at}: {value} > {max}"));
    }
    if s.get("contentEncoding").and_then(Value::as_str) == Some("base64")
        && base64::engine::general_purpose::STANDARD
            .decode(value.as_str().unwrap_or(""))
            .is_err()
    {
        errors.push(format!("{at}: not base64"));
    }
    if let Value::Object(obj) = value {
        let props = s.get("properties").and_then(Value::as_object);
        for r in s
            .get("required")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            if !obj.contains_key(r.as_str().unwrap()) {
                errors.push(format!("{at}: missing {r}"));
            }
        }
        for (k, v) in obj {
            match props.and_then(|p| p.get(k)) {
                Some(sub) => validate(sub, v, &format!("{at}.{k}"), strict, errors),
                None => {
                    let extra_ok = s
                        .get("additionalProperties")
                        .and_then(Value::as_bool)
                        .unwrap_or(!strict);
                    if !extra_ok {
                        errors.push(format!("{at}: unexpected property {k}"));
                    }
                }
            }
        }
    }
    if let (Some(items), Some(arr)) = (s.get("items"), value.as_array()) {
        for (i, v) in arr.iter().enumerate() {
            validate(items, v, &format!("{at}[{i}]"), strict, errors);
        }
    }
}

fn assert_valid(schema_text: &str, value: &Value, what: &str) {
    let schema: Value = serde_json::from_str(schema_text).unwrap();
    let mut errors = Vec::new();
    validate(&schema, value, what, true, &mut errors);
    assert!(errors.is_empty(), "{what}: {errors:#?}");
}

#[test]
fn validator_catches_mistakes() {
    let schema = cablespace_output::mcap::FRAME_TRANSFORM.text;
    let good = json!({
        "timestamp": {"sec": 1, "nsec": 2},
        "parent_frame_id": "world", "child_frame_id": "plate",
        "translation": {"x": 0.0, "y": 0.0, "z": 0.0},
        "rotation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
    });
    assert_valid(schema, &good, "good");
    let schema: Value = serde_json::from_str(schema).unwrap();
    for bad in [
        json!({"timestamp": {"sec": 1, "nsec": 2}}),
        {
            let mut b = good.clone();
            b["rotation"]["w"] = json!("1");
            b
        },
        {
            let mut b = good.clone();
            b["translation"]["q"] = json!(1.0);
            b
        },
        {
            let mut b = good.clone();
            b["timestamp"]["nsec"] = json!(1_000_000_000u64);
            b
        },
    ] {
        let mut errors = Vec::new();
        validate(&schema, &bad, "bad", true, &mut errors);
        assert!(!errors.is_empty(), "{bad}");
    }
}

// ---------------------------------------------------------------------------------------
// A sample scene.

/// Rotation about z by `deg`, as a quaternion [x, y, z, w], and as a function on vectors.
fn rot_z(deg: f64) -> ([f64; 4], impl Fn([f64; 3]) -> [f64; 3]) {
    let h = deg.to_radians() / 2.0;
    let (s, c) = deg.to_radians().sin_cos();
    ([0.0, 0.0, h.sin(), h.cos()], move |v: [f64; 3]| {
        [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]
    })
}

fn sample_scene(n_cables: usize, label: &str) -> Scene {
    let (q, r) = rot_z(30.0);
    let p = [0.1, -0.2, 1.3];
    let exits: Vec<(String, [f64; 3])> = vec![
        ("A1".into(), [-1.5, -1.0, 2.5]),
        ("A2".into(), [1.5, -1.0, 2.5]),
        ("A3".into(), [1.5, 1.0, 2.5]),
        ("A4".into(), [-1.5, 1.0, 0.1]),
    ];
    let anchors = vec![
        Anchor {
            name: "R1".into(),
            position_f1: [0.2, 0.0, 0.01],
            role: "loop".into(),
            used: true,
        },
        Anchor {
            name: "R2".into(),
            position_f1: [-0.1, 0.17, 0.01],
            role: "loop".into(),
            used: true,
        },
        Anchor {
            name: "R3".into(),
            position_f1: [-0.1, -0.17, -0.02],
            role: "single".into(),
            used: n_cables > 2,
        },
        Anchor {
            name: "R4".into(),
            position_f1: [0.0, 0.25, 0.0],
            role: "single".into(),
            used: false,
        },
    ];
    let plan = [("loop1a", 0, 0), ("loop1b", 1, 1), ("single1", 2, 2)];
    let cables = plan[..n_cables]
        .iter()
        .map(|&(name, e, a)| {
            let b = r(anchors[a].position_f1);
            Cable {
                name: name.into(),
                exit_name: exits[e].0.clone(),
                anchor_name: anchors[a].name.clone(),
                exit_world: exits[e].1,
                anchor_world: [p[0] + b[0], p[1] + b[1], p[2] + b[2]],
            }
        })
        .collect();
    let mut grid = Vec::new();
    for k in 0..2 {
        for j in 0..3 {
            for i in 0..2 {
                let idx = i + 2 * (j + 3 * k);
                grid.push(GridPoint {
                    position: [
                        -1.0 + 0.7 * i as f64,
                        -0.9 + 0.45 * j as f64,
                        0.3 + k as f64,
                    ],
                    feasible: idx % 3 != 0,
                    margin: if idx % 3 != 0 {
                        0.37 * idx as f64
                    } else {
                        -1.5
                    },
                });
            }
        }
    }
    grid[3].margin = f64::NEG_INFINITY;
    grid[3].feasible = false;
    Scene {
        frame_min: [-1.6, -1.1, 0.0],
        frame_max: [1.6, 1.1, 2.6],
        exits,
        plate_position: p,
        plate_orientation: q,
        anchors,
        cables,
        grid,
        label: label.into(),
    }
}

const T1: u64 = 1_000_000_000;
const T2: u64 = 2_500_000_001;

fn write_sample(path: &Path) -> (Scene, Scene) {
    let s1 = sample_scene(3, "rank 1 · id 12345 · R_S 0.43");
    let s2 = sample_scene(2, "rank 2 · id 777 · R_S 0.40");
    let mut w = SceneWriter::create(path).unwrap();
    w.write_scene(&s1, T1).unwrap();
    w.write_json(
        TOPIC_RANKING,
        &json!({"rank": 1, "id": 12345, "r_s": 0.43, "exits": ["A1", "A2", "A3"]}),
        T1,
    )
    .unwrap();
    w.write_scene(&s2, T2).unwrap();
    w.write_json(
        TOPIC_RANKING,
        &json!({"rank": 2, "id": 777, "r_s": 0.40}),
        T2,
    )
    .unwrap();
    w.write_json("/notes", &json!({"text": "hello"}), T2)
        .unwrap();
    w.finish().unwrap();
    (s1, s2)
}

fn xyz(v: &Value) -> [f64; 3] {
    [
        v["x"].as_f64().unwrap(),
        v["y"].as_f64().unwrap(),
        v["z"].as_f64().unwrap(),
    ]
}

fn entity<'a>(msg: &'a Value, id: &str) -> &'a Value {
    msg["entities"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["id"] == id)
        .unwrap_or_else(|| panic!("no entity {id}"))
}

fn messages(path: &Path, topic: &str) -> Vec<JsonMessage> {
    read_json_messages(path, topic).unwrap()
}

// ---------------------------------------------------------------------------------------

#[test]
fn channels_schemas_and_counts() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.mcap");
    write_sample(&path);
    let summary: McapSummary = read_summary(&path).unwrap();
    assert!(summary.has_summary);
    let got: Vec<(&str, &str, u64)> = summary
        .channels
        .iter()
        .map(|c| (c.topic.as_str(), c.schema_name.as_str(), c.message_count))
        .collect();
    assert_eq!(
        got,
        vec![
            (TOPIC_TF, "foxglove.FrameTransform", 2),
            (TOPIC_FRAME, "foxglove.SceneUpdate", 2),
            (TOPIC_PLATE, "foxglove.SceneUpdate", 2),
            (TOPIC_CABLES, "foxglove.SceneUpdate", 2),
            (TOPIC_WORKSPACE, "foxglove.PointCloud", 2),
            (TOPIC_RANKING, "cablespace.Ranking", 2),
            ("/notes", "cablespace.Json", 1),
        ]
    );
    for c in &summary.channels {
        assert_eq!(c.schema_encoding, "jsonschema");
        assert_eq!(c.message_encoding, "json");
    }
    assert_eq!(summary.message_count, 13);
    assert_eq!(summary.time_range, Some((T1, T2)));
    // One schema record per schema, even if shared by several channels.
    assert_eq!(summary.schemas.len(), 5);
    for s in &summary.schemas {
        assert_eq!(s.encoding, SCHEMA_ENCODING);
        assert!(!s.data.contains("$ref"), "{} has $ref", s.name);
        let parsed: Value = serde_json::from_str(&s.data).unwrap();
        assert_eq!(parsed["title"], s.name.as_str());
        let own = ALL_SCHEMAS.iter().find(|k| k.name == s.name).unwrap();
        assert_eq!(own.text, s.data);
    }
}

#[test]
fn schemas_are_self_contained_json() {
    for s in ALL_SCHEMAS {
        assert!(!s.text.contains("$ref"), "{}", s.name);
        let v: Value = serde_json::from_str(s.text).unwrap();
        assert_eq!(v["title"], s.name);
        assert_eq!(v["type"], "object");
    }
}

#[test]
fn every_message_conforms_to_its_schema() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.mcap");
    write_sample(&path);
    let summary = read_summary(&path).unwrap();
    let schema_of: HashMap<&str, &str> = ALL_SCHEMAS.iter().map(|s| (s.name, s.text)).collect();
    for c in &summary.channels {
        let msgs = messages(&path, &c.topic);
        assert_eq!(msgs.len() as u64, c.message_count);
        for (i, m) in msgs.iter().enumerate() {
            assert_valid(
                schema_of[c.schema_name.as_str()],
                &m.value,
                &format!("{}[{i}]", c.topic),
            );
            assert_eq!(m.log_time, m.publish_time);
            assert_eq!(m.sequence, i as u32 + 1);
        }
    }
}

#[test]
fn timestamps_match_log_times() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.mcap");
    write_sample(&path);
    let ts = |v: &Value| (v["sec"].as_u64().unwrap(), v["nsec"].as_u64().unwrap());
    for topic in [TOPIC_TF, TOPIC_WORKSPACE] {
        let msgs = messages(&path, topic);
        assert_eq!(msgs[0].log_time, T1);
        assert_eq!(ts(&msgs[0].value["timestamp"]), (1, 0));
        assert_eq!(msgs[1].log_time, T2);
        assert_eq!(ts(&msgs[1].value["timestamp"]), (2, 500_000_001));
    }
    for topic in [TOPIC_FRAME, TOPIC_PLATE, TOPIC_CABLES] {
        let msgs = messages(&path, topic);
        for (m, t) in msgs.iter().zip([(1, 0), (2, 500_000_001)]) {
            // Each update first clears the topic, then brings the new entities.
            let del = m.value["deletions"].as_array().unwrap();
            assert_eq!(del.len(), 1);
            assert_eq!(del[0]["type"], 1);
            assert_eq!(ts(&del[0]["timestamp"]), t);
            for e in m.value["entities"].as_array().unwrap() {
                assert_eq!(ts(&e["timestamp"]), t);
                assert_eq!(e["lifetime"], json!({"sec": 0, "nsec": 0}));
                assert_eq!(e["frame_locked"], true);
            }
        }
    }
}

#[test]
fn transform_is_the_plate_pose() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.mcap");
    let (s1, _) = write_sample(&path);
    let tf = &messages(&path, TOPIC_TF)[0].value;
    assert_eq!(tf["parent_frame_id"], "world");
    assert_eq!(tf["child_frame_id"], "plate");
    assert_eq!(xyz(&tf["translation"]), s1.plate_position);
    let q = &tf["rotation"];
    let got = ["x", "y", "z", "w"].map(|k| q[k].as_f64().unwrap());
    for (g, w) in got.iter().zip(s1.plate_orientation) {
        assert!((g - w).abs() < 1e-15, "{got:?}");
    }
}

#[test]
fn exits_anchors_and_cables_equal_the_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.mcap");
    let (s1, s2) = write_sample(&path);

    let frame = messages(&path, TOPIC_FRAME);
    for (msg, scene) in frame.iter().zip([&s1, &s2]) {
        let msg = &msg.value;
        for (name, p) in &scene.exits {
            let e = entity(msg, &format!("exit/{name}"));
            assert_eq!(e["frame_id"], "world");
            assert_eq!(xyz(&e["spheres"][0]["pose"]["position"]), *p);
            assert_eq!(e["texts"][0]["text"], name.as_str());
        }
        let label = entity(msg, "label");
        assert_eq!(label["texts"][0]["text"], scene.label.as_str());
        // Frame box: 12 edges whose endpoints are corners of [min, max].
        let lines = &entity(msg, "frame")["lines"][0];
        assert_eq!(lines["type"], 2);
        let pts = lines["points"].as_array().unwrap();
        assert_eq!(pts.len(), 24);
        for p in pts {
            let p = xyz(p);
            for k in 0..3 {
                assert!(p[k] == scene.frame_min[k] || p[k] == scene.frame_max[k]);
            }
        }
    }

    let plate = messages(&path, TOPIC_PLATE);
    let msg = &plate[0].value;
    assert_eq!(entity(msg, "plate")["frame_id"], "plate");
    assert_eq!(
        entity(msg, "plate")["cylinders"].as_array().unwrap().len(),
        1
    );
    for a in &s1.anchors {
        let e = entity(msg, &format!("anchor/{}", a.name));
        assert_eq!(e["frame_id"], "plate");
        let sphere = &e["spheres"][0];
        assert_eq!(xyz(&sphere["pose"]["position"]), a.position_f1);
        let alpha = sphere["color"]["a"].as_f64().unwrap();
        assert_eq!(alpha == 1.0, a.used, "{}", a.name);
    }
    // Single and loop anchors differ in colour.
    let colour = |name: &str| entity(msg, name)["spheres"][0]["color"].clone();
    assert_eq!(colour("anchor/R1")["g"], colour("anchor/R2")["g"]);
    assert_ne!(colour("anchor/R1")["g"], colour("anchor/R3")["g"]);

    let cables = messages(&path, TOPIC_CABLES);
    for (msg, scene) in cables.iter().zip([&s1, &s2]) {
        let ents = msg.value["entities"].as_array().unwrap();
        assert_eq!(ents.len(), scene.cables.len());
        for c in &scene.cables {
            let e = entity(&msg.value, &format!("cable/{}", c.name));
            assert_eq!(e["frame_id"], "world");
            let pts = e["lines"][0]["points"].as_array().unwrap();
            assert_eq!(pts.len(), 2);
            assert_eq!(xyz(&pts[0]), c.exit_world);
            assert_eq!(xyz(&pts[1]), c.anchor_world);
            let meta: HashMap<&str, &str> = e["metadata"]
                .as_array()
                .unwrap()
                .iter()
                .map(|kv| (kv["key"].as_str().unwrap(), kv["value"].as_str().unwrap()))
                .collect();
            assert_eq!(meta["exit"], c.exit_name);
            assert_eq!(meta["anchor"], c.anchor_name);
        }
    }
}

#[test]
fn point_cloud_data_matches_the_grid() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.mcap");
    let (s1, _) = write_sample(&path);
    let pc = &messages(&path, TOPIC_WORKSPACE)[0].value;
    assert_eq!(pc["frame_id"], "world");
    let stride = pc["point_stride"].as_u64().unwrap() as usize;
    let data = base64::engine::general_purpose::STANDARD
        .decode(pc["data"].as_str().unwrap())
        .unwrap();
    assert_eq!(data.len(), stride * s1.grid.len());

    let fields: HashMap<&str, (usize, u64)> = pc["fields"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| {
            (
                f["name"].as_str().unwrap(),
                (
                    f["offset"].as_u64().unwrap() as usize,
                    f["type"].as_u64().unwrap(),
                ),
            )
        })
        .collect();
    let size = |t: u64| match t {
        1 => 1,
        7 => 4,
        other => panic!("type {other}"),
    };
    for (name, &(offset, t)) in &fields {
        assert!(offset + size(t) <= stride, "{name}");
    }
    for axis in ["x", "y", "z", "margin"] {
        assert_eq!(fields[axis].1, 7, "{axis} is float32");
    }
    for c in ["red", "green", "blue", "alpha"] {
        assert_eq!(fields[c].1, 1, "{c} is uint8");
    }
    let f32_at = |p: &[u8], name: &str| {
        let o = fields[name].0;
        f32::from_le_bytes(p[o..o + 4].try_into().unwrap())
    };
    for (p, g) in data.chunks(stride).zip(&s1.grid) {
        assert_eq!(f32_at(p, "x"), g.position[0] as f32);
        assert_eq!(f32_at(p, "y"), g.position[1] as f32);
        assert_eq!(f32_at(p, "z"), g.position[2] as f32);
        assert_eq!(f32_at(p, "margin"), g.margin as f32);
        let alpha = p[fields["alpha"].0];
        if g.feasible {
            assert_eq!(alpha, 255);
        } else {
            assert!(alpha < 128);
            assert_eq!(p[fields["red"].0], p[fields["green"].0]);
        }
    }
    // The largest margin is yellow-ish (viridis top), the smallest feasible one darker.
    let best = (0..s1.grid.len())
        .filter(|&i| s1.grid[i].feasible)
        .max_by(|&a, &b| s1.grid[a].margin.total_cmp(&s1.grid[b].margin))
        .unwrap();
    let p = &data[best * stride..(best + 1) * stride];
    assert!(p[fields["red"].0] > 200 && p[fields["blue"].0] < 80);
}

#[test]
fn empty_scene_is_valid() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("empty.mcap");
    let mut w = SceneWriter::create(&path).unwrap();
    w.write_scene(&Scene::default(), 0).unwrap();
    w.finish().unwrap();
    let pc = &messages(&path, TOPIC_WORKSPACE)[0].value;
    assert_eq!(pc["data"], "");
    let summary = read_summary(&path).unwrap();
    assert_eq!(summary.message_count, 5);
    for c in &summary.channels {
        let schema = ALL_SCHEMAS
            .iter()
            .find(|s| s.name == c.schema_name)
            .unwrap();
        for m in messages(&path, &c.topic) {
            assert_valid(schema.text, &m.value, &c.topic);
        }
    }
}

#[test]
fn invalid_values_are_errors_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.mcap");
    let mut w = SceneWriter::create(&path).unwrap();
    let mut s = sample_scene(3, "x");
    s.grid[2].margin = f64::NAN;
    match w.write_scene(&s, 0).unwrap_err() {
        OutputError::InvalidValue { path: p, what, .. } => {
            assert_eq!(p, path);
            assert_eq!(what, "margin of grid point 2");
        }
        other => panic!("{other:?}"),
    }
    let mut s = sample_scene(3, "x");
    s.cables[1].anchor_world[2] = f64::INFINITY;
    let err = w.write_scene(&s, 0).unwrap_err();
    assert!(
        err.to_string().contains("anchor end of cable loop1b"),
        "{err}"
    );
    let mut s = sample_scene(3, "x");
    s.plate_orientation = [0.0; 4];
    assert!(matches!(
        w.write_scene(&s, 0),
        Err(OutputError::InvalidValue { .. })
    ));
    assert!(matches!(
        w.write_json(TOPIC_FRAME, &json!({}), 0),
        Err(OutputError::Format { .. })
    ));
    w.finish().unwrap();
    // Nothing but the channel records went in.
    assert_eq!(read_summary(&path).unwrap().message_count, 0);
}

#[test]
fn file_appears_only_on_finish() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.mcap");
    std::fs::write(&path, b"old").unwrap();
    {
        let mut w = SceneWriter::create(&path).unwrap();
        w.write_scene(&sample_scene(3, "x"), T1).unwrap();
        // Dropped without finish.
    }
    assert_eq!(std::fs::read(&path).unwrap(), b"old");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);

    let mut w = SceneWriter::create(&path).unwrap();
    assert_eq!(w.path(), path);
    w.write_scene(&sample_scene(3, "x"), T1).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), b"old");
    w.finish().unwrap();
    assert_eq!(read_summary(&path).unwrap().message_count, 5);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn unwritable_target_names_the_path() {
    let dir = tempfile::tempdir().unwrap();
    // A regular file where the directory should be: fails even for root.
    let not_a_dir = dir.path().join("file");
    std::fs::write(&not_a_dir, b"").unwrap();
    let path = not_a_dir.join("scene.mcap");
    let err = SceneWriter::create(&path).unwrap_err();
    assert_eq!(err.path(), path);
    assert!(
        err.to_string().contains(&path.display().to_string()),
        "{err}"
    );
    let err = read_summary(dir.path().join("missing.mcap")).unwrap_err();
    assert!(err.to_string().contains("missing.mcap"), "{err}");
}
