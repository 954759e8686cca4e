//! Resuming: running the same command again skips completed runs and leaves their files
//! alone, `--force` redoes them, and a changed configuration (`--set`) reruns.

use crate::harness::{col, expect_exit, read_csv, scratch, summary, write};
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

const DEFINITION: &str = "name = \"again\"\n[scene]\nkind = \"box\"\nspacing = 0.05\n\
    [method]\ntime_step = { fixed = { dt = 0.001 } }\n\
    [run]\nsteps = 40\nquick_steps = 20\ndiagnostics_every = 5\nframe_every = 10\n\
    [sweep]\n\"method.integrator\" = [\"symplectic\", \"leapfrog\"]\n";

const IDS: [&str; 2] = ["integrator=symplectic", "integrator=leapfrog"];

/// An old time stamp put on the outputs, to see whether they are rewritten.
fn stamp() -> SystemTime {
    SystemTime::UNIX_EPOCH + Duration::from_secs(1_000_000_000)
}

fn outputs(root: &Path) -> Vec<PathBuf> {
    IDS.iter()
        .flat_map(|id| {
            let run = root.join("runs").join(id);
            [
                "result.csv",
                "diagnostics.csv",
                "config.toml",
                "recording.rrd",
            ]
            .map(|f| run.join(f))
        })
        .collect()
}

fn set_stamp(files: &[PathBuf]) {
    for f in files {
        std::fs::File::options()
            .write(true)
            .open(f)
            .and_then(|file| file.set_modified(stamp()))
            .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
    }
}

/// The files of `files` whose modification time is no longer the stamp.
fn rewritten(files: &[PathBuf]) -> Vec<&PathBuf> {
    files
        .iter()
        .filter(|f| {
            std::fs::metadata(f)
                .and_then(|m| m.modified())
                .unwrap_or_else(|e| panic!("{}: {e}", f.display()))
                != stamp()
        })
        .collect()
}

fn contents(files: &[PathBuf]) -> Vec<Vec<u8>> {
    files
        .iter()
        .map(|f| std::fs::read(f).expect("an output"))
        .collect()
}

#[test]
fn completed_runs_are_skipped_forced_or_rerun_when_changed() {
    let dir = scratch("resume");
    write(&dir, "again.toml", DEFINITION);
    let run = ["run", "again.toml", "--out", "out", "--quick"];
    let stderr = expect_exit(&dir, &run, 0);
    assert!(!stderr.contains("skipped"), "{stderr}");
    let root = dir.join("out").join("again");
    let files = outputs(&root);
    let (header, first) = summary(&root);
    let before = contents(&files);
    set_stamp(&files);

    // Same command: both runs are skipped, nothing of theirs is rewritten, the summary stays.
    let stderr = expect_exit(&dir, &run, 0);
    assert!(
        stderr.contains("2 of 2 runs already finished: skipped"),
        "{stderr}"
    );
    assert!(stderr.contains("again: 2 completed"), "{stderr}");
    assert_eq!(rewritten(&files), Vec::<&PathBuf>::new());
    assert_eq!(contents(&files), before);
    assert_eq!(summary(&root), (header.clone(), first.clone()));

    // A missing run folder: only that run is redone.
    std::fs::remove_dir_all(root.join("runs").join(IDS[1])).expect("removing a run");
    let stderr = expect_exit(&dir, &run, 0);
    assert!(
        stderr.contains("1 of 2 runs already finished: skipped"),
        "{stderr}"
    );
    assert!(
        stderr.contains(&format!("{}: completed", IDS[1])),
        "{stderr}"
    );
    assert!(
        !stderr.contains(&format!("{}: completed", IDS[0])),
        "{stderr}"
    );
    assert_eq!(rewritten(&files[..4]), Vec::<&PathBuf>::new());
    assert_eq!(summary(&root).1.len(), 2);
    set_stamp(&files);

    // --force redoes every run.
    let mut forced = run.to_vec();
    forced.push("--force");
    let stderr = expect_exit(&dir, &forced, 0);
    assert!(!stderr.contains("skipped"), "{stderr}");
    assert_eq!(rewritten(&files).len(), files.len(), "{stderr}");
    set_stamp(&files);

    // A changed key reruns (same ids, another configuration).
    let mut changed = run.to_vec();
    changed.extend(["--set", "run.seed=2"]);
    let stderr = expect_exit(&dir, &changed, 0);
    assert!(!stderr.contains("skipped"), "{stderr}");
    assert_eq!(rewritten(&files).len(), files.len(), "{stderr}");
    for id in IDS {
        let config = std::fs::read_to_string(root.join("runs").join(id).join("config.toml"))
            .expect("config.toml");
        assert!(config.contains("seed = 2"), "{config}");
    }
    // ... and running that again skips.
    let stderr = expect_exit(&dir, &changed, 0);
    assert!(
        stderr.contains("2 of 2 runs already finished: skipped"),
        "{stderr}"
    );
    set_stamp(&files);

    // Quick results do not count for a full run of the same configuration.
    let full = ["run", "again.toml", "--out", "out", "--set", "run.seed=2"];
    let stderr = expect_exit(&dir, &full, 0);
    assert!(!stderr.contains("skipped"), "{stderr}");
    assert_eq!(rewritten(&files).len(), files.len(), "{stderr}");
    for id in IDS {
        let (h, rows) = read_csv(&root.join("runs").join(id).join("result.csv"));
        assert_eq!(rows[0][col(&h, "quick")], "false");
        assert_eq!(rows[0][col(&h, "steps")], "40");
    }
    std::fs::remove_dir_all(&dir).ok();
}
