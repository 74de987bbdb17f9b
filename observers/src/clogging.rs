//! Clogs as a process: avalanches between clogs, the time to clog as a
//! survival curve, and how long clogs last.

use discflow_core::engine::{RunPlan, StepInfo};
use discflow_core::outputs::{Axis, FigureSpec, Highlight, Plot, TableSpec};
use discflow_core::{
    DVec2, Error, Event, FieldError, Observer, PluginInfo, PluginKind, Result, World, inventory,
    serde_json,
};
use serde::{Deserialize, Serialize};

use crate::arch::{self, Arch, Search};
use crate::egress_intervals::to_json;
use crate::histogram::{Ccdf, Histogram};
use crate::stats::mean_stderr;
use crate::survival::Survival;

/// Follows the flow through clogs: the system is **clogged** once no disc
/// has left for more than `clog_time` (model time: cycles in Monte Carlo,
/// time units in MD) and unclogs at the next egress — by itself (the
/// Tetris model's moves can break an arch), or after a perturbation. It
/// records, per replica:
///
/// - the **avalanches**: the discs that leave between two clogs (the
///   first from the start of the window; the one still flowing at the end
///   is incomplete and counted apart);
/// - the **time to clog** of each avalanche, from its first egress (the
///   window's start for the first) to its last; the flow still going at the
///   end is a censored time, kept for the survival curve, not dropped;
/// - the **duration** of each clog, from the last egress before it to the
///   first after (one lasting to the end is censored);
/// - the **arch** at each clog ([`crate::arch`]): the chain of fewest discs
///   in contact (gap below `contact_tolerance`) from a disc touching a wall
///   left of the orifice to one touching a wall right of it, among the
///   discs within `arch_height` of the orifice: its discs, span and
///   largest angle. `discflow snapshot` draws the arch it finds in the
///   picture's world.
///
/// Combined over a point's replicas: the avalanche sizes' histogram and
/// complementary distribution `P(S >= s)`, their mean with its standard
/// error, the clogging probability per escaping disc (clogs / discs that
/// left), the Kaplan–Meier survival of the time to clog with its 95% band,
/// the clogs' mean duration, and the arches' sizes (mean, histogram),
/// spans and largest angles (means; how many exceed 180°). Figures: `ccdf-avalanches` (log-linear, a
/// line per point), `survival-clog` (a line per point) and
/// `avalanche-mean` (against the swept parameter); tables
/// `ccdf-avalanches.csv` and `survival-clog.csv` (with the band).
///
/// It needs every replica in the combination, so the run must not discard
/// the clogged ones: set `run.clog_time = inf`. It watches every step (an
/// `every` is refused).
///
/// ```toml
/// [[observers]]
/// type = "Clogging"
/// clog_time = 2000.0          # model time without egress that makes a clog
/// orifice = [0.0, 0.0]        # optional: where arches are looked for
/// arch_height = 5.0           # optional
/// contact_tolerance = 0.05    # optional
/// ```
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Clogging {
    /// Model time without egress that makes a clog.
    pub clog_time: f64,
    /// The orifice's centre, where arches are looked for.
    #[serde(default)]
    pub orifice: [f64; 2],
    /// Discs whose centres are within this height of the orifice can
    /// belong to an arch.
    #[serde(default = "default_arch_height")]
    pub arch_height: f64,
    /// Gap below which two discs, or a disc and a wall, are in contact.
    #[serde(default = "default_tolerance")]
    pub contact_tolerance: f64,
    #[serde(skip)]
    run: Watch,
}

fn default_arch_height() -> f64 {
    5.0
}

fn default_tolerance() -> f64 {
    0.05
}

/// One replica's watch over the flow, in steps.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
struct Watch {
    /// `clog_time` in steps, and a step's model time.
    threshold: u64,
    step_time: f64,
    /// Where the current avalanche started.
    flow_start: u64,
    /// The last egress of the current avalanche, if it has one.
    last_egress: Option<u64>,
    /// Discs out in the current avalanche.
    size: u64,
    /// The start of the current clog, while clogged.
    clogged_since: Option<u64>,
    /// Finished avalanches, their times to clog (steps), finished clogs'
    /// durations (steps).
    avalanches: Vec<u64>,
    times_to_clog: Vec<u64>,
    durations: Vec<u64>,
    egress: u64,
    /// The arch found at each clog, and how many clogs had none.
    #[serde(default)]
    arches: Vec<Arch>,
    #[serde(default)]
    no_arch: u64,
    /// The last step seen: where the window ended, when a monitor ended it
    /// before its planned length.
    #[serde(default)]
    now: u64,
}

