//! The `sphlab` command line: run, list, check and analyse experiments, rebuild a summary,
//! write Slurm job arrays, validate, bench.

use clap::{Args, Parser, Subcommand};
use sphlab::experiment::runner::{self, Options, Shard, Status};
use sphlab::experiment::{summary, Checks, Experiment};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::Ordering;

/// sphlab: SPH experiments from TOML definitions, with Rerun recordings and CSV diagnostics.
#[derive(Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Expand each definition into runs, execute them in parallel, and write the outputs.
    Run(RunArgs),
    /// Print the runs a definition expands to.
    List(SelectArgs),
    /// Validate definitions without running anything (each run's scene is built and
    /// checked as `run` would).
    Check {
        /// Definition files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Accept runs of more steps than the sanity limit, as `run --force` does.
        #[arg(long)]
        force: bool,
    },
    /// Measure speed (particle-steps per second against size, threads, method, recording)
    /// and write the figures to CSV.
    Bench {
        /// CSV file to write.
        #[arg(long, default_value = "bench.csv")]
        out: PathBuf,
        /// Small sizes only (under a minute), for smoke tests.
        #[arg(long)]
        quick: bool,
        /// Run only this case (repeatable); default: all.
        #[arg(long = "case", value_name = "CASE",
              value_parser = clap::builder::PossibleValuesParser::new(sphlab::bench::CASES))]
        cases: Vec<String>,
    },
    /// Run the validation cases (experiments/validation/*.toml), measure each run's error
    /// against its published reference, and write validation.csv and the charts.
    Validate(ValidateArgs),
    /// Rebuild an experiment's summary.csv from the result.csv of every run that has finished
    /// (after an interrupted sweep, or the shards of a Slurm job array) and name the runs
    /// still missing; exit code 1 when some are.
    Summary {
        /// The experiment's output folder (`runs/<name>`), with its experiment.toml.
        dir: PathBuf,
    },
    /// Write sbatch scripts that run a sweep as a Slurm job array of N shards, and a job after
    /// it (afterany) that runs `sphlab summary` and `sphlab analyse`; `--submit` submits both.
    Slurm(SlurmArgs),
    /// Turn an experiment's CSV files into charts and a report (needs Python with numpy and
    /// matplotlib: pip install -r analysis/requirements.txt).
    Analyse {
        /// The experiment's output folder (`runs/<name>`).
        dir: PathBuf,
        /// Where to write charts; default `<dir>/analysis`.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

#[derive(Args)]
struct SelectArgs {
    /// Definition file.
    file: PathBuf,
    /// Override a key: `--set method.eos.tait.gamma=3` (TOML value; checked like the file).
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = key_value)]
    sets: Vec<(String, String)>,
    /// Keep only runs whose value at KEY equals VALUE.
    #[arg(long = "filter", value_name = "KEY=VALUE", value_parser = key_value)]
    filters: Vec<(String, String)>,
}

#[derive(Args)]
struct RunArgs {
    /// Definition files.
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Output root.
    #[arg(long, default_value = "runs")]
    out: PathBuf,
    /// Runs executed at once; default: as many as cores, at most the number of runs.
    #[arg(long)]
    jobs: Option<usize>,
    /// Threads in all, shared between concurrent runs; default: the cores.
    #[arg(long)]
    threads: Option<usize>,
    /// Override a key in every definition (TOML value).
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = key_value)]
    sets: Vec<(String, String)>,
    /// Run only the runs whose value at KEY equals VALUE.
    #[arg(long = "filter", value_name = "KEY=VALUE", value_parser = key_value)]
    filters: Vec<(String, String)>,
    /// Stream live to a Rerun viewer (as well as the files); default address
    /// rerun+http://127.0.0.1:9876/proxy.
    #[arg(long, value_name = "URL", num_args = 0..=1,
          default_missing_value = sphlab::output::rerun::DEFAULT_URL)]
    connect: Option<String>,
    /// Redo runs that already finished (completed or unstable), and run runs of more steps
    /// than the sanity limit (ten million).
    #[arg(long)]
    force: bool,
    /// Shorten every run (`run.quick_steps` steps) for a smoke test.
    #[arg(long)]
    quick: bool,
    /// Run only shard K of N (0 <= K < N): a fixed partition of the sorted run ids, the same
    /// on every machine; summary.csv is rebuilt from every run's result.csv.
    #[arg(long, value_name = "K/N")]
    shard: Option<Shard>,
}

