//! The robot rolling while the map changes, through real processes: an executor plays the
//! trajectory, the terrain node publishes a new version on the robot's clock, the planner
//! checks the rest of S on it and replans from where the robot will stand, MPT transforms the
//! new suffix, and the executor switches at a step boundary. Every executed frame is judged on
//! the terrain version in force when it ran.

use std::path::{Path, PathBuf};

use serde_json::Value;
use vtt_tests::*;

/// `graphs/holes.toml` with an executor at `speed` and `changes` (TOML of
/// `[[terrain.change]]` tables), written into `dir`.
fn online_graph(dir: &Path, speed: f64, changes: &str) -> PathBuf {
    let base = std::fs::read_to_string(workspace().join("graphs/holes.toml")).unwrap();
    let text = format!(
        "{base}\n[[node]]\nid = \"robot\"\nplugin = \"executor-sim\"\nparams = {{ speed = {speed} }}\n{changes}"
    );
    let path = dir.join("graph.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The node positions of every frame of a `frames` array.
fn poses(frames: &Value) -> Vec<Value> {
    let frames = frames.as_array().expect("frames");
    frames.iter().map(|f| f["nodes"].clone()).collect()
}

/// `graphs/holes.toml` planned without an executor into `dir/offline`, which it returns.
fn offline_holes(dir: &Path) -> PathBuf {
    let offline = dir.join("offline");
    let o = launch(Path::new("graphs/holes.toml"), &offline, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    offline
}

fn verify_executed(out: &Path) -> (bool, String) {
    let v = run_vtt(&["verify", "--executed", out.to_str().unwrap(), "--json"]);
    (
        v.status.success(),
        String::from_utf8_lossy(&v.stdout).into_owned(),
    )
}

/// Holes with a box dropped on the path ahead at t = 2 s (`graphs/holes-online.toml`): one
/// replan from the robot's stance, the executor switches at a step boundary, and what it
/// executed is the final plan, verified frame by frame on both terrain versions.
#[test]
fn a_box_dropped_ahead_is_planned_around_from_where_the_robot_stands() {
    let out = scratch("online_box").join("out");
    let o = launch(
        Path::new("graphs/holes-online.toml"),
        &out,
        &["--set", "node.robot.params.speed=200", "--record"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The recording holds the robot's state and both terrain versions.
    let mcap = out.join("messages.mcap");
    let inspect = run_vtt(&["record", "inspect", mcap.to_str().unwrap()]);
    let listing = String::from_utf8_lossy(&inspect.stdout);
    let channel = |name: &str| {
        listing
            .lines()
            .find(|l| l.starts_with(name))
            .unwrap_or_default()
            .to_string()
    };
    assert!(
        channel("robot/state").contains("vtt::RobotState"),
        "{listing}"
    );
    assert!(
        channel("terrain/vertices").split_whitespace().nth(3) == Some("2"),
        "{listing}"
    );
    let plan = read_json(&out.join("plan.json"));
    let run = read_json(&out.join("executed.json"));
    assert_eq!(run["status"], "arrived", "{}", run["reason"]);
    assert!(
        plan["stats"]["online_replans"].as_u64() >= Some(1),
        "{}",
        plan["stats"]
    );
    assert_eq!(plan["stats"]["terrain_versions"], serde_json::json!([1, 2]));
    assert_eq!(run["sequence_versions"], serde_json::json!([1, 2]));
    let switches = run["switches"].as_array().unwrap();
    assert_eq!(switches.len(), 1, "{switches:?}");
    // The switch is at a step boundary: the frame before it ends step k - 1, the frame at it
    // begins step k of the new version.
    let frames = run["frames"].as_array().unwrap();
    let k = switches[0]["step"].as_u64().unwrap();
    let first_new = frames
        .iter()
        .position(|f| f["sequence_version"] == 2)
        .unwrap();
    assert_eq!(frames[first_new]["step"].as_u64(), Some(k));
    assert_eq!(frames[first_new - 1]["step"].as_u64(), Some(k - 1));
    assert!(frames[first_new..]
        .iter()
        .all(|f| f["terrain_version"] == 2));
    // The box came while step 0 rolled: the robot held polygon 1, and waited for no frame
    // longer than the step took.
    let v2 = &run["terrain_versions"][1];
    assert_eq!(v2["hold_index"].as_u64(), Some(k));
    let latency =
        v2["checked_step_at_wall_s"].as_f64().unwrap() - v2["known_at_wall_s"].as_f64().unwrap();
    assert!(latency > 0.0, "{v2}");
    // Replanning took less wall time than one rolling step takes the robot at real time.
    let pf = plan["trajectory"]["frames"].as_array().unwrap();
    let step0: Vec<f64> = pf
        .iter()
        .filter(|f| f["step"] == 0)
        .map(|f| f["t"].as_f64().unwrap())
        .collect();
    let step_s = step0.last().unwrap() - step0[0];
    assert!(
        latency < step_s,
        "replanned in {latency:.3} s, a step takes {step_s:.1} s"
    );
    // Executed is planned, bit for bit; and it verifies on the terrain in force.
    assert_eq!(poses(&run["frames"]), poses(&plan["trajectory"]["frames"]));
    let (ok, report) = verify_executed(&out);
    assert!(ok, "{report}");
    // The recording shows the executed robot until it arrived, the new terrain version, and
    // the planned robot along both sequences.
    let r = vtt_viz::inspect::Recording::read_rrd(&out.join("recording.rrd")).unwrap();
    assert!(r.rows("executed/members") >= 2, "{:?}", r.entities());
    assert_eq!(r.rows("terrain/versions"), 1);
    // Both terrain versions are kept, each at the robot time it came.
    let meshes = r.mesh_versions("terrain");
    assert_eq!(meshes.len(), 2, "{meshes:?}");
    assert!(meshes[0].0 == 0.0 && meshes[1].0 > 0.0, "{meshes:?}");
    assert!(meshes.iter().all(|m| m.1 > 1000), "{meshes:?}");
    let mpt_log = node_log(&out, "mpt");
    let first: usize = (mpt_log.split(" frames,").next().unwrap().rsplit(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{mpt_log}"));
    assert_eq!(r.rows("robot/members"), first + frames.len() - first_new);
    assert_clean(&out);
}

/// An online run replayed with the planner and MPT live (`vtt replay --live planner,mpt`):
/// the recorded robot's states and the terrain versions come at their recorded spacing
/// (`--pace auto` picks `recorded` for a recording with a robot), so the planner replans at
/// the same stance and the final plan is the recorded one but for its timings.
#[test]
fn a_replayed_online_run_replans_at_the_same_step() {
    let dir = scratch("online_replay");
    let out = dir.join("out");
    let o = launch(
        Path::new("graphs/holes-online.toml"),
        &out,
        &["--set", "node.robot.params.speed=50", "--record"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let again = dir.join("replay");
    let mcap = out.join("messages.mcap");
    let args = ["replay", mcap.to_str().unwrap(), "--live", "planner,mpt"];
    let o = run_vtt(&[&args[..], &["--out", again.to_str().unwrap(), "--quiet"]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = read_json(&again.join("summary.json"));
    assert_eq!(
        summary["replay"]["pace"], "recorded",
        "{}",
        summary["replay"]
    );
    assert_eq!(summary["replay"]["played"]["terrain/vertices"], 2);
    let (recorded, replayed) = (
        read_json(&out.join("plan.json")),
        read_json(&again.join("plan.json")),
    );
    for key in ["online_replans", "replans", "terrain_versions"] {
        assert_eq!(replayed["stats"][key], recorded["stats"][key], "{key}");
    }
    assert_eq!(replayed["sequence"], recorded["sequence"]);
    assert_eq!(replayed["trajectory"], recorded["trajectory"]);
    assert_clean(&again);
}

/// The judge is not blind: the first plan (through the box) played on the changed terrain
/// fails `vtt verify --executed`.
#[test]
fn the_old_plan_executed_on_the_changed_terrain_is_refused_by_the_judge() {
    let dir = scratch("online_judge");
    let out = dir.join("out");
    let graph = online_graph(&dir, 1000.0, BOX);
    let o = launch(&graph, &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (ok, report) = verify_executed(&out);
    assert!(ok, "{report}");
    // The same record with every frame of version 1 said to run on version 2.
    let mut run = read_json(&out.join("executed.json"));
    let offline = offline_holes(&dir);
    let plan = read_json(&offline.join("plan.json"));
    let mut frames = plan["trajectory"]["frames"].as_array().unwrap().clone();
    for f in &mut frames {
        f["terrain_version"] = 1.into();
        f["terrain_in_force"] = 2.into();
    }
    run["frames"] = frames.into();
    std::fs::write(out.join("executed.json"), run.to_string()).unwrap();
    std::fs::copy(offline.join("lengths.csv"), out.join("executed.csv")).unwrap();
    let (ok, report) = verify_executed(&out);
    assert!(!ok, "the box is in the old path: {report}");
    let v: Value = serde_json::from_str(&report).unwrap();
    assert!(
        v["violations"]["step_started_on_old_terrain"].as_u64() >= Some(1),
        "{report}"
    );
    let geometric = [
        "ground_contact",
        "member_clearance",
        "node_clearance",
        "ground_node_off_terrain",
    ];
    assert!(
        geometric
            .iter()
            .any(|k| v["violations"][k].as_u64() > Some(0)),
        "{report}"
    );
}

/// A pit opened under the foot the robot is about to land, while it rolls that step: the
/// executor turns and rolls the step back to the polygon it left (never onto the pit), says
/// why, and goes on along the sequence planned from there; every frame verifies on the map
/// in force.
#[test]
fn a_pit_opened_under_the_landing_foot_mid_step_is_rolled_back_from() {
    let dir = scratch("online_rollback");
    let offline = offline_holes(&dir);
    let plan = read_json(&offline.join("plan.json"));
    let k = 4;
    let step: Vec<&Value> = (plan["trajectory"]["frames"].as_array().unwrap().iter())
        .filter(|f| f["step"] == k)
        .collect();
    let ground = |f: &Value| -> Vec<u64> {
        f["ground_nodes"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(Value::as_u64)
            .collect()
    };
    let (first, last) = (step[0], step[step.len() - 1]);
    let lands = *ground(last)
        .iter()
        .find(|g| !ground(first).contains(g))
        .unwrap();
    let foot = f64s(&last["nodes"][lands as usize]);
    let (t0, t1) = (first["t"].as_f64().unwrap(), last["t"].as_f64().unwrap());
    let pit = format!(
        "[[terrain.change]]\nat_s = {}\nkind = \"pit\"\ncenter = [{}, {}]\nsize = [0.8, 0.8]\nheight = 1.0\n",
        t0 + 0.1 * (t1 - t0),
        foot[0],
        foot[1]
    );
    // The foot lands 46 % into the step (11.5 s); the pit opens 10 % into it. At speed 10
    // the change may reach the executor 0.4 s of wall time late and still find the foot up.
    let out = dir.join("out");
    let o = launch(&online_graph(&dir, 10.0, &pit), &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let run = read_json(&out.join("executed.json"));
    assert_eq!(run["status"], "arrived", "{}", run["reason"]);
    let back = run["rollbacks"].as_array().unwrap();
    assert_eq!(back.len(), 1, "{back:?}");
    assert_eq!(back[0]["step"], k);
    assert!(back[0]["played"].as_u64() > Some(0), "{back:?}");
    assert!(
        back[0]["reason"]
            .as_str()
            .unwrap()
            .contains("ground_contact"),
        "{back:?}"
    );
    assert!(node_log(&out, "robot").contains("rolling back"));
    let t: Vec<f64> = (run["frames"].as_array().unwrap().iter())
        .map(|f| f["t"].as_f64().unwrap())
        .collect();
    assert!(
        t.windows(2).all(|w| w[1] > w[0]),
        "the robot's clock runs on"
    );
    let (ok, report) = verify_executed(&out);
    assert!(ok, "{report}");
    assert_clean(&out);
}

const BOX: &str = r#"
[[terrain.change]]
at_s = 2.0
kind = "box"
center = [9.0, 10.0]
size = [1.5, 3.0]
height = 0.8
"#;

/// With an executor and no change, the executed trajectory is the plan, and the plan is the
/// one made without an executor, bit for bit.
#[test]
fn with_no_change_the_executed_trajectory_is_the_plan() {
    let dir = scratch("online_still");
    let out = dir.join("out");
    let graph = online_graph(&dir, 1000.0, "");
    let o = launch(&graph, &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let offline = offline_holes(&dir);
    let plan = read_json(&out.join("plan.json"));
    let alone = read_json(&offline.join("plan.json"));
    assert_eq!(plan["sequence"], alone["sequence"]);
    assert_eq!(plan["trajectory"], alone["trajectory"]);
    let run = read_json(&out.join("executed.json"));
    assert_eq!(run["status"], "arrived");
    assert_eq!(run["switches"], serde_json::json!([]));
    assert_eq!(poses(&run["frames"]), poses(&plan["trajectory"]["frames"]));
    let lengths = std::fs::read_to_string(offline.join("lengths.csv")).unwrap();
    let executed = std::fs::read_to_string(out.join("executed.csv")).unwrap();
    let drop_step = |l: &str| {
        let mut v: Vec<&str> = l.split(',').collect();
        v.remove(1);
        v.join(",")
    };
    let executed: Vec<String> = executed.lines().skip(1).map(drop_step).collect();
    assert_eq!(executed, lengths.lines().skip(1).collect::<Vec<_>>());
    assert_clean(&out);
}

/// A pit opened across the whole field ahead of the robot: no way to the goal is left; the
/// robot stops on its polygon and the launch says where and why, with executed.json written
/// and verified.
#[test]
fn a_change_that_cuts_every_path_stops_the_robot_with_the_reason() {
    let dir = scratch("online_cut");
    let out = dir.join("out");
    let pit = "[[terrain.change]]\nat_s = 2.0\nkind = \"pit\"\ncenter = [14.0, 10.0]\nsize = [8.0, 24.0]\nheight = 3.0\n";
    let graph = online_graph(&dir, 200.0, pit);
    let o = launch(
        &graph,
        &out,
        &["--set", "node.planner.params.max_seconds=15"],
    );
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    let at = err
        .find("stopped at step ")
        .unwrap_or_else(|| panic!("{err}"));
    let k: u64 = err[at + 16..].split(' ').next().unwrap().parse().unwrap();
    assert!(
        err.contains("goal unreachable after the change at t=2."),
        "{err}"
    );
    let run = read_json(&out.join("executed.json"));
    assert_eq!(run["status"], "stopped", "{run:?}");
    // It stands on polygon k: every step before it made, none after.
    let frames = run["frames"].as_array().unwrap();
    assert_eq!(
        frames.last().unwrap()["step"].as_u64(),
        Some(k - 1),
        "{err}"
    );
    let (ok, report) = verify_executed(&out);
    assert!(ok, "{report}");
    assert_clean(&out);
}

/// A planner that does not read `state` (the Python example) never answers a terrain change:
/// the robot stands at its hold polygon for `wait_s`, then stops, saying why, its record
/// written and verified.
#[test]
fn a_robot_left_without_a_checked_step_stops_and_says_why() {
    let Some(bin) = python_with(&["iceoryx2", "numpy"]) else {
        return;
    };
    let dir = scratch("online_python");
    let text = std::fs::read_to_string(workspace().join("graphs/holes-python.toml")).unwrap();
    let mut graph: toml::Table = toml::from_str(&text).unwrap();
    let plugins = graph["plugins"].as_table().unwrap().clone();
    for (name, path) in plugins {
        let path = workspace().join("graphs").join(path.as_str().unwrap());
        graph["plugins"][&name] = toml::Value::String(path.display().to_string());
    }
    let extra = format!(
        "[[node]]\nid = \"robot\"\nplugin = \"executor-sim\"\nparams = {{ speed = 200.0, wait_s = 2.0 }}\n{BOX}"
    );
    let path = dir.join("graph.toml");
    std::fs::write(
        &path,
        format!("{}\n{extra}", toml::to_string(&graph).unwrap()),
    )
    .unwrap();
    let out = dir.join("out");
    let o = with_python(launch_command(&path, &out, &[]), &bin)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no step checked on terrain version 2 came (does the planner read `state`?)"),
        "{err}"
    );
    let run = read_json(&out.join("executed.json"));
    assert_eq!(run["status"], "stopped");
    let (ok, report) = verify_executed(&out);
    assert!(ok, "{report}");
    assert_clean(&out);
}

/// An ESRI ASCII grid of a gently rough 30 m x 20 m field at 0.25 m, with a 0.8 m box at
/// (9, 10) when `with_box`.
fn field_asc(with_box: bool) -> String {
    let (nx, ny, cell) = (121, 81, 0.25);
    let mut text = format!("ncols {nx}\nnrows {ny}\nxllcorner 0\nyllcorner 0\ncellsize {cell}\n");
    for row in 0..ny {
        let y = (ny - 1 - row) as f64 * cell;
        let line: Vec<String> = (0..nx)
            .map(|c| {
                let x = c as f64 * cell;
                let on_box = with_box && (x - 9.0).abs() <= 0.75 && (y - 10.0).abs() <= 1.5;
                let z = if on_box {
                    0.8
                } else {
                    0.03 * (1.3 * x).sin() * (0.9 * y).cos()
                };
                format!("{z:.4}")
            })
            .collect();
        text.push_str(&line.join(" "));
        text.push('\n');
    }
    text
}

/// The map file replaced on disk while the robot rolls (`watch = true`): the new file is the
/// next terrain version, planned around from where the robot stands, every executed frame
/// verified on the map in force.
#[test]
fn a_map_file_replaced_during_the_run_is_planned_around() {
    let dir = scratch("online_watch");
    let map = dir.join("field.asc");
    std::fs::write(&map, field_asc(false)).unwrap();
    let base = std::fs::read_to_string(workspace().join("graphs/holes.toml")).unwrap();
    let terrain = format!("file = {:?}\nwatch = true", map.display().to_string());
    let base = base.replace("generator = \"holes\"", &terrain);
    let graph = dir.join("graph.toml");
    let node = "[[node]]\nid = \"robot\"\nplugin = \"executor-sim\"\nparams = { speed = 50.0 }\n";
    std::fs::write(&graph, format!("{base}\n{node}")).unwrap();
    let out = dir.join("out");
    let mut child = launch_command(&graph, &out, &[]).spawn().unwrap();
    let started = std::time::Instant::now();
    while !node_log(&out, "planner").contains("sequence 1 ") {
        assert!(started.elapsed().as_secs() < 60, "no first sequence");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let staged = dir.join("field.asc.new");
    std::fs::write(&staged, field_asc(true)).unwrap();
    std::fs::rename(&staged, &map).unwrap();
    assert!(child.wait().unwrap().success());
    let terrain_log = node_log(&out, "terrain");
    assert!(
        terrain_log.contains("replaced, read again"),
        "{terrain_log}"
    );
    let plan = read_json(&out.join("plan.json"));
    assert!(
        plan["stats"]["online_replans"].as_u64() >= Some(1),
        "{}",
        plan["stats"]
    );
    let run = read_json(&out.join("executed.json"));
    assert_eq!(run["status"], "arrived");
    assert_eq!(run["terrain_versions"].as_array().unwrap().len(), 2);
    let (ok, report) = verify_executed(&out);
    assert!(ok, "{report}");
    assert_clean(&out);
}

/// The log of node `node` in `out` so far (empty before it exists).
fn node_log(out: &Path, node: &str) -> String {
    std::fs::read_to_string(out.join("logs").join(format!("{node}.log"))).unwrap_or_default()
}

/// Kills node `id` of `graphs/holes-online.toml` (robot at speed 50) once node `node`'s log
/// holds `text`; returns the launch's stderr and the out dir. The launch must fail.
fn kill_during_online(name: &str, id: &str, (node, text): (&str, &str)) -> (String, PathBuf) {
    let out = scratch(name).join("out");
    let graph = Path::new("graphs/holes-online.toml");
    let child = launch_command(graph, &out, &["--set", "node.robot.params.speed=50"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let launcher = child.id();
    let t = std::time::Instant::now();
    while !node_log(&out, node).contains(text) {
        assert!(t.elapsed().as_secs() < 60, "{name}: never ready");
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    let pid = node_pid(launcher, id).expect("the node runs");
    unsafe { libc::kill(pid as i32, libc::SIGKILL) };
    let o = child.wait_with_output().unwrap();
    assert!(!o.status.success());
    (String::from_utf8_lossy(&o.stderr).into_owned(), out)
}

/// The planner killed as the box comes (terrain version 2 published, the replan under way or
/// just sent): the launch names the planner, and the robot stops on a stable stance (a step
/// boundary), its record written and verified.
#[test]
fn a_planner_killed_during_a_replan_leaves_the_robot_standing() {
    let changed = ("terrain", "version 2");
    let (err, out) = kill_during_online("online_kill_planner", "planner", changed);
    assert!(err.contains("node `planner` (planner-prt) failed"), "{err}");
    let run = read_json(&out.join("executed.json"));
    assert_eq!(run["status"], "stopped", "{}", run["reason"]);
    let reason = run["reason"].as_str().unwrap();
    assert!(reason.contains("standing before step"), "{reason}");
    let (ok, report) = verify_executed(&out);
    assert!(ok, "{report}");
    assert_clean(&out);
}

/// The executor killed while it rolls: named like any node, nothing left behind.
#[test]
fn a_killed_executor_is_named() {
    let rolling = ("mpt", "steps,");
    let (err, out) = kill_during_online("online_kill_robot", "robot", rolling);
    assert!(err.contains("node `robot` (executor-sim) failed"), "{err}");
    assert_clean(&out);
}

/// A pit opened under a foot of the polygon after next while the robot is in the middle of a
/// step: the step is finished, the robot replans from where it lands, and no foot is ever set
/// in the pit.
#[test]
fn a_pit_opened_ahead_mid_step_is_never_stepped_into() {
    let dir = scratch("online_pit");
    let offline = offline_holes(&dir);
    let seq = read_json(&offline.join("sequence.json"));
    let feet = |i: usize| -> Vec<[f64; 3]> {
        serde_json::from_value(seq["sequence"][i]["feet"].clone()).unwrap()
    };
    // The foot S_3 lands on, which S_2 does not stand on.
    let (before, ahead) = (feet(2), feet(3));
    let new_foot = ahead.iter().find(|f| !before.contains(f)).unwrap();
    let c = [new_foot[0], new_foot[1]];
    // Step 1 rolls from t = 11.6 s to 23.2 s: the pit opens half way through it.
    let pit = format!(
        "[[terrain.change]]\nat_s = 17.0\nkind = \"pit\"\ncenter = [{}, {}]\nsize = [1.5, 1.5]\nheight = 1.0\n",
        c[0], c[1]
    );
    let graph = online_graph(&dir, 100.0, &pit);
    let out = dir.join("out");
    let o = launch(&graph, &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let run = read_json(&out.join("executed.json"));
    assert_eq!(run["status"], "arrived");
    assert_eq!(run["terrain_versions"][1]["hold_index"].as_u64(), Some(2));
    let planner = node_log(&out, "planner");
    assert!(
        planner.contains("polygon 3 of S") && planner.contains("no longer holds"),
        "{planner}"
    );
    let in_pit = |p: &Value| {
        (p[0].as_f64().unwrap() - c[0]).abs() <= 0.75
            && (p[1].as_f64().unwrap() - c[1]).abs() <= 0.75
    };
    for f in run["frames"].as_array().unwrap() {
        for g in f["ground_nodes"].as_array().unwrap() {
            let node = &f["nodes"][g.as_u64().unwrap() as usize];
            assert!(!in_pit(node), "a foot in the pit at t = {}: {node}", f["t"]);
        }
    }
    let (ok, report) = verify_executed(&out);
    assert!(ok, "{report}");
    assert_clean(&out);
}

/// Every Rust planner replans from the stance through the same session: the best-first
/// baseline and the template planner as well as PRT.
#[test]
fn the_other_planners_replan_from_the_stance_too() {
    for planner in ["planner-astar", "planner-greedy"] {
        let out = scratch(&format!("online_{planner}")).join("out");
        let set = format!("node.planner.plugin={planner}");
        let speed = "node.robot.params.speed=200";
        let o = launch(
            Path::new("graphs/holes-online.toml"),
            &out,
            &["--set", &set, "--set", speed],
        );
        assert!(
            o.status.success(),
            "{planner}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let plan = read_json(&out.join("plan.json"));
        assert_eq!(
            plan["stats"]["terrain_versions"],
            serde_json::json!([1, 2]),
            "{planner}"
        );
        let run = read_json(&out.join("executed.json"));
        assert_eq!(
            (
                run["status"].as_str(),
                run["switches"].as_array().map(Vec::len)
            ),
            (Some("arrived"), Some(1)),
            "{planner}"
        );
        let (ok, report) = verify_executed(&out);
        assert!(ok, "{planner}: {report}");
        assert_clean(&out);
    }
}
