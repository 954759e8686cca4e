//! `sphlab run --shard K/N` and `sphlab summary`: the shards partition the runs; shards run
//! at the same time write disjoint run folders and a summary that is complete once the last
//! has finished, identical (but for the wall-clock columns) to one local run; `sphlab
//! summary` rebuilds it after an interrupted sweep, naming the missing runs, and reports
//! truncated or malformed `result.csv` files clearly. Also the scripts of `sphlab slurm`
//! (without submitting them; `slurm.rs` submits to a real Slurm).

use crate::harness::{expect_exit, read_csv, reproducible, run_sphlab, scratch, summary, write};
use sphlab::experiment::runner::Shard;
use sphlab::experiment::Experiment;
use std::path::Path;

/// Six quick runs of a small box.
pub const SWEEP: &str = r#"
name = "sharded"
[scene]
kind = "box"
spacing = 0.05
[method]
time_step = { fixed = { dt = 0.001 } }
[run]
steps = 30
diagnostics_every = 5
[output]
recording = false
[sweep]
"method.integrator" = ["symplectic", "leapfrog"]
"physics.viscosity" = [0.0, 0.001, 0.01]
"#;

/// The run ids of `root/runs` that have a `result.csv`, sorted.
fn finished(root: &Path) -> Vec<String> {
    let mut ids: Vec<String> = std::fs::read_dir(root.join("runs"))
        .map(|d| {
            d.filter_map(|e| e.ok())
                .filter(|e| e.path().join("result.csv").exists())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    ids.sort();
    ids
}

#[test]
fn shards_partition_the_sorted_run_ids() {
    let exp = Experiment::from_text(Path::new("sweep.toml"), SWEEP.into(), &[], &[])
        .expect("the sweep parses");
    let mut sorted: Vec<&str> = exp.runs.iter().map(|r| r.id.as_str()).collect();
    sorted.sort();
    for n in 1..=8 {
        let mut seen = Vec::new();
        for k in 0..n {
            let shard: Shard = format!("{k}/{n}").parse().expect("a shard");
            let ids: Vec<&str> = shard
                .select(&exp.runs)
                .iter()
                .map(|r| r.id.as_str())
                .collect();
            // The i-th sorted id goes to shard i mod n.
            let want: Vec<&str> = exp
                .runs
                .iter()
                .map(|r| r.id.as_str())
                .filter(|id| sorted.iter().position(|s| s == id).unwrap() % n == k)
                .collect();
            assert_eq!(ids, want, "shard {k}/{n}");
            seen.extend(ids);
        }
        seen.sort();
        assert_eq!(seen, sorted, "every run in exactly one of {n} shards");
    }
    for bad in ["2/2", "0/0", "-1/2", "1", "a/b", "1/2/3", ""] {
        assert!(bad.parse::<Shard>().is_err(), "`{bad}` is not a shard");
    }
}

#[test]
fn concurrent_shards_give_the_summary_of_one_local_run() {
    let dir = scratch("shards-concurrent");
    write(&dir, "sweep.toml", SWEEP);
    expect_exit(
        &dir,
        &["run", "sweep.toml", "--out", "local", "--threads", "1"],
        0,
    );
    let local = dir.join("local/sharded");

    // Shard 1 of 2 alone: its runs, and a summary of them.
    let err = expect_exit(
        &dir,
        &[
            "run",
            "sweep.toml",
            "--out",
            "sharded",
            "--shard",
            "1/2",
            "--threads",
            "1",
        ],
        0,
    );
    assert!(err.contains("shard 1/2: 3 of 6 runs"), "{err}");
    let root = dir.join("sharded/sharded");
    let second = finished(&root);
    assert_eq!(second.len(), 3, "{second:?}");
    assert_eq!(summary(&root).1.len(), 3);

    // Both shards again at the same time (forced, so that both write): they never write
    // the same run folder, and the summary is complete whichever finishes last.
    let spawn = |k: &str| {
        crate::harness::sphlab(&dir)
            .args([
                "run",
                "sweep.toml",
                "--out",
                "sharded",
                "--force",
                "--threads",
                "1",
            ])
            .args(["--shard", k])
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("sphlab")
    };
    let (a, b) = (spawn("0/2"), spawn("1/2"));
    for child in [a, b] {
        let out = child.wait_with_output().expect("a shard");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let all = finished(&root);
    assert_eq!(all.len(), 6);
    assert!(second.iter().all(|id| all.contains(id)));
    assert_eq!(
        reproducible(&root.join("summary.csv")),
        reproducible(&local.join("summary.csv")),
        "the shards' summary is the local run's"
    );
    for id in &all {
        for file in ["diagnostics.csv", "result.csv"] {
            let (s, l) = (root.join("runs").join(id), local.join("runs").join(id));
            assert_eq!(
                reproducible(&s.join(file)),
                reproducible(&l.join(file)),
                "{id}/{file}"
            );
        }
    }
    // No temporary file is left behind.
    let stray: Vec<String> = std::fs::read_dir(&root)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(stray.is_empty(), "{stray:?}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn summary_names_missing_runs_and_refuses_malformed_results_clearly() {
    let dir = scratch("shards-summary");
    write(&dir, "sweep.toml", SWEEP);
    expect_exit(
        &dir,
        &["run", "sweep.toml", "--out", "out", "--threads", "1"],
        0,
    );
    let root = dir.join("out/sharded");
    let (header, full) = summary(&root);
    let ids: Vec<String> = full.iter().map(|r| r[0].clone()).collect();
    let result = |i: usize| root.join("runs").join(&ids[i]).join("result.csv");
    let text = std::fs::read_to_string(result(1)).unwrap();

    // Complete: exit 0, the same summary.
    let err = expect_exit(&dir, &["summary", "out/sharded"], 0);
    assert!(err.contains("6 of 6 runs"), "{err}");
    assert_eq!(summary(&root), (header.clone(), full.clone()));

    // An interrupted sweep: two runs never wrote their result. Exit 1, both named, the
    // summary holds the other four.
    for i in [0, 3] {
        std::fs::remove_file(result(i)).unwrap();
    }
    let err = expect_exit(&dir, &["summary", "out/sharded"], 1);
    assert!(err.contains("4 of 6 runs"), "{err}");
    assert!(
        err.contains(&format!("2 missing (no result.csv): {} {}", ids[0], ids[3])),
        "{err}"
    );
    let (_, rows) = summary(&root);
    let kept: Vec<&str> = rows.iter().map(|r| r[0].as_str()).collect();
    assert_eq!(kept, [&ids[1], &ids[2], &ids[4], &ids[5]]);

    // Malformed results: each named with its reason, exit 2, never a panic; the summary
    // keeps the good runs.
    let wrong_status = text.replace(",completed,", ",finished,");
    let two_rows = format!("{text}{}\n", text.lines().nth(1).unwrap());
    let cases: [(&[u8], &str); 6] = [
        (b"", "expected one row after the header, found 0"),
        (
            &text.as_bytes()[..text.len() / 2 + text.len() / 4],
            "not a complete CSV table",
        ),
        (text.lines().next().unwrap().as_bytes(), "found 0"),
        (b"\xff\xfe\x00garbage\n1,2\n", "not a complete CSV table"),
        (wrong_status.as_bytes(), "status `finished` is not one of"),
        (two_rows.as_bytes(), "found 2"),
    ];
    for (bytes, reason) in cases {
        std::fs::write(result(1), bytes).unwrap();
        let out = run_sphlab(&dir, &["summary", "out/sharded"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(!err.contains("panicked"), "{err}");
        let named = format!("error: out/sharded/runs/{}/result.csv: ", ids[1]);
        assert!(err.contains(&named), "{err}");
        assert!(err.contains(reason), "`{reason}` in: {err}");
        assert_eq!(summary(&root).1.len(), 3, "{err}");
    }
    // Another run's row.
    let other = std::fs::read_to_string(result(2)).unwrap();
    std::fs::write(result(1), other).unwrap();
    let err = expect_exit(&dir, &["summary", "out/sharded"], 2);
    assert!(
        err.contains(&format!("the row is of run `{}`, not `{}`", ids[2], ids[1])),
        "{err}"
    );

    // Not an experiment folder.
    let err = expect_exit(&dir, &["summary", "out"], 2);
    assert!(err.contains("experiment.toml: not found"), "{err}");

    // Running the sweep again redoes the missing and malformed runs only; complete again.
    let err = expect_exit(
        &dir,
        &["run", "sweep.toml", "--out", "out", "--threads", "1"],
        0,
    );
    assert!(err.contains("3 of 6 runs already finished"), "{err}");
    expect_exit(&dir, &["summary", "out/sharded"], 0);
    assert_eq!(read_csv(&root.join("summary.csv")).1.len(), 6);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn slurm_writes_an_array_and_a_dependent_summary_job() {
    let dir = scratch("slurm-scripts");
    write(&dir, "sweep.toml", SWEEP);
    let out = run_sphlab(
        &dir,
        &[
            "slurm",
            "sweep.toml",
            "--out",
            "cluster",
            "--shards",
            "2",
            "--partition",
            "short",
            "--time",
            "00:30:00",
            "--cpus-per-task",
            "3",
        ],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("sharded: 6 runs in 2 shards"), "{stdout}");
    let scripts = dir.join("cluster/sharded/slurm");
    let array = std::fs::read_to_string(scripts.join("array.sbatch")).unwrap();
    let abs = std::fs::canonicalize(&dir).unwrap();
    for line in [
        "#SBATCH --array=0-1\n",
        "#SBATCH --cpus-per-task=3\n",
        "#SBATCH --partition=short\n",
        "#SBATCH --time=00:30:00\n",
        &format!(
            "#SBATCH --output={}/cluster/sharded/slurm/logs/shard-%a-%A.out\n",
            abs.display()
        ),
        &format!(
            "run {}/sweep.toml --out {}/cluster",
            abs.display(),
            abs.display()
        ),
        "--shard \"$SLURM_ARRAY_TASK_ID/2\" --threads 3\n",
    ] {
        assert!(array.contains(line), "`{line}` in:\n{array}");
    }
    let summary = std::fs::read_to_string(scripts.join("summary.sbatch")).unwrap();
    for line in [
        &format!("\"$SPHLAB\" summary {}/cluster/sharded\n", abs.display()),
        &format!("\"$SPHLAB\" analyse {}/cluster/sharded", abs.display()),
        "#SBATCH --cpus-per-task=1\n",
    ] {
        assert!(summary.contains(line), "`{line}` in:\n{summary}");
    }
    assert!(!summary.contains("--time"), "{summary}");
    let submit = std::fs::read_to_string(scripts.join("submit.sh")).unwrap();
    assert!(submit.contains("--dependency=afterany:"), "{submit}");
    assert!(
        scripts.join("logs").is_dir(),
        "Slurm does not create the log folder"
    );
    // One shard per run by default.
    let stdout =
        String::from_utf8_lossy(&run_sphlab(&dir, &["slurm", "sweep.toml"]).stdout).into_owned();
    assert!(stdout.contains("6 runs in 6 shards"), "{stdout}");
    // Bad input: exit 2 before anything is written.
    for (args, needle) in [
        (
            &["slurm", "sweep.toml", "--out", "bad", "--time", "1 h"][..],
            "--time `1 h`",
        ),
        (
            &["slurm", "missing.toml", "--out", "bad"][..],
            "missing.toml",
        ),
        (
            &["slurm", "sweep.toml", "--out", "bad", "--shards", "0"][..],
            "--shards",
        ),
    ] {
        let err = expect_exit(&dir, args, 2);
        assert!(err.contains(needle), "{needle}: {err}");
        assert!(!dir.join("bad").exists(), "{args:?} wrote output");
    }
    std::fs::remove_dir_all(&dir).ok();
}