#[derive(Args)]
struct SlurmArgs {
    /// Definition file.
    file: PathBuf,
    /// Output root of the runs (as `sphlab run --out`); the scripts go to DIR/<name>/slurm.
    #[arg(long, default_value = "runs")]
    out: PathBuf,
    /// Array tasks; default: one per run.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    shards: Option<u32>,
    /// Slurm partition; default: the cluster's.
    #[arg(long)]
    partition: Option<String>,
    /// Time limit of each task (Slurm's formats: MM, HH:MM:SS, D-HH, ...); default: the
    /// partition's.
    #[arg(long)]
    time: Option<String>,
    /// CPUs of each task, and the threads of its `sphlab run`.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=4096))]
    cpus_per_task: u32,
    /// Submit with sbatch and print the job ids.
    #[arg(long)]
    submit: bool,
}

#[derive(Args)]
struct ValidateArgs {
    /// Coarse resolutions and short runs (each case's `[validation.quick]`), for tests.
    #[arg(long)]
    quick: bool,
    /// Output root: each case's runs under DIR/<case>, and DIR/validation.csv.
    #[arg(long, default_value = "runs/validation")]
    out: PathBuf,
    /// Run only this case (hydrostatic, dam_break, rayleigh_taylor, conservation, van_keken,
    /// with its 3-D form; or a 3-D form alone: hydrostatic_3d, ...); repeatable.
    #[arg(long = "case", value_name = "NAME")]
    cases: Vec<String>,
    /// Folder of the case definitions.
    #[arg(long, default_value = "experiments/validation")]
    definitions: PathBuf,
    /// Runs executed at once; default: as many as cores.
    #[arg(long)]
    jobs: Option<usize>,
    /// Threads in all, shared between concurrent runs; default: the cores.
    #[arg(long)]
    threads: Option<usize>,
    /// Redo runs that already finished (completed or unstable).
    #[arg(long)]
    force: bool,
}

