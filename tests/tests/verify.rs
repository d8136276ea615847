//! `vtt verify` catches each way a good plan can be corrupted.

use std::path::Path;

use serde_json::Value;
use vtt_tests::*;

/// A good plan, made once per test process by a real launch.
fn good_plan() -> &'static Path {
    static DIR: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let dir = scratch("verify_good");
        let out = dir.join("out");
        let o = run_vtt(&[
            "launch",
            "graphs/holes.toml",
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    })
}

fn verify(dir: &Path) -> (bool, Value) {
    let o = run_vtt(&["verify", dir.to_str().unwrap(), "--json"]);
    let v: Value = serde_json::from_slice(&o.stdout).unwrap_or(Value::Null);
    (o.status.success(), v)
}

/// Copies the good plan, applies `corrupt` to its plan.json, and returns the violations.
fn corrupted(name: &str, corrupt: impl Fn(&mut Value)) -> Value {
    judged(name, corrupt, None, &[])["violations"].clone()
}

/// Copies the good plan, applies `corrupt` to its plan.json, keeps the first `rows` rows of
/// lengths.csv (all when `None`), runs `vtt verify` with `args`, and returns its JSON verdict,
/// which must be a failure.
fn judged(name: &str, corrupt: impl Fn(&mut Value), rows: Option<usize>, args: &[&str]) -> Value {
    let src = good_plan();
    let dir = scratch(&format!("verify_{name}"));
    for f in ["plan.json", "lengths.csv", "terrain.obj"] {
        std::fs::copy(src.join(f), dir.join(f)).unwrap();
    }
    let mut plan = read_json(&dir.join("plan.json"));
    corrupt(&mut plan);
    std::fs::write(dir.join("plan.json"), plan.to_string()).unwrap();
    if let Some(rows) = rows {
        let csv = std::fs::read_to_string(src.join("lengths.csv")).unwrap();
        let kept: Vec<&str> = csv.lines().take(rows + 1).collect();
        std::fs::write(dir.join("lengths.csv"), kept.join("\n") + "\n").unwrap();
    }
    let mut all = vec!["verify", dir.to_str().unwrap(), "--json"];
    all.extend_from_slice(args);
    let o = run_vtt(&all);
    let v: Value = serde_json::from_slice(&o.stdout).unwrap_or(Value::Null);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{name}: corruption not caught: {v}"
    );
    v
}

fn frame(p: &mut Value, k: usize) -> &mut Value {
    &mut p["trajectory"]["frames"][k]
}

fn free_node(p: &Value, k: usize) -> usize {
    let g: Vec<u64> =
        serde_json::from_value(p["trajectory"]["frames"][k]["ground_nodes"].clone()).unwrap();
    (0..6).find(|i| !g.contains(&(*i as u64))).unwrap()
}

fn ground_node(p: &Value, k: usize) -> usize {
    p["trajectory"]["frames"][k]["ground_nodes"][0]
        .as_u64()
        .unwrap() as usize
}

#[test]
fn the_good_plan_verifies() {
    let (ok, v) = verify(good_plan());
    assert!(ok, "{v}");
    assert_eq!(v["total"], 0);
}

