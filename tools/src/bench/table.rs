//! The text table of `vtt bench`: shaped like the paper's Table II, then means with their
//! 95% bootstrap intervals, the paired effect of terrain characterization, outcomes, medians
//! and the process-graph overhead over the same work in one process.

use std::collections::BTreeMap;

use super::stats::{mean, mean_ci, median_p90, ratio_of_means_ci};
use super::CaseResult;

/// One row per TC mode present: `cell` formats the successful cases of each environment.
fn tc_rows(
    cases: &[CaseResult],
    envs: &[String],
    cell: impl Fn(&[&CaseResult]) -> String,
) -> String {
    let mut s = String::new();
    for tc in [true, false] {
        if !cases.iter().any(|c| c.tc == tc) {
            continue;
        }
        s += if tc { "w/ TC        " } else { "w/o TC       " };
        for e in envs {
            let sel: Vec<&CaseResult> = cases
                .iter()
                .filter(|c| c.tc == tc && &c.env == e && c.success)
                .collect();
            s += &cell(&sel);
        }
        s += "\n";
    }
    s
}

/// The table shaped like the paper's Table II, plus success, medians, p90 and the overhead.
pub fn table(cases: &[CaseResult], envs: &[String]) -> String {
    let mut s = String::from("Time (s, mean)");
    for e in envs {
        s += &format!(" | {e:>8} PRT {e:>8} MPT");
    }
    s += "\n";
    s += &tc_rows(cases, envs, |sel| {
        format!(
            " | {:>12.3} {:>12.3}",
            mean(sel.iter().map(|c| c.prt_s)),
            mean(sel.iter().map(|c| c.mpt_s))
        )
    });
    s += "PRT statics calls (mean, machine-independent work)\n";
    s += &tc_rows(cases, envs, |sel| {
        let calls = mean(sel.iter().map(|c| c.prt_statics_calls as f64));
        format!(" | {calls:>12.1} {:>12}", "")
    });
    s += "PRT iterations, tree size; steps, MPT revisions (means)\n";
    s += &tc_rows(cases, envs, |sel| {
        let m = |f: fn(&CaseResult) -> usize| mean(sel.iter().map(|c| f(c) as f64));
        format!(
            " | {:>5.1} {:>6.1} {:>5.1} {:>6.1}",
            m(|c| c.prt_iterations as usize),
            m(|c| c.tree_size),
            m(|c| c.steps),
            m(|c| c.revisions)
        )
    });
    s += "Refused steps, replans (means); steps per metre of start-goal distance (median)\n";
    s += &tc_rows(cases, envs, |sel| {
        let m = |f: fn(&CaseResult) -> usize| mean(sel.iter().map(|c| f(c) as f64));
        let per_m = (sel.iter())
            .map(|c| c.steps_per_m)
            .filter(|x| x.is_finite());
        format!(
            " | {:>5.2} {:>6.2} {:>12.3}",
            m(|c| c.refused),
            m(|c| c.replans),
            median_p90(per_m).0
        )
    });
    s += &intervals(cases, envs);
    s += &tc_effect(cases, envs);
    s += &outcomes(cases, envs);
    let ok = cases.iter().filter(|c| c.success).count();
    let clean = cases
        .iter()
        .filter(|c| c.success && c.violations == 0)
        .count();
    s += &format!(
        "success {ok}/{} ({:.0}%), zero violations {clean}/{}\n",
        cases.len(),
        100.0 * ok as f64 / cases.len().max(1) as f64,
        cases.len()
    );
    for (name, f) in [
        ("PRT", (|c: &CaseResult| c.prt_s) as fn(&CaseResult) -> f64),
        ("MPT", |c| c.mpt_s),
        ("wall", |c| c.wall_s),
        ("in-process", |c| c.inprocess_s),
    ] {
        let (m, p) = median_p90(cases.iter().filter(|c| c.success).map(f));
        s += &format!("{name:>10}: median {m:.3} s, p90 {p:.3} s\n");
    }
    s += &overhead(cases);
    s
}

/// Per environment and TC mode, the mean PRT and MPT seconds and PRT statics calls of the
/// planned cases, each with its 95% bootstrap interval.
fn intervals(cases: &[CaseResult], envs: &[String]) -> String {
    let mut s = String::from("Means [95% bootstrap CI] of the planned cases\n");
    for e in envs {
        for tc in [true, false] {
            let sel: Vec<&CaseResult> = cases
                .iter()
                .filter(|c| c.tc == tc && &c.env == e && c.success)
                .collect();
            if sel.is_empty() {
                continue;
            }
            let ci = |f: fn(&CaseResult) -> f64| mean_ci(sel.iter().map(|c| f(c)));
            s += &format!(
                "{e} {}: PRT {:.3} s, MPT {:.3} s, PRT statics calls {:.1} ({} cases)\n",
                if tc { "w/ TC" } else { "w/o TC" },
                ci(|c| c.prt_s),
                ci(|c| c.mpt_s),
                ci(|c| c.prt_statics_calls as f64),
                sel.len()
            );
        }
    }
    s
}

