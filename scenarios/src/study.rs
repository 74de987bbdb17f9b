//! A study: one scenario file with its sweep, its normalisation reference
//! and its companion runs — every set of runs it asks for.
//!
//! ```toml
//! [sweep]                                  # cartesian product, first key outermost
//! "boundaries.1.height" = [9.0, 10.0, 11.0, 12.0, 13.5, 15.0, 17.0, 20.0]
//! "model.proposal.alpha" = [0.333, 0.439]
//!
//! [normalize]                              # J_o: the same scenario without the obstacle
//! remove = ["boundaries.1"]
//! replicas = 45                            # optional, default run.replicas
//!
//! [[companions]]                           # J_i: each point again in the cut hopper
//! name = "cut"
//! label = "J_i"
//! copy = { "boundaries.0.cut" = "boundaries.1.height" }   # set a path to another's value
//! set = { }                                # optional plain overrides
//! replicas = 13                            # optional
//!
//! [plot]                                   # optional: what the figures put on the axes
//! x = "boundaries.1.height"
//! x_label = "H/d"
//! curves = "model.proposal.alpha"
//! curve_label = "α"
//!
//! [[analyses]]                             # optional: computed from every point's summary
//! type = "BeverlooFit"                     # J = C (w - k d)^β against the swept width
//! ```
//!
//! Every run set (a point, a point's companion, a reference) is a complete
//! [`LoadedScenario`]; its replicas' seeds derive from the scenario seed, the
//! run set's [`RunKind::seed_key`] and the replica.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::load::{self, LoadedScenario, STUDY_TABLES};
use crate::results::Params;
use crate::source::{
    Override, ScenarioError, Source, compare_paths, get_path, remove_path, set_path, split_path,
};

/// Which run set of a study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum RunKind {
    /// Sweep point `p`.
    Point(usize),
    /// Companion `c` of point `p`.
    Companion {
        /// The point.
        point: usize,
        /// Index in `[[companions]]`.
        companion: usize,
    },
    /// Normalisation reference `k`.
    Reference(usize),
}

impl RunKind {
    /// The "point" number that enters the seed: `p`, `(2 + c) << 48 | p`,
    /// `1 << 62 | k`. Distinct for every run set, independent of how many
    /// there are.
    pub fn seed_key(&self) -> u64 {
        match *self {
            RunKind::Point(p) => p as u64,
            RunKind::Companion { point, companion } => {
                ((2 + companion as u64) << 48) | point as u64
            }
            RunKind::Reference(k) => (1u64 << 62) | k as u64,
        }
    }

    /// File stem of its replica files: `p0003`, `p0003-cut`, `ref0001`.
    pub fn stem(&self, companions: &[Companion]) -> String {
        match *self {
            RunKind::Point(p) => format!("p{p:04}"),
            RunKind::Companion { point, companion } => {
                format!("p{point:04}-{}", companions[companion].name)
            }
            RunKind::Reference(k) => format!("ref{k:04}"),
        }
    }
}

/// One set of replicas of one system.
#[derive(Debug, Clone)]
pub struct RunSet {
    /// Which one.
    pub kind: RunKind,
    /// Its replica files' stem.
    pub stem: String,
    /// The system.
    pub loaded: LoadedScenario,
    /// How many replicas.
    pub replicas: u32,
}

/// `[[companions]]`: every point runs again with some fields changed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Companion {
    /// Names its results (`companions.<name>` in the summary) and files.
    pub name: String,
    /// Label in figures and tables (default: the name).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// `target = source`: set the path `target` to the point's value at `source`.
    #[serde(default)]
    pub copy: toml::Table,
    /// Plain overrides: path = value.
    #[serde(default)]
    pub set: toml::Table,
    /// Replicas (default `run.replicas`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub replicas: Option<u32>,
}

impl Companion {
    /// The label, or the name.
    pub fn label(&self) -> &str {
        self.label.as_deref().unwrap_or(&self.name)
    }
}

/// `[normalize]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Normalize {
    /// Entries to remove for the reference system (`boundaries.1`).
    pub remove: Vec<String>,
    /// Replicas of each reference (default `run.replicas`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub replicas: Option<u32>,
}

/// `[plot]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlotSpec {
    /// Swept path on the horizontal axis (default: the first).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x: Option<String>,
    /// Its axis label (default: the path).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_label: Option<String>,
    /// Swept path that makes one curve per value (default: the second).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub curves: Option<String>,
    /// Its label in legends (default: the path).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub curve_label: Option<String>,
}