#[test]
fn each_corruption_is_caught() {
    // A member stretched past l_max (and the written lengths no longer match).
    let v = corrupted("stretch", |p| {
        let i = free_node(p, 10);
        frame(p, 10)["nodes"][i][2] = Value::from(
            p["trajectory"]["frames"][10]["nodes"][i][2]
                .as_f64()
                .unwrap()
                + 2.0,
        );
    });
    assert!(v["length_max"].as_u64().unwrap() >= 1, "{v}");
    assert!(v["lengths_mismatch"].as_u64().unwrap() >= 1, "{v}");
    // A ground node that slides while in contact.
    let v = corrupted("slide", |p| {
        let g = ground_node(p, 20);
        let x = p["trajectory"]["frames"][20]["nodes"][g][0]
            .as_f64()
            .unwrap();
        for k in 20..22 {
            frame(p, k)["nodes"][g][0] = Value::from(x + 0.03 * (k - 19) as f64);
        }
    });
    assert!(v["ground_node_moved"].as_u64().unwrap() >= 1, "{v}");
    // A ground node lifted off the terrain.
    let v = corrupted("lift", |p| {
        let g = ground_node(p, 30);
        let z = p["trajectory"]["frames"][30]["nodes"][g][2]
            .as_f64()
            .unwrap();
        frame(p, 30)["nodes"][g][2] = Value::from(z + 0.05);
    });
    assert!(v["ground_contact"].as_u64().unwrap() >= 1, "{v}");
    // A free node pushed below the terrain, taking members with it.
    let v = corrupted("sink", |p| {
        let i = free_node(p, 40);
        frame(p, 40)["nodes"][i][2] = Value::from(-1.0);
    });
    assert!(v["node_clearance"].as_u64().unwrap() >= 1, "{v}");
    assert!(v["member_clearance"].as_u64().unwrap() >= 1, "{v}");
    // A jump between frames.
    let v = corrupted("jump", |p| {
        let i = free_node(p, 50);
        let x = p["trajectory"]["frames"][50]["nodes"][i][0]
            .as_f64()
            .unwrap();
        frame(p, 50)["nodes"][i][0] = Value::from(x + 0.3);
    });
    assert!(v["frame_step"].as_u64().unwrap() >= 1, "{v}");
    // Start and goal outside the first and last polygons.
    let v = corrupted("start", |p| p["start"] = serde_json::json!([20.0, 2.0]));
    assert_eq!(v["start_not_in_first_polygon"], 1, "{v}");
    let v = corrupted("goal", |p| p["goal"] = serde_json::json!([20.0, 2.0]));
    assert_eq!(v["goal_not_in_last_polygon"], 1, "{v}");
    // The centre of mass pushed out of the support polygon: every free node far to one side.
    let v = corrupted("tip", |p| {
        let g: Vec<u64> =
            serde_json::from_value(p["trajectory"]["frames"][5]["ground_nodes"].clone()).unwrap();
        for i in (0..6).filter(|i| !g.contains(&(*i as u64))) {
            let y = p["trajectory"]["frames"][5]["nodes"][i][1]
                .as_f64()
                .unwrap();
            frame(p, 5)["nodes"][i][1] = Value::from(y + 1.5);
        }
    });
    assert!(v["stability"].as_u64().unwrap() >= 1, "{v}");
    // Members squeezed together: angle and manipulability break.
    let v = corrupted("fold", |p| {
        let i = free_node(p, 60);
        let g = ground_node(p, 60);
        let q = p["trajectory"]["frames"][60]["nodes"][g].clone();
        let mut above = q.clone();
        above[2] = Value::from(q[2].as_f64().unwrap() + 0.05);
        frame(p, 60)["nodes"][i] = above;
    });
    assert!(
        v["length_min"].as_u64().unwrap() >= 1 || v["angle_min"].as_u64().unwrap() >= 1,
        "{v}"
    );
    // A free node put on a ground edge: the members that meet there cross that edge.
    let v = corrupted("cross", |p| {
        let g: Vec<usize> =
            serde_json::from_value(p["trajectory"]["frames"][70]["ground_nodes"].clone()).unwrap();
        let i = free_node(p, 70);
        let (a, b) = (
            &p["trajectory"]["frames"][70]["nodes"][g[0]],
            &p["trajectory"]["frames"][70]["nodes"][g[1]],
        );
        let mid: Vec<f64> = (0..3)
            .map(|k| (a[k].as_f64().unwrap() + b[k].as_f64().unwrap()) / 2.0)
            .collect();
        frame(p, 70)["nodes"][i] = serde_json::json!(mid);
    });
    assert!(v["member_collision"].as_u64().unwrap() >= 1, "{v}");
    // The robot in the plan is not the judge's.
    let v = corrupted("robot", |p| p["robot"]["node_mass"] = Value::from(3.0));
    assert_eq!(v["robot_differs"], 1, "{v}");
    // Feet on a 40 deg slope: the plan and its terrain tilted about the x axis, so every
    // stance needs more than mu = 0.5's cone (half-angle 26.6 deg) to hold the weight.
    let v = tilted("tilt", 40f64.to_radians());
    assert!(v["friction"].as_u64().unwrap() >= 1, "{v}");
    // The actuator commands altered in lengths.csv only.
    let src = good_plan();
    let dir = scratch("verify_csv");
    for f in ["plan.json", "terrain.obj"] {
        std::fs::copy(src.join(f), dir.join(f)).unwrap();
    }
    let csv = std::fs::read_to_string(src.join("lengths.csv")).unwrap();
    let mut lines: Vec<String> = csv.lines().map(str::to_string).collect();
    lines[5] = lines[5].replacen(",2", ",3", 1);
    std::fs::write(dir.join("lengths.csv"), lines.join("\n") + "\n").unwrap();
    let (ok, v) = verify(&dir);
    assert!(!ok && v["violations"]["lengths_csv_mismatch"] == 1, "{v}");
}