/// What [`Clogging`] measured in one replica, times in model time.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ClogReplica {
    /// Clogs seen.
    pub clogs: u64,
    /// Discs that left.
    pub egress: u64,
    /// Sizes of the finished avalanches.
    pub avalanches: Vec<u64>,
    /// Discs out in the avalanche still flowing at the end (0 if clogged).
    pub open_avalanche: u64,
    /// Time to clog of each finished avalanche.
    pub times_to_clog: Vec<f64>,
    /// How long the flow still going at the end had lasted (censored).
    pub open_time: Option<f64>,
    /// Durations of the clogs that ended.
    pub clog_durations: Vec<f64>,
    /// How long the clog still going at the end had lasted (censored).
    pub open_clog: Option<f64>,
    /// The arch at each clog where one spans the orifice.
    pub arches: Vec<Arch>,
    /// Clogs where no chain of discs in contact spans it.
    pub no_arch: u64,
}

/// A mean and its standard error, over `count` values.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Mean {
    /// Values.
    pub count: u64,
    /// Their mean.
    pub mean: Option<f64>,
    /// Its standard error.
    pub stderr: Option<f64>,
}

impl Mean {
    fn of(values: &[f64]) -> Mean {
        let (mean, stderr) = mean_stderr(values);
        Mean {
            count: values.len() as u64,
            mean,
            stderr,
        }
    }
}

/// Avalanche sizes combined.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Avalanches {
    /// Mean size and its standard error.
    #[serde(flatten)]
    pub mean: Mean,
    /// Counts of each size.
    pub histogram: Histogram,
    /// `P(S >= s)`: `x` is s.
    pub ccdf: Ccdf,
    /// Its pointwise 95% band (Wilson's score interval for a proportion of
    /// the avalanches: each finished avalanche one independent sample).
    pub ccdf_lower: Vec<f64>,
    /// See `ccdf_lower`.
    pub ccdf_upper: Vec<f64>,
}

/// [`Clogging`] combined over a point's replicas.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ClogSummary {
    /// Replicas combined.
    pub replicas: u64,
    /// Clogs in all.
    pub clogs: u64,
    /// Discs that left in all.
    pub egress: u64,
    /// Clogs per escaping disc, with its binomial standard error.
    pub clog_probability: Mean,
    /// The finished avalanches.
    pub avalanche: Avalanches,
    /// Kaplan–Meier survival of the time to clog.
    pub time_to_clog: Survival,
    /// Durations of the clogs that ended (`count`), and how many were
    /// still going at the end.
    pub clog_duration: Mean,
    /// Clogs still going when their window ended.
    pub open_clogs: u64,
    /// The arches at the clogs.
    pub arch: ArchSummary,
}

/// The arches of a point's clogs.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ArchSummary {
    /// Clogs with an arch.
    pub found: u64,
    /// Clogs where no chain spanned the orifice.
    pub not_found: u64,
    /// Discs in an arch.
    pub size: Mean,
    /// Counts of each size.
    pub histogram: Histogram,
    /// Horizontal extent.
    pub span: Mean,
    /// The largest angle at a disc, degrees.
    pub max_angle: Mean,
    /// Arches with an angle above 180 degrees.
    pub above_180: u64,
}

impl Watch {
    /// After step `step` (and its egress events): a clog once more than
    /// `threshold` steps passed without egress; whether one began.
    fn after(&mut self, step: u64) -> bool {
        if self.clogged_since.is_some() {
            return false;
        }
        let quiet_from = self.last_egress.unwrap_or(self.flow_start);
        if step - quiet_from > self.threshold {
            self.clogged_since = Some(quiet_from);
            self.times_to_clog.push(quiet_from - self.flow_start);
            self.avalanches.push(self.size);
            self.size = 0;
            self.last_egress = None;
            return true;
        }
        false
    }

    fn result(&self, end: u64) -> ClogReplica {
        let t = |steps: u64| steps as f64 * self.step_time;
        let times = |v: &[u64]| v.iter().map(|&s| t(s)).collect();
        ClogReplica {
            clogs: self.times_to_clog.len() as u64,
            egress: self.egress,
            avalanches: self.avalanches.clone(),
            open_avalanche: if self.clogged_since.is_some() {
                0
            } else {
                self.size
            },
            times_to_clog: times(&self.times_to_clog),
            open_time: self
                .clogged_since
                .is_none()
                .then(|| t(end - self.flow_start)),
            clog_durations: times(&self.durations),
            open_clog: self.clogged_since.map(|c| t(end - c)),
            arches: self.arches.clone(),
            no_arch: self.no_arch,
        }
    }
}