/// A sweep point: its parameters and its run sets.
#[derive(Debug, Clone)]
pub struct Point {
    /// Swept paths and their values at this point.
    pub values: Params,
    /// Index of its run set in [`Study::runs`].
    pub run: usize,
    /// Index of its reference in [`Study::references`].
    pub reference: Option<usize>,
    /// Its companions' run sets, in `[[companions]]` order.
    pub companions: Vec<usize>,
}

/// A whole scenario file, expanded.
#[derive(Debug, Clone)]
pub struct Study {
    /// The file.
    pub source: Source,
    /// Command-line overrides.
    pub overrides: Vec<Override>,
    /// The document after the overrides (what `scenario.toml` records).
    pub document: toml::Table,
    /// Scenario name.
    pub name: String,
    /// Swept paths, in order.
    pub sweep: Vec<(String, Vec<toml::Value>)>,
    /// `[normalize]`, if any.
    pub normalize: Option<Normalize>,
    /// `[[companions]]`.
    pub companions: Vec<Companion>,
    /// `[plot]`.
    pub plot: PlotSpec,
    /// `[[analyses]]`, in file order.
    pub analyses: Vec<Box<dyn discflow_core::Analysis>>,
    /// Every run set: each point followed by its companions, then the references.
    pub runs: Vec<RunSet>,
    /// The sweep points.
    pub points: Vec<Point>,
    /// Indices in `runs` of the references.
    pub references: Vec<usize>,
}

/// One unit of work: replica `replica` of run set `run`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Task {
    /// Index in [`Study::runs`].
    pub run: usize,
    /// Replica.
    pub replica: u32,
}

impl Study {
    /// Reads and expands a scenario file.
    pub fn load_file(
        path: &std::path::Path,
        overrides: &[Override],
    ) -> Result<Self, ScenarioError> {
        let (file, text) = load::read_file(path)?;
        Self::load_text(&file, &text, overrides)
    }

    /// Expands scenario text; `file` names it in messages.
    pub fn load_text(
        file: &str,
        text: &str,
        overrides: &[Override],
    ) -> Result<Self, ScenarioError> {
        let (source, document) = load::parse_document(file, text, overrides)?;
        let mut base = document.clone();
        let meta = Meta::take(&mut base, &|field: &str, msg: String| {
            source.error(field, msg, overrides)
        })?;
        let mut build = Builder::new(&source, overrides, base, &meta);
        for (p, combo) in cartesian(&meta.sweep).into_iter().enumerate() {
            build.point(p, &combo)?;
        }
        Ok(build.finish(document))
    }

    /// Every task, in canonical order: run sets in order, replicas in order.
    pub fn tasks(&self) -> Vec<Task> {
        self.runs
            .iter()
            .enumerate()
            .flat_map(|(run, set)| (0..set.replicas).map(move |replica| Task { run, replica }))
            .collect()
    }

    /// The seed of a task.
    pub fn seed(&self, task: Task) -> u64 {
        let set = &self.runs[task.run];
        discflow_core::rng::run_seed(
            set.loaded.scenario.seed,
            set.kind.seed_key(),
            task.replica as u64,
        )
    }

    /// Whether the study sweeps anything or has more than one run set.
    pub fn is_single(&self) -> bool {
        self.runs.len() == 1
    }

    /// The figures' horizontal axis: a swept path, and its label.
    pub fn x_axis(&self) -> Option<(String, String)> {
        let path = self
            .plot
            .x
            .clone()
            .or_else(|| self.sweep.first().map(|s| s.0.clone()))?;
        let label = self.plot.x_label.clone().unwrap_or_else(|| path.clone());
        Some((path, label))
    }

    /// The swept path that makes one curve per value, and its label.
    pub fn curve_axis(&self) -> Option<(String, String)> {
        let (x, _) = self.x_axis()?;
        let path = self
            .plot
            .curves
            .clone()
            .or_else(|| self.sweep.iter().map(|s| s.0.clone()).find(|p| *p != x))?;
        let label = self
            .plot
            .curve_label
            .clone()
            .unwrap_or_else(|| path.clone());
        Some((path, label))
    }
}