/// The good plan and its terrain turned by `angle` about the x axis (y, z rotated), judged.
fn tilted(name: &str, angle: f64) -> Value {
    let (c, s) = (angle.cos(), angle.sin());
    let turn = |x: f64, y: f64, z: f64| [x, y * c - z * s, y * s + z * c];
    let src = good_plan();
    let dir = scratch(&format!("verify_{name}"));
    std::fs::copy(src.join("lengths.csv"), dir.join("lengths.csv")).unwrap();
    let obj: String = std::fs::read_to_string(src.join("terrain.obj"))
        .unwrap()
        .lines()
        .map(|l| match l.strip_prefix("v ") {
            Some(xyz) => {
                let q: Vec<f64> = xyz.split_whitespace().map(|v| v.parse().unwrap()).collect();
                let t = turn(q[0], q[1], q[2]);
                format!("v {} {} {}\n", t[0], t[1], t[2])
            }
            None => format!("{l}\n"),
        })
        .collect();
    std::fs::write(dir.join("terrain.obj"), obj).unwrap();
    let mut plan = read_json(&src.join("plan.json"));
    for f in plan["trajectory"]["frames"].as_array_mut().unwrap() {
        for q in f["nodes"].as_array_mut().unwrap() {
            let p: Vec<f64> = serde_json::from_value(q.clone()).unwrap();
            *q = serde_json::json!(turn(p[0], p[1], p[2]));
        }
    }
    std::fs::write(dir.join("plan.json"), plan.to_string()).unwrap();
    let (ok, v) = verify(&dir);
    assert!(!ok, "{name}: not caught: {v}");
    v["violations"].clone()
}

