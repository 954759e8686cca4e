//! Helpers shared by the harness tests (definitions, sweeps, runs, resume, interrupt,
//! recordings): scratch folders, definition files, the `sphlab` binary, CSV files and the
//! `rerun` CLI.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A fresh, empty directory under the system temp dir, unique per process and test.
pub fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sphlab-harness-{}-{test}", std::process::id()));
    if dir.exists() {
        std::fs::remove_dir_all(&dir).expect("clearing the scratch dir");
    }
    std::fs::create_dir_all(&dir).expect("creating the scratch dir");
    dir
}

/// Writes `text` to `dir/file` and returns the path.
pub fn write(dir: &Path, file: &str, text: &str) -> PathBuf {
    let path = dir.join(file);
    std::fs::write(&path, text).expect("writing a definition");
    path
}

/// The `sphlab` binary under test, run in `dir`.
pub fn sphlab(dir: &Path) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_sphlab"));
    command.current_dir(dir);
    command
}

/// Runs `sphlab <args>` in `dir` and returns its output.
pub fn run_sphlab(dir: &Path, args: &[&str]) -> Output {
    sphlab(dir).args(args).output().expect("running sphlab")
}

/// The exit code, stdout and stderr of `output`, for assertion messages.
pub fn describe(output: &Output) -> String {
    format!(
        "exit {:?}\n--- stdout\n{}\n--- stderr\n{}",
        output.status.code(),
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    )
}

/// Runs `sphlab <args>`, asserts exit code `code` and returns stderr.
pub fn expect_exit(dir: &Path, args: &[&str], code: i32) -> String {
    let output = run_sphlab(dir, args);
    assert_eq!(
        output.status.code(),
        Some(code),
        "sphlab {}: {}",
        args.join(" "),
        describe(&output)
    );
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// Asserts that `sphlab run` refuses the definition `text` with exit code 2, naming the file
/// and `needle`, before anything runs (no `out/<experiment>` folder).
pub fn assert_refused(dir: &Path, text: &str, needle: &str, experiment: &str) {
    write(dir, "bad.toml", text);
    let err = expect_exit(dir, &["run", "bad.toml", "--out", "out"], 2);
    assert!(
        err.contains("bad.toml") && err.contains(needle),
        "{needle}: {err}"
    );
    assert!(!dir.join("out").join(experiment).exists(), "nothing runs");
}

/// A CSV file as header and rows. Asserts that the file ends with a complete line and that
/// every row has as many cells as the header.
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text =
        std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    assert!(
        text.ends_with('\n'),
        "{}: the last line is incomplete",
        path.display()
    );
    let mut reader = csv::ReaderBuilder::new()
        .flexible(true)
        .from_reader(text.as_bytes());
    let header: Vec<String> = reader
        .headers()
        .expect("a CSV header")
        .iter()
        .map(str::to_owned)
        .collect();
    let mut rows = Vec::new();
    for (i, record) in reader.records().enumerate() {
        let record = record.unwrap_or_else(|e| panic!("{}: row {i}: {e}", path.display()));
        let row: Vec<String> = record.iter().map(str::to_owned).collect();
        assert_eq!(
            row.len(),
            header.len(),
            "{}: row {i} has {} cells, the header {}: {row:?}",
            path.display(),
            row.len(),
            header.len()
        );
        rows.push(row);
    }
    (header, rows)
}

/// The position of `name` in `header`.
pub fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column `{name}` in {header:?}"))
}

/// `summary.csv` of an experiment folder: header and rows.
pub fn summary(dir: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    read_csv(&dir.join("summary.csv"))
}

const INSTALL_HINT: &str = "pip install rerun-sdk==0.36.3";

/// The `rerun` CLI: `rerun` on PATH, else `python3 -m rerun`. Panics
/// (the test fails, it is never skipped) if neither runs or the version is not 0.36.
pub fn rerun_cli() -> Command {
    let candidates: [(&str, &[&str]); 2] = [("rerun", &[]), ("python3", &["-m", "rerun"])];
    for (program, prefix) in candidates {
        let Ok(version) = Command::new(program).args(prefix).arg("--version").output() else {
            continue;
        };
        if !version.status.success() {
            continue;
        }
        let text = String::from_utf8_lossy(&version.stdout);
        assert!(
            text.contains("rerun-cli 0.36."),
            "`{program} {}` is not Rerun 0.36 ({}); run `{INSTALL_HINT}`",
            prefix.join(" "),
            text.lines().next().unwrap_or("")
        );
        let mut command = Command::new(program);
        command.args(prefix);
        return command;
    }
    panic!("the `rerun` CLI is needed to check .rrd files and was not found; run `{INSTALL_HINT}`");
}

/// Runs `rerun <args> <file>`, asserts success and returns stdout.
pub fn rerun(args: &[&str], file: &Path) -> String {
    let output = rerun_cli()
        .args(args)
        .arg(file)
        .output()
        .expect("running the rerun CLI");
    assert!(
        output.status.success(),
        "`rerun {} {}` failed: {}",
        args.join(" "),
        file.display(),
        describe(&output)
    );
    String::from_utf8(output.stdout).expect("rerun CLI output is UTF-8")
}