impl Study {
    /// The `[[analyses]]` entries with their keys in `summary.json`'s
    /// `analyses` (the type name, `Name_2` for a second of the same type).
    pub fn keyed_analyses(&self) -> Vec<(&dyn discflow_core::Analysis, String)> {
        let keys = discflow_core::observer::keys(self.analyses.iter().map(|a| a.typetag_name()));
        self.analyses.iter().map(|a| a.as_ref()).zip(keys).collect()
    }
}

/// The study tables of a scenario file, read and checked.
struct Meta {
    sweep: Vec<(String, Vec<toml::Value>)>,
    normalize: Option<Normalize>,
    companions: Vec<Companion>,
    plot: PlotSpec,
    analyses: Vec<Box<dyn discflow_core::Analysis>>,
}

impl Meta {
    /// Takes the study tables out of `base`, which is then the base system.
    fn take(
        base: &mut toml::Table,
        at: &impl Fn(&str, String) -> ScenarioError,
    ) -> Result<Self, ScenarioError> {
        let tables: BTreeMap<&str, toml::Value> = STUDY_TABLES
            .iter()
            .filter_map(|t| base.remove(*t).map(|v| (*t, v)))
            .collect();
        let meta = Meta {
            sweep: parse_sweep(tables.get("sweep"), at)?,
            normalize: typed(tables.get("normalize"), "normalize", at)?,
            companions: typed(tables.get("companions"), "companions", at)?.unwrap_or_default(),
            plot: typed(tables.get("plot"), "plot", at)?.unwrap_or_default(),
            analyses: typed(tables.get("analyses"), "analyses", at)?.unwrap_or_default(),
        };
        let swept: Vec<String> = meta.sweep.iter().map(|s| s.0.clone()).collect();
        for (k, a) in meta.analyses.iter().enumerate() {
            a.validate(&swept)
                .map_err(|e| at(&format!("analyses.{k}.{}", e.field), e.message))?;
        }
        check_meta(
            &meta.sweep,
            &meta.normalize,
            &meta.companions,
            &meta.plot,
            at,
        )?;
        Ok(meta)
    }
}

/// Builds a study's run sets point by point.
struct Builder<'a> {
    source: &'a Source,
    overrides: &'a [Override],
    base: toml::Table,
    meta: &'a Meta,
    /// The command-line overrides that are parameters of the systems
    /// (overrides of the study tables shape the study instead: no
    /// `sweep."model.dt"` column).
    cli_params: Params,
    runs: Vec<RunSet>,
    points: Vec<Point>,
    /// Each reference's run set, and the index of the reference with the
    /// kept swept values of its key.
    reference_sets: Vec<RunSet>,
    reference_of: BTreeMap<String, usize>,
}

impl<'a> Builder<'a> {
    fn new(
        source: &'a Source,
        overrides: &'a [Override],
        base: toml::Table,
        meta: &'a Meta,
    ) -> Self {
        let mut cli_params = load::params_of(overrides);
        cli_params.retain(|path, _| {
            let head = path.split('.').next().unwrap_or("");
            !STUDY_TABLES.contains(&head)
        });
        Self {
            source,
            overrides,
            base,
            meta,
            cli_params,
            runs: Vec::new(),
            points: Vec::new(),
            reference_sets: Vec::new(),
            reference_of: BTreeMap::new(),
        }
    }

    fn at(&self, field: &str, message: String) -> ScenarioError {
        self.source.error(field, message, self.overrides)
    }

    /// Sweep point `p` (`combo`: the index of each swept value), its
    /// companions and its reference.
    fn point(&mut self, p: usize, combo: &[usize]) -> Result<(), ScenarioError> {
        let point_overrides = sweep_overrides(self.source, &self.meta.sweep, combo);
        let mut origins = self.overrides.to_vec();
        origins.extend(point_overrides.iter().cloned());
        let mut doc = self.base.clone();
        for o in &point_overrides {
            set_path(&mut doc, &o.path, o.value.clone())
                .map_err(|m| self.at(&format!("sweep.{}", o.path), m))?;
        }
        let values: Params = load::params_of(&point_overrides);
        let mut params = self.cli_params.clone();
        params.extend(values.clone());
        let loaded = load::load_doc(self.source, doc.clone(), &origins, params.clone())?;
        let run = self.push(RunKind::Point(p), loaded, None);
        let companions = self.companions(p, &doc, &origins, &params)?;
        let reference = match &self.meta.normalize {
            Some(norm) => Some(self.reference(norm, &point_overrides)?),
            None => None,
        };
        self.points.push(Point {
            values,
            run,
            reference,
            companions,
        });
        Ok(())
    }