impl Clogging {
    /// The arch spanning the orifice in `world`, if there is one.
    fn arch(&self, world: &World) -> Option<Arch> {
        let search = Search {
            centre: DVec2::from(self.orifice),
            height: self.arch_height,
            tolerance: self.contact_tolerance,
        };
        arch::find(&arch::discs_near(world, &search), self.contact_tolerance)
    }
}

fn fail(message: String) -> Error {
    Error::Run { step: 0, message }
}

#[typetag::serde]
impl Observer for Clogging {
    fn validate(&self) -> Result<(), FieldError> {
        if !(self.clog_time.is_finite() && self.clog_time > 0.0) {
            return Err(FieldError::new(
                "clog_time",
                format!(
                    "expected a positive, finite model time, got {}",
                    self.clog_time
                ),
            ));
        }
        discflow_core::error::positive("arch_height", self.arch_height)?;
        discflow_core::error::non_negative("contact_tolerance", self.contact_tolerance)?;
        if !self.orifice.iter().all(|c| c.is_finite()) {
            return Err(FieldError::new("orifice", "expected two finite numbers"));
        }
        Ok(())
    }

    fn validate_for(&self, model: &dyn discflow_core::Model) -> Result<(), FieldError> {
        crate::flow::needs_fixed_clock(model, "Clogging", "its clogs")
    }

    fn combines_every_replica(&self) -> bool {
        true
    }

    fn watches_every_step(&self) -> bool {
        true
    }

    fn setup(&mut self, _world: &World, plan: &RunPlan) -> Result<()> {
        let step_time = plan.step_time().ok_or_else(|| {
            fail("observer Clogging needs a model whose steps are of one length".into())
        })?;
        let steps = (self.clog_time / step_time).round();
        self.run = Watch {
            threshold: (steps as u64).max(1),
            step_time,
            ..Watch::default()
        };
        Ok(())
    }

    fn on_event(&mut self, event: &Event, info: &StepInfo) {
        if !matches!(event, Event::Egress { .. }) {
            return;
        }
        let w = &mut self.run;
        w.egress += 1;
        if let Some(since) = w.clogged_since.take() {
            // the clog ends: a new avalanche starts with this disc
            w.durations.push(info.step - since);
            w.flow_start = info.step;
            w.size = 0;
        }
        w.size += 1;
        w.last_egress = Some(info.step);
    }

    fn observe(&mut self, world: &World, info: &StepInfo) {
        self.run.now = info.step;
        if self.run.after(info.step) {
            match self.arch(world) {
                Some(a) => self.run.arches.push(a),
                None => self.run.no_arch += 1,
            }
        }
    }

    fn finish(&mut self, _world: &World, plan: &RunPlan) -> Result<serde_json::Value> {
        // it saw every step: the last is where the window ended, early
        // when `[unclog] max` ended it
        to_json(self.run.result(self.run.now), plan)
    }

    fn highlights(&self, world: &World) -> Vec<Highlight> {
        let p = world.particles();
        self.arch(world)
            .map(|a| Highlight {
                label: format!("arch: {} discs", a.discs.len()),
                path: a.discs.iter().map(|&i| p.position[i as usize]).collect(),
            })
            .into_iter()
            .collect()
    }

    fn save_state(&self) -> Result<serde_json::Value> {
        discflow_core::checkpoint::save_state(&self.run)
    }

    fn restore_state(&mut self, state: serde_json::Value) -> Result<()> {
        self.run = discflow_core::checkpoint::load_state("observer Clogging", state)?;
        Ok(())
    }

    fn merge(&self, results: &[serde_json::Value]) -> Option<serde_json::Value> {
        let parsed: Vec<ClogReplica> = discflow_core::observer::results_of(results);
        serde_json::to_value(summarise(&parsed)).ok()
    }

    fn figures(&self) -> Vec<FigureSpec> {
        vec![
            FigureSpec {
                stem: "ccdf-avalanches".into(),
                title: "avalanche sizes P(S >= s)".into(),
                x: Axis::linear("s (discs)"),
                y: Axis::log("P(S >= s)"),
                plot: Plot::Band {
                    x: "/avalanche/ccdf/x".into(),
                    y: "/avalanche/ccdf/p".into(),
                    lower: "/avalanche/ccdf_lower".into(),
                    upper: "/avalanche/ccdf_upper".into(),
                },
            },
            FigureSpec {
                stem: "survival-clog".into(),
                title: "time to clog, Kaplan-Meier".into(),
                x: Axis::linear("t ({time}s)"),
                y: Axis::linear("P(no clog by t)"),
                plot: Plot::Band {
                    x: "/time_to_clog/t".into(),
                    y: "/time_to_clog/s".into(),
                    lower: "/time_to_clog/lower".into(),
                    upper: "/time_to_clog/upper".into(),
                },
            },
            FigureSpec {
                stem: "avalanche-mean".into(),
                title: "mean avalanche size".into(),
                x: Axis::linear(""),
                y: Axis::linear("<S> (discs)"),
                plot: Plot::Points {
                    y: "/avalanche/mean".into(),
                    error: Some("/avalanche/stderr".into()),
                },
            },
        ]
    }

