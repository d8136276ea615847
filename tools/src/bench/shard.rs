//! A campaign across machines: `vtt bench --shard K/N` runs the K-th of N deterministic
//! slices of the cases, and `vtt bench merge` joins the shards' JSON into the document, the
//! table and the OMPL logs one run of every case would give.
//!
//! The cases are ordered as one run runs them (environment, then TC mode, then seed); shard
//! K takes the cases whose 0-based index i has `i % N == K - 1`, so each shard gets every
//! environment's share and the shards take about equal time.

use std::fmt;
use std::path::Path;
use std::str::FromStr;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::CaseResult;

/// The K-th of N slices of a campaign (1 <= K <= N).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This slice, from 1.
    pub k: usize,
    /// Slices in all.
    pub n: usize,
}

impl Shard {
    /// The whole campaign.
    pub const ALL: Shard = Shard { k: 1, n: 1 };

    /// True when the case at `index` (in run order, from 0) belongs to this slice.
    pub fn takes(&self, index: usize) -> bool {
        index % self.n == self.k - 1
    }
}

impl FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("--shard must be K/N with 1 <= K <= N, not {s:?}");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if k == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl Serialize for Shard {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Shard {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        String::deserialize(d)?
            .parse()
            .map_err(serde::de::Error::custom)
    }
}

/// The `--json` document of a run or of a merge.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BenchDoc {
    /// The machine that ran the cases (several, `; `-joined, after a merge of shards run on
    /// different machines).
    pub machine: String,
    /// Busy-loop threads beside the run.
    pub load: usize,
    /// `--set` overrides of every case.
    pub set: Vec<String>,
    /// Environments, in run order.
    pub envs: Vec<String>,
    /// Seeds 1..=seeds.
    pub seeds: u64,
    /// TC modes, in run order.
    pub tc: Vec<bool>,
    /// Planner plugin.
    pub planner: String,
    /// Start-goal pairs: `graph`, or `random` with its smallest distance (`random:12`).
    pub pairs: String,
    /// The slice this document holds; absent for a whole campaign.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
    /// The launches with a robot and a changed map of each planned case (`--online N`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub online: Option<super::online::OnlineOptions>,
    /// The cases, in run order.
    pub cases: Vec<CaseResult>,
}

impl BenchDoc {
    /// The campaign's settings, which every shard of one campaign shares.
    fn campaign(&self) -> String {
        let pairs = (&self.envs, self.seeds, &self.tc, &self.planner, &self.pairs);
        let online = self.online.map(|o| (o.changes, o.speed));
        format!(
            "{pairs:?} load {} set {:?} online {online:?}",
            self.load, self.set
        )
    }

    /// Index of case `c` in the run order of this campaign.
    fn order(&self, c: &CaseResult) -> Option<(usize, usize, u64)> {
        let env = self.envs.iter().position(|e| *e == c.env)?;
        let tc = self.tc.iter().position(|t| *t == c.tc)?;
        Some((env, tc, c.seed))
    }
}

/// Reads a shard's JSON document.
pub fn read(path: &Path) -> Result<BenchDoc, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// Joins the shards of one campaign (every K of 1..=N once, the same settings) into the
/// document one run would have written.
pub fn merge(docs: Vec<(String, BenchDoc)>) -> Result<BenchDoc, String> {
    let (first_name, first) = docs.first().ok_or("no shard to merge")?;
    let n = first.shard.map_or(1, |s| s.n);
    let mut seen = vec![None::<&str>; n];
    for (name, d) in &docs {
        if d.campaign() != first.campaign() {
            return Err(format!(
                "{name} is not of the campaign of {first_name}: {} against {}",
                d.campaign(),
                first.campaign()
            ));
        }
        let s = d.shard.unwrap_or(Shard::ALL);
        if s.n != n {
            return Err(format!("{name} is shard {s}, {first_name} one of {n}"));
        }
        if let Some(other) = seen[s.k - 1].replace(name) {
            return Err(format!("{name} and {other} are both shard {s}"));
        }
    }
    if let Some(k) = seen.iter().position(Option::is_none) {
        return Err(format!("shard {}/{n} is missing", k + 1));
    }
    let mut machines: Vec<String> = Vec::new();
    let mut cases = Vec::new();
    for (_, d) in &docs {
        if !machines.contains(&d.machine) {
            machines.push(d.machine.clone());
        }
        cases.extend(d.cases.iter().cloned());
    }
    cases.sort_by_key(|c| first.order(c));
    Ok(BenchDoc {
        machine: machines.join("; "),
        shard: None,
        cases,
        ..first.clone()
    })
}

/// Deserializers of the seconds a case may not have measured: written as `null` (JSON has
/// no NaN), read back as NaN.
pub(crate) mod nan {
    use serde::{Deserialize, Deserializer};

    /// `null` as NaN.
    pub fn f64<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }

    /// `[x, y]` with `null`s as NaN.
    pub fn pair<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
        let [x, y] = <[Option<f64>; 2]>::deserialize(d)?;
        Ok([x.unwrap_or(f64::NAN), y.unwrap_or(f64::NAN)])
    }
}

#[cfg(test)]
mod tests {
    use super::Shard;

    #[test]
    fn shards_partition_the_cases() {
        for n in 1..5 {
            let shards: Vec<Shard> = (1..=n)
                .map(|k| format!("{k}/{n}").parse().unwrap())
                .collect();
            for i in 0..23 {
                assert_eq!(
                    shards.iter().filter(|s| s.takes(i)).count(),
                    1,
                    "{i} of {n}"
                );
            }
        }
        for bad in ["0/2", "3/2", "1", "a/b", "1/0"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }
}
