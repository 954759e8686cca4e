//! `sphlab slurm`: a sweep as a Slurm job array. Slurm does the scheduling; this writes plain
//! sbatch scripts a user can read and edit, and optionally submits them:
//!
//! - `array.sbatch`: `#SBATCH --array=0-(N-1)`; task K runs
//!   `sphlab run FILE --shard K/N --threads C` ([`crate::experiment::runner::Shard`]) into the
//!   usual output layout. Shards never write the same run folder; `summary.csv` is rebuilt
//!   from the runs' `result.csv` files after every run, by whichever shard finished it.
//! - `summary.sbatch`: submitted with `--dependency=afterany:<array job>`, so it runs when
//!   every task has ended, however it ended: `sphlab summary` (naming the runs still missing)
//!   and `sphlab analyse`.
//! - `submit.sh`: the two `sbatch` calls, for scripts edited by hand.
//!
//! The scripts name the definition, the output folder and the `sphlab` binary by absolute
//! path: the cluster's nodes must see them at the same paths (a shared file system), and
//! `SPHLAB=/other/sphlab` in the environment of `sbatch` replaces the binary.

use crate::experiment::Experiment;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The resources of the job array.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Job {
    /// Array tasks (shards), at least 1.
    pub shards: usize,
    /// `--partition` (the cluster's default when `None`).
    pub partition: Option<String>,
    /// `--time` per task, in Slurm's formats (`MM`, `HH:MM:SS`, `D-HH`, ...; the
    /// partition's default when `None`).
    pub time: Option<String>,
    /// `--cpus-per-task`, and the `--threads` of each task's `sphlab run`.
    pub cpus_per_task: usize,
}

/// The scripts written for one experiment.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Scripts {
    /// `<out>/<name>/slurm`, with the scripts and `logs/`.
    pub dir: PathBuf,
    /// The job array.
    pub array: PathBuf,
    /// The dependent summary job.
    pub summary: PathBuf,
    /// Both submissions, by hand.
    pub submit: PathBuf,
}

/// A word safe inside a Bourne shell script: single-quoted unless it is plain.
fn quote(word: &str) -> String {
    let plain = !word.is_empty()
        && word
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-+=:,@%".contains(c));
    if plain {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', "'\\''"))
    }
}

/// Checks a `--partition` or `--time` value: one word of printable characters, no quote.
pub fn check_word(flag: &str, value: &str) -> Result<(), String> {
    let ok = !value.is_empty()
        && value
            .chars()
            .all(|c| c.is_ascii_graphic() && !"'\"\\`$".contains(c));
    if ok {
        Ok(())
    } else {
        Err(format!(
            "{flag} `{value}` must be one word without quotes, `$` or backslashes"
        ))
    }
}

/// `#SBATCH` lines shared by both scripts.
fn resources(job: &Job, cpus: usize, time: bool) -> String {
    let mut s = format!("#SBATCH --ntasks=1\n#SBATCH --cpus-per-task={cpus}\n");
    if let Some(p) = &job.partition {
        s += &format!("#SBATCH --partition={p}\n");
    }
    if let (true, Some(t)) = (time, &job.time) {
        s += &format!("#SBATCH --time={t}\n");
    }
    s
}

/// The text of `array.sbatch`.
pub fn array_script(
    exp: &Experiment,
    definition: &Path,
    out: &Path,
    job: &Job,
    sphlab: &Path,
) -> String {
    let (n, name, runs) = (job.shards, &exp.header.name, exp.runs.len());
    let logs = out.join(name).join("slurm").join("logs");
    format!(
        "#!/bin/bash\n\
         # The sweep `{name}` ({runs} runs) as a Slurm job array of {n} shards: task K runs\n\
         # shard K/{n} of the runs (`sphlab run --shard`) into {out}/{name}.\n\
         # Written by `sphlab slurm`; edit freely. Submit with submit.sh, or by hand:\n\
         #   sbatch array.sbatch, then sbatch --dependency=afterany:<its job id> summary.sbatch\n\
         #SBATCH --job-name={job_name}\n\
         #SBATCH --array=0-{last}\n\
         {resources}\
         #SBATCH --output={log}\n\
         \n\
         SPHLAB=${{SPHLAB:-{sphlab}}}\n\
         \"$SPHLAB\" run {definition} --out {out_q} \\\n    \
         --shard \"$SLURM_ARRAY_TASK_ID/{n}\" --threads {threads}\n",
        out = out.display(),
        job_name = quote(&format!("sphlab-{name}")),
        last = n - 1,
        resources = resources(job, job.cpus_per_task, true),
        log = quote(&logs.join("shard-%a-%A.out").to_string_lossy()),
        sphlab = quote(&sphlab.to_string_lossy()),
        definition = quote(&definition.to_string_lossy()),
        out_q = quote(&out.to_string_lossy()),
        threads = job.cpus_per_task,
    )
}