    fn tables(&self) -> Vec<TableSpec> {
        vec![
            TableSpec {
                stem: "ccdf-avalanches".into(),
                columns: vec![
                    ("s".into(), "/avalanche/ccdf/x".into()),
                    ("p".into(), "/avalanche/ccdf/p".into()),
                    ("lower".into(), "/avalanche/ccdf_lower".into()),
                    ("upper".into(), "/avalanche/ccdf_upper".into()),
                ],
            },
            TableSpec {
                stem: "survival-clog".into(),
                columns: vec![
                    ("t".into(), "/time_to_clog/t".into()),
                    ("S".into(), "/time_to_clog/s".into()),
                    ("lower".into(), "/time_to_clog/lower".into()),
                    ("upper".into(), "/time_to_clog/upper".into()),
                ],
            },
        ]
    }
}

/// Every replica's clogs together.
pub fn summarise(replicas: &[ClogReplica]) -> ClogSummary {
    let sizes: Vec<u64> = replicas
        .iter()
        .flat_map(|r| r.avalanches.iter().copied())
        .collect();
    let ended: Vec<f64> = replicas
        .iter()
        .flat_map(|r| r.times_to_clog.iter().copied())
        .collect();
    let open: Vec<f64> = replicas.iter().filter_map(|r| r.open_time).collect();
    let durations: Vec<f64> = replicas
        .iter()
        .flat_map(|r| r.clog_durations.iter().copied())
        .collect();
    let (clogs, egress) = replicas
        .iter()
        .fold((0, 0), |(c, e), r| (c + r.clogs, e + r.egress));
    let p = (egress > 0).then(|| clogs as f64 / egress as f64);
    let histogram = Histogram::from_samples(&sizes);
    ClogSummary {
        replicas: replicas.len() as u64,
        clogs,
        egress,
        clog_probability: Mean {
            count: egress,
            mean: p,
            stderr: p.map(|p| (p * (1.0 - p) / egress as f64).sqrt()),
        },
        avalanche: {
            let ccdf = histogram.ccdf();
            let (ccdf_lower, ccdf_upper) = ccdf.p.iter().map(|&p| wilson(p, sizes.len())).unzip();
            Avalanches {
                mean: Mean::of(&sizes.iter().map(|&s| s as f64).collect::<Vec<_>>()),
                ccdf,
                ccdf_lower,
                ccdf_upper,
                histogram,
            }
        },
        time_to_clog: Survival::kaplan_meier(&ended, &open),
        clog_duration: Mean::of(&durations),
        open_clogs: replicas.iter().filter(|r| r.open_clog.is_some()).count() as u64,
        arch: arches(replicas),
    }
}

