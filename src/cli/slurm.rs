//! `discflow slurm`: a sweep as a SLURM job array plus a merge job.
//!
//! SLURM does the scheduling: array task `i` runs `discflow run ... --shard
//! i/N` into `DIR/shards/i` (a shard resumes like any run), and a merge job
//! that depends on the whole array (`--dependency=afterok`) combines the
//! shards into `DIR`, byte for byte what one machine writes.

use std::path::{Path, PathBuf};
use std::process::Command;

use clap::Args;

use super::{Failure, ScenarioArgs};

#[derive(Debug, Args)]
pub(super) struct SlurmArgs {
    /// Scenario file (TOML).
    scenario: PathBuf,
    #[command(flatten)]
    common: ScenarioArgs,
    /// Output folder of the merged results (default: results/<name>/);
    /// the shards go to DIR/shards/, the scripts and logs to DIR/slurm/.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Array tasks (shards); at most one per (point, replica) pair.
    #[arg(long, value_name = "N", default_value_t = 32)]
    tasks: u32,
    /// SLURM partition (default: the cluster's default).
    #[arg(long, value_name = "P")]
    partition: Option<String>,
    /// Time limit of each array task, [D-]HH:MM:SS.
    #[arg(long, value_name = "HH:MM:SS")]
    time: Option<String>,
    /// CPUs per array task (its replicas run on that many threads).
    #[arg(long, value_name = "C", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    cpus_per_task: u32,
    /// Print the scripts and the sbatch commands instead of submitting.
    #[arg(long)]
    dry_run: bool,
}

/// Quotes `s` for a POSIX shell.
fn quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

fn absolute(p: &Path) -> Result<PathBuf, Failure> {
    std::path::absolute(p).map_err(|e| {
        Failure::input(format!(
            "{}: cannot make the path absolute: {e}",
            p.display()
        ))
    })
}

/// Checks `[D-]HH:MM:SS` (also `MM:SS` and `HH:MM:SS`, as sbatch takes).
fn check_time(t: &str) -> Result<(), Failure> {
    let bad = || {
        Failure::input(format!(
            "--time {t}: expected [D-]HH:MM:SS, for example 04:00:00 or 1-12:00:00"
        ))
    };
    let (days, rest) = match t.split_once('-') {
        Some((d, r)) => (Some(d), r),
        None => (None, t),
    };
    if let Some(d) = days {
        d.parse::<u32>().map_err(|_| bad())?;
    }
    let parts: Vec<&str> = rest.split(':').collect();
    if parts.is_empty() || parts.len() > 3 {
        return Err(bad());
    }
    for (k, p) in parts.iter().enumerate() {
        let v: u32 = p.parse().map_err(|_| bad())?;
        if k > 0 && v >= 60 {
            return Err(bad());
        }
    }
    Ok(())
}

pub(super) fn slurm(args: SlurmArgs) -> Result<(), Failure> {
    check_options(&args)?;
    let study = args.common.study(Some(&args.scenario))?;
    let pairs = study.tasks().len();
    let mut tasks = args.tasks as usize;
    if tasks > pairs {
        eprintln!(
            "note: --tasks {tasks} is more than the study's {pairs} (point, replica) pairs: using {pairs} array tasks"
        );
        tasks = pairs;
    }
    let out = absolute(
        &args
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("results").join(&study.name)),
    )?;
    let jobs = Jobs::write_up(&args, &study.name, tasks, &out)?;
    if args.dry_run {
        jobs.print();
        Ok(())
    } else {
        jobs.submit(&out)
    }
}

/// The options sbatch would reject, refused before anything is written.
fn check_options(args: &SlurmArgs) -> Result<(), Failure> {
    if args.tasks == 0 {
        return Err(Failure::input("--tasks 0: expected at least 1 array task"));
    }
    if let Some(t) = &args.time {
        check_time(t)?;
    }
    if let Some(p) = &args.partition
        && (p.is_empty() || p.chars().any(|c| c.is_whitespace() || c == '\''))
    {
        return Err(Failure::input(format!(
            "--partition {p:?}: expected a partition name"
        )));
    }
    Ok(())
}

/// The two batch scripts of a submission.
struct Jobs {
    tasks: usize,
    slurm_dir: PathBuf,
    shards: PathBuf,
    array_path: PathBuf,
    array: String,
    merge_path: PathBuf,
    merge: String,
}

