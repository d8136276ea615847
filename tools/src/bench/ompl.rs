//! OMPL's benchmark log format, as `ompl_benchmark_statistics` (OMPL 2.0) reads it: one
//! experiment per file, so one file per environment. Each planner and TC mode is a planner
//! configuration, our per-run fields its properties.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::CaseResult;

/// The log files of `--ompl-log PATH`: PATH itself for one environment; for several,
/// `<stem>-<env>.<ext>` beside it, one per environment (OMPL's reader takes one experiment
/// from a file and silently ignores the rest). Each with its text.
pub fn ompl_logs(
    path: &Path,
    cases: &[CaseResult],
    envs: &[String],
    machine: &str,
) -> Vec<(PathBuf, String)> {
    let host = std::fs::read_to_string("/etc/hostname")
        .map(|h| h.trim().to_string())
        .unwrap_or_else(|_| "UNKNOWN".into());
    envs.iter()
        .map(|env| {
            let file = if envs.len() == 1 {
                path.to_path_buf()
            } else {
                per_env(path, env)
            };
            (file, experiment(cases, env, &host, machine))
        })
        .collect()
}

/// `dir/stem.ext` -> `dir/stem-<env>.ext`.
fn per_env(path: &Path, env: &str) -> PathBuf {
    let stem = path
        .file_stem()
        .map_or("ompl".into(), |s| s.to_string_lossy());
    let name = match path.extension() {
        Some(ext) => format!(
            "{stem}-{}.{}",
            crate::envs::slug(env),
            ext.to_string_lossy()
        ),
        None => format!("{stem}-{}", crate::envs::slug(env)),
    };
    path.with_file_name(name)
}

/// The experiment of environment `env`.
fn experiment(cases: &[CaseResult], env: &str, host: &str, machine: &str) -> String {
    let mut out = String::new();
    let mine: Vec<&CaseResult> = cases.iter().filter(|c| c.env == env).collect();
    let mut configs: BTreeMap<String, Vec<&CaseResult>> = BTreeMap::new();
    for c in &mine {
        let name = format!("{}{}", c.planner, if c.tc { "" } else { "-no-tc" });
        configs.entry(name).or_default().push(c);
    }
    let total: f64 = mine
        .iter()
        .map(|c| if c.wall_s.is_finite() { c.wall_s } else { 0.0 })
        .sum();
    out += &format!(
        "Experiment vtt-{}\nRunning on {host}\nStarting at unknown\n<<<|\n{machine}\n|>>>\n",
        crate::envs::slug(env).replace(char::is_whitespace, "_")
    );
    out += &format!("0 is the random seed\n0 seconds per run\n0 MB per run\n{} runs per planner\n{total} seconds spent to collect the data\n", mine.len() / configs.len().max(1));
    out += "0 enum types\n";
    out += &format!("{} planners\n", configs.len());
    for (name, runs) in &configs {
        out += &format!("{name}\n0 common properties\n");
        let props = [
            "time REAL",
            "solved BOOLEAN",
            "violations INTEGER",
            "prt_s REAL",
            "mpt_s REAL",
            "wall_s REAL",
            "inprocess_s REAL",
            "graph states INTEGER",
            "steps INTEGER",
            "revisions INTEGER",
            "replans INTEGER",
            "refused INTEGER",
            "steps per metre REAL",
            "prt statics calls INTEGER",
            "seed INTEGER",
        ];
        out += &format!("{} properties for each run\n", props.len());
        for p in props {
            out += &format!("{p}\n");
        }
        out += &format!("{} runs\n", runs.len());
        for c in runs {
            let num = |x: f64| {
                if x.is_finite() {
                    x.to_string()
                } else {
                    String::new()
                }
            };
            out += &format!(
                "{}; {}; {}; {}; {}; {}; {}; {}; {}; {}; {}; {}; {}; {}; {}; \n",
                num(c.prt_s + c.mpt_s),
                c.success as u8,
                c.violations,
                num(c.prt_s),
                num(c.mpt_s),
                num(c.wall_s),
                num(c.inprocess_s),
                c.tree_size,
                c.steps,
                c.revisions,
                c.replans,
                c.refused,
                num(c.steps_per_m),
                c.prt_statics_calls,
                c.seed
            );
        }
        out += ".\n";
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn several_environments_get_a_file_each_beside_the_path_one_gets_the_path() {
        let envs: Vec<String> = vec!["holes".into(), "file:/data/dem one.asc".into()];
        let logs = ompl_logs(Path::new("/tmp/x/bench.log"), &[], &envs, "m");
        let paths: Vec<&Path> = logs.iter().map(|(p, _)| p.as_path()).collect();
        assert_eq!(
            paths,
            [
                Path::new("/tmp/x/bench-holes.log"),
                Path::new("/tmp/x/bench-file-dem one.log")
            ]
        );
        // OMPL takes the experiment name as the line's last word: no spaces in it.
        assert!(
            logs[1].1.starts_with("Experiment vtt-file-dem_one\n"),
            "{}",
            logs[1].1
        );
        let one = ompl_logs(Path::new("b.log"), &[], &envs[..1], "m");
        assert_eq!(one[0].0, Path::new("b.log"));
    }
}
