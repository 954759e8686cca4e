//! Degenerate input (issue 21): what `check` accepts must run, and every run ends in bounded
//! time. The issue's two cases (the quickstart with `scene.spacing = 10`, which built no
//! fluid, and `= 1e308`, which never finished building its walls) are refused before any
//! output is written; a corpus of degenerate values over every shipped definition is each
//! refused with its key or run to an end with a reason; a run over its `run.max_wall_time`
//! is stopped as `unstable`; the step limit gives way to `--force`.

use crate::harness::{col, expect_exit, run_sphlab, scratch, summary, write};
use sphlab::experiment::runner::{self, Options, Status};
use sphlab::experiment::{Checks, Experiment};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use toml::Value;

fn quickstart() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("experiments/quickstart.toml")
}

/// Every shipped definition, the validation cases included.
fn shipped() -> Vec<PathBuf> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("experiments");
    let mut files = Vec::new();
    for dir in [root.clone(), root.join("validation")] {
        for entry in std::fs::read_dir(&dir).expect("experiments/ exists") {
            let path = entry.expect("a readable entry").path();
            if path.extension().is_some_and(|x| x == "toml") {
                files.push(path);
            }
        }
    }
    files.sort();
    assert!(files.len() >= 14, "the shipped definitions: {files:?}");
    files
}