fn key_value(s: &str) -> Result<(String, String), String> {
    let (k, v) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}` is not KEY=VALUE"))?;
    Ok((k.trim().to_string(), v.trim().to_string()))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Check { files, force } => {
            let mut bad = false;
            let checks = Checks {
                force,
                quick: false,
            };
            for f in files {
                match Experiment::load_with(&f, &[], &[], &checks) {
                    Ok(e) => println!("{}: ok, {} runs", f.display(), e.runs.len()),
                    Err(e) => {
                        eprintln!("error: {e}");
                        bad = true;
                    }
                }
            }
            if bad {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            }
        }
        Command::List(a) => match Experiment::load(&a.file, &a.sets, &a.filters) {
            Ok(e) => {
                println!("{}: {} runs", e.header.name, e.runs.len());
                for r in &e.runs {
                    println!(
                        "{}\t{} fluid\t{} particles",
                        r.id, r.size.n_fluid, r.size.n_particles
                    );
                }
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(2)
            }
        },
        Command::Run(a) => run(a),
        Command::Summary { dir } => summary(&dir),
        Command::Slurm(a) => slurm(a),
        Command::Analyse { dir, out } => python("analyse.py", &dir, out.as_deref()),
        Command::Validate(a) => validate(a),
        Command::Bench { out, quick, cases } => match sphlab::bench::run(&out, quick, &cases) {
            Ok(rows) => {
                print!("{}", sphlab::bench::table(&rows));
                println!("written to {}", out.display());
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {}: {e}", out.display());
                ExitCode::FAILURE
            }
        },
    }
}

/// Ctrl-C stops every run at its next step; a second Ctrl-C aborts.
fn install_stop_handler() {
    let handler = ctrlc::set_handler(|| {
        if runner::STOP.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("interrupt: stopping runs cleanly (press Ctrl-C again to abort)");
    });
    if let Err(e) = handler {
        eprintln!("warning: no Ctrl-C handler: {e}");
    }
}

fn run(a: RunArgs) -> ExitCode {
    // Everything is validated before any run starts or any folder is created.
    let mut experiments = Vec::new();
    let checks = Checks {
        force: a.force,
        quick: a.quick,
    };
    for f in &a.files {
        match Experiment::load_with(f, &a.sets, &a.filters, &checks) {
            Ok(e) => experiments.push(e),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        }
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    install_stop_handler();
    let mut worst = ExitCode::SUCCESS;
    for exp in &experiments {
        let threads = a.threads.unwrap_or(cores).max(1);
        let opts = Options {
            out: a.out.clone(),
            jobs: a.jobs.unwrap_or(cores).clamp(1, exp.runs.len().max(1)),
            threads,
            quick: a.quick,
            force: a.force,
            connect: a.connect.clone(),
            bars: std::io::stderr().is_terminal(),
            shard: a.shard,
        };
        let runs = match a.shard {
            Some(s) => format!(
                "shard {s}: {} of {} runs",
                s.select(&exp.runs).len(),
                exp.runs.len()
            ),
            None => format!("{} runs", exp.runs.len()),
        };
        eprintln!(
            "{}: {runs} -> {}",
            exp.header.name,
            a.out.join(&exp.header.name).display()
        );
        match runner::run(exp, &opts) {
            Ok(outcomes) => {
                let count = |s: Status| outcomes.iter().filter(|o| o.status == s).count();
                eprintln!(
                    "{}: {} completed, {} unstable, {} interrupted, {} error",
                    exp.header.name,
                    count(Status::Completed),
                    count(Status::Unstable),
                    count(Status::Interrupted),
                    count(Status::Error)
                );
                if count(Status::Error) > 0 {
                    worst = ExitCode::FAILURE;
                }
                if count(Status::Interrupted) > 0 {
                    return ExitCode::from(130);
                }
            }
            Err(e) => {
                eprintln!("error: {}: {e}", exp.file.display());
                return ExitCode::FAILURE;
            }
        }
    }
    worst
}

/// `sphlab summary DIR`: exit 0 when every run has a result, 1 when some are missing, 2 when
/// the folder has no readable definition or a result.csv is not a result.
fn summary(dir: &std::path::Path) -> ExitCode {
    let file = dir.join("experiment.toml");
    if !file.is_file() {
        eprintln!(
            "error: {}: not found: `sphlab summary` takes an experiment's output folder              (`<out>/<name>`, as `sphlab run` writes it)",
            file.display()
        );
        return ExitCode::from(2);
    }
    let exp = match Experiment::load(&file, &[], &[]) {
        Ok(e) => e,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let found = match summary::rebuild(dir, &exp) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {}: {e}", dir.join("summary.csv").display());
            return ExitCode::FAILURE;
        }
    };
    for (path, why) in &found.invalid {
        eprintln!("error: {}: {why}", path.display());
    }
    let count = |s: Status| found.outcomes.iter().filter(|o| o.status == s).count();
    eprintln!(
        "{}: {} of {} runs in {} ({} completed, {} unstable, {} interrupted, {} error)",
        exp.header.name,
        found.outcomes.len(),
        exp.runs.len(),
        dir.join("summary.csv").display(),
        count(Status::Completed),
        count(Status::Unstable),
        count(Status::Interrupted),
        count(Status::Error)
    );
    if !found.missing.is_empty() {
        eprintln!(
            "{} missing (no result.csv): {}",
            found.missing.len(),
            found.missing.join(" ")
        );
    }
    if !found.invalid.is_empty() {
        ExitCode::from(2)
    } else if !found.missing.is_empty() {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}

/// `sphlab slurm FILE ...`: validates the definition, writes the scripts, submits them.
fn slurm(a: SlurmArgs) -> ExitCode {
    let exp = match Experiment::load(&a.file, &[], &[]) {
        Ok(e) => e,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    for (flag, value) in [("--partition", &a.partition), ("--time", &a.time)] {
        if let Some(v) = value {
            if let Err(m) = sphlab::slurm::check_word(flag, v) {
                eprintln!("error: {m}");
                return ExitCode::from(2);
            }
        }
    }
    let absolute = |p: &std::path::Path| std::path::absolute(p).unwrap_or_else(|_| p.into());
    let sphlab = std::env::current_exe().unwrap_or_else(|_| PathBuf::from("sphlab"));
    let job = sphlab::slurm::Job {
        shards: a.shards.map_or(exp.runs.len().max(1), |n| n as usize),
        partition: a.partition.clone(),
        time: a.time.clone(),
        cpus_per_task: a.cpus_per_task as usize,
    };
    if job.shards > exp.runs.len() {
        eprintln!(
            "note: {} shards for {} runs: the shards from {} on have no run",
            job.shards,
            exp.runs.len(),
            exp.runs.len()
        );
    }
    let scripts =
        match sphlab::slurm::write(&exp, &absolute(&a.file), &absolute(&a.out), &job, &sphlab) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("error: {}: {e}", a.out.display());
                return ExitCode::FAILURE;
            }
        };
    println!(
        "{}: {} runs in {} shards; scripts in {}",
        exp.header.name,
        exp.runs.len(),
        job.shards,
        scripts.dir.display()
    );
    if !a.submit {
        println!("submit with: bash {}", scripts.submit.display());
        return ExitCode::SUCCESS;
    }
    match sphlab::slurm::submit(&scripts) {
        Ok((array, summary)) => {
            println!("array job: {array}");
            println!("summary job: {summary}");
            ExitCode::SUCCESS
        }
        Err(m) => {
            eprintln!("error: {m}");
            ExitCode::FAILURE
        }
    }
}

/// Runs `python3 analysis/<script> DIR [--out OUT]` (the folder can be moved with
/// `SPHLAB_ANALYSIS`), passing on its exit code.
fn python(script: &str, dir: &std::path::Path, out: Option<&std::path::Path>) -> ExitCode {
    let folder = std::env::var_os("SPHLAB_ANALYSIS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/analysis")));
    let script = folder.join(script);
    let mut cmd = std::process::Command::new("python3");
    cmd.arg(&script).arg(dir);
    if let Some(o) = out {
        cmd.arg("--out").arg(o);
    }
    match cmd.status() {
        Ok(s) if s.success() => ExitCode::SUCCESS,
        Ok(s) => ExitCode::from(s.code().unwrap_or(1).clamp(1, 255) as u8),
        Err(e) => {
            eprintln!("error: cannot run python3 {}: {e}", script.display());
            ExitCode::FAILURE
        }
    }
}

fn validate(a: ValidateArgs) -> ExitCode {
    let cases = match sphlab::validation::load(&a.definitions, &a.cases, a.quick) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    install_stop_handler();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let opts = Options {
        out: a.out.clone(),
        jobs: a.jobs.unwrap_or(cores).max(1),
        threads: a.threads.unwrap_or(cores).max(1),
        quick: false,
        force: a.force,
        connect: None,
        bars: std::io::stderr().is_terminal(),
        shard: None,
    };
    let rows = match sphlab::validation::run(&cases, &opts, a.quick) {
        Ok(rows) => rows,
        Err(e) => {
            eprintln!("error: {}: {e}", a.out.display());
            return ExitCode::FAILURE;
        }
    };
    for r in &rows {
        let error = r
            .primary_error
            .map_or("-".to_string(), |e| format!("{:.2} %", 100.0 * e));
        eprintln!(
            "{:<16} {:<16} resolution {:>6.1}: {} {error}",
            r.case, r.method, r.resolution, r.status
        );
    }
    eprintln!("written to {}", a.out.join("validation.csv").display());
    if runner::STOP.load(Ordering::SeqCst) {
        return ExitCode::from(130);
    }
    let charts = python("validation.py", &a.out, None);
    if rows.iter().any(|r| r.status == Status::Error.as_str()) {
        ExitCode::FAILURE
    } else {
        charts
    }
}
