//! Trajectories in extended XYZ (OVITO, ASE), frame by frame.

use std::fs::File;
use std::io::{Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use discflow_core::engine::{RunPlan, StepInfo};
use discflow_core::{
    Error, FieldError, Observer, PluginInfo, PluginKind, Result, Trigger, World, inventory,
    serde_json, xyz,
};
use serde::{Deserialize, Serialize};

/// Writes every particle's position, velocity, diameter, counters and
/// state to `<out>/<folder>/<replica>.xyz`: a frame when the measurement
/// window starts, one each time its trigger fires (`every`: model time,
/// cycles in Monte Carlo, time units in MD; without it, no periodic frames)
/// and, with `final = true`, after the last step. The file is
/// `<replica>.xyz.part` until the replica finishes. A frame can start
/// another scenario (`[placement] type = "FromFile"`).
///
/// ```toml
/// [[observers]]
/// type = "Trajectory"
/// every = 1000          # optional: no periodic frames without it
/// final = true          # optional, default false
/// folder = "trajectories"   # optional
/// ```
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Trajectory {
    /// Also write the state after the last step.
    #[serde(default, rename = "final")]
    pub final_frame: bool,
    /// Folder inside the output folder.
    #[serde(default = "default_folder")]
    pub folder: String,
    #[serde(skip)]
    run: Run,
}

fn default_folder() -> String {
    "trajectories".to_string()
}

/// One replica's writing state.
#[derive(Debug, Clone, Default)]
struct Run {
    /// Where the file goes (`.part` added while writing).
    path: Option<PathBuf>,
    /// The name of the file relative to the output folder.
    relative: String,
    step_time: f64,
    file: Option<Arc<File>>,
    /// The first frame, written when the first step is observed (so that a
    /// restored replica can drop it).
    pending: Option<String>,
    progress: Progress,
    error: Option<String>,
}

/// What a checkpoint keeps: how much of the file is valid.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
struct Progress {
    bytes: u64,
    frames: u64,
    last_step: Option<u64>,
}

/// What a checkpoint keeps: how much of the file is valid, or the first
/// frame while nothing is written yet.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Saved {
    #[serde(flatten)]
    progress: Progress,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    first: Option<String>,
}

/// What [`Trajectory`] wrote.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryResult {
    /// The file, relative to the output folder.
    pub file: String,
    /// Frames written.
    pub frames: u64,
    /// Its size in bytes.
    pub bytes: u64,
}

fn part(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".part");
    PathBuf::from(s)
}

impl Trajectory {
    fn write(&mut self, text: &str, step: u64) {
        if self.run.error.is_some() {
            return;
        }
        if self.run.file.is_none() {
            let Some(path) = self.run.path.clone() else {
                return;
            };
            let opened = path
                .parent()
                .map_or(Ok(()), std::fs::create_dir_all)
                .and_then(|_| File::create(part(&path)));
            match opened {
                Ok(f) => self.run.file = Some(Arc::new(f)),
                Err(e) => {
                    self.run.error = Some(format!("{}: {e}", part(&path).display()));
                    return;
                }
            }
        }
        if let Some(pending) = self.run.pending.take() {
            self.append(&pending, 0);
        }
        if !text.is_empty() {
            self.append(text, step);
        }
    }

    fn append(&mut self, text: &str, step: u64) {
        let Some(file) = &self.run.file else { return };
        match (&**file).write_all(text.as_bytes()) {
            Ok(()) => {
                let p = &mut self.run.progress;
                p.bytes += text.len() as u64;
                p.frames += 1;
                p.last_step = Some(step);
            }
            Err(e) => self.run.error = Some(format!("writing the trajectory: {e}")),
        }
    }

    fn frame(world: &World, step: u64, step_time: f64) -> String {
        let mut s = String::new();
        xyz::write_frame(&mut s, world, step, step as f64 * step_time);
        s
    }
}

fn fail(message: String) -> Error {
    Error::Run { step: 0, message }
}

#[typetag::serde]
impl Observer for Trajectory {
    fn validate(&self) -> Result<(), FieldError> {
        let safe = !self.folder.is_empty()
            && !self.folder.starts_with('.')
            && self
                .folder
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'));
        if !safe {
            return Err(FieldError::new(
                "folder",
                format!(
                    "`{}` must be a plain folder name inside the output folder: letters, digits, '-', '_' or '.', not starting with '.'",
                    self.folder
                ),
            ));
        }
        Ok(())
    }

