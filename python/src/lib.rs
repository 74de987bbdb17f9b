//! `discflow._discflow`: scenarios loaded and run by the engine the
//! command line uses (the same loader, runner and figures, so the same
//! bytes). The Python package `discflow` (`python/discflow/`) wraps it
//! with keyword arguments, result tables and docstrings.

use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use discflow_core::engine::Engine;
use discflow_core::{Event, ParticleState};
use discflow_scenarios::study::Task;
use discflow_scenarios::{
    LoadedScenario, Override, ProgressCounter, ProgressMode, RunError, RunKind, RunOptions, Study,
    embedded, replica, runner,
};
use numpy::{PyArray1, PyArray2, PyArrayMethods};

mod move_rule;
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
    /// returns the folder. The GIL is released while it runs; Ctrl-C stops
    /// it after the replicas save their checkpoints, then raises
    /// `KeyboardInterrupt`. `progress`, if given, is called in this thread
    /// about every 0.1 s and at the end with `(steps_done, steps_total,
    /// replicas_done, replicas_total)`, from when the run has counted its
    /// work (never with totals of 0).
    #[pyo3(signature = (out = None, replicas = None, threads = None, progress = None, fresh = false))]
    fn run(
        &self,
        py: Python<'_>,
        out: Option<PathBuf>,
        replicas: Option<u64>,
        threads: Option<usize>,
        progress: Option<Py<PyAny>>,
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
        let counter = Arc::new(ProgressCounter::default());
        let opts = RunOptions {
            threads,
            progress: ProgressMode::Quiet,
            fresh,
            figures: Some(discflow_figures::draw),
            counter: Some(counter.clone()),
            ..RunOptions::new(out.clone())
        };
        let report = |py: Python<'_>| -> PyResult<()> {
            let Some(callback) = &progress else {
                return Ok(());
            };
            let c = &counter;
            // nothing to say until the run has counted its work
            let total_replicas = c.total_replicas.load(Ordering::Acquire);
            if total_replicas == 0 {
                return Ok(());
            }
            callback.call1(
                py,
                (
                    c.done_steps.load(Ordering::Relaxed),
                    c.total_steps.load(Ordering::Relaxed),
                    c.done_replicas.load(Ordering::Relaxed),
                    total_replicas,
                ),
            )?;
            Ok(())
        };
        let outcome = run_watching_signals(py, move || runner::run(&study, &opts), report);
        if let Some((e, when)) = move_rule::take_failure() {
            runner::clear_interrupt();
            move_rule::discard_since(&out, when);
            return Err(e);
        }
        outcome?;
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
/// Python signals (Ctrl-C) every 50 ms meanwhile and calling `report`
/// every 0.1 s and at the end: on a signal (or an exception from
/// `report`), the run is asked to stop as the command line's Ctrl-C does
/// (checkpoints saved), and the exception is raised once it has.
fn run_watching_signals<T: Send + 'static>(
    py: Python<'_>,
    work: impl FnOnce() -> Result<T, RunError> + Send + 'static,
    report: impl Fn(Python<'_>) -> PyResult<()>,
) -> PyResult<T> {
    let worker = std::thread::spawn(work);
    let mut signal = None;
    let mut ticks = 0u64;
    while !worker.is_finished() {
        py.detach(|| std::thread::sleep(Duration::from_millis(50)));
        ticks += 1;
        let checked = py.check_signals().and_then(|()| {
            if ticks.is_multiple_of(2) {
                report(py)
            } else {
                Ok(())
            }
        });
        if signal.is_none()
            && let Err(e) = checked
        {
            runner::interrupt_all();
            signal = Some(e);
        }
    }
    if signal.is_none()
        && let Err(e) = report(py)
    {
        signal = Some(e);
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

/// One replica of one point of a scenario, stepped from Python: the
/// engine a run builds for that replica (the same seed, placement and
/// dynamics, so the same starting state), without a run's windows,
/// observers and monitors: an `[unclog]` table does not act here (run the
/// scenario with `Scenario.run` for that); `egress_count` counts what left.
#[pyclass(module = "discflow._discflow")]
struct Simulation {
    /// Behind a lock: Python objects may be shared between threads.
    state: Mutex<Stepped>,
    loaded: LoadedScenario,
}

/// The engine and what was counted while stepping it.
struct Stepped {
    engine: Engine,
    steps: u64,
    /// The model time the steps reported, summed.
    time: f64,
    egress: u64,
}

impl Simulation {
    /// The state, locked; an error while another thread advances it
    /// (waiting would deadlock: that thread waits for the GIL this one
    /// holds). A panic while it was held leaves it usable: every step
    /// leaves the engine consistent.
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, Stepped>> {
        match self.state.try_lock() {
            Ok(guard) => Ok(guard),
            Err(std::sync::TryLockError::Poisoned(p)) => Ok(p.into_inner()),
            Err(std::sync::TryLockError::WouldBlock) => Err(RunFailure::new_err(
                "the simulation is advancing in another thread",
            )),
        }
    }
}

/// Steps between two checks for Ctrl-C while advancing.
const SIGNAL_EVERY: u64 = 1024;

#[pymethods]
impl Simulation {
    #[new]
    #[pyo3(signature = (scenario, point = 0, replica = 0))]
    fn new(scenario: &Scenario, point: usize, replica: u32) -> PyResult<Self> {
        let mut study = load(&scenario.source, &overrides(&scenario.set)?)?;
        let points = study.points.len().max(1);
        let run = study
            .runs
            .iter()
            .position(|r| r.kind == RunKind::Point(point))
            .ok_or_else(|| {
                scenario_error(format!(
                    "point: expected 0 ..= {} (the study has {points} point{})",
                    points - 1,
                    if points == 1 { "" } else { "s" }
                ))
            })?;
        let replicas = study.runs[run].replicas;
        if replica >= replicas {
            return Err(scenario_error(format!(
                "replica: expected 0 ..= {} (run.replicas = {replicas})",
                replicas.saturating_sub(1)
            )));
        }
        let seed = study.seed(Task { run, replica });
        let loaded = study.runs.swap_remove(run).loaded;
        let engine = replica::engine(&loaded, seed)
            .map_err(|e| scenario_error(format!("{}: {e}", loaded.source.file)))?;
        Ok(Self {
            state: Mutex::new(Stepped {
                engine,
                steps: 0,
                time: 0.0,
                egress: 0,
            }),
            loaded,
        })
    }

    /// Advances `n` steps (Monte Carlo cycles or MD time steps), without
    /// the GIL. Ctrl-C stops it between two steps and raises
    /// `KeyboardInterrupt`; the steps done so far count.
    fn advance(&self, py: Python<'_>, n: u64) -> PyResult<()> {
        let mut left = n;
        while left > 0 {
            let chunk = left.min(SIGNAL_EVERY);
            let mut state = self.lock()?;
            let engine = &mut state.engine;
            let (done, time, egress, outcome) = py.detach(|| {
                let (mut done, mut time, mut egress) = (0, 0.0, 0);
                for _ in 0..chunk {
                    if move_rule::failed() {
                        break;
                    }
                    match engine.step_timed() {
                        Ok((dt, events)) => {
                            done += 1;
                            time += dt;
                            egress += events
                                .iter()
                                .filter(|e| matches!(e, Event::Egress { .. }))
                                .count() as u64;
                        }
                        Err(e) => return (done, time, egress, Err(e)),
                    }
                }
                (done, time, egress, Ok(()))
            });
            state.steps += done;
            state.time += time;
            state.egress += egress;
            let step = state.steps + 1;
            drop(state);
            if let Some((e, _)) = move_rule::take_failure() {
                runner::clear_interrupt();
                return Err(e);
            }
            outcome.map_err(|e| RunFailure::new_err(format!("step {step}: {e}")))?;
            left -= chunk;
            py.check_signals()?;
        }
        Ok(())
    }

    /// Steps advanced so far.
    #[getter]
    fn steps(&self) -> PyResult<u64> {
        Ok(self.lock()?.steps)
    }

    /// Model time advanced so far (steps × the time of one step: 1 for a
    /// Monte Carlo cycle, `dt` for MD; what the steps took for a model with
    /// a variable clock).
    #[getter]
    fn time(&self) -> PyResult<f64> {
        let state = self.lock()?;
        Ok(self.loaded.plan.clock.time_of(state.steps, state.time))
    }

    /// Particles that crossed the exit so far.
    #[getter]
    fn egress_count(&self) -> PyResult<u64> {
        Ok(self.lock()?.egress)
    }

    /// Centres, an N × 2 array (a particle waiting outside keeps where it
    /// left; see `active`).
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        xy(py, &self.lock()?.engine.world.particles().position)
    }

    /// Velocities, an N × 2 array (zero in the Monte Carlo model).
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        xy(py, &self.lock()?.engine.world.particles().velocity)
    }

    /// Diameters, N.
    #[getter]
    fn diameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_slice(
            py,
            &self.lock()?.engine.world.particles().diameter,
        ))
    }

    /// Which particles are in the system (the others wait outside for room).
    #[getter]
    fn active<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let state = self.lock()?;
        let p = state.engine.world.particles();
        let active: Vec<bool> = p
            .state
            .iter()
            .map(|s| *s == ParticleState::Active)
            .collect();
        Ok(PyArray1::from_vec(py, active))
    }

    /// What the model keeps per particle, as a dict of arrays by name (the
    /// Monte Carlo model's Tetris counters: `n_hit`, minus the moves
    /// rejected in a row, <= 0, and `n_no_hit`, the moves accepted in a
    /// row, >= 0); empty for a model that keeps none.
    #[getter]
    fn counters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let state = self.lock()?;
        let p = state.engine.world.particles();
        let d = pyo3::types::PyDict::new(py);
        for (name, view) in p.columns.views() {
            d.set_item(name, PyArray1::from_vec(py, view.to_vec()))?;
        }
        Ok(d)
    }

    /// The model's real-valued per-particle columns, as a dict of float64
    /// arrays by name: for discs with friction, `omega` (angular velocity
    /// about z, radians per time unit, counter-clockwise positive) and
    /// `angle` (radians turned since the disc entered); empty for a model
    /// that keeps none.
    ///
    /// ```python
    /// sim = discflow.Simulation(discflow.example("bench-md-hopper-friction"))
    /// sim.advance(100)
    /// omega = sim.reals["omega"]
    /// ```
    #[getter]
    fn reals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let state = self.lock()?;
        let p = state.engine.world.particles();
        let d = pyo3::types::PyDict::new(py);
        for (name, _, values) in p.columns.reals() {
            d.set_item(name, PyArray1::from_vec(py, values.to_vec()))?;
        }
        Ok(d)
    }

    /// A lattice model's sites as a 2-D array of int8, row 0 the lowest:
    /// 1 a site holding a particle, 0 an open empty site, 2 an exit, -1 a
    /// closed site (or none stored); `None` for a model of discs. Row `r`,
    /// column `c` is the lattice's stored site (`r`, `c0 + c`), `c0` the
    /// smallest column stored in any row.
    #[getter]
    fn occupancy<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<i8>>>> {
        use discflow_core::sites::{EXIT, OCCUPIED, OPEN};
        let state = self.lock()?;
        let Some(sites) = state.engine.world.sites() else {
            return Ok(None);
        };
        let set = sites.set();
        let rows = set.rows() as usize;
        let c0 = (0..set.rows()).map(|r| set.columns(r).start).min().unwrap_or(0);
        let c1 = (0..set.rows()).map(|r| set.columns(r).end).max().unwrap_or(0);
        let width = (c1.saturating_sub(c0)) as usize;
        let mut grid = vec![-1i8; rows * width];
        for r in 0..set.rows() {
            for c in set.columns(r) {
                let site = discflow_core::Site::new(r, c);
                let st = sites.state[set.slot(site)];
                grid[r as usize * width + (c - c0) as usize] = if st & OCCUPIED != 0 {
                    1
                } else if st & EXIT != 0 {
                    2
                } else if st & OPEN != 0 {
                    0
                } else {
                    -1
                };
            }
        }
        Ok(Some(PyArray1::from_vec(py, grid).reshape([rows, width])?))
    }

    /// Draws the container and the discs (coloured by their counters, or
    /// by speed in MD) into `path` (`.png`) and the same name in `.svg`;
    /// returns the files written.
    fn snapshot(&self, path: PathBuf) -> PyResult<Vec<PathBuf>> {
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .ok_or_else(|| scenario_error(format!("{}: expected a file name", path.display())))?
            .to_string();
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&dir)
            .map_err(|e| RunFailure::new_err(format!("{}: {e}", dir.display())))?;
        let info = self.loaded.model_info();
        let (title, colouring) = if info.inertial {
            let t = format!("{} at t = {}", self.loaded.scenario.name, self.time()?);
            (t, discflow_figures::Colouring::Speed)
        } else {
            let t = format!(
                "{} after {} {}",
                self.loaded.scenario.name,
                self.steps()?,
                info.steps
            );
            (t, discflow_figures::Colouring::Streak)
        };
        let state = self.lock()?;
        let world = &state.engine.world;
        let highlights: Vec<_> = self
            .loaded
            .scenario
            .observers
            .iter()
            .flat_map(|o| o.highlights(world))
            .collect();
        discflow_figures::snapshot(world, &title, colouring, &highlights, &dir, &stem)
            .map_err(|e| RunFailure::new_err(e.to_string()))
    }

    fn __repr__(&self) -> PyResult<String> {
        let state = self.lock()?;
        Ok(format!(
            "Simulation({:?}, {} particles, {} steps)",
            self.loaded.scenario.name,
            state.engine.world.len(),
            state.steps
        ))
    }
}

/// `points` as an N × 2 array.
fn xy<'py>(
    py: Python<'py>,
    points: &[discflow_core::DVec2],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = points.iter().flat_map(|p| [p.x, p.y]).collect();
    PyArray1::from_vec(py, flat).reshape([points.len(), 2])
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
    m.add_class::<Simulation>()?;
    m.add_function(wrap_pyfunction!(examples, m)?)?;
    m.add_function(wrap_pyfunction!(example_text, m)?)?;
    m.add_function(wrap_pyfunction!(move_rule::register_proposal, m)?)?;
    m.add("ScenarioError", m.py().get_type::<ScenarioError>())?;
    m.add("RunFailure", m.py().get_type::<RunFailure>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
