//! `--mcap`: the Foxglove scene read back and checked against the model.

use crate::{SMALL, cablespace, stderr};
use cablespace::model::Robot;
use cablespace::output::mcap::{read_json_messages, read_summary};
use serde_json::Value;

fn entity<'a>(msg: &'a Value, id: &str) -> &'a Value {
    msg["entities"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["id"] == id)
        .unwrap_or_else(|| panic!("no entity {id}"))
}

fn point(v: &Value) -> [f64; 3] {
    [
        v["x"].as_f64().unwrap(),
        v["y"].as_f64().unwrap(),
        v["z"].as_f64().unwrap(),
    ]
}

#[test]
fn workspace_scene_matches_the_model() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("ws.mcap");
    let o = cablespace(&[
        "workspace",
        "24364",
        "--divisions",
        "4",
        "--mcap",
        path.to_str().unwrap(),
        "--out",
        tmp.path().join("ws.csv").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = read_summary(&path).unwrap();
    let schema_of = |t: &str| {
        s.channel(t).map(|c| {
            (
                c.schema_name.clone(),
                c.schema_encoding.clone(),
                c.message_count,
            )
        })
    };
    assert_eq!(
        schema_of("/tf"),
        Some(("foxglove.FrameTransform".into(), "jsonschema".into(), 1))
    );
    assert_eq!(
        schema_of("/workspace"),
        Some(("foxglove.PointCloud".into(), "jsonschema".into(), 1))
    );
    for t in ["/scene/frame", "/scene/plate", "/scene/cables"] {
        assert_eq!(
            schema_of(t),
            Some(("foxglove.SceneUpdate".into(), "jsonschema".into(), 1)),
            "{t}"
        );
    }
    let robot = Robot::preset("ls2n-psw").unwrap();
    let frame = &read_json_messages(&path, "/scene/frame").unwrap()[0].value;
    for e in &robot.exits {
        let ent = entity(frame, &format!("exit/{}", e.name));
        let p = point(&ent["spheres"][0]["pose"]["position"]);
        assert_eq!(
            p,
            [e.position.x, e.position.y, e.position.z],
            "exit {}",
            e.name
        );
    }
    // Cables: from the exit to p + R b of the arrangement's anchor, at the reference pose.
    let tf = &read_json_messages(&path, "/tf").unwrap()[0].value;
    let pose = point(&tf["translation"]);
    let arr = robot.arrangement(24364).unwrap();
    let cables = &read_json_messages(&path, "/scene/cables").unwrap()[0].value;
    for (i, name) in robot.cable_names().iter().enumerate() {
        let ent = entity(cables, &format!("cable/{name}"));
        let pts = ent["lines"][0]["points"].as_array().unwrap();
        let exit = robot.exits[arr.exits[i]].position;
        assert_eq!(point(&pts[0]), [exit.x, exit.y, exit.z]);
        let anchor = robot.anchor_world(arr.anchors[i], &nalgebra::Vector3::from(pose));
        let got = point(&pts[1]);
        for k in 0..3 {
            assert!(
                (got[k] - anchor[k]).abs() < 1e-12,
                "cable {name}: {got:?} vs {anchor}"
            );
        }
    }
    // The point cloud has one point per grid point.
    let cloud = &read_json_messages(&path, "/workspace").unwrap()[0].value;
    let stride = cloud["point_stride"].as_u64().unwrap() as usize;
    let data = cloud["data"].as_str().unwrap();
    // Standard base64 of stride × 125 bytes.
    assert_eq!(data.len(), 4 * (stride * 125).div_ceil(3));
}

#[test]
fn search_scenes_walk_down_the_ranking() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("top.mcap");
    let out = tmp.path().join("res");
    let mut args = vec!["search", "--quiet", "--top", "3", "--divisions", "1"];
    args.extend_from_slice(&["--mode", "platform"]);
    args.extend_from_slice(SMALL);
    args.extend_from_slice(&[
        "--out",
        out.to_str().unwrap(),
        "--mcap",
        path.to_str().unwrap(),
    ]);
    let o = cablespace(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = read_summary(&path).unwrap();
    assert_eq!(s.channel("/scene/cables").unwrap().message_count, 3);
    assert_eq!(s.channel("/ranking").unwrap().message_count, 3);
    let ranking = read_json_messages(&path, "/ranking").unwrap();
    let csv = std::fs::read_to_string(out.join("ranking.csv")).unwrap();
    for (k, (m, line)) in ranking.iter().zip(csv.lines().skip(1)).enumerate() {
        assert_eq!(
            m.log_time,
            (k as u64 + 1) * 1_000_000_000,
            "log time = rank seconds"
        );
        let id: u64 = line.split(',').nth(1).unwrap().parse().unwrap();
        assert_eq!(m.value["id"].as_u64(), Some(id));
        assert_eq!(m.value["rank"].as_u64(), Some(k as u64 + 1));
    }
}

/// A `--mcap` path that cannot be written is refused before the search runs: no results
/// directory, no temporary file left behind.
#[test]
fn an_unwritable_scene_path_is_refused_before_the_search() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for (mcap, needle) in [
        (
            dir.path().join("missing").join("x.mcap"),
            "--mcap: cannot create",
        ),
        (dir.path().to_path_buf(), "is a directory"),
    ] {
        let mut args = vec!["search", "--divisions", "1"];
        args.extend_from_slice(SMALL);
        args.extend([
            "--mcap",
            mcap.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let o = cablespace(&args);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{}", stderr(&o));
        assert!(!out.exists(), "the search ran");
        // `workspace` and `trajectory` alike, before any output.
        let m = mcap.to_str().unwrap();
        for args in [
            &["workspace", "0", "--divisions", "1", "--mcap", m][..],
            &[
                "workspace",
                "0",
                "--divisions",
                "1",
                "--mode",
                "equilibrium",
                "--mcap",
                m,
            ],
            &["trajectory", "0", "--builtin", "paper-t1", "--mcap", m],
        ] {
            let o = cablespace(args);
            assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
            assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
            assert!(o.stdout.is_empty(), "{args:?}: output before the refusal");
        }
    }
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert!(left.is_empty(), "{left:?}");
}
