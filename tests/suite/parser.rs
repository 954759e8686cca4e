//! A parser that never panics (issue 19): property tests that mutate the shipped definitions
//! (a deleted line, a value of the wrong type, an out-of-range or non-finite number, an
//! unknown tag, a huge sweep, an empty file, invalid UTF-8, a truncated file) and check that
//! loading never panics, that `sphlab check` exits 0 or 2 and never panics, and that a
//! refused definition makes `sphlab check` and `sphlab run` exit 2 naming the file and the
//! key (or the parser's line) and the reason, with no output folder. The mutations are drawn
//! from a seeded generator (the project's `rand_pcg`; a property-test crate would compile the
//! Rerun SDK a second time with other features), with a fixed seed and case count.

use crate::harness::{run_sphlab, scratch};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use sphlab::experiment::Experiment;
use std::path::{Path, PathBuf};

/// Cases tried (each one mutated definition, checked in-process and by `check` and `run`).
const CASES: u32 = 400;

fn shipped() -> Vec<(String, String)> {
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
    files
        .into_iter()
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            (
                name,
                std::fs::read_to_string(&p).expect("a readable definition"),
            )
        })
        .collect()
}

/// One mutation of a definition's text.
#[derive(Clone, Debug)]
enum Mutation {
    /// Delete the `n`-th `key = value` line.
    Delete(usize),
    /// Replace the value of the `n`-th `key = value` line.
    Value(usize, &'static str),
    /// Replace the `n`-th quoted string with an unknown tag.
    UnknownTag(usize),
    /// A sweep of far too many runs.
    HugeSweep(bool),
    /// The empty file.
    Empty,
    /// A byte that is not UTF-8 at this fraction of the file.
    InvalidUtf8(f64),
    /// The file cut at this fraction.
    Truncate(f64),
}

/// Values of the wrong type, out of range or not finite.
const VALUES: [&str; 16] = [
    "\"text\"",
    "[1, 2]",
    "{ a = 1 }",
    "true",
    "-1",
    "0",
    "-1.0",
    "0.0",
    "1e308",
    "-1e308",
    "1e-308",
    "inf",
    "-inf",
    "nan",
    "9223372036854775807",
    "-9223372036854775808",
];

fn mutation(rng: &mut Pcg64) -> Mutation {
    match rng.random_range(0..7) {
        0 => Mutation::Delete(rng.random_range(0..200)),
        1 => Mutation::Value(
            rng.random_range(0..200),
            VALUES[rng.random_range(0..VALUES.len())],
        ),
        2 => Mutation::UnknownTag(rng.random_range(0..200)),
        3 => Mutation::HugeSweep(rng.random()),
        4 => Mutation::Empty,
        5 => Mutation::InvalidUtf8(rng.random()),
        _ => Mutation::Truncate(rng.random()),
    }
}

/// The lines of `text` that assign a value (not comments or table headers).
fn assignments(text: &str) -> Vec<usize> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| {
            let t = l.trim_start();
            !t.starts_with('#') && !t.starts_with('[') && t.contains(" = ")
        })
        .map(|(i, _)| i)
        .collect()
}