#[test]
fn the_issue_cases_are_refused_before_any_output() {
    let dir = scratch("degenerate-issue");
    let file = quickstart();
    let file = file.to_str().expect("a UTF-8 path");
    for (spacing, why) in [
        ("10", "builds no fluid particle"),
        ("1e308", "not a finite positive number"),
    ] {
        let set = format!("scene.spacing={spacing}");
        for args in [
            vec!["check", file],
            vec!["list", file, "--set", &set],
            vec!["run", file, "--set", &set, "--out", "out"],
            vec!["run", file, "--set", &set, "--out", "out", "--quick"],
        ] {
            let mut args = args;
            if args[0] == "check" {
                // `check` takes no --set: write the value into a copy of the file.
                let text = std::fs::read_to_string(file).expect("the quickstart");
                let text = text.replace("spacing = 0.04", &format!("spacing = {spacing}"));
                write(&dir, "quickstart.toml", &text);
                args = vec!["check", "quickstart.toml"];
            }
            let stderr = expect_exit(&dir, &args, 2);
            assert!(
                stderr.contains("quickstart.toml")
                    && stderr.contains("key `scene.spacing`")
                    && stderr.contains(why),
                "{args:?}: {stderr}"
            );
            assert!(!dir.join("out").exists(), "{args:?}: an output was written");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn list_shows_the_particle_counts() {
    let dir = scratch("degenerate-list");
    let out = run_sphlab(
        &dir,
        &["list", quickstart().to_str().expect("a UTF-8 path")],
    );
    assert!(out.status.success(), "{}", crate::harness::describe(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    // The dam-break column (1 m x 2 m) at a spacing of 0.04 m: 25 x 50 fluid particles.
    assert!(
        stdout.contains("integrator=symplectic\t1250 fluid\t"),
        "{stdout}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_step_limit_gives_way_to_force() {
    let dir = scratch("degenerate-steps");
    let text = std::fs::read_to_string(quickstart()).expect("the quickstart");
    write(
        &dir,
        "long.toml",
        &text.replace("end_time = 1.0", "end_time = 1e4"),
    );
    let stderr = expect_exit(&dir, &["check", "long.toml"], 2);
    assert!(
        stderr.contains("key `run.end_time`")
            && stderr.contains("over the limit of 10000000 steps")
            && stderr.contains("--force"),
        "{stderr}"
    );
    expect_exit(&dir, &["check", "long.toml", "--force"], 0);
    // A quick run takes `run.quick_steps` steps: within the limit.
    expect_exit(
        &dir,
        &[
            "run",
            "long.toml",
            "--quick",
            "--set",
            "run.quick_steps=2",
            "--set",
            "output.recording=false",
            "--out",
            "out",
        ],
        0,
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_run_over_its_wall_time_is_stopped_as_unstable_and_redone_next_time() {
    let dir = scratch("degenerate-wall");
    let file = quickstart();
    let args = [
        "run",
        file.to_str().expect("a UTF-8 path"),
        "--filter",
        "method.integrator=symplectic",
        "--set",
        "run.max_wall_time=0.2",
        "--set",
        "output.recording=false",
        "--threads",
        "1",
        "--out",
        "out",
    ];
    for _ in 0..2 {
        let stderr = expect_exit(&dir, &args, 0);
        // Not skipped as finished the second time: a wall-time stop may pass on a retry.
        assert!(stderr.contains("1 unstable"), "{stderr}");
        let (header, rows) = summary(&dir.join("out").join("quickstart"));
        let row = &rows[0];
        assert_eq!(row[col(&header, "status")], "unstable");
        let reason = &row[col(&header, "failure_reason")];
        assert!(
            reason.starts_with("wall_time: ") && reason.contains("run.max_wall_time = 0.2 s"),
            "{reason}"
        );
        let steps: u64 = row[col(&header, "steps")].parse().expect("steps");
        assert!(steps < 6000, "stopped before its end: {steps} steps");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Degenerate values for a float key: far too large and small, zero, negative, non-finite.
const FLOATS: [&str; 9] = [
    "1e300", "1e15", "1e-15", "1e-300", "0.0", "-1.0", "inf", "-inf", "nan",
];

/// Degenerate values for an integer key: zero, negative, huge.
const INTEGERS: [&str; 4] = ["0", "-1", "1000000000000000", "9223372036854775807"];

/// Ratios at the bounds of their ranges, where the definition has the key.
const BOUNDS: [(&str, &str); 12] = [
    ("scene.density_ratio", "1.0"),
    ("scene.distribution", "{ jittered = { amplitude = 0.5 } }"),
    (
        "scene.distribution",
        "{ jittered = { amplitude = 0.4999999 } }",
    ),
    ("scene.distribution", "\"random\""),
    ("run.stability.max_leak_fraction", "0.0"),
    ("run.stability.max_leak_fraction", "1.0"),
    ("method.time_step", "{ cfl = { courant = 1.0 } }"),
    ("method.h_factor", "0.5"),
    ("physics.viscosity_ratio", "1e-300"),
    ("physics.gravity", "[0.0, 0.0]"),
    ("physics.gravity", "[1e300, -1e300]"),
    ("physics.gravity", "[0.0, nan]"),
];

/// Every numeric key of `value` (dotted), with whether it holds an integer.
fn numeric_keys(value: &Value, prefix: &str, out: &mut Vec<(String, bool)>) {
    match value {
        Value::Table(t) => {
            for (k, v) in t {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                numeric_keys(v, &key, out);
            }
        }
        Value::Integer(_) => out.push((prefix.to_string(), true)),
        Value::Float(_) => out.push((prefix.to_string(), false)),
        _ => {}
    }
}

/// One definition per shipped file: its first run's resolved configuration, made coarse
/// (a few hundred fluid particles) so that an accepted mutation runs in milliseconds.
fn bases() -> Vec<(String, String)> {
    let mut out = Vec::new();
    for file in shipped() {
        let exp = Experiment::load(&file, &[], &[]).expect("a shipped definition loads");
        let stem = file.file_stem().unwrap().to_string_lossy().to_string();
        let config = &exp.runs[0].config;
        let mut table = Value::try_from(config).expect("a configuration serialises");
        let mut chosen = None;
        // A coarse 3-D Stokes box holds a kernel support across its thin layer only with
        // h = dx (diapir_3d), so the last tries halve h.
        for (n, h_factor) in [
            (300, None),
            (600, None),
            (1200, None),
            (2400, None),
            (2400, Some(1.0)),
        ] {
            if let Some(h) = h_factor {
                let method = table
                    .get_mut("method")
                    .and_then(Value::as_table_mut)
                    .expect("a method table");
                method.insert("h_factor".into(), Value::Float(h));
            }
            let scene = table
                .get_mut("scene")
                .and_then(Value::as_table_mut)
                .expect("a scene table");
            scene.remove("spacing");
            scene.insert("n_particles".into(), Value::Integer(n));
            let text = format!("name = \"{stem}\"\n{}", toml::to_string(&table).unwrap());
            if Experiment::from_text(Path::new(&stem), text.clone(), &[], &[]).is_ok() {
                chosen = Some(text);
                break;
            }
        }
        let text = chosen.unwrap_or_else(|| panic!("{stem}: no coarse form loads"));
        out.push((stem, text));
    }
    out
}

/// What the corpus found.
#[derive(Default)]
struct Tally {
    tried: usize,
    refused: usize,
    /// Refusals naming the mutated key itself.
    own_key: usize,
    ran: usize,
    unstable: usize,
    /// The mutation being tried, for a report if it hangs.
    current: String,
}

/// Tries every degenerate value on every numeric key of every base; panics at the first
/// refusal without a key or file, or run that ends in `error`.
fn corpus(out: &Path, tally: &Mutex<Tally>) {
    let opts = Options {
        out: out.to_path_buf(),
        jobs: 1,
        threads: 1,
        quick: true,
        force: true,
        connect: None,
        bars: false,
        shard: None,
    };
    let quick = Checks {
        force: false,
        quick: true,
    };
    let mut ran = std::collections::HashSet::new();
    for (stem, text) in bases() {
        let file = PathBuf::from(format!("{stem}.toml"));
        let table: Value = toml::from_str(&text).expect("a base parses");
        let mut keys = Vec::new();
        numeric_keys(&table, "", &mut keys);
        let mut mutations: Vec<(String, String)> = Vec::new();
        for (key, integer) in keys {
            let values: &[&str] = if integer { &INTEGERS } else { &FLOATS };
            mutations.extend(values.iter().map(|v| (key.clone(), v.to_string())));
        }
        for (key, v) in BOUNDS {
            let present = match key.strip_prefix("scene.") {
                Some(k) => table["scene"].get(k).is_some(),
                None => true,
            };
            if present {
                mutations.push((key.to_string(), v.to_string()));
            }
        }
        for (key, v) in mutations {
            tally.lock().unwrap().current = format!("{stem}: {key} = {v}");
            let sets = vec![(key.clone(), v.clone())];
            let loaded = Experiment::from_text(&file, text.clone(), &sets, &[]);
            let mut t = tally.lock().unwrap();
            t.tried += 1;
            match loaded {
                Err(e) => {
                    t.refused += 1;
                    let named = e.key.as_deref().unwrap_or_default();
                    assert!(
                        !named.is_empty() && e.file == file && !e.message.is_empty(),
                        "{stem}: {key} = {v}: refused without a key: {e}"
                    );
                    if named.trim_start_matches("sweep.").trim_matches('"') == key
                        || e.message.starts_with(&key)
                    {
                        t.own_key += 1;
                    }
                }
                Ok(exp) => {
                    // Accepted: it must run to an end with a reason (one quick step, a wall
                    // time of 1 s), once per scene kind, method, key and value.
                    let c = &exp.runs[0].config;
                    let what = format!(
                        "{} {} {key} {v}",
                        c.scene.tag(),
                        runner::method_label(&c.method)
                    );
                    if !ran.insert(what) {
                        continue;
                    }
                    drop(t);
                    let mut sets = sets;
                    for (k, x) in [
                        ("run.quick_steps", "1"),
                        ("output.recording", "false"),
                        ("run.max_wall_time", "1"),
                    ] {
                        if k != key {
                            sets.push((k.into(), x.into()));
                        }
                    }
                    let exp = Experiment::from_text_with(&file, text.clone(), &sets, &[], &quick)
                        .unwrap_or_else(|e| panic!("{stem}: {key} = {v}: refused quick: {e}"));
                    let outcomes = runner::run(&exp, &opts)
                        .unwrap_or_else(|e| panic!("{stem}: {key} = {v}: {e}"));
                    let mut t = tally.lock().unwrap();
                    for o in &outcomes {
                        t.ran += 1;
                        match o.status {
                            Status::Completed => {}
                            Status::Unstable => {
                                t.unstable += 1;
                                assert!(!o.values[11].is_empty(), "{stem}: {key} = {v}: no reason");
                            }
                            s => panic!(
                                "{stem}: {key} = {v}: run {} ended {s:?}: {}",
                                o.id, o.values[11]
                            ),
                        }
                    }
                }
            }
        }
    }
}

/// Every mutation is refused with a key or runs to an end, within a time limit of its own
/// (the limit only catches a hang).
#[test]
fn degenerate_values_over_every_shipped_definition_are_refused_or_end() {
    let dir = scratch("degenerate-corpus");
    let tally = Arc::new(Mutex::new(Tally::default()));
    let (done, finished) = mpsc::channel();
    let (t, out) = (tally.clone(), dir.join("out"));
    let worker = std::thread::spawn(move || {
        corpus(&out, &t);
        done.send(()).ok();
    });
    match finished.recv_timeout(Duration::from_secs(300)) {
        Ok(()) => {}
        Err(mpsc::RecvTimeoutError::Disconnected) => {
            let panic = worker
                .join()
                .expect_err("the corpus stopped without finishing");
            std::panic::resume_unwind(panic);
        }
        Err(mpsc::RecvTimeoutError::Timeout) => {
            panic!("hung on {}", tally.lock().unwrap().current)
        }
    }
    let t = tally.lock().unwrap();
    eprintln!(
        "degenerate corpus: {} mutations, {} refused ({} naming the mutated key), {} runs \
         ({} unstable)",
        t.tried, t.refused, t.own_key, t.ran, t.unstable
    );
    assert!(
        t.tried > 1000 && t.refused > t.tried / 2,
        "{} tried",
        t.tried
    );
    drop(t);
    std::fs::remove_dir_all(&dir).ok();
}