    /// Adds a run set; its replicas are `replicas` or the scenario's.
    fn push(&mut self, kind: RunKind, loaded: LoadedScenario, replicas: Option<u32>) -> usize {
        let replicas = replicas.unwrap_or(loaded.scenario.run.replicas);
        self.runs.push(RunSet {
            kind,
            stem: kind.stem(&self.meta.companions),
            loaded,
            replicas,
        });
        self.runs.len() - 1
    }

    /// Point `p`'s companions: its document with each companion's copies
    /// and overrides.
    fn companions(
        &mut self,
        p: usize,
        doc: &toml::Table,
        origins: &[Override],
        params: &Params,
    ) -> Result<Vec<usize>, ScenarioError> {
        let mut sets = Vec::new();
        for (c, comp) in self.meta.companions.iter().enumerate() {
            let mut cdoc = doc.clone();
            let mut corigins = origins.to_vec();
            for (target, source_path) in &comp.copy {
                let from = source_path.as_str().unwrap_or_default();
                let value = get_path(&cdoc, from).ok_or_else(|| {
                    self.at(
                        &format!("companions.{c}.copy"),
                        format!("there is no `{from}` to copy into `{target}`"),
                    )
                })?;
                set_path(&mut cdoc, target, value.clone())
                    .map_err(|m| self.at(&format!("companions.{c}.copy"), m))?;
                corigins.push(Override {
                    origin: format!("[[companions]] {} copy {target} = {from}", comp.name),
                    path: target.clone(),
                    value,
                    location: self.source.locate(&format!("companions.{c}.copy.{target}")),
                });
            }
            for (target, value) in &comp.set {
                set_path(&mut cdoc, target, value.clone())
                    .map_err(|m| self.at(&format!("companions.{c}.set"), m))?;
                corigins.push(Override {
                    origin: format!("[[companions]] {} set {target}", comp.name),
                    path: target.clone(),
                    value: value.clone(),
                    location: self.source.locate(&format!("companions.{c}.set.{target}")),
                });
            }
            let loaded = load::load_doc(self.source, cdoc, &corigins, params.clone())?;
            let kind = RunKind::Companion {
                point: p,
                companion: c,
            };
            sets.push(self.push(kind, loaded, comp.replicas));
        }
        Ok(sets)
    }

    /// The reference of a point: the base system with the swept values that
    /// touch no removed entry, and the removed entries gone; one per
    /// distinct set of such values, shared by the points that have it.
    fn reference(
        &mut self,
        norm: &Normalize,
        point_overrides: &[Override],
    ) -> Result<usize, ScenarioError> {
        let kept: Vec<&Override> = point_overrides
            .iter()
            .filter(|o| {
                !norm
                    .remove
                    .iter()
                    .any(|r| o.path == *r || o.path.starts_with(&format!("{r}.")))
            })
            .collect();
        let key = kept
            .iter()
            .map(|o| o.to_arg())
            .collect::<Vec<_>>()
            .join("&");
        if let Some(k) = self.reference_of.get(&key) {
            return Ok(*k);
        }
        let k = self.reference_sets.len();
        let mut rdoc = self.base.clone();
        let mut rorigins = self.overrides.to_vec();
        for o in &kept {
            set_path(&mut rdoc, &o.path, o.value.clone())
                .map_err(|m| self.at(&format!("sweep.{}", o.path), m))?;
            rorigins.push((*o).clone());
        }
        // remove from the highest index down, so the indices stay valid:
        // `boundaries.10` before `boundaries.9`
        let mut order: Vec<&String> = norm.remove.iter().collect();
        order.sort_by(|a, b| compare_paths(b, a));
        for r in order {
            remove_path(&mut rdoc, r)
                .map_err(|m| self.at("normalize.remove", format!("cannot remove `{r}`: {m}")))?;
        }
        let mut rparams = self.cli_params.clone();
        rparams.extend(kept.iter().map(|o| {
            (
                o.path.clone(),
                serde_json::to_value(&o.value).unwrap_or_default(),
            )
        }));
        let loaded = load::load_doc(self.source, rdoc, &rorigins, rparams)?;
        let kind = RunKind::Reference(k);
        let replicas = norm.replicas.unwrap_or(loaded.scenario.run.replicas);
        self.reference_sets.push(RunSet {
            kind,
            stem: kind.stem(&self.meta.companions),
            loaded,
            replicas,
        });
        self.reference_of.insert(key, k);
        Ok(k)
    }

