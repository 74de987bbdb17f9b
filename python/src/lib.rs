//! `discflow._discflow`: scenarios loaded and run by the engine the
//! command line uses (the same loader, runner and figures, so the same
//! bytes). The Python package `discflow` (`python/discflow/`) wraps it
//! with keyword arguments, result tables and docstrings.

use std::path::PathBuf;
use std::time::Duration;

use discflow_scenarios::{Override, ProgressMode, RunError, RunOptions, Study, embedded, runner};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

create_exception!(
    _discflow,
    ScenarioError,
    PyValueError,
    "A scenario, override or option discflow cannot use; the message says \
     where (`file:line:col: path: ...`) and what was expected, as the \
     command line does."
);
create_exception!(
    _discflow,
    RunFailure,
    PyRuntimeError,
    "A run that could not finish: an output folder that cannot be written, \
     or a simulation that blew up."
);

/// Where a scenario's text comes from: a file (whose folder relative
/// paths in it are taken from) or a string.
#[derive(Clone)]
enum Source {
    File(PathBuf),
    Text { label: String, text: String },
}

/// A scenario (a single system or a whole study with its sweep), checked
/// when made; it is loaded again for each run, so a run sees the file as
/// it was when the scenario was made only when made from text.
#[pyclass(module = "discflow._discflow", frozen)]
struct Scenario {
    source: Source,
    set: Vec<String>,
    name: String,
}

fn scenario_error(message: impl std::fmt::Display) -> PyErr {
    ScenarioError::new_err(message.to_string())
}

fn overrides(set: &[String]) -> PyResult<Vec<Override>> {
    set.iter()
        .map(|s| Override::parse(s).map_err(scenario_error))
        .collect()
}

impl Scenario {
    fn new(source: Source, set: Vec<String>) -> PyResult<Self> {
        let study = load(&source, &overrides(&set)?)?;
        Ok(Self {
            source,
            set,
            name: study.name,
        })
    }
}

fn load(source: &Source, overrides: &[Override]) -> PyResult<Study> {
    match source {
        Source::File(path) => Study::load_file(path, overrides),
        Source::Text { label, text } => Study::load_text(label, text, overrides),
    }
    .map_err(scenario_error)
}

#[pymethods]
impl Scenario {
    /// The scenario in the TOML file `path`, with `set` overrides
    /// (`PATH=VALUE` strings, as `--set` takes them).
    #[staticmethod]
    #[pyo3(signature = (path, set = Vec::new()))]
    fn from_file(path: PathBuf, set: Vec<String>) -> PyResult<Self> {
        Self::new(Source::File(path), set)
    }

    /// The scenario in the TOML text `text`; `label` names it in messages.
    #[staticmethod]
    #[pyo3(signature = (text, set = Vec::new(), label = "<string>".to_string()))]
    fn from_toml(text: String, set: Vec<String>, label: String) -> PyResult<Self> {
        Self::new(Source::Text { label, text }, set)
    }

    /// An embedded scenario by name (`discflow example` lists them).
    #[staticmethod]
    #[pyo3(signature = (name, set = Vec::new()))]
    fn example(name: &str, set: Vec<String>) -> PyResult<Self> {
        let text = embedded::get(name).ok_or_else(|| {
            scenario_error(format!(
                "no embedded scenario `{name}`; known: {}",
                embedded::names().join(", ")
            ))
        })?;
        let label = format!("<embedded {name}>");
        Self::new(
            Source::Text {
                label,
                text: text.to_string(),
            },
            set,
        )
    }

    /// The scenario's name (its `name` field).
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// The overrides it was made with.
    #[getter]
    fn overrides(&self) -> Vec<String> {
        self.set.clone()
    }

    /// Runs every replica of every point into `out` (default
    /// `results/NAME`), resuming what a previous run left there, and
    /// returns the folder, or `None` for a shard. The GIL is released
    /// while it runs; Ctrl-C stops it after the replicas save their
    /// checkpoints, then raises `KeyboardInterrupt`.
    #[pyo3(signature = (out = None, replicas = None, threads = None, progress = true, fresh = false))]
    fn run(
        &self,
        py: Python<'_>,
        out: Option<PathBuf>,
        replicas: Option<u64>,
        threads: Option<usize>,
        progress: bool,
        fresh: bool,
    ) -> PyResult<PathBuf> {
        let mut list = overrides(&self.set)?;
        if let Some(n) = replicas {
            let n = i64::try_from(n).map_err(|_| scenario_error("replicas: too large"))?;
            list.push(Override::from_option(
                format!("replicas={n}"),
                "run.replicas",
                toml::Value::Integer(n),
            ));
        }
        if threads == Some(0) {
            return Err(scenario_error("threads: expected at least 1"));
        }
        let study = load(&self.source, &list)?;
        let out = out.unwrap_or_else(|| PathBuf::from("results").join(&study.name));
        let opts = RunOptions {
            threads,
            progress: if progress {
                ProgressMode::Auto
            } else {
                ProgressMode::Quiet
            },
            fresh,
            figures: Some(discflow_figures::draw),
            ..RunOptions::new(out.clone())
        };
        run_watching_signals(py, move || runner::run(&study, &opts))?;
        Ok(out)
    }

    fn __repr__(&self) -> String {
        let from = match &self.source {
            Source::File(p) => p.display().to_string(),
            Source::Text { label, .. } => label.clone(),
        };
        format!(
            "Scenario({:?} from {from}, {} overrides)",
            self.name,
            self.set.len()
        )
    }
}

/// Runs `work` on a thread of its own without the GIL, checking for
/// Python signals (Ctrl-C) every 50 ms meanwhile: on one, the run is asked
/// to stop as the command line's Ctrl-C does (checkpoints saved), and the
/// signal's exception is raised once it has.
fn run_watching_signals<T: Send + 'static>(
    py: Python<'_>,
    work: impl FnOnce() -> Result<T, RunError> + Send + 'static,
) -> PyResult<T> {
    let worker = std::thread::spawn(work);
    let mut signal = None;
    while !worker.is_finished() {
        py.detach(|| std::thread::sleep(Duration::from_millis(50)));
        if signal.is_none()
            && let Err(e) = py.check_signals()
        {
            runner::interrupt_all();
            signal = Some(e);
        }
    }
    let outcome = py.detach(|| worker.join());
    if let Some(e) = signal {
        runner::clear_interrupt();
        return Err(e);
    }
    match outcome {
        Ok(Ok(value)) => Ok(value),
        Ok(Err(e @ RunError::Scenario(_))) => Err(scenario_error(e)),
        Ok(Err(e)) => Err(RunFailure::new_err(e.to_string())),
        Err(_) => Err(RunFailure::new_err(
            "the run panicked (a bug: please report it)",
        )),
    }
}

/// The names of the embedded scenarios.
#[pyfunction]
fn examples() -> Vec<&'static str> {
    embedded::names()
}

/// The text of an embedded scenario.
#[pyfunction]
fn example_text(name: &str) -> PyResult<&'static str> {
    embedded::get(name).ok_or_else(|| scenario_error(format!("no embedded scenario `{name}`")))
}

#[pymodule]
fn _discflow(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Scenario>()?;
    m.add_function(wrap_pyfunction!(examples, m)?)?;
    m.add_function(wrap_pyfunction!(example_text, m)?)?;
    m.add("ScenarioError", m.py().get_type::<ScenarioError>())?;
    m.add("RunFailure", m.py().get_type::<RunFailure>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