/// Wilson's 95% score interval for a proportion `p` of `n` samples.
fn wilson(p: f64, n: usize) -> (f64, f64) {
    let (z2, n) = (1.96f64 * 1.96, n as f64);
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = (z2 * (p * (1.0 - p) / n + z2 / (4.0 * n * n))).sqrt() / (1.0 + z2 / n);
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

fn arches(replicas: &[ClogReplica]) -> ArchSummary {
    let all: Vec<&Arch> = replicas.iter().flat_map(|r| &r.arches).collect();
    let of = |f: &dyn Fn(&Arch) -> f64| Mean::of(&all.iter().map(|a| f(a)).collect::<Vec<_>>());
    let sizes: Vec<u64> = all.iter().map(|a| a.discs.len() as u64).collect();
    ArchSummary {
        found: all.len() as u64,
        not_found: replicas.iter().map(|r| r.no_arch).sum(),
        size: of(&|a| a.discs.len() as f64),
        histogram: Histogram::from_samples(&sizes),
        span: of(&|a| a.span),
        max_angle: of(&|a| a.max_angle),
        above_180: all.iter().filter(|a| a.max_angle > 180.0).count() as u64,
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Observer,
        name: "Clogging",
        summary: "clogs as a process: avalanche sizes and their CCDF, the clogging probability per disc, the time to clog (Kaplan-Meier, censored runs kept), clog durations, the arch at each clog",
        example: "type = \"Clogging\"\nclog_time = 2000.0   # model time without egress that makes a clog\norifice = [0.0, 0.0]   # optional\narch_height = 5.0   # optional\ncontact_tolerance = 0.05   # optional",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use discflow_core::DVec2;

    /// Runs the observer over `steps` steps with egress at the given steps.
    fn watch(egress: &[u64], steps: u64, threshold: u64) -> ClogReplica {
        let mut c = Clogging {
            clog_time: threshold as f64,
            orifice: [0.0; 2],
            arch_height: 5.0,
            contact_tolerance: 0.05,
            run: Watch {
                threshold,
                step_time: 1.0,
                ..Watch::default()
            },
        };
        for step in 1..=steps {
            let info = StepInfo {
                phase: discflow_core::Phase::Measure,
                step,
                time: step as f64,
                start: step as f64 - 1.0,
            };
            for _ in egress.iter().filter(|&&s| s == step) {
                let e = Event::Egress {
                    particle: 0,
                    position: DVec2::ZERO,
                };
                c.on_event(&e, &info);
            }
            c.run.after(step);
        }
        c.run.result(steps)
    }

    #[test]
    fn avalanches_clogs_and_censoring_of_a_hand_made_egress_sequence() {
        // threshold 10: egress at 2, 3, 3, 5 then quiet until 30 (a clog
        // from 5, seen at 16), flow again at 30, 31, 40, then quiet to the
        // end at 60: a second clog from 40, still going at the end
        let r = watch(&[2, 3, 3, 5, 30, 31, 40], 60, 10);
        assert_eq!(r.avalanches, [4, 3]);
        assert_eq!(r.times_to_clog, [5.0, 10.0]); // 0 -> 5, 30 -> 40
        assert_eq!(r.clog_durations, [25.0]); // 5 -> 30
        assert_eq!(r.open_clog, Some(20.0)); // 40 -> 60
        assert_eq!(
            (r.open_time, r.open_avalanche, r.clogs, r.egress),
            (None, 0, 2, 7)
        );
        // a run that never clogs: one censored time, its discs apart
        let r = watch(&[4, 9, 14, 19], 25, 10);
        assert!(r.avalanches.is_empty() && r.times_to_clog.is_empty());
        assert_eq!((r.open_time, r.open_avalanche), (Some(25.0), 4));
        // a stretch of exactly the threshold is not a clog
        // (10 quiet steps, 6 to 15, as the engine's clog_time counts them)
        assert_eq!(watch(&[5, 16], 20, 10).clogs, 0);
        assert_eq!(watch(&[5, 17], 20, 10).clogs, 1);
    }

    #[test]
    fn replicas_combine_into_distributions_and_a_survival_curve() {
        let a = watch(&[2, 3, 3, 5, 30, 31, 40], 60, 10);
        let b = watch(&[4, 9, 14, 19], 25, 10);
        let s = summarise(&[a, b]);
        assert_eq!((s.replicas, s.clogs, s.egress, s.open_clogs), (2, 2, 11, 1));
        assert_eq!(s.avalanche.mean.mean, Some(3.5));
        assert_eq!(s.avalanche.ccdf.x, [3, 4]);
        // the band: P(S >= 3) = 1 of 2 avalanches, P(S >= 4) = 1/2, whose
        // Wilson 95% intervals are (0.342, 1) and (0.0945, 0.9055)
        let band = |k: usize| (s.avalanche.ccdf_lower[k], s.avalanche.ccdf_upper[k]);
        assert!(
            (band(0).0 - 0.3424).abs() < 1e-4 && band(0).1 == 1.0,
            "{:?}",
            band(0)
        );
        assert!((band(1).0 - 0.0945).abs() < 1e-4 && (band(1).1 - 0.9055).abs() < 1e-4);
        assert_eq!(wilson(0.5, 4).0.mul_add(1e3, 0.0).round(), 150.0);
        assert_eq!(s.clog_probability.mean, Some(2.0 / 11.0));
        // times to clog 5, 10 and one censored at 25
        assert_eq!(s.time_to_clog.t, [0.0, 5.0, 10.0]);
        let want = [1.0, 2.0 / 3.0, 1.0 / 3.0];
        assert!(
            s.time_to_clog
                .s
                .iter()
                .zip(want)
                .all(|(a, b)| (a - b).abs() < 1e-15)
        );
        assert_eq!(s.clog_duration.mean, Some(25.0));
    }
}
