//! Full quick runs through the binary: the output layout, the CSV contracts, reproducing a
//! run from its folder alone, and a run that blows up while the sweep goes on.

use crate::harness::{col, expect_exit, read_csv, scratch, summary, write};
use std::path::Path;

/// The columns of `diagnostics.csv` and of `summary.csv` after the swept keys, from their
/// definitions (their contract is checked in `contracts.rs`).
fn diagnostics_columns() -> Vec<String> {
    sphlab::output::csv::header(sphlab::diagnostics::COLUMNS)
}

fn summary_columns() -> Vec<String> {
    sphlab::output::csv::header(sphlab::experiment::summary::COLUMNS)
}

const PAIR: &str =
    "# two stable quick runs\nname = \"pair\"\n\n[scene]\nkind = \"box\"\nspacing = 0.05\n\n\
    [method]\ntime_step = { fixed = { dt = 0.001 } }\n\n\
    [run]\nquick_steps = 20\ndiagnostics_every = 5\nframe_every = 5\n\n\
    [sweep]\n\"method.integrator\" = [\"symplectic\", \"leapfrog\"]\n";

fn num(cell: &str) -> f64 {
    cell.parse()
        .unwrap_or_else(|e| panic!("`{cell}` is not a number: {e}"))
}

/// Checks `diagnostics.csv` of a run and returns its rows without the `wall_time` column.
fn diagnostics(run: &Path) -> Vec<Vec<String>> {
    let (header, rows) = read_csv(&run.join("diagnostics.csv"));
    assert_eq!(header, diagnostics_columns(), "{}", run.display());
    assert!(!rows.is_empty(), "{}: no rows", run.display());
    let (step, time, dt) = (
        col(&header, "step"),
        col(&header, "time"),
        col(&header, "dt"),
    );
    let mut previous = (-1.0, -1.0);
    for row in &rows {
        let now = (num(&row[step]), num(&row[time]));
        assert!(now.0 > previous.0 && now.1 >= previous.1, "{row:?}");
        num(&row[dt]);
        for c in [
            "mean_density",
            "max_density_error",
            "kinetic_energy",
            "potential_energy",
            "max_speed",
        ] {
            num(&row[col(&header, c)]);
        }
        previous = now;
    }
    let wall = col(&header, "wall_time");
    rows.into_iter()
        .map(|mut r| {
            r.remove(wall);
            r
        })
        .collect()
}