    fn set_output(&mut self, dir: &Path, replica: &str) {
        self.run.relative = format!("{}/{replica}.xyz", self.folder);
        self.run.path = Some(dir.join(&self.folder).join(format!("{replica}.xyz")));
    }

    fn setup(&mut self, world: &World, plan: &RunPlan) -> Result<()> {
        if self.run.path.is_none() {
            return Err(fail(
                "observer Trajectory writes files: use it in a run with an output folder (discflow run)"
                    .into(),
            ));
        }
        self.run.step_time = plan.step_time;
        self.run.file = None;
        self.run.progress = Progress::default();
        self.run.error = None;
        self.run.pending = Some(Self::frame(world, 0, plan.step_time));
        Ok(())
    }

    fn default_trigger(&self) -> Trigger {
        Trigger::NEVER
    }

    fn observe(&mut self, world: &World, info: &StepInfo) {
        let text = Self::frame(world, info.step, self.run.step_time);
        self.write(&text, info.step);
    }

    fn finish(&mut self, world: &World, plan: &RunPlan) -> Result<serde_json::Value> {
        let last = plan.measure;
        if self.final_frame && self.run.progress.last_step != Some(last) {
            let text = Self::frame(world, last, plan.step_time);
            self.write(&text, last);
        } else {
            self.write("", 0);
        }
        if let Some(e) = self.run.error.take() {
            return Err(fail(format!("observer Trajectory: {e}")));
        }
        if let (Some(path), Some(file)) = (&self.run.path, self.run.file.take()) {
            file.sync_all()
                .and_then(|_| std::fs::rename(part(path), path))
                .map_err(|e| fail(format!("observer Trajectory: {}: {e}", path.display())))?;
        }
        serde_json::to_value(TrajectoryResult {
            file: self.run.relative.clone(),
            frames: self.run.progress.frames,
            bytes: self.run.progress.bytes,
        })
        .map_err(|e| fail(e.to_string()))
    }

    fn save_state(&self) -> Result<serde_json::Value> {
        if let Some(file) = &self.run.file {
            file.sync_data()
                .map_err(|e| fail(format!("observer Trajectory: {e}")))?;
        }
        let saved = match &self.run.pending {
            // nothing on disk yet: the restored run writes the first frame,
            // which is the state at the start of the window, not at the restart
            Some(first) => Saved {
                progress: Progress::default(),
                first: Some(first.clone()),
            },
            None => Saved {
                progress: self.run.progress,
                first: None,
            },
        };
        discflow_core::checkpoint::save_state(&saved)
    }

    fn restore_state(&mut self, state: serde_json::Value) -> Result<()> {
        let saved: Saved = discflow_core::checkpoint::load_state("observer Trajectory", state)?;
        let p = saved.progress;
        if p.frames == 0 {
            // nothing written yet: start as a fresh replica, from the saved first frame
            if saved.first.is_some() {
                self.run.pending = saved.first;
            }
            return Ok(());
        }
        let Some(path) = self.run.path.clone() else {
            return Ok(());
        };
        let partial = part(&path);
        let file = std::fs::OpenOptions::new()
            .write(true)
            .open(&partial)
            .map_err(|e| {
                fail(format!(
                    "observer Trajectory: cannot continue {}: {e}",
                    partial.display()
                ))
            })?;
        let len = file.metadata().map(|m| m.len()).unwrap_or(0);
        if len < p.bytes {
            return Err(fail(format!(
                "observer Trajectory: {} holds {len} bytes, the checkpoint expects {}",
                partial.display(),
                p.bytes
            )));
        }
        // frames written after the checkpoint are written again
        file.set_len(p.bytes)
            .and_then(|_| (&file).seek(SeekFrom::End(0)).map(|_| ()))
            .map_err(|e| fail(format!("observer Trajectory: {}: {e}", partial.display())))?;
        self.run.file = Some(Arc::new(file));
        self.run.pending = None;
        self.run.progress = p;
        Ok(())
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Observer,
        name: "Trajectory",
        summary: "positions, velocities, diameters and counters in extended XYZ (OVITO): at the start, every `every` model time, and at the end with final = true",
        example: "type = \"Trajectory\"\nfinal = true   # optional: also the state after the last step\nfolder = \"trajectories\"   # optional",
    }
}
