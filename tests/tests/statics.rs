//! The statics plugins as processes: a client process asks the real server over iceoryx2.

use vtt_schemas::STATICS_BATCH_CAPACITY;
use vtt_tests::*;

fn graph(plugin: &str, dir: &std::path::Path) -> std::path::PathBuf {
    let g = format!(
        r#"
[terrain]
generator = "flat"

[[node]]
id = "statics"
plugin = "{plugin}"

[[node]]
id = "probe"
plugin = "statics-probe"
exec = "{}"
params = {{ burst = 500 }}
"#,
        bin_dir().join("statics-probe").display()
    );
    let p = dir.join("graph.toml");
    std::fs::write(&p, g).unwrap();
    p
}

#[test]
fn both_statics_plugins_answer_over_iceoryx2() {
    for plugin in ["statics-socp", "statics-pyramid"] {
        let dir = scratch(&format!("statics_{plugin}"));
        let out = dir.join("out");
        let g = graph(plugin, &dir);
        let o = run_vtt(&[
            "launch",
            g.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(
            o.status.success(),
            "{plugin}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let r = read_json(&out.join("statics-probe.json"));
        // Flat nominal pose: feasible, each foot carries W/3 = 98.1 N.
        assert_eq!(r["flat"]["status"], 0, "{plugin}");
        for g in 0..3 {
            let z = r["flat"]["reactions"][g][2].as_f64().unwrap();
            assert!((z - 98.1).abs() < 1e-6, "{plugin}: {z}");
        }
        assert!(r["flat"]["residual"].as_f64().unwrap() < 1e-8);
        // 30 degrees with mu = 0.5: infeasible for friction.
        assert_eq!(r["steep"]["status"], 1);
        assert_eq!(r["steep"]["reason"], 1);
        // A NaN gets an error answer and the server keeps serving.
        assert_eq!(r["nan"]["status"], 2);
        assert!(r["nan"]["text"].as_str().unwrap().contains("non-finite"));
        assert_eq!(r["after_nan"]["status"], 0);
        assert_eq!(r["burst_mismatches"], 0, "{plugin}");
        let s = read_json(&out.join("summary.json"));
        assert_eq!(s["nodes"]["statics"]["msgs_in"], 504);
        assert_eq!(s["nodes"]["probe"]["msgs_in"], 504);
        eprintln!(
            "{plugin}: round trip median {:.1} us p99 {:.1} us, solve median {:.1} us",
            r["round_trip_median_s"].as_f64().unwrap() * 1e6,
            r["round_trip_p99_s"].as_f64().unwrap() * 1e6,
            r["solve_median_s"].as_f64().unwrap() * 1e6
        );
    }
}

/// 100 000 requests from four client processes at once, two asking one by one and two in
/// batches: every answer arrives, each for its own request (ids checked by the client) and
/// right for its question (checked by the probe).
#[test]
fn a_burst_of_100000_requests_from_four_clients_loses_nothing() {
    const CLIENTS: usize = 4;
    const EACH: usize = 25_000;
    let dir = scratch("statics_burst");
    let out = dir.join("out");
    let mut g = String::from("[terrain]\ngenerator = \"flat\"\n\n[[node]]\nid = \"statics\"\nplugin = \"statics-socp\"\n");
    for c in 0..CLIENTS {
        g += &format!(
            "\n[[node]]\nid = \"probe{c}\"\nplugin = \"statics-probe\"\nexec = \"{}\"\nparams = {{ burst = {EACH}, batched = {} }}\n",
            bin_dir().join("statics-probe").display(),
            c >= 2
        );
    }
    let graph = dir.join("graph.toml");
    std::fs::write(&graph, g).unwrap();
    let clock = std::time::Instant::now();
    let o = launch(&graph, &out, &[]);
    let wall = clock.elapsed().as_secs_f64();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = read_json(&out.join("summary.json"));
    // A batched probe's burst is one message per batch; the four known questions are single.
    let messages = |c: usize| {
        4 + if c >= 2 {
            EACH.div_ceil(STATICS_BATCH_CAPACITY)
        } else {
            EACH
        }
    };
    let total: usize = (0..CLIENTS).map(messages).sum();
    assert_eq!(s["nodes"]["statics"]["msgs_in"], total as u64);
    assert_eq!(s["nodes"]["statics"]["msgs_out"], total as u64);
    // The probes share one out dir: each one's figures are read from its own log.
    let mut lines = Vec::new();
    let mut slowest = 0.0f64;
    for c in 0..CLIENTS {
        let s_c = &s["nodes"][format!("probe{c}")];
        assert_eq!(s_c["msgs_in"], messages(c) as u64, "probe{c}");
        let log = std::fs::read_to_string(out.join("logs").join(format!("probe{c}.log"))).unwrap();
        let line = log
            .lines()
            .find(|l| l.contains("statics round trip"))
            .unwrap()
            .to_string();
        assert!(line.contains("0 mismatched"), "probe{c}: {line}");
        lines.push(line);
        slowest = slowest.max(s_c["wall_s"].as_f64().unwrap_or(0.0));
    }
    eprintln!(
        "{} requests from {CLIENTS} clients in {slowest:.1} s ({:.0} per second; launch {wall:.1} s)",
        CLIENTS * EACH,
        (CLIENTS * EACH) as f64 / slowest
    );
    for l in lines {
        eprintln!("  {l}");
    }
}
