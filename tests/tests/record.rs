//! `vtt launch --record` end to end: a real launch of the holes graph recorded into MCAP, read
//! back with the `mcap` crate, `vtt record inspect` and the Python example (the `mcap` package
//! from PyPI: `.ci/run` installs it and points `VTT_MCAP_PYTHON` at its Python with
//! `VTT_REQUIRE_MCAP=1`; without it the Python part says so and does not run).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use vtt_schemas::layout::values_from;
use vtt_schemas::{TerrainMeshHeader, TerrainVertex, TrajectoryFrame};
use vtt_tests::*;

fn holes() -> PathBuf {
    workspace().join("graphs/holes.toml")
}

/// Every message of a recording by topic, and its attachments by name.
type Recording = (BTreeMap<String, Vec<Vec<u8>>>, BTreeMap<String, Vec<u8>>);

fn read_recording(path: &Path) -> Recording {
    let bytes = std::fs::read(path).unwrap();
    let mut messages: BTreeMap<String, Vec<Vec<u8>>> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert_eq!(m.channel.message_encoding, "vtt.repr-c");
        messages
            .entry(m.channel.topic.clone())
            .or_default()
            .push(m.data.to_vec());
    }
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    let attachments = (summary.attachment_indexes.iter())
        .map(|i| {
            let a = mcap::read::attachment(&bytes, i).unwrap();
            (a.name, a.data.to_vec())
        })
        .collect();
    (messages, attachments)
}

