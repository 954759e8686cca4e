//! `sphlab slurm --submit` against a real single-node Slurm (Debian's slurm-wlm and munge,
//! installed by `tests/run.sh` through `tests/slurm/install.sh`): the test starts munged,
//! slurmctld and slurmd (`tests/slurm/cluster.sh`, one node with 2 CPUs, private ports and
//! state), submits a sweep of 6 runs as an array of 2 shards and the dependent summary job,
//! waits for them, and checks every run's `diagnostics.csv` and the `summary.csv` against a
//! local `sphlab run` of the same definition, byte for byte but for the wall-clock columns
//! (those the column definitions mark as clock readings: `wall_time`, `solver_seconds`,
//! `wall_time_s`, `particle_steps_per_s`); then it stops the daemons. Where Slurm cannot be
//! installed, `tests/run.sh` sets `SPHLAB_SLURM_SKIP` to the reason and the test says it is
//! skipped, and why; without that variable a missing Slurm fails the test.

use crate::harness::{clock_columns, expect_exit, read_csv, reproducible, scratch, write};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// The cluster's daemons, stopped when dropped (also when the test fails).
struct Cluster {
    dir: PathBuf,
    conf: String,
}

fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/slurm/cluster.sh")
}

impl Cluster {
    fn start(dir: &Path) -> Cluster {
        // A port of this process's own, so that two test runs on one machine do not meet.
        let port = 17000 + 2 * (std::process::id() % 4000);
        let out = Command::new("bash")
            .arg(script())
            .arg("start")
            .arg(dir)
            .env("SPHLAB_SLURM_PORT", port.to_string())
            .output()
            .expect("bash tests/slurm/cluster.sh");
        let stdout = String::from_utf8_lossy(&out.stdout);
        let cluster = Cluster {
            dir: dir.to_path_buf(),
            conf: stdout
                .trim()
                .strip_prefix("export SLURM_CONF=")
                .unwrap_or_default()
                .to_string(),
        };
        assert!(
            out.status.success() && !cluster.conf.is_empty(),
            "tests/slurm/cluster.sh start failed ({}): {stdout}{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        cluster
    }

    /// A Slurm client command of this cluster.
    fn client(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    /// `scontrol show job ID` (empty once Slurm has forgotten the job).
    fn job(&self, id: &str) -> String {
        let out = self
            .client("scontrol")
            .args(["show", "job", id])
            .output()
            .expect("scontrol");
        String::from_utf8_lossy(&out.stdout).into_owned()
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new("bash")
            .arg(script())
            .arg("stop")
            .arg(&self.dir)
            .status();
    }
}

/// True when the Slurm tools are here; otherwise the reason `tests/run.sh` gave for skipping,
/// or a failure.
fn slurm_available() -> bool {
    let tools = [
        "munged",
        "slurmctld",
        "slurmd",
        "sbatch",
        "squeue",
        "scontrol",
    ];
    let missing: Vec<&str> = tools
        .into_iter()
        .filter(|t| {
            Command::new("sh")
                .args(["-c", &format!("command -v {t}")])
                .output()
                .map_or(true, |o| !o.status.success())
        })
        .collect();
    if missing.is_empty() {
        return true;
    }
    match std::env::var("SPHLAB_SLURM_SKIP") {
        Ok(reason) => {
            eprintln!("SKIPPED slurm::a_sweep_submitted_to_slurm_*: {reason}");
            false
        }
        Err(_) => panic!(
            "Slurm is not installed ({} missing): run `bash tests/slurm/install.sh` \
             (apt-get install slurm-wlm munge), or the suite through `bash tests/run.sh`, \
             which skips this test with the reason where Slurm cannot be installed",
            missing.join(", ")
        ),
    }
}

#[test]
fn a_sweep_submitted_to_slurm_matches_a_local_run() {
    if !slurm_available() {
        return;
    }
    let started = Instant::now();
    let dir = scratch("slurm-real");
    write(&dir, "sweep.toml", crate::shards::SWEEP);
    let cluster = Cluster::start(&dir.join("cluster"));
    let up = started.elapsed();

    let out = crate::harness::sphlab(&dir)
        .args(["slurm", "sweep.toml", "--out", "slurm", "--shards", "2"])
        .args(["--cpus-per-task", "1", "--submit"])
        .env("SLURM_CONF", &cluster.conf)
        .output()
        .expect("sphlab slurm");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let id = |what: &str| {
        stdout
            .lines()
            .find_map(|l| l.strip_prefix(what))
            .unwrap_or_else(|| panic!("no `{what}` in: {stdout}"))
            .trim()
            .to_string()
    };
    let (array, summary_job) = (id("array job:"), id("summary job:"));
    let dependency = cluster.job(&summary_job);
    assert!(
        dependency.contains(&format!("Dependency=afterany:{array}"))
            || dependency.contains("JobState=COMPLETED"),
        "{dependency}"
    );

    // Meanwhile, the same definition locally.
    expect_exit(
        &dir,
        &["run", "sweep.toml", "--out", "local", "--threads", "1"],
        0,
    );

    // Wait for the array and the summary job.
    let deadline = Instant::now() + Duration::from_secs(300);
    loop {
        let queue = cluster
            .client("squeue")
            .args(["-h", "-j", &format!("{array},{summary_job}")])
            .output()
            .expect("squeue");
        if queue.status.success() && queue.stdout.is_empty() {
            break;
        }
        assert!(
            Instant::now() < deadline,
            "the jobs did not finish in 300 s: {}",
            String::from_utf8_lossy(&queue.stdout)
        );
        std::thread::sleep(Duration::from_millis(500));
    }
    let finished = started.elapsed();
    let logs = dir.join("slurm/sharded/slurm/logs");
    let log = |name: &str| std::fs::read_to_string(logs.join(name)).unwrap_or_default();
    let summary_log = log(&format!("summary-{summary_job}.out"));
    for task in 0..2 {
        let text = log(&format!("shard-{task}-{array}.out"));
        assert!(
            text.contains(&format!("shard {task}/2: 3 of 6 runs")) && text.contains("3 completed"),
            "task {task}: {text}"
        );
    }
    let state = cluster.job(&summary_job);
    assert!(
        state.is_empty() || state.contains("ExitCode=0:0"),
        "the summary job failed: {state}\n{summary_log}"
    );
    assert!(summary_log.contains("6 of 6 runs"), "{summary_log}");

    // The outputs: summary complete, each run's diagnostics.csv the local run's.
    let (remote, local) = (dir.join("slurm/sharded"), dir.join("local/sharded"));
    let (header, rows) = read_csv(&remote.join("summary.csv"));
    assert_eq!(rows.len(), 6, "{rows:?}");
    let status = header.iter().position(|h| h == "status").unwrap();
    assert!(rows.iter().all(|r| r[status] == "completed"), "{rows:?}");
    assert_eq!(
        reproducible(&remote.join("summary.csv")),
        reproducible(&local.join("summary.csv"))
    );
    let (dh, _) = read_csv(&local.join("runs").join(&rows[0][0]).join("diagnostics.csv"));
    let compared = dh.len()
        - clock_columns()
            .iter()
            .filter(|c| dh.contains(&c.to_string()))
            .count();
    for r in &rows {
        let file = |root: &Path| root.join("runs").join(&r[0]).join("diagnostics.csv");
        assert_eq!(
            reproducible(&file(&remote)),
            reproducible(&file(&local)),
            "{}",
            r[0]
        );
    }
    assert!(remote.join("analysis/report.md").exists(), "{summary_log}");
    drop(cluster);
    eprintln!(
        "slurm: cluster up in {:.1} s; 6 runs in 2 shards and the summary job done {:.1} s \
         after the start; diagnostics compared in {compared} of {} columns; {:.1} s in all",
        up.as_secs_f64(),
        finished.as_secs_f64(),
        dh.len(),
        started.elapsed().as_secs_f64()
    );
    std::fs::remove_dir_all(&dir).ok();
}