impl Jobs {
    /// The array script (task `i` runs shard `i` of `tasks`) and the merge
    /// script, for results in `out`.
    fn write_up(args: &SlurmArgs, name: &str, tasks: usize, out: &Path) -> Result<Self, Failure> {
        let scenario = absolute(&args.scenario)?;
        let exe = std::env::current_exe()
            .map_err(|e| Failure::run(format!("cannot find the discflow program itself: {e}")))?;
        let slurm_dir = out.join("slurm");
        let shards = out.join("shards");
        // the same overrides, in the same order, as the user gave them
        let mut overrides = Vec::new();
        for s in &args.common.set {
            overrides.push(format!("--set {}", quote(s)));
        }
        if let Some(n) = args.common.replicas {
            overrides.push(format!("--replicas {n}"));
        }
        let overrides = overrides.join(" ");
        let name = format!("discflow-{name}");
        let mut header = format!(
            "#!/bin/bash\n#SBATCH --job-name={name}\n#SBATCH --cpus-per-task={}\n",
            args.cpus_per_task
        );
        if let Some(p) = &args.partition {
            header.push_str(&format!("#SBATCH --partition={p}\n"));
        }
        if let Some(t) = &args.time {
            header.push_str(&format!("#SBATCH --time={t}\n"));
        }
        let array = format!(
            "{header}#SBATCH --array=0-{last}\n#SBATCH --output={logs}/shard-%a.out\n\
             # shard $SLURM_ARRAY_TASK_ID of {tasks}: rerunning resumes what it finished\n\
             set -e\n\
             exec {exe} run {scenario} {overrides} --shard \"$SLURM_ARRAY_TASK_ID/{tasks}\" \\\n    \
             --out {shards}/\"$SLURM_ARRAY_TASK_ID\" --threads {cpus} --quiet\n",
            last = tasks - 1,
            logs = quote(&slurm_dir.join("logs").display().to_string()),
            exe = quote(&exe.display().to_string()),
            scenario = quote(&scenario.display().to_string()),
            shards = quote(&shards.display().to_string()),
            cpus = args.cpus_per_task,
        );
        let dirs: Vec<String> = (0..tasks)
            .map(|i| quote(&shards.join(i.to_string()).display().to_string()))
            .collect();
        let merge = format!(
            "#!/bin/bash\n#SBATCH --job-name={name}-merge\n#SBATCH --cpus-per-task=1\n{part}\
             #SBATCH --output={log}\n\
             # runs once every array task succeeded\n\
             set -e\n\
             exec {exe} merge \\\n    {dirs} \\\n    --out {out}\n",
            part = args
                .partition
                .as_ref()
                .map_or(String::new(), |p| format!("#SBATCH --partition={p}\n")),
            log = quote(&slurm_dir.join("logs/merge.out").display().to_string()),
            exe = quote(&exe.display().to_string()),
            dirs = dirs.join(" \\\n    "),
            out = quote(&out.display().to_string()),
        );
        Ok(Self {
            tasks,
            array_path: slurm_dir.join("array.sh"),
            merge_path: slurm_dir.join("merge.sh"),
            slurm_dir,
            shards,
            array,
            merge,
        })
    }

    /// `--dry-run`: the scripts and the commands that would submit them.
    fn print(&self) {
        println!("# {}\n{}", self.array_path.display(), self.array);
        println!("# {}\n{}", self.merge_path.display(), self.merge);
        println!(
            "# submit with:\n#   sbatch --parsable {}\n#   sbatch --parsable --dependency=afterok:<array job id> {}",
            self.array_path.display(),
            self.merge_path.display()
        );
    }

    /// Writes the scripts and submits the array, then the merge after it.
    fn submit(&self, out: &Path) -> Result<(), Failure> {
        let slurm_dir = &self.slurm_dir;
        std::fs::create_dir_all(slurm_dir.join("logs"))
            .and_then(|_| std::fs::create_dir_all(&self.shards))
            .map_err(|e| {
                Failure::run(format!(
                    "{}: cannot create the folder: {e}",
                    slurm_dir.display()
                ))
            })?;
        for (path, text) in [
            (&self.array_path, &self.array),
            (&self.merge_path, &self.merge),
        ] {
            discflow_scenarios::results::write_atomic(path, text.as_bytes())
                .map_err(|e| Failure::run(format!("{}: {e}", path.display())))?;
        }
        let array_id = sbatch(&[&self.array_path.display().to_string()], "the array job")?;
        let merge_id = sbatch(
            &[
                &format!("--dependency=afterok:{array_id}"),
                &self.merge_path.display().to_string(),
            ],
            "the merge job",
        )?;
        let tasks = self.tasks;
        println!(
            "submitted array job {array_id} ({tasks} task{}) and merge job {merge_id} (runs when every task succeeded)",
            if tasks == 1 { "" } else { "s" }
        );
        println!("watch:   squeue -j {array_id},{merge_id}");
        println!("logs:    {}", slurm_dir.join("logs").display());
        println!(
            "results: {} when job {merge_id} is done",
            out.join("summary.json").display()
        );
        println!(
            "if a task fails: fix the cause and run the same `discflow slurm` command again; finished shards are not redone"
        );
        Ok(())
    }
}

/// Runs `sbatch --parsable ARGS` and returns the job id.
fn sbatch(args: &[&str], what: &str) -> Result<String, Failure> {
    let output = Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .output()
        .map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                Failure::run(
                    "sbatch not found on PATH: run this on a SLURM login node (or use --dry-run to see the scripts)",
                )
            } else {
                Failure::run(format!("cannot run sbatch: {e}"))
            }
        })?;
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    if !output.status.success() {
        return Err(Failure::run(format!(
            "sbatch rejected {what}: {}",
            stderr.trim()
        )));
    }
    // --parsable prints "id" or "id;cluster"
    let id = stdout.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        return Err(Failure::run(format!(
            "sbatch accepted {what} but printed no job id: {}{}",
            stdout.trim(),
            stderr.trim()
        )));
    }
    Ok(id)
}