#[test]
fn a_missing_or_truncated_plan_is_an_error() {
    let dir = scratch("verify_missing");
    let o = run_vtt(&["verify", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    std::fs::copy(good_plan().join("terrain.obj"), dir.join("terrain.obj")).unwrap();
    let text = std::fs::read_to_string(good_plan().join("plan.json")).unwrap();
    std::fs::write(dir.join("plan.json"), &text[..text.len() / 2]).unwrap();
    let o = run_vtt(&["verify", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("plan.json"));
}

#[test]
fn the_plan_schema_takes_a_real_plan_and_names_what_is_wrong_in_a_bad_one() {
    let good = read_json(&good_plan().join("plan.json"));
    assert_eq!(plan_schema_errors(&good), Vec::<String>::new());
    let mut bad = good.clone();
    bad["format"] = Value::from("vtt-plan/2");
    bad["stats"]["steps"] = Value::from(-1);
    bad["trajectory"]["frames"][3]["nodes"][0] = Value::from(vec![1.0, 2.0]);
    bad["trajectory"].as_object_mut().unwrap().remove("dt");
    let wrong = plan_schema_errors(&bad).join("\n");
    for at in [
        "at /format",
        "at /stats/steps",
        "at /trajectory/frames/3/nodes/0",
        "at /trajectory",
    ] {
        assert!(wrong.contains(at), "{at} not named in:\n{wrong}");
    }
    assert!(wrong.contains("\"dt\""), "{wrong}");
}

#[test]
fn limits_loosened_in_the_plan_fail_with_a_line_each() {
    let v = judged(
        "loosen",
        |p| {
            p["constraints"]["mu"] = Value::from(5.0);
            p["constraints"]["f_comp"] = Value::from(1e9);
        },
        None,
        &[],
    );
    assert_eq!(v["violations"]["limit_loosened"], 2, "{v}");
    let lines = v["findings"].to_string();
    assert!(
        lines.contains("limit mu") && lines.contains("limit f_comp"),
        "{v}"
    );
    // The judge is the graph when given: the same loosening against holes.toml.
    let v = judged(
        "loosen_graph",
        |p| p["constraints"]["mu"] = Value::from(0.9),
        None,
        &["--graph", "graphs/holes.toml"],
    );
    assert_eq!(v["violations"]["limit_loosened"], 1, "{v}");
}

/// A judge with tighter member force limits than the planner had: the frames that load a
/// member beyond them are found, each limit by its own check.
#[test]
fn member_forces_beyond_the_judges_limits_are_found() {
    let dir = scratch("verify_forces_graph");
    let graph = std::fs::read_to_string(workspace().join("graphs/holes.toml"))
        .unwrap()
        .replace("f_comp = 200.0", "f_comp = 40.0")
        .replace("f_tens = 100.0", "f_tens = 20.0");
    let path = dir.join("tight.toml");
    std::fs::write(&path, graph).unwrap();
    let v = judged("forces", |_| {}, None, &["--graph", path.to_str().unwrap()]);
    let found = &v["violations"];
    assert_eq!(found["limit_loosened"], 2, "{v}");
    assert!(found["member_compression"].as_u64().unwrap() >= 1, "{v}");
    assert!(found["member_tension"].as_u64().unwrap() >= 1, "{v}");
}

#[test]
fn the_trajectory_must_be_the_sequences() {
    let frames = read_json(&good_plan().join("plan.json"))["trajectory"]["frames"]
        .as_array()
        .unwrap()
        .len();
    // Cut in half, lengths.csv cut to match: the last polygon is never stood on.
    let v = judged(
        "truncate",
        |p| {
            let f = p["trajectory"]["frames"].as_array_mut().unwrap();
            f.truncate(frames / 2);
        },
        Some(frames / 2),
        &[],
    );
    assert_eq!(v["violations"]["last_frame_not_on_last_polygon"], 1, "{v}");
    assert!(
        v["violations"]["polygon_not_stood_on"].as_u64().unwrap() >= 1,
        "{v}"
    );
    // S_0's pose is not where the trajectory starts.
    let v = corrupted("first_pose", |p| {
        let z = p["sequence"][0]["pose"][4][2].as_f64().unwrap();
        p["sequence"][0]["pose"][4][2] = Value::from(z + 0.2);
    });
    assert_eq!(v["first_frame_not_first_pose"], 1, "{v}");
    // A polygon dropped from the middle: its neighbours share no edge, and it is not stood
    // on where the frames expect it.
    let v = corrupted("dropped", |p| {
        p["sequence"].as_array_mut().unwrap().remove(2);
    });
    assert!(v["polygons_share_no_edge"].as_u64().unwrap() >= 1, "{v}");
    // A member force edited by 5 N: the free nodes are no longer in balance.
    let v = judged(
        "force",
        |p| {
            let f = p["trajectory"]["frames"][10]["member_forces"][3]
                .as_f64()
                .unwrap();
            frame(p, 10)["member_forces"][3] = Value::from(f + 5.0);
        },
        None,
        &[],
    );
    assert_eq!(v["violations"]["member_force_equilibrium"], 1, "{v}");
    assert!((v["worst_member_force_difference_n"].as_f64().unwrap() - 5.0).abs() < 0.01);
}

/// Every member force of every frame scaled by 0.9: out of equilibrium everywhere.
#[test]
fn scaled_member_forces_are_out_of_equilibrium() {
    let frames = read_json(&good_plan().join("plan.json"))["trajectory"]["frames"]
        .as_array()
        .unwrap()
        .len();
    let v = corrupted("scaled", |p| {
        for f in p["trajectory"]["frames"].as_array_mut().unwrap() {
            for force in f["member_forces"].as_array_mut().unwrap() {
                *force = Value::from(force.as_f64().unwrap() * 0.9);
            }
        }
    });
    assert_eq!(v["member_force_equilibrium"], frames, "{v}");
}

/// The pyramid statics' forces on the good plan's own frames: another optimum than the judge's
/// (another friction model), but an equilibrium inside the cones, so the plan verifies.
#[test]
fn another_valid_equilibrium_passes() {
    let src = good_plan();
    let dir = scratch("verify_pyramid_forces");
    for f in ["plan.json", "lengths.csv", "terrain.obj"] {
        std::fs::copy(src.join(f), dir.join(f)).unwrap();
    }
    let mut plan = read_json(&dir.join("plan.json"));
    let mesh = vtt_terrain::load::load(
        &dir.join("terrain.obj"),
        &vtt_terrain::load::MapOptions::default(),
    )
    .unwrap();
    let ground = vtt_ground::TerrainQuery::new(mesh).unwrap();
    let robot = vtt_robot::Robot::new(&vtt_robot::RobotConfig::default()).unwrap();
    let pyramid = vtt_statics::StaticsSolver::new(
        robot,
        vtt_robot::ConstraintsConfig::default(),
        vtt_statics::FrictionModel::Pyramid { facets: 8 },
    );
    let mut replaced = 0;
    for f in plan["trajectory"]["frames"].as_array_mut().unwrap() {
        let nodes: Vec<[f64; 3]> = serde_json::from_value(f["nodes"].clone()).unwrap();
        let pose: Vec<glam::DVec3> = nodes.into_iter().map(glam::DVec3::from_array).collect();
        let feet: Vec<usize> = serde_json::from_value(f["ground_nodes"].clone()).unwrap();
        let normals = ground.normals_under(&pose, &feet).unwrap();
        let problem = vtt_statics::StaticsProblem {
            pose,
            ground: feet,
            normals,
            mu: vtt_robot::ConstraintsConfig::default().mu,
        };
        // A frame the pyramid (inscribed, conservative) cannot hold keeps the plan's forces.
        if let Some(forces) = pyramid.solve(&problem).unwrap().member_forces {
            f["member_forces"] = Value::from(forces);
            replaced += 1;
        }
    }
    std::fs::write(dir.join("plan.json"), plan.to_string()).unwrap();
    let (ok, v) = verify(&dir);
    assert!(ok, "{v}");
    assert!(
        replaced * 10 > v["frames"].as_u64().unwrap() * 9,
        "{replaced}: {v}"
    );
    // The forces differ from the judge's least-norm optimum, and that is no violation.
    assert!(
        v["worst_member_force_difference_n"].as_f64().unwrap() > 0.1,
        "{v}"
    );
}

#[test]
fn with_a_graph_the_terrain_must_be_the_graphs() {
    let dir = good_plan().to_str().unwrap();
    let o = run_vtt(&["verify", dir, "--json", "--graph", "graphs/holes.toml"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
    let o = run_vtt(&["verify", dir, "--json", "--graph", "graphs/spikes.toml"]);
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["violations"]["terrain_differs"], 1, "{v}");
    let o = run_vtt(&["verify", dir, "--graph", "graphs/none.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("none.toml"));
}