#[test]
fn quick_sweep_writes_the_output_layout() {
    let dir = scratch("runs-layout");
    write(&dir, "pair.toml", PAIR);
    let stderr = expect_exit(&dir, &["run", "pair.toml", "--out", "out", "--quick"], 0);
    assert!(stderr.contains("pair: 2 completed"), "{stderr}");
    let root = dir.join("out").join("pair");
    assert_eq!(
        std::fs::read_to_string(root.join("experiment.toml")).expect("experiment.toml"),
        PAIR
    );
    let ids = ["integrator=symplectic", "integrator=leapfrog"];
    for id in ids {
        for file in [
            "config.toml",
            "diagnostics.csv",
            "recording.rrd",
            "result.csv",
        ] {
            let path = root.join("runs").join(id).join(file);
            let size = std::fs::metadata(&path)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
                .len();
            assert!(size > 0, "{} is empty", path.display());
        }
    }

    let (header, rows) = summary(&root);
    let mut expected = vec!["run_id".to_string(), "method.integrator".to_string()];
    expected.extend(summary_columns());
    assert_eq!(header, expected);
    assert_eq!(rows.len(), 2);
    for (row, id) in rows.iter().zip(ids) {
        let get = |c: &str| row[col(&header, c)].as_str();
        assert_eq!(get("run_id"), id);
        assert_eq!(
            get("method.integrator"),
            id.trim_start_matches("integrator=")
        );
        assert_eq!(get("scene"), "box");
        assert!(num(get("n_particles")) > 0.0, "{row:?}");
        assert!(num(get("n_fluid")) > 0.0, "{row:?}");
        assert_eq!(get("steps"), "20");
        assert!((num(get("sim_time")) - 0.02).abs() < 1e-9, "{row:?}");
        assert!(num(get("wall_time_s")) >= 0.0, "{row:?}");
        assert!(num(get("particle_steps_per_s")) > 0.0, "{row:?}");
        assert_eq!(get("status"), "completed");
        assert_eq!(get("failure_step"), "");
        assert_eq!(get("failure_reason"), "");
        assert_eq!(get("quick"), "true");
        num(get("final_mean_density_error"));
        num(get("final_kinetic_energy"));

        // result.csv holds this run's summary row without the swept columns.
        let run = root.join("runs").join(id);
        let (rheader, rrows) = read_csv(&run.join("result.csv"));
        let mut expected = vec!["run_id".to_string()];
        expected.extend(summary_columns());
        assert_eq!(rheader, expected);
        assert_eq!(rrows.len(), 1);
        let mut without_swept = row.clone();
        without_swept.remove(col(&header, "method.integrator"));
        assert_eq!(rrows[0], without_swept);

        // Rows at every diagnostics_every steps, the last at the final step.
        let steps: Vec<String> = diagnostics(&run)
            .into_iter()
            .map(|r| r[0].clone())
            .collect();
        assert_eq!(steps, ["0", "5", "10", "15", "20"], "{id}");
    }

    // Each run is reproduced, bit for bit, from its config.toml alone.
    for id in ids {
        let run = root.join("runs").join(id);
        let config = std::fs::read_to_string(run.join("config.toml")).expect("config.toml");
        let replay = format!("name = \"replay\"\n{config}");
        write(&dir, "replay.toml", &replay);
        expect_exit(&dir, &["check", "replay.toml"], 0);
        let out = format!("replay-{id}");
        expect_exit(&dir, &["run", "replay.toml", "--out", &out, "--quick"], 0);
        let again = dir.join(&out).join("replay").join("runs").join("run");
        assert_eq!(
            std::fs::read_to_string(again.join("config.toml")).expect("config.toml"),
            config,
            "{id}: the resolved configuration changed"
        );
        assert_eq!(
            diagnostics(&again),
            diagnostics(&run),
            "{id}: the replay from config.toml differs"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn blow_up_is_recorded_unstable_and_the_sweep_goes_on() {
    let dir = scratch("runs-unstable");
    write(
        &dir,
        "blow.toml",
        "name = \"blow\"\n[scene]\nkind = \"box\"\nspacing = 0.05\n\
         [method]\nintegrator = \"forward_euler\"\n\
         [run]\nquick_steps = 20\ndiagnostics_every = 5\nframe_every = 5\n\
         [sweep]\n\"method.time_step\" = [{ fixed = { dt = 0.001 } }, { fixed = { dt = 0.01 } }]\n",
    );
    let stderr = expect_exit(&dir, &["run", "blow.toml", "--out", "out", "--quick"], 0);
    assert!(stderr.contains("1 completed, 1 unstable"), "{stderr}");
    let root = dir.join("out").join("blow");
    let (header, rows) = summary(&root);
    assert_eq!(rows.len(), 2);
    let get = |r: usize, c: &str| rows[r][col(&header, c)].clone();
    assert_eq!(get(0, "run_id"), "time_step=fixed-dt0.001");
    assert_eq!(get(1, "run_id"), "time_step=fixed-dt0.01");
    assert_eq!(get(0, "method.time_step"), "fixed-dt0.001");

    assert_eq!(get(0, "status"), "completed");
    assert_eq!(get(0, "steps"), "20");
    assert_eq!(get(0, "failure_step"), "");

    assert_eq!(get(1, "status"), "unstable", "{:?}", rows[1]);
    let failure_step: u64 = get(1, "failure_step").parse().expect("failure_step");
    assert!(
        (1..20).contains(&failure_step),
        "failure_step {failure_step}"
    );
    assert_eq!(get(1, "steps"), failure_step.to_string());
    assert!(num(&get(1, "failure_time")) > 0.0);
    assert!(!get(1, "failure_reason").is_empty());
    assert!(
        stderr.contains(&format!("unstable ({})", get(1, "failure_reason"))),
        "{stderr}"
    );

    // The unstable run's outputs are complete: rows up to the failure, a result row.
    let run = root.join("runs").join("time_step=fixed-dt0.01");
    let last = diagnostics(&run).last().expect("a row")[0].clone();
    assert_eq!(last, failure_step.to_string());
    let (rheader, rrows) = read_csv(&run.join("result.csv"));
    assert_eq!(rrows[0][col(&rheader, "status")], "unstable");
    assert!(run.join("recording.rrd").exists());
    std::fs::remove_dir_all(&dir).ok();
}

/// Regression: runs were once spawned into nested rayon pools, where a worker blocked on one
/// run started the next, so every run of a sweep progressed at once whatever `--jobs` said
/// (and each run's cost figures were diluted). With `--jobs 1` each run must finish before the
/// next one starts: its `result.csv` is written no later than the next run's `config.toml`.
#[test]
fn jobs_one_runs_one_at_a_time() {
    let dir = scratch("jobs_one_runs_one_at_a_time");
    write(
        &dir,
        "seq.toml",
        "name = \"seq\"\n[scene]\nkind = \"box\"\nspacing = 0.05\n[run]\nsteps = 40\n\
         diagnostics_every = 10\n[output]\nrecording = false\n[sweep]\n\"run.seed\" = [1, 2, 3]\n",
    );
    expect_exit(&dir, &["run", "seq.toml", "--out", "out", "--jobs", "1"], 0);
    let runs = dir.join("out/seq/runs");
    let modified = |run: &str, file: &str| {
        std::fs::metadata(runs.join(run).join(file))
            .and_then(|m| m.modified())
            .expect("file exists")
    };
    for (a, b) in [("seed=1", "seed=2"), ("seed=2", "seed=3")] {
        assert!(
            modified(a, "result.csv") <= modified(b, "config.toml"),
            "run {b} started before run {a} finished"
        );
    }
}