/// Rows at `entity` holding `component`, summed over the chunk lines of `rerun rrd print -v`
/// (`Chunk(…) with 7 rows (1.5 KiB) - /particles/water - data columns: [...]`).
pub fn rows_with(print: &str, entity: &str, component: &str) -> usize {
    print
        .lines()
        .filter(|line| line.starts_with("Chunk("))
        .filter_map(|line| {
            let (_, rest) = line.split_once(" with ")?;
            let (rows, rest) = rest.split_once(" rows")?;
            let mut parts = rest.splitn(3, " - ");
            parts.next();
            let (e, columns) = (parts.next()?, parts.next().unwrap_or(""));
            (e == entity && columns.contains(component)).then(|| rows.parse::<usize>().ok())?
        })
        .sum()
}

/// True when some chunk of `rerun rrd print -v` output is at `entity`.
pub fn has_entity(print: &str, entity: &str) -> bool {
    print
        .lines()
        .filter(|line| line.starts_with("Chunk("))
        .any(|line| line.split(" - ").nth(1) == Some(entity))
}

/// The names of the wall-clock columns of `diagnostics.csv` and `summary.csv`, as their
/// definitions mark them: every other column is reproduced exactly by another run of the
/// same definition.
pub fn clock_columns() -> Vec<&'static str> {
    let diagnostics = sphlab::diagnostics::COLUMNS.iter().filter(|c| c.clock);
    let summary = sphlab::experiment::summary::COLUMNS
        .iter()
        .filter(|c| c.clock);
    diagnostics
        .map(|c| c.name)
        .chain(summary.map(|c| c.name))
        .collect()
}

/// A CSV file written by a run (`diagnostics.csv`, `result.csv`, `summary.csv`) as its
/// header and rows without the [`clock_columns`], joined into lines: what another run of the
/// same definition writes byte for byte.
pub fn reproducible(path: &Path) -> String {
    let (header, rows) = read_csv(path);
    let clock = clock_columns();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !clock.contains(&header[i].as_str()))
        .collect();
    let line = |cells: &[String]| {
        keep.iter()
            .map(|&i| cells[i].as_str())
            .collect::<Vec<_>>()
            .join(",")
    };
    let mut text = line(&header);
    for r in &rows {
        text.push('\n');
        text += &line(r);
    }
    text
}

/// Steps `s` to `end` s, calling `each` on every step's diagnostics; a failed step panics.
pub fn run_to<const D: usize>(
    s: &mut sphlab::setup::Setup<D>,
    end: f64,
    mut each: impl FnMut(&sphlab::diagnostics::Diagnostics),
) {
    while s.sim.time < end {
        if let Err(f) = s.sim.advance() {
            panic!("failed at step {}: {f}", s.sim.step);
        }
        each(&sphlab::diagnostics::measure(&s.sim, &s.probe));
    }
}

/// Bits of every 2-D particle's position and velocity (and, with `pressure`, its pressure;
/// else 0) by id, after `steps` steps of the set-up `make` builds, on a pool of `threads`.
pub fn bits_after(
    threads: usize,
    steps: usize,
    pressure: bool,
    make: impl FnOnce() -> sphlab::setup::Setup<2> + Send,
) -> Vec<(u32, [u64; 5])> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| {
        let mut s = make();
        assert!(s.n_fluid > 1000, "enough particles to split the passes");
        for _ in 0..steps {
            s.sim.advance().expect("stable");
        }
        let p = &s.sim.particles;
        (0..p.len())
            .map(|i| {
                let (x, v) = (p.pos[i].0, p.vel[i].0);
                let q = if pressure { p.p[i] } else { 0.0 };
                (p.id[i], [x[0], x[1], v[0], v[1], q].map(f64::to_bits))
            })
            .collect()
    })
}

/// Runs a tank of fluid `depth` m deep to `end` s and asserts that it stays at rest: vrms
/// below 2 % of `sqrt(g H)` at every step, and the bottom pressure error, averaged over the
/// last third of the steps, below `bottom_bound`.
pub fn assert_stays_at_rest<const D: usize>(
    s: &mut sphlab::setup::Setup<D>,
    end: f64,
    depth: f64,
    bottom_bound: f64,
) {
    let free_fall = (9.81 * depth).sqrt();
    let (mut vrms, mut bottom) = (0.0f64, Vec::new());
    run_to(s, end, |d| {
        vrms = vrms.max(d.vrms);
        bottom.extend(d.bottom_pressure_error);
    });
    let late = &bottom[2 * bottom.len() / 3..];
    let mean_bottom = late.iter().sum::<f64>() / late.len() as f64;
    assert!(
        vrms < 0.02 * free_fall,
        "vrms reached {vrms:.3e} m/s, {:.2} % of sqrt(g H)",
        100.0 * vrms / free_fall
    );
    assert!(
        mean_bottom < bottom_bound,
        "bottom pressure {:.2} % off over the last third",
        100.0 * mean_bottom
    );
}
