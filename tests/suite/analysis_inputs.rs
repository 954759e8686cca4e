//! `sphlab analyse` on truncated or malformed CSVs (issue 19): property tests that damage one
//! file of a real experiment folder (cut it short, put a byte that is not UTF-8 in it, replace
//! a cell with text or an overflowing number, drop a cell, empty it) and check that the
//! script either draws its charts or stops with exit code 2 and one `error: <file>: ...`
//! line, never a Python traceback. The damage is drawn from a seeded generator, with a fixed
//! seed and case count.

use crate::harness::{run_sphlab, scratch, write};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use std::path::Path;

/// Cases tried: each starts Python, so they are few.
const CASES: u32 = 10;

const TINY: &str = "name = \"tiny\"\n[scene]\nkind = \"box\"\nspacing = 0.1\n\
    [output]\nrecording = false\n[run]\nsteps = 4\ndiagnostics_every = 1\n\
    [sweep]\n\"method.eos.tait.gamma\" = [1, 7]\n";

/// How to damage a file.
#[derive(Clone, Debug)]
enum Damage {
    /// Cut the file at this fraction of its length.
    Truncate(f64),
    /// Insert a byte that is not UTF-8 at this fraction.
    InvalidUtf8(f64),
    /// Replace the `n`-th cell (header excluded) with this text.
    Cell(usize, &'static str),
    /// Remove the last cell of the `n`-th line.
    DropCell(usize),
    /// Empty the file.
    Empty,
}

const CELLS: [&str; 6] = ["abc", "1e999", "-", "\"", "nan", ""];

fn damage(rng: &mut Pcg64) -> Damage {
    match rng.random_range(0..5) {
        0 => Damage::Truncate(rng.random()),
        1 => Damage::InvalidUtf8(rng.random()),
        2 => Damage::Cell(
            rng.random_range(0..400),
            CELLS[rng.random_range(0..CELLS.len())],
        ),
        3 => Damage::DropCell(rng.random_range(0..50)),
        _ => Damage::Empty,
    }
}

fn apply(bytes: &[u8], d: &Damage) -> Vec<u8> {
    let text = String::from_utf8_lossy(bytes);
    let at = |f: f64| ((bytes.len() as f64 * f) as usize).min(bytes.len());
    match *d {
        Damage::Truncate(f) => bytes[..at(f)].to_vec(),
        Damage::InvalidUtf8(f) => {
            let mut out = bytes.to_vec();
            out.insert(at(f), 0xff);
            out
        }
        Damage::Cell(n, c) => {
            let mut lines: Vec<Vec<String>> = text
                .lines()
                .map(|l| l.split(',').map(str::to_owned).collect())
                .collect();
            let cells: usize = lines.iter().skip(1).map(Vec::len).sum();
            if cells > 0 {
                let mut k = n % cells;
                for line in lines.iter_mut().skip(1) {
                    if k < line.len() {
                        line[k] = c.to_string();
                        break;
                    }
                    k -= line.len();
                }
            }
            let joined: Vec<String> = lines.iter().map(|l| l.join(",")).collect();
            (joined.join("\n") + "\n").into_bytes()
        }
        Damage::DropCell(n) => {
            let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
            let i = n % lines.len().max(1);
            if let Some(line) = lines.get_mut(i) {
                if let Some(cut) = line.rfind(',') {
                    line.truncate(cut);
                }
            }
            (lines.join("\n") + "\n").into_bytes()
        }
        Damage::Empty => Vec::new(),
    }
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), &target).unwrap();
        }
    }
}

#[test]
fn damaged_csvs_give_a_clear_error_not_a_traceback() {
    let dir = scratch("analysis-inputs");
    write(&dir, "tiny.toml", TINY);
    let out = run_sphlab(
        &dir,
        &["run", "tiny.toml", "--out", "out", "--threads", "1"],
    );
    assert!(out.status.success(), "{}", crate::harness::describe(&out));
    let good = dir.join("out").join("tiny");
    let files = [
        "summary.csv",
        "runs/gamma=1/diagnostics.csv",
        "runs/gamma=7/result.csv",
    ];
    let mut rng = Pcg64::seed_from_u64(19);
    let (mut tried, mut refused) = (0usize, 0usize);
    for _ in 0..CASES {
        let f = rng.random_range(0..files.len());
        let d = damage(&mut rng);
        let case = dir.join("case");
        std::fs::remove_dir_all(&case).ok();
        copy_dir(&good, &case);
        let path = case.join(files[f]);
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, apply(&bytes, &d)).unwrap();
        let out = run_sphlab(&dir, &["analyse", "case", "--out", "case/charts"]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        let what = format!("{d:?} on {}", files[f]);
        assert!(!stderr.contains("Traceback"), "{what}: {stderr}");
        let code = out.status.code();
        assert!(
            code == Some(0) || code == Some(2),
            "{what}: {code:?} {stderr}"
        );
        if code == Some(2) {
            assert!(
                stderr.starts_with("error: ") && stderr.contains("case"),
                "{what}: {stderr}"
            );
        }
        tried += 1;
        refused += usize::from(code == Some(2));
    }
    eprintln!("analyse: {tried} damaged folders tried, {refused} refused");
    std::fs::remove_dir_all(&dir).ok();
}