    /// The study: every point with its companions, then the references.
    fn finish(mut self, document: toml::Table) -> Study {
        let meta = self.meta;
        let first_reference = self.runs.len();
        let references = (0..self.reference_sets.len())
            .map(|k| first_reference + k)
            .collect();
        self.runs.append(&mut self.reference_sets);
        let name = self.runs[0].loaded.scenario.name.clone();
        Study {
            source: self.source.clone(),
            overrides: self.overrides.to_vec(),
            document,
            name,
            sweep: meta.sweep.clone(),
            normalize: meta.normalize.clone(),
            companions: meta.companions.clone(),
            plot: meta.plot.clone(),
            analyses: meta.analyses.clone(),
            runs: self.runs,
            points: self.points,
            references,
        }
    }
}

fn typed<T: serde::de::DeserializeOwned>(
    value: Option<&toml::Value>,
    table: &str,
    at: &impl Fn(&str, String) -> ScenarioError,
) -> Result<Option<T>, ScenarioError> {
    let Some(v) = value else { return Ok(None) };
    serde_path_to_error::deserialize(v.clone())
        .map(Some)
        .map_err(|e| {
            // serde_path_to_error writes `[0].type`; scenario paths are `0.type`
            let path = e.path().to_string().replace(['[', ']'], "");
            let field = if path == "." || path.is_empty() {
                table.to_string()
            } else {
                format!("{table}.{path}")
            };
            at(
                &field,
                e.inner().message().lines().next().unwrap_or("").to_string(),
            )
        })
}

fn parse_sweep(
    value: Option<&toml::Value>,
    at: &impl Fn(&str, String) -> ScenarioError,
) -> Result<Vec<(String, Vec<toml::Value>)>, ScenarioError> {
    let Some(value) = value else {
        return Ok(Vec::new());
    };
    let Some(table) = value.as_table() else {
        return Err(at("sweep", "expected a table of path = [values]".into()));
    };
    let mut out = Vec::new();
    for (path, values) in table {
        let field = format!("sweep.{path}");
        let Some(list) = values.as_array() else {
            return Err(at(
                &field,
                format!("expected a list of values, got {}", values.type_str()),
            ));
        };
        if list.is_empty() {
            return Err(at(&field, "expected at least one value".into()));
        }
        split_path(path).map_err(|m| at(&field, m))?;
        if STUDY_TABLES.contains(&path.split('.').next().unwrap_or("")) {
            return Err(at(
                &field,
                "a sweep cannot change the sweep, normalize, companions, plot or analyses tables"
                    .into(),
            ));
        }
        out.push((path.clone(), list.clone()));
    }
    Ok(out)
}