/// The out dir of one recorded launch of holes, shared by the tests of this file.
fn recorded_holes() -> &'static Path {
    static OUT: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    OUT.get_or_init(|| {
        let out = scratch("record-holes");
        let o = launch(&holes(), &out, &["--record"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    })
}

/// A plan without its timings.
fn untimed(mut plan: serde_json::Value) -> serde_json::Value {
    let stats = plan["stats"].as_object_mut().unwrap();
    stats.remove("mpt_s");
    plan
}

fn replay(file: &Path, out: &Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "replay",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(extra);
    let o = run_vtt(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_clean(out);
    read_json(&out.join("summary.json"))
}

#[test]
fn replaying_mpt_alone_against_the_recorded_sequence_gives_the_same_plan() {
    let out = recorded_holes();
    let again = scratch("record-replay-mpt");
    let summary = replay(&out.join("messages.mcap"), &again, &["--live", "mpt"]);
    let nodes: Vec<&String> = summary["nodes"].as_object().unwrap().keys().collect();
    assert_eq!(
        nodes,
        ["mpt", "statics"],
        "only MPT and the statics server run"
    );
    let played = &summary["replay"]["played"];
    assert_eq!(played["terrain/vertices"], 1);
    let plan = read_json(&out.join("plan.json"));
    let sequence = plan["sequence"].as_array().unwrap().len();
    assert_eq!(played["planner/sequence"].as_u64(), Some(sequence as u64));
    assert_eq!(untimed(read_json(&again.join("plan.json"))), untimed(plan));
}

#[test]
fn another_planner_plans_against_the_terrain_recorded_with_prt() {
    let out = recorded_holes();
    let again = scratch("record-replay-astar");
    let astar = "node.planner.plugin=\"planner-astar\"";
    let summary = replay(
        &out.join("messages.mcap"),
        &again,
        &["--live", "planner,mpt", "--set", astar],
    );
    assert_eq!(summary["nodes"]["planner"]["plugin"], "planner-astar");
    assert!(
        summary["nodes"].get("terrain").is_none(),
        "the terrain is played, not made"
    );
    // The played terrain node wrote its terrain.obj in the recorded run only.
    std::fs::copy(out.join("terrain.obj"), again.join("terrain.obj")).unwrap();
    let v = run_vtt(&["verify", again.to_str().unwrap()]);
    assert!(v.status.success(), "{}", String::from_utf8_lossy(&v.stdout));
    let bad = run_vtt(&[
        "replay",
        out.join("messages.mcap").to_str().unwrap(),
        "--live",
        "nosuch",
    ]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("no node `nosuch`"));
}

/// A recording with one message cut short (a damaged file): the replay fails as soon as the
/// player meets it, naming the message and why, instead of leaving MPT to wait for a sequence
/// that never completes.
#[test]
fn a_replay_whose_message_cannot_be_played_fails_naming_it() {
    let bytes = std::fs::read(recorded_holes().join("messages.mcap")).unwrap();
    let dir = scratch("record-cut-message");
    let cut = dir.join("cut.mcap");
    let file = std::io::BufWriter::new(std::fs::File::create(&cut).unwrap());
    let mut w = mcap::Writer::new(file).unwrap();
    let mut sequence = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let mut m = m.unwrap();
        if m.channel.topic == "planner/sequence" {
            sequence += 1;
            if sequence == 3 {
                m.data = m.data[..m.data.len() - 8].to_vec().into();
            }
        }
        w.write(&m).unwrap();
    }
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    for i in &summary.attachment_indexes {
        w.attach(&mcap::read::attachment(&bytes, i).unwrap())
            .unwrap();
    }
    w.finish().unwrap();
    drop(w);
    let again = dir.join("out");
    let (file, out) = (cut.to_str().unwrap(), again.to_str().unwrap());
    let o = run_vtt(&["replay", file, "--live", "mpt", "--out", out, "--quiet"]);
    assert_eq!(o.status.code(), Some(1));
    let s = read_json(&again.join("summary.json"));
    let error = s["error"].as_str().unwrap();
    assert!(
        error.starts_with("the playback stopped early: recorded message 3 of `planner/sequence`")
            && error.contains("bytes are not a whole message"),
        "{error}"
    );
    assert_eq!(s["failed_node"], serde_json::Value::Null, "no node failed");
    assert_eq!(s["replay"]["played"]["planner/sequence"], 2);
    assert_clean(&again);
}

#[test]
fn a_recorded_launch_holds_every_message_the_plan_was_made_of() {
    let out = recorded_holes();
    let summary = read_json(&out.join("summary.json"));
    let rec = &summary["record"];
    assert_eq!(rec["error"], serde_json::Value::Null);
    assert_eq!(rec["possibly_lost"], serde_json::json!([]));
    let (messages, attachments) = read_recording(&out.join("messages.mcap"));
    let plan = read_json(&out.join("plan.json"));

    let frames: Vec<TrajectoryFrame> = (messages["mpt/trajectory"].iter())
        .flat_map(|b| values_from(b).unwrap())
        .collect();
    let planned = plan["trajectory"]["frames"].as_array().unwrap();
    assert_eq!(frames.len(), planned.len());
    for (f, p) in frames.iter().zip(planned) {
        assert_eq!(f.t, p["t"].as_f64().unwrap());
        for (node, xyz) in f.pose.nodes.iter().zip(p["nodes"].as_array().unwrap()) {
            assert_eq!(
                node.as_slice(),
                f64s(xyz).as_slice(),
                "frame at t = {}",
                f.t
            );
        }
    }
    assert_eq!(frames.last().unwrap().last, 1, "the last frame is marked");
    let sequence = plan["sequence"].as_array().unwrap().len();
    assert_eq!(messages["planner/sequence"].len(), sequence);
    assert_eq!(
        messages["planner/tree"].len() as u64,
        plan["stats"]["tree_size"].as_u64().unwrap()
    );

    let mesh = &messages["terrain/vertices"];
    assert_eq!(mesh.len(), 1);
    let (head, items) = mesh[0].split_at(size_of::<TerrainMeshHeader>());
    let header: TerrainMeshHeader = values_from(head).unwrap()[0];
    let vertices: Vec<TerrainVertex> = values_from(items).unwrap();
    assert_eq!(vertices.len(), header.vertex_count as usize);
    assert!(vertices
        .iter()
        .all(|v| v.p[0] >= header.bounds_min[0] && v.p[0] <= header.bounds_max[0]));

    let graph = std::fs::read(out.join("graph.toml")).unwrap();
    assert_eq!(
        attachments["graph.toml"], graph,
        "the effective graph is attached"
    );
    let counts: u64 = messages.values().map(|m| m.len() as u64).sum();
    assert_eq!(rec["messages"].as_u64(), Some(counts));

    let inspect = run_vtt(&[
        "record",
        "inspect",
        out.join("messages.mcap").to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&inspect.stdout);
    assert!(inspect.status.success(), "{text}");
    let line = text
        .lines()
        .find(|l| l.starts_with("mpt/trajectory"))
        .expect(&text);
    assert!(
        line.contains("vtt::TrajectoryFrame") && line.contains(&format!(" {} ", frames.len())),
        "{line}"
    );
    assert!(
        text.contains("attachment graph.toml") && text.trim_end().ends_with("complete"),
        "{text}"
    );

    let json = run_vtt(&[
        "record",
        "inspect",
        "--json",
        out.join("messages.mcap").to_str().unwrap(),
    ]);
    let json: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    let channels = json["channels"].as_object().unwrap();
    let trajectory = channels
        .values()
        .find(|c| c["topic"] == "mpt/trajectory")
        .unwrap();
    assert_eq!(trajectory["messages"].as_u64(), Some(frames.len() as u64));
    assert_eq!(trajectory["producer"], "mpt");
    assert_eq!(json["cut_off"], serde_json::Value::Null);

    python_reads(&out.join("messages.mcap"), &frames);
}

/// The Python example reads the recording as the Rust reader does, or says why it cannot run.
fn python_reads(file: &Path, frames: &[TrajectoryFrame]) {
    let python = std::env::var("VTT_MCAP_PYTHON").unwrap_or_else(|_| "python3".into());
    let script = workspace().join("examples/python/read_recording.py");
    // Not installed is a Python that cannot import `mcap`; a reader that runs and fails is a
    // failure, whatever is installed.
    let probe = Command::new(&python).args(["-c", "import mcap"]).output();
    if !probe.as_ref().is_ok_and(|o| o.status.success()) {
        let why = format!("{python} cannot import mcap: {probe:?}");
        assert!(!required("VTT_REQUIRE_MCAP"), "{why}");
        eprintln!("{why}: the Python reader part was NOT run (pip install mcap)");
        return;
    }
    let o = Command::new(&python)
        .arg(&script)
        .arg(file)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{python} {} exited with {}: {}",
        script.display(),
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains(&format!("mpt/trajectory {}", frames.len())),
        "{text}"
    );
    let f = &frames[0];
    let [x, y, z] = f.pose.nodes[0];
    let first = format!("t={:.3} s node0=({x:.6}, {y:.6}, {z:.6}) m", f.t);
    assert!(text.contains(&first), "{first} not in\n{text}");
}

/// Messages readable from the file as it is now (0 when there is none yet).
fn whole_messages(file: &Path) -> usize {
    let bytes = std::fs::read(file).unwrap_or_default();
    let options = mcap::read::Options::IgnoreEndMagic.into();
    let Ok(records) = mcap::read::ChunkFlattener::new_with_options(&bytes, options) else {
        return 0;
    };
    let records = records.map_while(Result::ok);
    records
        .filter(|r| matches!(r, mcap::records::Record::Message { .. }))
        .count()
}

#[test]
fn a_recording_cut_off_by_a_kill_is_read_up_to_its_last_chunk() {
    let out = scratch("record-killed");
    // The graph's switch this time, not the flag.
    let mut launcher = launch_command(&holes(), &out, &["--set", "record.enabled=true"])
        .spawn()
        .unwrap();
    let file = out.join("messages.mcap");
    let deadline = Instant::now() + Duration::from_secs(60);
    // Killed once the terrain mesh is in the file (it fills the first chunk), mid-plan.
    while whole_messages(&file) < 2 {
        assert!(Instant::now() < deadline, "the mesh never reached the file");
        assert!(
            launcher.try_wait().unwrap().is_none(),
            "the launch ended before the kill"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    launcher.kill().unwrap();
    launcher.wait().unwrap();
    let o = run_vtt(&["record", "inspect", file.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(text.contains("cut off"), "{text}");
    let vertices = text
        .lines()
        .find(|l| l.starts_with("terrain/vertices"))
        .expect(&text);
    assert!(vertices.contains(" 1 "), "{vertices}");
}
