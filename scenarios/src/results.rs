//! Result files: one JSON per replica, `summary.json` per run.
//!
//! Nothing in them depends on the thread count or the machine: the same
//! inputs give the same bytes.

use std::io::Write;
use std::path::{Path, PathBuf};

use discflow_observers::stats::mean_stderr;
use serde::{Deserialize, Serialize};

/// Parameters of a point: overridden or swept paths and their values.
pub type Params = serde_json::Map<String, serde_json::Value>;

/// What one replica measured (`replicas/p0000-r0000.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplicaResult {
    /// Scenario name.
    pub scenario: String,
    /// Sweep point index.
    pub point: u64,
    /// Replica index within the point.
    pub replica: u32,
    /// The run's seed (derived from scenario seed, point, replica).
    pub seed: u64,
    /// The point's parameters.
    pub params: Params,
    /// Particles that left during the measurement window.
    pub egress: u64,
    /// Steps measured (cycles in Monte Carlo).
    pub cycles: u64,
    /// Model time measured.
    pub time: f64,
    /// `egress / time`.
    pub flow_rate: f64,
    /// Whether a stretch without egress exceeded `run.clog_cycles`.
    pub clogged: bool,
    /// The longest stretch of measured steps without egress.
    pub longest_gap: u64,
    /// Whether the replica stopped early because it clogged.
    pub stopped_early: bool,
    /// Each observer's result, keyed by type name.
    pub observers: serde_json::Map<String, serde_json::Value>,
}

/// A replica's line in the summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplicaBrief {
    /// Replica index.
    pub replica: u32,
    /// Its seed.
    pub seed: u64,
    /// Egress count.
    pub egress: u64,
    /// Steps measured.
    pub cycles: u64,
    /// Flow rate.
    pub flow_rate: f64,
    /// Clogged?
    pub clogged: bool,
    /// Longest stretch without egress.
    pub longest_gap: u64,
}

/// Mean and standard error of the mean (`null` where undefined).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanErr {
    /// Mean over the replicas that did not clog.
    pub mean: Option<f64>,
    /// Standard error of that mean (needs two replicas).
    pub stderr: Option<f64>,
}

/// One point of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointSummary {
    /// Overridden or swept paths and values.
    pub params: Params,
    /// Replicas run.
    pub runs: u32,
    /// Replicas clogged, left out of the averages.
    pub clogged: u32,
    /// Flow rate over the replicas that did not clog.
    pub flow_rate: MeanErr,
    /// Every replica.
    pub replicas: Vec<ReplicaBrief>,
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// What the flow rate is per ("cycle" or "time unit").
    pub time_unit: String,
    /// Every point.
    pub points: Vec<PointSummary>,
}

impl PointSummary {
    /// Summarises the replicas of one point (in replica order).
    pub fn from_replicas(params: Params, replicas: &[ReplicaResult]) -> Self {
        let flowing: Vec<f64> = replicas
            .iter()
            .filter(|r| !r.clogged)
            .map(|r| r.flow_rate)
            .collect();
        let (mean, stderr) = mean_stderr(&flowing);
        PointSummary {
            params,
            runs: replicas.len() as u32,
            clogged: replicas.iter().filter(|r| r.clogged).count() as u32,
            flow_rate: MeanErr { mean, stderr },
            replicas: replicas
                .iter()
                .map(|r| ReplicaBrief {
                    replica: r.replica,
                    seed: r.seed,
                    egress: r.egress,
                    cycles: r.cycles,
                    flow_rate: r.flow_rate,
                    clogged: r.clogged,
                    longest_gap: r.longest_gap,
                })
                .collect(),
        }
    }
}

/// Where replica `(point, replica)` is written inside an output folder.
pub fn replica_path(out: &Path, point: u64, replica: u32) -> PathBuf {
    out.join("replicas")
        .join(format!("p{point:04}-r{replica:04}.json"))
}

/// Pretty JSON with a final newline.
pub fn to_json<T: Serialize>(value: &T) -> String {
    let mut s = serde_json::to_string_pretty(value).unwrap_or_else(|e| format!("\"{e}\""));
    s.push('\n');
    s
}

/// Writes `contents` to `path` atomically: a temporary file in the same
/// folder, flushed, then renamed over the target, so a reader never sees a
/// partial file.
pub fn write_atomic(path: &Path, contents: &str) -> std::io::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(contents.as_bytes())?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)
}