/// The text of `summary.sbatch`.
pub fn summary_script(exp: &Experiment, out: &Path, job: &Job, sphlab: &Path) -> String {
    let name = &exp.header.name;
    let root = out.join(name);
    let logs = root.join("slurm").join("logs");
    format!(
        "#!/bin/bash\n\
         # After every task of array.sbatch has ended, however it ended (submitted with\n\
         # --dependency=afterany:<array job id>): rebuild summary.csv from the runs' result.csv\n\
         # files, naming the runs still missing (exit code 1), then draw the charts.\n\
         # Written by `sphlab slurm`; edit freely.\n\
         #SBATCH --job-name={job_name}\n\
         {resources}\
         #SBATCH --output={log}\n\
         \n\
         SPHLAB=${{SPHLAB:-{sphlab}}}\n\
         \"$SPHLAB\" summary {root_q}\n\
         status=$?\n\
         \"$SPHLAB\" analyse {root_q} || status=$?\n\
         exit $status\n",
        job_name = quote(&format!("sphlab-{name}-summary")),
        resources = resources(job, 1, false),
        log = quote(&logs.join("summary-%j.out").to_string_lossy()),
        sphlab = quote(&sphlab.to_string_lossy()),
        root_q = quote(&root.to_string_lossy()),
    )
}

/// The text of `submit.sh`.
pub fn submit_script() -> String {
    "#!/bin/bash\n\
     # Submits the job array, then the summary job to run after it (written by `sphlab slurm`).\n\
     set -euo pipefail\n\
     cd \"$(dirname \"$0\")\"\n\
     array=$(sbatch --parsable array.sbatch)\n\
     summary=$(sbatch --parsable --dependency=afterany:\"${array%%;*}\" summary.sbatch)\n\
     echo \"array job: ${array%%;*}\"\n\
     echo \"summary job: ${summary%%;*}\"\n"
        .to_string()
}

/// Writes the scripts into `<out>/<name>/slurm` (and creates `logs/`, which Slurm does not).
/// `definition`, `out` and `sphlab` should be absolute.
pub fn write(
    exp: &Experiment,
    definition: &Path,
    out: &Path,
    job: &Job,
    sphlab: &Path,
) -> std::io::Result<Scripts> {
    let dir = out.join(&exp.header.name).join("slurm");
    std::fs::create_dir_all(dir.join("logs"))?;
    let scripts = Scripts {
        array: dir.join("array.sbatch"),
        summary: dir.join("summary.sbatch"),
        submit: dir.join("submit.sh"),
        dir,
    };
    std::fs::write(
        &scripts.array,
        array_script(exp, definition, out, job, sphlab),
    )?;
    std::fs::write(&scripts.summary, summary_script(exp, out, job, sphlab))?;
    std::fs::write(&scripts.submit, submit_script())?;
    Ok(scripts)
}

/// Runs `sbatch --parsable ARGS` and returns the job id it prints.
fn sbatch(args: &[&str]) -> Result<String, String> {
    let out = Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .output()
        .map_err(|e| format!("cannot run sbatch (is Slurm installed here?): {e}"))?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    let id = stdout.trim().split(';').next().unwrap_or_default().trim();
    if !out.status.success() || id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        return Err(format!(
            "sbatch {} failed ({}): {}{}",
            args.join(" "),
            out.status,
            stdout.trim(),
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    Ok(id.to_string())
}

/// Submits the array, then the summary job with `--dependency=afterany:<array>`; returns
/// both job ids.
pub fn submit(scripts: &Scripts) -> Result<(String, String), String> {
    let array = sbatch(&[&scripts.array.to_string_lossy()])?;
    let summary = sbatch(&[
        &format!("--dependency=afterany:{array}"),
        &scripts.summary.to_string_lossy(),
    ])?;
    Ok((array, summary))
}