/// Per environment, TC on over TC off for the pairs of the same seed that both planned:
/// ratio of mean PRT statics calls and of mean PRT seconds, with 95% paired bootstrap
/// intervals (an interval that holds 1 is "within noise").
fn tc_effect(cases: &[CaseResult], envs: &[String]) -> String {
    let mut s = String::new();
    for e in envs {
        let planned = |tc: bool, seed: u64| {
            cases
                .iter()
                .find(|c| c.tc == tc && &c.env == e && c.seed == seed && c.success)
        };
        let pairs: Vec<(&CaseResult, &CaseResult)> = cases
            .iter()
            .filter(|c| c.tc && &c.env == e)
            .filter_map(|c| Some((planned(true, c.seed)?, planned(false, c.seed)?)))
            .collect();
        if pairs.is_empty() {
            continue;
        }
        let ratio = |f: fn(&CaseResult) -> f64| {
            let v: Vec<(f64, f64)> = pairs.iter().map(|(on, off)| (f(on), f(off))).collect();
            ratio_of_means_ci(&v)
        };
        s += &format!(
            "{e} TC on / off ({} pairs): PRT statics calls {:.2}, PRT s {:.2}\n",
            pairs.len(),
            ratio(|c| c.prt_statics_calls as f64),
            ratio(|c| c.prt_s)
        );
    }
    s
}

/// How the in-process runs compare (same plan, differing, failed) and the graph's wall time
/// over theirs, over the cases where both made the same plan: like with like.
fn overhead(cases: &[CaseResult]) -> String {
    let planned: Vec<&CaseResult> = cases.iter().filter(|c| c.success).collect();
    let same: Vec<&CaseResult> = planned
        .iter()
        .copied()
        .filter(|c| c.inprocess_plan == "same")
        .collect();
    let mut s = format!(
        "in-process plan the same as the graph's: {}/{}\n",
        same.len(),
        planned.len()
    );
    for c in planned.iter().filter(|c| c.inprocess_plan != "same") {
        s += &format!(
            "  {} tc={} seed {}: in-process {}\n",
            c.env, c.tc, c.seed, c.inprocess_plan
        );
    }
    let (ratio, p90) = median_p90(same.iter().map(|c| c.wall_s / c.inprocess_s));
    s += &format!(
        "process graph / in-process: median {ratio:.2}, p90 {p90:.2} (start-up included)\n"
    );
    let (trips, trips_p90) = median_p90(planned.iter().map(|c| c.statics_round_trips as f64));
    let most = planned
        .iter()
        .map(|c| c.statics_round_trips)
        .max()
        .unwrap_or(0);
    s += &format!(
        "statics round trips per plan: median {trips:.0}, p90 {trips_p90:.0}, most {most}\n"
    );
    s
}

/// A line per environment and TC mode: cases planned and verified clean, why the others were
/// not, and the tree size over the sequence length of the planned ones.
fn outcomes(cases: &[CaseResult], envs: &[String]) -> String {
    let mut s = String::new();
    for e in envs {
        for tc in [true, false] {
            let sel: Vec<&CaseResult> =
                cases.iter().filter(|c| c.tc == tc && &c.env == e).collect();
            if sel.is_empty() {
                continue;
            }
            let clean = sel
                .iter()
                .filter(|c| c.success && c.violations == 0)
                .count();
            let mut why: BTreeMap<&str, usize> = BTreeMap::new();
            for c in sel.iter().filter(|c| !c.success) {
                *why.entry(c.outcome.as_str()).or_default() += 1;
            }
            let why: Vec<String> = why.iter().map(|(k, n)| format!("{k} {n}")).collect();
            let ratio = mean(
                sel.iter()
                    .filter(|c| c.success)
                    .map(|c| c.tree_size as f64 / (c.steps + 1) as f64),
            );
            s += &format!(
                "{e} {}: planned and clean {clean}/{}{}; tree / sequence {ratio:.1}\n",
                if tc { "w/ TC" } else { "w/o TC" },
                sel.len(),
                if why.is_empty() {
                    String::new()
                } else {
                    format!(" (not: {})", why.join(", "))
                },
            );
        }
    }
    s
}