fn apply(text: &str, m: &Mutation) -> Vec<u8> {
    let lines: Vec<&str> = text.lines().collect();
    let pick = |n: usize| {
        let a = assignments(text);
        a[n % a.len()]
    };
    let join = |lines: Vec<String>| (lines.join("\n") + "\n").into_bytes();
    match *m {
        Mutation::Delete(n) => {
            let i = pick(n);
            join(
                lines
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != i)
                    .map(|(_, l)| l.to_string())
                    .collect(),
            )
        }
        Mutation::Value(n, v) => {
            let i = pick(n);
            let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
            let key = lines[i].split(" = ").next().unwrap_or("");
            out[i] = format!("{key} = {v}");
            join(out)
        }
        Mutation::UnknownTag(n) => {
            let quoted: Vec<usize> = text.match_indices('"').map(|(i, _)| i).collect();
            let pairs: Vec<(usize, usize)> = quoted
                .chunks(2)
                .filter_map(|c| Some((c[0], *c.get(1)?)))
                .collect();
            let (a, b) = pairs[n % pairs.len()];
            format!("{}\"no_such_tag\"{}", &text[..a], &text[b + 1..]).into_bytes()
        }
        Mutation::HugeSweep(repeats) => {
            let axis = if repeats {
                "repeats = 1000000000000".to_string()
            } else {
                let values: Vec<String> = (1..=150).map(|k| k.to_string()).collect();
                format!(
                    "\"run.quick_steps\" = [{0}]\n\"run.diagnostics_every\" = [{0}]",
                    values.join(", ")
                )
            };
            if text.contains("\n[sweep]\n") {
                text.replacen("\n[sweep]\n", &format!("\n[sweep]\n{axis}\n"), 1)
                    .into_bytes()
            } else {
                // A table before any other, so it cannot land inside an array of tables.
                let at = text.find("\n[").map_or(text.len(), |i| i + 1);
                format!("{}[sweep]\n{axis}\n\n{}", &text[..at], &text[at..]).into_bytes()
            }
        }
        Mutation::Empty => Vec::new(),
        Mutation::InvalidUtf8(f) => {
            let mut bytes = text.as_bytes().to_vec();
            let at = ((bytes.len() as f64 * f) as usize).min(bytes.len());
            bytes.insert(at, 0xff);
            bytes
        }
        Mutation::Truncate(f) => {
            let bytes = text.as_bytes();
            bytes[..((bytes.len() as f64 * f) as usize).min(bytes.len())].to_vec()
        }
    }
}

/// Checks one mutated definition; returns whether it was refused.
fn check_one(dir: &Path, name: &str, bytes: &[u8], what: &str) -> bool {
    let file = dir.join(name);
    std::fs::write(&file, bytes).expect("writing the mutated definition");
    let loaded = std::panic::catch_unwind(|| Experiment::load(&file, &[], &[]))
        .unwrap_or_else(|_| panic!("{what}: Experiment::load panicked"));
    let check = run_sphlab(dir, &["check", name]);
    let stderr = String::from_utf8_lossy(&check.stderr).to_string();
    assert!(
        !stderr.contains("panicked"),
        "{what}: check panicked: {stderr}"
    );
    match loaded {
        Ok(_) => {
            assert_eq!(check.status.code(), Some(0), "{what}: {stderr}");
            false
        }
        Err(e) => {
            let message = e.to_string();
            assert!(
                message.contains(name),
                "{what}: the file is not named: {message}"
            );
            let names_where = e.key.is_some()
                || message.contains("line ")
                || message.contains("missing field")
                || message.contains("UTF-8");
            assert!(names_where, "{what}: neither key nor line: {message}");
            assert_eq!(check.status.code(), Some(2), "{what}: {stderr}");
            assert!(
                stderr.contains(name) && stderr.contains("error: "),
                "{what}: {stderr}"
            );
            let run = run_sphlab(dir, &["run", name, "--out", "out"]);
            let stderr = String::from_utf8_lossy(&run.stderr);
            assert_eq!(run.status.code(), Some(2), "{what}: run: {stderr}");
            assert!(
                !stderr.contains("panicked"),
                "{what}: run panicked: {stderr}"
            );
            assert!(
                !dir.join("out").exists(),
                "{what}: run wrote an output folder"
            );
            true
        }
    }
}

#[test]
fn mutated_definitions_never_panic_and_are_refused_with_file_and_key() {
    let dir = scratch("parser-mutations");
    let defs = shipped();
    let mut rng = Pcg64::seed_from_u64(19);
    let (mut tried, mut refused) = (0usize, 0usize);
    for _ in 0..CASES {
        let i = rng.random_range(0..defs.len());
        let m = mutation(&mut rng);
        let (name, text) = &defs[i];
        let what = format!("{name}, {m:?}");
        refused += usize::from(check_one(&dir, name, &apply(text, &m), &what));
        tried += 1;
    }
    eprintln!("parser: {tried} mutated definitions tried, {refused} refused");
    assert!(
        tried >= CASES as usize && refused > tried / 2,
        "{tried} tried, {refused} refused"
    );
    std::fs::remove_dir_all(&dir).ok();
}
