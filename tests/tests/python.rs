//! The Python SDK's message classes (`runtime/python/vtt_node/messages.py`) are generated from
//! the Rust types, never edited, and lay every message out as the Rust types do: size,
//! alignment and each field's offset and size, read from Python's own `ctypes`.

use std::process::Command;

use vtt_tests::*;

fn messages_py() -> std::path::PathBuf {
    workspace().join("runtime/python/vtt_node/messages.py")
}

#[test]
fn the_shipped_python_messages_are_the_generated_ones() {
    let o = run_vtt(&["schemas", "--python"]);
    assert!(o.status.success());
    let shipped = std::fs::read_to_string(messages_py()).unwrap();
    assert!(
        String::from_utf8_lossy(&o.stdout) == shipped,
        "runtime/python/vtt_node/messages.py differs from the Rust types: run `vtt schemas --python > runtime/python/vtt_node/messages.py`"
    );
}

/// Every structure of the module as JSON: type name, size, alignment, fields.
const CTYPES_LAYOUTS: &str = r#"
import ctypes, importlib.util, json, sys
spec = importlib.util.spec_from_file_location("messages", sys.argv[1])
m = importlib.util.module_from_spec(spec); spec.loader.exec_module(m)
out = []
for c in vars(m).values():
    if isinstance(c, type) and issubclass(c, ctypes.Structure) and c is not ctypes.Structure:
        fields = [{"name": n, "offset": getattr(c, n).offset, "size": getattr(c, n).size}
                  for n, _ in c._fields_]
        out.append({"type_name": c.type_name(), "size": ctypes.sizeof(c),
                    "align": ctypes.alignment(c), "fields": fields})
print(json.dumps(out))
"#;

#[test]
fn python_ctypes_lay_every_message_out_as_rust_does() {
    if !python3_runs("the ctypes layout test") {
        return;
    }
    let o = Command::new("python3")
        .args(["-c", CTYPES_LAYOUTS])
        .arg(messages_py())
        .output()
        .expect("python3 (its standard library has ctypes)");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let python: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rust = run_vtt(&["schemas"]);
    let mut rust: serde_json::Value = serde_json::from_slice(&rust.stdout).unwrap();
    for layout in rust.as_array_mut().unwrap() {
        for f in layout["fields"].as_array_mut().unwrap() {
            f.as_object_mut().unwrap().remove("ty");
        }
    }
    assert_eq!(python, rust);
    assert_eq!(rust.as_array().unwrap().len(), 14, "every wire type");
}

/// The directory of a Python that runs the Python nodes (iceoryx2's bindings), or `None`
/// after saying why they do not run.
fn iceoryx2_python() -> Option<String> {
    python_with(&["iceoryx2"])
}

/// `vtt launch GRAPH` with `bin` first on PATH (a script's `#!/usr/bin/env python3` finds
/// that Python).
fn python_launch(bin: &str, graph: &std::path::Path, out: &std::path::Path) -> Command {
    with_python(launch_command(graph, out, &[]), bin)
}

/// [`python_launch`] of the Python-listener graph.
fn listener_launch(bin: &str, out: &std::path::Path) -> Command {
    python_launch(
        bin,
        &workspace().join("graphs/holes-listener-python.toml"),
        out,
    )
}

