//! `vtt bench` end to end on real cases (holes and spikes, seed 1, TC on and off): the JSON
//! fields and the OMPL benchmark logs are contracts that scripts and Planner Arena read; the
//! logs are loaded with OMPL's own `ompl_benchmark_statistics` when it is installed (CI
//! installs OMPL from PyPI and sets `VTT_REQUIRE_OMPL=1`).

use vtt_tests::*;

/// `vtt bench ARGS...`, which must succeed: its standard output.
fn bench_ok(args: &[&str]) -> String {
    let o = run_vtt(&[&["bench"], args].concat());
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    stdout
}

#[test]
fn bench_writes_the_json_and_ompl_log_contracts() {
    let dir = scratch("bench_contract");
    let (json, log) = (dir.join("bench.json"), dir.join("bench.log"));
    let stdout = bench_ok(&[
        "--envs",
        "holes,spikes",
        "--seeds",
        "1",
        "--tc",
        "both",
        "--json",
        json.to_str().unwrap(),
        "--ompl-log",
        log.to_str().unwrap(),
        "--out",
        dir.join("cases").to_str().unwrap(),
    ]);
    for line in [
        "success 4/4 (100%), zero violations 4/4",
        "in-process plan the same as the graph's: 4/4",
        "process graph / in-process: median",
        "Means [95% bootstrap CI] of the planned cases",
        "holes TC on / off (1 pairs): PRT statics calls ",
    ] {
        assert!(stdout.contains(line), "no `{line}` in {stdout}");
    }

    let doc = read_json(&json);
    assert!(doc["machine"].as_str().is_some_and(|m| m.contains("cores")));
    assert_eq!(doc["load"], 0, "no load unless asked");
    let cases = doc["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 4);
    for c in cases {
        let env = c["env"].as_str().unwrap();
        assert!(env == "holes" || env == "spikes", "{c}");
        assert_eq!(c["inprocess_plan"], "same", "{c}");
        assert_eq!(c["seed"], 1);
        assert!(c["tc"].is_boolean());
        assert_eq!(c["planner"], "planner-prt");
        assert_eq!(c["success"], true);
        assert_eq!(c["violations"], 0);
        for f in ["prt_s", "mpt_s", "wall_s", "inprocess_s"] {
            let s = c[f].as_f64().unwrap_or_else(|| panic!("{f}: {c}"));
            assert!(s > 0.0 && s < 60.0, "{f} = {s}");
        }
        // The end-to-end wall time holds both stages.
        assert!(
            c["wall_s"].as_f64()
                > Some(c["prt_s"].as_f64().unwrap() + c["mpt_s"].as_f64().unwrap())
        );
        for f in [
            "tree_size",
            "steps",
            "revisions",
            "prt_statics_calls",
            "prt_iterations",
            "statics_round_trips",
        ] {
            assert!(c[f].is_u64(), "{f}: {c}");
        }
        assert!(
            c["steps"].as_u64().unwrap() >= 10,
            "24 m at about 1 m a step"
        );
        assert!(c["tree_size"].as_u64() > c["steps"].as_u64());
        // The case's own outputs agree with its row.
        let out = dir.join("cases").join(format!(
            "{env}-{}-1",
            if c["tc"] == true { "tc" } else { "no-tc" }
        ));
        let plan = read_json(&out.join("plan.json"));
        assert_eq!(plan["stats"]["steps"], c["steps"]);
        let seq = read_json(&out.join("sequence.json"));
        assert_eq!(seq["statics_calls"], c["prt_statics_calls"]);
        let trips = seq["statics_round_trips"].as_u64().unwrap()
            + plan["stats"]["statics_round_trips"].as_u64().unwrap();
        assert_eq!(c["statics_round_trips"], trips);
        // The in-process run wrote the same plan beside it.
        let mine = read_json(&out.join("inprocess/plan.json"));
        assert_eq!(mine["trajectory"], plan["trajectory"]);
    }
    // Several environments: one log per environment (OMPL reads one experiment a file).
    assert!(!log.exists());
    let logs = [dir.join("bench-holes.log"), dir.join("bench-spikes.log")];
    for (env, path) in ["holes", "spikes"].iter().zip(&logs) {
        assert_ompl_log(&std::fs::read_to_string(path).unwrap(), env);
    }
    load_with_ompl(&logs, &dir.join("ompl.db"));
}

/// Loads the logs with OMPL's own reader and checks what it stored: one experiment per
/// environment, each with both planner configurations and one run each.
fn load_with_ompl(logs: &[std::path::PathBuf], db: &std::path::Path) {
    let tool = "ompl_benchmark_statistics";
    let mut cmd = std::process::Command::new(tool);
    cmd.arg("-d").arg(db).args(logs);
    let out = match cmd.output() {
        Ok(o) => o,
        Err(e) if required("VTT_REQUIRE_OMPL") => {
            panic!("{tool} is required (VTT_REQUIRE_OMPL) but cannot run: {e}")
        }
        Err(e) => {
            eprintln!("{tool} not run ({e}): the logs were checked against the format only");
            return;
        }
    };
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let query = "import sqlite3, sys; c = sqlite3.connect(sys.argv[1]); print(sorted(c.execute(\
        'select e.name, p.name, count(*) from runs r join experiments e on r.experimentid = e.id \
        join plannerConfigs p on r.plannerid = p.id group by 1, 2').fetchall()))";
    let rows = std::process::Command::new("python3")
        .args(["-c", query])
        .arg(db)
        .output()
        .expect("python3 reads the OMPL database");
    assert_eq!(
        String::from_utf8_lossy(&rows.stdout).trim(),
        "[('vtt-holes', 'planner-prt', 1), ('vtt-holes', 'planner-prt-no-tc', 1), \
         ('vtt-spikes', 'planner-prt', 1), ('vtt-spikes', 'planner-prt-no-tc', 1)]",
        "{}",
        String::from_utf8_lossy(&rows.stderr)
    );
}

/// The log follows OMPL's benchmark format (what `ompl_benchmark_statistics` parses): one
/// experiment, then per planner its properties and one `;`-separated value per property on
/// each run line, closed by `.`.
fn assert_ompl_log(text: &str, env: &str) {
    let mut lines = text.lines();
    let mut next = || lines.next().expect("log ends early");
    assert_eq!(next(), format!("Experiment vtt-{env}"));
    assert!(next().starts_with("Running on "));
    assert!(next().starts_with("Starting at "));
    assert_eq!(next(), "<<<|");
    assert!(next().contains("cores"));
    assert_eq!(next(), "|>>>");
    assert_eq!(next(), "0 is the random seed");
    assert_eq!(next(), "0 seconds per run");
    assert_eq!(next(), "0 MB per run");
    assert_eq!(next(), "1 runs per planner");
    assert!(next().ends_with(" seconds spent to collect the data"));
    assert_eq!(next(), "0 enum types");
    assert_eq!(next(), "2 planners");
    let mut configs = Vec::new();
    for _ in 0..2 {
        configs.push(next().to_string());
        assert_eq!(next(), "0 common properties");
        let n: usize = next()
            .strip_suffix(" properties for each run")
            .unwrap()
            .parse()
            .unwrap();
        let props: Vec<String> = (0..n).map(|_| next().to_string()).collect();
        assert!(props
            .iter()
            .all(|p| p.ends_with(" REAL") || p.ends_with(" INTEGER") || p.ends_with(" BOOLEAN")));
        assert_eq!(props[0], "time REAL");
        assert_eq!(next(), "1 runs");
        let values: Vec<&str> = next().split(';').map(str::trim).collect();
        // n values, then the empty field after the closing `;`.
        assert_eq!(values.len(), n + 1, "{values:?}");
        assert_eq!(values[n], "");
        let solved = props.iter().position(|p| p == "solved BOOLEAN").unwrap();
        assert_eq!(values[solved], "1");
        let seed = props.iter().position(|p| p == "seed INTEGER").unwrap();
        assert_eq!(values[seed], "1");
        assert_eq!(next(), ".");
    }
    configs.sort();
    assert_eq!(configs, ["planner-prt", "planner-prt-no-tc"]);
    assert!(lines.next().is_none(), "one experiment only");
}

/// A terrain file nobody here generated as a bench environment, with a random start-goal
/// pair: the pair lies on the terrain at least `--min-distance` apart, the case says how it
/// ended, and the plan is clean.
#[test]
fn bench_takes_a_terrain_file_with_random_pairs() {
    let dir = scratch("bench_file");
    let json = dir.join("bench.json");
    let o = run_vtt(&[
        "bench",
        "--envs",
        "file:tests/fixtures/landscape.asc",
        "--pairs",
        "random",
        "--min-distance",
        "12",
        "--seeds",
        "1",
        "--tc",
        "off",
        // Two busy-loop threads beside it, reported in the JSON and the table.
        "--load",
        "2",
        "--json",
        json.to_str().unwrap(),
        // Under a file: cannot be written, which fails the run after the JSON is written.
        "--ompl-log",
        json.join("bench.log").to_str().unwrap(),
        "--out",
        dir.join("cases").to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{stdout}");
    assert!(String::from_utf8_lossy(&o.stderr).contains("bench.json/bench.log"));
    let doc = read_json(&json);
    assert_eq!(doc["load"], 2);
    assert!(stdout.contains("1 cases, load 2"), "{stdout}");
    let c = &doc["cases"][0];
    assert_eq!(c["env"], "file:tests/fixtures/landscape.asc", "{stdout}");
    assert_eq!(c["tc"], false);
    let xy = |f: &str| [c[f][0].as_f64().unwrap(), c[f][1].as_f64().unwrap()];
    let (s, g) = (xy("start"), xy("goal"));
    assert!((s[0] - g[0]).hypot(s[1] - g[1]) >= 12.0, "{c}");
    for p in [s, g] {
        assert!(p.iter().all(|v| (2.5..=21.5).contains(v)), "{c}");
    }
    assert_eq!(
        c["outcome"],
        if c["success"] == true {
            "planned"
        } else {
            "failed"
        },
        "{c}"
    );
    assert_eq!(
        c["success"],
        true,
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(c["violations"], 0, "{c}");
    // The plan names the terrain file it was made on and the file's SHA-256.
    let plan = read_json(&dir.join("cases/file-landscape-no-tc-1/plan.json"));
    let terrain = &plan["source"]["terrain"];
    let fixture = workspace().join("tests/fixtures/landscape.asc");
    assert_eq!(
        terrain["sha256"],
        vtt_mpt::plan_file::file_sha256(&fixture).unwrap(),
        "{plan:?}"
    );
    assert!(terrain["file"].as_str().unwrap().ends_with("landscape.asc"));
    assert!(terrain.get("generator").is_none());
}

/// The JSON cases without what timing decides (seconds; the statics round trips, which
/// batching under timing varies) and the machine.
fn untimed(doc: &serde_json::Value) -> Vec<serde_json::Value> {
    let cases = doc["cases"].as_array().expect("cases");
    let strip = |c: &serde_json::Value| {
        let mut c = c.as_object().unwrap().clone();
        c.retain(|k, _| !k.ends_with("_s") && k != "statics_round_trips");
        serde_json::Value::Object(c)
    };
    cases.iter().map(strip).collect()
}

/// A table's text with every decimal (seconds, means of them) blanked; whole numbers (counts
/// of cases, steps) kept.
fn untimed_table(stdout: &str) -> String {
    let (mut out, mut number) = (String::new(), String::new());
    let flush = |number: &mut String, out: &mut String| {
        out.push_str(if number.contains('.') { "#" } else { number });
        number.clear();
    };
    for ch in stdout.chars() {
        if ch.is_ascii_digit() || (ch == '.' && !number.is_empty()) {
            number.push(ch);
        } else {
            flush(&mut number, &mut out);
            out.push(ch);
        }
    }
    flush(&mut number, &mut out);
    out.lines()
        .filter(|l| !l.starts_with("OMPL benchmark log"))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn shards_run_side_by_side_merge_into_one_run() {
    let dir = scratch("bench_shards");
    let args = |name: &str| {
        let json = dir.join(format!("{name}.json"));
        let out = dir.join(name);
        let mut v: Vec<String> = ["bench", "--envs", "holes", "--seeds", "3", "--tc", "on"]
            .map(String::from)
            .to_vec();
        v.extend(["--json".into(), json.display().to_string()]);
        v.extend(["--out".into(), out.display().to_string()]);
        v
    };
    let spawn = |k: usize| {
        let mut a = args(&format!("shard{k}"));
        a.extend(["--shard".into(), format!("{k}/2")]);
        vtt()
            .current_dir(workspace())
            .args(&a)
            .output()
            .expect("run vtt")
    };
    let (one, two) = std::thread::scope(|s| {
        let one = s.spawn(|| spawn(1));
        let two = s.spawn(|| spawn(2));
        (one.join().unwrap(), two.join().unwrap())
    });
    for o in [&one, &two] {
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let first = read_json(&dir.join("shard1.json"));
    assert_eq!(first["shard"], "1/2");
    assert_eq!(first["cases"].as_array().unwrap().len(), 2, "seeds 1 and 3");
    let single = vtt()
        .current_dir(workspace())
        .args(args("whole"))
        .output()
        .expect("run vtt");
    assert!(
        single.status.success(),
        "{}",
        String::from_utf8_lossy(&single.stderr)
    );
    let merged_json = dir.join("merged.json");
    let shard = |k: usize| dir.join(format!("shard{k}.json")).display().to_string();
    let merged = run_vtt(&[
        "bench",
        "merge",
        &shard(2),
        &shard(1),
        "--json",
        merged_json.to_str().unwrap(),
    ]);
    assert!(
        merged.status.success(),
        "{}",
        String::from_utf8_lossy(&merged.stderr)
    );
    let (a, b) = (read_json(&dir.join("whole.json")), read_json(&merged_json));
    assert_eq!(untimed(&a), untimed(&b));
    assert_eq!(b.get("shard"), None, "a merged campaign is whole");
    for f in [
        "envs", "seeds", "tc", "planner", "pairs", "set", "load", "machine",
    ] {
        assert_eq!(a[f], b[f], "{f}");
    }
    let text = |o: &std::process::Output| untimed_table(&String::from_utf8_lossy(&o.stdout));
    assert_eq!(text(&single), text(&merged));
    // A shard missing, or given twice, is refused with the reason.
    for (files, why) in [
        (vec![shard(1)], "shard 2/2 is missing"),
        (vec![shard(1), shard(1)], "are both shard 1/2"),
    ] {
        let mut a = vec!["bench".to_string(), "merge".into()];
        a.extend(files);
        let o = vtt()
            .current_dir(workspace())
            .args(&a)
            .output()
            .expect("run vtt");
        assert!(!o.status.success());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(why), "{err}");
    }
}

/// `--online 3`: three launches of the planned case, each with a robot and one box dropped on
/// the path ahead; each is answered by a replan the judge passes on the map in force, and the
/// JSON and the table report the latency.
#[test]
fn bench_online_drops_boxes_ahead_and_reports_the_replan_latency() {
    let dir = scratch("bench_online");
    let json = dir.join("online.json");
    let stdout = bench_ok(&[
        "--envs",
        "holes",
        "--seeds",
        "1",
        "--tc",
        "on",
        "--online",
        "3",
        "--online-speed",
        "200",
        "--json",
        json.to_str().unwrap(),
        "--out",
        dir.join("cases").to_str().unwrap(),
    ]);
    let doc = read_json(&json);
    assert_eq!(doc["online"]["changes"], 3);
    let run = &doc["cases"][0]["online"];
    assert_eq!(run["speed"], 200.0);
    let step_s = run["step_s"].as_f64().unwrap();
    assert!(step_s > 1.0, "a rolling step at real time: {step_s} s");
    let changes = run["changes"].as_array().unwrap();
    assert_eq!(changes.len(), 3);
    let mut centres = Vec::new();
    for c in changes {
        assert_eq!(c["change"]["kind"], "box", "{c}");
        assert_eq!(c["violations"], 0, "{c}");
        assert_eq!(c["judged"], true, "{c}");
        assert_eq!(c["status"], "arrived", "{c}");
        assert!(
            c["switches"].as_u64() >= Some(1),
            "the box was planned around: {c}"
        );
        let latency = c["latency_s"].as_f64().unwrap();
        assert!(latency > 0.0 && latency < step_s, "{c}");
        centres.push(c["change"]["center"].clone());
    }
    centres.dedup();
    assert_eq!(centres.len(), 3, "three places: {centres:?}");
    // Each launch's record is there to read again.
    let exec = read_json(&dir.join("cases/holes-tc-1/online-2/executed.json"));
    assert_eq!(exec["terrain_versions"].as_array().unwrap().len(), 2);
    assert!(stdout.contains("Online"), "{stdout}");
    let row = (stdout.lines().skip_while(|l| !l.starts_with("Online")))
        .find(|l| l.starts_with("holes "))
        .unwrap_or_default();
    assert!(row.contains("|       3 |       3 |"), "{stdout}");
}