fn check_meta(
    sweep: &[(String, Vec<toml::Value>)],
    normalize: &Option<Normalize>,
    companions: &[Companion],
    plot: &PlotSpec,
    at: &impl Fn(&str, String) -> ScenarioError,
) -> Result<(), ScenarioError> {
    if let Some(n) = normalize {
        if n.remove.is_empty() {
            return Err(at(
                "normalize.remove",
                "expected at least one entry to remove, such as \"boundaries.1\"".into(),
            ));
        }
        if n.replicas == Some(0) {
            return Err(at(
                "normalize.replicas",
                "expected at least 1 replica".into(),
            ));
        }
    }
    let mut names = std::collections::BTreeSet::new();
    for (c, comp) in companions.iter().enumerate() {
        let ok = !comp.name.is_empty()
            && comp
                .name
                .chars()
                .all(|ch| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-');
        if !ok {
            return Err(at(
                &format!("companions.{c}.name"),
                format!("`{}`: use letters, digits, '-' or '_'", comp.name),
            ));
        }
        if !names.insert(comp.name.clone()) {
            return Err(at(
                &format!("companions.{c}.name"),
                format!("a second companion named `{}`", comp.name),
            ));
        }
        if comp.replicas == Some(0) {
            return Err(at(
                &format!("companions.{c}.replicas"),
                "expected at least 1 replica".into(),
            ));
        }
        for (target, from) in &comp.copy {
            if !from.is_str() {
                return Err(at(
                    &format!("companions.{c}.copy.{target}"),
                    "expected the path to copy from, as a string".into(),
                ));
            }
        }
    }
    for (field, path) in [("plot.x", &plot.x), ("plot.curves", &plot.curves)] {
        if let Some(p) = path
            && !sweep.iter().any(|(s, _)| s == p)
        {
            return Err(at(field, format!("`{p}` is not a swept path")));
        }
    }
    Ok(())
}

/// Every combination of the swept values, first path outermost.
fn cartesian(sweep: &[(String, Vec<toml::Value>)]) -> Vec<Vec<usize>> {
    let mut combos = vec![Vec::new()];
    for (_, values) in sweep {
        combos = combos
            .into_iter()
            .flat_map(|c| (0..values.len()).map(move |i| [c.clone(), vec![i]].concat()))
            .collect();
    }
    combos
}

fn sweep_overrides(
    source: &Source,
    sweep: &[(String, Vec<toml::Value>)],
    combo: &[usize],
) -> Vec<Override> {
    sweep
        .iter()
        .zip(combo)
        .map(|((path, values), &i)| {
            let value = values[i].clone();
            let shown = Override::from_option("", path, value.clone()).to_arg();
            Override {
                origin: format!("[sweep] {}", shown.replacen('=', " = ", 1)),
                path: path.clone(),
                value,
                location: source.locate(&format!("sweep.{path}")),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#"
name = "s"
seed = 3
[[particles]]
count = 50
diameter = 1.0
[[boundaries]]
type = "Hopper"
height = 30.0
angle = 0.3
[[boundaries]]
type = "DiscObstacle"
diameter = 4.0
height = 6.0
[model]
type = "MonteCarlo"
proposal = { type = "GaussianTetris", alpha = 0.333 }
[run]
replicas = 2
"#;

    fn study(extra: &str) -> Result<Study, ScenarioError> {
        Study::load_text("s.toml", &format!("{BASE}{extra}"), &[])
    }

    #[test]
    fn sweep_expands_to_the_cartesian_product_first_key_outermost() {
        let s = study(
            "[sweep]\n\"boundaries.1.height\" = [6.0, 8.0, 10.0]\n\"model.proposal.alpha\" = [0.333, 0.439]\n",
        )
        .unwrap();
        assert_eq!(s.points.len(), 6);
        let h = |p: usize| s.points[p].values["boundaries.1.height"].as_f64().unwrap();
        let a = |p: usize| s.points[p].values["model.proposal.alpha"].as_f64().unwrap();
        assert_eq!((h(0), a(0)), (6.0, 0.333));
        assert_eq!((h(1), a(1)), (6.0, 0.439));
        assert_eq!((h(5), a(5)), (10.0, 0.439));
        assert_eq!(s.tasks().len(), 12);
        // the swept value reaches the system
        let set = &s.runs[s.points[3].run];
        assert_eq!(set.loaded.scenario.boundaries.len(), 2);
        assert!(format!("{:?}", set.loaded.scenario.boundaries[1]).contains("height: 8.0"));
    }

    #[test]
    fn seeds_derive_from_scenario_seed_point_and_replica() {
        let s = study("[sweep]\n\"model.proposal.alpha\" = [0.3, 0.4]\n[normalize]\nremove = [\"boundaries.1\"]\n").unwrap();
        let seeds: Vec<u64> = s.tasks().into_iter().map(|t| s.seed(t)).collect();
        let unique: std::collections::BTreeSet<_> = seeds.iter().collect();
        assert_eq!(unique.len(), seeds.len(), "two runs share a seed");
        let t = s.tasks()[1];
        assert_eq!(s.seed(t), discflow_core::rng::run_seed(3, 0, 1));
        let reference = s
            .tasks()
            .into_iter()
            .find(|t| s.runs[t.run].kind == RunKind::Reference(1))
            .unwrap();
        assert_eq!(
            s.seed(reference),
            discflow_core::rng::run_seed(3, (1 << 62) | 1, reference.replica as u64)
        );
    }

    #[test]
    fn one_reference_per_value_of_the_parameters_it_keeps() {
        let s = study(
            "[sweep]\n\"boundaries.1.height\" = [6.0, 8.0]\n\"model.proposal.alpha\" = [0.333, 0.439]\n[normalize]\nremove = [\"boundaries.1\"]\nreplicas = 3\n",
        )
        .unwrap();
        assert_eq!(s.references.len(), 2);
        assert_eq!(
            s.points
                .iter()
                .map(|p| p.reference.unwrap())
                .collect::<Vec<_>>(),
            vec![0, 1, 0, 1]
        );
        let r = &s.runs[s.references[1]];
        assert_eq!(r.replicas, 3);
        assert_eq!(
            r.loaded.scenario.boundaries.len(),
            1,
            "the obstacle is removed"
        );
        assert_eq!(r.loaded.params["model.proposal.alpha"], 0.439);
        assert!(!r.loaded.params.contains_key("boundaries.1.height"));
    }

    #[test]
    fn normalize_removes_entries_in_index_order_not_text_order() {
        // eleven boundaries: the hopper and ten small obstacles at heights 5..14
        let mut text = BASE.replace(
            "[[boundaries]]\ntype = \"DiscObstacle\"\ndiameter = 4.0\nheight = 6.0\n",
            "",
        );
        for k in 0..10 {
            text.push_str(&format!(
                "[[boundaries]]\ntype = \"DiscObstacle\"\ndiameter = 0.5\nheight = {}.0\nx = {}.0\n",
                5 + k,
                (k % 3) - 1
            ));
        }
        // "boundaries.2" sorts after "boundaries.10" as text; removing it
        // first would shift the tenth out of range
        text.push_str("[normalize]\nremove = [\"boundaries.2\", \"boundaries.10\"]\n");
        let s = Study::load_text("s.toml", &text, &[]).unwrap_or_else(|e| panic!("{e}"));
        let r = &s.runs[s.references[0]].loaded.scenario.boundaries;
        assert_eq!(r.len(), 9);
        let heights: Vec<f64> = r[1..]
            .iter()
            .filter_map(|b| b.bounds())
            .map(|bb| 0.5 * (bb.min.y + bb.max.y))
            .collect();
        // obstacle 1 (height 6) and obstacle 9 (height 14) are gone
        assert_eq!(heights, [5.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 13.0]);
        assert_eq!(
            crate::source::compare_paths("boundaries.9", "boundaries.10"),
            std::cmp::Ordering::Less
        );
    }

    #[test]
    fn companions_copy_values_from_the_point() {
        let s = study(
            "[sweep]\n\"boundaries.1.height\" = [6.0, 8.0]\n[[companions]]\nname = \"cut\"\ncopy = { \"boundaries.0.cut\" = \"boundaries.1.height\" }\nreplicas = 1\n",
        )
        .unwrap();
        let c = &s.runs[s.points[1].companions[0]];
        assert_eq!(c.stem, "p0001-cut");
        assert_eq!(c.replicas, 1);
        assert_eq!(
            c.loaded.scenario.boundaries[0].container().unwrap().exit,
            Some(8.0)
        );
    }

    #[test]
    fn bad_study_tables_are_clear_errors() {
        let e = |extra: &str| match study(extra) {
            Ok(_) => panic!("loaded: {extra}"),
            Err(e) => e.to_string(),
        };
        assert_eq!(
            e("[sweep]\n\"boundaries.1.hieght\" = [6.0]\n"),
            "s.toml:21:1: boundaries.1.hieght: unknown field `hieght`, expected one of `diameter`, `height`, `x` (set by [sweep] boundaries.1.hieght = 6.0)"
        );
        assert_eq!(
            e("[sweep]\n\"model.proposal.alpha\" = []\n"),
            "s.toml:21:1: sweep.model.proposal.alpha: expected at least one value"
        );
        assert_eq!(
            e("[normalize]\nremove = [\"boundaries.4\"]\n"),
            "s.toml:21:1: normalize.remove: cannot remove `boundaries.4`: `boundaries` has 2 entries: index 4 is out of range"
        );
        assert_eq!(
            e("[sweep]\n\"boundaries.1.diameter\" = [16.0]\n"),
            "s.toml:21:1: boundaries.1: the obstacle crosses the container walls (by 0.762 d); move it up or make it smaller (set by [sweep] boundaries.1.diameter = 16.0)"
        );
        assert_eq!(
            e("[plot]\nx = \"seed\"\n"),
            "s.toml:21:1: plot.x: `seed` is not a swept path"
        );
    }
}
