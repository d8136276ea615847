//! Reliability under faults and load, on the real shipped graph. The long soaks take minutes,
//! so they are `#[ignore]`d in the default suite and run by `scripts/reliability.sh`, which
//! prints the figures docs/reliability.md reports; a short one runs in the suite.

use std::path::Path;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

use vtt_tests::*;

const GRAPH: &str = "graphs/holes.toml";

fn start(out: &Path, extra: &[&str]) -> Child {
    spawn(launch_command(Path::new(GRAPH), out, extra))
}

/// Runs launch `cmd` with its stderr captured.
fn spawn(mut cmd: std::process::Command) -> Child {
    cmd.stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// A launch with terrain and plan seed `s`.
fn start_seed(out: &Path, s: u64) -> Child {
    start(
        out,
        &[
            "--set",
            &format!("terrain.seed={s}"),
            "--set",
            &format!("plan.seed={s}"),
        ],
    )
}

/// The plan without its timings: what must not change between runs of one seed.
fn plan_of(out: &Path) -> String {
    let p = read_json(&out.join("plan.json"));
    format!("{}{}", p["sequence"], p["trajectory"])
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// A deterministic spread of kill moments, milliseconds after the node is up.
fn moment(i: u64) -> u64 {
    (i * 7919 + 13) % 900
}

#[test]
#[ignore]
fn sigkill_of_each_node_kind_twenty_times() {
    let load = BusyLoad::from_env();
    eprintln!("kill soak under a load of {} busy processes", load.len());
    for id in ["terrain", "statics", "planner", "mpt", "viz"] {
        kill_soak(id, id, 20, |out, seed| {
            start(out, &["--set", &format!("terrain.seed={seed}")])
        });
    }
    // The Python planner (graphs/holes-python.toml), a node like any other.
    if let Some(bin) = python_with(&["iceoryx2", "numpy"]) {
        kill_soak("planner-greedy-python", "planner", 20, |out, seed| {
            let graph = Path::new("graphs/holes-python.toml");
            let seed = format!("terrain.seed={seed}");
            spawn(with_python(
                launch_command(graph, out, &["--set", &seed]),
                &bin,
            ))
        });
    }
}

/// The short soak of CI: each node kind SIGKILLed twice (10 kills), the statics server killed
/// and restarted 5 times; `scripts/reliability.sh` runs the long ones.
#[test]
fn a_short_soak_of_ten_kills_and_five_restarts() {
    for id in ["terrain", "statics", "planner", "mpt", "viz"] {
        kill_soak(id, id, 2, |out, seed| {
            start(out, &["--set", &format!("terrain.seed={seed}")])
        });
    }
    restart_soak(5);
}

/// `runs` launches by `launch(out, terrain seed)`, each with node `id` SIGKILLed at a
/// different moment: every hit names the node, in `summary.json` too, within 5 s, and leaves
/// nothing behind. `label` names the runs in the output.
fn kill_soak(label: &str, id: &str, runs: u64, launch: impl Fn(&Path, u64) -> Child) {
    let (mut hit, mut missed, mut report_s) = (0, 0, Vec::new());
    for i in 0..runs {
        let dir = scratch(&format!("soak_kill_{label}_{i}"));
        let out = dir.join("out");
        let mut child = launch(&out, i + 1);
        let launcher = child.id();
        let t = Instant::now();
        let pid = loop {
            if let Some(p) = node_pid(launcher, id) {
                break Some(p);
            }
            if t.elapsed() > Duration::from_secs(10) || child.try_wait().unwrap().is_some() {
                break None;
            }
            std::thread::sleep(Duration::from_millis(5));
        };
        std::thread::sleep(Duration::from_millis(moment(i)));
        let killed =
            pid.is_some_and(|p| is_alive(p) && unsafe { libc::kill(p as i32, libc::SIGKILL) } == 0);
        let k = Instant::now();
        let o = child.wait_with_output().unwrap();
        if !killed || o.status.success() {
            // The node had finished its part before the kill landed.
            missed += 1;
            assert_clean(&out);
            continue;
        }
        hit += 1;
        report_s.push(k.elapsed().as_secs_f64());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(&format!("node `{id}`")), "{id} #{i}: {err}");
        assert!(
            k.elapsed() < Duration::from_secs(5),
            "{id} #{i}: {:?}",
            k.elapsed()
        );
        let s = read_json(&out.join("summary.json"));
        assert_eq!(s["failed_node"], id, "{id} #{i}");
        assert_clean(&out);
    }
    let max = report_s.iter().copied().fold(0.0, f64::max);
    eprintln!(
        "kill {label}: {hit} of {runs} hit a live node ({missed} had finished), launcher exit after the kill: median {:.2} s, max {max:.2} s",
        if report_s.is_empty() { 0.0 } else { median(&mut report_s) }
    );
}

#[test]
#[ignore]
fn a_killed_statics_server_with_restart_still_plans_twenty_times() {
    let load = BusyLoad::from_env();
    eprintln!("restart soak under a load of {} busy processes", load.len());
    restart_soak(20);
}

/// `runs` launches with the statics server SIGKILLed mid-plan and `restart = "on-failure"`:
/// each plan completes, verifies and leaves nothing behind.
fn restart_soak(runs: u64) {
    let mut restarted = 0;
    for i in 0..runs {
        let dir = scratch(&format!("soak_restart_{i}"));
        let out = dir.join("out");
        let child = start(&out, &["--set", "node.statics.restart=\"on-failure\""]);
        let launcher = child.id();
        let t = Instant::now();
        // Kill the server once the planner or MPT is asking it questions.
        while node_pid(launcher, "planner").is_none() && t.elapsed() < Duration::from_secs(10) {
            std::thread::sleep(Duration::from_millis(5));
        }
        std::thread::sleep(Duration::from_millis(moment(i)));
        if let Some(p) = node_pid(launcher, "statics") {
            unsafe { libc::kill(p as i32, libc::SIGKILL) };
        }
        let o = child.wait_with_output().unwrap();
        assert!(
            o.status.success(),
            "#{i}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let s = read_json(&out.join("summary.json"));
        restarted += s["nodes"]["statics"]["restarts"].as_u64().unwrap_or(0);
        let v = run_vtt(&["verify", out.to_str().unwrap()]);
        assert!(
            v.status.success(),
            "#{i}: {}",
            String::from_utf8_lossy(&v.stdout)
        );
        assert_clean(&out);
    }
    assert!(
        restarted > 0,
        "no kill of {runs} landed on a live statics server"
    );
    eprintln!("statics killed mid-plan {runs} times with restart = on-failure: {restarted} restarts, {runs} of {runs} plans complete and verify");
}

fn open_fds() -> usize {
    std::fs::read_dir("/proc/self/fd").unwrap().count()
}

fn shm_segments() -> usize {
    std::fs::read_dir("/dev/shm").map_or(0, |d| d.count())
}

fn processes() -> usize {
    std::fs::read_dir("/proc")
        .unwrap()
        .filter(|e| {
            e.as_ref().is_ok_and(|e| {
                e.file_name()
                    .to_string_lossy()
                    .chars()
                    .all(|c| c.is_ascii_digit())
            })
        })
        .count()
}

#[test]
#[ignore]
fn a_hundred_launches_back_to_back_and_four_at_once() {
    let seeds = [1u64, 2, 3, 4];
    let mut reference = Vec::new();
    for s in seeds {
        let out = scratch(&format!("soak_ref_{s}")).join("out");
        let o = start_seed(&out, s).wait_with_output().unwrap();
        assert!(o.status.success());
        reference.push(plan_of(&out));
    }
    let before = (open_fds(), shm_segments(), processes());
    let mut walls = Vec::new();
    for i in 0..100usize {
        let s = seeds[i % 4];
        let out = scratch(&format!("soak_seq_{i}")).join("out");
        let t = Instant::now();
        let o = start_seed(&out, s).wait_with_output().unwrap();
        walls.push(t.elapsed().as_secs_f64());
        assert!(
            o.status.success(),
            "#{i}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert_eq!(
            plan_of(&out),
            reference[i % 4],
            "launch {i} (seed {s}) differs from its single run"
        );
        assert_clean(&out);
    }
    for round in 0..5 {
        let outs: Vec<_> = seeds
            .iter()
            .map(|s| scratch(&format!("soak_par_{round}_{s}")).join("out"))
            .collect();
        let children: Vec<Child> = seeds
            .iter()
            .zip(&outs)
            .map(|(&s, out)| start_seed(out, s))
            .collect();
        for ((c, out), r) in children.into_iter().zip(&outs).zip(&reference) {
            let o = c.wait_with_output().unwrap();
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            assert_eq!(
                &plan_of(out),
                r,
                "a concurrent launch differs from its single run"
            );
            assert_clean(out);
        }
    }
    let after = (open_fds(), shm_segments(), processes());
    eprintln!(
        "100 launches back to back (median wall {:.2} s) and 5 rounds of 4 at once: all plans identical to single runs; open files {} -> {}, /dev/shm entries {} -> {}, processes {} -> {}",
        median(&mut walls), before.0, after.0, before.1, after.1, before.2, after.2
    );
    // Per launch, no process or file of it is left (assert_clean); machine-wide counts are
    // reported only, since other work on the machine moves them.
    assert_eq!(before.0, after.0, "open files of this process");
}