#[test]
fn a_python_listener_hears_the_whole_plan() {
    let Some(bin) = iceoryx2_python() else { return };
    let out = scratch("python-listener");
    let o = listener_launch(&bin, &out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let heard = read_json(&out.join("listener-python.json"));
    let plan = read_json(&out.join("plan.json"));
    let frames = plan["trajectory"]["frames"].as_array().unwrap();
    assert_eq!(heard["trajectory"].as_u64(), Some(frames.len() as u64));
    assert_eq!(heard["last_t"], frames.last().unwrap()["t"]);
    let sequence = plan["sequence"].as_array().unwrap().len() as u64;
    assert_eq!(heard["sequence"].as_u64(), Some(sequence));
    assert_eq!(heard["tree"], plan["stats"]["tree_size"]);
    let summary = read_json(&out.join("summary.json"));
    let node = &summary["nodes"]["listen"];
    assert_eq!(node["exit_code"], 0);
    let total = frames.len() as u64 + sequence + plan["stats"]["tree_size"].as_u64().unwrap();
    assert_eq!(
        node["msgs_in"].as_u64(),
        Some(total),
        "its counters reached the launcher"
    );
    assert_clean(&out);
}

#[test]
fn a_killed_python_node_is_named_like_any_other() {
    let Some(bin) = iceoryx2_python() else { return };
    let out = scratch("python-killed");
    let mut launcher = listener_launch(&bin, &out).spawn().unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
    let pid = loop {
        if let Some(p) = node_pid(launcher.id(), "listen") {
            break p;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "the listener never started"
        );
        std::thread::sleep(std::time::Duration::from_millis(2));
    };
    unsafe { libc::kill(pid as i32, libc::SIGKILL) };
    assert!(!launcher.wait().unwrap().success(), "the launch failed");
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(summary["failed_node"], "listen");
    let error = summary["error"].as_str().unwrap();
    assert!(
        error.contains("node `listen` (listener-python) failed"),
        "{error}"
    );
    assert_clean(&out);
}

#[test]
fn a_python_client_asks_the_real_statics_server() {
    let Some(bin) = iceoryx2_python() else { return };
    let dir = scratch("python-statics");
    let graph = dir.join("graph.toml");
    let probe = workspace().join("examples/python/statics_probe.py");
    let text = format!(
        "[terrain]\ngenerator = \"flat\"\n\n[[node]]\nid = \"statics\"\nplugin = \"statics-socp\"\n\n[[node]]\nid = \"probe\"\nplugin = \"statics-probe-python\"\nexec = \"{}\"\nparams = {{ burst = 200 }}\n",
        probe.display()
    );
    std::fs::write(&graph, text).unwrap();
    let out = dir.join("out");
    let o = python_launch(&bin, &graph, &out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r = read_json(&out.join("statics-probe-python.json"));
    assert_eq!(r["status"], 0, "the nominal pose stands");
    // REFERENCE.md: W = 30 kg x 9.81 m/s^2; three vertical reactions of W/3, the six side
    // members at -30.037 N and the top face's three at +10.012 N.
    let weight = 30.0 * 9.81;
    for reaction in r["reactions"].as_array().unwrap().iter().take(3) {
        let z = reaction[2].as_f64().unwrap();
        assert!(
            (z - weight / 3.0).abs() < 1e-4 * weight,
            "normal reaction {z} N"
        );
    }
    let mut forces: Vec<f64> = (r["member_forces"].as_array().unwrap().iter())
        .map(|f| f.as_f64().unwrap())
        .collect();
    forces.sort_by(f64::total_cmp);
    assert!(
        forces[..6].iter().all(|f| (f + 30.037).abs() < 1e-3),
        "{forces:?}"
    );
    assert!(
        forces[9..].iter().all(|f| (f - 10.012).abs() < 1e-3),
        "{forces:?}"
    );
    assert_eq!(r["round_trip_us"]["n"], 200);
    assert_clean(&out);
}

#[test]
fn the_python_page_shows_the_tested_examples() {
    let page = std::fs::read_to_string(workspace().join("docs/python-nodes.md")).unwrap();
    for file in ["listener.py", "planner_greedy.py"] {
        let path = workspace().join("examples/python").join(file);
        let block = format!("```python\n{}```\n", std::fs::read_to_string(path).unwrap());
        assert!(
            page.contains(&block),
            "docs/python-nodes.md must show examples/python/{file} as it is"
        );
    }
}

/// The constraints among the feet alone (those whose gradient is zero at every free node)
/// that the four-foot stance of the roll from `before` (on `under`) onto the polygon of
/// `feet` and `nodes` violates: the Rust planners' rule for a roll MPT can execute.
fn feet_only_violations(
    robot: &vtt_robot::Robot,
    cons: &vtt_robot::ConstraintsConfig,
    before: &[glam::DVec3],
    under: &[usize],
    feet: &[glam::DVec3],
    nodes: &[usize],
) -> Vec<(&'static str, usize)> {
    let k = nodes
        .iter()
        .position(|n| !under.contains(n))
        .expect("one node lands");
    let mut stance = before.to_vec();
    stance[nodes[k]] = feet[k];
    let ground: Vec<usize> = under.iter().copied().chain([nodes[k]]).collect();
    let n = robot.n();
    let free: Vec<usize> = (0..n).filter(|i| !ground.contains(i)).collect();
    let at_free = |m: &vtt_robot::constraints::Margin| {
        free.iter()
            .any(|&f| (0..3).any(|c| m.grad[c * n + f] != 0.0))
    };
    vtt_robot::constraints::geometric_margins(robot, cons, &stance, &ground, None)
        .into_iter()
        .filter(|m| m.violated() && !at_free(m))
        .map(|m| (m.kind.name(), m.index))
        .collect()
}

/// The Python planner's graph plans holes; see [`python_plan_holds`].
#[test]
fn the_python_planner_plans_holes_and_its_poses_hold_in_the_rust_model() {
    let Some(bin) = python_with(&["iceoryx2", "numpy"]) else {
        return;
    };
    let out = scratch("python-planner");
    let graph = workspace().join("graphs/holes-python.toml");
    let sequence = python_plan_holds(&bin, &graph, &out);
    assert!(sequence > 10, "holes is 24 m across");
}

/// The Python planner in the terrain suite's wall-gap graph (its terrain, plan and limits in
/// `graphs/holes-python.toml`): a 1.5 m wall whose gap is off the straight line, where a
/// roll's four-foot stance rules out pivots that no pose of either polygon shows.
#[test]
fn the_python_planner_finds_the_gap_in_the_wall() {
    let Some(bin) = python_with(&["iceoryx2", "numpy"]) else {
        return;
    };
    let dir = scratch("python-planner-wall-gap");
    let read = |g: &str| -> toml::Table {
        let text = std::fs::read_to_string(workspace().join("graphs").join(g)).unwrap();
        toml::from_str(&text).unwrap()
    };
    let (mut graph, wall) = (read("holes-python.toml"), read("wall-gap.toml"));
    for section in ["robot", "constraints", "terrain", "plan"] {
        graph.insert(section.into(), wall[section].clone());
    }
    let plugins = graph["plugins"].as_table().unwrap().clone();
    for (name, path) in plugins {
        let path = workspace().join("graphs").join(path.as_str().unwrap());
        graph["plugins"][&name] = toml::Value::String(path.display().to_string());
    }
    let path = dir.join("wall-gap-python.toml");
    std::fs::write(&path, toml::to_string(&graph).unwrap()).unwrap();
    python_plan_holds(&bin, &path, &dir.join("out"));
}

/// Launches `graph` (its planner the Python one) into `out` and checks the plan: it passes
/// `vtt verify`, and every pose of its sequence holds in the Rust robot model: FindPose's
/// pose on its feet, inside every geometric constraint (the exact member clearance included,
/// where Python samples), standing in Rust's statics within the planner's friction limit, and
/// each roll's four-foot stance within the constraints among the feet. Returns the length
/// of the sequence.
fn python_plan_holds(bin: &str, graph: &std::path::Path, out: &std::path::Path) -> usize {
    use glam::DVec3;
    use vtt_robot::constraints::geometric_margins;
    use vtt_robot::{ConstraintsConfig, Robot, RobotConfig};
    use vtt_statics::{FrictionModel, StaticsProblem, StaticsSolver};

    let o = python_launch(bin, graph, out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v = run_vtt(&[
        "verify",
        &out.display().to_string(),
        "--graph",
        &graph.display().to_string(),
    ]);
    let report = String::from_utf8_lossy(&v.stdout);
    assert!(
        v.status.success() && report.contains("0 violation(s)"),
        "{report}"
    );
    let seq = read_json(&out.join("sequence.json"));
    assert_eq!(seq["planner"], "planner-greedy-python");
    let plan = read_json(&out.join("plan.json"));
    let sequence = seq["sequence"].as_array().unwrap();
    assert_eq!(plan["sequence"].as_array().unwrap().len(), sequence.len());

    let sections: toml::Table = toml::from_str(&std::fs::read_to_string(graph).unwrap()).unwrap();
    let robot_cfg: RobotConfig = sections["robot"].clone().try_into().unwrap();
    let robot = Robot::new(&robot_cfg).unwrap();
    let cons: ConstraintsConfig = sections["constraints"].clone().try_into().unwrap();
    let mesh = vtt_terrain::load::load(
        &out.join("terrain.obj"),
        &vtt_terrain::load::MapOptions::default(),
    )
    .unwrap();
    let terrain = vtt_terrain::TerrainQuery::new(mesh).unwrap();
    let statics = StaticsSolver::new(robot.clone(), cons.clone(), FrictionModel::Cone);
    let v3 = |v: &serde_json::Value| DVec3::from_slice(&f64s(v));
    let mut prev: Option<(Vec<DVec3>, Vec<usize>)> = None;
    for (k, p) in sequence.iter().enumerate() {
        let feet: Vec<DVec3> = p["feet"].as_array().unwrap().iter().map(v3).collect();
        let pose: Vec<DVec3> = p["pose"].as_array().unwrap().iter().map(v3).collect();
        let nodes: Vec<usize> = (p["ground_nodes"].as_array().unwrap().iter())
            .map(|n| n.as_u64().unwrap() as usize)
            .collect();
        let rust = vtt_robot::polygon::find_pose(
            &robot,
            &[feet[0], feet[1], feet[2]],
            &[nodes[0], nodes[1], nodes[2]],
        );
        let apart = rust
            .iter()
            .zip(&pose)
            .map(|(a, b)| a.distance(*b))
            .fold(0.0, f64::max);
        assert!(apart < 1e-6, "polygon {k}: FindPose differs by {apart} m");
        let violated: Vec<_> = geometric_margins(&robot, &cons, &pose, &nodes, Some(&terrain))
            .into_iter()
            .filter(|m| m.violated())
            .map(|m| (m.kind.name(), m.index, m.value))
            .collect();
        assert!(violated.is_empty(), "polygon {k}: {violated:?}");
        let normals = terrain.normals_under(&pose, &nodes).unwrap();
        let r = statics
            .solve(&StaticsProblem {
                pose: pose.clone(),
                ground: nodes.clone(),
                normals,
                mu: cons.mu,
            })
            .unwrap();
        assert!(r.feasible(), "polygon {k}: {:?}", r.infeasible);
        assert!(r.max_friction_ratio() <= 0.9 + 1e-9, "polygon {k}");
        if let Some((before, under)) = &prev {
            let blocked = feet_only_violations(&robot, &cons, before, under, &feet, &nodes);
            assert!(blocked.is_empty(), "the roll into polygon {k}: {blocked:?}");
        }
        prev = Some((pose, nodes));
    }
    assert_clean(out);
    sequence.len()
}

/// `vtt check` reads the Python planner's ports and params from its `--describe`, as it does
/// a Rust plugin's, with no transport installed: the graph checks, a param it does not
/// declare is refused by name.
#[test]
fn vtt_check_reads_the_python_planner_through_describe() {
    if !python3_runs("vtt check of the Python planner") {
        return;
    }
    let graph = workspace().join("graphs/holes-python.toml");
    let g = graph.display().to_string();
    let o = run_vtt(&["check", &g]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ok = String::from_utf8_lossy(&o.stdout);
    assert!(ok.contains("planner=planner-greedy-python"), "{ok}");
    let o = run_vtt(&["check", &g, "--set", "node.planner.params.max_iteration=3"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("plugin planner-greedy-python has no param `max_iteration`"),
        "{err}"
    );
}
